//! Deformation handles: a low-resolution *cage* drives a high-resolution model. Each model
//! point x is written once as a combination of the cage's vertices (and, for Green
//! coordinates, of its face normals); moving the cage moves the model,
//! x' = Σᵢ wᵢ(x) vᵢ' (+ Σⱼ ψⱼ(x) sⱼ nⱼ').
//!
//! | file | what it computes |
//! |---|---|
//! | [`validate`] | closed, manifold, outward, not self-intersecting: the first offending vertex, edge or faces |
//! | [`inside`] | which points lie inside a closed cage (exact ray parity on a grid), in parallel |
//! | [`make`] | a cage around a mesh: voxel envelope simplified by quadric edge collapse, or a subdivided box |
//! | [`voxel_envelope`] | the closed, manifold boundary of the dilated, filled voxels a mesh touches |
//! | [`simplify`] | Garland–Heckbert edge collapse that keeps the cage valid and given points inside |
//! | [`distance`] | point–triangle distance; the smallest distance from points to a cage |
//! | [`triangle_intersection`] | exact segment/triangle and triangle/triangle intersection tests |
//! | [`triangle_grid`] | a uniform grid of triangle bounding boxes for neighbour queries |
//!
//! A 2D cage is a simple polygon ([`Cage2`]); a 3D cage is a closed, consistently oriented
//! triangle mesh ([`Cage3`]). Both are plain data; every coordinate system takes the rest
//! cage once (precomputing what it can) and then evaluates weights point by point, through
//! [`Coordinates3`] in 3D, so that binding and deformation do not depend on which
//! coordinates they carry.

pub mod distance;
pub mod inside;
pub mod make;
pub mod simplify;
pub mod triangle_grid;
pub mod triangle_intersection;
pub mod validate;
pub mod voxel_envelope;

use crate::geom::Point2;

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
    #[error("the deformed cage has {got} vertices but the rest cage has {expected}; expected the same vertices in the same order")]
    VertexCountMismatch { expected: usize, got: usize },
    #[error("cage face {face} uses vertex {index}, but the cage has {vertices} vertices")]
    IndexOutOfRange {
        face: usize,
        index: u32,
        vertices: usize,
    },
    #[error("cage face {face} (vertices {vertices:?}) is degenerate: zero area")]
    DegenerateFace { face: usize, vertices: [u32; 3] },
    #[error("the cage is open: edge {}–{} of face {face} is used by no other face; expected a closed surface", edge[0], edge[1])]
    OpenEdge { edge: [u32; 2], face: usize },
    #[error("the cage is not manifold: edge {}–{} is used by {uses} faces ({faces:?}); expected 2", edge[0], edge[1])]
    NonManifoldEdge {
        edge: [u32; 2],
        faces: Vec<usize>,
        uses: usize,
    },
    #[error("the cage is not manifold at vertex {vertex}: its faces form more than one fan")]
    NonManifoldVertex { vertex: usize },
    #[error("the cage is not consistently oriented: faces {} and {} both use edge {}–{} in the same direction (one of them is flipped)", faces[0], faces[1], edge[0], edge[1])]
    InconsistentOrientation { edge: [u32; 2], faces: [usize; 2] },
    #[error("the cage is inside out: its signed volume is {volume}; expected positive (faces counter-clockwise seen from outside)")]
    InsideOut { volume: f64 },
    #[error("the cage intersects itself: faces {} and {} cross", faces[0], faces[1])]
    SelfIntersection { faces: [usize; 2] },
    #[error(
        "{count} model point(s) lie outside the cage, the first is point {first} at {point:?}"
    )]
    PointsOutside {
        count: usize,
        first: usize,
        point: [f64; 3],
    },
    #[error("could not simplify the cage to {target} faces: stopped at {reached} faces (every further collapse would cut into the mesh, fold or intersect the cage); ask for at least {reached} faces or a smaller margin")]
    FaceTargetUnreachable { target: usize, reached: usize },
    #[error("{0}")]
    Invalid(String),
}
