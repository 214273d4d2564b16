//! `morphkit face info`: a model's summary and its variance-explained chart.

use super::load_model;
use crate::output::{check_output, write_atomic};
use anyhow::Result;
use morphkit::face::variance_chart::variance_svg;
use morphkit::face::FaceModel;
use std::path::{Path, PathBuf};

/// Print a model's summary; optionally plot its variance-explained curve.
#[derive(clap::Args)]
#[command(after_help = "Examples:
  morphkit face info examples/data/face_model.safetensors
  morphkit face info examples/data/face_model.safetensors --plot variance.svg

Per part (shape, colour, expression): the number of components; σ₁, the first component's
standard deviation as the length of its effect on the whole shape vector (x₁, y₁, z₁, …; model
units, e.g. cm) or colour vector, with that effect's RMS per vertex (σ₁ / √n); the total
variance; and the fraction of it the first 1, 5, 10 and all components explain.")]
pub struct InfoArgs {
    /// The model file (.safetensors, from `face build` or `face import-bfm`).
    model: PathBuf,
    /// Write the cumulative variance explained as an SVG.
    #[arg(long, value_name = "OUT.svg")]
    plot: Option<PathBuf>,
}

/// The summary that `face info` prints (and `face import-bfm` after writing).
pub fn summary(path: &Path, m: &FaceModel) {
    say!("{}", path.display());
    say!("  vertices      {}", m.num_vertices());
    say!("  triangles     {}", m.triangles.len());
    say!("  landmarks     {}", m.landmarks.len());
    say!("  units         {}", m.units);
    say!("  aligned       {}", m.is_aligned());
    say!("  training set  {} faces", m.training_files.len());
    if !m.source.is_empty() {
        say!("  source        {}", m.source);
    }
    // σᵢ is the length of component i's effect on the whole 3n-vector (x₁, y₁, z₁, …), not a
    // per-vertex size: σᵢ/√n is that effect's RMS per vertex.
    let n = m.num_vertices();
    let units = |u: &str| {
        if u.is_empty() {
            String::new()
        } else {
            format!(" {u}")
        }
    };
    let length = units(&m.units);
    let squared = if m.units.is_empty() {
        String::new()
    } else {
        format!(" {}²", m.units)
    };
    let mut parts = vec![
        ("shape", &m.shape, length.as_str(), squared.as_str()),
        ("colour", &m.color, "", ""),
    ];
    if m.has_expression() {
        parts.push((
            "expression",
            &m.expression,
            length.as_str(),
            squared.as_str(),
        ));
    }
    for (name, p, unit, unit2) in parts {
        let ve = p.variance_explained();
        let at = |k: usize| {
            ve.get(k.min(ve.len()).saturating_sub(1))
                .copied()
                .unwrap_or(0.0)
                * 100.0
        };
        let sigma = p.sigma.first().copied().unwrap_or(0.0);
        say!(
            "  {name:<10} {} components, σ₁ = {:.4}{unit} over all {n} vertices (RMS {:.4}{unit} per vertex), total variance {:.4}{unit2}; explained by 1/5/10/all: {:.1} % / {:.1} % / {:.1} % / {:.1} %",
            p.num_components(),
            sigma,
            sigma / (n.max(1) as f64).sqrt(),
            p.total_variance,
            at(1),
            at(5),
            at(10),
            at(ve.len())
        );
    }
    say!("  σ₁: the first component's standard deviation, as the length of its effect on all the vertices' coordinates (colours: RGB, 0–1) together");
}

pub fn info(a: InfoArgs) -> Result<()> {
    let m = load_model(&a.model)?;
    summary(&a.model, &m);
    if let Some(plot) = &a.plot {
        check_output(plot, &[&a.model])?;
        write_atomic(plot, variance_svg(&m).as_bytes())?;
        say!("wrote {}", plot.display());
    }
    Ok(())
}
