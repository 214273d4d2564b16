//! `morphkit face info`: a model's summary and its variance-explained chart.

use super::load_model;
use crate::output::{check_not_input, write_atomic};
use anyhow::Result;
use morphkit::face::variance_chart::variance_svg;
use morphkit::face::FaceModel;
use std::path::{Path, PathBuf};

/// Print a model's summary; optionally plot its variance-explained curve.
#[derive(clap::Args)]
pub struct InfoArgs {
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
    let mut parts = vec![("shape", &m.shape), ("colour", &m.color)];
    if m.has_expression() {
        parts.push(("expression", &m.expression));
    }
    for (name, p) in parts {
        let ve = p.variance_explained();
        let at = |k: usize| {
            ve.get(k.min(ve.len()).saturating_sub(1))
                .copied()
                .unwrap_or(0.0)
                * 100.0
        };
        say!(
            "  {name:<10} {} components, σ₁ = {:.4}, total variance {:.4}; explained by 1/5/10/all: {:.1} % / {:.1} % / {:.1} % / {:.1} %",
            p.num_components(),
            p.sigma.first().unwrap_or(&0.0),
            p.total_variance,
            at(1),
            at(5),
            at(10),
            at(ve.len())
        );
    }
}

pub fn info(a: InfoArgs) -> Result<()> {
    let m = load_model(&a.model)?;
    summary(&a.model, &m);
    if let Some(plot) = &a.plot {
        check_not_input(plot, &[&a.model])?;
        write_atomic(plot, variance_svg(&m).as_bytes())?;
        say!("wrote {}", plot.display());
    }
    Ok(())
}
