//! Deformation handles: a low-resolution *cage* drives a high-resolution model. Each model
//! point x is written once as a combination of the cage's vertices (and, for Green
//! coordinates, of its face normals); moving the cage moves the model,
//! x' = Σᵢ wᵢ(x) vᵢ' (+ Σⱼ ψⱼ(x) sⱼ nⱼ').
//!
//! | file | what it computes |
//! |---|---|
//! | [`mean_value_3d`] | Ju, Schaefer & Warren's mean value coordinates of a closed triangle cage (inside and outside) |
//! | [`green_3d`] | Lipman, Levin & Cohen-Or's Green coordinates of a closed triangle cage (inside only) |
//! | `triangle_cage` | the checked rest triangle cage: its shared edges, unit normals and areas (internal) |
//!
//! A 2D cage is a simple polygon ([`Cage2`]); a 3D cage is a closed, consistently oriented
//! triangle mesh ([`Cage3`]). Both are plain data; every coordinate system takes the rest
//! cage once (precomputing what it can) and then evaluates weights point by point, through
//! [`Coordinates3`] in 3D, so that binding and deformation do not depend on which
//! coordinates they carry.

use crate::geom::Point2;

pub mod green_3d;
pub mod mean_value_3d;
mod triangle_cage;

/// A 2D cage: a simple polygon, its vertices in order (either orientation; the coordinate
/// systems that care normalise it and say so).
#[derive(Clone, Debug, PartialEq)]
pub struct Cage2 {
    pub vertices: Vec<Point2>,
}

/// A 3D cage: a closed, manifold triangle mesh whose triangles are counter-clockwise seen
/// from outside (outward normals), the convention of [`crate::mesh`].
#[derive(Clone, Debug, PartialEq)]
pub struct Cage3 {
    pub vertices: Vec<[f64; 3]>,
    pub triangles: Vec<[u32; 3]>,
}

/// A coordinate system of a rest 3D cage: for each model point, `len()` weights, and from a
/// deformed cage, the `len()` "basis" vectors they combine (the deformed vertices for mean
/// value coordinates; the deformed vertices followed by the scaled face normals sⱼnⱼ' for
/// Green coordinates). A deformed point is x' = Σₖ weightₖ(x) · basisₖ(deformed cage).
#[allow(clippy::len_without_is_empty)] // `len` is a count of weights, never zero.
pub trait Coordinates3: Sync {
    /// How many weights each point has.
    fn len(&self) -> usize;
    /// The weights of `x` (relative to the rest cage) into `out`, `out.len() == self.len()`.
    fn weights(&self, x: [f64; 3], out: &mut [f64]);
    /// The vectors the weights combine, from the deformed cage's vertex positions (same
    /// count and order as the rest cage's vertices, same triangles).
    fn basis(&self, deformed: &[[f64; 3]]) -> Vec<[f64; 3]>;
}

/// Why a cage, a binding or a deformation request cannot be used. Every message names the
/// offending vertex, edge, face or point.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CageError {
    #[error("the cage has {count} vertices; it needs at least {needed}")]
    TooFewVertices { count: usize, needed: usize },
    #[error("cage vertex {index} is not finite")]
    NonFinite { index: usize },
    #[error("the cage has {count} triangles; a closed triangle cage needs at least {needed}")]
    TooFewTriangles { count: usize, needed: usize },
    #[error("cage triangle {face} refers to vertex {index} but the cage has {count} vertices")]
    IndexOutOfRange {
        face: usize,
        index: u32,
        count: usize,
    },
    #[error("cage triangle {face} (vertices {vertices:?}) has zero area; expected three distinct, non-collinear corners")]
    DegenerateTriangle { face: usize, vertices: [u32; 3] },
    #[error("the deformed cage has {got} vertices but the rest cage has {expected}; expected the same vertices in the same order")]
    VertexCountMismatch { expected: usize, got: usize },
    #[error("{0}")]
    Invalid(String),
}
