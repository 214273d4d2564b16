//! Point location: the triangle that contains a point, with its barycentric coordinates.
//!
//! # Algorithm
//! A visibility walk (Devillers, Pion & Teillaud 2002): from a start triangle, cross any edge
//! that has the query point strictly on its far side, until no edge does. On a Delaunay
//! triangulation the walk always terminates; on others it can cycle, so after a step bound it
//! falls back to testing every triangle. Expected O(√n) steps from an arbitrary start on
//! uniform points, O(1) from a nearby hint; exact orientation tests.
//!
//! Crossing a hull edge means the point is outside the convex hull, which is reported as
//! `None`.
//!
//! ```
//! use morphkit::geom::Point2;
//! use morphkit::triangulation::{delaunay, locate};
//! let pts = [[0.0, 0.0], [4.0, 0.0], [0.0, 4.0]].map(Point2::from);
//! let t = delaunay(&pts).unwrap();
//! let hit = locate(&pts, &t, Point2::new(1.0, 1.0), None).unwrap();
//! let [a, b, c] = t.triangle(hit.triangle).map(|v| pts[v as usize]);
//! let [g, al, be] = hit.barycentric;
//! assert!((g * a.x + al * b.x + be * c.x - 1.0).abs() < 1e-12);
//! assert!(locate(&pts, &t, Point2::new(5.0, 5.0), None).is_none());
//! ```

use super::{next_halfedge, Triangulation, EMPTY};
use crate::geom::{barycentric, orient2d_any_scale as orient2d, Point2};

/// A located point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Location {
    /// Index of the triangle containing the point (closed triangle).
    pub triangle: usize,
    /// `[γ, α, β]` with p = γ·x₁ + α·x₂ + β·x₃ for the triangle's vertices in order.
    pub barycentric: [f64; 3],
}

/// Locates `p` in `t`, starting the walk at triangle `hint` (or triangle 0). Returns `None`
/// when `p` is outside the convex hull or `t` has no triangle. Points on an edge or vertex
/// are in one of the triangles that share it.
pub fn locate(
    points: &[Point2],
    t: &Triangulation,
    p: Point2,
    hint: Option<usize>,
) -> Option<Location> {
    let far = p.x.abs() > super::MAX_COORDINATE || p.y.abs() > super::MAX_COORDINATE;
    if t.is_empty() || !p.is_finite() || far {
        return None; // beyond MAX_COORDINATE the orientation could overflow: outside anyway
    }
    let corner = |e: usize| points[t.triangles[e] as usize];
    let mut tri = hint.filter(|&h| h < t.len()).unwrap_or(0);
    let mut entered = usize::MAX;
    let found = 'walk: {
        for _ in 0..64 + 2 * t.len() {
            let crossing = (3 * tri..3 * tri + 3)
                .filter(|&e| e != entered)
                .find(|&e| orient2d(corner(e), corner(next_halfedge(e)), p) < 0.0);
            match crossing {
                None => break 'walk Some(tri),
                Some(e) if t.halfedges[e] == EMPTY => break 'walk None,
                Some(e) => {
                    entered = t.halfedges[e] as usize;
                    tri = entered / 3;
                }
            }
        }
        // Step bound exceeded (only possible on non-Delaunay input): scan.
        (0..t.len()).find(|&k| {
            (3 * k..3 * k + 3).all(|e| orient2d(corner(e), corner(next_halfedge(e)), p) >= 0.0)
        })
    }?;
    let verts = t.triangle(found).map(|v| points[v as usize]);
    Some(Location {
        triangle: found,
        barycentric: barycentric(p, verts)?,
    })
}
