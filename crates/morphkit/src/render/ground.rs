//! A ground plane under a model, to catch its cast shadow and show which way is up: a square
//! perpendicular to the up axis, centred under the model's bounding box, just below its
//! lowest point, [`GROUND_HALF_WIDTH`] bounding-box radii to each side, in an off-white
//! [`GROUND_COLOR`]. It is a grid of [`GROUND_CELLS`]² squares (two triangles each, facing
//! up), so that where its far corners pass behind a perspective camera — whose renderer drops
//! triangles with a vertex behind the near plane rather than clipping them — only the cells
//! there are lost, not the whole plane.

use super::render_mesh::Up;

/// The ground's colour, linear RGB.
pub const GROUND_COLOR: [f32; 3] = [0.93, 0.92, 0.88];
/// Half the ground square's side, in radii of the model's bounding box (half its diagonal).
pub const GROUND_HALF_WIDTH: f64 = 4.0;
/// Cells per side of the ground's grid.
pub const GROUND_CELLS: usize = 12;
/// How far the ground lies below the model's lowest point, in bounding-box radii.
pub const GROUND_DROP: f64 = 0.005;

/// The ground under the box `[min, max]` with `up` the vertical axis: the grid's vertices
/// and its triangles (indices from `first` on), counter-clockwise seen from above.
pub fn ground_under(
    min: [f64; 3],
    max: [f64; 3],
    up: Up,
    first: u32,
) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let radius = 0.5
        * (0..3)
            .map(|c| (max[c] - min[c]).powi(2))
            .sum::<f64>()
            .sqrt();
    let radius = if radius > 0.0 && radius.is_finite() {
        radius
    } else {
        1.0
    };
    let r = GROUND_HALF_WIDTH * radius;
    let centre = [0, 1, 2].map(|c| 0.5 * (min[c] + max[c]));
    // (a, b, up) is a right-handed frame: a × b = up, so a → b is counter-clockwise from above.
    let (a, b, u) = match up {
        Up::Y => (2, 0, 1),
        Up::Z => (0, 1, 2),
    };
    let level = min[u] - GROUND_DROP * radius;
    let n = GROUND_CELLS;
    let mut vertices = Vec::with_capacity((n + 1) * (n + 1));
    for j in 0..=n {
        for i in 0..=n {
            let mut p = [0.0; 3];
            p[a] = centre[a] - r + 2.0 * r * i as f64 / n as f64;
            p[b] = centre[b] - r + 2.0 * r * j as f64 / n as f64;
            p[u] = level;
            vertices.push(p);
        }
    }
    let at = |i: usize, j: usize| first + (j * (n + 1) + i) as u32;
    let mut triangles = Vec::with_capacity(2 * n * n);
    for j in 0..n {
        for i in 0..n {
            triangles.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
            triangles.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
        }
    }
    (vertices, triangles)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ground_faces_up_below_the_model() {
        for (up, axis) in [(Up::Y, 1), (Up::Z, 2)] {
            let (min, max) = ([-1.0, -2.0, -3.0], [1.0, 2.0, 3.0]);
            let (g, triangles) = ground_under(min, max, up, 7);
            assert_eq!(g.len(), (GROUND_CELLS + 1).pow(2));
            assert!(g.iter().all(|p| p[axis] < min[axis]), "{up:?}");
            for t in triangles {
                let [p, q, r] = t.map(|i| g[i as usize - 7]);
                let e1 = [0, 1, 2].map(|c| q[c] - p[c]);
                let e2 = [0, 1, 2].map(|c| r[c] - p[c]);
                let n = crate::geom::vec3::cross(e1, e2);
                assert!(n[axis] > 0.0, "{up:?}: the normal {n:?} points up");
            }
        }
    }
}
