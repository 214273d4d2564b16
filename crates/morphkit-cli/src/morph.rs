//! `morphkit morph`: frames between two images with corresponding points.

use crate::face_points::{aligned, points_of};
use crate::failure::bad_input;
use crate::output::{check_not_input, write_atomic};
use crate::progress;
use anyhow::{Context, Result};
use morphkit::morph::{frame_times, sequence, to_size};
use morphkit::points::read_points;
use morphkit::raster::io::{encode_gif, encode_image, output_format, read_image};
use morphkit::raster::AnyImage;
use morphkit::warp::WarpSettings;
use std::path::{Path, PathBuf};

/// Morph image A into image B: interpolate the points, warp both, cross-dissolve.
#[derive(clap::Args)]
#[command(after_help = "Examples:
  morphkit morph alice.jpg bob.jpg -o morph.gif                 (face landmarks found automatically)
  morphkit morph alice.jpg bob.jpg --align --size 512x512 --frames 30 -o morph.gif
  morphkit morph a.png b.png --points-a a.pts --points-b b.pts --t 0.5 -o middle.png
  morphkit morph a.png b.png --points-a a.pts --points-b b.pts --frames 30 -o morph.gif
  morphkit morph a.png b.png --points-a a.pts --points-b b.pts --frames 30 -o frames/

The frame at t warps A so that its points move to (1 − t)·PA + t·PB, warps B to the same
points, and blends (1 − t)·A′ + t·B′. Images of different sizes need --size WxH (or
--align). Without --points-a/--points-b both images must show a face: its 468 landmarks
(MediaPipe's face mesh, found by morphkit::landmarks) are the points, and the frame corners
and edge midpoints stay fixed; two such faces in images of different sizes are aligned by
their eyes to A's size, as with --align.")]
pub struct Args {
    /// First image (t = 0).
    a: PathBuf,
    /// Second image (t = 1).
    b: PathBuf,
    /// Points of image A [default: the 468 face landmarks found in A].
    #[arg(long, value_name = "PA", requires = "points_b")]
    points_a: Option<PathBuf>,
    /// Points of image B, in the same order [default: the 468 face landmarks found in B].
    #[arg(long, value_name = "PB", requires = "points_a")]
    points_b: Option<PathBuf>,
    /// Align the faces first: a similarity per image puts the eyes at fixed positions of the
    /// --size output (default: A's size). Needs the automatic landmarks.
    #[arg(long)]
    align: bool,
    /// One frame at this t in [0, 1].
    #[arg(long, conflicts_with = "frames")]
    t: Option<f64>,
    /// N ≥ 2 frames from t = 0 to 1, as an animated GIF (OUT.gif) or PNGs in a folder (OUT/)
    /// [default: 30 for a GIF output].
    #[arg(long)]
    frames: Option<usize>,
    /// Warp method for both images [default: affine; with it a frame is one fused pass].
    #[arg(long, value_parser = crate::method_arg::parser())]
    method: Option<String>,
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

/// Frames of a GIF when neither --t nor --frames is given.
const DEFAULT_FRAMES: usize = 30;

pub fn run(args: Args) -> Result<()> {
    let times: Vec<f64> = match (args.t, args.frames) {
        (Some(t), None) if (0.0..=1.0).contains(&t) => vec![t],
        (Some(t), None) => return Err(bad_input(format!("--t {t}: expected a value in [0, 1]"))),
        (None, Some(n)) if n >= 2 => frame_times(n),
        (None, Some(n)) => {
            return Err(bad_input(format!(
                "--frames {n}: expected at least 2 frames"
            )))
        }
        // Neither: a GIF gets DEFAULT_FRAMES frames; an image or a folder needs a choice.
        (None, None) if is_gif(&args.output) => frame_times(DEFAULT_FRAMES),
        _ => {
            return Err(bad_input(
                "give --t T for one frame or --frames N for a sequence",
            ))
        }
    };
    let folder = args.frames.is_some() && !is_gif(&args.output);
    let mut inputs = vec![args.a.as_path(), args.b.as_path()];
    inputs.extend(args.points_a.as_deref());
    inputs.extend(args.points_b.as_deref());
    check_not_input(&args.output, &inputs)?;
    if !folder && !is_gif(&args.output) {
        output_format(&args.output).map_err(|e| bad_input(format!("output: {e}")))?;
    }
    let (mut a, mut b) = (read_image(&args.a)?, read_image(&args.b)?);
    let read = |p: &Option<PathBuf>| p.as_deref().map(read_points).transpose();
    let hand = "--points-a PA --points-b PB";
    let (mut pa, eyes_a) = points_of(&a, &args.a, read(&args.points_a)?, hand)?;
    let (mut pb, eyes_b) = points_of(&b, &args.b, read(&args.points_b)?, hand)?;
    let points_name = |p: &Option<PathBuf>, img: &PathBuf| match p {
        Some(p) => p.display().to_string(),
        None => format!("the landmarks of {}", img.display()),
    };
    // Faces found automatically in images of different sizes are aligned by their eyes.
    let auto_align =
        args.size.is_none() && a.size() != b.size() && eyes_a.is_some() && eyes_b.is_some();
    if args.align || auto_align {
        let size = args.size.unwrap_or(a.size());
        (a, pa) = aligned(&a, &pa, eyes_a, &args.a, size)?;
        (b, pb) = aligned(&b, &pb, eyes_b, &args.b, size)?;
    } else if let Some(size) = args.size {
        (a, pa) = to_size(&a, &pa, size);
        (b, pb) = to_size(&b, &pb, size);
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
            points_name(&args.points_a, &args.a),
            pa.len(),
            points_name(&args.points_b, &args.b),
            pb.len()
        )));
    }
    let method = crate::method_arg::method(args.method.as_deref(), 0.0);
    let names = format!("{} → {}", args.a.display(), args.b.display());
    let mut frames = Vec::new();
    let bar = progress::bar(times.len(), 2, "frames");
    if folder {
        std::fs::create_dir_all(&args.output)
            .with_context(|| format!("cannot create '{}'", args.output.display()))?;
    }
    let mut sink = |k: usize, frame: AnyImage| -> Result<()> {
        if folder {
            let path = args.output.join(format!("frame_{k:03}.png"));
            write_atomic(&path, &encode_image(&frame, &path)?)?;
        } else {
            frames.push(frame);
        }
        Ok(())
    };
    sequence(
        &a,
        &b,
        &pa,
        &pb,
        &times,
        method,
        &WarpSettings::default(),
        &mut sink,
        &|n| bar.inc(n as u64),
    )
    .with_context(|| names.clone())?;
    bar.finish_and_clear();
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

pub fn parse_size(text: &str) -> Result<(usize, usize), String> {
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
