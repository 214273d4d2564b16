//! A polygon [`Mesh`] rendered with a camera that frames it: the job of `morphkit render`
//! (and of the face renders), as one call. Polygons are fan-triangulated, the file's
//! per-vertex colours and normals are used when present, the camera is
//! [`Camera::framing`] of the mesh's bounding box for the view's rotation and projection, and
//! an opaque image drops its alpha channel.
//!
//! Costs one [`render`] plus O(vertices) for the framing and O(pixels) for the coverage count.
//!
//! ```
//! use morphkit::mesh::primitives::icosphere;
//! use morphkit::render::{render_mesh, Illumination, RenderOptions, View};
//! let sphere = icosphere(2, 1.0).unwrap();
//! let options = RenderOptions { width: 64, height: 48, ..RenderOptions::default() };
//! let out = render_mesh(&sphere, &View::default(), &Illumination::default(), &options).unwrap();
//! assert_eq!((out.image.width, out.image.height, out.image.channels), (64, 48, 3));
//! assert!(out.covered > 0 && out.covered < 64 * 48);
//! ```

use super::camera::{Camera, Pose, Projection};
use super::lights::Illumination;
use super::pipeline::{render, Background, MeshData, RenderOptions, Rendered};
use super::zbuffer::NO_TRIANGLE;
use super::RenderError;
use crate::mesh::Mesh;
use crate::raster::Image;

/// How the camera looks at the mesh. Default: front view, perspective with a 30° vertical
/// field of view, the mesh filling 90 % of the smaller image side.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    /// The mesh's rotation (Euler angles: [`Pose::from_euler_deg`]). Default value: none.
    pub rotation: Pose,
    /// Perspective or scaled orthographic. Default value: perspective, 30° field of view.
    pub projection: Projection,
    /// The fraction of the smaller image side the mesh's bounding sphere fills. Default
    /// value: 0.9.
    pub fill: f64,
}

impl Default for View {
    fn default() -> Self {
        View {
            rotation: Pose::default(),
            projection: Projection::PerspectiveFov { fov_y_deg: 30.0 },
            fill: 0.9,
        }
    }
}

/// A rendered mesh.
#[derive(Clone, Debug)]
pub struct MeshRender {
    /// 8-bit RGB, or RGBA with a transparent background.
    pub image: Image<u8>,
    /// The renderer's full output: linear colour and the per-pixel buffers.
    pub rendered: Rendered,
    /// The camera used (to render something else with the same framing).
    pub camera: Camera,
    /// Triangles drawn (after fan triangulation).
    pub triangles: usize,
    /// Pixels whose centre some triangle covers.
    pub covered: usize,
}

/// Renders `mesh` framed by `view` (see the module docs). A mesh without faces is
/// [`RenderError::NoFaces`].
pub fn render_mesh(
    mesh: &Mesh,
    view: &View,
    illumination: &Illumination,
    options: &RenderOptions,
) -> Result<MeshRender, RenderError> {
    let triangles: Vec<[u32; 3]> = mesh.triangles().collect();
    if triangles.is_empty() {
        return Err(RenderError::NoFaces);
    }
    let mut data = MeshData::new(&mesh.positions, &triangles);
    if mesh.colors.len() == mesh.positions.len() {
        data = data.with_colors(&mesh.colors);
    }
    if mesh.has_per_vertex_normals() {
        data = data.with_normals(&mesh.normals);
    }
    let camera = Camera::framing(
        &mesh.positions,
        view.rotation,
        view.projection,
        options.width,
        options.height,
        view.fill,
    );
    let rendered = render(&data, &camera, illumination, options)?;
    let image = if options.background == Background::Transparent {
        rendered.image.clone()
    } else {
        Image {
            width: options.width,
            height: options.height,
            channels: 3,
            data: rendered
                .image
                .data
                .chunks_exact(4)
                .flat_map(|p| [p[0], p[1], p[2]])
                .collect(),
        }
    };
    let covered = rendered
        .buffers
        .triangle
        .iter()
        .filter(|&&t| t != NO_TRIANGLE)
        .count();
    Ok(MeshRender {
        image,
        rendered,
        camera,
        triangles: triangles.len(),
        covered,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_mesh_without_faces_is_an_error_and_transparent_keeps_alpha() {
        let empty = Mesh {
            positions: vec![[0.0; 3]; 3],
            ..Mesh::default()
        };
        let o = RenderOptions::default();
        let err = render_mesh(&empty, &View::default(), &Illumination::default(), &o);
        assert!(matches!(err, Err(RenderError::NoFaces)));
        let sphere = crate::mesh::primitives::icosphere(1, 1.0).unwrap();
        let o = RenderOptions {
            width: 32,
            height: 32,
            background: Background::Transparent,
            ..RenderOptions::default()
        };
        let out = render_mesh(&sphere, &View::default(), &Illumination::default(), &o).unwrap();
        assert_eq!(out.image.channels, 4);
        let opaque = out.image.data.chunks_exact(4).filter(|p| p[3] > 0).count();
        assert_eq!(opaque, out.covered);
    }
}
