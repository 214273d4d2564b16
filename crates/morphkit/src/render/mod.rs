//! A software renderer for triangle meshes with per-vertex colour: the image formation model
//! of Blanz & Vetter's morphable model (SIGGRAPH 1999) — pose, perspective or scaled
//! orthographic projection, Phong illumination with cast shadows, colour transformation —
//! plus what analysis-by-synthesis fitting needs besides the image: per pixel the depth, the
//! visible triangle and its barycentric coordinates.
//!
//! | file | what it computes |
//! |---|---|
//! | [`camera`] | [`Pose`] (x_c = s·R·x + t; Euler angles or a rotation vector), [`Projection`] (perspective, scaled orthographic), [`Camera::framing`] |
//! | [`lights`] | [`Illumination`]: ambient, directed lights, Phong specular, contrast, gains, offsets |
//! | [`zbuffer`] | the z-buffer: visible triangle per pixel, perspective-correct barycentrics, [`Buffers`] |
//! | [`shadow`] | [`ShadowMap`]: cast shadows of a directed light, with a slope-scaled depth bias |
//! | [`pipeline`] | [`render`]: the image formation below, from [`MeshData`] and [`RenderOptions`] to [`Rendered`] |
//! | [`render_mesh`](mod@render_mesh) | a [`Mesh`](crate::mesh::Mesh) rendered with a camera framing it ([`View`], with its [`Up`] axis) |
//! | [`scene`] | [`render_scene`]: the mesh with a ground plane, line overlays and a camera framed on other points or given: the `morphkit render` job |
//! | [`overlay`] | [`Overlay`]: segments and points in model coordinates drawn over a rendering, on top or depth-tested |
//! | [`ground`] | the ground plane under a model |
//! | [`camera_file`] | the camera file (JSON): a camera saved and read back exactly |
//! | [`shade`] | deferred per-pixel shading, smooth (area-weighted) vertex normals, the supersampling box filter |
//!
//! # Image formation
//! 1. Every vertex goes to camera coordinates, x_c = s·R·x + t (right-handed; x right, y up,
//!    the camera at the origin looking down **−z**), and is projected to the image: pixels,
//!    x right, **y down**, the centre of the top-left pixel at (0, 0); u = c_x + f·x_c/d,
//!    v = c_y − f·y_c/d with view depth d = −z_c (perspective), or u = c_x + k·x_c,
//!    v = c_y − k·y_c (orthographic). See [`camera`].
//! 2. Visibility: each triangle that faces the camera (front faces are counter-clockwise as
//!    seen by the camera; culling is optional) is scan-converted at the pixel centres of the
//!    (supersampled) image with the raster module's exact top-left rule, keeping the
//!    nearest per pixel (see [`zbuffer`]).
//! 3. With shadows, each directed light renders a shadow map (see [`shadow`]).
//! 4. Each covered sample is shaded at its centre: perspective-correct barycentrics
//!    interpolate position, normal and albedo on the 3D triangle, and the colour is
//!
//!    ```text
//!    I_lit,c = a_c A_c + Σ_l s_l L_l,c (A_c max(0, ⟨n, l⟩) + k_s max(0, ⟨r_l, v⟩)^ν)
//!    I_c     = g_c (c I_lit,c + (1 − c) Λ) + o_c,     Λ = 0.3 I_lit,r + 0.59 I_lit,g + 0.11 I_lit,b
//!    ```
//!
//!    (see [`lights`]; s_l = 0 in light l's shadow). Empty samples get the background.
//! 5. n × n supersamples are box-filtered (alpha-weighted) into each pixel.
//!
//! The [`Buffers`] always describe the pixel centres of the output image, also when
//! supersampling (the visibility pass then runs once more at the output resolution), so a
//! fitting gets one exact triangle and λ per pixel.
//!
//! # Speed
//! Per-triangle work (projection, setup, culling) is done once, in parallel; the z-buffer is
//! filled in parallel row bands; shading is deferred, so its cost is per sample, whatever the
//! triangle count. See `benchmarks/benches/render.rs`.
//!
//! # Failure modes
//! Bad input is an error ([`RenderError`]): an index out of range, a non-finite position,
//! normal or colour, count mismatches, a zero or too large image, a bad camera or
//! illumination. Not errors, but dropped: triangles degenerate in the image (after snapping
//! to 1/256 px), and with a perspective camera **triangles with a vertex behind the near
//! plane** (they are not clipped — keep the model in front of the camera). Colours are not
//! gamma-encoded: the 8-bit image holds clamp(I, 0, 1)·255.
//!
//! ```
//! use morphkit::render::{render, Camera, Illumination, MeshData, Pose, Projection, RenderOptions};
//! // One triangle facing the camera, seen orthographically.
//! let positions = [[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [0.0, 1.0, 0.0]];
//! let triangles = [[0, 1, 2]];
//! let mesh = MeshData::new(&positions, &triangles);
//! let camera = Camera::framing(&positions, Pose::default(),
//!     Projection::Orthographic { pixels_per_unit: 1.0 }, 64, 64, 0.9);
//! let options = RenderOptions { width: 64, height: 64, ..RenderOptions::default() };
//! let out = render(&mesh, &camera, &Illumination::default(), &options).unwrap();
//! let centre = 32 * 64 + 32;
//! assert_eq!(out.buffers.triangle[centre], 0);
//! // Default light from the camera, albedo 0.8: (0.3 + 0.7) · 0.8.
//! assert!((out.color[centre][0] - 0.8).abs() < 1e-6);
//! assert_eq!(out.image.pixel(32, 32), &[204, 204, 204, 255]);
//! ```

// Coordinate loops (`for c in 0..3`) index several arrays at once; iterators would hide that.
#![allow(clippy::needless_range_loop)]

pub mod camera;
pub mod camera_file;
pub mod ground;
pub mod lights;
pub mod overlay;
pub mod pipeline;
pub mod render_mesh;
pub mod scene;
pub mod shade;
pub mod shadow;
pub mod zbuffer;

pub use camera::{Camera, Pose, Projection};
pub use lights::{DirectedLight, Illumination};
pub use overlay::{draw_overlay, Overlay, Segment};
pub use pipeline::{render, Background, MeshData, RenderOptions, Rendered};
pub use render_mesh::{render_mesh, MeshRender, Up, View};
pub use scene::{render_scene, Scene};
pub use shadow::ShadowMap;
pub use zbuffer::{Buffers, Culling, NO_TRIANGLE};

/// Largest number of samples per side (image side × supersampling factor).
pub const MAX_SAMPLES_PER_SIDE: usize = 1 << 16;
/// Largest number of samples in all (width · height · n²).
pub const MAX_SAMPLES: usize = 1 << 27;
/// Largest supersampling factor.
pub const MAX_SUPERSAMPLE: usize = 16;

/// Why a mesh, camera, illumination or options cannot be rendered.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RenderError {
    #[error("the mesh has no faces to render")]
    NoFaces,
    #[error("image size {width}×{height}: both sides must be at least 1 pixel")]
    ZeroImageSize { width: usize, height: usize },
    #[error("image size {width}×{height} with {supersample}× supersampling is too large (at most {MAX_SAMPLES_PER_SIDE} samples per side and {MAX_SAMPLES} in all)")]
    ImageTooLarge {
        width: usize,
        height: usize,
        supersample: usize,
    },
    #[error("supersampling factor {0} must be 1 to {MAX_SUPERSAMPLE}")]
    Supersample(usize),
    #[error("triangle {triangle} uses vertex {index}, but the mesh has {vertices} vertices")]
    IndexOutOfRange {
        triangle: usize,
        index: u32,
        vertices: usize,
    },
    #[error("{0} triangles are too many (at most 2³² − 2)")]
    TooManyTriangles(usize),
    #[error("vertex {vertex}: position {position:?} is not finite")]
    NonFinitePosition { vertex: usize, position: [f64; 3] },
    #[error("vertex {vertex}: normal {normal:?} is not finite")]
    NonFiniteNormal { vertex: usize, normal: [f64; 3] },
    #[error("vertex {vertex}: colour {color:?} is not finite")]
    NonFiniteColor { vertex: usize, color: [f32; 3] },
    #[error("{colors} vertex colours for {vertices} vertices (one per vertex needed)")]
    ColorCountMismatch { colors: usize, vertices: usize },
    #[error("{normals} vertex normals for {vertices} vertices (one per vertex needed)")]
    NormalCountMismatch { normals: usize, vertices: usize },
    #[error("camera: {0}")]
    Camera(String),
    #[error("{file}: {message}")]
    CameraFile { file: String, message: String },
    #[error("illumination: {0}")]
    Illumination(String),
    #[error("render options: {0}")]
    Options(String),
}

#[cfg(test)]
mod tests;
