//! `morphkit face attribute` and `morphkit face edit`: attribute directions learnt from
//! labelled faces, and faces moved along them.

use super::{load_coeffs, load_mesh, load_model, write_mesh_file};
use crate::failure::bad_input;
use crate::output::{check_output, write_atomic};
use anyhow::Result;
use morphkit::face::attributes::{attribute_direction, AttributeDirection};
use morphkit::face::Labels;
use std::path::{Path, PathBuf};

/// Learn an attribute direction ΔS, ΔT from labelled faces.
#[derive(clap::Args)]
#[command(after_help = "Examples:
  morphkit face synth --count 40 --subdivisions 0 -o faces/
  morphkit face attribute examples/data/face_model.safetensors --labels faces/labels.csv --column smile -o smile.json
  morphkit face attribute examples/data/face_model.safetensors --faces faces/ --labels faces/labels.csv --column weight -o weight.json

ΔS is the least-squares slope of the faces on the centred labels: adding amount·ΔS raises a
face's label by amount. The faces must be registered with the model. The labels file's face
names are relative to --faces, by default the labels file's own folder.")]
pub struct AttributeArgs {
    /// The model file (.safetensors).
    model: PathBuf,
    /// Folder of the labelled faces (file names as in the labels file) [default: the labels
    /// file's folder].
    #[arg(long, value_name = "DIR")]
    faces: Option<PathBuf>,
    /// Labels CSV: `file,NAME,…`, one line per face.
    #[arg(long, value_name = "L.csv")]
    labels: PathBuf,
    /// The label column to learn.
    #[arg(long, value_name = "NAME")]
    column: String,
    /// Output direction file (.json).
    #[arg(short, long, value_name = "DIR.json")]
    output: PathBuf,
}

/// Move a face along an attribute direction.
#[derive(clap::Args)]
#[command(after_help = "Examples:
  morphkit face edit examples/data/face_model.safetensors --attribute examples/data/smile.json --amount 2 -o smiling.ply
  morphkit face sample examples/data/face_model.safetensors --seed 3 --save-coeffs c3.json -o face3.ply
  morphkit face edit examples/data/face_model.safetensors --coeffs c3.json --attribute examples/data/smile.json --amount -1 \\
      --save-coeffs c3_glum.json -o glum.ply")]
pub struct EditArgs {
    /// The model file (.safetensors).
    model: PathBuf,
    /// The face's coefficients (default: the mean face).
    #[arg(long, value_name = "C.json")]
    coeffs: Option<PathBuf>,
    /// The direction file from `morphkit face attribute`.
    #[arg(long, value_name = "DIR.json")]
    attribute: PathBuf,
    /// How far, in label units (negative: towards lower labels).
    #[arg(long, allow_hyphen_values = true, value_name = "A")]
    amount: f64,
    /// Also write the edited coefficients.
    #[arg(long, value_name = "C.json")]
    save_coeffs: Option<PathBuf>,
    /// Output mesh (.ply keeps the colours; .obj and .off too).
    #[arg(short, long, value_name = "FACE.ply")]
    output: PathBuf,
}

pub fn attribute(a: AttributeArgs) -> Result<()> {
    let m = load_model(&a.model)?;
    check_output(&a.output, &[&a.model, &a.labels])?;
    let labels = Labels::read(&a.labels)?;
    let values = labels.column(&a.column)?;
    let folder = match &a.faces {
        Some(dir) => dir.clone(),
        None => a
            .labels
            .parent()
            .map_or_else(|| PathBuf::from("."), Path::to_path_buf),
    };
    let mut faces = Vec::with_capacity(labels.rows.len());
    for (file, _) in &labels.rows {
        let path = folder.join(file);
        if !path.is_file() {
            return Err(bad_input(format!(
                "{}: face {file} is listed but {} does not exist",
                a.labels.display(),
                path.display()
            )));
        }
        let mesh = load_mesh(&path)?;
        m.check_registered(&mesh, &path.display().to_string())?;
        faces.push(mesh);
    }
    let d = attribute_direction(&m, &faces, &values, &a.column)?;
    write_atomic(&a.output, d.to_json().as_bytes())?;
    let norm =
        |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / (v.len().max(1) / 3) as f64).sqrt();
    say!(
        "wrote {}: attribute {} from {} faces (label mean {:.4}, std {:.4}); rms ΔS {:.4} {} and rms ΔT {:.4} per vertex per label unit",
        a.output.display(),
        a.column,
        faces.len(),
        d.label_mean,
        d.label_std,
        norm(&d.shape),
        m.units,
        norm(&d.color)
    );
    Ok(())
}

pub fn edit(a: EditArgs) -> Result<()> {
    let m = load_model(&a.model)?;
    let mut inputs: Vec<&Path> = vec![&a.model, &a.attribute];
    if let Some(c) = &a.coeffs {
        inputs.push(c);
    }
    check_output(&a.output, &inputs)?;
    if !a.amount.is_finite() {
        return Err(bad_input(format!("--amount {} is not finite", a.amount)));
    }
    let c = match &a.coeffs {
        Some(p) => load_coeffs(p)?,
        None => m.mean_coefficients(),
    };
    let file = a.attribute.display().to_string();
    let text = std::fs::read_to_string(&a.attribute)
        .map_err(|e| bad_input(format!("{file}: cannot read: {e}")))?;
    let d = AttributeDirection::from_json(&text, &file)?;
    d.check(&m, &file)?;
    let (face, moved) = d.apply(&m, &c, a.amount)?;
    write_mesh_file(&face, &a.output)?;
    if let Some(p) = &a.save_coeffs {
        check_output(p, &inputs)?;
        write_atomic(p, moved.to_json().as_bytes())?;
    }
    say!(
        "wrote {}: {} moved by {} along {}",
        a.output.display(),
        a.coeffs
            .as_ref()
            .map_or("the mean face".into(), |p| p.display().to_string()),
        a.amount,
        d.attribute
    );
    Ok(())
}
