//! The 2D cage as a polygon: the simple-polygon check, orientation, where a point lies
//! (winding number) and a triangulation of the inside (ear clipping).
//!
//! # Algorithms
//! - [`validate_polygon`]: at least three finite vertices, no vertex repeated (consecutive or
//!   not), and no two edges that meet other than adjacent edges at their shared vertex — an
//!   all-pairs test with the exact predicates of [`crate::geom`] (a proper crossing, or a
//!   vertex lying on another edge, which covers touching and overlapping edges). O(n²) for n
//!   vertices, meant for cages of tens to a few thousand vertices. Edge i joins vertex i to
//!   vertex i + 1 (mod n); errors name both edges and their vertices.
//! - [`signed_area`]: the shoelace formula; positive for a positively oriented polygon in the
//!   sense of [`crate::geom`] (`orient2d > 0`, counter-clockwise in a y-up frame).
//! - [`locate_in_polygon`]: the winding number (Sunday's crossing rule with exact
//!   orientation tests), O(n), with points on an edge or vertex reported as such.
//! - [`ear_clipping`]: n − 2 triangles covering a simple polygon exactly, O(n³) worst case
//!   (cages are small). Vertices on a straight stretch of the boundary (angle π) are kept,
//!   never clipped as ears, so every boundary edge is an edge of the triangulation.
//!
//! ```
//! use morphkit::cage::polygon::{locate_in_polygon, validate_polygon, PointInPolygon};
//! use morphkit::geom::Point2;
//! let square = [(0.0, 0.0), (4.0, 0.0), (4.0, 4.0), (0.0, 4.0)].map(|(x, y)| Point2::new(x, y));
//! validate_polygon(&square).unwrap();
//! assert_eq!(locate_in_polygon(&square, Point2::new(1.0, 2.0)), PointInPolygon::Inside);
//! assert_eq!(locate_in_polygon(&square, Point2::new(4.0, 2.0)), PointInPolygon::OnBoundary);
//! let bow_tie = [(0.0, 0.0), (4.0, 4.0), (4.0, 0.0), (0.0, 4.0)].map(|(x, y)| Point2::new(x, y));
//! let e = validate_polygon(&bow_tie).unwrap_err();
//! assert!(e.to_string().contains("edges 0 (vertices 0–1) and 2 (vertices 2–3)"));
//! ```

use super::CageError;
use crate::geom::segment::{on_open_segment, segments_cross};
use crate::geom::{orient2d, Point2};
use crate::triangulation::distinct_sites;

/// Checks that `vertices` form a simple polygon (module docs). The first problem found is
/// returned: too few vertices, a non-finite vertex, a repeated vertex, then intersecting
/// edges (the pair with the smallest first edge, then the smallest second edge).
pub fn validate_polygon(vertices: &[Point2]) -> Result<(), CageError> {
    let n = vertices.len();
    if n < 3 {
        return Err(CageError::TooFewVertices {
            count: n,
            needed: 3,
        });
    }
    if let Some(index) = vertices.iter().position(|p| !p.is_finite()) {
        return Err(CageError::NonFinite { index });
    }
    if let Some(d) = distinct_sites(vertices).1.first() {
        let p = vertices[d.index as usize];
        return Err(CageError::RepeatedVertex {
            index: d.index as usize,
            first: d.first as usize,
            x: p.x,
            y: p.y,
        });
    }
    let edge = |i: usize| (vertices[i], vertices[(i + 1) % n]);
    for i in 0..n {
        let (a, b) = edge(i);
        for j in i + 1..n {
            let (c, d) = edge(j);
            // Vertices are distinct, so two edges meet exactly when they cross properly or an
            // endpoint of one lies on the other (touching, or overlapping when collinear).
            // Adjacent edges share a vertex and meet only if they fold back along each other.
            let meet = segments_cross(a, b, c, d)
                || on_open_segment(a, b, c)
                || on_open_segment(a, b, d)
                || on_open_segment(c, d, a)
                || on_open_segment(c, d, b);
            if meet {
                return Err(CageError::EdgesIntersect {
                    first: i,
                    first_end: (i + 1) % n,
                    second: j,
                    second_end: (j + 1) % n,
                });
            }
        }
    }
    Ok(())
}

/// Twice the signed area of the polygon (shoelace formula): positive when it is positively
/// oriented (see [`crate::geom`]).
pub fn signed_area(vertices: &[Point2]) -> f64 {
    let n = vertices.len();
    (0..n)
        .map(|i| {
            let (p, q) = (vertices[i], vertices[(i + 1) % n]);
            p.x * q.y - p.y * q.x
        })
        .sum()
}

/// Where a point lies relative to a polygon.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PointInPolygon {
    Inside,
    Outside,
    /// On an edge or at a vertex (exactly).
    OnBoundary,
}

/// Where `p` lies relative to the simple polygon `vertices` (either orientation): its
/// winding number, decided with exact orientation tests.
pub fn locate_in_polygon(vertices: &[Point2], p: Point2) -> PointInPolygon {
    let n = vertices.len();
    let mut winding = 0i32;
    for i in 0..n {
        let (a, b) = (vertices[i], vertices[(i + 1) % n]);
        if p == a || on_open_segment(a, b, p) {
            return PointInPolygon::OnBoundary;
        }
        if a.y <= p.y {
            if b.y > p.y && orient2d(a, b, p) > 0.0 {
                winding += 1;
            }
        } else if b.y <= p.y && orient2d(a, b, p) < 0.0 {
            winding -= 1;
        }
    }
    if winding == 0 {
        PointInPolygon::Outside
    } else {
        PointInPolygon::Inside
    }
}

/// Triangles (indices into `vertices`, each positively oriented) covering the simple
/// polygon `vertices` exactly, by ear clipping (module docs). A polygon that is not simple
/// gives a partial cover; validate it first.
pub fn ear_clipping(vertices: &[Point2]) -> Vec<[u32; 3]> {
    let mut ring: Vec<u32> = (0..vertices.len() as u32).collect();
    if signed_area(vertices) < 0.0 {
        ring.reverse();
    }
    let p = |i: u32| vertices[i as usize];
    let mut triangles = Vec::with_capacity(vertices.len().saturating_sub(2));
    while ring.len() > 3 {
        let m = ring.len();
        let ear = (0..m).find(|&k| {
            let (a, b, c) = (ring[(k + m - 1) % m], ring[k], ring[(k + 1) % m]);
            orient2d(p(a), p(b), p(c)) > 0.0
                && ring.iter().all(|&o| {
                    o == a
                        || o == b
                        || o == c
                        || orient2d(p(a), p(b), p(o)) < 0.0
                        || orient2d(p(b), p(c), p(o)) < 0.0
                        || orient2d(p(c), p(a), p(o)) < 0.0
                })
        });
        let Some(k) = ear else { break };
        triangles.push([ring[(k + m - 1) % m], ring[k], ring[(k + 1) % m]]);
        ring.remove(k);
    }
    if ring.len() == 3 && orient2d(p(ring[0]), p(ring[1]), p(ring[2])) > 0.0 {
        triangles.push([ring[0], ring[1], ring[2]]);
    }
    triangles
}

#[cfg(test)]
mod tests {
    use super::*;

    fn poly(v: &[(f64, f64)]) -> Vec<Point2> {
        v.iter().map(|&(x, y)| Point2::new(x, y)).collect()
    }

    /// An L-shaped (non-convex) hexagon with an extra vertex on a straight stretch.
    fn ell() -> Vec<Point2> {
        poly(&[
            (0.0, 0.0),
            (2.0, 0.0),
            (4.0, 0.0),
            (4.0, 2.0),
            (2.0, 2.0),
            (2.0, 4.0),
            (0.0, 4.0),
        ])
    }

    #[test]
    fn bad_polygons_are_rejected_with_the_offending_edges() {
        let msg = |v: &[(f64, f64)]| validate_polygon(&poly(v)).unwrap_err().to_string();
        assert_eq!(
            msg(&[(0.0, 0.0), (1.0, 0.0)]),
            "the cage has 2 vertices; it needs at least 3"
        );
        assert!(msg(&[(0.0, 0.0), (1.0, f64::NAN), (0.0, 1.0)]).contains("vertex 1"));
        assert!(msg(&[(0.0, 0.0), (1.0, 0.0), (1.0, 0.0), (0.0, 1.0)])
            .contains("vertex 2 (1, 0) repeats vertex 1"));
        // A bow tie: edges 0 and 2 cross.
        assert!(msg(&[(0.0, 0.0), (4.0, 4.0), (4.0, 0.0), (0.0, 4.0)])
            .contains("edges 0 (vertices 0–1) and 2 (vertices 2–3) intersect"));
        // A vertex touching a non-adjacent edge.
        assert!(
            msg(&[(0.0, 0.0), (4.0, 0.0), (4.0, 4.0), (2.0, 0.0), (0.0, 4.0)])
                .contains("edges 0 (vertices 0–1) and 2 (vertices 2–3)")
        );
        // Collinear vertices: the polygon folds back along itself.
        assert!(msg(&[(0.0, 0.0), (2.0, 0.0), (1.0, 0.0)]).contains("intersect"));
        validate_polygon(&ell()).unwrap();
    }

    #[test]
    fn orientation_and_location() {
        let l = ell();
        assert_eq!(signed_area(&l), 2.0 * 12.0);
        let rev: Vec<Point2> = l.iter().rev().copied().collect();
        assert_eq!(signed_area(&rev), -2.0 * 12.0);
        for v in [&l, &rev] {
            let at = |x, y| locate_in_polygon(v, Point2::new(x, y));
            assert_eq!(at(1.0, 1.0), PointInPolygon::Inside);
            assert_eq!(at(3.0, 3.0), PointInPolygon::Outside, "the notch");
            assert_eq!(at(3.0, 2.0), PointInPolygon::OnBoundary);
            assert_eq!(at(2.0, 0.0), PointInPolygon::OnBoundary);
            assert_eq!(at(-1.0, 0.0), PointInPolygon::Outside);
            assert_eq!(at(1.0, 0.0), PointInPolygon::OnBoundary);
        }
    }

    #[test]
    fn ear_clipping_covers_the_polygon_with_its_boundary_edges() {
        let l = ell();
        let t = ear_clipping(&l);
        assert_eq!(t.len(), l.len() - 2);
        let area: f64 = t
            .iter()
            .map(|&[a, b, c]| orient2d(l[a as usize], l[b as usize], l[c as usize]))
            .sum();
        assert_eq!(area, signed_area(&l));
        // Every boundary edge is an edge of exactly one triangle.
        for i in 0..l.len() as u32 {
            let j = (i + 1) % l.len() as u32;
            let count = t
                .iter()
                .filter(|tri| (0..3).any(|k| tri[k] == i && tri[(k + 1) % 3] == j))
                .count();
            assert_eq!(count, 1, "edge {i}–{j}");
        }
    }
}
