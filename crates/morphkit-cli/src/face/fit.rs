//! `morphkit face fit`: the model fitted to one or more photos of one face.

use super::{load_model, write_mesh_file};
use crate::failure::bad_input;
use crate::output::{check_output, write_atomic};
use anyhow::{Context, Result};
use clap::ValueEnum;
use morphkit::face::fit::landmark_fit::landmark_diagonal;
use morphkit::face::fit::loss_chart::loss_chart;
use morphkit::face::fit::overlay::fit_overlay;
use morphkit::face::fit::rerender::residual_image;
use morphkit::face::fit::{
    fit_face_with_progress, fit_to_json, rerender, CameraKind, Correspondence, FitInput,
    FitOptions, FitProvenance, ImageFitOptions, LandmarkMap, Photo, Rerender,
};
use morphkit::geom::Point2;
use morphkit::landmarks::models::sha256_hex;
use morphkit::landmarks::Rgb8;
use morphkit::points::read_points;
use morphkit::raster::image::AnyImage;
use morphkit::raster::io::{encode_image, output_format, read_image};
use std::path::{Path, PathBuf};

/// Fit the model to a photo (or several photos of one face): camera and shape from the
/// landmarks, light and colour from the photo, then everything refined against the photo
/// (analysis-by-synthesis), then the face's texture.
#[derive(clap::Args)]
#[command(after_help = "\
Examples:
  morphkit face fit examples/data/face_model.safetensors examples/data/astronaut.jpg -o fit.json --overlay check.png --texture-map map.png
  morphkit face fit examples/data/face_model.safetensors examples/data/astronaut.jpg --landmarks examples/data/astronaut.pts --landmark-map ibug68 --stage landmarks -o fit68.json
  morphkit face fit examples/data/face_model.safetensors --image examples/data/astronaut.jpg --landmarks examples/data/astronaut.pts --image examples/data/astronaut.jpg -o two.json
  morphkit face render examples/data/face_model.safetensors --fit fit.json --yaw 30 --composite examples/data/astronaut.jpg -o turned.png
  morphkit face render examples/data/face_model.safetensors --fit fit.json --texture-map map.png -o mapped.png

Without --landmarks the landmarks are found in the photo (morphkit landmarks). A fit whose
final landmark error (RMS) exceeds --max-error says so and exits 1 without writing, unless
--force (then FIT.json says \"converged\": false). FIT.json's fields are in the README.

Stages: `landmarks` fits the camera and shape to the landmarks, then light and colour
coefficients to the photo by linear least squares; `full` (the default) goes on with
analysis-by-synthesis: shape, colour, camera and light refined together so that the model,
drawn with them, matches the photo (Levenberg–Marquardt on random vertex samples, coarse to
fine over an image pyramid; the landmarks and the prior stay in the loss).")]
pub struct FitArgs {
    /// The model file (safetensors).
    model: PathBuf,
    /// The photo (or give photos with --image).
    image: Option<PathBuf>,
    /// More photos of the same face (shared shape and colour; camera and light per photo).
    #[arg(long = "image", value_name = "IMAGE")]
    images: Vec<PathBuf>,
    /// Landmark files (.pts, .csv, .txt, .json), one per photo in order; photos without one
    /// get automatic landmarks.
    #[arg(long = "landmarks", value_name = "L.pts")]
    landmarks: Vec<PathBuf>,
    /// Which model vertex each landmark is: mediapipe468, ibug68 or a MAP.json file.
    /// Default: by the number of points (468 or 68).
    #[arg(long, value_name = "MAP")]
    landmark_map: Option<String>,
    /// Which stages to run.
    #[arg(long, value_enum, default_value_t = StageArg::Full)]
    stage: StageArg,
    /// Iterations of the last stage: analysis-by-synthesis steps with --stage full (default
    /// 24), landmark-fit rounds with --stage landmarks (default 10).
    #[arg(long, value_name = "N")]
    iterations: Option<usize>,
    /// Vertex samples per photo and analysis-by-synthesis iteration.
    #[arg(long, default_value_t = 3000, value_name = "N")]
    samples: usize,
    /// Photometric noise σ_I of analysis-by-synthesis, colour units (0–1): smaller trusts the
    /// photo more against the landmarks and the prior. Default: the RMS colour residual after
    /// the landmark and light fits (what the model cannot explain in this photo).
    #[arg(long, value_name = "SIGMA")]
    photo_noise: Option<f64>,
    /// Use at most K shape, expression and colour components.
    #[arg(long, value_name = "K")]
    components: Option<usize>,
    /// Weight of the prior (1: the Bayesian weight for the landmark noise).
    #[arg(
        long,
        default_value_t = 1.0,
        value_name = "W",
        allow_hyphen_values = true
    )]
    prior: f64,
    /// Landmark noise in pixels (default: 1 % of the landmarks' bounding-box diagonal).
    #[arg(long, value_name = "PX")]
    landmark_noise: Option<f64>,
    /// Camera model.
    #[arg(long, value_enum, default_value_t = CameraArg::Orthographic)]
    camera: CameraArg,
    /// Focal length in pixels of the perspective camera (default 1.2 × the longer side).
    #[arg(long, value_name = "PX")]
    focal: Option<f64>,
    /// Largest acceptable final landmark RMS error, as a fraction of the landmarks'
    /// bounding-box diagonal.
    #[arg(long, default_value_t = 0.05, value_name = "FRACTION")]
    max_error: f64,
    /// Write the fit even if its landmark error exceeds --max-error (marked in FIT.json).
    #[arg(long)]
    force: bool,
    /// The fit file.
    #[arg(short, long = "output", value_name = "FIT.json")]
    output: PathBuf,
    /// The fitted face (model coordinates, model colours) as a mesh.
    #[arg(long, value_name = "OUT.ply")]
    mesh: Option<PathBuf>,
    /// The fitted face with the texture read from the photo(s).
    #[arg(long, value_name = "OUT.ply")]
    texture: Option<PathBuf>,
    /// A texture map read from the photo(s) in the model's texture coordinates (models built
    /// on the canonical face have them), illumination divided out, the model's colours where
    /// the photo does not show the face.
    #[arg(long, value_name = "OUT.png")]
    texture_map: Option<PathBuf>,
    /// The side of the texture map, texels.
    #[arg(long, default_value_t = 1024, value_name = "TEXELS")]
    texture_map_size: usize,
    /// The first photo with the fitted face drawn over it and the landmarks (green: given,
    /// red: fitted).
    #[arg(long, value_name = "OUT.png")]
    overlay: Option<PathBuf>,
    /// |photo − fitted face| × 4 where the face covers the first photo.
    #[arg(long, value_name = "OUT.png")]
    residual: Option<PathBuf>,
    /// The losses per iteration (SVG).
    #[arg(long, value_name = "LOSS.svg")]
    plot: Option<PathBuf>,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum StageArg {
    /// Camera and shape from the landmarks, light and colour from the photo.
    Landmarks,
    /// The landmark stage, then analysis-by-synthesis against the photo.
    Full,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum CameraArg {
    Orthographic,
    Perspective,
}

/// One photo with its landmarks.
struct Input {
    path: PathBuf,
    image: AnyImage,
    photo: Photo,
    points: Vec<Point2>,
    correspondences: Vec<Correspondence>,
}

pub fn fit(a: FitArgs) -> Result<()> {
    // Arguments first, before any work.
    let photos: Vec<PathBuf> = a.image.iter().chain(&a.images).cloned().collect();
    if photos.is_empty() {
        return Err(bad_input("no photo: give IMAGE or --image"));
    }
    if a.landmarks.len() > photos.len() {
        return Err(bad_input(format!(
            "{} --landmarks files for {} photos",
            a.landmarks.len(),
            photos.len()
        )));
    }
    if !(a.prior.is_finite() && a.prior >= 0.0) {
        return Err(bad_input(format!(
            "--prior {}: expected a number ≥ 0",
            a.prior
        )));
    }
    if !(a.max_error.is_finite() && a.max_error > 0.0) {
        return Err(bad_input(format!(
            "--max-error {}: expected a fraction > 0",
            a.max_error
        )));
    }
    if a.iterations == Some(0) {
        return Err(bad_input("--iterations 0: expected at least 1"));
    }
    if a.samples == 0 {
        return Err(bad_input("--samples 0: expected at least 1"));
    }
    if let Some(s) = a.photo_noise {
        if !(s.is_finite() && s > 0.0) {
            return Err(bad_input(format!(
                "--photo-noise {s}: expected a colour σ > 0 (e.g. 0.05)"
            )));
        }
    }
    if let Some(f) = a.focal {
        if !(f.is_finite() && f > 0.0) {
            return Err(bad_input(format!("--focal {f}: expected pixels > 0")));
        }
    }
    let mut inputs_paths: Vec<&Path> = vec![&a.model];
    inputs_paths.extend(photos.iter().map(PathBuf::as_path));
    inputs_paths.extend(a.landmarks.iter().map(PathBuf::as_path));
    check_output(&a.output, &inputs_paths)?;
    for p in [
        &a.mesh,
        &a.texture,
        &a.texture_map,
        &a.overlay,
        &a.residual,
        &a.plot,
    ]
    .into_iter()
    .flatten()
    {
        check_output(p, &inputs_paths)?;
    }
    if !(1..=8192).contains(&a.texture_map_size) {
        return Err(bad_input(format!(
            "--texture-map-size {}: expected 1 to 8192 texels",
            a.texture_map_size
        )));
    }
    for p in [&a.overlay, &a.residual, &a.texture_map]
        .into_iter()
        .flatten()
    {
        output_format(p)?;
    }
    let model = load_model(&a.model)?;
    let map = match &a.landmark_map {
        None => None,
        Some(name) => Some(match name.parse::<LandmarkMap>() {
            Ok(m) => m,
            Err(_) => {
                let text = std::fs::read_to_string(name)
                    .map_err(|e| bad_input(format!("--landmark-map {name}: not mediapipe468 or ibug68, and cannot read it as a MAP.json file: {e}")))?;
                LandmarkMap::from_json(&text, name)?
            }
        }),
    };
    let mut inputs = Vec::with_capacity(photos.len());
    for (k, path) in photos.iter().enumerate() {
        let image = read_image(path)?;
        let photo = Photo::from_image(&image);
        let (points, given) = match a.landmarks.get(k) {
            Some(l) => (read_points(l)?, true),
            None => (
                crate::face_points::points_of(&image, path, None, "--landmarks")?.0,
                false,
            ),
        };
        let name = if given {
            a.landmarks[k].display().to_string()
        } else {
            format!("the landmarks found in {}", path.display())
        };
        let this_map = match &map {
            Some(m) if given => m.clone(),
            _ => LandmarkMap::for_count(points.len()).ok_or_else(|| {
                bad_input(format!(
                    "{name}: {} points; without --landmark-map only 468 (mediapipe468) or 68 (ibug68) are known",
                    points.len()
                ))
            })?,
        };
        let correspondences = this_map
            .resolve(&model, points.len())
            .with_context(|| name.clone())?;
        inputs.push(Input {
            path: path.clone(),
            image,
            photo,
            points,
            correspondences,
        });
    }
    let options = FitOptions {
        landmarks: morphkit::face::fit::LandmarkFitOptions {
            camera: match a.camera {
                CameraArg::Orthographic => CameraKind::Orthographic,
                CameraArg::Perspective => CameraKind::Perspective { focal_px: a.focal },
            },
            rounds: match a.stage {
                StageArg::Landmarks => a.iterations.unwrap_or(10),
                StageArg::Full => 10,
            },
            components: a.components,
            prior: a.prior,
            landmark_sigma_px: a.landmark_noise,
        },
        light: morphkit::face::fit::light_fit::LightFitOptions {
            components: a.components,
            prior: a.prior,
            ..Default::default()
        },
        image: (a.stage == StageArg::Full).then(|| ImageFitOptions {
            iterations: a.iterations.unwrap_or(24),
            samples: a.samples,
            sigma: a.photo_noise,
            prior: a.prior,
            color_prior: a.prior,
            ..Default::default()
        }),
        texture_map: a.texture_map.as_ref().map(|_| a.texture_map_size),
    };
    let fit_inputs: Vec<FitInput> = inputs
        .iter()
        .map(|i| FitInput {
            photo: &i.photo,
            points: &i.points,
            correspondences: &i.correspondences,
        })
        .collect();
    let steps = options.image.as_ref().map_or(0, |o| o.iterations);
    let bar = crate::progress::bar(steps, 1, "analysis-by-synthesis iterations");
    let fit = fit_face_with_progress(&model, &fit_inputs, &options, &|n| bar.inc(n as u64))?;
    bar.finish_and_clear();

    // Converged? The landmark error against the face's size in each photo.
    let mut worst: Option<String> = None;
    for (k, (v, i)) in fit.views.iter().zip(&inputs).enumerate() {
        let limit = a.max_error * landmark_diagonal(&i.points, &i.correspondences);
        if v.landmark_error.rms_px.is_nan() || v.landmark_error.rms_px > limit {
            worst = Some(format!(
                "photo {} ({}): landmark error {:.2} px RMS exceeds --max-error {} ({limit:.2} px)",
                k + 1,
                i.path.display(),
                v.landmark_error.rms_px,
                a.max_error
            ));
        }
    }
    if let Some(w) = &worst {
        if !a.force {
            anyhow::bail!(
                "the fit did not converge: {w}; nothing written (--force writes it anyway)"
            );
        }
        eprintln!("warning: the fit did not converge: {w}; written because of --force");
    }
    let provenance = FitProvenance {
        model_file: a.model.display().to_string(),
        model_sha256: sha256_hex(&std::fs::read(&a.model)?),
        model_vertices: model.num_vertices(),
        landmark_map: inputs_map_name(&map, &inputs),
        images: inputs
            .iter()
            .map(|i| i.path.display().to_string())
            .collect(),
        converged: worst.is_none(),
        forced: worst.is_some(),
        texture_map: a.texture_map.as_ref().map(|p| p.display().to_string()),
    };
    write_atomic(&a.output, fit_to_json(&fit, &provenance).as_bytes())?;
    let face = model.instance(&fit.coefficients)?;
    if let Some(p) = &a.mesh {
        write_mesh_file(&face, p)?;
    }
    if let Some(p) = &a.texture {
        let mut textured = face.clone();
        textured.colors = fit.texture.colors.clone();
        write_mesh_file(&textured, p)?;
    }
    if let (Some(p), Some(map)) = (&a.texture_map, &fit.texture_map) {
        write_atomic(p, &encode_image(&AnyImage::U8(map.to_rgb8()), p)?)?;
    }
    if a.overlay.is_some() || a.residual.is_some() {
        let first = &inputs[0];
        let drawn = rerender(&face, &fit.views[0], &Rerender::default())?;
        if let Some(p) = &a.overlay {
            let photo = Rgb8::from_image(&first.image).into_image();
            let img = fit_overlay(
                &photo,
                &drawn.image,
                &fit.views[0],
                &face,
                &first.points,
                &first.correspondences,
            )?;
            write_atomic(p, &encode_image(&AnyImage::U8(img), p)?)?;
        }
        if let Some(p) = &a.residual {
            let img = residual_image(&Rgb8::from_image(&first.image).into_image(), &drawn.image);
            write_atomic(p, &encode_image(&AnyImage::U8(img), p)?)?;
        }
    }
    if let Some(p) = &a.plot {
        write_atomic(p, loss_chart(&fit.stages).as_bytes())?;
    }
    for (k, v) in fit.views.iter().enumerate() {
        let [yaw, pitch, roll] = v.camera.euler_deg();
        say!(
            "photo {}: landmark error {:.2} px RMS ({:.2} mean, {:.2} max), colour error {:.3} RMS, yaw {yaw:.1}° pitch {pitch:.1}° roll {roll:.1}°",
            k + 1,
            v.landmark_error.rms_px,
            v.landmark_error.mean_px,
            v.landmark_error.max_px,
            v.photometric_rms
        );
    }
    let times: Vec<String> = fit
        .stages
        .iter()
        .map(|s| format!("{} {:.1} ms", s.name, s.seconds * 1e3))
        .collect();
    say!("wrote {} ({})", a.output.display(), times.join(", "));
    Ok(())
}

fn inputs_map_name(map: &Option<LandmarkMap>, inputs: &[Input]) -> String {
    match map {
        Some(m) => m.name().to_string(),
        None => match inputs.first().map(|i| i.points.len()) {
            Some(68) => "ibug68".into(),
            _ => "mediapipe468".into(),
        },
    }
}
