//! Control-point image warps: each control point has a source and a destination position,
//! and the warp moves the content at source i to destination i.
//! The drawing machinery they share lives in [`raster`](crate::raster): triangles by affine
//! maps ([`affine_triangles`](crate::raster::affine_triangles)) and any backward map on a
//! refined grid ([`refined_grid`](crate::raster::refined_grid)).
//!
//! | file | what it computes |
//! |---|---|
//! | [`method`] | [`Method`], the choice of warp, and the [`ControlPointWarp`] it prepares |
//! | [`control_points`] | validation of point pairs, the fixed anchor points on the image frame |
//! | [`outside_hull`] | clearing the smooth warps' output outside the destination hull (`Outside::Transparent`) |
//! | [`piecewise_affine`] | the lecture's piecewise affine warp over the Delaunay triangulation of the destination points |
//! | [`moving_least_squares`] | Schaefer et al.'s moving least squares: affine, similarity, rigid |
//! | [`thin_plate_spline`] | Bookstein's thin-plate spline, evaluated on a refined grid within a measured tolerance |
//!
//! Every warp maps *backwards*: for each output pixel p it finds the source position s(p)
//! and samples the input there, so the output has no holes.

pub mod control_points;
pub mod method;
pub mod moving_least_squares;
pub mod outside_hull;
pub mod piecewise_affine;
pub mod thin_plate_spline;

pub use crate::raster::image_warp::{Warp, WarpSettings, Warped};
pub use control_points::{ControlPoints, Outside};
pub use method::{ControlPointWarp, Method};
pub use moving_least_squares::{MlsKind, MovingLeastSquares};
pub use piecewise_affine::PiecewiseAffine;
pub use thin_plate_spline::ThinPlateSpline;

use crate::triangulation::TriangulationError;

/// Why a warp cannot be set up.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WarpError {
    #[error("{src} source points but {dst} destination points; expected the same count, in the same order")]
    CountMismatch { src: usize, dst: usize },
    #[error("{what} point {index} is not finite ({x}, {y})")]
    NonFinite {
        what: &'static str,
        index: usize,
        x: f64,
        y: f64,
    },
    #[error("destination point {index} ({x}, {y}) repeats destination point {first}; each destination must be distinct")]
    DuplicateDestination {
        index: usize,
        first: usize,
        x: f64,
        y: f64,
    },
    #[error("{count} control point(s); a warp needs at least {needed}")]
    TooFewPoints { count: usize, needed: usize },
    #[error("the destination points: {0}")]
    Triangulation(#[from] TriangulationError),
    #[error("{0}")]
    Degenerate(&'static str),
    #[error("the image is empty ({width} × {height})")]
    EmptyImage { width: usize, height: usize },
}

/// Something worth telling the user about a warp that still works.
#[derive(Clone, Debug, PartialEq)]
pub enum WarpWarning {
    /// A destination triangle whose source triangle has the opposite orientation: the warp
    /// folds the image over itself there. Indices into the control points (anchors follow
    /// the user's points).
    FoldOver { triangle: [u32; 3] },
    /// A control point (source or destination) outside the image.
    OutsideImage {
        what: &'static str,
        index: usize,
        x: f64,
        y: f64,
    },
}
