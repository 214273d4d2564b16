//! `morphkit ffd`: free-form deformation — make a lattice, edit it, apply it.

use crate::failure::bad_input;
use crate::output::{check_not_input, write_atomic, write_atomic_with};
use crate::progress::vertex_bar;
use anyhow::{Context, Result};
use clap::{Subcommand, ValueEnum};
use morphkit::ffd::apply_mesh::open_stream;
use morphkit::ffd::direct_manipulation::drag;
use morphkit::ffd::image_warp::{fold_count, warp_image};
use morphkit::ffd::lattice_file::{read_lattice, to_json};
use morphkit::ffd::{apply_mesh_stream, ApplyMeshOptions, FfdError};
use morphkit::ffd::{Basis, Ffd, Lattice, Sequence};
use morphkit::mesh::{encode_mesh, read_mesh, MeshFormat, WriteOptions};
use morphkit::points::{format_points, read_points, PointFormat};
use morphkit::raster::io::{encode_image, output_format, read_image};
use morphkit::raster::Interpolation;
use morphkit::Point2;
use std::path::{Path, PathBuf};

/// Free-form deformation (Sederberg & Parry 1986) of meshes, images and point sets.
#[derive(clap::Args)]
#[command(after_help = "Examples:
  morphkit ffd init face.png --degree 3,3 -o lattice.json
  morphkit ffd move lattice.json --point 1,2 --by 10,-5 -o moved.json
  morphkit ffd drag lattice.json --from 120,80 --to 130,70 -o dragged.json
  morphkit ffd apply face.png --lattice moved.json -o bent.png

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
    Apply(ApplyArgs),
}

/// Write a lattice at rest around an image, a point file or a mesh.
#[derive(clap::Args)]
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
    /// Grow the bounding box by this fraction of each side.
    #[arg(long, default_value_t = 0.05)]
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
struct MoveArgs {
    lattice: PathBuf,
    /// A control point i,j[,k] (repeatable; one --by each).
    #[arg(long = "point", value_name = "I,J[,K]", required = true)]
    points: Vec<String>,
    /// Its displacement dx,dy[,dz].
    #[arg(
        long = "by",
        value_name = "DX,DY[,DZ]",
        required = true,
        allow_hyphen_values = true
    )]
    by: Vec<String>,
    #[arg(short, long, value_name = "LATTICE2")]
    output: PathBuf,
}

/// Direct manipulation: the smallest lattice change that moves points to targets.
#[derive(clap::Args)]
struct DragArgs {
    lattice: PathBuf,
    /// A point of the object x,y[,z] (repeatable; one --to each).
    #[arg(
        long = "from",
        value_name = "X,Y[,Z]",
        required = true,
        allow_hyphen_values = true
    )]
    from: Vec<String>,
    /// Where it must go.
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
    #[arg(short, long, value_name = "LATTICE2")]
    output: PathBuf,
}

/// Deform an image, a point file or a mesh by one or more lattices.
#[derive(clap::Args)]
struct ApplyArgs {
    /// Image, point file or mesh.
    input: PathBuf,
    /// A lattice file; several are applied in the order given.
    #[arg(long = "lattice", value_name = "LATTICE", required = true)]
    lattices: Vec<PathBuf>,
    /// Images: interpolation of the input.
    #[arg(long, value_enum, default_value_t = Interp::Bilinear)]
    interp: Interp,
    /// Images: the largest allowed deviation (pixels) of the fast evaluation of the inverse
    /// map from the exact one.
    #[arg(long, default_value_t = 0.05, value_name = "PX")]
    tolerance: f64,
    /// Images: anti-alias where the deformation shrinks the image (supersampling).
    #[arg(long)]
    antialias: bool,
    /// Meshes: colour the output by det J (the local volume change: white kept, blue
    /// shrunk, red grown, black folded) and print its range; for closed meshes also the
    /// enclosed volume before and after.
    #[arg(long)]
    jacobian: bool,
    /// Meshes (closed): change the last lattice as little as possible so that the enclosed
    /// volume is kept (to 0.01 %).
    #[arg(long)]
    preserve_volume: bool,
    /// Output (same kind as the input; the format follows the extension).
    #[arg(short, long, value_name = "OUTPUT")]
    output: PathBuf,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Interp {
    Nearest,
    Bilinear,
    Bicubic,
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
        "'{}': unknown extension; expected an image (.png, .jpg, .tif, .webp, …), a point file (.pts, .txt, .csv, .json) or a mesh (.obj, .ply, .stl, .off)",
        path.display()
    )))
}

pub fn run(args: Args) -> Result<()> {
    match args.command {
        Command::Init(a) => init(a),
        Command::Move(a) => move_points(a),
        Command::Drag(a) => drag_points(a),
        Command::Apply(a) => apply(a),
    }
}

fn write_lattice(lattice: &Lattice, path: &Path, inputs: &[&Path]) -> Result<()> {
    check_not_input(path, inputs)?;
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
    let counts = lattice.counts();
    for (p, by) in a.points.iter().zip(&a.by) {
        let parts: Vec<&str> = p.split(',').map(str::trim).collect();
        let ijk: Vec<usize> = parts.iter().filter_map(|s| s.parse().ok()).collect();
        if ijk.len() != dim || parts.len() != dim {
            return Err(bad_input(format!(
                "--point {p}: expected {dim} comma-separated indices"
            )));
        }
        for (axis, (&q, &n)) in ijk.iter().zip(&counts).enumerate() {
            if q >= n {
                return Err(bad_input(format!(
                    "--point {p}: index {} = {q} is out of range; the lattice has {n} control points on that axis (0 … {})",
                    ["i", "j", "k"][axis],
                    n - 1
                )));
            }
        }
        let d = parse_vector(by, dim, "--by")?;
        let index = lattice.index(ijk[0], ijk[1], ijk.get(2).copied().unwrap_or(0));
        for (p, d) in lattice.control_points[index].iter_mut().zip(&d[..dim]) {
            *p += d;
        }
    }
    lattice.validate()?;
    write_lattice(&lattice, &a.output, &[&a.lattice])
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

fn require_dim(seq: &Sequence, paths: &[PathBuf], dim: usize, what: &str) -> Result<()> {
    for (f, p) in seq.stages.iter().zip(paths) {
        if f.dim() != dim {
            return Err(bad_input(format!(
                "{}: a {}D lattice; {what} needs a {dim}D lattice",
                p.display(),
                f.dim()
            )));
        }
    }
    Ok(())
}

fn apply(a: ApplyArgs) -> Result<()> {
    let kind = kind_of(&a.input)?;
    let out_kind = kind_of(&a.output)?;
    let same = matches!(
        (kind, out_kind),
        (InputKind::Image, InputKind::Image)
            | (InputKind::Points(_), InputKind::Points(_))
            | (InputKind::Mesh(_), InputKind::Mesh(_))
    );
    if !same {
        return Err(bad_input(format!(
            "input '{}' and output '{}' are different kinds of file",
            a.input.display(),
            a.output.display()
        )));
    }
    let mut inputs: Vec<&Path> = vec![a.input.as_path()];
    inputs.extend(a.lattices.iter().map(PathBuf::as_path));
    check_not_input(&a.output, &inputs)?;
    if (a.jacobian || a.preserve_volume) && !matches!(kind, InputKind::Mesh(_)) {
        return Err(bad_input(
            "--jacobian and --preserve-volume apply to meshes (.obj, .ply, .stl, .off)",
        ));
    }
    let lattices = a
        .lattices
        .iter()
        .map(|p| read_lattice(p))
        .collect::<Result<Vec<_>, _>>()?;
    let seq = sequence(&lattices, &a.lattices)?;
    match (kind, out_kind) {
        (InputKind::Image, _) => apply_image(&a, &seq),
        (InputKind::Points(_), InputKind::Points(format)) => apply_points(&a, &seq, format),
        (InputKind::Mesh(_), InputKind::Mesh(to)) => apply_mesh(&a, &lattices, &seq, to),
        _ => unreachable!("kinds checked above"),
    }
}

fn sequence(lattices: &[Lattice], paths: &[PathBuf]) -> Result<Sequence> {
    let stages = lattices
        .iter()
        .zip(paths)
        .map(|(l, p)| Ffd::new(l).with_context(|| p.display().to_string()))
        .collect::<Result<Vec<_>>>()?;
    Ok(Sequence::new(stages))
}

fn apply_mesh(a: &ApplyArgs, lattices: &[Lattice], seq: &Sequence, to: MeshFormat) -> Result<()> {
    require_dim(seq, &a.lattices, 3, "a mesh")?;
    let options = ApplyMeshOptions {
        jacobian: a.jacobian,
        preserve_volume: a.preserve_volume,
        ..Default::default()
    };
    // A binary PLY to PLY deformation streams, in bounded memory.
    if let Some(stream) = open_stream(&a.input, to, &options)? {
        let bar = vertex_bar(stream.vertices());
        write_atomic_with(&a.output, |out| {
            apply_mesh_stream(lattices, stream, out, &options, &|n| bar.inc(n as u64))?;
            Ok(())
        })?;
        bar.finish_and_clear();
        return Ok(());
    }
    let mut mesh = read_mesh(&a.input)?;
    let bar = vertex_bar(mesh.positions.len());
    let done =
        match morphkit::ffd::apply_mesh(lattices, &mut mesh, &options, &|n| bar.inc(n as u64)) {
            Ok(done) => done,
            Err(FfdError::NotClosed(defect)) => {
                return Err(bad_input(format!(
                    "{}: --preserve-volume needs a closed mesh: {defect}",
                    a.input.display()
                )))
            }
            Err(FfdError::VolumeNotKept { lattice, error }) => {
                return Err(anyhow::Error::new(*error).context(format!(
                    "--preserve-volume with {}",
                    a.lattices[lattice].display()
                )))
            }
            Err(e) => return Err(e.into()),
        };
    bar.finish_and_clear();
    if let Some(kept) = &done.volume_kept {
        say!(
            "volume {:.6}: {:.6} with the lattices as given, {:.6} after correcting {} ({} Newton steps)",
            kept.target,
            kept.before,
            kept.after,
            a.lattices[lattices.len() - 1].display(),
            kept.iterations
        );
    }
    if let Some(stats) = &done.jacobian {
        say!(
            "det J from {:.4} to {:.4}; {} of {} vertices fold (det J ≤ 0)",
            stats.min,
            stats.max,
            stats.folds,
            done.vertices
        );
    }
    match &done.enclosed {
        Some(Ok(volume)) => say!(
            "enclosed volume {:.6} before, {:.6} after",
            volume.before,
            volume.after
        ),
        Some(Err(defect)) => {
            say!("the mesh is not closed ({defect}), so it encloses no volume")
        }
        None => {}
    }
    let encoded = encode_mesh(&mesh, to, &WriteOptions::default())?;
    for w in &encoded.warnings {
        eprintln!("warning: {}: {w}", a.output.display());
    }
    write_atomic(&a.output, &encoded.bytes)
}

fn apply_image(a: &ApplyArgs, seq: &Sequence) -> Result<()> {
    require_dim(seq, &a.lattices, 2, "an image")?;
    if !(a.tolerance > 0.0 && a.tolerance.is_finite()) {
        return Err(bad_input(format!(
            "--tolerance {}: expected a positive number of pixels",
            a.tolerance
        )));
    }
    let image = read_image(&a.input)?;
    let (w, h) = image.size();
    let (folds, min_det) = fold_count(seq, w, h, 4);
    if folds > 0 {
        eprintln!(
            "warning: the lattice folds the image over itself (det J ≤ 0 at {folds} of the points of a 4-pixel grid; smallest det J {min_det:.3})"
        );
    }
    let interpolation = match a.interp {
        Interp::Nearest => Interpolation::Nearest,
        Interp::Bilinear => Interpolation::Bilinear,
        Interp::Bicubic => Interpolation::Bicubic,
    };
    let out = morphkit::map_image!(&image, img => {
        warp_image(seq, img, interpolation, a.tolerance, a.antialias)?.0
    });
    write_atomic(&a.output, &encode_image(&out, &a.output)?)
}

fn apply_points(a: &ApplyArgs, seq: &Sequence, format: PointFormat) -> Result<()> {
    require_dim(seq, &a.lattices, 2, "a point file")?;
    let pts = read_points(&a.input)?;
    let moved: Vec<Point2> = pts
        .iter()
        .map(|p| {
            let q = seq.deform([p.x, p.y, 0.0]);
            Point2::new(q[0], q[1])
        })
        .collect();
    write_atomic(&a.output, format_points(&moved, format).as_bytes())
}
