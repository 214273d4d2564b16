//! Delaunay triangulation by incremental insertion with Lawson flips.
//!
//! # Algorithm
//! The points are put in a biased randomised insertion order — geometric random rounds, each
//! along a Hilbert curve (BRIO, Amenta, Choi & Rote 2003; see `spatial_sort`) — and
//! inserted one at a time (Lawson 1977; Guibas, Knuth & Sharir 1992). Each new point is found
//! by a visibility walk from the previous insertion, which the spatial order keeps short. The
//! triangle (or edge) that contains it is split, and the edges opposite the new point are
//! flipped while they fail the in-circle test, which restores the Delaunay property.
//!
//! The convex hull is handled with *ghost triangles*: every hull edge u → v carries a triangle
//! (v, u, ∞) whose "circumcircle" is the open half-plane beyond the edge. A point outside the
//! hull then lands in a ghost triangle and the same split-and-flip code grows the hull — there
//! is no super-triangle whose far-away vertices could break robustness.
//!
//! # Guarantees
//! - Orientation and in-circle tests are Shewchuk's exact adaptive predicates, so the result
//!   is a Delaunay triangulation of the distinct input points — grids and other co-circular
//!   sets (where the triangulation is not unique and one of the valid ones is returned),
//!   nearly collinear sets, coordinates from 1e-9 to 1e9 and far beyond: up to
//!   [`MAX_COORDINATE`](super::MAX_COORDINATE), and down to any scale, since a set whose
//!   largest coordinate is tiny is first scaled up by a power of two (exactly). The
//!   predicates' one assumption is that no intermediate product underflows: the signs are
//!   exact when the distances between points exceed about 1e-70 times the largest
//!   coordinate magnitude (a cluster of points 1e-80 apart next to a point at 1 is beyond
//!   that).
//! - Duplicates are merged into their first occurrence and reported.
//! - Fewer than three distinct points, or all points collinear, is an error.
//! - Time O(n log n) expected (the randomised rounds give the expected-case bound of
//!   randomised incremental construction; the Hilbert order within a round keeps walks O(1)
//!   in practice). The order is a fixed function of the input, so results are reproducible. The walk falls back to a linear scan if it ever exceeds a
//!   step bound, so it always terminates. Memory: about 60 bytes per point.
//!
//! ```
//! use morphkit::geom::Point2;
//! use morphkit::triangulation::delaunay;
//! let pts = [[0.0, 0.0], [4.0, 0.0], [0.0, 3.0], [4.0, 3.0], [2.0, 1.0]].map(Point2::from);
//! let t = delaunay(&pts).unwrap();
//! assert_eq!(t.len(), 4);
//! assert_eq!(t.hull.len(), 4);
//! ```

use super::flip_edge::{flip_edge, link};
use super::spatial_sort::brio_order;
use super::{
    check_points, next_halfedge, prev_halfedge, scaled_for_predicates, Duplicate, Triangulation,
    TriangulationError, EMPTY,
};
use crate::geom::{incircle, orient2d, Point2};
use rayon::prelude::*;

/// The vertex at infinity of the ghost triangles.
const INFINITE: u32 = u32::MAX;

/// The Delaunay triangulation of `points` (indices into `points`; see the
/// [module docs](super) for the output arrays).
pub fn delaunay(points: &[Point2]) -> Result<Triangulation, TriangulationError> {
    check_points(points)?;
    let order = brio_order(points);
    let scaled = scaled_for_predicates(points);
    let sorted: Vec<Point2> = order.iter().map(|&i| scaled[i as usize]).collect();
    let mut builder = Builder::new(&sorted)?;
    for i in 0..sorted.len() as u32 {
        builder.insert(i);
    }
    Ok(builder.finish(&order))
}

/// Where a point falls in the current triangulation.
enum Location {
    /// Strictly inside triangle `t` (a real or a ghost triangle).
    Triangle(usize),
    /// On the interior of the edge of half-edge `e`.
    Edge(usize),
    /// On an existing vertex.
    Vertex(u32),
}

struct Builder<'a> {
    /// Points in insertion (BRIO) order; vertex ids index this slice.
    points: &'a [Point2],
    triangles: Vec<u32>,
    halfedges: Vec<u32>,
    /// Flip candidates: half-edges whose opposite vertex is the point being inserted.
    stack: Vec<usize>,
    /// A triangle next to the previous insertion, where the next walk starts.
    last: usize,
    /// The three vertices of the first triangle, already inserted.
    seeds: [u32; 3],
    /// `(duplicate, vertex)` pairs in insertion ids.
    duplicates: Vec<(u32, u32)>,
}

impl<'a> Builder<'a> {
    /// Starts with the first non-degenerate triangle of the sequence and its three ghosts.
    fn new(points: &'a [Point2]) -> Result<Self, TriangulationError> {
        let n = points.len();
        let i0 = 0u32;
        let distinct_from_first = (1..n).find(|&i| points[i] != points[0]);
        let Some(i1) = distinct_from_first else {
            return Err(TriangulationError::TooFewPoints { distinct: n.min(1) });
        };
        let Some(i2) = (i1 + 1..n).find(|&i| orient2d(points[0], points[i1], points[i]) != 0.0)
        else {
            let mut distinct: Vec<(u64, u64)> = points
                .iter()
                .map(|p| ((p.x + 0.0).to_bits(), (p.y + 0.0).to_bits()))
                .collect();
            distinct.sort_unstable();
            distinct.dedup();
            return Err(if distinct.len() < 3 {
                TriangulationError::TooFewPoints {
                    distinct: distinct.len(),
                }
            } else {
                TriangulationError::Collinear {
                    distinct: distinct.len(),
                }
            });
        };
        let (i1, i2) = (i1 as u32, i2 as u32);
        let (a, b, c) = if orient2d(points[0], points[i1 as usize], points[i2 as usize]) > 0.0 {
            (i0, i1, i2)
        } else {
            (i0, i2, i1)
        };
        let capacity = 6 * n + 16;
        let mut builder = Builder {
            points,
            triangles: Vec::with_capacity(capacity),
            halfedges: Vec::with_capacity(capacity),
            stack: Vec::with_capacity(64),
            last: 0,
            seeds: [i0, i1, i2],
            duplicates: Vec::new(),
        };
        // T0 = (a, b, c); ghosts G1 = (b, a, ∞), G2 = (c, b, ∞), G3 = (a, c, ∞).
        builder
            .triangles
            .extend_from_slice(&[a, b, c, b, a, INFINITE, c, b, INFINITE]);
        builder.triangles.extend_from_slice(&[a, c, INFINITE]);
        builder.halfedges.resize(12, EMPTY);
        let h = &mut builder.halfedges;
        for (e, twin) in [(0, 3), (1, 6), (2, 9), (4, 11), (5, 7), (8, 10)] {
            link(h, e, twin);
        }
        Ok(builder)
    }

    #[inline(always)]
    fn point(&self, v: u32) -> Point2 {
        self.points[v as usize]
    }

    fn insert(&mut self, i: u32) {
        if self.seeds.contains(&i) {
            return;
        }
        match self.locate(self.point(i)) {
            Location::Triangle(t) => self.split_triangle(t, i),
            Location::Edge(e) => self.split_edge(e, i),
            Location::Vertex(v) => self.duplicates.push((i, v)),
        }
    }

    fn is_ghost(&self, t: usize) -> bool {
        self.triangles[3 * t..3 * t + 3].contains(&INFINITE)
    }

    /// Visibility walk from the last insertion.
    fn locate(&self, p: Point2) -> Location {
        let mut t = self.last;
        if self.is_ghost(t) {
            // Step from a ghost to the real triangle across its hull edge.
            let e = (3 * t..3 * t + 3)
                .find(|&e| {
                    self.triangles[e] != INFINITE && self.triangles[next_halfedge(e)] != INFINITE
                })
                .expect("a ghost triangle has one finite edge");
            t = self.halfedges[e] as usize / 3;
        }
        let max_steps = 64 + self.triangles.len();
        let mut entered = usize::MAX;
        'step: for _ in 0..max_steps {
            let mut orient = [0.0f64; 3];
            for (k, slot) in orient.iter_mut().enumerate() {
                let e = 3 * t + k;
                if e == entered {
                    *slot = 1.0; // strictly positive: we crossed it from the other side
                    continue;
                }
                let a = self.point(self.triangles[e]);
                let b = self.point(self.triangles[next_halfedge(e)]);
                *slot = orient2d(a, b, p);
                if *slot < 0.0 {
                    let twin = self.halfedges[e] as usize;
                    if self.triangles[prev_halfedge(twin)] == INFINITE {
                        return Location::Triangle(twin / 3);
                    }
                    entered = twin;
                    t = twin / 3;
                    continue 'step;
                }
            }
            return self.classify(t, orient);
        }
        self.locate_by_scan(p)
    }

    /// Where `p` is in real triangle `t`, given the orientations of p against its edges (all
    /// ≥ 0).
    fn classify(&self, t: usize, orient: [f64; 3]) -> Location {
        let zeros = orient.iter().filter(|&&o| o == 0.0).count();
        match zeros {
            0 => Location::Triangle(t),
            1 => Location::Edge(3 * t + orient.iter().position(|&o| o == 0.0).unwrap()),
            _ => {
                // On two edges: their shared vertex (edge k runs from vertex k to k + 1).
                let k = (0..3)
                    .find(|&k| orient[k] == 0.0 && orient[(k + 2) % 3] == 0.0)
                    .unwrap();
                Location::Vertex(self.triangles[3 * t + k])
            }
        }
    }

    /// Fallback when the walk exceeds its step bound: test every real triangle.
    fn locate_by_scan(&self, p: Point2) -> Location {
        let mut outside = None;
        for t in 0..self.triangles.len() / 3 {
            if self.is_ghost(t) {
                continue;
            }
            let mut orient = [0.0f64; 3];
            for (k, o) in orient.iter_mut().enumerate() {
                let e = 3 * t + k;
                *o = orient2d(
                    self.point(self.triangles[e]),
                    self.point(self.triangles[next_halfedge(e)]),
                    p,
                );
                if *o < 0.0 && outside.is_none() {
                    let twin = self.halfedges[e] as usize;
                    if self.triangles[prev_halfedge(twin)] == INFINITE {
                        outside = Some(twin / 3);
                    }
                }
            }
            if orient.iter().all(|&o| o >= 0.0) {
                return self.classify(t, orient);
            }
        }
        Location::Triangle(outside.expect("a point outside every triangle sees a hull edge"))
    }

    /// Splits triangle t = (a, b, c) into (a, b, p), (b, c, p), (c, a, p) and legalises.
    fn split_triangle(&mut self, t: usize, p: u32) {
        let t0 = 3 * t;
        let [a, b, c] = [
            self.triangles[t0],
            self.triangles[t0 + 1],
            self.triangles[t0 + 2],
        ];
        let [n0, n1, n2] = [
            self.halfedges[t0],
            self.halfedges[t0 + 1],
            self.halfedges[t0 + 2],
        ];
        let t1 = self.triangles.len();
        let t2 = t1 + 3;
        self.triangles[t0 + 2] = p;
        self.triangles.extend_from_slice(&[b, c, p, c, a, p]);
        self.halfedges.resize(t2 + 3, EMPTY);
        let h = &mut self.halfedges;
        link(h, t0, n0);
        link(h, t1, n1);
        link(h, t2, n2);
        link(h, t0 + 1, (t1 + 2) as u32);
        link(h, t0 + 2, (t2 + 1) as u32);
        link(h, t1 + 1, (t2 + 2) as u32);
        self.legalize([t0, t1, t2].into_iter(), p);
    }

    /// Splits the two triangles on either side of half-edge e (x → y) at p on that edge.
    fn split_edge(&mut self, e: usize, p: u32) {
        let b = self.halfedges[e] as usize;
        let (e_next, e_prev) = (next_halfedge(e), prev_halfedge(e));
        let (b_next, b_prev) = (next_halfedge(b), prev_halfedge(b));
        let [x, y, z, w] = [
            self.triangles[e],
            self.triangles[e_next],
            self.triangles[e_prev],
            self.triangles[b_prev],
        ];
        let outer = [
            self.halfedges[e_prev],
            self.halfedges[e_next],
            self.halfedges[b_prev],
            self.halfedges[b_next],
        ];
        // A = (z, x, p), A' = (y, z, p), B = (w, y, p), B' = (x, w, p): outer edge first.
        let ta = 3 * (e / 3);
        let tb = 3 * (b / 3);
        let ta2 = self.triangles.len();
        let tb2 = ta2 + 3;
        self.triangles[ta..ta + 3].copy_from_slice(&[z, x, p]);
        self.triangles[tb..tb + 3].copy_from_slice(&[w, y, p]);
        self.triangles.extend_from_slice(&[y, z, p, x, w, p]);
        self.halfedges.resize(tb2 + 3, EMPTY);
        let h = &mut self.halfedges;
        for (t, o) in [ta, ta2, tb, tb2].into_iter().zip(outer) {
            link(h, t, o);
        }
        link(h, ta + 1, (tb2 + 2) as u32);
        link(h, ta + 2, (ta2 + 1) as u32);
        link(h, ta2 + 2, (tb + 1) as u32);
        link(h, tb + 2, (tb2 + 1) as u32);
        self.legalize([ta, ta2, tb, tb2].into_iter(), p);
    }

    /// Lawson's legalisation: flips each candidate edge (opposite the new point p) while p is
    /// inside the circumcircle of the triangle across it.
    fn legalize(&mut self, start: impl Iterator<Item = usize>, p: u32) {
        self.stack.clear();
        self.stack.extend(start);
        let pp = self.point(p);
        while let Some(a) = self.stack.pop() {
            let b = self.halfedges[a] as usize;
            let x = self.triangles[a];
            let y = self.triangles[next_halfedge(a)];
            let q = self.triangles[prev_halfedge(b)];
            // Is p inside the circumcircle of B = (y, x, q)? For a ghost, rotate the
            // infinite vertex last: (u, v, ∞) contains p when p is strictly left of u → v.
            let inside = if q == INFINITE {
                orient2d(self.point(y), self.point(x), pp) > 0.0
            } else if x == INFINITE {
                orient2d(self.point(q), self.point(y), pp) > 0.0
            } else if y == INFINITE {
                orient2d(self.point(x), self.point(q), pp) > 0.0
            } else {
                incircle(self.point(y), self.point(x), self.point(q), pp) > 0.0
            };
            if inside {
                let (e1, e2) = flip_edge(&mut self.triangles, &mut self.halfedges, a);
                self.stack.push(e1);
                self.stack.push(e2);
            }
        }
        // Start the next walk next to p: the last triangle created contains p, and flips only
        // ever replace triangles around p by triangles around p.
        self.last = self.triangles.len() / 3 - 1;
    }

    /// Drops the ghosts and maps vertex ids back to input indices, in place: the h ghost
    /// slots are refilled with the last real triangles, so this is O(h) plus one parallel
    /// pass over the vertex ids.
    fn finish(self, order: &[u32]) -> Triangulation {
        let Builder {
            mut triangles,
            mut halfedges,
            duplicates: dups,
            ..
        } = self;
        // The insertion order is randomised, so a later copy of a point may have been
        // inserted first: each vertex takes the smallest input index among its copies.
        let first_of: Vec<u32>;
        let input_of = order;
        let order = if dups.is_empty() {
            order
        } else {
            let mut f = order.to_vec();
            for &(dup, v) in &dups {
                f[v as usize] = f[v as usize].min(input_of[dup as usize]);
            }
            first_of = f;
            &first_of[..]
        };
        let mut duplicates: Vec<Duplicate> = dups
            .iter()
            .flat_map(|&(dup, v)| [(dup, v), (v, v)])
            .map(|(id, v)| Duplicate {
                index: input_of[id as usize],
                first: order[v as usize],
            })
            .filter(|d| d.index != d.first)
            .collect();
        duplicates.sort_unstable_by_key(|d| d.index);
        duplicates.dedup();

        // Walk the ghosts around the hull: ghost (u, v, ∞) stands for hull edge v → u, and
        // the ghost of the next hull edge u → w is (w, u, ∞), across the half-edge ∞ → u.
        let first_ghost = triangles
            .iter()
            .position(|&v| v == INFINITE)
            .expect("a hull exists")
            / 3;
        let (mut hull, mut ghosts) = (Vec::new(), Vec::new());
        let mut g = first_ghost;
        loop {
            let k = (0..3).find(|&k| triangles[3 * g + k] == INFINITE).unwrap();
            hull.push(order[triangles[3 * g + (k + 1) % 3] as usize]);
            ghosts.push(g);
            // The finite edge of the ghost is opposite ∞; its twin becomes a hull edge.
            let finite = 3 * g + (k + 1) % 3;
            let inner = halfedges[finite] as usize;
            halfedges[inner] = EMPTY;
            g = halfedges[3 * g + k] as usize / 3; // across ∞ → u
            if g == first_ghost {
                break;
            }
        }
        // Move the last real triangles into the ghost slots below the new length.
        let real = triangles.len() / 3 - ghosts.len();
        ghosts.sort_unstable();
        let mut tail = triangles.len() / 3;
        for &g in ghosts.iter().take_while(|&&g| g < real) {
            // The next real triangle from the end.
            let src = loop {
                tail -= 1;
                if !triangles[3 * tail..3 * tail + 3].contains(&INFINITE) {
                    break tail;
                }
            };
            for k in 0..3 {
                let (from, to) = (3 * src + k, 3 * g + k);
                triangles[to] = triangles[from];
                let twin = halfedges[from];
                link(&mut halfedges, to, twin);
            }
        }
        triangles.truncate(3 * real);
        halfedges.truncate(3 * real);
        triangles
            .par_iter_mut()
            .with_min_len(1 << 14)
            .for_each(|v| *v = order[*v as usize]);
        Triangulation {
            triangles,
            halfedges,
            hull,
            duplicates,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pts(v: &[(f64, f64)]) -> Vec<Point2> {
        v.iter().map(|&(x, y)| Point2::new(x, y)).collect()
    }

    #[test]
    fn square_with_centre() {
        let p = pts(&[(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0), (0.5, 0.5)]);
        let t = delaunay(&p).unwrap();
        assert_eq!(t.len(), 4);
        super::super::validate::validate(&p, &t).unwrap();
    }

    #[test]
    fn errors_on_degenerate_sets() {
        assert_eq!(
            delaunay(&[]),
            Err(TriangulationError::TooFewPoints { distinct: 0 })
        );
        let two = pts(&[(0.0, 0.0), (1.0, 1.0), (0.0, 0.0)]);
        assert_eq!(
            delaunay(&two),
            Err(TriangulationError::TooFewPoints { distinct: 2 })
        );
        let line = pts(&[(0.0, 0.0), (1.0, 1.0), (2.0, 2.0), (3.0, 3.0)]);
        assert_eq!(
            delaunay(&line),
            Err(TriangulationError::Collinear { distinct: 4 })
        );
        let nan = pts(&[(0.0, 0.0), (f64::NAN, 1.0), (2.0, 0.0)]);
        assert!(matches!(
            delaunay(&nan),
            Err(TriangulationError::NonFinite { index: 1, .. })
        ));
    }

    #[test]
    fn duplicates_map_to_first_occurrence() {
        let p = pts(&[
            (1.0, 1.0),
            (0.0, 0.0),
            (2.0, 0.0),
            (1.0, 1.0),
            (0.0, 0.0),
            (1.0, 3.0),
        ]);
        let t = delaunay(&p).unwrap();
        assert_eq!(
            t.duplicates,
            vec![
                Duplicate { index: 3, first: 0 },
                Duplicate { index: 4, first: 1 }
            ]
        );
        assert!(t.triangles.iter().all(|&v| v != 3 && v != 4));
        super::super::validate::validate(&p, &t).unwrap();
    }
}
