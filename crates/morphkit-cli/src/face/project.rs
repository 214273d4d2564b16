//! `morphkit face project`: a registered mesh projected onto the model.

use super::{load_mesh, load_model, write_mesh_file};
use crate::output::{check_output, write_atomic};
use anyhow::Result;
use std::path::{Path, PathBuf};

/// Project a registered mesh onto the model (least squares with the prior).
#[derive(clap::Args)]
#[command(after_help = "Examples:
  morphkit face project examples/data/face_model.safetensors examples/data/face.ply --save-coeffs c.json -o recon.ply
  morphkit face project examples/data/face_model.safetensors examples/data/face.ply --prior 0.5 --save-coeffs c_prior.json

Prints the RMS vertex distance (model units) and colour difference of the reconstruction.")]
pub struct ProjectArgs {
    /// The model file (.safetensors).
    model: PathBuf,
    /// The face: a mesh registered with the model (its vertex count and order, e.g. a `face
    /// synth` face for a model built from them).
    face: PathBuf,
    /// Prior weight λ (units of σ², e.g. cm²): minimises ‖S(α) − S‖² + λ‖α‖². 0: plain
    /// least squares.
    #[arg(long, default_value_t = 0.0, value_name = "λ")]
    prior: f64,
    /// Write the coefficients.
    #[arg(long, value_name = "C.json", required = true)]
    save_coeffs: PathBuf,
    /// Also write the reconstruction (in the input's frame).
    #[arg(short, long, value_name = "RECON.ply")]
    output: Option<PathBuf>,
}

pub fn project(a: ProjectArgs) -> Result<()> {
    let m = load_model(&a.model)?;
    let inputs: Vec<&Path> = vec![&a.model, &a.face];
    check_output(&a.save_coeffs, &inputs)?;
    let mesh = load_mesh(&a.face)?;
    m.check_registered(&mesh, &a.face.display().to_string())?;
    let p = m.project(&mesh, a.prior)?;
    write_atomic(&a.save_coeffs, p.coefficients.to_json().as_bytes())?;
    if let Some(o) = &a.output {
        check_output(o, &inputs)?;
        write_mesh_file(&p.reconstruction, o)?;
    }
    say!(
        "projected {}: rms vertex distance {:.6} {}, rms colour difference {:.6}; wrote {}",
        a.face.display(),
        p.rms_distance,
        m.units,
        p.rms_color,
        a.save_coeffs.display()
    );
    Ok(())
}
