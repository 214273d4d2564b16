//! The convex hull of points in the plane (Andrew's monotone chain, 1979): sort by (x, y),
//! then build the lower and upper chains, popping a point whenever the last three do not turn
//! the chain's way. The turn is decided by the exact [`orient2d`], so the hull is exact for
//! any finite input; collinear points on the hull's edges are left out. O(n log n).
//!
//! ```
//! use morphkit::geom::{convex_hull::convex_hull, Point2};
//! let pts = [(0.0, 0.0), (2.0, 0.0), (1.0, 1.0), (2.0, 2.0), (0.0, 2.0), (1.0, 0.0)]
//!     .map(|(x, y)| Point2::new(x, y));
//! let hull = convex_hull(&pts);
//! assert_eq!(hull.len(), 4); // the centre and the edge midpoint are not corners
//! ```

use super::{orient2d, Point2};

/// The corners of the convex hull of the finite points of `points`, without repeats, in
/// positive orientation (`orient2d > 0` for consecutive corners: clockwise on screen in
/// y-down image coordinates), starting at the smallest (x, y). Fewer than three corners when
/// the points are all equal (one) or collinear (the two ends).
pub fn convex_hull(points: &[Point2]) -> Vec<Point2> {
    let mut p: Vec<Point2> = points.iter().copied().filter(|p| p.is_finite()).collect();
    p.sort_by(|a, b| (a.x, a.y).partial_cmp(&(b.x, b.y)).expect("finite"));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let mut hull: Vec<Point2> = Vec::with_capacity(2 * p.len());
    // Lower chain left to right, then upper chain right to left; each keeps left turns.
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &Point2>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for &q in iter {
            while hull.len() >= start + 2
                && orient2d(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 0.0
            {
                hull.pop();
            }
            hull.push(q);
        }
        hull.pop(); // the last point starts the other chain
    }
    if hull.len() < 3 {
        // All collinear: the two ends.
        hull.truncate(2);
    }
    hull
}

/// Whether `p` is inside or on the boundary of the convex polygon `hull` (as returned by
/// [`convex_hull`]), exactly. A hull of fewer than three corners contains nothing.
pub fn hull_contains(hull: &[Point2], p: Point2) -> bool {
    hull.len() >= 3
        && (0..hull.len()).all(|i| orient2d(hull[i], hull[(i + 1) % hull.len()], p) >= 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pts(v: &[(f64, f64)]) -> Vec<Point2> {
        v.iter().map(|&(x, y)| Point2::new(x, y)).collect()
    }

    #[test]
    fn hull_of_a_square_with_inner_and_edge_points() {
        let p = pts(&[
            (1.0, 1.0),
            (0.0, 0.0),
            (4.0, 0.0),
            (2.0, 0.0),
            (4.0, 4.0),
            (0.0, 4.0),
            (2.0, 3.0),
            (0.0, 0.0),
        ]);
        let h = convex_hull(&p);
        assert_eq!(h, pts(&[(0.0, 0.0), (4.0, 0.0), (4.0, 4.0), (0.0, 4.0)]));
        for w in 0..h.len() {
            assert!(orient2d(h[w], h[(w + 1) % 4], h[(w + 2) % 4]) > 0.0);
        }
        assert!(hull_contains(&h, Point2::new(2.0, 0.0)));
        assert!(hull_contains(&h, Point2::new(1.0, 3.5)));
        assert!(!hull_contains(&h, Point2::new(4.0 + 1e-12, 2.0)));
    }

    #[test]
    fn degenerate_inputs() {
        assert!(convex_hull(&[]).is_empty());
        assert_eq!(convex_hull(&pts(&[(1.0, 1.0), (1.0, 1.0)])).len(), 1);
        let line = convex_hull(&pts(&[(0.0, 0.0), (1.0, 1.0), (3.0, 3.0), (2.0, 2.0)]));
        assert_eq!(line, pts(&[(0.0, 0.0), (3.0, 3.0)]));
        assert!(!hull_contains(&line, Point2::new(1.0, 1.0)));
    }
}
