//! Triangulations of planar point sets.
//!
//! | file | what it computes |
//! |---|---|
//! | [`delaunay`] | the Delaunay triangulation: Hilbert-ordered incremental insertion with Lawson flips, exact predicates, O(n log n) expected |
//! | [`naive`] | the lecture's O(n³) triangulation: keep a pair's edge if it crosses no edge kept before |
//! | [`flip`] | Lawson's edge flipping: any triangulation → the Delaunay one |
//! | [`quality`] | angle vectors, their lexicographic order, minimum angle, histograms |
//! | [`locate`] | the triangle containing a point, with barycentric coordinates |
//! | [`validate`] | the validity oracle every test calls |
//! | [`file`] | the triangulation file (JSON): writing, reading and checking it against its points |
//! | [`svg`] | a picture of a triangulation |
//!
//! # The output: flat arrays
//! A [`Triangulation`] is three flat arrays over indices into the caller's point slice, in
//! the style of delaunator:
//! - `triangles[3t..3t + 3]` are the vertex indices of triangle `t`, ordered so that
//!   [`orient2d`](crate::geom::orient2d) of the three points is **positive** (counter-clockwise
//!   in a y-up frame; clockwise on screen in y-down image coordinates).
//! - `halfedges[e]` is the twin of half-edge `e`. Half-edge `e` runs from vertex
//!   `triangles[e]` to `triangles[next_halfedge(e)]` inside triangle `e / 3`; its twin runs the
//!   other way in the neighbouring triangle, or is [`EMPTY`] on the convex hull.
//! - `hull` lists the vertices of the convex hull in the same positive orientation, one cycle,
//!   including vertices that lie on a hull edge (collinear hull points are triangulated, not
//!   dropped).
//!
//! Duplicate input points are merged: the first occurrence is the vertex, later ones are
//! listed in `duplicates` and appear in no triangle.

pub mod delaunay;
pub mod file;
pub mod flip;
mod flip_edge;
pub mod locate;
pub mod naive;
pub mod quality;
mod spatial_sort;
pub mod svg;
pub mod validate;

pub use delaunay::delaunay;
pub use flip::{flip_to_delaunay, FlipStats};
pub use locate::{locate, Location};
pub use naive::{naive, EdgeOrder};
pub use quality::{angle_vector, compare_angle_vectors, first_difference, QualityReport};

use crate::geom::Point2;
use std::collections::HashMap;

/// Marks a half-edge without a twin (a convex-hull edge).
pub const EMPTY: u32 = u32::MAX;

/// The next half-edge inside the same triangle.
#[inline(always)]
pub fn next_halfedge(e: usize) -> usize {
    if e % 3 == 2 {
        e - 2
    } else {
        e + 1
    }
}

/// The previous half-edge inside the same triangle.
#[inline(always)]
pub fn prev_halfedge(e: usize) -> usize {
    if e.is_multiple_of(3) {
        e + 2
    } else {
        e - 1
    }
}

/// An input point that coincides exactly with an earlier one and was merged into it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Duplicate {
    /// Index of the duplicate in the input.
    pub index: u32,
    /// Index of its first occurrence, which is the vertex used in the triangulation.
    pub first: u32,
}

/// A triangulation as flat arrays of indices into the input points (see the module docs).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Triangulation {
    /// Vertex indices, three per triangle, each triangle positively oriented.
    pub triangles: Vec<u32>,
    /// Twin of each half-edge, or [`EMPTY`] on the hull.
    pub halfedges: Vec<u32>,
    /// Convex-hull vertices, positively oriented, one cycle.
    pub hull: Vec<u32>,
    /// Input points merged into an earlier identical point.
    pub duplicates: Vec<Duplicate>,
}

/// Why a point set cannot be triangulated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TriangulationError {
    #[error("point {index} is not finite ({x}, {y}); expected finite coordinates")]
    NonFinite { index: usize, x: f64, y: f64 },
    #[error("point {index} ({x}, {y}) is too large; expected |coordinate| ≤ 1e75")]
    TooLarge { index: usize, x: f64, y: f64 },
    #[error("only {distinct} distinct point(s); a triangulation needs at least 3")]
    TooFewPoints { distinct: usize },
    #[error("all {distinct} distinct points are collinear; there is no triangle to make")]
    Collinear { distinct: usize },
    #[error("{n} points are more than the {max} a triangulation can index")]
    TooManyPoints { n: usize, max: usize },
    #[error("{n} points are too many for the naive O(n³) algorithm (at most {max}); use the Delaunay method")]
    TooManyForNaive { n: usize, max: usize },
    #[error("triangle {triangle} uses vertex {vertex}, but there are only {n} points")]
    BadIndex {
        triangle: usize,
        vertex: u32,
        n: usize,
    },
    #[error("triangle {triangle} ({a}, {b}, {c}) is degenerate (zero area)")]
    Degenerate {
        triangle: usize,
        a: u32,
        b: u32,
        c: u32,
    },
    #[error("edge ({a}, {b}) is used by more than two triangles or twice in one direction")]
    NonManifoldEdge { a: u32, b: u32 },
}

/// Most points a triangulation takes: its half-edges (about 6n with the hull's ghosts) are
/// indexed by `u32`.
pub const MAX_POINTS: usize = 700_000_000;

/// The points scaled by a power of two (exactly) so that the largest coordinate magnitude is
/// near 1, when it is so small that the in-circle determinant (fourth powers of coordinate
/// differences) could underflow; otherwise the points themselves. Predicates on the scaled
/// points have the same signs as exact predicates on the originals.
pub fn scaled_for_predicates(
    points: &[crate::geom::Point2],
) -> std::borrow::Cow<'_, [crate::geom::Point2]> {
    let largest = points
        .iter()
        .fold(0.0f64, |m, p| m.max(p.x.abs()).max(p.y.abs()));
    if largest == 0.0 || largest >= f64::powi(2.0, -200) || !largest.is_finite() {
        return std::borrow::Cow::Borrowed(points);
    }
    // 2^k with k = −exponent(largest): exact, and no coordinate overflows.
    let k = -(largest.log2().floor() as i32);
    let s = f64::powi(2.0, k);
    std::borrow::Cow::Owned(
        points
            .iter()
            .map(|p| crate::geom::Point2::new(p.x * s, p.y * s))
            .collect(),
    )
}

/// Largest coordinate magnitude accepted: beyond it the in-circle determinant can overflow.
pub const MAX_COORDINATE: f64 = 1e75;

/// Rejects non-finite or overflowing coordinates and index overflow.
pub(crate) fn check_points(points: &[crate::geom::Point2]) -> Result<(), TriangulationError> {
    if points.len() > MAX_POINTS {
        return Err(TriangulationError::TooManyPoints {
            n: points.len(),
            max: MAX_POINTS,
        });
    }
    for (index, p) in points.iter().enumerate() {
        if !p.is_finite() {
            return Err(TriangulationError::NonFinite {
                index,
                x: p.x,
                y: p.y,
            });
        }
        if p.x.abs() > MAX_COORDINATE || p.y.abs() > MAX_COORDINATE {
            return Err(TriangulationError::TooLarge {
                index,
                x: p.x,
                y: p.y,
            });
        }
    }
    Ok(())
}

impl Triangulation {
    /// Number of triangles.
    pub fn len(&self) -> usize {
        self.triangles.len() / 3
    }

    /// True when there is no triangle.
    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
    }

    /// The three vertex indices of triangle `t`.
    pub fn triangle(&self, t: usize) -> [u32; 3] {
        [
            self.triangles[3 * t],
            self.triangles[3 * t + 1],
            self.triangles[3 * t + 2],
        ]
    }

    /// Iterator over the triangles' vertex triples.
    pub fn iter(&self) -> impl Iterator<Item = [u32; 3]> + '_ {
        self.triangles.chunks_exact(3).map(|t| [t[0], t[1], t[2]])
    }

    /// Each undirected edge once, as `(a, b)` vertex pairs.
    pub fn edges(&self) -> impl Iterator<Item = (u32, u32)> + '_ {
        (0..self.triangles.len()).filter_map(move |e| {
            let twin = self.halfedges[e];
            (twin == EMPTY || (twin as usize) > e)
                .then(|| (self.triangles[e], self.triangles[next_halfedge(e)]))
        })
    }

    /// Builds the half-edge adjacency and the hull from a list of positively oriented
    /// triangles (three vertex indices each) over `n` points.
    ///
    /// Fails on an index ≥ `n` or on an edge shared by more than two triangles or used twice
    /// in the same direction (inconsistent orientation). Orientation itself is not checked
    /// here; [`validate`](validate::validate) does that.
    pub fn from_triangles(triangles: Vec<u32>, n: usize) -> Result<Self, TriangulationError> {
        let mut directed: HashMap<(u32, u32), u32> = HashMap::with_capacity(triangles.len());
        for (e, _) in triangles.iter().enumerate() {
            let (a, b) = (triangles[e], triangles[next_halfedge(e)]);
            if let Some(&vertex) = [a, b].iter().find(|&&v| v as usize >= n) {
                return Err(TriangulationError::BadIndex {
                    triangle: e / 3,
                    vertex,
                    n,
                });
            }
            if directed.insert((a, b), e as u32).is_some() {
                return Err(TriangulationError::NonManifoldEdge { a, b });
            }
        }
        let halfedges = (0..triangles.len())
            .map(|e| {
                let (a, b) = (triangles[e], triangles[next_halfedge(e)]);
                directed.get(&(b, a)).copied().unwrap_or(EMPTY)
            })
            .collect();
        let mut t = Triangulation {
            triangles,
            halfedges,
            hull: Vec::new(),
            duplicates: Vec::new(),
        };
        t.hull = t.boundary_cycle();
        Ok(t)
    }

    /// The boundary vertices, following the boundary half-edges from the first one found.
    /// For a triangulation of a convex region this is the hull.
    pub(crate) fn boundary_cycle(&self) -> Vec<u32> {
        let mut next_on_boundary: HashMap<u32, u32> = HashMap::new();
        let mut start = None;
        for e in 0..self.triangles.len() {
            if self.halfedges[e] == EMPTY {
                let (a, b) = (self.triangles[e], self.triangles[next_halfedge(e)]);
                next_on_boundary.insert(a, b);
                start.get_or_insert(a);
            }
        }
        let Some(start) = start else {
            return Vec::new();
        };
        let mut hull = vec![start];
        let mut v = next_on_boundary[&start];
        while v != start && hull.len() <= next_on_boundary.len() {
            hull.push(v);
            match next_on_boundary.get(&v) {
                Some(&w) => v = w,
                None => break,
            }
        }
        hull
    }
}

/// The first occurrence of each distinct point, and the later copies.
pub(crate) fn distinct_sites(points: &[Point2]) -> (Vec<u32>, Vec<Duplicate>) {
    let mut by_coords: Vec<u32> = (0..points.len() as u32).collect();
    // `+ 0.0` maps −0.0 to +0.0, so the two zeros (which compare equal) sort together.
    let key = |i: &u32| {
        let q = points[*i as usize];
        ((q.x + 0.0).to_bits(), (q.y + 0.0).to_bits(), *i)
    };
    by_coords.sort_unstable_by_key(key);
    let mut duplicates = Vec::new();
    let mut first = vec![true; points.len()];
    for w in by_coords.windows(2) {
        let (i, j) = (w[0] as usize, w[1] as usize);
        if points[i] == points[j] {
            let head = duplicates
                .last()
                .filter(|d: &&Duplicate| d.index == i as u32)
                .map_or(i as u32, |d| d.first);
            duplicates.push(Duplicate {
                index: j as u32,
                first: head,
            });
            first[j] = false;
        }
    }
    duplicates.sort_unstable_by_key(|d| d.index);
    let sites = (0..points.len() as u32)
        .filter(|&i| first[i as usize])
        .collect();
    (sites, duplicates)
}
