//! # morphkit
//!
//! Warping, morphing and deforming images, meshes and faces: control-point image warps
//! (piecewise affine, thin-plate spline, and moving least squares — MLS, affine, similarity
//! and rigid — after Schaefer, McPhail & Warren 2006), morphs and averages, triangulations,
//! free-form and cage deformation, a software renderer, face landmarks, and a 3D morphable
//! face model with its fitting to photos.
//!
//! The library is a house of floors; each module only uses the floors below it (the test
//! `tests/floors.rs` checks it on the source):
//! - floor 0: [`geom`] — points, exact predicates (Shewchuk's, via `robust`), barycentric
//!   coordinates, 3D vectors, segment tests.
//! - floor 1: [`atomic_write`] — files written through a temporary and a rename, the
//!   temporaries registered for an interrupted run to remove; [`buffer`] — large fresh
//!   buffers on transparent huge pages; [`number_text`] —
//!   numbers in text files; [`progress`] — the progress callback;
//!   [`random`] — reproducible random numbers and point sets; [`safetensors`] — the container
//!   of our data files.
//! - floor 2: [`points`] — point-set files; [`triangulation`] — Delaunay, the naive O(n³)
//!   triangulation, Lawson flips, quality measures, point location; [`mesh`] — the polygon
//!   mesh and its files (OBJ, PLY, STL, OFF); [`raster`] — images, sampling, triangle scan
//!   conversion, drawing by affine triangles or by any backward map, the [`Warp`](raster::image_warp::Warp)
//!   trait every image warp implements.
//! - floor 3: [`landmarks`] — face detection and the 468-point face mesh (MediaPipe's
//!   networks, run by tract); [`warp`] — control-point image warps (piecewise affine,
//!   thin-plate spline, moving least squares (MLS): affine, similarity, rigid;
//!   [`warp::Method`]); [`ffd`] — free-form deformation by Bernstein or
//!   B-spline lattices, its Jacobian; [`cage`] — deformation handles: mean value and Green
//!   coordinates, binding, cage image warps; [`render`] — a software renderer of meshes
//!   (Blanz & Vetter's image formation) with per-pixel depth, triangle and barycentrics.
//! - floor 4: [`morph`] — morph frames and sequences, averages; [`face`] — the 3D morphable
//!   face model (synthetic faces, PCA, attributes, the Basel Face Model import) and its
//!   fitting to photos ([`face::fit`]); [`batch`] — manifests of warp jobs, each run,
//!   skipped or failed on its own (the CLI's `batch` and the Python binding share it).
//!
//! Every job of the `morphkit` command line is one call here (the README's "Architecture"
//! lists them), errors are typed and gathered in [`Error`], and long calls report through a
//! [`progress::Progress`] callback.
//!
//! Coordinates are image pixels: x to the right, y down, the centre of the top-left pixel at
//! (0, 0). The library does no printing; every fallible function returns a typed error.
//!
//! ```
//! use morphkit::geom::Point2;
//! use morphkit::triangulation::{delaunay, QualityReport};
//! let pts = morphkit::random::uniform(100, 42, 512.0);
//! let t = delaunay(&pts).unwrap();
//! let q = QualityReport::new(&pts, &t);
//! assert!(q.min_angle_deg > 0.0);
//! ```

pub mod atomic_write;
pub mod batch;
pub mod buffer;
pub mod cage;
pub mod face;
pub mod ffd;
pub mod geom;
pub mod landmarks;
pub mod mesh;
pub mod morph;
pub mod number_text;
pub mod points;
pub mod progress;
pub mod random;
pub mod raster;
pub mod render;
pub mod safetensors;
pub mod triangulation;
pub mod warp;

pub use geom::Point2;

mod error;
pub use error::{is_input_error, Error};
