//! `morphkit face`: the 3D morphable face model — make a synthetic population, build a model,
//! inspect it, sample, project, learn and apply attribute directions.

use crate::failure::bad_input;
use crate::output::{check_output, write_atomic};
use anyhow::Result;
use clap::Subcommand;
use morphkit::face::model_file::read_model;
use morphkit::face::{Coefficients, FaceModel};
use morphkit::mesh::{encode_mesh, read_mesh, Mesh, MeshFormat, WriteOptions};
use std::path::Path;

mod attribute;
mod build;
mod fit;
mod import_bfm;
mod info;
mod project;
mod render_fit;
mod sample;
mod synth;

/// The 3D morphable face model (Blanz & Vetter 1999): S = S̄ + Σ αᵢσᵢsᵢ, T = T̄ + Σ βᵢρᵢtᵢ.
#[derive(clap::Args)]
#[command(after_help = "Examples:
  morphkit face synth --count 40 --seed 1 --subdivisions 1 -o faces/
  morphkit face build faces/ --variance 0.98 -o model.safetensors
  morphkit face info model.safetensors --plot variance.svg
  morphkit face sample model.safetensors --seed 3 --save-coeffs c.json -o face.ply
  morphkit face project model.safetensors faces/face_0007.ply --save-coeffs c7.json -o recon.ply
  morphkit face attribute model.safetensors --faces faces/ --labels faces/labels.csv --column smile -o smile.json
  morphkit face edit model.safetensors --coeffs c7.json --attribute smile.json --amount 2 -o smiling.ply
  morphkit face render model.safetensors --coeffs c7.json --yaw 20 --light 1,1,1 -o face7.png
  morphkit face import-bfm examples/data/bfm_fixture.h5 -o bfm.safetensors
  morphkit face fit examples/data/face_model.safetensors examples/data/grace_hopper.jpg -o fit.json --overlay check.png
  morphkit face render examples/data/face_model.safetensors --fit fit.json --yaw 30 --composite examples/data/grace_hopper.jpg -o turned.png

Coefficients are in standard deviations (prior exp(-|α|²/2)); coefficient files are JSON
{\"shape\": [...], \"color\": [...]} (plus \"expression\": [...] for a model with an
expression basis, such as an imported Basel Face Model). The model file is safetensors (see the README).")]
pub struct Args {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    Synth(synth::SynthArgs),
    Build(build::BuildArgs),
    Info(info::InfoArgs),
    Sample(sample::SampleArgs),
    Project(project::ProjectArgs),
    Attribute(attribute::AttributeArgs),
    Edit(attribute::EditArgs),
    Fit(fit::FitArgs),
    Render(sample::RenderArgs),
    ImportBfm(import_bfm::ImportBfmArgs),
}

pub fn run(args: Args) -> Result<()> {
    match args.command {
        Command::Synth(a) => synth::synth(a),
        Command::Build(a) => build::build(a),
        Command::Info(a) => info::info(a),
        Command::Sample(a) => sample::sample(a),
        Command::Project(a) => project::project(a),
        Command::Attribute(a) => attribute::attribute(a),
        Command::Edit(a) => attribute::edit(a),
        Command::Fit(a) => fit::fit(a),
        Command::Render(a) => sample::render_face(a),
        Command::ImportBfm(a) => import_bfm::import_bfm(a),
    }
}

fn mesh_format(path: &Path) -> Result<MeshFormat> {
    MeshFormat::from_path(path).ok_or_else(|| {
        bad_input(format!(
            "output '{}': unknown mesh extension; expected .ply, .obj, .off, .stl, .gltf or .glb",
            path.display()
        ))
    })
}

pub fn write_mesh_file(mesh: &Mesh, path: &Path) -> Result<()> {
    let encoded = encode_mesh(mesh, mesh_format(path)?, &WriteOptions::default())?;
    for w in &encoded.warnings {
        eprintln!("warning: {}: {w}", path.display());
    }
    write_atomic(path, &encoded.bytes)
}

pub fn load_model(path: &Path) -> Result<FaceModel> {
    Ok(read_model(path)?)
}

pub fn load_mesh(path: &Path) -> Result<Mesh> {
    Ok(read_mesh(path)?)
}

pub fn load_coeffs(path: &Path) -> Result<Coefficients> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| bad_input(format!("{}: cannot read: {e}", path.display())))?;
    Ok(Coefficients::from_json(&text, &path.display().to_string())?)
}

/// The checks `face sample` and `face render` share: the output overwrites neither the model
/// nor the coefficients file, and `--sigma` is a finite number ≥ 0. Returns the input files.
pub fn check_face_inputs<'a>(
    output: &Path,
    model: &'a Path,
    coeffs: Option<&'a Path>,
    sigma: f64,
) -> Result<Vec<&'a Path>> {
    let mut inputs: Vec<&Path> = vec![model];
    inputs.extend(coeffs);
    check_output(output, &inputs)?;
    if !sigma.is_finite() || sigma < 0.0 {
        return Err(bad_input(format!("--sigma {sigma} must be finite and ≥ 0")));
    }
    Ok(inputs)
}

/// The coefficients of `--coeffs`, or random ones from the prior scaled by `sigma`.
pub fn coefficients(
    m: &FaceModel,
    coeffs: Option<&Path>,
    seed: u64,
    sigma: f64,
) -> Result<Coefficients> {
    Ok(match coeffs {
        Some(p) => load_coeffs(p)?,
        None => m.sample(seed, sigma),
    })
}
