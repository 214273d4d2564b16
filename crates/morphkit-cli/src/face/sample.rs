//! `morphkit face sample` and `morphkit face render`: a face of the model — the mean, a random
//! one or given coefficients — as a mesh or an image.

use super::{check_face_inputs, coefficients, load_model, write_mesh_file};
use crate::output::{check_output, write_atomic};
use anyhow::Result;
use std::path::PathBuf;
use std::time::Instant;

/// Write a face: random from the prior, or from a coefficient file.
#[derive(clap::Args)]
#[command(after_help = "Examples:
  morphkit face sample examples/data/face_model.safetensors -o face.ply
  morphkit face sample examples/data/face_model.safetensors --seed 3 --sigma 2 --save-coeffs c3.json -o face3.ply
  morphkit face sample examples/data/face_model.safetensors --sigma 0 -o mean.obj
  morphkit face sample examples/data/face_model.safetensors --coeffs c3.json -o again.ply

A random face draws every coefficient from N(0, σ²), in standard deviations of the model
(--sigma 1: the model's prior). Coefficient files are JSON {\"shape\": [...], \"color\": [...]}.")]
pub struct SampleArgs {
    /// The model file (.safetensors).
    model: PathBuf,
    /// Random seed for the coefficients.
    #[arg(long, default_value_t = 1, value_name = "N")]
    seed: u64,
    /// Standard deviation of the random coefficients, in the model's standard deviations
    /// (1: the prior; 0: the mean face).
    #[arg(long, default_value_t = 1.0)]
    sigma: f64,
    /// Use these coefficients instead of random ones.
    #[arg(long, value_name = "C.json", conflicts_with_all = ["seed", "sigma"])]
    coeffs: Option<PathBuf>,
    /// Also write the coefficients used.
    #[arg(long, value_name = "C.json")]
    save_coeffs: Option<PathBuf>,
    /// Output mesh (.ply keeps the colours; .obj and .off too).
    #[arg(short, long, value_name = "FACE.ply")]
    output: PathBuf,
}

/// Render a face of the model — the mean face, a random one, or given coefficients — with
/// the camera and light options of `morphkit render`.
#[derive(clap::Args)]
#[command(after_help = "Examples:
  morphkit face render examples/data/face_model.safetensors -o mean.png
  morphkit face render examples/data/face_model.safetensors --sigma 1 --seed 7 --yaw 25 --light 1,1,1 --shadows -o face.png
  morphkit face sample examples/data/face_model.safetensors --seed 3 --save-coeffs c3.json -o face3.ply
  morphkit face render examples/data/face_model.safetensors --coeffs c3.json --supersample 3 -o face3.png
  morphkit face fit examples/data/face_model.safetensors examples/data/grace_hopper.jpg -o fit.json
  morphkit face render examples/data/face_model.safetensors --fit fit.json --yaw 30 --composite examples/data/grace_hopper.jpg -o turned.png
  morphkit face render examples/data/face_model.safetensors --fit fit.json --attribute examples/data/smile.json --amount 2 --texture model -o smile.png

With --fit (a `face fit` result) the face is drawn as the fit saw it, in an image of the photo's
size (unless --size): --yaw/--pitch/--roll turn it further about its centre, --light/--ambient
replace the fitted light, and --composite draws it into the photo with a soft edge.")]
pub struct RenderArgs {
    /// The model file (.safetensors).
    model: PathBuf,
    /// Random seed for the coefficients.
    #[arg(long, default_value_t = 1, value_name = "N")]
    seed: u64,
    /// Standard deviation of the random coefficients, in the model's standard deviations
    /// (1: the prior; 0, the default: the mean face).
    #[arg(long, default_value_t = 0.0)]
    sigma: f64,
    /// Render the face with these coefficients.
    #[arg(long, value_name = "C.json", conflicts_with_all = ["seed", "sigma"])]
    coeffs: Option<PathBuf>,
    /// Render a fitted face (`face fit`'s FIT.json): its coefficients, camera and light.
    #[arg(long, value_name = "FIT.json", conflicts_with_all = ["seed", "sigma", "coeffs"])]
    fit: Option<PathBuf>,
    /// Change the fitted face along an attribute direction (`face attribute`).
    #[arg(long, value_name = "DIR.json", requires = "fit")]
    attribute: Option<PathBuf>,
    /// How far along --attribute, in label units.
    #[arg(
        long,
        default_value_t = 1.0,
        value_name = "A",
        allow_hyphen_values = true
    )]
    amount: f64,
    /// With --fit: the colours read from the photo (extracted) or the model's fitted colours.
    #[arg(long, value_enum, default_value_t = super::render_fit::TextureArg::Extracted)]
    texture: super::render_fit::TextureArg,
    /// With --fit: the texture map `face fit --texture-map` wrote; the face's colours are read
    /// from it per pixel (the model needs texture coordinates). Not with --texture model.
    #[arg(long, value_name = "MAP.png", requires = "fit")]
    texture_map: Option<PathBuf>,
    /// With --fit: draw the face into this photo (the fitted one, usually).
    #[arg(long, value_name = "PHOTO", requires = "fit")]
    composite: Option<PathBuf>,
    /// Width of the soft edge of --composite, pixels (default: 1.5 % of the shorter side).
    #[arg(long, value_name = "PX")]
    feather: Option<f64>,
    /// Output image; its extension chooses the format.
    #[arg(short, long = "output", value_name = "FACE.png")]
    output: PathBuf,
    #[command(flatten)]
    view: crate::render::View,
}

pub fn sample(a: SampleArgs) -> Result<()> {
    let t = Instant::now();
    let m = load_model(&a.model)?;
    let loaded = t.elapsed().as_secs_f64();
    let inputs = check_face_inputs(&a.output, &a.model, a.coeffs.as_deref(), a.sigma)?;
    let c = coefficients(&m, a.coeffs.as_deref(), a.seed, a.sigma)?;
    let t1 = Instant::now();
    let face = m.instance(&c)?;
    write_mesh_file(&face, &a.output)?;
    let made = t1.elapsed().as_secs_f64();
    if let Some(p) = &a.save_coeffs {
        check_output(p, &inputs)?;
        write_atomic(p, c.to_json().as_bytes())?;
    }
    say!(
        "wrote {}: {} vertices (model read in {:.3} s, face made and written in {:.3} s)",
        a.output.display(),
        face.positions.len(),
        loaded,
        made
    );
    Ok(())
}

pub fn render_face(a: RenderArgs) -> Result<()> {
    if let Some(fit) = &a.fit {
        return super::render_fit::render_fit(
            &super::render_fit::FitRender {
                model: &a.model,
                fit,
                attribute: a.attribute.as_deref(),
                amount: a.amount,
                texture: a.texture,
                texture_map: a.texture_map.as_deref(),
                composite: a.composite.as_deref(),
                feather: a.feather,
                output: &a.output,
            },
            &a.view,
        );
    }
    let prepared = a.view.prepare()?;
    morphkit::raster::io::output_format(&a.output)?;
    check_face_inputs(&a.output, &a.model, a.coeffs.as_deref(), a.sigma)?;
    let m = load_model(&a.model)?;
    let c = coefficients(&m, a.coeffs.as_deref(), a.seed, a.sigma)?;
    let face = m.instance(&c)?;
    crate::render::render_to_file(
        &face,
        &a.model.display().to_string(),
        &a.view,
        &prepared,
        &a.output,
    )
}
