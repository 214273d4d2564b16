//! `morphkit warp`: move the content at source control points to destination points, or
//! deform the image by moving a polygon cage (`--cage`, `--to-cage`).

use crate::failure::bad_input;
use crate::limits::read_image;
use crate::method_arg::Interp;
use crate::output::{check_output, write_atomic};
use anyhow::{Context, Result};
use clap::ValueEnum;
use morphkit::cage::{Cage2, CageOutside, CageWarp, Coordinates2, Green2, MeanValue2};
use morphkit::map_image;
use morphkit::number_text::shown_number;
use morphkit::points::read_points;
use morphkit::raster::digits::{draw_labelled_points, label_scale};
use morphkit::raster::draw::{draw_polygon, overlay_color};
use morphkit::raster::io::{encode_image, output_format};
use morphkit::raster::{Image, Sample};
use morphkit::warp::{
    ControlPointWarp, ControlPoints, Method, Outside, PiecewiseAffine, Warp, WarpSettings,
    WarpWarning,
};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Warp an image so that the content at each source point ends up at its destination point,
/// or deform it by moving a polygon cage.
#[derive(clap::Args)]
#[command(after_help = "Examples:
  morphkit warp examples/data/grace_hopper.jpg --from examples/data/grace_hopper.pts --to examples/data/grace_hopper_smile.pts -o smile.png
  morphkit warp examples/data/grace_hopper.jpg --from examples/data/grace_hopper.pts --to examples/data/grace_hopper_smile.pts \\
      --method tps --interp bicubic --outside transparent -o smile_tps.png --overlay triangles.png
  morphkit warp examples/data/grace_hopper.jpg --from examples/data/grace_hopper.pts --to examples/data/grace_hopper_smile.pts \\
      --method mls-rigid --outside anchor -o smile_pinned.png
  morphkit warp examples/data/grace_hopper.jpg --cage examples/data/grace_hopper_cage.txt \\
      --to-cage examples/data/grace_hopper_cage_bent.txt -o bent.png
  morphkit warp examples/data/grace_hopper.jpg --cage examples/data/grace_hopper_cage.txt \\
      --to-cage examples/data/grace_hopper_cage_bent.txt --coords green --outside keep -o bent_green.png

--method affine triangulates the destination points (Delaunay) and maps each triangle
affinely onto its source triangle; it kinks straight lines at triangle edges, and it pins the
image frame (--outside anchor) so that the whole image warps. --method tps is smooth
everywhere (a thin-plate spline); --method mls-affine|mls-similarity|mls-rigid are Schaefer
et al.'s moving least squares warps. Both are evaluated within --tolerance of the exact map
and are, by default, the plain map through the given points alone (--outside extend, as
scikit-image and OpenCV compute it); --outside anchor adds the frame's corners and edge
midpoints as fixed points. Point files as for `triangulate`: .pts, .txt/.csv, .json, in
pixels (x right, y down, the top-left pixel's centre at (0, 0)); both files list the same
points in the same order.

--cage C.pts --to-cage C2.pts (instead of --from/--to) moves a polygon cage: the vertices of a
simple polygon in order, and the same vertices moved. Every point of the image is written in
the cage's coordinates (--coords mvc: mean value coordinates, defined everywhere; green:
Green coordinates, conformal, defined inside the cage only) and moved with the cage; the
image is drawn through a mesh refined to within --tolerance of the exact map. --outside:
extend (MVC's default) maps the whole image, transparent (Green's default) keeps only the
inside of the cage, keep draws the warped inside over the original image.")]
pub struct Args {
    /// Input image (PNG, JPEG, TIFF, WebP, GIF, BMP, PNM, TGA; 8 or 16 bit; grey, RGB, RGBA).
    image: PathBuf,
    /// Source control points: where content is in the input.
    #[arg(long = "from", value_name = "SRC_POINTS")]
    from: Option<PathBuf>,
    /// Destination control points: where that content goes.
    #[arg(long = "to", value_name = "DST_POINTS")]
    to: Option<PathBuf>,
    /// Warp method for control points [default: affine].
    #[arg(long, value_parser = crate::method_arg::parser())]
    method: Option<String>,
    /// A polygon cage (its vertices in order, a point file), instead of control points.
    #[arg(long, value_name = "CAGE_POINTS")]
    cage: Option<PathBuf>,
    /// The cage moved: the same vertices in the same order.
    #[arg(long = "to-cage", value_name = "CAGE_POINTS")]
    to_cage: Option<PathBuf>,
    /// Cage coordinates (with --cage) [default: mvc].
    #[arg(long, value_enum)]
    coords: Option<CoordsArg>,
    /// Interpolation of the input.
    #[arg(long, value_enum, default_value_t = Interp::Bilinear)]
    interp: Interp,
    /// Outside the destination points' hull: anchor pins the image frame (the default of
    /// --method affine), extend is the smooth warp through the given points alone (the
    /// default of tps and mls-*), transparent clears every pixel outside the hull. Outside
    /// the cage: extend, transparent or keep (default extend for mvc, transparent for green).
    #[arg(long, value_enum)]
    outside: Option<OutsideArg>,
    /// For --method tps and mls-* and for cages: the largest allowed deviation (pixels) of
    /// the fast evaluation from the exact map.
    #[arg(long, default_value_t = 0.05, value_name = "PX")]
    tolerance: f64,
    /// For --method tps: smoothing λ ≥ 0, dimensionless (the spline misses each point by λ
    /// times its weight, on the points scaled to a unit box, so a λ smooths alike at any image
    /// size); 0 interpolates the control points exactly.
    #[arg(long, default_value_t = 0.0, value_name = "λ")]
    regularization: f64,
    /// Anti-alias where the warp shrinks the image: supersample each pixel over its
    /// footprint, by the local scale of the map (each triangle's, for piecewise affine).
    #[arg(long)]
    antialias: bool,
    /// Also write the output with the destination triangulation and the destination points
    /// with their indices (or the deformed cage and its vertex indices) drawn on it.
    #[arg(long, value_name = "OUT2")]
    overlay: Option<PathBuf>,
    /// Print the image size, the number of control points and the time taken; for the
    /// smooth warps and cages also the largest deviation from the exact map measured.
    #[arg(long)]
    stats: bool,
    /// Output image; the format follows the extension.
    #[arg(short, long, value_name = "OUT")]
    output: PathBuf,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum OutsideArg {
    /// Control points: the image corners and edge midpoints are added as fixed points; the
    /// whole image warps and its frame stays in place.
    Anchor,
    /// Pixels outside the hull of the destination points, or outside the warped cage, are
    /// transparent (black without alpha).
    Transparent,
    /// Cages: the warped inside of the cage is drawn over the original image.
    Keep,
    /// The map extends over the whole image: the smooth warps (tps, mls-*) through the given
    /// points alone; cages with --coords mvc through the coordinates.
    Extend,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum CoordsArg {
    /// Mean value coordinates (Floater; Hormann & Floater): interpolating, defined everywhere.
    Mvc,
    /// Green coordinates (Lipman, Levin & Cohen-Or): conformal, defined inside the cage.
    Green,
}

/// Which of the two modes the flags ask for.
enum Mode<'a> {
    Points {
        from: &'a PathBuf,
        to: &'a PathBuf,
    },
    Cage {
        rest: &'a PathBuf,
        moved: &'a PathBuf,
    },
}

fn mode(args: &Args) -> Result<Mode<'_>> {
    let points = args.from.is_some() || args.to.is_some();
    let cage = args.cage.is_some() || args.to_cage.is_some();
    if points && cage {
        return Err(bad_input(
            "--from/--to (control points) and --cage/--to-cage (a cage) are two different warps; give one pair, not both",
        ));
    }
    if cage {
        if args.method.is_some() {
            return Err(bad_input(
                "--method chooses a control-point warp; with --cage use --coords mvc|green",
            ));
        }
        return match (&args.cage, &args.to_cage) {
            (Some(rest), Some(moved)) => Ok(Mode::Cage { rest, moved }),
            (Some(_), None) => Err(bad_input("--cage needs --to-cage: the cage moved")),
            _ => Err(bad_input("--to-cage needs --cage: the cage at rest")),
        };
    }
    if args.coords.is_some() {
        return Err(bad_input(
            "--coords chooses cage coordinates; it needs --cage and --to-cage",
        ));
    }
    match (&args.from, &args.to) {
        (Some(from), Some(to)) => Ok(Mode::Points { from, to }),
        (Some(_), None) => Err(bad_input("--from needs --to: the destination points")),
        (None, Some(_)) => Err(bad_input("--to needs --from: the source points")),
        (None, None) => Err(bad_input(
            "give --from and --to (control points) or --cage and --to-cage (a polygon cage)",
        )),
    }
}

pub fn run(args: Args) -> Result<()> {
    let (from, to) = match mode(&args)? {
        Mode::Points { from, to } => (from, to),
        Mode::Cage { rest, moved } => return run_cage(&args, rest, moved),
    };
    let inputs = [args.image.as_path(), from.as_path(), to.as_path()];
    for out in std::iter::once(&args.output).chain(&args.overlay) {
        check_output(out, &inputs)?;
        output_format(out).map_err(|e| bad_input(format!("output: {e}")))?;
    }
    let image = read_image(&args.image)?;
    let src = read_points(from)?;
    let dst = read_points(to)?;
    let (w, h) = image.size();
    let method = crate::method_arg::method(args.method.as_deref(), args.regularization);
    let outside = match args.outside {
        None => method.default_outside(),
        Some(OutsideArg::Anchor) => Outside::Anchor,
        Some(OutsideArg::Transparent) => Outside::Transparent,
        Some(OutsideArg::Extend) if method != Method::PiecewiseAffine => Outside::Extend,
        Some(OutsideArg::Extend) => {
            return Err(bad_input(
                "--outside extend: the piecewise affine warp has no map outside the destination points' hull; use --outside anchor (its default) or transparent, or a smooth --method (tps, mls-affine, mls-similarity, mls-rigid)",
            ))
        }
        Some(OutsideArg::Keep) => {
            return Err(bad_input(
                "--outside keep: for control points, expected anchor, extend (smooth methods) or transparent (keep is for --cage)",
            ))
        }
    };
    let names = format!("{} → {}", from.display(), to.display());
    let points = ControlPoints::new(&src, &dst, w, h, outside, 3).with_context(|| names.clone())?;
    check_tolerance(args.tolerance)?;
    if !(args.regularization >= 0.0 && args.regularization.is_finite()) {
        return Err(bad_input(format!(
            "--regularization {}: expected a number ≥ 0",
            shown_number(args.regularization)
        )));
    }
    let settings = WarpSettings {
        interpolation: args.interp.interpolation(),
        antialias: args.antialias,
        tolerance: args.tolerance,
        add_alpha: outside == Outside::Transparent,
    };
    let start = Instant::now();
    let warp = method.prepare(&points).with_context(|| names.clone())?;
    report_warnings(warp.warnings(&points), points.user, from, to);
    let (out, deviation) = warp.warp_any(&image, &settings);
    let elapsed = start.elapsed();
    write_atomic(&args.output, &encode_image(&out, &args.output)?)?;
    if let Some(path) = &args.overlay {
        // The destination triangulation: the affine warp's own, else made for the picture.
        let affine = match warp {
            ControlPointWarp::PiecewiseAffine(w) => w,
            _ => PiecewiseAffine::new(points.clone()).with_context(|| {
                format!("--overlay draws the triangulation of {}", to.display())
            })?,
        };
        let mut drawn = out;
        let user = &points.dst[..points.user];
        map_image!(&mut drawn, img => {
            affine.draw_triangulation(img);
            label_points(img, user);
        }; plain);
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
        if method != Method::PiecewiseAffine {
            say!("largest deviation from the exact map at the check points: {deviation:.4} px");
        }
    }
    Ok(())
}

fn check_tolerance(tolerance: f64) -> Result<()> {
    if tolerance > 0.0 && tolerance.is_finite() {
        Ok(())
    } else {
        Err(bad_input(format!(
            "--tolerance {}: expected a positive number of pixels",
            shown_number(tolerance)
        )))
    }
}

/// `morphkit warp IMAGE --cage C.pts --to-cage C2.pts`.
fn run_cage(args: &Args, rest_path: &PathBuf, moved_path: &PathBuf) -> Result<()> {
    let inputs = [
        args.image.as_path(),
        rest_path.as_path(),
        moved_path.as_path(),
    ];
    for out in std::iter::once(&args.output).chain(&args.overlay) {
        check_output(out, &inputs)?;
        output_format(out).map_err(|e| bad_input(format!("output: {e}")))?;
    }
    check_tolerance(args.tolerance)?;
    let green = args.coords == Some(CoordsArg::Green);
    let outside = match args.outside {
        None if green => CageOutside::Transparent,
        None | Some(OutsideArg::Extend) if !green => CageOutside::Extend,
        Some(OutsideArg::Transparent) => CageOutside::Transparent,
        Some(OutsideArg::Keep) => CageOutside::Keep,
        Some(OutsideArg::Extend) => {
            return Err(bad_input(
                "--outside extend: Green coordinates are defined only inside the cage; use --outside transparent or keep, or --coords mvc",
            ))
        }
        Some(OutsideArg::Anchor) | None => {
            return Err(bad_input(
                "--outside anchor is for control points; for a cage, expected extend (mvc only), transparent or keep",
            ))
        }
    };
    let image = read_image(&args.image)?;
    let rest = Cage2 {
        vertices: read_points(rest_path)?,
    };
    let moved = read_points(moved_path)?;
    let name = |p: &PathBuf| p.display().to_string();
    let coords: Box<dyn Coordinates2> = if green {
        Box::new(Green2::new(&rest).with_context(|| name(rest_path))?)
    } else {
        Box::new(MeanValue2::new(&rest).with_context(|| name(rest_path))?)
    };
    if moved.len() != rest.vertices.len() {
        return Err(bad_input(format!(
            "{}: {} points but the cage {} has {}; expected the same vertices in the same order",
            name(moved_path),
            moved.len(),
            name(rest_path),
            rest.vertices.len()
        )));
    }
    let (w, h) = image.size();
    let start = Instant::now();
    let warp = CageWarp::new(coords.as_ref(), &moved, w, h, outside, args.tolerance)
        .with_context(|| format!("{} → {}", name(rest_path), name(moved_path)))?;
    if warp.fold_overs > 0 {
        eprintln!(
            "warning: fold-over: {} of {} mesh triangles are turned over by the deformed cage {}; the image folds over itself there",
            warp.fold_overs,
            warp.triangles.len(),
            name(moved_path)
        );
    }
    if warp.max_deviation > args.tolerance {
        let why = if warp.budget_reached {
            format!(
                ": the refinement stopped at its budget of mesh triangles ({} drawn; is a vertex of {} far away?)",
                warp.triangles.len(),
                name(moved_path)
            )
        } else {
            String::new()
        };
        eprintln!(
            "warning: the warped image is within {} px of the exact map, not within --tolerance {} px{why}",
            if warp.max_deviation < 1e6 {
                format!("{:.3}", warp.max_deviation)
            } else {
                format!("{:.3e}", warp.max_deviation)
            },
            shown_number(args.tolerance)
        );
    }
    let settings = WarpSettings {
        interpolation: args.interp.interpolation(),
        antialias: args.antialias,
        tolerance: args.tolerance,
        add_alpha: true,
    };
    let (out, _) = warp.warp_any(&image, &settings);
    let elapsed = start.elapsed();
    write_atomic(&args.output, &encode_image(&out, &args.output)?)?;
    if let Some(path) = &args.overlay {
        let mut drawn = out;
        map_image!(&mut drawn, img => {
            draw_polygon(img, &moved, &overlay_color_of(img));
            label_points(img, &moved);
        }; plain);
        write_atomic(path, &encode_image(&drawn, path)?)?;
    }
    if args.stats {
        say!(
            "{} × {} pixels, {}-vertex cage, {} mesh triangles, {:.1} ms",
            w,
            h,
            moved.len(),
            warp.triangles.len(),
            elapsed.as_secs_f64() * 1e3
        );
        say!(
            "largest deviation from the exact map at the check points: {:.4} px",
            warp.max_deviation
        );
    }
    Ok(())
}

/// Marks `points` on `img` with their indices (the overlay colour, outlined in black).
fn label_points<T: Sample>(img: &mut Image<T>, points: &[morphkit::geom::Point2]) {
    let scale = label_scale(img.width, img.height);
    draw_labelled_points(
        img,
        points,
        scale,
        &overlay_color::<T>(),
        &[0.0, 0.0, 0.0, T::MAX],
    );
}

/// The overlay colour in the sample range of `img`'s type.
fn overlay_color_of<T: Sample>(_img: &Image<T>) -> [f32; 4] {
    overlay_color::<T>()
}

fn point_name(index: u32, user: usize) -> String {
    if (index as usize) < user {
        index.to_string()
    } else {
        format!("anchor {}", index as usize - user)
    }
}

fn report_warnings(warnings: &[WarpWarning], user: usize, from: &Path, to: &Path) {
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
                from.display()
            ),
            WarpWarning::OutsideImage { what, index, x, y } => {
                let file = if *what == "source" { from } else { to };
                eprintln!("warning: {}: {what} point {index} ({x}, {y}) is outside the image", file.display());
            }
        }
    }
}
