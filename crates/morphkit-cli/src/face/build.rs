//! `morphkit face build`: a model from registered meshes.

use super::load_mesh;
use crate::failure::bad_input;
use crate::output::{check_output, write_atomic};
use anyhow::Result;
use morphkit::face::build::landmark_ids;
use morphkit::face::model_file::encode_model;
use morphkit::face::{BuildOptions, ComponentCount, ModelBuilder};
use morphkit::mesh::MeshFormat;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Build a model from registered meshes (same vertices and triangles).
#[derive(clap::Args)]
#[command(after_help = "Examples:
  morphkit face synth --count 40 --subdivisions 1 -o faces/
  morphkit face build faces/ -o model.safetensors
  morphkit face build faces/ --variance 0.98 -o model98.safetensors
  morphkit face build faces/face_0000.ply faces/face_0001.ply faces/face_0002.ply --no-align --components 2 -o tiny.safetensors

Shape and colour PCAs of the (Procrustes-aligned) meshes; coefficients of the model are in
standard deviations. The model file is safetensors (see the README).")]
pub struct BuildArgs {
    /// Mesh files, or folders whose .ply/.obj/.off/.stl files are all used (sorted by name).
    #[arg(required = true)]
    inputs: Vec<PathBuf>,
    /// Align the shapes by similarity Procrustes first (the default).
    #[arg(long, overrides_with = "no_align")]
    align: bool,
    /// Do not align the shapes.
    #[arg(long)]
    no_align: bool,
    /// Keep the first K components (shape and colour).
    #[arg(long, value_name = "K", conflicts_with = "variance")]
    components: Option<usize>,
    /// Keep the fewest components explaining this fraction of the variance (e.g. 0.98).
    /// Without --components or --variance, every component is kept (at most m − 1).
    #[arg(long, value_name = "FRACTION")]
    variance: Option<f64>,
    /// Vertices 0..N are the model's landmarks (default: 468, MediaPipe's ids, if the
    /// meshes have that many vertices; 0 for none).
    #[arg(long, value_name = "N")]
    landmarks: Option<u32>,
    /// The length unit of the meshes, recorded in the model (cm for `face synth`'s faces);
    /// nothing is scaled.
    #[arg(long, default_value = "cm", value_name = "UNIT")]
    units: String,
    /// Output model file (.safetensors).
    #[arg(short, long, value_name = "MODEL")]
    output: PathBuf,
}

/// The mesh files of a folder, sorted by name.
fn mesh_files(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| bad_input(format!("{}: cannot read the folder: {e}", dir.display())))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file() && MeshFormat::from_path(p).is_some())
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(bad_input(format!(
            "{}: no mesh files (.ply, .obj, .off, .stl, .gltf, .glb) in the folder",
            dir.display()
        )));
    }
    Ok(files)
}

pub fn build(a: BuildArgs) -> Result<()> {
    let t = Instant::now();
    let mut files = Vec::new();
    for input in &a.inputs {
        if input.is_dir() {
            files.extend(mesh_files(input)?);
        } else {
            files.push(input.clone());
        }
    }
    let inputs: Vec<&Path> = files.iter().map(PathBuf::as_path).collect();
    check_output(&a.output, &inputs)?;
    let components = match (a.components, a.variance) {
        (Some(k), _) => ComponentCount::Fixed(k),
        (None, Some(f)) => ComponentCount::Variance(f),
        (None, None) => ComponentCount::All,
    };
    let mut options = BuildOptions {
        align: !a.no_align,
        components,
        units: a.units.clone(),
        ..Default::default()
    };
    let mut builder: Option<ModelBuilder> = None;
    for f in &files {
        let mesh = load_mesh(f)?;
        let b = builder.get_or_insert_with(|| {
            options.landmarks = landmark_ids(a.landmarks, mesh.positions.len());
            ModelBuilder::new(options.clone())
        });
        b.add(mesh, &f.display().to_string())?;
    }
    let builder = builder.ok_or_else(|| bad_input("no faces given"))?;
    let read = t.elapsed().as_secs_f64();
    let model = builder.finish()?;
    let built = t.elapsed().as_secs_f64() - read;
    let bytes = encode_model(&model);
    write_atomic(&a.output, &bytes)?;
    say!(
        "wrote {}: {} faces, {} vertices, {} shape and {} colour components ({:.1} % and {:.1} % of the variance), {} MB; read {:.2} s, built {:.2} s",
        a.output.display(),
        files.len(),
        model.num_vertices(),
        model.shape.num_components(),
        model.color.num_components(),
        100.0 * model.shape.variance_explained().last().unwrap_or(&0.0),
        100.0 * model.color.variance_explained().last().unwrap_or(&0.0),
        bytes.len() / 1_000_000,
        read,
        built
    );
    Ok(())
}
