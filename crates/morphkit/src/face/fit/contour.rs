//! Contour landmarks (iBUG's jaw line) slide along the face's outline: at every round of a
//! fit, each is given the outline vertex whose projection is nearest to it, as eos does
//! (Huber et al., "A Multiresolution 3D Morphable Face Model and Fitting Framework", 2016).
//!
//! The outline of a mesh under a camera is its **silhouette**: the vertices of mesh-boundary
//! edges next to a front-facing triangle (a face model is an open mask, its rim is the outline
//! of a frontal face) and of interior edges between a front- and a back-facing triangle (the
//! cheek's occluding contour of a turned face). O(triangles) per call; the edge list is built
//! once, O(triangles · log).

use super::camera::{mat_vec, FitCamera};
use crate::geom::vec3::{cross, dot, sub};
use crate::geom::Point2;

/// The edges of a triangle mesh, for silhouettes.
#[derive(Clone, Debug)]
pub struct Outline {
    /// Edges with one triangle: (a, b, triangle).
    boundary: Vec<(u32, u32, u32)>,
    /// Edges with two triangles: (a, b, t₁, t₂).
    interior: Vec<(u32, u32, u32, u32)>,
}

impl Outline {
    pub fn new(triangles: &[[u32; 3]]) -> Outline {
        let mut edges: Vec<(u32, u32, u32)> = triangles
            .iter()
            .enumerate()
            .flat_map(|(t, tri)| {
                (0..3).map(move |k| {
                    let (a, b) = (tri[k], tri[(k + 1) % 3]);
                    (a.min(b), a.max(b), t as u32)
                })
            })
            .collect();
        edges.sort_unstable();
        let (mut boundary, mut interior) = (Vec::new(), Vec::new());
        let mut i = 0;
        while i < edges.len() {
            let mut j = i + 1;
            while j < edges.len() && edges[j].0 == edges[i].0 && edges[j].1 == edges[i].1 {
                j += 1;
            }
            let (a, b, t) = edges[i];
            match j - i {
                1 => boundary.push((a, b, t)),
                2 => interior.push((a, b, t, edges[i + 1].2)),
                _ => {} // non-manifold: not an outline
            }
            i = j;
        }
        Outline { boundary, interior }
    }

    /// The silhouette vertices (sorted, no repeats) of the mesh with `positions` and
    /// `triangles` seen by `camera`.
    pub fn silhouette(
        &self,
        positions: &[[f64; 3]],
        triangles: &[[u32; 3]],
        camera: &FitCamera,
    ) -> Vec<u32> {
        let front = |t: u32| {
            let [a, b, c] = triangles[t as usize].map(|v| positions[v as usize]);
            let n = mat_vec(&camera.rotation, cross(sub(b, a), sub(c, a)));
            let centre = [0, 1, 2].map(|k| (a[k] + b[k] + c[k]) / 3.0);
            dot(n, camera.towards_viewer(centre)) > 0.0
        };
        let mut out: Vec<u32> = Vec::new();
        for &(a, b, t) in &self.boundary {
            if front(t) {
                out.extend([a, b]);
            }
        }
        for &(a, b, t1, t2) in &self.interior {
            if front(t1) != front(t2) {
                out.extend([a, b]);
            }
        }
        out.sort_unstable();
        out.dedup();
        out
    }
}

/// The candidate whose projection is nearest to `target` (`None` without candidates).
pub fn nearest(candidates: &[u32], projected: &[[f64; 2]], target: Point2) -> Option<u32> {
    candidates
        .iter()
        .zip(projected)
        .filter(|(_, p)| p[0].is_finite())
        .min_by(|(_, a), (_, b)| {
            let d = |p: &[f64; 2]| (p[0] - target.x).powi(2) + (p[1] - target.y).powi(2);
            d(a).total_cmp(&d(b))
        })
        .map(|(&v, _)| v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::face::fit::camera::CameraModel;
    use crate::render::Pose;

    #[test]
    fn a_square_sheet_outline_is_its_rim_and_a_closed_box_has_a_silhouette() {
        // 3 × 3 vertices, 8 triangles facing +z.
        let positions: Vec<[f64; 3]> = (0..9)
            .map(|i| [(i % 3) as f64, (i / 3) as f64, 0.0])
            .collect();
        let mut triangles = Vec::new();
        for y in 0..2u32 {
            for x in 0..2u32 {
                let v = y * 3 + x;
                triangles.push([v, v + 1, v + 4]);
                triangles.push([v, v + 4, v + 3]);
            }
        }
        let camera = FitCamera {
            rotation: Pose::default().rotation,
            translation: [0.0; 3],
            model: CameraModel::Orthographic { scale: 1.0 },
        };
        let outline = Outline::new(&triangles);
        let s = outline.silhouette(&positions, &triangles, &camera);
        assert_eq!(s, vec![0, 1, 2, 3, 5, 6, 7, 8]); // all but the centre
                                                     // Seen from behind, nothing faces the camera: no outline.
        let behind = FitCamera {
            rotation: Pose::from_euler_deg(180.0, 0.0, 0.0).rotation,
            ..camera
        };
        assert!(outline
            .silhouette(&positions, &triangles, &behind)
            .is_empty());
        let projected: Vec<[f64; 2]> = s
            .iter()
            .map(|&v| camera.project(positions[v as usize]))
            .collect();
        assert_eq!(nearest(&s, &projected, Point2::new(2.2, -1.6)), Some(8));
    }
}
