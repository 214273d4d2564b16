//! `morphkit ffd`: free-form deformation — make a lattice, edit it, apply it.

use crate::failure::bad_input;
use crate::limits::read_image;
use crate::output::{check_output, write_atomic};
use anyhow::{Context, Result};
use clap::{Subcommand, ValueEnum};
use morphkit::ffd::direct_manipulation::drag;
use morphkit::ffd::lattice_file::{read_lattice, to_json};
use morphkit::ffd::point_selection::select_points;
use morphkit::ffd::{Basis, Lattice};
use morphkit::mesh::{read_mesh, MeshFormat};
use morphkit::points::{read_points, PointFormat};
use morphkit::raster::io::output_format;
use std::path::{Path, PathBuf};

mod apply;

/// Free-form deformation (Sederberg & Parry 1986) of meshes, images and point sets.
#[derive(clap::Args)]
#[command(after_help = "Examples:
  morphkit ffd init examples/data/grace_hopper.jpg --degree 3,3 -o lattice.json
  morphkit ffd move lattice.json --point 1,2 --by 10,-5 -o moved.json
  morphkit ffd drag lattice.json --from 271,333 --to 271,370 --keep-boundary -o dragged.json
  morphkit ffd apply examples/data/grace_hopper.jpg --lattice moved.json -o bent.png
  morphkit ffd init examples/data/peanut.obj --degree 2,1,1 -o peanut_lattice.json
  morphkit ffd move peanut_lattice.json --point '2,*,*' --by 0,0,1 -o lifted.json
  morphkit ffd apply examples/data/peanut.obj --lattice lifted.json --jacobian -o lifted.ply

A lattice file is JSON (see the README): its basis, origin, axes, degree (or divisions) and
control points. Images and point files take 2D lattices, meshes 3D ones.")]
pub struct Args {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    Init(InitArgs),
    Move(MoveArgs),
    Drag(DragArgs),
    Apply(apply::ApplyArgs),
}

/// Write a lattice at rest around an image, a point file or a mesh.
#[derive(clap::Args)]
#[command(after_help = "Examples:
  morphkit ffd init examples/data/grace_hopper.jpg -o lattice.json
  morphkit ffd init examples/data/grace_hopper.pts --degree 2,4 --margin 0.2 -o face_lattice.json
  morphkit ffd init examples/data/peanut.obj --basis bspline --degree 6,2,2 -o peanut_lattice.json

The lattice is the input's bounding box (an image's pixel extent, a point file's points, a
mesh's vertices) grown by --margin of each side, in the input's coordinates: pixels for
images and point files, the mesh's units for meshes.")]
struct InitArgs {
    /// An image (2D lattice over its pixels), a point file (2D) or a mesh (3D).
    input: PathBuf,
    /// Bernstein degrees l,m[,n] (for --basis bspline: divisions, i.e. control points per
    /// axis minus one). Default 3 on every axis.
    #[arg(long, value_name = "L,M[,N]", visible_alias = "divisions")]
    degree: Option<String>,
    /// The basis functions.
    #[arg(long, value_enum, default_value_t = BasisArg::Bernstein)]
    basis: BasisArg,
    /// Grow the bounding box by this fraction of each side's length (0.05: 5 % on each side).
    #[arg(long, default_value_t = 0.05, value_name = "FRACTION")]
    margin: f64,
    /// Output lattice file (.json).
    #[arg(short, long, value_name = "LATTICE")]
    output: PathBuf,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum BasisArg {
    /// Bernstein polynomials (every control point moves everything inside).
    Bernstein,
    /// Uniform cubic B-splines (local control; any number of control points).
    Bspline,
}

/// Move control points by given offsets.
#[derive(clap::Args)]
#[command(after_help = "Examples:
  morphkit ffd move examples/data/grace_hopper_lattice.json --point 1,2 --by 10,-5 -o moved.json
  morphkit ffd move examples/data/grace_hopper_lattice.json --point 1,1 --by -20,0 --point 2,1 --by 20,0 -o wider.json
  morphkit ffd move examples/data/grace_hopper_lattice.json --point '*,3' --by 0,25 -o lower_edge.json
  morphkit ffd init examples/data/peanut.obj --degree 2,1,1 -o peanut_lattice.json
  morphkit ffd move peanut_lattice.json --point '2,*,*' --by 0,0,1 --point '1..2,0,*' --by 0,-0.2,0 -o lifted.json

Control point (i, j[, k]) rests at X₀ + (i/l)·S + (j/m)·T [+ (k/n)·U] (see `morphkit ffd
init`); offsets are in the lattice's coordinates (pixels for a lattice over an image or a
point file).")]
struct MoveArgs {
    /// The lattice file (.json, from `morphkit ffd init` or an earlier edit).
    lattice: PathBuf,
    /// Control points by their indices i,j[,k], each from 0 to the lattice's degree (or
    /// divisions) on that axis, or `*` (every index on that axis), or an inclusive range
    /// `a..b` (`..b`, `a..`): `0,*,*` is the face i = 0 (repeatable; one --by each; a point
    /// chosen twice moves by both).
    #[arg(long = "point", value_name = "I,J[,K]", required = true)]
    points: Vec<String>,
    /// Its displacement dx,dy[,dz], in the lattice's coordinates (pixels for a lattice over
    /// an image or a point file, the mesh's units for a 3D lattice).
    #[arg(
        long = "by",
        value_name = "DX,DY[,DZ]",
        required = true,
        allow_hyphen_values = true
    )]
    by: Vec<String>,
    /// Output lattice file (.json); may not be the input.
    #[arg(short, long, value_name = "LATTICE2")]
    output: PathBuf,
}

/// Direct manipulation: the smallest lattice change that moves points to targets.
#[derive(clap::Args)]
#[command(after_help = "Examples:
  morphkit ffd drag examples/data/grace_hopper_lattice.json --from 271,333 --to 271,370 -o longer_chin.json
  morphkit ffd drag examples/data/grace_hopper_lattice.json --from 200,230 --to 190,225 \\
      --from 330,230 --to 340,225 --keep-boundary -o wider_eyes.json

The change of the control points is the least-squares smallest one (pseudo-inverse) that
puts every --from point exactly at its --to point (Hsu, Hughes & Kaufman 1992).")]
struct DragArgs {
    /// The lattice file (.json, from `morphkit ffd init` or an earlier edit).
    lattice: PathBuf,
    /// A point of the object x,y[,z], in the lattice's coordinates (pixels for images and
    /// point files, the mesh's units for meshes) (repeatable; one --to each).
    #[arg(
        long = "from",
        value_name = "X,Y[,Z]",
        required = true,
        allow_hyphen_values = true
    )]
    from: Vec<String>,
    /// Where it must go, in the same coordinates.
    #[arg(
        long = "to",
        value_name = "X,Y[,Z]",
        required = true,
        allow_hyphen_values = true
    )]
    to: Vec<String>,
    /// Keep the control points on the lattice's faces fixed (the result stays continuous
    /// with the identity outside the lattice).
    #[arg(long)]
    keep_boundary: bool,
    /// Output lattice file (.json); may not be the input.
    #[arg(short, long, value_name = "LATTICE2")]
    output: PathBuf,
}
/// What a file holds, by extension.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum InputKind {
    Image,
    Points(PointFormat),
    Mesh(MeshFormat),
}

fn kind_of(path: &Path) -> Result<InputKind> {
    if let Some(f) = PointFormat::from_path(path) {
        return Ok(InputKind::Points(f));
    }
    if let Some(f) = MeshFormat::from_path(path) {
        return Ok(InputKind::Mesh(f));
    }
    if output_format(path).is_ok() {
        return Ok(InputKind::Image);
    }
    Err(bad_input(format!(
        "'{}': unknown extension; expected an image (.png, .jpg, .tif, .webp, …), a point file (.pts, .txt, .csv, .json) or a mesh (.obj, .ply, .stl, .off, .gltf, .glb)",
        path.display()
    )))
}

pub fn run(args: Args) -> Result<()> {
    match args.command {
        Command::Init(a) => init(a),
        Command::Move(a) => move_points(a),
        Command::Drag(a) => drag_points(a),
        Command::Apply(a) => apply::apply(a),
    }
}

fn write_lattice(lattice: &Lattice, path: &Path, inputs: &[&Path]) -> Result<()> {
    check_output(path, inputs)?;
    write_atomic(path, to_json(lattice).as_bytes())
}

fn check_json_output(path: &Path) -> Result<()> {
    let ok = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("json"));
    if ok {
        Ok(())
    } else {
        Err(bad_input(format!(
            "output '{}': a lattice file is .json",
            path.display()
        )))
    }
}

fn init(a: InitArgs) -> Result<()> {
    check_json_output(&a.output)?;
    let (dim, min, max) = match kind_of(&a.input)? {
        InputKind::Image => {
            let (w, h) = read_image(&a.input)?.size();
            // The image's extent: pixel centres from 0 to w − 1, edges half a pixel beyond.
            (2, [-0.5, -0.5, 0.0], [w as f64 - 0.5, h as f64 - 0.5, 0.0])
        }
        InputKind::Points(_) => {
            let pts = read_points(&a.input)?;
            let (lo, hi) = morphkit::geom::bounding_box(&pts)
                .with_context(|| format!("'{}' has no points", a.input.display()))?;
            (2, [lo.x, lo.y, 0.0], [hi.x, hi.y, 0.0])
        }
        InputKind::Mesh(_) => {
            let mesh = read_mesh(&a.input)?;
            let [lo, hi] = mesh
                .bounding_box()
                .with_context(|| format!("'{}' has no vertices", a.input.display()))?;
            (3, lo, hi)
        }
    };
    let degree = parse_degree(a.degree.as_deref(), dim)?;
    let basis = match a.basis {
        BasisArg::Bernstein => Basis::Bernstein,
        BasisArg::Bspline => Basis::BSpline,
    };
    let lattice = Lattice::around_box(basis, dim, min, max, degree, a.margin)?;
    write_lattice(&lattice, &a.output, &[&a.input])?;
    say!(
        "{}D {} lattice, {} control points, around {}",
        dim,
        basis.name(),
        lattice.control_points.len(),
        a.input.display()
    );
    Ok(())
}

/// `--degree L,M[,N]` for a `dim`-dimensional input (3 on every axis by default).
fn parse_degree(text: Option<&str>, dim: usize) -> Result<[usize; 3]> {
    let Some(text) = text else {
        return Ok(if dim == 2 { [3, 3, 0] } else { [3, 3, 3] });
    };
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != dim {
        return Err(bad_input(format!(
            "--degree {text}: a {dim}D input needs {dim} comma-separated integers"
        )));
    }
    let mut out = [0; 3];
    for (o, p) in out.iter_mut().zip(&parts) {
        *o =
            p.parse::<usize>().ok().filter(|&d| d >= 1).ok_or_else(|| {
                bad_input(format!("--degree {text}: '{p}' is not an integer ≥ 1"))
            })?;
    }
    Ok(out)
}

/// A comma-separated vector of `dim` finite numbers, named `flag` in errors.
fn parse_vector(text: &str, dim: usize, flag: &str) -> Result<[f64; 3]> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != dim {
        return Err(bad_input(format!(
            "{flag} {text}: expected {dim} comma-separated numbers for a {dim}D lattice"
        )));
    }
    let mut out = [0.0; 3];
    for (o, p) in out.iter_mut().zip(&parts) {
        *o = p
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| bad_input(format!("{flag} {text}: '{p}' is not a finite number")))?;
    }
    Ok(out)
}

fn move_points(a: MoveArgs) -> Result<()> {
    check_json_output(&a.output)?;
    let mut lattice = read_lattice(&a.lattice)?;
    if a.points.len() != a.by.len() {
        return Err(bad_input(format!(
            "{} --point but {} --by; give one --by for each --point",
            a.points.len(),
            a.by.len()
        )));
    }
    let dim = lattice.dim;
    let mut moved = 0;
    for (p, by) in a.points.iter().zip(&a.by) {
        let chosen =
            select_points(&lattice, p).map_err(|e| bad_input(format!("--point {p}: {e}")))?;
        let d = parse_vector(by, dim, "--by")?;
        for &index in &chosen {
            for (p, d) in lattice.control_points[index].iter_mut().zip(&d[..dim]) {
                *p += d;
            }
        }
        moved += chosen.len();
    }
    lattice.validate()?;
    write_lattice(&lattice, &a.output, &[&a.lattice])?;
    say!(
        "moved {moved} control point{} → {}",
        if moved == 1 { "" } else { "s" },
        a.output.display()
    );
    Ok(())
}

fn drag_points(a: DragArgs) -> Result<()> {
    check_json_output(&a.output)?;
    let lattice = read_lattice(&a.lattice)?;
    if a.from.len() != a.to.len() {
        return Err(bad_input(format!(
            "{} --from but {} --to; give one --to for each --from",
            a.from.len(),
            a.to.len()
        )));
    }
    let dim = lattice.dim;
    let pairs = a
        .from
        .iter()
        .zip(&a.to)
        .map(|(f, t)| {
            Ok((
                parse_vector(f, dim, "--from")?,
                parse_vector(t, dim, "--to")?,
            ))
        })
        .collect::<Result<Vec<_>>>()?;
    let dragged = drag(&lattice, &pairs, a.keep_boundary)
        .with_context(|| format!("dragging {}", a.lattice.display()))?;
    write_lattice(&dragged.lattice, &a.output, &[&a.lattice])?;
    if dragged.max_miss > 1e-6 {
        eprintln!(
            "warning: the targets cannot all be reached; the farthest point misses by {:.3e}",
            dragged.max_miss
        );
    }
    Ok(())
}
