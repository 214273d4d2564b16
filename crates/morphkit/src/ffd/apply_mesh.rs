//! Applying one or more lattices to a mesh as one job: the whole `morphkit ffd apply` on a
//! mesh, in memory ([`apply_mesh`]) or streamed from a binary PLY file ([`apply_mesh_stream`]).
//!
//! # Algorithm
//! The lattices are applied in the order given ([`Sequence`]). Normals are transformed
//! exactly by the Jacobian of the whole sequence at their undeformed vertex (cofactor rule,
//! [`transform_normals`]), then the positions go through the batch kernel of each lattice in
//! turn ([`Ffd::deform_points`](super::Ffd::deform_points)).
//!
//! - **Volume preservation** ([`ApplyMeshOptions::preserve_volume`], closed meshes): the
//!   vertices are taken through every lattice but the last, and the last lattice is changed
//!   as little as possible (Newton on the volume constraint, [`preserve_volume`]) so that the
//!   enclosed volume after the whole sequence equals the volume before, to
//!   [`ApplyMeshOptions::volume_tolerance`] (relative; default 10⁻⁴, i.e. 0.01 %). The
//!   corrected lattice replaces the last one for the deformation and is returned.
//! - **The volume-change report** ([`ApplyMeshOptions::jacobian`]): det J of the (corrected)
//!   sequence at every vertex before deformation, its range and the folds (det J ≤ 0), the
//!   vertices coloured by [`det_colour`] (white: volume kept, blue: shrunk, red: grown,
//!   black: folded), and for a closed mesh the enclosed volume before and after.
//! - **Streaming** ([`open_stream`], [`apply_mesh_stream`]): a binary PLY with the vertex
//!   element first is read [`ApplyMeshOptions::chunk`] vertices at a time (default
//!   [`DEFAULT_CHUNK`], about a million); each chunk's normals and positions are deformed as
//!   above and written back into the same records, and everything else (the header, the
//!   faces, other properties) is copied byte for byte ([`PlyVertexStream`]). The two options
//!   above need the whole mesh and do not stream.
//!
//! # Complexity
//! O(V · L) for V vertices and lattices of L control points (Bernstein; B-splines: 64 per
//! point) per lattice, in parallel, plus one Jacobian — O(L) — per normal; the report adds
//! one Jacobian per vertex and O(F) for closedness and the volumes; volume preservation adds
//! a few Newton steps, each one deformation by the last lattice and one pass over the
//! triangles and the vertex weights. Memory: the mesh when in memory; O(chunk) when streamed,
//! whatever the size of the file.
//!
//! # Guarantees
//! The in-memory and the streamed result are the same vertices (both deform in f64, tested);
//! the streamed file differs from its input only in the vertices' positions and normals.
//! With volume preservation the enclosed volume is kept to the tolerance; vertices outside
//! every lattice do not move.
//!
//! # Failure modes
//! No lattice, a lattice that is not 3D or not valid ([`FfdError::Invalid`]); volume
//! preservation on a mesh that is not closed ([`FfdError::NotClosed`], with the first bad
//! edge) or that it cannot reach ([`FfdError::VolumeNotKept`]: no vertex inside the last
//! lattice, no enclosed volume, no convergence); a corrupt PLY or an unwritable output
//! (streaming, [`MeshError`]). A correction so large that the lattice folds is not prevented
//! (the report's folds show it).
//!
//! ```
//! use morphkit::ffd::apply_mesh::{apply_mesh, ApplyMeshOptions};
//! use morphkit::ffd::{Basis, Lattice};
//! use morphkit::mesh::primitives::icosphere;
//! use morphkit::mesh::volume::signed_volume;
//! let mut mesh = icosphere(2, 1.0).unwrap();
//! let v0 = signed_volume(&mesh);
//! let [lo, hi] = mesh.bounding_box().unwrap();
//! let mut lat = Lattice::around_box(Basis::Bernstein, 3, lo, hi, [2, 2, 2], 0.1).unwrap();
//! let top = lat.index(1, 1, 2);
//! lat.control_points[top][2] += 0.5;
//! let options = ApplyMeshOptions { preserve_volume: true, ..Default::default() };
//! let done = apply_mesh(&[lat], &mut mesh, &options, &morphkit::progress::silent).unwrap();
//! assert!((signed_volume(&mesh) - v0).abs() <= 1e-4 * v0);
//! assert!(done.volume_kept.unwrap().iterations >= 1);
//! ```

use super::deform_mesh::{deform_mesh, jacobian_dets, transform_normals};
use super::jacobian::det_colour;
use super::volume::{preserve_volume, VolumePreserved};
use super::{Ffd, FfdError, JacobianStats, Lattice, Sequence};
use crate::mesh::ply::stream::PlyVertexStream;
use crate::mesh::volume::{closedness, signed_volume, triangles_volume, EdgeDefect};
use crate::mesh::{Mesh, MeshError, MeshFormat};
use crate::progress::Progress;
use std::io::Write;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Vertices per streamed chunk by default: 2²⁰ = 1,048,576 — the memory of a stream (for
/// float `x y z` records: 12 MB of records and 24 MB of their f64 copies; normals add as
/// much again).
pub const DEFAULT_CHUNK: usize = 1 << 20;

/// The relative volume tolerance of volume preservation by default: 10⁻⁴ (0.01 %).
pub const DEFAULT_VOLUME_TOLERANCE: f64 = 1e-4;

/// What [`apply_mesh`] and [`apply_mesh_stream`] do besides deforming.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ApplyMeshOptions {
    /// The volume-change report: colour the vertices by det J, its range and folds, and the
    /// enclosed volume before and after (closed meshes). In memory only. Default: false.
    pub jacobian: bool,
    /// Correct the last lattice so that a closed mesh keeps its enclosed volume. In memory
    /// only. Default: false.
    pub preserve_volume: bool,
    /// The relative tolerance of volume preservation. Default: [`DEFAULT_VOLUME_TOLERANCE`].
    pub volume_tolerance: f64,
    /// Vertices per chunk when streaming (at least 1). Default: [`DEFAULT_CHUNK`].
    pub chunk: usize,
}

impl Default for ApplyMeshOptions {
    fn default() -> Self {
        ApplyMeshOptions {
            jacobian: false,
            preserve_volume: false,
            volume_tolerance: DEFAULT_VOLUME_TOLERANCE,
            chunk: DEFAULT_CHUNK,
        }
    }
}

impl ApplyMeshOptions {
    /// Whether the options need the whole mesh in memory (the report or volume preservation).
    pub fn needs_whole_mesh(&self) -> bool {
        self.jacobian || self.preserve_volume
    }
}

/// The enclosed volume of a closed mesh before and after the deformation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnclosedVolume {
    pub before: f64,
    pub after: f64,
}

/// What [`apply_mesh`] or [`apply_mesh_stream`] did.
#[derive(Clone, Debug)]
pub struct MeshApplied {
    /// The number of vertices deformed.
    pub vertices: usize,
    /// True when the mesh was streamed from file to file.
    pub streamed: bool,
    /// With `preserve_volume`: the corrected last lattice, the target volume (the mesh's
    /// before deformation), the volume with the lattices as given and after the correction,
    /// and the Newton steps.
    pub volume_kept: Option<VolumePreserved>,
    /// With `jacobian`: the range of det J over the vertices (before deformation) and the
    /// vertices where the deformation folds.
    pub jacobian: Option<JacobianStats>,
    /// With `jacobian`: the enclosed volume before and after, or why the mesh encloses none
    /// (its first edge that is not closed).
    pub enclosed: Option<Result<EnclosedVolume, EdgeDefect>>,
}

/// The sequence of `lattices`, each checked valid and 3D.
fn sequence(lattices: &[Lattice]) -> Result<Sequence, FfdError> {
    if lattices.is_empty() {
        return Err(FfdError::Invalid("no lattice to apply".into()));
    }
    let stages = lattices
        .iter()
        .enumerate()
        .map(|(i, l)| {
            if l.dim != 3 {
                return Err(FfdError::Invalid(format!(
                    "lattice {i} is {}D; a mesh needs a 3D lattice",
                    l.dim
                )));
            }
            Ffd::new(l)
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Sequence::new(stages))
}

/// Deforms `mesh` in place by `lattices` applied in order (see the module docs): positions,
/// normals exactly, and per `options` the volume correction of the last lattice and the
/// det J colours. `progress` receives vertex counts adding up to the number of vertices.
///
/// # Errors
/// See the module docs: [`FfdError::Invalid`] for no lattice or one that is not valid and
/// 3D, [`FfdError::NotClosed`] and [`FfdError::VolumeNotKept`] for volume preservation.
/// On error the mesh is unchanged.
pub fn apply_mesh(
    lattices: &[Lattice],
    mesh: &mut Mesh,
    options: &ApplyMeshOptions,
    progress: &Progress,
) -> Result<MeshApplied, FfdError> {
    let mut seq = sequence(lattices)?;
    // Closedness and the volume only for the options that use them (each a pass over the faces).
    let closed = options.needs_whole_mesh().then(|| closedness(mesh));
    let volume_before = if options.needs_whole_mesh() {
        signed_volume(mesh)
    } else {
        f64::NAN
    };
    let mut volume_kept = None;
    if options.preserve_volume {
        if let Some(Err(defect)) = &closed {
            return Err(FfdError::NotClosed(defect.clone()));
        }
        // Through every lattice but the last, then correct the last.
        let mut positions = mesh.positions.clone();
        let last = seq.stages.len() - 1;
        Sequence::new(seq.stages[..last].to_vec()).deform_points(&mut positions, &|_| {});
        let triangles: Vec<[u32; 3]> = mesh.triangles().collect();
        let kept = preserve_volume(
            &lattices[last],
            &positions,
            &triangles,
            volume_before,
            options.volume_tolerance,
        )
        .map_err(|e| FfdError::VolumeNotKept {
            lattice: last,
            error: Box::new(e),
        })?;
        seq.stages[last] = Ffd::new(&kept.lattice)?;
        volume_kept = Some(kept);
    }
    let mut jacobian = None;
    if options.jacobian {
        let dets = jacobian_dets(&seq, &mesh.positions);
        jacobian = Some(JacobianStats::of(&dets));
        mesh.colors = dets.iter().map(|&d| det_colour(d)).collect();
    }
    let vertices = mesh.positions.len();
    deform_mesh(&seq, mesh, &in_vertices(seq.stages.len(), progress));
    let enclosed = match closed {
        Some(closed) if options.jacobian => Some(closed.map(|()| EnclosedVolume {
            before: volume_before,
            after: triangles_volume(&mesh.positions, mesh.triangles()),
        })),
        _ => None,
    };
    Ok(MeshApplied {
        vertices,
        streamed: false,
        volume_kept,
        jacobian,
        enclosed,
    })
}

/// Turns the running count of vertex passes that [`Sequence::deform_points`] reports
/// (`stage · vertices + done`, from worker threads in any order) into increments of
/// vertices through the whole sequence (the [`Progress`] convention): the increments of
/// ⌊passes / stages⌋ along the running maximum, which add up to the number of vertices.
fn in_vertices<'a>(stages: usize, progress: &'a Progress<'a>) -> impl Fn(usize) + Sync + 'a {
    let seen = AtomicUsize::new(0);
    move |passes: usize| {
        let before = seen.fetch_max(passes, Ordering::Relaxed);
        if passes > before {
            let n = passes / stages - before / stages;
            if n > 0 {
                progress(n);
            }
        }
    }
}

/// The open stream of `input` when [`apply_mesh_stream`] can deform it into a file of
/// `output` format: `input` is a binary PLY with the vertex element first and fixed-size
/// vertex records, `output` is PLY, and `options` need no whole mesh. `None` otherwise: then
/// read the mesh and use [`apply_mesh`].
///
/// # Errors
/// The file cannot be read, or its PLY header is malformed.
pub fn open_stream(
    input: &Path,
    output: MeshFormat,
    options: &ApplyMeshOptions,
) -> Result<Option<PlyVertexStream>, MeshError> {
    if MeshFormat::from_path(input) != Some(MeshFormat::Ply)
        || output != MeshFormat::Ply
        || options.needs_whole_mesh()
    {
        return Ok(None);
    }
    PlyVertexStream::open(input)
}

/// Streams `stream` into `out` deformed by `lattices` applied in order, in chunks of
/// `options.chunk` vertices (see the module docs). `progress` receives vertex counts adding
/// up to the number of vertices.
///
/// # Errors
/// [`FfdError::Invalid`] for no lattice, one that is not valid and 3D, or options that need
/// the whole mesh; [`MeshError`] when the file ends early or `out` cannot be written.
pub fn apply_mesh_stream<W: Write + ?Sized>(
    lattices: &[Lattice],
    stream: PlyVertexStream,
    out: &mut W,
    options: &ApplyMeshOptions,
    progress: &Progress,
) -> Result<MeshApplied, crate::Error> {
    if options.needs_whole_mesh() {
        return Err(FfdError::Invalid(
            "the det J report and volume preservation need the whole mesh; they do not stream"
                .into(),
        )
        .into());
    }
    let seq = sequence(lattices)?;
    let vertices = stream.vertices();
    stream.run(out, options.chunk, |chunk| {
        transform_normals(&seq, &chunk.positions, &mut chunk.normals, &[]);
        seq.deform_points(&mut chunk.positions, &|_| {});
        progress(chunk.positions.len());
    })?;
    Ok(MeshApplied {
        vertices,
        streamed: true,
        volume_kept: None,
        jacobian: None,
        enclosed: None,
    })
}

#[cfg(test)]
mod tests;
