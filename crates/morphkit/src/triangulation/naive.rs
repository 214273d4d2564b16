//! The naive O(n³) triangulation from the lecture.
//!
//! # Algorithm
//! Go through the pairs of sites in a fixed order and keep the segment of a pair if it crosses
//! no segment kept before; repeat until no segment can be added. One pass is enough: a
//! segment rejected once crosses a kept segment, and kept segments stay. The kept segments
//! form a maximal planar straight-line graph, which is a triangulation of the convex hull;
//! its bounded faces are the triangles.
//!
//! Collinear sites: a segment that passes through a third site is never kept (it would
//! overlap the two shorter segments and leave a zero-area face), so collinear triples on the
//! hull come out as two hull edges, not one.
//!
//! # Complexity
//! O(n²) pairs × O(n) kept edges and sites per test = O(n³) time, O(n²) memory for
//! [`EdgeOrder::Shortest`]. Practical up to a few thousand points; use
//! [`delaunay`](super::delaunay) for more.
//!
//! Predicates are exact, so the result is a valid triangulation for any input; duplicates are
//! merged into their first occurrence first.

use super::{
    check_points, distinct_sites, scaled_for_predicates, Triangulation, TriangulationError,
};
use crate::geom::segment::{on_open_segment, segments_cross};
use crate::geom::{orient2d, Point2};

/// Most points [`naive`] takes: it holds all n(n − 1)/2 pairs (8 bytes each) and runs in
/// O(n³) time.
pub const MAX_NAIVE_POINTS: usize = 20_000;

/// The order in which the naive algorithm considers pairs of sites.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum EdgeOrder {
    /// Pairs (i, j), i < j, in lexicographic order of the input indices (the default).
    #[default]
    Input,
    /// Shortest segments first (ties by index): a greedy triangulation, usually close to
    /// Delaunay in quality.
    Shortest,
}

/// The naive triangulation of `points` with pairs taken in `order`.
pub fn naive(points: &[Point2], order: EdgeOrder) -> Result<Triangulation, TriangulationError> {
    check_points(points)?;
    if points.len() > MAX_NAIVE_POINTS {
        return Err(TriangulationError::TooManyForNaive {
            n: points.len(),
            max: MAX_NAIVE_POINTS,
        });
    }
    let points = &scaled_for_predicates(points)[..];
    let (sites, duplicates) = distinct_sites(points);
    if sites.len() < 3 {
        return Err(TriangulationError::TooFewPoints {
            distinct: sites.len(),
        });
    }
    let p = |v: u32| points[v as usize];
    if sites
        .iter()
        .all(|&k| orient2d(p(sites[0]), p(sites[1]), p(k)) == 0.0)
    {
        return Err(TriangulationError::Collinear {
            distinct: sites.len(),
        });
    }
    let mut pairs: Vec<(u32, u32)> = Vec::with_capacity(sites.len() * (sites.len() - 1) / 2);
    for (i, &a) in sites.iter().enumerate() {
        pairs.extend(sites[i + 1..].iter().map(|&b| (a, b)));
    }
    if order == EdgeOrder::Shortest {
        pairs.sort_by(|&(a, b), &(c, d)| {
            p(a).distance_squared(p(b))
                .total_cmp(&p(c).distance_squared(p(d)))
                .then((a, b).cmp(&(c, d)))
        });
    }
    let mut kept: Vec<(u32, u32)> = Vec::with_capacity(3 * sites.len());
    let mut neighbours: Vec<Vec<u32>> = vec![Vec::new(); points.len()];
    for (a, b) in pairs {
        let through_site = sites
            .iter()
            .any(|&k| k != a && k != b && on_open_segment(p(a), p(b), p(k)));
        if through_site
            || kept
                .iter()
                .any(|&(c, d)| segments_cross(p(a), p(b), p(c), p(d)))
        {
            continue;
        }
        kept.push((a, b));
        neighbours[a as usize].push(b);
        neighbours[b as usize].push(a);
    }
    let triangles = faces(points, &kept, &neighbours);
    let mut t = Triangulation::from_triangles(triangles, points.len())?;
    t.duplicates = duplicates;
    Ok(t)
}

/// The triangular faces of a maximal planar straight-line graph: for each directed edge
/// a → b, the face on its left is (a, b, k) where k is the neighbour of a reached first when
/// turning from b towards the left (exact angular comparison). Each face is emitted once,
/// from its edge with the smallest first vertex.
fn faces(points: &[Point2], kept: &[(u32, u32)], neighbours: &[Vec<u32>]) -> Vec<u32> {
    let p = |v: u32| points[v as usize];
    let mut triangles = Vec::with_capacity(2 * kept.len());
    for &(u, v) in kept {
        for (a, b) in [(u, v), (v, u)] {
            let mut best: Option<u32> = None;
            for &k in &neighbours[a as usize] {
                if k == b || orient2d(p(a), p(b), p(k)) <= 0.0 {
                    continue;
                }
                // k is nearer in angle to a → b than the current best when best is to the left
                // of a → k.
                if best.is_none_or(|c| orient2d(p(a), p(k), p(c)) > 0.0) {
                    best = Some(k);
                }
            }
            if let Some(k) = best {
                if a < b && a < k && neighbours[b as usize].contains(&k) {
                    triangles.extend_from_slice(&[a, b, k]);
                }
            }
        }
    }
    triangles
}

#[cfg(test)]
mod tests {
    use super::super::validate::validate;
    use super::*;
    use crate::triangulation::Duplicate;

    fn pts(v: &[(f64, f64)]) -> Vec<Point2> {
        v.iter().map(|&(x, y)| Point2::new(x, y)).collect()
    }

    #[test]
    fn square_gives_two_triangles_split_by_the_first_diagonal() {
        let p = pts(&[(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]);
        let t = naive(&p, EdgeOrder::Input).unwrap();
        validate(&p, &t).unwrap();
        assert_eq!(t.len(), 2);
        // Pair (0, 2) comes before (1, 3) in input order, so the diagonal is 0–2.
        assert!(t.edges().any(|(a, b)| (a.min(b), a.max(b)) == (0, 2)));
    }

    #[test]
    fn collinear_hull_points_become_hull_vertices() {
        let p = pts(&[(0.0, 0.0), (2.0, 0.0), (1.0, 0.0), (1.0, 2.0), (3.0, 0.0)]);
        for order in [EdgeOrder::Input, EdgeOrder::Shortest] {
            let t = naive(&p, order).unwrap();
            validate(&p, &t).unwrap();
            assert_eq!(t.hull.len(), 5);
            assert_eq!(t.len(), 3);
        }
    }

    #[test]
    fn duplicates_and_degenerate_sets() {
        let p = pts(&[
            (0.0, 0.0),
            (1.0, 0.0),
            (0.0, 0.0),
            (0.0, 1.0),
            (1.0, 0.0),
            (0.0, 0.0),
        ]);
        let t = naive(&p, EdgeOrder::Input).unwrap();
        validate(&p, &t).unwrap();
        assert_eq!(
            t.duplicates,
            vec![
                Duplicate { index: 2, first: 0 },
                Duplicate { index: 4, first: 1 },
                Duplicate { index: 5, first: 0 }
            ]
        );
        let line = pts(&[(0.0, 0.0), (1.0, 1.0), (2.0, 2.0)]);
        assert_eq!(
            naive(&line, EdgeOrder::Input),
            Err(TriangulationError::Collinear { distinct: 3 })
        );
    }
}
