//! `morphkit face synth`: a synthetic population of registered faces and its labels.

use super::write_mesh_file;
use crate::failure::bad_input;
use crate::output::write_atomic;
use anyhow::{Context, Result};
use morphkit::face::synth::{face_file_name, labels_csv, Generator};
use std::path::PathBuf;
use std::time::Instant;

/// Write a synthetic population of registered faces (binary PLY with vertex colours) and
/// labels.csv. The faces are synthetic: MediaPipe's canonical face, subdivided, deformed by
/// smooth random bumps and painted.
#[derive(clap::Args)]
#[command(after_help = "Examples:
  morphkit face synth --count 40 --subdivisions 1 -o faces/
  morphkit face synth --count 10 --seed 7 --subdivisions 0 -o coarse/

Writes face_0000.ply, face_0001.ply, … (binary PLY, vertex colours, cm; vertices 0–467 are
MediaPipe's canonical landmarks) and labels.csv (file,weight,masculinity,smile). The default,
200 faces of 28 881 vertices, writes 1.8 MB per face (360 MB).")]
pub struct SynthArgs {
    /// Number of faces.
    #[arg(long, default_value_t = 200, value_name = "N")]
    count: usize,
    /// Random seed (the population is deterministic given it).
    #[arg(long, default_value_t = 1, value_name = "N")]
    seed: u64,
    /// Subdivision levels of the 468-vertex canonical face (0: 468 vertices; 1: 1 833; 2:
    /// 7 257; 3: 28 881; 4: 115k; at most 5).
    #[arg(long, default_value_t = 3, value_name = "LEVELS")]
    subdivisions: u32,
    /// Output folder (created if needed).
    #[arg(short, long, value_name = "DIR")]
    output: PathBuf,
}

pub fn synth(a: SynthArgs) -> Result<()> {
    if a.count == 0 {
        return Err(bad_input("--count must be at least 1"));
    }
    if a.subdivisions > 5 {
        return Err(bad_input(format!(
            "--subdivisions {} is too many (at most 5: 462k vertices)",
            a.subdivisions
        )));
    }
    // The file name and labels of every face are held until labels.csv is written.
    let per_face = std::mem::size_of::<String>() + std::mem::size_of::<[f64; 3]>() + 64;
    crate::limits::check_memory(
        &format!("--count {}", a.count),
        a.count as u128 * per_face as u128,
    )?;
    crate::output::check_writable_folder(&a.output)?;
    let t = Instant::now();
    std::fs::create_dir_all(&a.output)
        .with_context(|| format!("cannot create '{}'", a.output.display()))?;
    let g = Generator::new(a.subdivisions);
    let mut names = Vec::with_capacity(a.count);
    let mut labels = Vec::with_capacity(a.count);
    // In batches, so that memory stays bounded for big populations.
    for start in (0..a.count).step_by(32) {
        let end = (start + 32).min(a.count);
        let faces: Vec<_> = (start..end)
            .map(|i| (i, g.face(a.seed, i as u64)))
            .collect();
        for (i, f) in faces {
            let name = face_file_name(i);
            write_mesh_file(&f.mesh, &a.output.join(&name))?;
            names.push(name);
            labels.push(f.labels);
        }
    }
    write_atomic(
        &a.output.join("labels.csv"),
        labels_csv(&names, &labels).as_bytes(),
    )?;
    // Faces of an earlier, bigger population would mix with this one in `face build`.
    let stale = crate::output::remove_stale(&a.output, a.count, ("face_", ".ply"), face_file_name)?;
    say!(
        "wrote {} synthetic faces ({} vertices, {} triangles each) and labels.csv to {} in {:.2} s{}",
        a.count,
        g.num_vertices(),
        g.triangles().len(),
        a.output.display(),
        t.elapsed().as_secs_f64(),
        match stale {
            0 => String::new(),
            n => format!(" (and removed {n} faces of an earlier, bigger population)"),
        }
    );
    Ok(())
}
