//! The edge flip on flat half-edge arrays, shared by Delaunay insertion and Lawson flipping.
//!
//! Half-edge `a` runs x → y in triangle A = (x, y, p); its twin `b` runs y → x in triangle
//! B = (y, x, q). Flipping replaces the diagonal x–y of the quadrilateral x, q, y, p by p–q:
//! A becomes (q, y, p) and B becomes (p, x, q), both keeping their orientation when the
//! quadrilateral is strictly convex. The caller checks that it is (an illegal Delaunay edge
//! always is).

use super::{next_halfedge, prev_halfedge, EMPTY};

/// Flips the edge of half-edge `a` (which must have a twin). Afterwards `a` runs q → y with p
/// opposite, and `next_halfedge(twin)` runs x → q with p opposite: the two edges that Lawson's
/// legalisation checks next are returned as `(a, next_halfedge(b))`.
#[inline]
pub(crate) fn flip_edge(triangles: &mut [u32], halfedges: &mut [u32], a: usize) -> (usize, usize) {
    let b = halfedges[a] as usize;
    debug_assert_ne!(halfedges[a], EMPTY);
    let (a_prev, b_prev) = (prev_halfedge(a), prev_halfedge(b));
    let p = triangles[a_prev];
    let q = triangles[b_prev];
    triangles[a] = q;
    triangles[b] = p;
    let outer_b = halfedges[b_prev];
    let outer_a = halfedges[a_prev];
    link(halfedges, a, outer_b);
    link(halfedges, b, outer_a);
    link(halfedges, a_prev, b_prev as u32);
    (a, next_halfedge(b))
}

/// Makes `e` and `twin` twins (or marks `e` as a hull edge when `twin` is `EMPTY`).
#[inline(always)]
pub(crate) fn link(halfedges: &mut [u32], e: usize, twin: u32) {
    halfedges[e] = twin;
    if twin != EMPTY {
        halfedges[twin as usize] = e as u32;
    }
}
