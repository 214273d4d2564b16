//! Which vertices of a fitted face the photo shows: in front in the z-buffer of the fitted
//! camera (the renderer's rasteriser at the photo's size) and facing the camera.
//! O(n + pixels covered).

use super::camera::{CameraModel, FitCamera};
use crate::geom::vec3::dot;
use crate::render::zbuffer::{rasterize, Culling, DepthInterpolation, ScreenVertex, NO_TRIANGLE};

/// Per vertex: where it lands, its unit normal in camera coordinates and the cosine between
/// the normal and the direction to the camera, and whether it is visible.
#[derive(Clone, Debug)]
pub struct VertexViews {
    pub pixel: Vec<[f64; 2]>,
    pub normal: Vec<[f64; 3]>,
    pub cos_view: Vec<f64>,
    pub visible: Vec<bool>,
    /// Pixels the face covers.
    pub covered: usize,
}

/// The views of the vertices `positions` (with `normals` in the model frame) of a mesh
/// with `triangles`, seen by `camera` in a `width` × `height` photo.
pub fn vertex_views(
    positions: &[[f64; 3]],
    normals: &[[f64; 3]],
    triangles: &[[u32; 3]],
    camera: &FitCamera,
    width: usize,
    height: usize,
) -> VertexViews {
    let size = crate::geom::vec3::bounding_box(positions)
        .map(|[lo, hi]| (0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f64>().sqrt())
        .unwrap_or(1.0);
    let render = camera.render_camera(width, height, size);
    let mode = match camera.model {
        CameraModel::Orthographic { .. } => DepthInterpolation::Linear,
        CameraModel::Perspective { .. } => DepthInterpolation::Perspective,
    };
    let screen: Vec<ScreenVertex> = positions
        .iter()
        .map(|&p| match render.project(p, width, height) {
            Some([x, y, depth]) => ScreenVertex { x, y, depth },
            None => ScreenVertex {
                x: f64::NAN,
                y: f64::NAN,
                depth: f64::NAN,
            },
        })
        .collect();
    let vis = rasterize(&screen, triangles, width, height, mode, Culling::BackFaces);
    let tolerance = 0.01 * size;
    let mut out = VertexViews {
        pixel: Vec::with_capacity(positions.len()),
        normal: Vec::with_capacity(positions.len()),
        cos_view: Vec::with_capacity(positions.len()),
        visible: Vec::with_capacity(positions.len()),
        covered: vis.triangle.iter().filter(|&&t| t != NO_TRIANGLE).count(),
    };
    for (i, s) in screen.iter().enumerate() {
        let n = crate::geom::vec3::normalize(super::camera::mat_vec(&camera.rotation, normals[i]));
        let cos = dot(n, camera.towards_viewer(positions[i]));
        let (px, py) = (s.x.round(), s.y.round());
        let inside = px >= 0.0 && py >= 0.0 && px < width as f64 && py < height as f64;
        let visible = inside && cos > 0.0 && {
            let at = py as usize * width + px as usize;
            vis.triangle[at] != NO_TRIANGLE && {
                let front = mode.depth(vis.key[at]) as f64;
                s.depth <= front + tolerance
            }
        };
        out.pixel.push([s.x, s.y]);
        out.normal.push(n);
        out.cos_view.push(cos);
        out.visible.push(visible);
    }
    out
}
