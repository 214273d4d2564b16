//! The validity oracle of a triangulation: every test, property test and fuzzer calls
//! [`validate`], and [`is_delaunay`] for the Delaunay property.
//!
//! [`validate`] checks, with exact predicates where a sign is involved:
//! - indices in range, every triangle strictly positively oriented;
//! - half-edges symmetric (the twin of a twin is the edge itself) and reversed;
//! - Euler's formula for a triangulated disc, V − E + F = 1;
//! - the hull: a closed cycle of exactly the boundary half-edges, convex (no reflex turn);
//! - every input point is a vertex, except the listed duplicates, which coincide with their
//!   first occurrence;
//! - the triangles' total area equals the hull polygon's area (to a relative 1e-9).
//!
//! Cost O(n) plus hashing, so it is cheap enough to run on every result in tests.

use super::{next_halfedge, Triangulation, EMPTY};
use crate::geom::{incircle, orient2d, Point2};
use std::collections::HashMap;

/// Which invariant of [`validate`] a triangulation breaks, in words.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct InvalidTriangulation(pub String);

impl From<String> for InvalidTriangulation {
    fn from(m: String) -> Self {
        InvalidTriangulation(m)
    }
}

impl From<&str> for InvalidTriangulation {
    fn from(m: &str) -> Self {
        InvalidTriangulation(m.to_string())
    }
}

/// Checks the structural invariants listed in the module docs; the error says which failed.
pub fn validate(points: &[Point2], t: &Triangulation) -> Result<(), InvalidTriangulation> {
    let points = &super::scaled_for_predicates(points)[..];
    let n = points.len();
    if !t.triangles.len().is_multiple_of(3) || t.halfedges.len() != t.triangles.len() {
        return Err("triangles and halfedges must have the same length, a multiple of 3".into());
    }
    if let Some(&v) = t
        .triangles
        .iter()
        .chain(&t.hull)
        .find(|&&v| v as usize >= n)
    {
        return Err(format!("vertex index {v} out of range (n = {n})").into());
    }
    for (i, [a, b, c]) in t.iter().enumerate() {
        let (pa, pb, pc) = (points[a as usize], points[b as usize], points[c as usize]);
        if orient2d(pa, pb, pc) <= 0.0 {
            return Err(format!("triangle {i} ({a}, {b}, {c}) is not positively oriented").into());
        }
    }
    let mut boundary: HashMap<u32, u32> = HashMap::new();
    for e in 0..t.triangles.len() {
        let twin = t.halfedges[e];
        let (a, b) = (t.triangles[e], t.triangles[next_halfedge(e)]);
        if twin == EMPTY {
            if boundary.insert(a, b).is_some() {
                return Err(format!("vertex {a} starts two boundary edges").into());
            }
            continue;
        }
        let twin = twin as usize;
        if twin >= t.halfedges.len() || t.halfedges[twin] as usize != e {
            return Err(format!("half-edge {e}: twin {twin} does not point back").into());
        }
        if (t.triangles[twin], t.triangles[next_halfedge(twin)]) != (b, a) {
            return Err(
                format!("half-edge {e} ({a} → {b}) and its twin {twin} are not reversed").into(),
            );
        }
    }
    // Hull: the boundary cycle, in order, and convex.
    let h = &t.hull;
    if h.len() < 3 || h.len() != boundary.len() {
        return Err(format!(
            "hull has {} vertices but there are {} boundary edges",
            h.len(),
            boundary.len()
        )
        .into());
    }
    for i in 0..h.len() {
        let (a, b, c) = (h[i], h[(i + 1) % h.len()], h[(i + 2) % h.len()]);
        if boundary.get(&a) != Some(&b) {
            return Err(
                format!("hull edge {a} → {b} is not a boundary edge of the triangles").into(),
            );
        }
        if orient2d(points[a as usize], points[b as usize], points[c as usize]) < 0.0 {
            return Err(format!("hull turns the wrong way at vertex {b}").into());
        }
    }
    // Vertices: every point is used, or a listed duplicate of a used point.
    let mut used = vec![false; n];
    t.triangles.iter().for_each(|&v| used[v as usize] = true);
    for d in &t.duplicates {
        let (i, f) = (d.index as usize, d.first as usize);
        if i >= n || f >= n || used[i] || !used[f] || points[i] != points[f] || f >= i {
            return Err(format!(
                "duplicate {} → {} is not a later copy of a vertex",
                d.index, d.first
            )
            .into());
        }
        used[i] = true;
    }
    if let Some(i) = used.iter().position(|&u| !u) {
        return Err(format!("point {i} is neither a vertex nor a duplicate").into());
    }
    // Euler for a triangulated disc.
    let vertices = used.len() - t.duplicates.len();
    let edges = (t.triangles.len() + boundary.len()) / 2;
    if vertices as i64 - edges as i64 + t.len() as i64 != 1 {
        return Err(format!("Euler: V − E + F = {vertices} − {edges} + {} ≠ 1", t.len()).into());
    }
    // Area of the triangles = area of the hull.
    let area = |a: Point2, b: Point2, c: Point2| {
        0.5 * ((b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x))
    };
    let o = points[h[0] as usize];
    let hull_area: f64 = (1..h.len() - 1)
        .map(|i| area(o, points[h[i] as usize], points[h[i + 1] as usize]))
        .sum();
    let tri_area: f64 = t
        .iter()
        .map(|[a, b, c]| area(points[a as usize], points[b as usize], points[c as usize]))
        .sum();
    if (hull_area - tri_area).abs() > 1e-9 * hull_area.abs().max(f64::MIN_POSITIVE) {
        return Err(format!("triangles cover area {tri_area}, the hull {hull_area}").into());
    }
    Ok(())
}

/// True when every interior edge is locally Delaunay (the opposite vertex is not strictly
/// inside the circumcircle), which for a triangulation implies the empty-circle property for
/// all points. Exact.
pub fn is_delaunay(points: &[Point2], t: &Triangulation) -> bool {
    non_delaunay_edges(points, t).is_empty()
}

/// The half-edges whose edge fails the local Delaunay test (one per edge).
pub fn non_delaunay_edges(points: &[Point2], t: &Triangulation) -> Vec<usize> {
    let points = &super::scaled_for_predicates(points)[..];
    (0..t.triangles.len())
        .filter(|&e| {
            let twin = t.halfedges[e];
            twin != EMPTY && (twin as usize) > e && !is_locally_delaunay(points, t, e)
        })
        .collect()
}

/// The local Delaunay test of the edge of half-edge `e` (which must have a twin).
pub(crate) fn is_locally_delaunay(points: &[Point2], t: &Triangulation, e: usize) -> bool {
    let twin = t.halfedges[e] as usize;
    let p = |v: u32| points[v as usize];
    let [a, b, c] = t.triangle(e / 3);
    let d = t.triangles[super::prev_halfedge(twin)];
    incircle(p(a), p(b), p(c), p(d)) <= 0.0
}
