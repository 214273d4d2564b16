//! `morphkit average`: warp every image to the mean shape and average them.

use crate::face_points::{aligned, points_of};
use crate::failure::bad_input;
use crate::limits::{check_memory, image_bytes, read_image, threads};
use crate::output::{check_output, write_atomic};
use anyhow::{Context, Result};
use morphkit::morph::average_any;
use morphkit::morph::fit::to_size_fit;
use morphkit::points::{format_points, read_points, PointFormat};
use morphkit::raster::io::{encode_image, output_format};
use morphkit::warp::WarpSettings;
use std::path::{Path, PathBuf};

/// Average images with corresponding points (the "average face").
#[derive(clap::Args)]
#[command(after_help = "Examples:
  morphkit average examples/data/grace_hopper.jpg examples/data/astronaut.jpg --size 512x512 \\
      --points examples/data/grace_hopper.pts examples/data/astronaut.pts -o average.png --save-shape mean.pts
  morphkit average examples/data/grace_hopper.jpg examples/data/astronaut.jpg --align -o mean.png   # landmarks found

The mean shape is the point-wise mean of the point files; every image is warped to it and the
warped images are averaged. Images must have the same size (or give --size WxH, or --align);
point files list the same points in the same order. Without --points every image must show a
face: its 468 landmarks (MediaPipe's face mesh) are its points.")]
pub struct Args {
    /// The images.
    #[arg(required = true, num_args = 1..)]
    images: Vec<PathBuf>,
    /// One point file per image, in the same order [default: the 468 face landmarks found
    /// in each image].
    #[arg(long, num_args = 1..)]
    points: Vec<PathBuf>,
    /// Align the faces first: a similarity per image puts the eyes at fixed positions of the
    /// --size output (default: the first image's size). Needs the automatic landmarks.
    #[arg(long)]
    align: bool,
    /// Resize every image (and its points) to W × H pixels first, e.g. 512x512.
    #[arg(long, value_name = "WxH", value_parser = crate::morph::parse_size)]
    size: Option<(usize, usize)>,
    /// How --size treats an image of another aspect ratio: crop the centre (cover), fit it
    /// inside on a transparent or black canvas (contain), or distort it (stretch).
    #[arg(long, value_enum, default_value_t = crate::method_arg::FitArg::Cover)]
    fit: crate::method_arg::FitArg,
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
    if !args.points.is_empty() && args.images.len() != args.points.len() {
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
    check_output(&args.output, &inputs)?;
    output_format(&args.output).map_err(|e| bad_input(format!("output: {e}")))?;
    let shape_format = match &args.save_shape {
        Some(p) => {
            check_output(p, &inputs)?;
            Some(PointFormat::from_path(p).ok_or_else(|| {
                bad_input(format!(
                    "--save-shape '{}': unknown extension; expected .pts, .txt, .csv or .json",
                    p.display()
                ))
            })?)
        }
        None => None,
    };
    // Every image is held: their sum is checked as they are read, so that memory stays
    // bounded by the budget even for many big images.
    let mut images = Vec::with_capacity(args.images.len());
    let mut held = 0u128;
    for path in &args.images {
        let image = read_image(path)?;
        held += image_bytes(image.size(), image.bytes_per_pixel());
        check_memory(&format!("holding the {} images", args.images.len()), held)?;
        images.push(image);
    }
    if let Some((w, h)) = args.size.or(args.align.then(|| images[0].size())) {
        // Every image at the new size, with the inputs still held, plus the output and the
        // warped image of each thread.
        let per_pixel = images
            .iter()
            .map(|i| i.bytes_per_pixel())
            .max()
            .unwrap_or(1);
        let n = images.len() as u128;
        check_memory(
            &format!("the average of {n} images at {w}x{h}"),
            held + image_bytes((w, h), per_pixel) * (n + 1 + threads()),
        )?;
    }
    let mut point_sets = Vec::with_capacity(images.len());
    let mut eyes = Vec::with_capacity(images.len());
    for (k, (img, path)) in images.iter().zip(&args.images).enumerate() {
        let given = args.points.get(k).map(|p| read_points(p)).transpose()?;
        let (points, e) = points_of(img, path, given, "--points P…")?;
        point_sets.push(points);
        eyes.push(e);
    }
    let size = if args.align {
        Some(args.size.unwrap_or(images[0].size()))
    } else {
        args.size
    };
    if let Some(size) = size {
        for (k, path) in args.images.iter().enumerate() {
            (images[k], point_sets[k]) = if args.align {
                aligned(&images[k], &point_sets[k], eyes[k], path, size)?
            } else {
                to_size_fit(&images[k], &point_sets[k], size, args.fit.fit())
            };
        }
    }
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
