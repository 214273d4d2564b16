//! `morphkit cage`: cages (deformation handles) for meshes — make one around a mesh, bind a
//! mesh to a cage, deform the mesh by moving the cage.

use crate::failure::bad_input;
use crate::output::{check_output, write_atomic};
use crate::progress::vertex_bar;
use anyhow::{Context, Result};
use clap::{Subcommand, ValueEnum};
use morphkit::cage::binding::{Binding, Coords, Storage};
use morphkit::cage::deform_mesh::deform_mesh;
use morphkit::cage::distance::min_distance;
use morphkit::cage::inside::check_enclosed;
use morphkit::cage::make::{cage_around, CageShape};
use morphkit::cage::validate::validate;
use morphkit::cage::{Cage3, CageError};
use morphkit::mesh::{encode_mesh, read_mesh, Mesh, MeshFormat, WriteOptions};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Cages: coarse closed triangle meshes whose vertices drive the deformation of a model.
#[derive(clap::Args)]
#[command(after_help = "Examples:
  morphkit cage make examples/data/peanut.obj --faces 60 -o cage.obj
  morphkit cage make examples/data/peanut.obj --box 2 --margin 0.05 -o box.obj
  morphkit cage bind examples/data/peanut.obj --cage examples/data/peanut_cage.obj -o peanut.binding
  morphkit cage bind examples/data/peanut.obj --cage examples/data/peanut_cage.obj --coords green --compress -o peanut_green.binding
  morphkit cage deform examples/data/peanut.obj --binding peanut.binding --deformed examples/data/peanut_cage_bent.obj -o bent.ply
  morphkit cage deform examples/data/peanut.obj --cage examples/data/peanut_cage.obj --deformed examples/data/peanut_cage_bent.obj --coords green -o bent_green.ply

A cage is any closed mesh file (.obj, .ply, .stl, .off, .gltf, .glb) of triangles, counter-clockwise
seen from outside.")]
pub struct Args {
    #[command(subcommand)]
    command: CageCommand,
}

#[derive(Subcommand)]
enum CageCommand {
    /// Make a cage around a mesh: a coarse envelope following its shape (--faces N) or its
    /// subdivided bounding box (--box K). Every vertex of the mesh is inside (checked).
    #[command(after_help = "Examples:
  morphkit cage make examples/data/peanut.obj --faces 60 -o cage.obj
  morphkit cage make examples/data/peanut.obj --faces 100 --resolution 16 --margin 0.03 -o cage100.obj
  morphkit cage make examples/data/peanut.obj --box 2 -o box.obj

--faces voxelises the mesh, fills and dilates the voxels and simplifies the boundary by quadric
edge collapse (a few seconds for a few hundred faces); --box K is the enlarged bounding box
with 6K² + 2 vertices.")]
    Make(MakeArgs),
    /// Bind a mesh to a cage once: the weights of every vertex (mean value or Green
    /// coordinates), written to a binding file for `cage deform --binding`.
    #[command(after_help = "Examples:
  morphkit cage bind examples/data/peanut.obj --cage examples/data/peanut_cage.obj -o peanut.binding
  morphkit cage bind examples/data/peanut.obj --cage examples/data/peanut_cage.obj --coords green --compress -o peanut_green.binding
  morphkit cage bind examples/data/peanut.obj --cage examples/data/peanut_cage.obj --sparsify 1e-3 -o peanut_sparse.binding

The binding file is safetensors (see the README); it records the mesh it was made for.")]
    Bind(BindArgs),
    /// Move a mesh by a deformed copy of its cage (the same vertices and triangles, moved):
    /// through a saved binding, or binding now. Every other attribute of the mesh is kept;
    /// normals are recomputed.
    #[command(after_help = "Examples:
  morphkit cage bind examples/data/peanut.obj --cage examples/data/peanut_cage.obj -o peanut.binding
  morphkit cage deform examples/data/peanut.obj --binding peanut.binding --deformed examples/data/peanut_cage_bent.obj -o bent.ply
  morphkit cage deform examples/data/peanut.obj --cage examples/data/peanut_cage.obj --deformed examples/data/peanut_cage_bent.obj --coords green -o bent_green.obj

The deformed cage is usually the rest cage edited in a modeller (moved vertices only).")]
    Deform(DeformArgs),
}

/// The coordinates a cage drives its mesh by.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum CoordsArg {
    /// Mean value coordinates (Ju, Schaefer & Warren 2005): smooth, exact for affine cage
    /// motions, defined everywhere.
    Mvc,
    /// Green coordinates (Lipman, Levin & Cohen-Or 2008): conformal, detail-preserving;
    /// every vertex must be inside the cage.
    Green,
}

impl CoordsArg {
    fn coords(self) -> Coords {
        match self {
            CoordsArg::Mvc => Coords::MeanValue,
            CoordsArg::Green => Coords::Green,
        }
    }
}

#[derive(clap::Args)]
struct BindArgs {
    /// The mesh (.obj, .ply, .stl, .off, .gltf or .glb).
    mesh: PathBuf,
    /// The cage: a closed, manifold, outward-oriented mesh file around the mesh.
    #[arg(long, value_name = "CAGE")]
    cage: PathBuf,
    /// The coordinates.
    #[arg(long, value_enum, default_value = "mvc")]
    coords: CoordsArg,
    /// Store the weights sparsely: per vertex, drop the smallest whose absolute sum stays
    /// ≤ TOL (a sum of weights, dimensionless; the deformed vertex then moves at most TOL ×
    /// the deformed cage's size from the dense result; `cage deform` prints the bound).
    #[arg(long, value_name = "TOL")]
    sparsify: Option<f64>,
    /// Store the weights compressed: per block of 128 nearby vertices an affine fit of each
    /// weight, plus 8-bit residuals (about a third of the dense size with Green coordinates,
    /// so deformations read less; `cage deform` prints the bound on the difference from
    /// the dense result). Not with --sparsify.
    #[arg(long, conflicts_with = "sparsify")]
    compress: bool,
    /// Output binding file (safetensors; see the README).
    #[arg(short, long = "output", value_name = "BINDING")]
    output: PathBuf,
}

#[derive(clap::Args)]
#[command(group(clap::ArgGroup::new("source").required(true).args(["binding", "cage"])))]
struct DeformArgs {
    /// The mesh (.obj, .ply, .stl, .off, .gltf or .glb): the one that was bound.
    mesh: PathBuf,
    /// A binding file from `cage bind`.
    #[arg(long, value_name = "BINDING")]
    binding: Option<PathBuf>,
    /// Or the rest cage, to bind now.
    #[arg(long, value_name = "CAGE")]
    cage: Option<PathBuf>,
    /// The deformed cage: the rest cage's vertices moved, the same triangles.
    #[arg(long, value_name = "CAGE")]
    deformed: PathBuf,
    /// The coordinates, when binding now (with --cage).
    #[arg(long, value_enum)]
    coords: Option<CoordsArg>,
    /// Output mesh; its extension chooses the format.
    #[arg(short, long = "output", value_name = "OUT")]
    output: PathBuf,
}

#[derive(clap::Args)]
#[command(group(clap::ArgGroup::new("kind").required(true).args(["faces", "box_divisions"])))]
struct MakeArgs {
    /// The mesh (.obj, .ply, .stl, .off, .gltf or .glb).
    mesh: PathBuf,
    /// At most this many triangles (a count), following the shape: a voxel envelope
    /// simplified by quadric edge collapse that keeps every mesh vertex inside with the
    /// margin.
    #[arg(long, value_name = "N")]
    faces: Option<usize>,
    /// The bounding box instead, each side divided into K × K squares (12·K² triangles).
    #[arg(long = "box", value_name = "K")]
    box_divisions: Option<usize>,
    /// The smallest distance between the mesh's vertices and the cage, as a fraction of
    /// the mesh's bounding-box diagonal (for --box: how far the box is enlarged).
    #[arg(long, value_name = "FRACTION", default_value_t = 0.02)]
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
        CageCommand::Bind(a) => bind_command(a),
        CageCommand::Deform(a) => deform(a),
    }
}

fn make(args: MakeArgs) -> Result<()> {
    check_output(&args.output, &[&args.mesh])?;
    let format = MeshFormat::from_path(&args.output).ok_or_else(|| {
        bad_input(format!(
            "output '{}': unknown mesh extension; expected .obj, .ply, .stl, .off, .gltf or .glb",
            args.output.display()
        ))
    })?;
    if !(args.margin.is_finite() && args.margin >= 0.0) {
        return Err(bad_input(format!(
            "--margin {}: expected a finite fraction ≥ 0 of the bounding-box diagonal",
            morphkit::number_text::shown_number(args.margin)
        )));
    }
    let mesh = read_mesh(&args.mesh)?;
    let name = args.mesh.display();
    let Some(bbox) = mesh.bounding_box() else {
        return Err(bad_input(format!("{name}: the mesh has no vertices")));
    };
    let diagonal = (0..3)
        .map(|k| (bbox[1][k] - bbox[0][k]).powi(2))
        .sum::<f64>()
        .sqrt();
    let start = Instant::now();
    let shape = match (args.faces, args.box_divisions) {
        (Some(faces), _) => CageShape::Envelope {
            faces,
            resolution: args.resolution,
        },
        (None, Some(divisions)) => CageShape::Box { divisions },
        (None, None) => unreachable!("clap requires --faces or --box"),
    };
    let triangles: Vec<[u32; 3]> = mesh.triangles().collect();
    let cage = cage_around(&mesh.positions, &triangles, &shape, args.margin)
        .map_err(|e| explain(e, &name))?;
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
    let encoded = encode_mesh(&mesh, format, &WriteOptions::default())?;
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

/// Reads a cage file and checks it is a valid closed cage.
fn read_cage(path: &Path) -> Result<Cage3> {
    let mesh = read_mesh(path)?;
    let cage = Cage3::from_mesh(&mesh);
    validate(&cage).map_err(|e| explain(e, &path.display()))?;
    Ok(cage)
}

/// Binds `mesh`'s vertices to `cage`: checks that they are inside (Green coordinates need
/// it; for mean value coordinates a warning), with a progress bar on big meshes.
fn bind(
    mesh: &Mesh,
    mesh_path: &Path,
    cage: &Cage3,
    cage_path: &Path,
    coords: Coords,
    compress: bool,
) -> Result<Binding> {
    if let Err(CageError::PointsOutside {
        count,
        first,
        point,
    }) = check_enclosed(cage, &mesh.positions)
    {
        let what = format!(
            "{count} of the {} vertices of {} lie outside the cage {} (the first: vertex {first} at {point:?})",
            mesh.positions.len(),
            mesh_path.display(),
            cage_path.display(),
        );
        match coords {
            Coords::Green => {
                return Err(bad_input(format!(
                    "{what}; Green coordinates are defined only inside the cage: enlarge the cage (`cage make --margin`) or use --coords mvc"
                )))
            }
            Coords::MeanValue => eprintln!(
                "warning: {what}; mean value coordinates extend outside it, but such vertices follow the cage less predictably"
            ),
        }
    }
    let bar = vertex_bar(mesh.positions.len());
    let progress = |done: usize| bar.set_position(done as u64);
    let binding = if compress {
        Binding::with_coords_compressed(coords, cage, &mesh.positions, &progress)
    } else {
        Binding::with_coords(coords, cage, &mesh.positions, &progress)
    }
    .map_err(|e| explain(e, &cage_path.display()))?;
    bar.finish_and_clear();
    Ok(binding)
}

fn bind_command(args: BindArgs) -> Result<()> {
    check_output(&args.output, &[&args.mesh, &args.cage])?;
    if let Some(tol) = args.sparsify {
        if !(tol.is_finite() && (0.0..1.0).contains(&tol)) {
            return Err(bad_input(format!(
                "--sparsify {}: expected a tolerance in [0, 1), e.g. 1e-3",
                morphkit::number_text::shown_number(tol)
            )));
        }
    }
    let mesh = read_mesh(&args.mesh)?;
    let cage = read_cage(&args.cage)?;
    let start = Instant::now();
    let mut binding = bind(
        &mesh,
        &args.mesh,
        &cage,
        &args.cage,
        args.coords.coords(),
        args.compress,
    )?;
    let seconds = start.elapsed().as_secs_f64();
    if let Some(tol) = args.sparsify {
        binding.sparsify(tol, cage.vertices.len());
    }
    let bytes = binding.encode();
    write_atomic(&args.output, &bytes)?;
    say!(
        "wrote {}: {} vertices × {} weights ({}, {} stored{}), {:.1} MB; bound in {seconds:.2} s",
        args.output.display(),
        binding.points,
        binding.columns,
        binding.coordinates,
        binding.stored_weights(),
        match binding.storage() {
            Storage::Dense => "",
            Storage::Sparse => ", sparse",
            Storage::Compressed => ", compressed: 8-bit residuals of block-affine fits",
        },
        bytes.len() as f64 / 1e6
    );
    Ok(())
}

fn deform(args: DeformArgs) -> Result<()> {
    let mut inputs = vec![args.mesh.as_path(), args.deformed.as_path()];
    inputs.extend(args.binding.as_deref());
    inputs.extend(args.cage.as_deref());
    check_output(&args.output, &inputs)?;
    let format = MeshFormat::from_path(&args.output).ok_or_else(|| {
        bad_input(format!(
            "output '{}': unknown mesh extension; expected .obj, .ply, .stl, .off, .gltf or .glb",
            args.output.display()
        ))
    })?;
    let mut mesh = read_mesh(&args.mesh)?;
    let binding = match (&args.binding, &args.cage) {
        (Some(path), _) => {
            if args.coords.is_some() {
                return Err(bad_input(
                    "--coords: the binding file already says which coordinates it holds; --coords goes with --cage",
                ));
            }
            let bytes = std::fs::read(path)
                .map_err(|e| bad_input(format!("{}: cannot read: {e}", path.display())))?;
            let binding = Binding::parse(&bytes, &path.display().to_string())
                .map_err(|e| bad_input(e.to_string()))?;
            binding
                .check_points(&mesh.positions)
                .with_context(|| format!("{} with {}", args.mesh.display(), path.display()))?;
            binding
        }
        (None, Some(cage_path)) => {
            let cage = read_cage(cage_path)?;
            let coords = args.coords.unwrap_or(CoordsArg::Mvc).coords();
            bind(&mesh, &args.mesh, &cage, cage_path, coords, false)?
        }
        (None, None) => unreachable!("clap requires --binding or --cage"),
    };
    let deformed = Cage3::from_mesh(&read_mesh(&args.deformed)?);
    binding
        .cage
        .same_topology(&deformed)
        .with_context(|| args.deformed.display().to_string())?;
    let start = Instant::now();
    let bound = deform_mesh(&binding, &deformed.vertices, &mut mesh)
        .map_err(|e| explain(e, &args.deformed.display()))?;
    let seconds = start.elapsed().as_secs_f64();
    let encoded = encode_mesh(&mesh, format, &WriteOptions::default())?;
    for w in &encoded.warnings {
        eprintln!("warning: {}: {w}", args.output.display());
    }
    write_atomic(&args.output, &encoded.bytes)?;
    say!(
        "wrote {}: {} vertices moved by {} coordinates in {:.1} ms{}",
        args.output.display(),
        mesh.positions.len(),
        binding.coordinates,
        seconds * 1e3,
        match binding.storage() {
            Storage::Dense => String::new(),
            s => format!(
                " ({} binding: within {bound:.3e} of the dense result)",
                s.name()
            ),
        }
    );
    Ok(())
}
