//! Lawson's edge flipping: turns any triangulation of a point set into a Delaunay one.
//!
//! # Algorithm
//! An interior edge is *illegal* when the vertex across it lies strictly inside the
//! circumcircle of its triangle; the quadrilateral of its two triangles is then strictly
//! convex, and flipping the diagonal makes both new edges' triangles better (the sorted angle
//! vector increases lexicographically). Keep a stack of edges to check, flip each illegal one
//! and push the four edges of its quadrilateral (Lawson 1977). When the stack is empty every
//! edge is locally Delaunay, hence the triangulation is Delaunay.
//!
//! # Complexity and guarantees
//! At most O(n²) flips (each flip strictly lifts the triangulation on the paraboloid), each
//! O(1); exact in-circle predicate, so it terminates on co-circular sets too (only strictly
//! illegal edges are flipped). The hull and the vertex set are unchanged.
//!
//! ```
//! use morphkit::geom::Point2;
//! use morphkit::triangulation::{flip_to_delaunay, naive, validate::is_delaunay, EdgeOrder};
//! let pts = [[0.0, 0.0], [10.0, 0.0], [10.0, 1.0], [0.0, 1.0], [5.0, -0.2]].map(Point2::from);
//! let mut t = naive(&pts, EdgeOrder::Input).unwrap();
//! let stats = flip_to_delaunay(&pts, &mut t, None);
//! assert!(is_delaunay(&pts, &t));
//! assert!(stats.complete);
//! ```

use super::flip_edge::flip_edge;
use super::validate::is_locally_delaunay;
use super::{next_halfedge, prev_halfedge, Triangulation, EMPTY};
use crate::geom::Point2;

/// What a run of [`flip_to_delaunay`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FlipStats {
    /// Number of edge flips performed.
    pub flips: usize,
    /// True when the result is Delaunay (false only when `max_flips` stopped it early).
    pub complete: bool,
}

/// Flips illegal edges of `t` until it is Delaunay, or until `max_flips` flips have been made
/// (`None`: no limit). The triangulation stays valid after every flip, so a limited run gives
/// a partially improved triangulation.
pub fn flip_to_delaunay(
    points: &[Point2],
    t: &mut Triangulation,
    max_flips: Option<usize>,
) -> FlipStats {
    let points = &super::scaled_for_predicates(points)[..];
    let mut stack: Vec<usize> = (0..t.triangles.len())
        .filter(|&e| t.halfedges[e] != EMPTY && (t.halfedges[e] as usize) > e)
        .collect();
    let mut flips = 0;
    while let Some(e) = stack.pop() {
        if t.halfedges[e] == EMPTY || is_locally_delaunay(points, t, e) {
            continue;
        }
        if max_flips.is_some_and(|m| flips >= m) {
            return FlipStats {
                flips,
                complete: false,
            };
        }
        let (a, b) = flip_edge(&mut t.triangles, &mut t.halfedges, e);
        flips += 1;
        // The four outer edges of the quadrilateral may have become illegal.
        stack.extend([a, next_halfedge(a), b, prev_halfedge(b)]);
    }
    FlipStats {
        flips,
        complete: true,
    }
}

#[cfg(test)]
mod tests {
    use super::super::{delaunay, naive, quality, validate, EdgeOrder};
    use super::*;
    use crate::random;

    #[test]
    fn flipping_naive_gives_delaunay_angle_vector() {
        let pts = random::uniform(200, 7, 100.0);
        let mut t = naive(&pts, EdgeOrder::Input).unwrap();
        let stats = flip_to_delaunay(&pts, &mut t, None);
        assert!(stats.flips > 0 && stats.complete);
        validate::validate(&pts, &t).unwrap();
        assert!(validate::is_delaunay(&pts, &t));
        // In general position the Delaunay triangulation is unique: same angle vector.
        let d = delaunay(&pts).unwrap();
        let (av, bv) = (
            quality::angle_vector(&pts, &t),
            quality::angle_vector(&pts, &d),
        );
        assert_eq!(
            quality::compare_angle_vectors(&av, &bv),
            std::cmp::Ordering::Equal
        );
    }

    #[test]
    fn limited_flips_stop_early_and_stay_valid() {
        let pts = random::uniform(100, 3, 100.0);
        let mut t = naive(&pts, EdgeOrder::Input).unwrap();
        let stats = flip_to_delaunay(&pts, &mut t, Some(3));
        assert_eq!(
            stats,
            FlipStats {
                flips: 3,
                complete: false
            }
        );
        validate::validate(&pts, &t).unwrap();
    }
}
