//! `morphkit warp`: move the content at source control points to destination points.

use crate::failure::bad_input;
use crate::output::{check_not_input, write_atomic};
use anyhow::{Context, Result};
use clap::ValueEnum;
use morphkit::points::read_points;
use morphkit::raster::draw::draw_line;
use morphkit::raster::io::{encode_image, output_format, read_image};
use morphkit::raster::{AnyImage, Image, Interpolation, Sample};
use morphkit::warp::{
    ControlPoints, MlsKind, MovingLeastSquares, Outside, PiecewiseAffine, ThinPlateSpline,
    WarpWarning,
};
use std::path::PathBuf;
use std::time::Instant;

/// Warp an image so that the content at each source point ends up at its destination point.
#[derive(clap::Args)]
#[command(after_help = "Examples:
  morphkit warp face.png --from face.pts --to smile.pts -o smile.png
  morphkit warp face.png --from a.csv --to b.csv --interp bicubic --outside transparent -o out.png --overlay debug.png

--method affine triangulates the destination points (Delaunay) and maps each triangle
affinely onto its source triangle; it kinks straight lines at triangle edges. --method tps is
smooth everywhere (a thin-plate spline); --method mls-affine|mls-similarity|mls-rigid are
Schaefer et al.'s moving least squares warps. Both are evaluated within --tolerance of the
exact map. Point files as for `triangulate`: .pts,
.txt/.csv, .json, in pixels (x right, y down, the top-left pixel's centre at (0, 0)); both
files list the same points in the same order.")]
pub struct Args {
    /// Input image (PNG, JPEG, TIFF, WebP, GIF, BMP, PNM, TGA; 8 or 16 bit; grey, RGB, RGBA).
    image: PathBuf,
    /// Source control points: where content is in the input.
    #[arg(long = "from", value_name = "SRC_POINTS")]
    from: PathBuf,
    /// Destination control points: where that content goes.
    #[arg(long = "to", value_name = "DST_POINTS")]
    to: PathBuf,
    /// Warp method.
    #[arg(long, value_enum, default_value_t = Method::Affine)]
    method: Method,
    /// Interpolation of the input.
    #[arg(long, value_enum, default_value_t = Interp::Bilinear)]
    interp: Interp,
    /// Outside the destination points' hull: fixed anchors on the image frame, or transparent.
    #[arg(long, value_enum, default_value_t = OutsideArg::Anchor)]
    outside: OutsideArg,
    /// For --method tps and mls-*: the largest allowed deviation (pixels) of the fast
    /// evaluation from the exact map.
    #[arg(long, default_value_t = 0.05, value_name = "PX")]
    tolerance: f64,
    /// For --method tps: smoothing λ ≥ 0 (0 interpolates the control points exactly).
    #[arg(long, default_value_t = 0.0)]
    regularization: f64,
    /// Anti-alias where the warp shrinks the image: supersample each pixel over its
    /// footprint, by the local scale of the map (each triangle's, for piecewise affine).
    #[arg(long)]
    antialias: bool,
    /// Also write the output with the destination triangulation drawn on it.
    #[arg(long, value_name = "OUT2")]
    overlay: Option<PathBuf>,
    /// Print the time taken.
    #[arg(long)]
    stats: bool,
    /// Output image; the format follows the extension.
    #[arg(short, long, value_name = "OUT")]
    output: PathBuf,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Method {
    /// Piecewise affine over the Delaunay triangulation of the destination points.
    Affine,
    /// Thin-plate spline (Bookstein 1989): smooth, exact at the control points.
    Tps,
    /// Moving least squares, affine (Schaefer, McPhail & Warren 2006).
    MlsAffine,
    /// Moving least squares, similarity.
    MlsSimilarity,
    /// Moving least squares, as-rigid-as-possible.
    MlsRigid,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Interp {
    Nearest,
    Bilinear,
    Bicubic,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum OutsideArg {
    /// The image corners and edge midpoints stay fixed; the whole image warps.
    Anchor,
    /// Pixels outside the hull of the destination points are transparent (black without alpha).
    Transparent,
}

pub fn run(args: Args) -> Result<()> {
    let inputs = [args.image.as_path(), args.from.as_path(), args.to.as_path()];
    for out in std::iter::once(&args.output).chain(&args.overlay) {
        check_not_input(out, &inputs)?;
        output_format(out).map_err(|e| bad_input(format!("output: {e}")))?;
    }
    let image = read_image(&args.image)?;
    let src = read_points(&args.from)?;
    let dst = read_points(&args.to)?;
    let (w, h) = image.size();
    let outside = match args.outside {
        OutsideArg::Anchor => Outside::Anchor,
        OutsideArg::Transparent => Outside::Transparent,
    };
    let names = format!("{} → {}", args.from.display(), args.to.display());
    let points = ControlPoints::new(&src, &dst, w, h, outside, 3).with_context(|| names.clone())?;
    if !(args.tolerance > 0.0 && args.tolerance.is_finite()) {
        return Err(bad_input(format!(
            "--tolerance {}: expected a positive number of pixels",
            args.tolerance
        )));
    }
    if !(args.regularization >= 0.0 && args.regularization.is_finite()) {
        return Err(bad_input(format!(
            "--regularization {}: expected a number ≥ 0",
            args.regularization
        )));
    }
    let interpolation = match args.interp {
        Interp::Nearest => Interpolation::Nearest,
        Interp::Bilinear => Interpolation::Bilinear,
        Interp::Bicubic => Interpolation::Bicubic,
    };
    let transparent = outside == Outside::Transparent;
    let start = Instant::now();
    // The destination triangulation: the affine warp's own, or for the overlay.
    let affine = PiecewiseAffine::new(points.clone());
    let mut deviation = None;
    let out = match args.method {
        Method::Affine => {
            let mut warp = affine.clone().with_context(|| names.clone())?;
            warp.antialias = args.antialias;
            report_warnings(warp.warnings(), warp.points.user, &args);
            match &image {
                AnyImage::U8(img) => AnyImage::U8(warp.warp(img, interpolation, transparent)),
                AnyImage::U16(img) => AnyImage::U16(warp.warp(img, interpolation, transparent)),
            }
        }
        Method::Tps | Method::MlsAffine | Method::MlsSimilarity | Method::MlsRigid => {
            report_warnings(&points.warnings, points.user, &args);
            let mut map = SmoothMap::new(args.method, &points, args.regularization)
                .with_context(|| names.clone())?;
            map.set_antialias(args.antialias);
            let (out, bound) = match &image {
                AnyImage::U8(img) => {
                    let (o, b) = map.warp(img, interpolation, args.tolerance);
                    (AnyImage::U8(o), b)
                }
                AnyImage::U16(img) => {
                    let (o, b) = map.warp(img, interpolation, args.tolerance);
                    (AnyImage::U16(o), b)
                }
            };
            deviation = Some(bound);
            out
        }
    };
    let elapsed = start.elapsed();
    write_atomic(&args.output, &encode_image(&out, &args.output)?)?;
    if let Some(path) = &args.overlay {
        let warp = affine.with_context(|| {
            format!("--overlay draws the triangulation of {}", args.to.display())
        })?;
        let drawn = match out {
            AnyImage::U8(img) => AnyImage::U8(overlay(img, &warp)),
            AnyImage::U16(img) => AnyImage::U16(overlay(img, &warp)),
        };
        write_atomic(path, &encode_image(&drawn, path)?)?;
    }
    if args.stats {
        say!(
            "{} × {} pixels, {} control points, {:.1} ms",
            w,
            h,
            points.src.len(),
            elapsed.as_secs_f64() * 1e3
        );
        if let Some(bound) = deviation {
            say!("largest deviation from the exact map at the check points: {bound:.4} px");
        }
    }
    Ok(())
}

/// The warps whose map costs O(n) per point, evaluated within a tolerance.
enum SmoothMap {
    Tps(ThinPlateSpline),
    Mls(MovingLeastSquares),
}

impl SmoothMap {
    fn new(
        method: Method,
        points: &ControlPoints,
        regularization: f64,
    ) -> Result<Self, morphkit::warp::WarpError> {
        let mls = |kind| MovingLeastSquares::new(points, kind).map(SmoothMap::Mls);
        match method {
            Method::MlsAffine => mls(MlsKind::Affine),
            Method::MlsSimilarity => mls(MlsKind::Similarity),
            Method::MlsRigid => mls(MlsKind::Rigid),
            _ => ThinPlateSpline::new(points, regularization).map(SmoothMap::Tps),
        }
    }

    fn set_antialias(&mut self, on: bool) {
        match self {
            SmoothMap::Tps(t) => t.antialias = on,
            SmoothMap::Mls(m) => m.antialias = on,
        }
    }

    fn warp<T: Sample>(
        &self,
        img: &Image<T>,
        interpolation: Interpolation,
        tolerance: f64,
    ) -> (Image<T>, f64) {
        match self {
            SmoothMap::Tps(t) => t.warp(img, interpolation, tolerance),
            SmoothMap::Mls(m) => m.warp(img, interpolation, tolerance),
        }
    }
}

/// The warped image with the destination triangulation drawn in yellow, user points' edges
/// and anchor edges alike.
fn overlay<T: Sample>(mut img: Image<T>, warp: &PiecewiseAffine) -> Image<T> {
    let colour = [T::MAX, T::MAX * 0.85, 0.0, T::MAX];
    let dst = &warp.points.dst;
    for (a, b) in warp.triangulation.edges() {
        draw_line(&mut img, dst[a as usize], dst[b as usize], &colour);
    }
    img
}

fn point_name(index: u32, user: usize) -> String {
    if (index as usize) < user {
        index.to_string()
    } else {
        format!("anchor {}", index as usize - user)
    }
}

fn report_warnings(warnings: &[WarpWarning], user: usize, args: &Args) {
    const SHOWN: usize = 10;
    for (shown, w) in warnings.iter().enumerate() {
        if shown == SHOWN {
            eprintln!("warning: … and {} more warnings", warnings.len() - SHOWN);
            break;
        }
        match w {
            WarpWarning::FoldOver { triangle } => eprintln!(
                "warning: fold-over: destination triangle ({}, {}, {}) has the opposite orientation in the source points ({}); the image folds over itself there",
                point_name(triangle[0], user),
                point_name(triangle[1], user),
                point_name(triangle[2], user),
                args.from.display()
            ),
            WarpWarning::OutsideImage { what, index, x, y } => {
                let file = if *what == "source" { &args.from } else { &args.to };
                eprintln!("warning: {}: {what} point {index} ({x}, {y}) is outside the image", file.display());
            }
        }
    }
}
