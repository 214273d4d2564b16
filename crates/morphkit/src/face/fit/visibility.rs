//! Which vertices of a fitted face the photo shows: in front in the z-buffer of the fitted
//! camera (the renderer's rasteriser at the photo's size) and facing the camera, and how
//! many pixels each stands for. O(n + triangles + pixels covered).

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
    /// The image area (pixels²) each visible vertex stands for: a third of the projected
    /// area of each of its triangles (0 for hidden vertices). A mesh denser at the eyes and lips
    /// (MediaPipe's) has small areas there: a sum over vertices weighted by `area` is a sum
    /// over the face's pixels, where a plain sum over vertices is not.
    pub area: Vec<f64>,
    /// Pixels the face covers.
    pub covered: usize,
}

/// The z-buffer of a face seen by a fitted camera in a photo: what is in front where.
pub(crate) struct FaceDepth {
    render: crate::render::Camera,
    vis: crate::render::zbuffer::Visibility,
    mode: DepthInterpolation,
    width: usize,
    height: usize,
    /// How far behind the front surface a point still counts as on it (1 % of the face).
    tolerance: f64,
}

impl FaceDepth {
    pub(crate) fn new(
        positions: &[[f64; 3]],
        triangles: &[[u32; 3]],
        camera: &FitCamera,
        width: usize,
        height: usize,
    ) -> Self {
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
            .map(|&p| Self::screen_of(&render, p, width, height))
            .collect();
        let vis = rasterize(&screen, triangles, width, height, mode, Culling::BackFaces);
        FaceDepth {
            render,
            vis,
            mode,
            width,
            height,
            tolerance: 0.01 * size,
        }
    }

    fn screen_of(
        render: &crate::render::Camera,
        p: [f64; 3],
        width: usize,
        height: usize,
    ) -> ScreenVertex {
        match render.project(p, width, height) {
            Some([x, y, depth]) => ScreenVertex { x, y, depth },
            None => ScreenVertex {
                x: f64::NAN,
                y: f64::NAN,
                depth: f64::NAN,
            },
        }
    }

    /// Where model point `p` lands (pixel, depth).
    pub(crate) fn screen(&self, p: [f64; 3]) -> ScreenVertex {
        Self::screen_of(&self.render, p, self.width, self.height)
    }

    /// True when the point at screen position `s` is the front surface there.
    pub(crate) fn shows(&self, s: ScreenVertex) -> bool {
        let (px, py) = (s.x.round(), s.y.round());
        let inside = px >= 0.0 && py >= 0.0 && px < self.width as f64 && py < self.height as f64;
        inside && {
            let at = py as usize * self.width + px as usize;
            self.vis.triangle[at] != NO_TRIANGLE && {
                let front = self.mode.depth(self.vis.key[at]) as f64;
                s.depth <= front + self.tolerance
            }
        }
    }

    /// Pixels the face covers.
    pub(crate) fn covered(&self) -> usize {
        self.vis
            .triangle
            .iter()
            .filter(|&&t| t != NO_TRIANGLE)
            .count()
    }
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
    let depth = FaceDepth::new(positions, triangles, camera, width, height);
    let mut out = VertexViews {
        pixel: Vec::with_capacity(positions.len()),
        normal: Vec::with_capacity(positions.len()),
        cos_view: Vec::with_capacity(positions.len()),
        visible: Vec::with_capacity(positions.len()),
        area: vec![0.0; positions.len()],
        covered: depth.covered(),
    };
    for (i, &p) in positions.iter().enumerate() {
        let s = depth.screen(p);
        let n = crate::geom::vec3::normalize(super::camera::mat_vec(&camera.rotation, normals[i]));
        let cos = dot(n, camera.towards_viewer(p));
        out.pixel.push([s.x, s.y]);
        out.normal.push(n);
        out.cos_view.push(cos);
        out.visible.push(cos > 0.0 && depth.shows(s));
    }
    for t in triangles {
        let [a, b, c] = t.map(|v| v as usize);
        let [pa, pb, pc] = [a, b, c].map(|v| out.pixel[v]);
        let third =
            ((pb[0] - pa[0]) * (pc[1] - pa[1]) - (pb[1] - pa[1]) * (pc[0] - pa[0])).abs() / 6.0;
        if third.is_finite() {
            for v in [a, b, c] {
                if out.visible[v] {
                    out.area[v] += third;
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const W: usize = 8;
    const H: usize = 6;

    /// A plane far larger than the image, facing the camera either way (both windings), seen
    /// by an orthographic camera that puts the origin at the image's centre.
    fn plane() -> (Vec<[f64; 3]>, Vec<[u32; 3]>, FitCamera) {
        let positions = vec![
            [-100.0, -100.0, 0.0],
            [100.0, -100.0, 0.0],
            [100.0, 100.0, 0.0],
            [-100.0, 100.0, 0.0],
            [0.0, 0.0, 0.0],
        ];
        let triangles = vec![[0, 1, 2], [0, 2, 3], [0, 2, 1], [0, 3, 2]];
        let camera = FitCamera {
            rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            translation: [0.5 * W as f64, 0.5 * H as f64, 0.0],
            model: CameraModel::Orthographic { scale: 1.0 },
        };
        (positions, triangles, camera)
    }

    #[test]
    fn a_point_shows_only_on_pixels_of_the_image() {
        let (positions, triangles, camera) = plane();
        let depth = FaceDepth::new(&positions, &triangles, &camera, W, H);
        let centre = depth.screen([0.0, 0.0, 0.0]);
        assert!(depth.shows(centre));
        let at = |x: f64, y: f64| ScreenVertex { x, y, ..centre };
        // Pixel centres are at integers: x = W − 0.6 rounds into the last column, W − 0.4
        // past it (and likewise for y).
        assert!(depth.shows(at(W as f64 - 0.6, centre.y)));
        assert!(!depth.shows(at(W as f64 - 0.4, centre.y)));
        assert!(depth.shows(at(centre.x, H as f64 - 0.6)));
        assert!(!depth.shows(at(centre.x, H as f64 - 0.4)));
        assert!(!depth.shows(at(-0.6, centre.y)));
        assert!(!depth.shows(at(centre.x, -0.6)));
        // Behind the surface by more than the tolerance.
        assert!(!depth.shows(ScreenVertex {
            depth: centre.depth + 1e6,
            ..centre
        }));
    }

    #[test]
    fn a_vertex_seen_edge_on_is_not_visible() {
        let (positions, triangles, camera) = plane();
        let facing = [[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]].map(|n| {
            let normals = vec![n; positions.len()];
            vertex_views(&positions, &normals, &triangles, &camera, W, H).visible[4]
        });
        assert_eq!(
            facing.iter().filter(|&&v| v).count(),
            1,
            "one side faces the camera"
        );
        // A normal in the image plane: cos = 0 exactly.
        let normals = vec![[1.0, 0.0, 0.0]; positions.len()];
        let v = vertex_views(&positions, &normals, &triangles, &camera, W, H);
        assert_eq!(v.cos_view[4], 0.0);
        assert!(!v.visible[4]);
    }
}
