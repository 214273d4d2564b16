//! Free-form deformation (Sederberg & Parry, SIGGRAPH 1986): embed an object in a lattice of
//! control points, move the control points, and every point of space inside the lattice
//! follows, X̂ = Σᵢⱼₖ Bᵢ(s) Bⱼ(t) Bₖ(u) P̂ᵢⱼₖ.
//!
//! | file | what it computes |
//! |---|---|
//! | [`lattice`] | the parallelepiped lattice (2D or 3D), rest positions, validation, degree elevation |
//! | [`bernstein`] | the Bernstein basis of any degree, its derivative, degree elevation |
//! | [`bspline`] | uniform cubic B-splines with any number of control points per axis (local control) |
//! | [`deformation`] | [`Ffd`]: a lattice prepared for evaluation; local coordinates; deforming one point |
//! | [`apply`] | deforming millions of points: SIMD over points, separable contraction, in parallel |
//! | [`deform_mesh`] | a mesh through a sequence of lattices: positions, normals by the Jacobian, det J per vertex |
//! | [`apply_mesh`](mod@apply_mesh) | the whole job on a mesh: lattices in order, volume preservation, the det J report; in memory or streamed from a binary PLY |
//! | [`jacobian`] | J = ∂X̂/∂X, det J (volume change, folds), normals by the cofactor matrix |
//! | [`direct_manipulation`] | Hsu, Hughes & Kaufman 1992: the smallest lattice change that moves given points to given targets |
//! | [`compose`] | several lattices applied in sequence, with the chain rule for J |
//! | [`image_warp`] | a 2D FFD of an image: the inverse map by Newton's method, on the raster module's refined grid |
//! | [`lattice_file`] | the lattice file (JSON) |
//! | [`point_selection`] | control points chosen by index, wildcard (`*`) and range (`1..2`) |
//! | [`control_net`] | the control net: which control points are neighbours, as segments to draw |
//! | [`volume`] | the smallest lattice change that keeps a closed mesh's volume (Newton on the constraint) |
//!
//! A 2D lattice deforms the plane (images, point sets); a 3D lattice deforms space (meshes).

// Coordinate loops (`for c in 0..3`) index several arrays at once; iterators would hide that.
#![allow(clippy::needless_range_loop)]

pub mod apply;
pub mod apply_mesh;
pub mod bernstein;
pub mod bspline;
pub mod compose;
pub mod control_net;
pub mod deform_mesh;
pub mod deformation;
pub mod direct_manipulation;
pub mod image_warp;
pub mod jacobian;
pub mod lattice;
pub mod lattice_file;
pub mod point_selection;
pub mod volume;

pub use apply_mesh::{apply_mesh, apply_mesh_stream, ApplyMeshOptions, MeshApplied};
pub use compose::Sequence;
pub use deformation::Ffd;
pub use jacobian::JacobianStats;
pub use lattice::{Basis, Lattice};

/// Why a lattice or a deformation request is not usable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FfdError {
    #[error("invalid lattice: {0}")]
    Invalid(String),
    #[error("{file}: {message}")]
    File { file: String, message: String },
    /// A control point selection (`i,j[,k]` with wildcards and ranges) that does not fit the
    /// lattice.
    #[error("{0}")]
    Selection(String),
    /// Volume preservation was asked for a mesh that is not closed (its first bad edge).
    #[error("volume preservation needs a closed mesh: {0}")]
    NotClosed(crate::mesh::volume::EdgeDefect),
    /// Volume preservation could not correct lattice `lattice` (its index in the sequence).
    #[error("volume preservation with lattice {lattice}: {error}")]
    VolumeNotKept {
        lattice: usize,
        error: Box<FfdError>,
    },
}
