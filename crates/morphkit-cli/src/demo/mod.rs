//! `morphkit demo`: a gallery of results on built-in data.

use crate::output::write_atomic;
use anyhow::{Context, Result};
use morphkit::geom::Point2;
use morphkit::morph::{frame_times, sequence};
use morphkit::points::{parse_points, PointFormat};
use morphkit::random;
use morphkit::raster::draw::draw_line;
use morphkit::raster::io::{encode_gif, encode_image};
use morphkit::raster::{AnyImage, Image, Interpolation};
use morphkit::render::{Background, DirectedLight, Illumination, RenderOptions};
use morphkit::triangulation::svg::{to_svg, SvgOptions};
use morphkit::triangulation::{
    delaunay, flip_to_delaunay, naive, EdgeOrder, QualityReport, Triangulation,
};
use morphkit::warp::{
    ControlPoints, MlsKind, MovingLeastSquares, Outside, PiecewiseAffine, ThinPlateSpline,
};
use morphkit::warp::{Method, WarpSettings};
use std::path::PathBuf;

mod cages;
mod faces;
mod ffd;
mod gallery;
use gallery::{index_html, Gallery};
mod fitting;
mod portraits;
mod strips;
use strips::{one_above_another, rgb, rgb_over_white, side_by_side};
mod scene;

/// Write a gallery of results on built-in data (pictures and an index.html).
#[derive(clap::Args)]
#[command(
    after_help = "Examples:\n  morphkit demo            # writes ./morphkit-demo/index.html and the pictures\n  morphkit demo -o gallery"
)]
pub struct Args {
    /// Folder to write the gallery into (created if missing).
    #[arg(short, long, default_value = "morphkit-demo")]
    output: PathBuf,
}

/// The 468 face-mesh landmarks, projected to pixels (see the file's notice).
const FACE_LANDMARKS: &str = include_str!("../../data/face_landmarks_2d.txt");

pub fn run(args: Args) -> Result<()> {
    let dir = &args.output;
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create '{}'", dir.display()))?;
    let mut gallery = Gallery {
        dir: dir.clone(),
        entries: Vec::new(),
    };

    // 1. Delaunay against the naive O(n³) algorithm on the same random points.
    let random = random::uniform(120, 2024, 600.0);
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
        gallery.add(
            file,
            caption.clone(),
            picture(&random, t, &caption).as_bytes(),
        )?;
    }
    // 2. Lawson flips turn the naive triangulation into the Delaunay one.
    let mut flipped = naive_input.clone();
    let stats = flip_to_delaunay(&random, &mut flipped, None);
    let caption = format!(
        "naive (input order) after {} Lawson flips\n{}",
        stats.flips,
        summary(&random, &flipped)
    );
    gallery.add(
        "naive_flipped_to_delaunay.svg",
        caption.clone(),
        picture(&random, &flipped, &caption).as_bytes(),
    )?;

    // 3. Face landmarks: the triangulation every face warp starts from.
    let face = parse_points(FACE_LANDMARKS, PointFormat::Text, "face_landmarks_2d.txt")?;
    let face_t = delaunay(&face)?;
    let caption = format!(
        "Delaunay of 468 face landmarks\n{}",
        summary(&face, &face_t)
    );
    gallery.add(
        "face_delaunay.svg",
        caption.clone(),
        picture(&face, &face_t, &caption).as_bytes(),
    )?;

    // 4. A co-circular worst case: an exact grid, handled by exact predicates.
    let grid = random::grid(400, 0.0, 0);
    let grid_t = delaunay(&grid)?;
    let caption = format!(
        "exact 20 × 20 grid (every quad co-circular)\n{}",
        summary(&grid, &grid_t)
    );
    gallery.add(
        "grid_delaunay.svg",
        caption.clone(),
        picture(&grid, &grid_t, &caption).as_bytes(),
    )?;

    // 5. Warps of a grid image: piecewise affine kinks lines at triangle edges, the thin-plate
    //    spline bends them smoothly.
    let (grid_image, src, dst) = warp_scene();
    let cp = ControlPoints::new(
        &src,
        &dst,
        grid_image.width,
        grid_image.height,
        Outside::Anchor,
        3,
    )?;
    let affine = PiecewiseAffine::new(cp.clone())?;
    let affine_out = affine.warp(&grid_image, Interpolation::Bilinear, false);
    let (tps_out, deviation) =
        ThinPlateSpline::new(&cp, 0.0)?.warp(&grid_image, Interpolation::Bilinear, 0.05);
    let mut overlay = affine_out.clone();
    for (a, b) in affine.triangulation.edges() {
        draw_line(
            &mut overlay,
            cp.dst[a as usize],
            cp.dst[b as usize],
            &[230.0, 40.0, 40.0],
        );
    }
    let (mls_out, _) = MovingLeastSquares::new(&cp, MlsKind::Rigid)?.warp(
        &grid_image,
        Interpolation::Bilinear,
        0.05,
    );
    let strip = side_by_side(&[&grid_image, &overlay, &affine_out, &tps_out, &mls_out]);
    let file = "warp_affine_vs_tps.png";
    let caption = format!(
        "a grid warped by {} control points: input | piecewise affine with its triangulation | piecewise affine (kinks at triangle edges) | thin-plate spline (smooth; within {deviation:.3} px of the exact spline) | moving least squares, rigid",
        src.len()
    );
    gallery.add(
        file,
        caption,
        &encode_image(&AnyImage::U8(strip), file.as_ref())?,
    )?;

    // 6. A morph between the grid and its warped, recoloured copy.
    let mut target = tps_out.clone();
    for px in target.data.chunks_exact_mut(3) {
        let (r, g, b) = (px[0], px[1], px[2]);
        (px[0], px[1], px[2]) = (255 - b / 2, g, 255 - r / 3); // a different palette
    }
    let frames = morph_frames(
        [&AnyImage::U8(grid_image.clone()), &AnyImage::U8(target)],
        [&src, &dst],
        16,
        Method::ThinPlateSpline {
            regularization: 0.0,
        },
    )?;
    let file = "morph.gif";
    let caption = "a morph from the grid to its warped, recoloured copy: points interpolated, both images warped (thin-plate spline) and cross-dissolved, 16 frames".to_string();
    gallery.add(file, caption, &encode_gif(&frames, 90, file)?)?;

    // 7. Free-form deformation of the grid image by a 2D lattice.
    let (pictures, caption) = ffd::image_ffd(&grid_image)?;
    let strip = side_by_side(&pictures.iter().collect::<Vec<_>>());
    let file = "ffd_image.png";
    gallery.add(
        file,
        caption,
        &encode_image(&AnyImage::U8(strip), file.as_ref())?,
    )?;

    // 8. Free-form deformation of a mesh, coloured by det J.
    let (pictures, caption) = ffd::mesh_ffd()?;
    let strip = side_by_side(&pictures.iter().collect::<Vec<_>>());
    let file = "ffd_mesh.png";
    gallery.add(
        file,
        caption,
        &encode_image(&AnyImage::U8(strip), file.as_ref())?,
    )?;

    // 9. Deformation handles: a mesh in a box cage (mean value and Green coordinates), and
    // an image cage warp.
    for (file, (pictures, caption)) in [
        ("cage_mesh.png", cages::mesh_cage()?),
        ("cage_image.png", cages::image_cage(&grid_image)?),
    ] {
        let strip = side_by_side(&pictures.iter().collect::<Vec<_>>());
        gallery.add(
            file,
            caption,
            &encode_image(&AnyImage::U8(strip), file.as_ref())?,
        )?;
    }

    // 10. The morphable face model: sampled faces, attribute strips, poses and lights.
    let (pictures, model, smile) = faces::faces()?;
    for picture in pictures {
        let rows: Vec<Image<u8>> = picture
            .rows
            .iter()
            .map(|row| side_by_side(&row.iter().collect::<Vec<_>>()))
            .collect();
        let grid = one_above_another(&rows.iter().collect::<Vec<_>>());
        gallery.add(
            picture.file,
            picture.caption,
            &encode_image(&AnyImage::U8(grid), picture.file.as_ref())?,
        )?;
    }

    // 11. Two portraits: face landmarks found automatically, then morphed.
    let (landmarked, frames) = portraits::portraits()?;
    gallery.add(
        "portraits_landmarks.png",
        "two public-domain portraits with the 468 face landmarks morphkit found in them (BlazeFace detection and MediaPipe's face mesh, run in pure Rust)".to_string(),
        &encode_image(&AnyImage::U8(landmarked), "portraits_landmarks.png".as_ref())?,
    )?;
    let file = "portraits_morph.gif";
    gallery.add(
        file,
        "the morph between them with no hand-placed point: the landmarks found, the faces aligned by their eyes, the piecewise affine warp and cross-dissolve, 24 frames".to_string(),
        &encode_gif(&frames, 90, file)?,
    )?;

    // 12. The face model fitted to a portrait, and the face drawn anew in it.
    let (pictures, caption) = fitting::fitting(&model, &smile)?;
    let strip = side_by_side(&pictures.iter().collect::<Vec<_>>());
    let file = "portrait_fit.png";
    gallery.add(
        file,
        caption,
        &encode_image(&AnyImage::U8(strip), file.as_ref())?,
    )?;

    let index = dir.join("index.html");
    write_atomic(&index, index_html(&gallery.entries).as_bytes())?;
    say!(
        "wrote {}  (the gallery: open it in a browser)",
        index.display()
    );
    Ok(())
}

/// The `n` frames of a morph between two images with their points, in memory (the demo's
/// GIFs are small).
fn morph_frames(
    images: [&AnyImage; 2],
    points: [&[Point2]; 2],
    n: usize,
    method: Method,
) -> Result<Vec<AnyImage>> {
    let mut frames = Vec::new();
    sequence(
        images[0],
        images[1],
        points[0],
        points[1],
        &frame_times(n),
        method,
        &WarpSettings::default(),
        &mut |_, frame| {
            frames.push(frame);
            Ok::<(), anyhow::Error>(())
        },
        &morphkit::progress::silent,
    )?;
    Ok(frames)
}

/// A white image with a black grid and two colour bands, and control points that push the
/// middle up and twist the right side.
fn warp_scene() -> (Image<u8>, Vec<Point2>, Vec<Point2>) {
    let (w, h) = (480usize, 360usize);
    let mut img = Image::<u8>::new(w, h, 3);
    img.data.iter_mut().for_each(|v| *v = 255);
    for k in (12..w).step_by(24) {
        draw_line(
            &mut img,
            Point2::new(k as f64, 0.0),
            Point2::new(k as f64, h as f64),
            &[30.0, 30.0, 30.0],
        );
    }
    for k in (12..h).step_by(24) {
        draw_line(
            &mut img,
            Point2::new(0.0, k as f64),
            Point2::new(w as f64, k as f64),
            &[30.0, 30.0, 30.0],
        );
    }
    for d in 0..6 {
        let o = d as f64;
        draw_line(
            &mut img,
            Point2::new(0.0, 60.0 + o),
            Point2::new(w as f64, 300.0 + o),
            &[30.0, 90.0, 220.0],
        );
        draw_line(
            &mut img,
            Point2::new(0.0, 300.0 + o),
            Point2::new(w as f64, 60.0 + o),
            &[220.0, 120.0, 20.0],
        );
    }
    let src: Vec<Point2> = [
        (120.0, 90.0),
        (240.0, 90.0),
        (360.0, 90.0),
        (120.0, 180.0),
        (240.0, 180.0),
        (360.0, 180.0),
        (120.0, 270.0),
        (240.0, 270.0),
        (360.0, 270.0),
    ]
    .map(|(x, y)| Point2::new(x, y))
    .to_vec();
    let moves = [
        (0.0, 0.0),
        (0.0, -20.0),
        (10.0, 0.0),
        (0.0, 0.0),
        (0.0, -40.0),
        (25.0, 15.0),
        (0.0, 0.0),
        (0.0, -20.0),
        (-10.0, 25.0),
    ];
    let dst = src
        .iter()
        .zip(moves)
        .map(|(p, (dx, dy))| Point2::new(p.x + dx, p.y + dy))
        .collect();
    (img, src, dst)
}

/// The demo's rendering: 2 × 2 supersampled, white background, cast shadows.
fn picture_options(width: usize, height: usize) -> RenderOptions {
    RenderOptions {
        width,
        height,
        supersample: 2,
        background: Background::Color([1.0; 3]),
        shadows: true,
        ..RenderOptions::default()
    }
}

/// Ambient light and one key light (direction towards the light, camera coordinates) with a
/// little Phong specular.
fn key_light(
    ambient: f32,
    direction: [f64; 3],
    intensity: f32,
    specular: f32,
    shininess: f32,
) -> Illumination {
    Illumination {
        ambient: [ambient; 3],
        lights: vec![DirectedLight {
            direction,
            intensity: [intensity; 3],
        }],
        specular,
        shininess,
        ..Illumination::default()
    }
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
