//! `morphkit mesh`: inspect, convert and generate mesh files (OBJ, PLY, STL, OFF).

use crate::failure::bad_input;
use crate::output::{check_output, write_atomic};
use anyhow::Result;
use clap::{Subcommand, ValueEnum};
use morphkit::mesh::volume::{closedness, signed_volume};
use morphkit::mesh::{
    encode_mesh, primitives, read_mesh, vertex_normals, Mesh, MeshError, MeshFormat, WriteOptions,
};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Inspect, convert and generate meshes (.obj, .ply, .stl, .off, .gltf, .glb).
#[derive(clap::Args)]
#[command(after_help = "Examples:
  morphkit mesh info examples/data/face.ply
  morphkit mesh convert examples/data/face.ply -o face.obj
  morphkit mesh convert examples/data/peanut.obj -o peanut.stl --ascii
  morphkit mesh primitive icosphere --subdivisions 4 -o sphere.ply
  morphkit mesh primitive torus --major 2 --minor 0.5 -o torus.obj

Formats by extension: .obj (Wavefront), .ply (ASCII or binary), .stl (ASCII or binary),
.off (OFF, COFF, NOFF, CNOFF). Converting within one format keeps everything the file had
(OBJ groups, materials, texture coordinates; PLY extra properties and elements); data the
target format cannot hold is reported as a warning.")]
pub struct Args {
    #[command(subcommand)]
    command: MeshCommand,
}

#[derive(Subcommand)]
enum MeshCommand {
    /// Print vertex and face counts, polygon sizes, bounding box, attributes, closedness
    /// and the enclosed volume.
    #[command(after_help = "Examples:
  morphkit mesh info examples/data/face.ply
  morphkit mesh info examples/data/peanut.obj

The bounding box and the volume are in the file's units (mesh files store none).")]
    Info(InfoArgs),
    /// Convert a mesh file to another format (by the output's extension).
    #[command(after_help = "Examples:
  morphkit mesh convert examples/data/face.ply -o face.obj
  morphkit mesh convert examples/data/peanut.obj -o peanut.ply --compute-normals
  morphkit mesh convert examples/data/peanut.obj -o peanut.stl --ascii

Data the target format cannot hold (colours in STL, texture coordinates in OFF, …) is
reported as a warning (e.g. colours in STL); converting within one format keeps everything the
file had.")]
    Convert(ConvertArgs),
    /// Write a generated mesh: an icosphere, a torus or a box.
    #[command(after_help = "Examples:
  morphkit mesh primitive icosphere --subdivisions 4 --radius 2 -o sphere.ply
  morphkit mesh primitive torus --major 2 --minor 0.5 --nu 64 --nv 32 -o torus.obj
  morphkit mesh primitive box --size 3 --normals --ascii -o box.ply

Centred on the origin; lengths are in whatever unit the mesh is used in (mesh files store
none).")]
    Primitive(PrimitiveArgs),
}

#[derive(clap::Args)]
struct InfoArgs {
    /// Mesh file (.obj, .ply, .stl, .off, .gltf or .glb).
    file: PathBuf,
}

#[derive(clap::Args)]
struct Encoding {
    /// Write ASCII PLY / STL (default: the input's encoding, else binary).
    #[arg(long, conflicts_with = "binary")]
    ascii: bool,
    /// Write binary PLY / STL.
    #[arg(long)]
    binary: bool,
}

impl Encoding {
    fn options(&self) -> WriteOptions {
        WriteOptions {
            ascii: match (self.ascii, self.binary) {
                (true, _) => Some(true),
                (_, true) => Some(false),
                _ => None,
            },
        }
    }
}

#[derive(clap::Args)]
struct ConvertArgs {
    /// Input mesh file.
    input: PathBuf,
    /// Output mesh file; its extension chooses the format.
    #[arg(short, long = "output", value_name = "OUT")]
    output: PathBuf,
    #[command(flatten)]
    encoding: Encoding,
    /// Replace the normals by area-weighted vertex normals.
    #[arg(long)]
    compute_normals: bool,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Shape {
    /// A subdivided icosahedron on a sphere.
    Icosphere,
    /// A torus around the z axis, as quads.
    Torus,
    /// An axis-aligned box centred on the origin, 6 quads.
    Box,
}

#[derive(clap::Args)]
struct PrimitiveArgs {
    /// Which mesh.
    #[arg(value_enum)]
    shape: Shape,
    /// Icosphere: subdivisions of the icosahedron (0–10; 20·4ⁿ triangles).
    #[arg(long, default_value_t = 3, value_name = "N")]
    subdivisions: u32,
    /// Icosphere: radius (mesh units).
    #[arg(long, default_value_t = 1.0, value_name = "R")]
    radius: f64,
    /// Torus: radius of the ring, from the centre to the tube's centre line (mesh units).
    #[arg(long, default_value_t = 1.0, value_name = "R")]
    major: f64,
    /// Torus: radius of the tube (mesh units, less than --major).
    #[arg(long, default_value_t = 0.25, value_name = "R")]
    minor: f64,
    /// Torus: segments around the ring (quads per turn).
    #[arg(long, default_value_t = 48, value_name = "N")]
    nu: u32,
    /// Torus: segments around the tube (quads per turn).
    #[arg(long, default_value_t = 24, value_name = "N")]
    nv: u32,
    /// Box: edge length (mesh units).
    #[arg(long, default_value_t = 1.0, value_name = "L")]
    size: f64,
    /// Also write area-weighted vertex normals.
    #[arg(long)]
    normals: bool,
    /// Output mesh file; its extension chooses the format.
    #[arg(short, long = "output", value_name = "OUT")]
    output: PathBuf,
    #[command(flatten)]
    encoding: Encoding,
}

pub fn run(args: Args) -> Result<()> {
    match args.command {
        MeshCommand::Info(a) => info(a),
        MeshCommand::Convert(a) => convert(a),
        MeshCommand::Primitive(a) => primitive(a),
    }
}

fn read(path: &Path) -> Result<Mesh> {
    Ok(read_mesh(path)?)
}

fn output_format(path: &Path) -> Result<MeshFormat> {
    MeshFormat::from_path(path).ok_or_else(|| {
        bad_input(format!(
            "output '{}': unknown mesh extension; expected .obj, .ply, .stl, .off, .gltf or .glb",
            path.display()
        ))
    })
}

/// Encodes, prints the warnings, writes atomically.
fn write(mesh: &Mesh, path: &Path, format: MeshFormat, options: &WriteOptions) -> Result<()> {
    let encoded = encode_mesh(mesh, format, options)?;
    for w in &encoded.warnings {
        eprintln!("warning: {}: {w}", path.display());
    }
    write_atomic(path, &encoded.bytes)?;
    say!(
        "wrote {}: {} vertices, {} faces ({} bytes)",
        path.display(),
        mesh.positions.len(),
        mesh.num_faces(),
        encoded.bytes.len()
    );
    Ok(())
}

fn info(args: InfoArgs) -> Result<()> {
    let mesh = read(&args.file)?;
    let name = args.file.display();
    let format = MeshFormat::from_path(&args.file).map_or("?", |f| f.name());
    say!("file: {name} ({format})");
    say!("vertices: {}", mesh.positions.len());
    say!(
        "faces: {} ({} triangles after fan triangulation)",
        mesh.num_faces(),
        mesh.num_triangles()
    );
    let mut sizes: BTreeMap<usize, usize> = BTreeMap::new();
    for f in mesh.faces() {
        *sizes.entry(f.len()).or_default() += 1;
    }
    let sizes: Vec<String> = sizes
        .iter()
        .map(|(k, n)| format!("{k}-gons: {n}"))
        .collect();
    say!(
        "polygon sizes: {}",
        if sizes.is_empty() {
            "none".to_string()
        } else {
            sizes.join(", ")
        }
    );
    match mesh.bounding_box() {
        Some([lo, hi]) => say!(
            "bounding box: [{}, {}, {}] to [{}, {}, {}] (size {} × {} × {})",
            lo[0],
            lo[1],
            lo[2],
            hi[0],
            hi[1],
            hi[2],
            hi[0] - lo[0],
            hi[1] - lo[1],
            hi[2] - lo[2]
        ),
        None => say!("bounding box: none (no vertices)"),
    }
    let normals = if mesh.normals.is_empty() {
        "no".to_string()
    } else if mesh.has_per_vertex_normals() {
        format!("yes, {} (one per vertex)", mesh.normals.len())
    } else {
        format!("yes, {} (own list)", mesh.normals.len())
    };
    say!("normals: {normals}");
    say!(
        "colours: {}",
        if mesh.colors.is_empty() { "no" } else { "yes" }
    );
    say!(
        "texture coordinates: {}",
        if mesh.has_uvs() { "yes" } else { "no" }
    );
    match closedness(&mesh) {
        Ok(()) if mesh.num_faces() > 0 => {
            say!("closed: yes");
            say!("volume: {}", signed_volume(&mesh));
        }
        Ok(()) => say!("closed: no (no faces)"),
        Err(defect) => say!("closed: no ({defect})"),
    }
    Ok(())
}

fn convert(args: ConvertArgs) -> Result<()> {
    check_output(&args.output, &[&args.input])?;
    let format = output_format(&args.output)?;
    let mut mesh = read(&args.input)?;
    if args.compute_normals {
        vertex_normals::set_vertex_normals(&mut mesh);
    }
    write(&mesh, &args.output, format, &args.encoding.options())
}

fn primitive(args: PrimitiveArgs) -> Result<()> {
    let format = output_format(&args.output)?;
    check_output(&args.output, &[])?;
    let mesh = match args.shape {
        Shape::Icosphere => primitives::icosphere(args.subdivisions, args.radius),
        Shape::Torus => primitives::torus(args.major, args.minor, args.nu, args.nv),
        Shape::Box => {
            let h = args.size / 2.0;
            primitives::cuboid([-h; 3], [h; 3])
        }
    };
    let mut mesh = mesh.map_err(|e| {
        bad_input(match e {
            MeshError::Invalid(m) => m,
            other => other.to_string(),
        })
    })?;
    if args.normals {
        vertex_normals::set_vertex_normals(&mut mesh);
    }
    write(&mesh, &args.output, format, &args.encoding.options())
}
