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
pub mod lights;
pub mod shade;
pub mod shadow;
pub mod zbuffer;

pub use camera::{Camera, Pose, Projection};
pub use lights::{DirectedLight, Illumination};
pub use shadow::ShadowMap;
pub use zbuffer::{Buffers, Culling, NO_TRIANGLE};

use crate::mesh::vertex_normals::vertex_normals_of;
use crate::raster::Image;
use rayon::prelude::*;
use shade::{Albedo, ShadeInput};
use zbuffer::{rasterize, DepthInterpolation, ScreenVertex};

/// Largest number of samples per side (image side × supersampling factor).
pub const MAX_SAMPLES_PER_SIDE: usize = 1 << 16;
/// Largest number of samples in all (width · height · n²).
pub const MAX_SAMPLES: usize = 1 << 27;
/// Largest supersampling factor.
pub const MAX_SUPERSAMPLE: usize = 16;

/// Why a mesh, camera, illumination or options cannot be rendered.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RenderError {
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
    #[error("illumination: {0}")]
    Illumination(String),
    #[error("render options: {0}")]
    Options(String),
}

/// The mesh to render, as plain buffers.
#[derive(Clone, Copy, Debug)]
pub struct MeshData<'a> {
    /// Vertex positions, model coordinates.
    pub positions: &'a [[f64; 3]],
    /// Vertex indices; front faces are counter-clockwise seen from outside.
    pub triangles: &'a [[u32; 3]],
    /// Per-vertex albedo, linear RGB in [0, 1], interpolated over triangles; `None`:
    /// [`RenderOptions::albedo`] everywhere.
    pub colors: Option<&'a [[f32; 3]]>,
    /// Per-vertex normals, model coordinates, any length (normalised after interpolation);
    /// `None`: area-weighted smooth normals ([`vertex_normals`]).
    pub normals: Option<&'a [[f64; 3]]>,
}

impl<'a> MeshData<'a> {
    /// A mesh without colours or normals.
    pub fn new(positions: &'a [[f64; 3]], triangles: &'a [[u32; 3]]) -> Self {
        MeshData {
            positions,
            triangles,
            colors: None,
            normals: None,
        }
    }

    /// With per-vertex colours.
    pub fn with_colors(self, colors: &'a [[f32; 3]]) -> Self {
        MeshData {
            colors: Some(colors),
            ..self
        }
    }

    /// With per-vertex normals.
    pub fn with_normals(self, normals: &'a [[f64; 3]]) -> Self {
        MeshData {
            normals: Some(normals),
            ..self
        }
    }

    /// Checks indices, counts and that every value is finite.
    pub fn validate(&self) -> Result<(), RenderError> {
        let n = self.positions.len();
        if self.triangles.len() >= NO_TRIANGLE as usize {
            return Err(RenderError::TooManyTriangles(self.triangles.len()));
        }
        // Sequential: a few hundred thousand comparisons cost less than waking threads.
        for (triangle, t) in self.triangles.iter().enumerate() {
            if let Some(&index) = t.iter().find(|&&i| i as usize >= n) {
                return Err(RenderError::IndexOutOfRange {
                    triangle,
                    index,
                    vertices: n,
                });
            }
        }
        let finite = |v: &[f64; 3]| v.iter().all(|c| c.is_finite());
        if let Some(vertex) = self.positions.iter().position(|p| !finite(p)) {
            return Err(RenderError::NonFinitePosition {
                vertex,
                position: self.positions[vertex],
            });
        }
        if let Some(colors) = self.colors {
            if colors.len() != n {
                return Err(RenderError::ColorCountMismatch {
                    colors: colors.len(),
                    vertices: n,
                });
            }
            if let Some(vertex) = colors.iter().position(|c| !c.iter().all(|v| v.is_finite())) {
                return Err(RenderError::NonFiniteColor {
                    vertex,
                    color: colors[vertex],
                });
            }
        }
        if let Some(normals) = self.normals {
            if normals.len() != n {
                return Err(RenderError::NormalCountMismatch {
                    normals: normals.len(),
                    vertices: n,
                });
            }
            if let Some(vertex) = normals.iter().position(|v| !finite(v)) {
                return Err(RenderError::NonFiniteNormal {
                    vertex,
                    normal: normals[vertex],
                });
            }
        }
        Ok(())
    }
}

/// What empty pixels show.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Background {
    /// An opaque colour, linear RGB in [0, 1].
    Color([f32; 3]),
    /// Alpha 0 (colour 0).
    Transparent,
}

/// How to render: image size, anti-aliasing, background, culling, shadows.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderOptions {
    /// Image width in pixels (≥ 1). Default: 512.
    pub width: usize,
    /// Image height in pixels (≥ 1). Default: 512.
    pub height: usize,
    /// Anti-aliasing: n × n samples per pixel (on a regular grid at the centres of the
    /// pixel's n × n sub-squares), box-filtered; 1 to [`MAX_SUPERSAMPLE`]. Default: 1.
    pub supersample: usize,
    /// Default: opaque black.
    pub background: Background,
    /// Default: [`Culling::BackFaces`]. With [`Culling::None`], back faces are shaded with
    /// reversed normals.
    pub culling: Culling,
    /// Cast shadows of the directed lights (one shadow map each). Default: false.
    pub shadows: bool,
    /// Shadow map side in texels (≥ 2). Default: 1024.
    pub shadow_map_size: usize,
    /// Shadow depth bias in texels, slope-scaled (see [`shadow`]). Default: 1.
    pub shadow_bias: f64,
    /// The albedo of meshes without colours, linear RGB. Default: (0.8, 0.8, 0.8).
    pub albedo: [f32; 3],
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            width: 512,
            height: 512,
            supersample: 1,
            background: Background::Color([0.0; 3]),
            culling: Culling::BackFaces,
            shadows: false,
            shadow_map_size: 1024,
            shadow_bias: 1.0,
            albedo: [0.8; 3],
        }
    }
}

impl RenderOptions {
    /// Checks sizes, the supersampling factor and the shadow parameters.
    pub fn validate(&self) -> Result<(), RenderError> {
        let (w, h, n) = (self.width, self.height, self.supersample);
        if w == 0 || h == 0 {
            return Err(RenderError::ZeroImageSize {
                width: w,
                height: h,
            });
        }
        if !(1..=MAX_SUPERSAMPLE).contains(&n) {
            return Err(RenderError::Supersample(n));
        }
        let too_large = w.max(h).saturating_mul(n) > MAX_SAMPLES_PER_SIDE
            || w.saturating_mul(h).saturating_mul(n * n) > MAX_SAMPLES;
        if too_large {
            return Err(RenderError::ImageTooLarge {
                width: w,
                height: h,
                supersample: n,
            });
        }
        if self.shadows {
            if !(2..=MAX_SAMPLES_PER_SIDE).contains(&self.shadow_map_size) {
                return Err(RenderError::Options(format!(
                    "shadow map size {} must be 2 to {MAX_SAMPLES_PER_SIDE}",
                    self.shadow_map_size
                )));
            }
            if !(self.shadow_bias.is_finite() && self.shadow_bias >= 0.0) {
                return Err(RenderError::Options(format!(
                    "shadow bias {} must be finite and ≥ 0",
                    self.shadow_bias
                )));
            }
        }
        if !self.albedo.iter().all(|c| c.is_finite()) {
            return Err(RenderError::Options(format!(
                "albedo {:?} is not finite",
                self.albedo
            )));
        }
        if let Background::Color(c) = self.background {
            if !c.iter().all(|v| v.is_finite()) {
                return Err(RenderError::Options(format!(
                    "background {c:?} is not finite"
                )));
            }
        }
        Ok(())
    }
}

/// A rendered image with its per-pixel buffers.
#[derive(Clone, Debug)]
pub struct Rendered {
    /// 8-bit RGBA, `width` × `height`: clamp(I, 0, 1)·255, alpha 255 where opaque.
    pub image: Image<u8>,
    /// The same, unclamped linear RGBA (straight alpha), row-major — for fitting.
    pub color: Vec<[f32; 4]>,
    /// Depth, triangle id and barycentrics per pixel centre.
    pub buffers: Buffers,
}

/// Renders `mesh` seen by `camera` under `illumination` (see the module docs for the model
/// and conventions).
pub fn render(
    mesh: &MeshData,
    camera: &Camera,
    illumination: &Illumination,
    options: &RenderOptions,
) -> Result<Rendered, RenderError> {
    options.validate()?;
    mesh.validate()?;
    let lights = illumination.prepare()?;
    let (w, h, n) = (options.width, options.height, options.supersample);
    let projector = camera.projector(w, h, n)?;
    let mode = if projector.orthographic {
        DepthInterpolation::Linear
    } else {
        DepthInterpolation::Perspective
    };

    // Per vertex, once: camera coordinates, normals, image positions.
    let pose = &camera.pose;
    let positions: Vec<[f64; 3]> = mesh
        .positions
        .par_iter()
        .with_min_len(4096)
        .map(|&p| pose.transform_point(p))
        .collect();
    let normals: Vec<[f32; 3]> = match mesh.normals {
        Some(given) => given
            .par_iter()
            .with_min_len(4096)
            .map(|&v| unit_f32(pose.rotate(v)))
            .collect(),
        None => vertex_normals_of(&positions, mesh.triangles.iter().map(|t| &t[..]))
            .into_iter()
            .map(unit_f32)
            .collect(),
    };
    let screen_at = |proj: camera::Projector| -> Vec<ScreenVertex> {
        positions
            .par_iter()
            .with_min_len(4096)
            .map(|&p| {
                let [x, y, depth] = proj.project(p);
                ScreenVertex { x, y, depth }
            })
            .collect()
    };
    let screen = screen_at(projector);

    let vis = rasterize(&screen, mesh.triangles, w * n, h * n, mode, options.culling);

    let shadows: Vec<Option<ShadowMap>> = lights
        .lights
        .iter()
        .map(|&(l, _)| {
            options.shadows.then(|| {
                ShadowMap::build(
                    &positions,
                    mesh.triangles,
                    l.map(f64::from),
                    options.shadow_map_size,
                    options.shadow_bias,
                )
            })
        })
        .collect();

    let background = match options.background {
        Background::Color([r, g, b]) => [r, g, b, 1.0],
        Background::Transparent => [0.0; 4],
    };
    let input = ShadeInput {
        vis: &vis,
        screen: &screen,
        triangles: mesh.triangles,
        positions: &positions,
        normals: &normals,
        albedo: match mesh.colors {
            Some(c) => Albedo::PerVertex(c),
            None => Albedo::Uniform(options.albedo),
        },
        mode,
        lights: &lights,
        shadows: &shadows,
        background,
        two_sided: options.culling == Culling::None,
    };
    let (samples, sample_buffers) = shade::shade(&input, n == 1);
    let color = shade::downsample(samples, n, w, h);
    let buffers = match sample_buffers {
        // Without supersampling the samples are the pixel centres.
        Some((depth, bary)) => Buffers {
            width: w,
            height: h,
            depth,
            triangle: vis.triangle,
            bary,
        },
        None => {
            let one = camera.projector(w, h, 1)?;
            let screen1 = screen_at(one);
            let vis1 = rasterize(&screen1, mesh.triangles, w, h, mode, options.culling);
            Buffers::from_visibility(&vis1, &screen1, mesh.triangles, mode)
        }
    };
    let mut image = Image::<u8>::new(w, h, 4);
    image
        .data
        .par_chunks_mut(4 * w)
        .zip(color.par_chunks(w))
        .for_each(|(out, row)| {
            for (px, c) in out.chunks_exact_mut(4).zip(row) {
                for k in 0..4 {
                    px[k] = (c[k].clamp(0.0, 1.0) * 255.0 + 0.5) as u8;
                }
            }
        });
    Ok(Rendered {
        image,
        color,
        buffers,
    })
}

fn unit_f32(v: [f64; 3]) -> [f32; 3] {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    if n > 0.0 && n.is_finite() {
        v.map(|c| (c / n) as f32)
    } else {
        [0.0; 3]
    }
}

#[cfg(test)]
mod tests;
