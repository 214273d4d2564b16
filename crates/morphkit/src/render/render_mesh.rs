//! A polygon [`Mesh`] rendered with a camera that frames it: the job of `morphkit render`
//! (and of the face renders), as one call. Polygons are fan-triangulated, the file's
//! per-vertex colours and normals are used when present, the camera is
//! [`Camera::framing`] of the mesh's bounding box for the view's rotation and projection, and
//! an opaque image drops its alpha channel.
//!
//! Costs one [`render`](super::render) plus O(vertices) for the framing and O(pixels) for the coverage count.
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

use super::camera::{mat_mul, Camera, Mat3, Pose, Projection};
use super::lights::Illumination;
use super::pipeline::{RenderOptions, Rendered};
use super::scene::Scene;
use super::RenderError;
use crate::mesh::Mesh;
use crate::raster::Image;

/// Which model axis points up on screen before the view's rotation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Up {
    /// +y up, the model seen from +z (OBJ, glTF and the face models' convention).
    #[default]
    Y,
    /// +z up, the model seen from −y (Blender's and most CAD programs' front view).
    Z,
}

impl Up {
    /// The rotation taking this up axis to +y (the camera's up) and the front to +z.
    pub fn basis(self) -> Mat3 {
        match self {
            Up::Y => [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            // (x, y, z) → (x, z, −y).
            Up::Z => [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]],
        }
    }
}

/// How the camera looks at the mesh. Default: front view, y up, perspective with a 30°
/// vertical field of view, the mesh filling 90 % of the smaller image side.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    /// The mesh's rotation (Euler angles: [`Pose::from_euler_deg`]), applied after the
    /// [`up`](Self::up) axis is turned to the screen's up, so yaw turns about the model's up
    /// axis. Default value: none.
    pub rotation: Pose,
    /// Perspective or scaled orthographic. Default value: perspective, 30° field of view.
    pub projection: Projection,
    /// The fraction of the smaller image side the mesh's bounding sphere fills. Default
    /// value: 0.9.
    pub fill: f64,
    /// The model's up axis. Default value: [`Up::Y`].
    pub up: Up,
}

impl Default for View {
    fn default() -> Self {
        View {
            rotation: Pose::default(),
            projection: Projection::PerspectiveFov { fov_y_deg: 30.0 },
            fill: 0.9,
            up: Up::Y,
        }
    }
}

impl View {
    /// The model's whole rotation: [`rotation`](Self::rotation) after the up axis's basis.
    pub fn model_rotation(&self) -> Pose {
        Pose {
            rotation: mat_mul(&self.rotation.rotation, &self.up.basis()),
            ..self.rotation
        }
    }

    /// The camera that frames `positions` in a `width` × `height` image as this view says.
    pub fn camera_framing(&self, positions: &[[f64; 3]], width: usize, height: usize) -> Camera {
        Camera::framing(
            positions,
            self.model_rotation(),
            self.projection,
            width,
            height,
            self.fill,
        )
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
    /// Triangles of the mesh drawn (after fan triangulation; a ground plane not counted).
    pub triangles: usize,
    /// Pixels whose centre some triangle of the mesh covers.
    pub covered: usize,
}

/// Renders `mesh` framed by `view` (see the module docs). A mesh without faces is
/// [`RenderError::NoFaces`]. [`render_scene`](super::scene::render_scene) with nothing
/// besides the mesh.
pub fn render_mesh(
    mesh: &Mesh,
    view: &View,
    illumination: &Illumination,
    options: &RenderOptions,
) -> Result<MeshRender, RenderError> {
    super::scene::render_scene(mesh, &Scene::default(), view, illumination, options)
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::render::Background;

    #[test]
    fn z_up_turns_the_model_z_axis_to_the_screen_up() {
        let view = View {
            up: Up::Z,
            rotation: Pose::from_euler_deg(90.0, 0.0, 0.0),
            ..View::default()
        };
        let r = view.model_rotation();
        let close = |a: [f64; 3], b: [f64; 3]| (0..3).all(|c| (a[c] - b[c]).abs() < 1e-12);
        assert!(
            close(r.rotate([0.0, 0.0, 1.0]), [0.0, 1.0, 0.0]),
            "z stays up under yaw"
        );
        // Unturned, the model's −y faces the camera (+z); yaw 90° turns it to +x.
        assert!(close(r.rotate([0.0, -1.0, 0.0]), [1.0, 0.0, 0.0]));
    }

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
