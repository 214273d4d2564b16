//! `morphkit landmarks`: find the faces in a photo and write their landmarks.

use crate::failure::bad_input;
use crate::limits::read_image;
use crate::output::{check_output, write_atomic};
use anyhow::{Context, Result};
use clap::ValueEnum;
use morphkit::geom::Point2;
use morphkit::landmarks::{
    DetectorModel, Face, FaceLandmarker, LandmarkError, LandmarkOptions, Rgb8, Scheme,
};
use morphkit::number_text::json_number;
use morphkit::points::{format_points, PointFormat};
use morphkit::raster::draw::draw_line;
use morphkit::raster::image::{AnyImage, Image};
use morphkit::raster::io::{encode_image, output_format};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Find the faces in a photo and their landmarks (MediaPipe's face detection and 468-point
/// face mesh, run offline), and write them as JSON, .pts or .csv.
#[derive(clap::Args)]
#[command(after_help = "\
Examples:
  morphkit landmarks examples/data/grace_hopper.jpg -o grace_hopper.json
  morphkit landmarks examples/data/grace_hopper.jpg --scheme ibug68 -o grace_hopper.pts --overlay check.png
  morphkit landmarks examples/data/two_faces.jpg --all-faces --detector full-range --stats -o faces.json

OUT.json is {\"image\", \"width\", \"height\", \"scheme\", \"faces\": [{\"score\", \"box\": [left,
top, right, bottom], \"points\": [[x, y], ...]}, ...]}, faces largest first (only the largest
without --all-faces). .pts (ibug) and .csv/.txt (x y a line) hold the largest face's points.
Points are pixels: x right, y down, the centre of the top-left pixel at (0, 0). The
mediapipe468 points are the face mesh's vertices 0-467; ibug68 are dlib's 68 points, taken
from the mesh (see the library's landmarks::ibug68 for the correspondence).

No face found is an error (exit 2) and writes nothing; points can then be given by hand.")]
pub struct Args {
    /// Input photo (PNG, JPEG, TIFF, WebP, GIF, BMP, PNM, TGA; 8 or 16 bit; grey, RGB, RGBA).
    image: PathBuf,
    /// Point scheme of the output.
    #[arg(long, value_enum, default_value_t = SchemeArg::Mediapipe468)]
    scheme: SchemeArg,
    /// Write every face (JSON only), largest first; without it only the largest.
    #[arg(long)]
    all_faces: bool,
    /// Face detector: short-range (faces within about 2 m, MediaPipe FaceMesh's) or
    /// full-range (smaller faces, e.g. group photos).
    #[arg(long, value_enum, default_value_t = DetectorArg::ShortRange)]
    detector: DetectorArg,
    /// Also write the photo with the points and boxes drawn on it.
    #[arg(long, value_name = "OUT.png")]
    overlay: Option<PathBuf>,
    /// Print the faces found and the time taken.
    #[arg(long)]
    stats: bool,
    /// Output: .json, .pts, .csv or .txt.
    #[arg(short, long, value_name = "OUT")]
    output: PathBuf,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum SchemeArg {
    /// MediaPipe's 468 face-mesh points.
    Mediapipe468,
    /// The iBUG 300-W / dlib 68 points.
    Ibug68,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum DetectorArg {
    ShortRange,
    FullRange,
}

/// What `-o` is, by its extension.
#[derive(Clone, Copy, PartialEq, Eq)]
enum OutKind {
    Json,
    Points(PointFormat),
}

fn out_kind(path: &Path) -> Result<OutKind> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("json") => Ok(OutKind::Json),
        Some("pts") => Ok(OutKind::Points(PointFormat::Pts)),
        Some("csv" | "txt") => Ok(OutKind::Points(PointFormat::Text)),
        _ => Err(bad_input(format!(
            "output '{}': unknown extension; expected .json, .pts, .csv or .txt",
            path.display()
        ))),
    }
}

pub fn run(args: Args) -> Result<()> {
    let kind = out_kind(&args.output)?;
    if args.all_faces && kind != OutKind::Json {
        return Err(bad_input(
            "--all-faces needs a .json output; .pts and .csv hold one face",
        ));
    }
    let inputs = [args.image.as_path()];
    check_output(&args.output, &inputs)?;
    if let Some(o) = &args.overlay {
        check_output(o, &inputs)?;
        output_format(o).map_err(|e| bad_input(format!("--overlay: {e}")))?;
    }
    let scheme = match args.scheme {
        SchemeArg::Mediapipe468 => Scheme::Mediapipe468,
        SchemeArg::Ibug68 => Scheme::Ibug68,
    };
    let image = read_image(&args.image)?;
    let name = args.image.display().to_string();
    let start = Instant::now();
    let landmarker = FaceLandmarker::with_options(LandmarkOptions {
        detector: match args.detector {
            DetectorArg::ShortRange => DetectorModel::ShortRange,
            DetectorArg::FullRange => DetectorModel::FullRange,
        },
        ..LandmarkOptions::default()
    })
    .context("cannot load the face landmark models")?;
    let loaded = start.elapsed();
    let mut faces = landmarker.detect(&image).map_err(|e| match e {
        LandmarkError::TooSmall { .. } => bad_input(format!("{name}: {e}")),
        other => anyhow::Error::new(other).context(format!("landmarks of {name}")),
    })?;
    let found = start.elapsed() - loaded;
    if faces.is_empty() {
        return Err(bad_input(format!(
            "no face found in {name} (a face should be upright, in front view, and at least a \
             tenth of the image's longer side; try --detector full-range for small faces)"
        )));
    }
    let total_faces = faces.len();
    if !args.all_faces {
        faces.truncate(1);
    }
    let (width, height) = image.size();
    let text = match kind {
        OutKind::Json => json(&name, width, height, scheme, &faces),
        OutKind::Points(format) => format_points(&faces[0].points_in(scheme), format),
    };
    if let Some(path) = &args.overlay {
        let drawn = overlay(&image, &faces, scheme);
        write_atomic(path, &encode_image(&drawn, path)?)?;
    }
    write_atomic(&args.output, text.as_bytes())?;
    if args.stats {
        say!(
            "{name}: {width} × {height} pixels, {total_faces} face(s) found, {} written; \
             models loaded in {:.1} ms, faces found in {:.1} ms",
            faces.len(),
            loaded.as_secs_f64() * 1e3,
            found.as_secs_f64() * 1e3
        );
        for f in &faces {
            say!(
                "  score {:.3}, box [{:.1}, {:.1}, {:.1}, {:.1}]",
                f.score,
                f.bbox[0],
                f.bbox[1],
                f.bbox[2],
                f.bbox[3]
            );
        }
    }
    Ok(())
}

/// A coordinate rounded to 1/1000 pixel, as JSON.
fn num(v: f64) -> String {
    json_number((v * 1000.0).round() / 1000.0)
}

fn json(name: &str, width: usize, height: usize, scheme: Scheme, faces: &[Face]) -> String {
    let faces: Vec<String> = faces
        .iter()
        .map(|f| {
            let points: Vec<String> = f
                .points_in(scheme)
                .iter()
                .map(|p| format!("[{}, {}]", num(p.x), num(p.y)))
                .collect();
            let bbox: Vec<String> = f.bbox.iter().map(|&v| num(v)).collect();
            format!(
                "    {{\"score\": {}, \"box\": [{}], \"points\": [{}]}}",
                num(f64::from(f.score)),
                bbox.join(", "),
                points.join(", ")
            )
        })
        .collect();
    format!(
        "{{\n  \"image\": {},\n  \"width\": {width},\n  \"height\": {height},\n  \"scheme\": \"{}\",\n  \"faces\": [\n{}\n  ]\n}}\n",
        serde_json::Value::String(name.to_string()),
        scheme.name(),
        faces.join(",\n")
    )
}

/// The photo (as 8-bit RGB) with each face's box in red and its points as small green
/// crosses.
pub(crate) fn overlay(image: &AnyImage, faces: &[Face], scheme: Scheme) -> AnyImage {
    let rgb = Rgb8::from_image(image);
    let mut img = Image {
        width: rgb.width,
        height: rgb.height,
        channels: 3,
        data: rgb.data,
    };
    let scale = (img.width.max(img.height) as f64 / 512.0).max(1.0);
    let arm = 1.5 * scale;
    let p = |x, y| Point2 { x, y };
    for f in faces {
        let [l, t, r, b] = f.bbox;
        let red = [255.0, 40.0, 40.0];
        for (a, c) in [
            (p(l, t), p(r, t)),
            (p(r, t), p(r, b)),
            (p(r, b), p(l, b)),
            (p(l, b), p(l, t)),
        ] {
            draw_line(&mut img, a, c, &red);
        }
        for q in f.points_in(scheme) {
            let green = [0.0, 255.0, 0.0];
            draw_line(&mut img, p(q.x - arm, q.y), p(q.x + arm, q.y), &green);
            draw_line(&mut img, p(q.x, q.y - arm), p(q.x, q.y + arm), &green);
        }
    }
    AnyImage::U8(img)
}
