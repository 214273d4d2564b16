//! `morphkit triangulate`: triangulate a point file, write JSON and/or SVG.

use crate::failure::bad_input;
use crate::output::{check_output, kind_of, write_atomic, Kind};
use anyhow::{Context, Result};
use clap::ValueEnum;
use morphkit::geom::Point2;
use morphkit::points::read_points;
use morphkit::triangulation::svg::{to_svg, SvgOptions};
use morphkit::triangulation::validate::non_delaunay_edges;
use morphkit::triangulation::{
    delaunay, file, flip_to_delaunay, naive, EdgeOrder, QualityReport, Triangulation,
};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Triangulate a point set: Delaunay, the naive O(n³) algorithm, or Lawson flips.
#[derive(clap::Args)]
#[command(after_help = "Examples:
  morphkit triangulate examples/data/grace_hopper_468.pts --stats --color-by-angle -o face.svg -o face.json
  morphkit triangulate examples/data/points.csv --method naive --order shortest -o naive.json -o naive.svg
  morphkit triangulate naive.json --method flip --stats -o delaunay.svg   # flips naive.json's own triangles

Point files: .pts (ibug), .txt/.csv (\"x y\" or \"x,y\" a line), .json ([[x, y], …]).
Coordinates are pixels, x right, y down. In OUT.json each triangle [a, b, c] has a positive
orientation determinant (b − a) × (c − a) on the coordinates as given.")]
pub struct Args {
    /// Point file (.pts, .txt, .csv or .json). With --method flip, a triangulation JSON's own
    /// triangles are flipped.
    points: PathBuf,
    /// Triangulation algorithm.
    #[arg(long, value_enum, default_value_t = Method::Delaunay)]
    method: Method,
    /// Pair order of the naive algorithm (also the start of --method flip).
    #[arg(long, value_enum, default_value_t = Order::Input)]
    order: Order,
    /// Print the triangle, vertex and hull counts, the smallest, mean smallest and largest
    /// angle (degrees), the flips (--method flip), the edges that are not locally Delaunay, a
    /// histogram of the triangles' smallest angles and the time.
    #[arg(long)]
    stats: bool,
    /// In SVG output, fill each triangle by its minimum angle.
    #[arg(long)]
    color_by_angle: bool,
    /// Output file, .json or .svg; repeat for both.
    #[arg(short, long = "output", required = true, value_name = "OUT")]
    outputs: Vec<PathBuf>,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Method {
    /// Delaunay triangulation (exact, O(n log n)).
    Delaunay,
    /// The lecture's O(n³) algorithm: keep an edge if it crosses no earlier edge.
    Naive,
    /// Lawson's edge flips from the naive triangulation (or the input's triangles) to Delaunay.
    Flip,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Order {
    /// Pairs (i, j) in input order.
    Input,
    /// Shortest pairs first.
    Shortest,
}

pub fn run(args: Args) -> Result<()> {
    let kinds = args
        .outputs
        .iter()
        .map(|o| {
            check_output(o, &[&args.points])?;
            kind_of(o, &[Kind::Json, Kind::Svg])
        })
        .collect::<Result<Vec<_>>>()?;
    let points = read_points(&args.points)?;
    let name = args.points.display().to_string();
    let order = match args.order {
        Order::Input => EdgeOrder::Input,
        Order::Shortest => EdgeOrder::Shortest,
    };
    if args.method != Method::Delaunay && points.len() > 5000 {
        eprintln!(
            "warning: {name}: the naive algorithm is O(n³); {} points will take a long time",
            points.len()
        );
    }
    let start = Instant::now();
    let mut flips = None;
    let t = match args.method {
        Method::Delaunay => delaunay(&points).with_context(|| name.clone())?,
        Method::Naive => naive(&points, order).with_context(|| name.clone())?,
        Method::Flip => {
            let mut t = start_of_flip(&args.points, &points, order)?;
            flips = Some(flip_to_delaunay(&points, &mut t, None).flips);
            t
        }
    };
    let elapsed = start.elapsed();
    report_duplicates(&name, &t);
    for (path, kind) in args.outputs.iter().zip(kinds) {
        let text = match kind {
            Kind::Json => file::to_json(&points, &t),
            Kind::Svg => to_svg(
                &points,
                &t,
                &SvgOptions {
                    color_by_angle: args.color_by_angle,
                    ..Default::default()
                },
            ),
        };
        write_atomic(path, text.as_bytes())?;
    }
    if args.stats {
        print_stats(&points, &t, flips, elapsed.as_secs_f64());
    }
    Ok(())
}

/// The triangulation that --method flip starts from: the input's own triangles when it is a
/// triangulation JSON (it has a "triangles" array), else the naive one.
fn start_of_flip(path: &Path, points: &[Point2], order: EdgeOrder) -> Result<Triangulation> {
    let name = path.display().to_string();
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"))
    {
        let text = std::fs::read_to_string(path)
            .map_err(|e| bad_input(format!("{name}: cannot read: {e}")))?;
        let value: serde_json::Value = serde_json::from_str(&text)
            .map_err(|e| bad_input(format!("{name}: invalid JSON: {e}")))?;
        if value.get("triangles").is_some() {
            let t = file::triangles_from_value(&value, points).with_context(|| name.clone())?;
            morphkit::triangulation::validate::validate(points, &t).map_err(|e| {
                bad_input(format!(
                    "{name}: the triangles are not a triangulation of the points' convex hull: {e}"
                ))
            })?;
            return Ok(t);
        }
    }
    naive(points, order).with_context(|| name.clone())
}

fn report_duplicates(name: &str, t: &Triangulation) {
    const SHOWN: usize = 10;
    for d in t.duplicates.iter().take(SHOWN) {
        eprintln!(
            "warning: {name}: point {} duplicates point {} and was merged into it",
            d.index, d.first
        );
    }
    if t.duplicates.len() > SHOWN {
        eprintln!(
            "warning: {name}: {} more duplicate points merged",
            t.duplicates.len() - SHOWN
        );
    }
}

fn print_stats(points: &[Point2], t: &Triangulation, flips: Option<usize>, seconds: f64) {
    let q = QualityReport::new(points, t);
    say!("triangles: {}", q.triangles);
    say!(
        "vertices: {} ({} duplicates merged)",
        points.len() - t.duplicates.len(),
        t.duplicates.len()
    );
    say!("hull vertices: {}", t.hull.len());
    say!("min angle: {:.3}°", q.min_angle_deg);
    say!("mean min angle: {:.3}°", q.mean_min_angle_deg);
    say!("max angle: {:.3}°", q.max_angle_deg);
    if let Some(f) = flips {
        say!("flips: {f}");
    }
    say!(
        "non-Delaunay edges: {}",
        non_delaunay_edges(points, t).len()
    );
    let hist: Vec<String> = q
        .min_angle_histogram
        .iter()
        .enumerate()
        .map(|(k, c)| format!("{}-{}°: {c}", 10 * k, 10 * k + 10))
        .collect();
    say!("min-angle histogram: {}", hist.join(", "));
    say!("time: {:.3} ms", seconds * 1e3);
}
