//! Exact intersection tests between closed triangles, segments and points in space.
//!
//! Every decision is a sign of Shewchuk's exact predicates ([`orient3d`], and [`orient2d`]
//! on an axis projection for coplanar configurations), so the answers are exact for any
//! finite input — no tolerance: touching counts as intersecting.
//!
//! - A segment pq meets a triangle abc when p and q are not strictly on the same side of
//!   its plane and the line pq passes through the closed triangle: the three orientations
//!   orient3d(p, q, a, b), (p, q, b, c), (p, q, c, a) do not take both signs. When p, q, a,
//!   b, c are coplanar the test is done in 2D, on the projection along the axis that keeps
//!   the triangle's area largest (a projection along an axis not parallel to the plane maps
//!   the plane one-to-one, so incidences are kept exactly).
//! - Two closed triangles intersect exactly when an edge of one meets the other (their
//!   intersection, if not empty, is a segment whose ends lie on edges). O(1): at most 30
//!   predicates, usually 3–6 after the plane-side filter.
//! - [`faces_intersect`] takes the faces' vertex indices into account: faces sharing a
//!   vertex may only meet at that vertex, faces sharing an edge only along that edge (they
//!   intersect more when folded flat onto each other).
//!
//! Degenerate (zero-area) triangles are not handled: check for them first.

use crate::geom::{orient2d, orient3d, Point2};

/// The projection of `p` along axis `k` (dropping coordinate k, keeping a right-handed
/// order of the other two).
fn project(p: [f64; 3], k: usize) -> Point2 {
    match k {
        0 => Point2::new(p[1], p[2]),
        1 => Point2::new(p[2], p[0]),
        _ => Point2::new(p[0], p[1]),
    }
}

/// The axis along which the triangle's projection has the largest area (non-zero for a
/// non-degenerate triangle).
fn projection_axis([a, b, c]: [[f64; 3]; 3]) -> usize {
    (0..3)
        .max_by(|&i, &j| {
            let area = |k| orient2d(project(a, k), project(b, k), project(c, k)).abs();
            area(i).total_cmp(&area(j))
        })
        .unwrap_or(2)
}

/// `p` in the closed 2D triangle abc (either orientation, non-degenerate).
fn in_triangle_2d(p: Point2, a: Point2, b: Point2, c: Point2) -> bool {
    let s = orient2d(a, b, c).signum();
    [orient2d(a, b, p), orient2d(b, c, p), orient2d(c, a, p)]
        .iter()
        .all(|&d| d * s >= 0.0)
}

/// `r` on the closed segment pq, given that the three are collinear.
fn on_collinear_segment(p: Point2, q: Point2, r: Point2) -> bool {
    r.x >= p.x.min(q.x) && r.x <= p.x.max(q.x) && r.y >= p.y.min(q.y) && r.y <= p.y.max(q.y)
}

/// The closed 2D segments pq and rs share a point.
fn segments_meet_2d(p: Point2, q: Point2, r: Point2, s: Point2) -> bool {
    let (d1, d2) = (orient2d(p, q, r), orient2d(p, q, s));
    let (d3, d4) = (orient2d(r, s, p), orient2d(r, s, q));
    if d1 * d2 < 0.0 && d3 * d4 < 0.0 {
        return true;
    }
    (d1 == 0.0 && on_collinear_segment(p, q, r))
        || (d2 == 0.0 && on_collinear_segment(p, q, s))
        || (d3 == 0.0 && on_collinear_segment(r, s, p))
        || (d4 == 0.0 && on_collinear_segment(r, s, q))
}

/// The closed segment pq meets the closed triangle, all five points coplanar.
fn coplanar_segment_meets_triangle(p: [f64; 3], q: [f64; 3], t: [[f64; 3]; 3]) -> bool {
    let k = projection_axis(t);
    let [a, b, c] = t.map(|v| project(v, k));
    let (p, q) = (project(p, k), project(q, k));
    in_triangle_2d(p, a, b, c)
        || in_triangle_2d(q, a, b, c)
        || segments_meet_2d(p, q, a, b)
        || segments_meet_2d(p, q, b, c)
        || segments_meet_2d(p, q, c, a)
}

/// True when the closed segment pq and the closed (non-degenerate) triangle share a point.
///
/// ```
/// use morphkit::cage::triangle_intersection::segment_meets_triangle;
/// let t = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
/// assert!(segment_meets_triangle([0.2, 0.2, -1.0], [0.2, 0.2, 1.0], t));
/// assert!(!segment_meets_triangle([0.8, 0.8, -1.0], [0.8, 0.8, 1.0], t));
/// assert!(segment_meets_triangle([0.5, 0.5, -1.0], [0.5, 0.5, 1.0], t)); // on the edge
/// ```
pub fn segment_meets_triangle(p: [f64; 3], q: [f64; 3], [a, b, c]: [[f64; 3]; 3]) -> bool {
    let (sp, sq) = (orient3d(a, b, c, p), orient3d(a, b, c, q));
    if sp * sq > 0.0 {
        return false;
    }
    if sp == 0.0 && sq == 0.0 {
        return coplanar_segment_meets_triangle(p, q, [a, b, c]);
    }
    let s = [
        orient3d(p, q, a, b),
        orient3d(p, q, b, c),
        orient3d(p, q, c, a),
    ];
    !(s.iter().any(|&x| x > 0.0) && s.iter().any(|&x| x < 0.0))
}

/// True when `p` lies on the closed (non-degenerate) triangle.
pub fn point_on_triangle(p: [f64; 3], t: [[f64; 3]; 3]) -> bool {
    if orient3d(t[0], t[1], t[2], p) != 0.0 {
        return false;
    }
    let k = projection_axis(t);
    let [a, b, c] = t.map(|v| project(v, k));
    in_triangle_2d(project(p, k), a, b, c)
}

/// All three points of `u` strictly on one side of the plane of `t`.
fn strictly_one_side(t: [[f64; 3]; 3], u: [[f64; 3]; 3]) -> bool {
    let s = u.map(|p| orient3d(t[0], t[1], t[2], p));
    s.iter().all(|&x| x > 0.0) || s.iter().all(|&x| x < 0.0)
}

/// True when the closed triangles `t` and `u` (both non-degenerate) share a point.
///
/// ```
/// use morphkit::cage::triangle_intersection::triangles_intersect;
/// let t = [[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 2.0, 0.0]];
/// let crossing = [[0.5, 0.5, -1.0], [0.5, 0.5, 1.0], [3.0, 3.0, 0.0]];
/// let above = [[0.5, 0.5, 1.0], [1.0, 0.5, 1.0], [0.5, 1.0, 2.0]];
/// assert!(triangles_intersect(t, crossing));
/// assert!(!triangles_intersect(t, above));
/// ```
pub fn triangles_intersect(t: [[f64; 3]; 3], u: [[f64; 3]; 3]) -> bool {
    if strictly_one_side(t, u) || strictly_one_side(u, t) {
        return false;
    }
    (0..3).any(|i| segment_meets_triangle(t[i], t[(i + 1) % 3], u))
        || (0..3).any(|i| segment_meets_triangle(u[i], u[(i + 1) % 3], t))
}

/// True when faces `f` and `g` of a triangle mesh intersect other than where the mesh
/// connects them: anywhere at all when they share no vertex; beyond the shared vertex when
/// they share one; beyond the shared edge (folded flat onto each other) when they share
/// two; always when they use the same three vertices.
pub fn faces_intersect(positions: &[[f64; 3]], f: [u32; 3], g: [u32; 3]) -> bool {
    let pos = |t: [u32; 3]| t.map(|i| positions[i as usize]);
    let shared: Vec<usize> = (0..3).filter(|&i| g.contains(&f[i])).collect();
    match shared.len() {
        0 => triangles_intersect(pos(f), pos(g)),
        1 => {
            // Rotate both so the shared vertex comes first: f = (v, a, b), g = (v, c, d).
            let i = shared[0];
            let j = g.iter().position(|&x| x == f[i]).unwrap_or(0);
            let (a, b) = (f[(i + 1) % 3], f[(i + 2) % 3]);
            let (c, d) = (g[(j + 1) % 3], g[(j + 2) % 3]);
            let p = |k: u32| positions[k as usize];
            segment_meets_triangle(p(a), p(b), pos(g)) || segment_meets_triangle(p(c), p(d), pos(f))
        }
        2 => {
            let (v, w) = (f[shared[0]], f[shared[1]]);
            let a = f[3 - shared[0] - shared[1]];
            let b = *g.iter().find(|&&x| x != v && x != w).unwrap_or(&v);
            let p = |k: u32| positions[k as usize];
            if orient3d(p(v), p(w), p(a), p(b)) != 0.0 {
                return false;
            }
            let k = projection_axis(pos(f));
            let q = |x: u32| project(p(x), k);
            orient2d(q(v), q(w), q(a)) * orient2d(q(v), q(w), q(b)) > 0.0
        }
        _ => true,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const T: [[f64; 3]; 3] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];

    #[test]
    fn coplanar_cases() {
        // Overlapping, contained, touching at a vertex, apart.
        let shifted = [[0.5, 0.1, 0.0], [1.5, 0.1, 0.0], [0.5, 1.1, 0.0]];
        assert!(triangles_intersect(T, shifted));
        let inner = [[0.1, 0.1, 0.0], [0.2, 0.1, 0.0], [0.1, 0.2, 0.0]];
        assert!(triangles_intersect(T, inner) && triangles_intersect(inner, T));
        let touching = [[1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [2.0, 1.0, 0.0]];
        assert!(triangles_intersect(T, touching));
        let apart = [[1.0, 0.1, 0.0], [2.0, 0.1, 0.0], [2.0, 1.0, 0.0]];
        assert!(!triangles_intersect(T, apart));
    }

    #[test]
    fn near_misses_are_exact() {
        // A triangle whose edge passes one ulp above the plane of T does not touch it.
        let up = f64::from_bits(1f64.to_bits() + 1) - 1.0;
        let above = [[0.2, 0.2, up], [0.3, 0.2, up], [0.2, 0.3, 1.0]];
        assert!(!triangles_intersect(T, above));
        let on = [[0.2, 0.2, 0.0], [0.3, 0.2, 0.0], [0.2, 0.3, 1.0]];
        assert!(triangles_intersect(T, on));
        assert!(point_on_triangle([0.5, 0.5, 0.0], T));
        assert!(!point_on_triangle([0.5, 0.5, up], T));
        assert!(!point_on_triangle([0.6, 0.5, 0.0], T));
    }

    #[test]
    fn adjacent_faces() {
        let p = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.5, 0.2, 0.0],
            [0.3, 0.3, 1.0],
            [0.3, 0.3, -1.0],
        ];
        // Sharing edge 0–1: opposite sides → fine; folded flat → intersecting; bent → fine.
        assert!(!faces_intersect(&p, [0, 1, 2], [1, 0, 3]));
        assert!(faces_intersect(&p, [0, 1, 2], [1, 0, 4]));
        assert!(!faces_intersect(&p, [0, 1, 2], [1, 0, 5]));
        // Sharing vertex 0: a face piercing through the other.
        assert!(faces_intersect(&p, [0, 1, 2], [0, 5, 6]));
        assert!(!faces_intersect(&p, [0, 1, 2], [0, 3, 6]));
        assert!(faces_intersect(&p, [0, 1, 2], [2, 1, 0]));
    }
}
