//! `morphkit average`: warp every image to the mean shape and average them.

use crate::failure::bad_input;
use crate::output::{check_not_input, write_atomic};
use anyhow::{Context, Result};
use morphkit::morph::average_any;
use morphkit::points::{format_points, read_points, PointFormat};
use morphkit::raster::io::{encode_image, output_format, read_image};
use morphkit::warp::WarpSettings;
use std::path::{Path, PathBuf};

/// Average images with corresponding points (the "average face").
#[derive(clap::Args)]
#[command(after_help = "Example:
  morphkit average a.png b.png c.png --points a.pts b.pts c.pts -o average.png --save-shape mean.pts

The mean shape is the point-wise mean of the point files; every image is warped to it and the
warped images are averaged. Images must have the same size; point files list the same points
in the same order.")]
pub struct Args {
    /// The images.
    #[arg(required = true, num_args = 1..)]
    images: Vec<PathBuf>,
    /// One point file per image, in the same order.
    #[arg(long, required = true, num_args = 1..)]
    points: Vec<PathBuf>,
    /// Warp method [default: affine].
    #[arg(long, value_parser = crate::method_arg::parser())]
    method: Option<String>,
    /// Also write the mean shape as a point file (.pts, .txt, .csv or .json).
    #[arg(long, value_name = "POINTS")]
    save_shape: Option<PathBuf>,
    /// Output image.
    #[arg(short, long, value_name = "OUT")]
    output: PathBuf,
}

pub fn run(args: Args) -> Result<()> {
    if args.images.len() != args.points.len() {
        return Err(bad_input(format!(
            "{} images but {} point files; expected one point file per image",
            args.images.len(),
            args.points.len()
        )));
    }
    let inputs: Vec<&Path> = args
        .images
        .iter()
        .chain(&args.points)
        .map(PathBuf::as_path)
        .collect();
    check_not_input(&args.output, &inputs)?;
    output_format(&args.output).map_err(|e| bad_input(format!("output: {e}")))?;
    let shape_format = match &args.save_shape {
        Some(p) => {
            check_not_input(p, &inputs)?;
            Some(PointFormat::from_path(p).ok_or_else(|| {
                bad_input(format!(
                    "--save-shape '{}': unknown extension; expected .pts, .txt, .csv or .json",
                    p.display()
                ))
            })?)
        }
        None => None,
    };
    let point_sets = args
        .points
        .iter()
        .map(|p| read_points(p))
        .collect::<Result<Vec<_>, _>>()?;
    let images = args
        .images
        .iter()
        .map(|p| read_image(p))
        .collect::<Result<Vec<_>, _>>()?;
    let method = crate::method_arg::method(args.method.as_deref(), 0.0);
    let (out, shape) =
        average_any(&images, &point_sets, method, &WarpSettings::default()).context("averaging")?;
    write_atomic(&args.output, &encode_image(&out, &args.output)?)?;
    if let (Some(path), Some(format)) = (&args.save_shape, shape_format) {
        write_atomic(path, format_points(&shape, format).as_bytes())?;
    }
    say!(
        "wrote {} (the average of {} images)",
        args.output.display(),
        args.images.len()
    );
    Ok(())
}
