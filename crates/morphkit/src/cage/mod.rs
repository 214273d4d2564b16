//! Deformation handles: a low-resolution *cage* drives a high-resolution model. Each model
//! point x is written once as a combination of the cage's vertices (and, for Green
//! coordinates, of its face normals); moving the cage moves the model,
//! x' = Σᵢ wᵢ(x) vᵢ' (+ Σⱼ ψⱼ(x) sⱼ nⱼ').
//!
//! | file | what it computes |
//! |---|---|
//! | [`deform_mesh`] | a mesh moved by a binding, normals recomputed, everything else kept |
//! | [`binding`] | bind once (the weights matrix of the model points), deform many times (a matrix product) |
//! | [`sparsify`] | dropping the smallest weights of a binding within a stated error bound |
//! | [`binding_file`] | the binding file (safetensors): writing and reading, dense, sparse or compressed |
//! | `weight_rows` | the row product Σₖ wₖ·bₖ of a deformation, vectorised (internal) |
//! | [`compressed_weights`] | the weights as block-affine fits over Morton-ordered blocks plus 8-bit residuals, with an error bound |
//! | [`polygon`] | the 2D cage as a polygon: simple-polygon check, orientation, winding number, ear clipping |
//! | [`mean_value_2d`] | 2D mean value coordinates (Floater 2003; Hormann & Floater 2006), any simple polygon, inside and out |
//! | [`green_2d`] | 2D Green coordinates (Lipman, Levin & Cohen-Or 2008): vertex and edge-normal terms, inside the cage |
//! | [`image_warp`] | an image warped by moving a polygon cage: an adaptively refined mesh, forward-mapped and scan-converted |
//! | [`mean_value_3d`] | Ju, Schaefer & Warren's mean value coordinates of a closed triangle cage (inside and outside) |
//! | [`green_3d`] | Lipman, Levin & Cohen-Or's Green coordinates of a closed triangle cage (inside only) |
//! | `triangle_cage` | the checked rest triangle cage: its shared edges, unit normals and areas (internal) |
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

pub mod binding;
pub mod binding_file;
pub mod compressed_weights;
pub mod deform_mesh;
pub mod green_2d;
pub mod image_warp;
pub mod mean_value_2d;
pub mod polygon;
pub mod sparsify;
mod weight_rows;

pub use green_2d::Green2;
pub use image_warp::{warp_image_by_cage, CageOutside, CageWarp};
pub use mean_value_2d::MeanValue2;

pub mod green_3d;
pub mod mean_value_3d;
mod triangle_cage;

pub use green_3d::Green3;
pub use mean_value_3d::MeanValue3;

/// A 2D cage: a simple polygon, its vertices in order (either orientation; the coordinate
/// systems that care normalise it and say so).
#[derive(Clone, Debug, PartialEq)]
pub struct Cage2 {
    pub vertices: Vec<Point2>,
}

impl Cage2 {
    /// A cage from `(x, y)` pairs.
    pub fn from_xy(vertices: &[(f64, f64)]) -> Self {
        Cage2 {
            vertices: vertices.iter().map(|&(x, y)| Point2::new(x, y)).collect(),
        }
    }
}

/// A non-convex test cage (two reflex vertices, 3 and 4), positively oriented; its notch
/// around (3, 3) is outside.
#[cfg(test)]
pub(crate) const TEST_ARROW: [(f64, f64); 7] = [
    (0.0, 0.0),
    (6.0, 0.0),
    (6.0, 3.0),
    (3.0, 1.5),
    (1.0, 4.0),
    (4.0, 6.0),
    (0.0, 6.0),
];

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
    /// True when there are no weights (never, for a valid cage).
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// The weights of `x` (relative to the rest cage) into `out`, `out.len() == self.len()`.
    fn weights(&self, x: [f64; 3], out: &mut [f64]);
    /// The vectors the weights combine, from the deformed cage's vertex positions (same
    /// count and order as the rest cage's vertices, same triangles).
    fn basis(&self, deformed: &[[f64; 3]]) -> Vec<[f64; 3]>;
}

/// A coordinate system of a rest 2D cage, as [`Coordinates3`] in the plane: a deformed
/// point is x' = Σₖ weightₖ(x) · basisₖ(deformed cage).
pub trait Coordinates2: Sync {
    /// How many weights each point has.
    fn len(&self) -> usize;
    /// True when there are no weights (never, for a valid cage).
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// The rest cage's vertices, in the caller's order.
    fn rest_vertices(&self) -> &[Point2];
    /// The weights of `x` (relative to the rest cage) into `out`, `out.len() == self.len()`.
    fn weights(&self, x: Point2, out: &mut [f64]);
    /// The vectors the weights combine, from the deformed cage's vertices (same count and
    /// order as the rest cage's).
    fn basis(&self, deformed: &[Point2]) -> Vec<Point2>;
    /// True where the coordinates are defined: everywhere for mean value coordinates, inside
    /// the cage (boundary included) for Green coordinates.
    fn defined_at(&self, x: Point2) -> bool;
    /// The deformed position of `x`: Σₖ weightₖ(x) · basisₖ, with the basis of
    /// [`basis`](Self::basis) and `scratch` of length `len()`.
    fn map(&self, basis: &[Point2], x: Point2, scratch: &mut [f64]) -> Point2 {
        self.weights(x, scratch);
        let (mut px, mut py) = (0.0, 0.0);
        for (w, b) in scratch.iter().zip(basis) {
            px += w * b.x;
            py += w * b.y;
        }
        Point2::new(px, py)
    }
}

/// Checks that a deformed 2D cage has the rest cage's vertex count and finite vertices.
pub fn check_deformed(rest: usize, deformed: &[Point2]) -> Result<(), CageError> {
    if deformed.len() != rest {
        return Err(CageError::VertexCountMismatch {
            expected: rest,
            got: deformed.len(),
        });
    }
    match deformed.iter().position(|p| !p.is_finite()) {
        Some(index) => Err(CageError::NonFinite { index }),
        None => Ok(()),
    }
}

/// Why a cage, a binding or a deformation request cannot be used. Every message names the
/// offending vertex, edge, face or point.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CageError {
    /// A deformed cage that is not the rest cage moved: the first difference.
    #[error("the deformed cage has {0}")]
    DifferentTopology(String),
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
    #[error("cage vertex {index} ({x}, {y}) repeats vertex {first}; each vertex of a cage polygon must be distinct")]
    RepeatedVertex {
        index: usize,
        first: usize,
        x: f64,
        y: f64,
    },
    #[error("cage edges {first} (vertices {first}–{first_end}) and {second} (vertices {second}–{second_end}) intersect; a cage must be a simple polygon")]
    EdgesIntersect {
        first: usize,
        first_end: usize,
        second: usize,
        second_end: usize,
    },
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
    #[error("{file}: {message}")]
    File { file: String, message: String },
    #[error("the binding is for a mesh of {expected} vertices, not {got}; bind this mesh, or deform the mesh it was made for")]
    OtherVertexCount { expected: usize, got: usize },
    #[error("the binding is for another mesh of {points} vertices (the checksum of its positions differs); bind this mesh, or deform the mesh it was made for")]
    OtherMesh { points: usize },
}
