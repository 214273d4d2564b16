//! # morphkit
//!
//! Warping, morphing and deforming images, meshes and faces.
//!
//! The library is layered; each module only uses the ones below it:
//! - [`geom`] — points, exact predicates (Shewchuk's, via `robust`), barycentric coordinates;
//!   [`points`] — reading point-set files; [`safetensors`] — the container of our data files; [`sample`] — reproducible point sets.
//! - [`triangulation`] — Delaunay, the naive O(n³) triangulation, Lawson flips, quality
//!   measures, point location; [`raster`] — image buffers, sampling, triangle scan
//!   conversion; [`mesh`] — the polygon mesh and its files (OBJ, PLY, STL, OFF), volume,
//!   closedness, vertex normals, generated primitives.
//! - [`warp`] — control-point image warps (piecewise affine, thin-plate spline);
//!   [`morph`] — morph frames between two images; [`ffd`] — free-form deformation of
//!   space by a lattice of control points (Bernstein or B-spline), its Jacobian;
//!   [`cage`] — deformation handles: mean value and Green coordinates of a cage, binding;
//!   [`render`] — a software renderer of meshes (Blanz & Vetter's image formation: pose,
//!   projection, Phong lighting, cast shadows) with per-pixel depth, triangle and barycentrics.
//! - [`face`] — the 3D morphable face model: a synthetic face population, PCA of shape and
//!   colour, sampling, projection, attribute directions, the model file (safetensors).
//!
//! Coordinates are image pixels: x to the right, y down, the centre of the top-left pixel at
//! (0, 0). The library does no printing; every fallible function returns a typed error.
//!
//! ```
//! use morphkit::geom::Point2;
//! use morphkit::triangulation::{delaunay, QualityReport};
//! let pts = morphkit::sample::uniform(100, 42, 512.0);
//! let t = delaunay(&pts).unwrap();
//! let q = QualityReport::new(&pts, &t);
//! assert!(q.min_angle_deg > 0.0);
//! ```

pub mod cage;
pub mod face;
pub mod ffd;
pub mod geom;
pub mod landmarks;
pub mod mesh;
pub mod morph;
pub mod points;
pub mod raster;
pub mod render;
pub mod safetensors;
pub mod sample;
pub mod triangulation;
pub mod warp;

pub use geom::Point2;

/// Every error the library returns.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Points(#[from] points::PointsError),
    #[error(transparent)]
    Triangulation(#[from] triangulation::TriangulationError),
    #[error(transparent)]
    Triangles(#[from] triangulation::json::TrianglesError),
    #[error(transparent)]
    Image(#[from] raster::io::ImageIoError),
    #[error(transparent)]
    Warp(#[from] warp::WarpError),
    #[error(transparent)]
    Morph(#[from] morph::MorphError),
    #[error(transparent)]
    Ffd(#[from] ffd::FfdError),
    #[error(transparent)]
    Mesh(#[from] mesh::MeshError),
    #[error(transparent)]
    Render(#[from] render::RenderError),
    #[error(transparent)]
    Face(#[from] face::FaceError),
    #[error(transparent)]
    Cage(#[from] cage::CageError),
    #[error(transparent)]
    Landmarks(#[from] landmarks::LandmarkError),
}
