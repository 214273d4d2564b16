//! `morphkit morph`: frames between two images with corresponding points.

use crate::face_points::{aligned, points_of};
use crate::failure::bad_input;
use crate::limits::{image_bytes, read_image, threads};
use crate::output::{
    check_not_input, check_output, check_writable_folder, remove_stale, write_atomic,
    write_atomic_file,
};
use crate::progress;
use anyhow::{Context, Result};
use morphkit::morph::fit::to_size_fit;
use morphkit::morph::{frame_times, sequence};
use morphkit::number_text::shown_number;
use morphkit::points::read_points;
use morphkit::raster::io::{encode_image, output_format};
use morphkit::raster::video::{FrameSink, GifWriter, Mp4Writer, WebpWriter};
use morphkit::raster::AnyImage;
use morphkit::warp::WarpSettings;
use std::path::{Path, PathBuf};

/// Morph image A into image B: interpolate the points, warp both, cross-dissolve.
#[derive(clap::Args)]
#[command(after_help = "Examples:
  morphkit morph examples/data/grace_hopper.jpg examples/data/astronaut.jpg --frames 10 -o morph.gif   # landmarks found
  morphkit morph examples/data/grace_hopper.jpg examples/data/astronaut.jpg --align --size 256x256 -o small.gif
  morphkit morph examples/data/grace_hopper.jpg examples/data/astronaut.jpg --size 512x512 \\
      --points-a examples/data/grace_hopper.pts --points-b examples/data/astronaut.pts --t 0.5 -o middle.png
  morphkit morph examples/data/grace_hopper.jpg examples/data/astronaut.jpg --size 256x256 \\
      --points-a examples/data/grace_hopper.pts --points-b examples/data/astronaut.pts --method tps --frames 4 -o frames/
  morphkit morph examples/data/grace_hopper.jpg examples/data/astronaut.jpg --size 320x400 \\
      --points-a examples/data/grace_hopper.pts --points-b examples/data/astronaut.pts --frames 25 --delay 40 -o morph.mp4
  morphkit morph examples/data/grace_hopper.jpg examples/data/astronaut.jpg --size 256x256 \\
      --points-a examples/data/grace_hopper.pts --points-b examples/data/astronaut.pts --frames 12 -o morph.webp

The frame at t warps A so that its points move to (1 − t)·PA + t·PB, warps B to the same
points, and blends (1 − t)·A′ + t·B′. Images of different sizes need --size WxH (or
--align). Without --points-a/--points-b both images must show a face: its 468 landmarks
(MediaPipe's face mesh, found by morphkit::landmarks) are the points, and the frame corners
and edge midpoints stay fixed; two such faces in images of different sizes are aligned by
their eyes to A's size, as with --align.

Animations are written while the frames are made, in bounded memory: OUT.gif (256 colours
per frame), OUT.mp4 (H.264, 4:2:0, plays in browsers; an odd width or height is padded to
even by repeating the last column or row) or OUT.webp (lossy, quality 90; with --frames, or
when neither --t nor --frames is given).")]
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
    /// One frame at this t in [0, 1] (0: A, 1: B).
    #[arg(long, conflicts_with = "frames")]
    t: Option<f64>,
    /// N ≥ 2 frames from t = 0 to 1: an animation (OUT.gif, OUT.mp4, OUT.webp) or PNGs in a
    /// folder (OUT/) [default: 30 for an animation].
    #[arg(long)]
    frames: Option<usize>,
    /// Warp method for both images [default: affine; with it a frame is one fused pass].
    #[arg(long, value_parser = crate::method_arg::parser())]
    method: Option<String>,
    /// Resize both images (and their points) to W × H pixels first, e.g. 512x512; needed
    /// when the images differ in size.
    #[arg(long, value_name = "WxH", value_parser = parse_size)]
    size: Option<(usize, usize)>,
    /// How --size treats an image of another aspect ratio: crop the centre (cover), fit it
    /// inside on a transparent or black canvas (contain), or distort it (stretch).
    #[arg(long, value_enum, default_value_t = crate::method_arg::FitArg::Cover)]
    fit: crate::method_arg::FitArg,
    /// Milliseconds per frame of an animation (GIF: rounded to 10 ms).
    #[arg(long, default_value_t = 80, value_name = "MS")]
    delay: u32,
    /// Output image (--t), animation (.gif, .mp4, .webp) or folder of PNG frames
    /// (--frames). A folder is a path that ends in /, is a folder already or has no
    /// extension; other extensions (.mov, .webm …) are refused.
    #[arg(short, long, value_name = "OUT")]
    output: PathBuf,
}

/// Frames of an animation when neither --t nor --frames is given.
const DEFAULT_FRAMES: usize = 30;

/// Frames made and waiting for an animation's coder (see `run`).
const CODER_QUEUE: usize = 2;

/// What `-o` names.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Out {
    /// One image (`--t`), the format by extension.
    Image,
    /// An animated GIF.
    Gif,
    /// H.264 video in an MP4 file.
    Mp4,
    /// An animated WebP (`.webp` without `--t`).
    Webp,
    /// A folder of PNG frames: the path ends in `/`, is a folder, or has no extension.
    Folder,
}

/// Classifies `-o`: a directory only when the path ends in `/`, exists as a folder or has no
/// extension; `.gif`, `.mp4` an animation, `.webp` one too unless `one_frame` (`--t`); an
/// image extension one frame; anything else (`.mov`, `.webm` …) is refused rather than made
/// a folder of that name.
fn out_kind(path: &Path, one_frame: bool) -> Result<Out> {
    let text = path.as_os_str().to_string_lossy();
    if text.ends_with('/') || path.is_dir() || path.extension().is_none() {
        return Ok(Out::Folder);
    }
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    match ext.as_str() {
        "gif" => return Ok(Out::Gif),
        "mp4" => return Ok(Out::Mp4),
        "webp" if !one_frame => return Ok(Out::Webp),
        _ => {}
    }
    let animated = matches!(
        ext.as_str(),
        "webm" | "mov" | "mkv" | "avi" | "apng" | "m4v" | "ogv"
    );
    if animated || output_format(path).is_err() {
        return Err(bad_input(format!(
            "output '{}': morphkit writes no {} here; expected an animation (OUT.gif, OUT.mp4, OUT.webp), a folder (OUT/, or a name without extension) for PNG frames, or an image (.png, .jpg, .tif, .webp, .bmp, .tga …) with --t",
            path.display(),
            path.extension()
                .map(|e| format!(".{} files", e.to_string_lossy()))
                .unwrap_or_default()
        )));
    }
    Ok(Out::Image)
}

pub fn run(args: Args) -> Result<()> {
    let out = out_kind(&args.output, args.t.is_some())?;
    let animation = matches!(out, Out::Gif | Out::Mp4 | Out::Webp);
    let times: Vec<f64> = match (args.t, args.frames, out) {
        (Some(t), None, Out::Image) if (0.0..=1.0).contains(&t) => vec![t],
        (Some(t), None, Out::Image) => {
            return Err(bad_input(format!(
                "--t {}: expected a value in [0, 1]",
                shown_number(t)
            )))
        }
        (Some(_), None, _) => {
            return Err(bad_input(format!(
                "--t gives one frame, but '{}' is {}; expected an image file name (OUT.png), or --frames N",
                args.output.display(),
                if animation { "an animation" } else { "a folder" }
            )))
        }
        (None, Some(_), Out::Image) => {
            return Err(bad_input(format!(
                "--frames: '{}' is one image; expected an animation (OUT.gif, OUT.mp4, OUT.webp) or a folder (OUT/) for a sequence, or --t T for one frame",
                args.output.display()
            )))
        }
        (None, Some(n), _) if n >= 2 => frame_times(n),
        (None, Some(n), _) => {
            return Err(bad_input(format!(
                "--frames {n}: expected at least 2 frames"
            )))
        }
        // Neither: an animation gets DEFAULT_FRAMES frames; an image or a folder needs a choice.
        (None, None, _) if animation => frame_times(DEFAULT_FRAMES),
        _ => {
            return Err(bad_input(
                "give --t T for one frame or --frames N for a sequence",
            ))
        }
    };
    let folder = out == Out::Folder;
    let mut inputs = vec![args.a.as_path(), args.b.as_path()];
    inputs.extend(args.points_a.as_deref());
    inputs.extend(args.points_b.as_deref());
    if folder {
        check_not_input(&args.output, &inputs)?;
        check_writable_folder(&args.output)?;
    } else {
        check_output(&args.output, &inputs)?;
    }
    let (mut a, mut b) = (read_image(&args.a)?, read_image(&args.b)?);
    // An animation holds at most a batch of frames (two per thread) being coded, and the
    // frames queued for the coder.
    let held = match out {
        Out::Folder => 0,
        Out::Image => 1,
        _ => 2 * threads() as usize + CODER_QUEUE + 1,
    };
    check_memory(&a, &b, args.size.unwrap_or(a.size()), held)?;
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
        (a, pa) = to_size_fit(&a, &pa, size, args.fit.fit());
        (b, pb) = to_size_fit(&b, &pb, size, args.fit.fit());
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
    let settings = WarpSettings::default();
    let run_sequence = |sink: &mut dyn FnMut(usize, AnyImage) -> Result<()>,
                        progress: &(dyn Fn(usize) + Sync)| {
        sequence(&a, &b, &pa, &pb, &times, method, &settings, sink, progress)
            .with_context(|| names.clone())
    };
    let shown = args.output.display().to_string();
    match out {
        Out::Folder => {
            std::fs::create_dir_all(&args.output)
                .with_context(|| format!("cannot create '{}'", args.output.display()))?;
            let bar = progress::bar(times.len(), 2, "frames");
            run_sequence(
                &mut |k, frame| {
                    let path = args.output.join(frame_name(k));
                    write_atomic(&path, &encode_image(&frame, &path)?)
                },
                &|n| bar.inc(n as u64),
            )?;
            bar.finish_and_clear();
            let stale = remove_stale(&args.output, times.len(), ("frame_", ".png"), frame_name)?;
            say!(
                "wrote {} frames into {}{}",
                times.len(),
                args.output.display(),
                match stale {
                    0 => String::new(),
                    n => format!(" (and removed {n} frames of an earlier, longer run)"),
                }
            );
        }
        Out::Image => {
            let mut frames = Vec::new();
            run_sequence(
                &mut |_, frame| {
                    frames.push(frame);
                    Ok(())
                },
                &|_| {},
            )?;
            write_atomic(&args.output, &encode_image(&frames[0], &args.output)?)?;
        }
        Out::Gif | Out::Mp4 | Out::Webp => {
            // The bar counts frames written into the file: made, then coded.
            let bar = progress::bar(times.len(), 2, "frames made and coded");
            let (delay, total) = (args.delay, times.len());
            write_atomic_file(&args.output, |file| {
                let mut sink: Box<dyn FrameSink + Send + '_> = match out {
                    Out::Gif => Box::new(GifWriter::new(file, delay, &shown)),
                    Out::Mp4 => Box::new(Mp4Writer::new(file.get_mut(), delay, &shown)),
                    _ => Box::new(WebpWriter::new(file, delay, &shown)),
                };
                // The frames are coded on a thread of their own while the next ones are made,
                // with at most CODER_QUEUE frames waiting between the two.
                let (send, receive) = std::sync::mpsc::sync_channel::<AnyImage>(CODER_QUEUE);
                let bar = &bar;
                std::thread::scope(|scope| {
                    let coder = scope.spawn(move || -> Result<usize> {
                        for frame in receive {
                            bar.set_position(sink.push(frame)? as u64);
                        }
                        Ok(sink.finish()?)
                    });
                    let mut coder_stopped = false;
                    let made = run_sequence(
                        &mut |_, frame| {
                            send.send(frame).map_err(|_| {
                                coder_stopped = true;
                                anyhow::anyhow!("{shown}: the coder stopped")
                            })
                        },
                        &|_| {},
                    );
                    drop(send);
                    let coded = match coder.join() {
                        Ok(coded) => coded,
                        Err(panic) => std::panic::resume_unwind(panic),
                    };
                    // A failed frame is the error to tell, unless the coder failed first (then
                    // the send failed, and the coder's error says why).
                    if !coder_stopped {
                        made?;
                    }
                    let written = coded?;
                    bar.set_position(written as u64);
                    anyhow::ensure!(
                        written == total,
                        "{shown}: wrote {written} of {total} frames"
                    );
                    Ok(())
                })
            })?;
            bar.finish_and_clear();
            let (w, h) = a.size();
            let padded = match Mp4Writer::<std::io::Cursor<Vec<u8>>>::video_size((w, h)) {
                (vw, vh) if out == Out::Mp4 && (vw, vh) != (w, h) => {
                    format!(", padded from {w}x{h} to an even {vw}x{vh}")
                }
                _ => String::new(),
            };
            let kind = match out {
                Out::Gif => "GIF",
                Out::Mp4 => "H.264",
                _ => "WebP",
            };
            say!("wrote {shown} ({total} frames, {w}x{h} {kind}{padded})");
        }
    }
    Ok(())
}

/// The file name of frame `k` in a folder output.
fn frame_name(k: usize) -> String {
    format!("frame_{k:03}.png")
}

/// Fails before the work when the morph would need more memory than the budget
/// ([`crate::limits`]): the inputs, both resized to `size`, three frame buffers (two warped
/// images and their blend) per thread, and the `held` frames an animation keeps until they
/// are coded.
fn check_memory(a: &AnyImage, b: &AnyImage, size: (usize, usize), held: usize) -> Result<()> {
    let frame = image_bytes(size, a.bytes_per_pixel().max(b.bytes_per_pixel()));
    let inputs =
        image_bytes(a.size(), a.bytes_per_pixel()) + image_bytes(b.size(), b.bytes_per_pixel());
    let held_text = match held {
        0 => String::new(),
        1 => " (one frame)".to_string(),
        n => format!(" ({n} frames held for the animation)"),
    };
    crate::limits::check_memory(
        &format!("the morph at {}x{}{held_text}", size.0, size.1),
        inputs + frame * (2 + 3 * threads() + held as u128),
    )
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
