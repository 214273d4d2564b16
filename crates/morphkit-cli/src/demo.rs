//! `morphkit demo`: a gallery of results on built-in data.

use crate::output::write_atomic;
use anyhow::{Context, Result};
use morphkit::geom::Point2;
use morphkit::points::{parse_points, PointFormat};
use morphkit::sample;
use morphkit::triangulation::svg::{to_svg, SvgOptions};
use morphkit::triangulation::{
    delaunay, flip_to_delaunay, naive, EdgeOrder, QualityReport, Triangulation,
};
use std::fmt::Write;
use std::path::PathBuf;

/// Write a gallery of results on built-in data (pictures and an index.html).
#[derive(clap::Args)]
#[command(
    after_help = "Example:\n  morphkit demo            # writes ./morphkit-demo/index.html and the pictures\n  morphkit demo -o gallery"
)]
pub struct Args {
    /// Folder to write the gallery into (created if missing).
    #[arg(short, long, default_value = "morphkit-demo")]
    output: PathBuf,
}

/// The 468 face-mesh landmarks, projected to pixels (see the file's notice).
const FACE_LANDMARKS: &str = include_str!("../data/face_landmarks_2d.txt");

struct Entry {
    file: String,
    caption: String,
}

pub fn run(args: Args) -> Result<()> {
    let dir = &args.output;
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create '{}'", dir.display()))?;
    let mut gallery: Vec<Entry> = Vec::new();
    let mut save = |file: &str, caption: String, svg: String| -> Result<()> {
        let path = dir.join(file);
        write_atomic(&path, svg.as_bytes())?;
        say!(
            "wrote {}  ({})",
            path.display(),
            caption.replace('\n', ": ")
        );
        gallery.push(Entry {
            file: file.to_string(),
            caption,
        });
        Ok(())
    };

    // 1. Delaunay against the naive O(n³) algorithm on the same random points.
    let random = sample::uniform(120, 2024, 600.0);
    let delaunay_t = delaunay(&random)?;
    let naive_input = naive(&random, EdgeOrder::Input)?;
    let naive_shortest = naive(&random, EdgeOrder::Shortest)?;
    for (file, name, t) in [
        ("delaunay.svg", "Delaunay", &delaunay_t),
        (
            "naive_input_order.svg",
            "naive, pairs in input order",
            &naive_input,
        ),
        (
            "naive_shortest_first.svg",
            "naive, shortest pairs first",
            &naive_shortest,
        ),
    ] {
        let caption = format!("{name}\n{}", summary(&random, t));
        save(file, caption.clone(), picture(&random, t, &caption))?;
    }
    // 2. Lawson flips turn the naive triangulation into the Delaunay one.
    let mut flipped = naive_input.clone();
    let stats = flip_to_delaunay(&random, &mut flipped, None);
    let caption = format!(
        "naive (input order) after {} Lawson flips\n{}",
        stats.flips,
        summary(&random, &flipped)
    );
    save(
        "naive_flipped_to_delaunay.svg",
        caption.clone(),
        picture(&random, &flipped, &caption),
    )?;

    // 3. Face landmarks: the triangulation every face warp starts from.
    let face = parse_points(FACE_LANDMARKS, PointFormat::Text, "face_landmarks_2d.txt")?;
    let face_t = delaunay(&face)?;
    let caption = format!(
        "Delaunay of 468 face landmarks\n{}",
        summary(&face, &face_t)
    );
    save(
        "face_delaunay.svg",
        caption.clone(),
        picture(&face, &face_t, &caption),
    )?;

    // 4. A co-circular worst case: an exact grid, handled by exact predicates.
    let grid = sample::grid(400, 0.0, 0);
    let grid_t = delaunay(&grid)?;
    let caption = format!(
        "exact 20 × 20 grid (every quad co-circular)\n{}",
        summary(&grid, &grid_t)
    );
    save(
        "grid_delaunay.svg",
        caption.clone(),
        picture(&grid, &grid_t, &caption),
    )?;

    let index = dir.join("index.html");
    write_atomic(&index, index_html(&gallery).as_bytes())?;
    say!(
        "wrote {}  (the gallery: open it in a browser)",
        index.display()
    );
    Ok(())
}

fn summary(points: &[Point2], t: &Triangulation) -> String {
    let q = QualityReport::new(points, t);
    format!(
        "{} triangles, min angle {:.2}°, mean min angle {:.2}°",
        q.triangles, q.min_angle_deg, q.mean_min_angle_deg
    )
}

fn picture(points: &[Point2], t: &Triangulation, title: &str) -> String {
    to_svg(
        points,
        t,
        &SvgOptions {
            width: 640.0,
            color_by_angle: true,
            show_points: true,
            title: Some(title.into()),
        },
    )
}

fn index_html(entries: &[Entry]) -> String {
    let mut s = String::from(
        "<!doctype html>\n<meta charset=\"utf-8\">\n<title>morphkit demo</title>\n\
         <style>body{font-family:sans-serif;max-width:1400px;margin:auto}figure{display:inline-block;margin:8px}\
         img{width:640px;border:1px solid #ccc}</style>\n<h1>morphkit demo</h1>\n\
         <p>Triangulations coloured by each triangle's smallest angle (red 0°, green 60°). \
         The Delaunay triangulation maximises the smallest angle.</p>\n",
    );
    for e in entries {
        let caption = e.caption.replace('\n', ": ");
        let _ = writeln!(
            s,
            "<figure><img src=\"{0}\" alt=\"{1}\"><figcaption>{1}</figcaption></figure>",
            e.file, caption
        );
    }
    s
}
