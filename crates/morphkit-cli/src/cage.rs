//! `morphkit cage`: cages (deformation handles) for meshes — make one around a mesh.

use crate::failure::bad_input;
use crate::output::{check_not_input, write_atomic};
use anyhow::Result;
use clap::Subcommand;
use morphkit::cage::distance::min_distance;
use morphkit::cage::make::{box_cage, make_cage, MakeOptions};
use morphkit::cage::{Cage3, CageError};
use morphkit::mesh::{encode_mesh, read_mesh, Mesh, MeshFormat, WriteOptions};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Cages: coarse closed triangle meshes whose vertices drive the deformation of a model.
#[derive(clap::Args)]
#[command(after_help = "Examples:
  morphkit cage make dragon.ply --faces 500 -o cage.obj
  morphkit cage make part.stl --box 3 --margin 0.05 -o box.obj

A cage is any closed mesh file (.obj, .ply, .stl, .off) of triangles, counter-clockwise
seen from outside.")]
pub struct Args {
    #[command(subcommand)]
    command: CageCommand,
}

#[derive(Subcommand)]
enum CageCommand {
    /// Make a cage around a mesh: a coarse envelope following its shape (--faces N) or its
    /// subdivided bounding box (--box K). Every vertex of the mesh is inside (checked).
    Make(MakeArgs),
}

#[derive(clap::Args)]
#[command(group(clap::ArgGroup::new("kind").required(true).args(["faces", "box_divisions"])))]
struct MakeArgs {
    /// The mesh (.obj, .ply, .stl or .off).
    mesh: PathBuf,
    /// At most this many triangles, following the shape: a voxel envelope simplified by
    /// quadric edge collapse that keeps every mesh vertex inside with the margin.
    #[arg(long, value_name = "N")]
    faces: Option<usize>,
    /// The bounding box instead, each side divided into K × K squares (12·K² triangles).
    #[arg(long = "box", value_name = "K")]
    box_divisions: Option<usize>,
    /// The smallest distance between the mesh's vertices and the cage, as a fraction of
    /// the mesh's bounding-box diagonal (for --box: how far the box is enlarged).
    #[arg(long, value_name = "M", default_value_t = 0.02)]
    margin: f64,
    /// For --faces: voxels along the mesh's longest side for the initial envelope (4–512;
    /// default 3·√N, clamped to 16–128). Finer follows thin parts better, but is slower.
    #[arg(long, value_name = "R")]
    resolution: Option<usize>,
    /// Output cage file; its extension chooses the format.
    #[arg(short, long = "output", value_name = "CAGE")]
    output: PathBuf,
}

pub fn run(args: Args) -> Result<()> {
    match args.command {
        CageCommand::Make(a) => make(a),
    }
}

fn make(args: MakeArgs) -> Result<()> {
    check_not_input(&args.output, &[&args.mesh])?;
    let format = MeshFormat::from_path(&args.output).ok_or_else(|| {
        bad_input(format!(
            "output '{}': unknown mesh extension; expected .obj, .ply, .stl or .off",
            args.output.display()
        ))
    })?;
    if !(args.margin.is_finite() && args.margin >= 0.0) {
        return Err(bad_input(format!(
            "--margin {}: expected a finite fraction ≥ 0 of the bounding-box diagonal",
            args.margin
        )));
    }
    let mesh = read_mesh(&args.mesh).map_err(morphkit::Error::from)?;
    let name = args.mesh.display();
    let Some(bbox) = mesh.bounding_box() else {
        return Err(bad_input(format!("{name}: the mesh has no vertices")));
    };
    let diagonal = (0..3)
        .map(|k| (bbox[1][k] - bbox[0][k]).powi(2))
        .sum::<f64>()
        .sqrt();
    let margin = args.margin * diagonal;
    let start = Instant::now();
    let cage = match (args.faces, args.box_divisions) {
        (Some(faces), _) => {
            let triangles: Vec<[u32; 3]> = mesh.triangles().collect();
            let options = MakeOptions {
                faces,
                margin,
                resolution: args.resolution,
            };
            make_cage(&mesh.positions, &triangles, &options).map_err(|e| explain(e, &name))?
        }
        (None, Some(k)) => box_cage(bbox, k, margin).map_err(|e| explain(e, &name))?,
        (None, None) => unreachable!("clap requires --faces or --box"),
    };
    let seconds = start.elapsed().as_secs_f64();
    write_cage(&cage, &args.output, format)?;
    let distance = min_distance(&mesh.positions, &cage).map_or(f64::NAN, |(d, _)| d);
    say!(
        "cage: {} vertices, {} faces; every one of the {} mesh vertices inside; \
         min distance from the mesh to the cage {distance:.6} ({:.4} of the diagonal); made in {seconds:.2} s",
        cage.vertices.len(),
        cage.triangles.len(),
        mesh.positions.len(),
        distance / diagonal
    );
    Ok(())
}

/// The library error, as an input error naming the mesh file.
fn explain(e: CageError, file: &impl std::fmt::Display) -> anyhow::Error {
    bad_input(format!("{file}: {e}"))
}

fn write_cage(cage: &Cage3, path: &Path, format: MeshFormat) -> Result<()> {
    let mesh = Mesh::from_triangles(cage.vertices.clone(), &cage.triangles);
    let encoded =
        encode_mesh(&mesh, format, &WriteOptions::default()).map_err(morphkit::Error::from)?;
    for w in &encoded.warnings {
        eprintln!("warning: {}: {w}", path.display());
    }
    write_atomic(path, &encoded.bytes)?;
    say!(
        "wrote {}: {} vertices, {} faces",
        path.display(),
        cage.vertices.len(),
        cage.triangles.len()
    );
    Ok(())
}
