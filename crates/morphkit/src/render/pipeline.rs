//! The render pipeline: [`render`] turns plain mesh buffers ([`MeshData`]) seen by a
//! [`Camera`] under an [`Illumination`] into an image and its per-pixel buffers
//! ([`Rendered`]), following the image formation of the [module docs](super): per-vertex
//! transform and projection, the z-buffer ([`zbuffer`](super::zbuffer)), shadow maps, deferred
//! shading ([`shade`](super::shade)) and the supersampling box filter. O(vertices + triangles)
//! setup and O(samples) shading, in parallel.

// Coordinate loops (`for c in 0..3`) index several arrays at once; iterators would hide that.
#![allow(clippy::needless_range_loop)]

use super::camera::{self, Camera};
use super::lights::Illumination;
use super::shade::{self, Albedo, ShadeInput};
use super::shadow::ShadowMap;
use super::zbuffer::{rasterize, Buffers, Culling, DepthInterpolation, ScreenVertex, NO_TRIANGLE};
use super::{RenderError, MAX_SAMPLES, MAX_SAMPLES_PER_SIDE, MAX_SUPERSAMPLE};
use crate::mesh::vertex_normals::vertex_normals_of;
use crate::raster::Image;
use rayon::prelude::*;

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
