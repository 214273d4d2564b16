//! `morphkit face import-bfm`: a Basel Face Model file as a model file.

use crate::output::{check_output, write_atomic};
use anyhow::Result;
use morphkit::face::model_file::encode_model;
use std::path::PathBuf;
use std::time::Instant;

/// Import a Basel Face Model 2017/2019 .h5 file (shape, colour and expression PCAs) as a
/// model file.
#[derive(clap::Args)]
#[command(after_help = "Examples:
  morphkit face import-bfm examples/data/bfm_fixture.h5 -o bfm.safetensors
  morphkit face import-bfm examples/data/bfm_fixture.h5 --units cm -o bfm_cm.safetensors

With the real model (register at the University of Basel to download it) the same command
reads model2019_bfm.h5 or model2017-1_face12_nomouth.h5; examples/data/bfm_fixture.h5 is a
tiny file of 5 vertices in the same layout.

BFM coefficients are standard deviations like ours (statismo stores unit eigenvectors and
eigenvalues); the expression mean is folded into the shape mean.")]
pub struct ImportBfmArgs {
    /// The Basel Face Model file (.h5).
    input: PathBuf,
    /// The length unit of the imported model: mm (the BFM's own), cm (like the synthetic
    /// faces) or m.
    #[arg(long, default_value = "mm", value_parser = ["mm", "cm", "m"])]
    units: String,
    /// Output model file (.safetensors).
    #[arg(short, long, value_name = "MODEL")]
    output: PathBuf,
}

pub fn import_bfm(a: ImportBfmArgs) -> Result<()> {
    check_output(&a.output, &[&a.input])?;
    let t = Instant::now();
    let m = morphkit::face::bfm::import_bfm(&a.input, &a.units)?;
    let read = t.elapsed().as_secs_f64();
    let bytes = encode_model(&m);
    write_atomic(&a.output, &bytes)?;
    say!(
        "wrote {} ({} MB) from {} in {:.2} s",
        a.output.display(),
        bytes.len() / 1_000_000,
        a.input.display(),
        read
    );
    super::info::summary(&a.output, &m);
    Ok(())
}
