//! `morphkit ffd apply`: an image, a point file or a mesh deformed by one or more lattices.

use super::{kind_of, InputKind};
use crate::failure::bad_input;
use crate::limits::read_image;
use crate::method_arg::Interp;
use crate::output::{check_output, write_atomic, write_atomic_with};
use crate::progress::vertex_bar;
use anyhow::{Context, Result};
use morphkit::ffd::apply_mesh::open_stream;
use morphkit::ffd::image_warp::{fold_count, warp_image};
use morphkit::ffd::lattice_file::read_lattice;
use morphkit::ffd::{apply_mesh_stream, ApplyMeshOptions, FfdError};
use morphkit::ffd::{Ffd, Lattice, Sequence};
use morphkit::mesh::{encode_mesh, read_mesh, MeshFormat, WriteOptions};
use morphkit::points::{format_points, read_points, PointFormat};
use morphkit::raster::io::encode_image;
use morphkit::Point2;
use std::path::{Path, PathBuf};

/// Deform an image, a point file or a mesh by one or more lattices.
#[derive(clap::Args)]
#[command(after_help = "Examples:
  morphkit ffd drag examples/data/grace_hopper_lattice.json --from 271,333 --to 271,370 -o longer_chin.json
  morphkit ffd apply examples/data/grace_hopper.jpg --lattice longer_chin.json -o longer_chin.png
  morphkit ffd apply examples/data/grace_hopper.pts --lattice longer_chin.json -o longer_chin.pts
  morphkit ffd init examples/data/peanut.obj --degree 2,1,1 -o peanut_lattice.json
  morphkit ffd move peanut_lattice.json --point 2,0,0 --by 0,0,1 --point 2,1,0 --by 0,0,1 -o lifted.json
  morphkit ffd apply examples/data/peanut.obj --lattice lifted.json --jacobian --preserve-volume -o lifted.ply

Points outside a lattice are unchanged. Images are resampled through the inverse map (found by
Newton's method within --tolerance); mesh normals are transformed by the Jacobian. A binary
PLY deformed into a PLY without --jacobian/--preserve-volume is streamed, a million vertices
at a time.")]
pub struct ApplyArgs {
    /// An image (2D lattices), a point file (2D) or a mesh (3D).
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
    /// Vertices per chunk when a binary PLY is streamed (default 1,048,576; smaller values are
    /// for tests).
    #[arg(long, hide = true, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    chunk: Option<u64>,
    /// Output: an image, a point file or a mesh like the input (the format follows the
    /// extension).
    #[arg(short, long, value_name = "OUTPUT")]
    output: PathBuf,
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

pub fn apply(a: ApplyArgs) -> Result<()> {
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
    check_output(&a.output, &inputs)?;
    if (a.jacobian || a.preserve_volume) && !matches!(kind, InputKind::Mesh(_)) {
        return Err(bad_input(
            "--jacobian and --preserve-volume apply to meshes (.obj, .ply, .stl, .off, .gltf, .glb)",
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
    let mut options = ApplyMeshOptions {
        jacobian: a.jacobian,
        preserve_volume: a.preserve_volume,
        ..Default::default()
    };
    if let Some(chunk) = a.chunk {
        options.chunk = chunk as usize;
    }
    // A binary PLY to PLY deformation streams, in bounded memory.
    if let Some(stream) = open_stream(&a.input, to, &options)? {
        let bar = vertex_bar(stream.vertices());
        let mut vertices = 0;
        write_atomic_with(&a.output, |out| {
            vertices = apply_mesh_stream(lattices, stream, out, &options, &|n| bar.inc(n as u64))?
                .vertices;
            Ok(())
        })?;
        bar.finish_and_clear();
        say!(
            "streamed {vertices} vertices in {} chunks → {}",
            vertices.div_ceil(options.chunk),
            a.output.display()
        );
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
            morphkit::number_text::shown_number(a.tolerance)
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
    let interpolation = a.interp.interpolation();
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
