//! `morphkit morph`: frames between two images with corresponding points.

use crate::failure::bad_input;
use crate::output::{check_not_input, write_atomic};
use crate::shape_method::ShapeMethod;
use anyhow::{Context, Result};
use morphkit::morph::morph_frame;
use morphkit::points::read_points;
use morphkit::raster::io::{encode_gif, encode_image, output_format, read_image};
use morphkit::raster::resize::{resize, resize_points};
use morphkit::raster::{AnyImage, Interpolation};
use std::path::{Path, PathBuf};

/// Morph image A into image B: interpolate the points, warp both, cross-dissolve.
#[derive(clap::Args)]
#[command(after_help = "Examples:
  morphkit morph a.png b.png --points-a a.pts --points-b b.pts --t 0.5 -o middle.png
  morphkit morph a.png b.png --points-a a.pts --points-b b.pts --frames 30 -o morph.gif
  morphkit morph a.png b.png --points-a a.pts --points-b b.pts --frames 30 -o frames/

The frame at t warps A so that its points move to (1 − t)·PA + t·PB, warps B to the same
points, and blends (1 − t)·A′ + t·B′. Images of different sizes need --size WxH.")]
pub struct Args {
    /// First image (t = 0).
    a: PathBuf,
    /// Second image (t = 1).
    b: PathBuf,
    /// Points of image A.
    #[arg(long, value_name = "PA")]
    points_a: PathBuf,
    /// Points of image B, in the same order.
    #[arg(long, value_name = "PB")]
    points_b: PathBuf,
    /// One frame at this t in [0, 1].
    #[arg(long, conflicts_with = "frames")]
    t: Option<f64>,
    /// N ≥ 2 frames from t = 0 to 1, as an animated GIF (OUT.gif) or PNGs in a folder (OUT/).
    #[arg(long)]
    frames: Option<usize>,
    /// Warp method for both images.
    #[arg(long, value_enum, default_value_t = ShapeMethod::Affine)]
    method: ShapeMethod,
    /// Resize both images (and their points) to WxH first, e.g. 512x512; needed when the
    /// images differ in size.
    #[arg(long, value_name = "WxH", value_parser = parse_size)]
    size: Option<(usize, usize)>,
    /// Milliseconds per GIF frame.
    #[arg(long, default_value_t = 80)]
    delay: u32,
    /// Output image (--t), GIF or folder (--frames).
    #[arg(short, long, value_name = "OUT")]
    output: PathBuf,
}

pub fn run(args: Args) -> Result<()> {
    let times: Vec<f64> = match (args.t, args.frames) {
        (Some(t), None) if (0.0..=1.0).contains(&t) => vec![t],
        (Some(t), None) => return Err(bad_input(format!("--t {t}: expected a value in [0, 1]"))),
        (None, Some(n)) if n >= 2 => (0..n).map(|k| k as f64 / (n - 1) as f64).collect(),
        (None, Some(n)) => {
            return Err(bad_input(format!(
                "--frames {n}: expected at least 2 frames"
            )))
        }
        _ => {
            return Err(bad_input(
                "give --t T for one frame or --frames N for a sequence",
            ))
        }
    };
    let folder = args.frames.is_some() && !is_gif(&args.output);
    let inputs = [
        args.a.as_path(),
        args.b.as_path(),
        args.points_a.as_path(),
        args.points_b.as_path(),
    ];
    check_not_input(&args.output, &inputs)?;
    if !folder && !is_gif(&args.output) {
        output_format(&args.output).map_err(|e| bad_input(format!("output: {e}")))?;
    }
    let (mut a, mut b) = (read_image(&args.a)?, read_image(&args.b)?);
    let (mut pa, mut pb) = (read_points(&args.points_a)?, read_points(&args.points_b)?);
    if let Some(size) = args.size {
        for (img, pts) in [(&mut a, &mut pa), (&mut b, &mut pb)] {
            *pts = resize_points(pts, img.size(), size);
            *img = match &*img {
                AnyImage::U8(i) => AnyImage::U8(resize(i, size.0, size.1, Interpolation::Bilinear)),
                AnyImage::U16(i) => {
                    AnyImage::U16(resize(i, size.0, size.1, Interpolation::Bilinear))
                }
            };
        }
    } else if a.size() != b.size() {
        let ((wa, ha), (wb, hb)) = (a.size(), b.size());
        return Err(bad_input(format!(
            "{} is {wa}x{ha} but {} is {wb}x{hb}; give --size WxH to resize both",
            args.a.display(),
            args.b.display()
        )));
    }
    if pa.len() != pb.len() {
        return Err(bad_input(format!(
            "{} has {} points but {} has {}; expected the same points in the same order",
            args.points_a.display(),
            pa.len(),
            args.points_b.display(),
            pb.len()
        )));
    }
    let method = args.method.warp_method();
    let names = format!("{} → {}", args.a.display(), args.b.display());
    let mut frames = Vec::with_capacity(times.len());
    // A progress bar on a terminal (hidden when stderr is not one).
    let progress = indicatif::ProgressBar::new(times.len() as u64);
    if times.len() > 1 {
        progress.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} frames, {elapsed} (eta {eta})",
            )
            .expect("a valid template"),
        );
    } else {
        progress.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    for (k, &t) in times.iter().enumerate() {
        let frame = match (&a, &b) {
            (AnyImage::U8(x), AnyImage::U8(y)) => AnyImage::U8(
                morph_frame(x, y, &pa, &pb, t, method, Interpolation::Bilinear)
                    .with_context(|| names.clone())?,
            ),
            (AnyImage::U16(x), AnyImage::U16(y)) => AnyImage::U16(
                morph_frame(x, y, &pa, &pb, t, method, Interpolation::Bilinear)
                    .with_context(|| names.clone())?,
            ),
            _ => {
                return Err(bad_input(format!(
                    "{names}: one image is 8-bit and the other 16-bit; expected the same depth"
                )))
            }
        };
        if folder {
            std::fs::create_dir_all(&args.output)
                .with_context(|| format!("cannot create '{}'", args.output.display()))?;
            let path = args.output.join(format!("frame_{k:03}.png"));
            write_atomic(&path, &encode_image(&frame, &path)?)?;
        } else {
            frames.push(frame);
        }
        progress.inc(1);
    }
    progress.finish_and_clear();
    if folder {
        say!(
            "wrote {} frames into {}",
            times.len(),
            args.output.display()
        );
    } else if is_gif(&args.output) {
        write_atomic(
            &args.output,
            &encode_gif(&frames, args.delay, &args.output.display().to_string())?,
        )?;
        say!("wrote {} ({} frames)", args.output.display(), frames.len());
    } else {
        write_atomic(&args.output, &encode_image(&frames[0], &args.output)?)?;
    }
    Ok(())
}

fn parse_size(text: &str) -> Result<(usize, usize), String> {
    let parsed = text
        .split_once(['x', 'X'])
        .and_then(|(w, h)| Some((w.trim().parse().ok()?, h.trim().parse().ok()?)));
    match parsed {
        Some((w, h)) if w > 0 && h > 0 && w <= 1 << 20 && h <= 1 << 20 => Ok((w, h)),
        _ => Err(format!(
            "'{text}' is not a size; expected WIDTHxHEIGHT, e.g. 512x512"
        )),
    }
}

fn is_gif(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("gif"))
}
