//! Which points lie inside a closed 3D cage.
//!
//! **Method**: the winding number along a vertical ray. A ray from p upwards (+z) crosses
//! the faces above p; each crossing counts +1 for a face whose normal points up
//! (counter-clockwise in the xy projection) and −1 for one pointing down. For a closed,
//! outward cage the sum is 1 inside and 0 outside. Every decision is an exact predicate:
//! the xy projection's side tests by [`orient2d`], "is the face above p" by [`orient3d`].
//! Rays through an edge or a vertex are resolved by symbolic perturbation (Edelsbrunner &
//! Mücke's *simulation of simplicity*): p is moved by (ε, ε²) in x, y, so an edge through
//! p's projection is decided by the signs of its coordinate differences — consistently
//! between the two faces sharing the edge, so the count stays exact. Vertical faces (zero
//! projected area) are never crossed by the perturbed ray.
//!
//! **Boundary**: points exactly on the cage surface (on a face, an edge or a vertex) are
//! reported as [`Location::Boundary`] and count as inside ([`CageInterior::contains`]).
//!
//! **Cost**: the faces are bucketed by their xy bounding boxes in a uniform 2D grid of
//! about 2 cells per face, so a query looks only at the faces over its cell: O(1) per point
//! for a well-shaped cage, after an O(F) set-up. Batches ([`CageInterior::outside`],
//! [`check_enclosed`]) run in parallel. The answer assumes a valid cage
//! ([`super::validate::validate`]); for an open or self-intersecting surface it is the
//! parity of an arbitrary ray and means little.
//!
//! ```
//! use morphkit::cage::inside::{CageInterior, Location};
//! use morphkit::cage::make::box_cage;
//! let cage = box_cage([[0.0; 3], [1.0; 3]], 2, 0.0).unwrap();
//! let interior = CageInterior::new(&cage);
//! assert_eq!(interior.locate([0.5, 0.5, 0.5]), Location::Inside);
//! assert_eq!(interior.locate([0.5, 0.5, 1.0]), Location::Boundary);
//! assert_eq!(interior.locate([0.5, 0.5, 1.5]), Location::Outside);
//! ```

use super::triangle_intersection::point_on_triangle;
use super::{Cage3, CageError};
use crate::geom::{orient2d, orient3d, Point2};
use rayon::prelude::*;

/// Where a point is relative to a closed cage.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Location {
    Inside,
    /// Exactly on a face, an edge or a vertex.
    Boundary,
    Outside,
}

/// A cage prepared for inside tests.
#[derive(Clone, Debug)]
pub struct CageInterior {
    vertices: Vec<[f64; 3]>,
    triangles: Vec<[u32; 3]>,
    bounds: [[f64; 3]; 2],
    origin: [f64; 2],
    inverse_cell: f64,
    dims: [usize; 2],
    /// CSR: the faces over cell c are `items[offsets[c]..offsets[c + 1]]`.
    offsets: Vec<u32>,
    items: Vec<u32>,
}

/// The sign of orient2d(a, b, p + (ε, ε²)) when orient2d(a, b, p) = 0.
fn perturbed_sign(a: Point2, b: Point2) -> f64 {
    if a.y != b.y {
        (a.y - b.y).signum()
    } else {
        (b.x - a.x).signum()
    }
}

/// What the upward ray from a point does at one triangle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Crossing {
    /// The point lies on the closed triangle.
    Boundary,
    /// +1: the (perturbed) ray crosses a triangle facing up; −1: facing down; 0: misses.
    Count(i32),
}

/// The contribution of triangle `corners` to the winding number of `p` along the
/// perturbed upward ray (see the module docs); exact. Summed over a closed, consistently
/// oriented surface, it is the surface's winding number around `p` (unless some
/// triangle reports [`Crossing::Boundary`]).
pub fn ray_crossing(p: [f64; 3], corners: [[f64; 3]; 3]) -> Crossing {
    // Outside the triangle's xy bounding box: no crossing, not on it (the common case).
    for k in 0..2 {
        let (lo, hi) = (
            corners[0][k].min(corners[1][k]).min(corners[2][k]),
            corners[0][k].max(corners[1][k]).max(corners[2][k]),
        );
        if p[k] < lo || p[k] > hi {
            return Crossing::Count(0);
        }
    }
    let q = Point2::new(p[0], p[1]);
    let [a, b, c] = corners.map(|v| Point2::new(v[0], v[1]));
    let s = orient2d(a, b, c).signum();
    if s == 0.0 {
        return if point_on_triangle(p, corners) {
            Crossing::Boundary
        } else {
            Crossing::Count(0)
        };
    }
    let edges = [(a, b), (b, c), (c, a)];
    let sides = edges.map(|(u, w)| orient2d(u, w, q) * s);
    if sides.iter().any(|&d| d < 0.0) {
        return Crossing::Count(0);
    }
    let height = orient3d(corners[0], corners[1], corners[2], p);
    if height == 0.0 {
        return Crossing::Boundary;
    }
    let inside_perturbed = (0..3).all(|k| {
        sides[k] > 0.0 || (sides[k] == 0.0 && perturbed_sign(edges[k].0, edges[k].1) * s > 0.0)
    });
    Crossing::Count(if inside_perturbed && height * s > 0.0 {
        s as i32
    } else {
        0
    })
}

impl CageInterior {
    /// Prepares `cage` (assumed valid) for queries.
    pub fn new(cage: &Cage3) -> Self {
        let v = &cage.vertices;
        let mut bounds = [[f64::INFINITY; 3], [f64::NEG_INFINITY; 3]];
        for p in v {
            for k in 0..3 {
                bounds[0][k] = bounds[0][k].min(p[k]);
                bounds[1][k] = bounds[1][k].max(p[k]);
            }
        }
        let boxes: Vec<[[f64; 2]; 2]> = cage
            .triangles
            .iter()
            .map(|t| {
                let p = t.map(|i| v[i as usize]);
                [
                    std::array::from_fn(|k| p[0][k].min(p[1][k]).min(p[2][k])),
                    std::array::from_fn(|k| p[0][k].max(p[1][k]).max(p[2][k])),
                ]
            })
            .collect();
        let f = boxes.len().max(1);
        let size = [
            (bounds[1][0] - bounds[0][0]).max(0.0),
            (bounds[1][1] - bounds[0][1]).max(0.0),
        ];
        let mean_extent = boxes
            .iter()
            .map(|b| (b[1][0] - b[0][0]).max(b[1][1] - b[0][1]))
            .sum::<f64>()
            / f as f64;
        let mut cell = (size[0] * size[1] / (2 * f) as f64)
            .sqrt()
            .max(0.5 * mean_extent);
        if !(cell.is_finite() && cell > 0.0) {
            cell = size[0].max(size[1]).max(1.0);
        }
        let dims = size.map(|s| ((s / cell).floor() as usize + 1).min(4096));
        let origin = [bounds[0][0], bounds[0][1]];
        let inverse_cell = 1.0 / cell;
        let index = |x: f64, k: usize| {
            let i = ((x - origin[k]) * inverse_cell).floor();
            (i.max(0.0) as usize).min(dims[k] - 1)
        };
        let ranges: Vec<[usize; 4]> = boxes
            .iter()
            .map(|b| {
                [
                    index(b[0][0], 0),
                    index(b[1][0], 0),
                    index(b[0][1], 1),
                    index(b[1][1], 1),
                ]
            })
            .collect();
        let mut offsets = vec![0u32; dims[0] * dims[1] + 1];
        for r in &ranges {
            for y in r[2]..=r[3] {
                for x in r[0]..=r[1] {
                    offsets[y * dims[0] + x + 1] += 1;
                }
            }
        }
        for i in 1..offsets.len() {
            offsets[i] += offsets[i - 1];
        }
        let mut fill = offsets.clone();
        let mut items = vec![0u32; *offsets.last().unwrap_or(&0) as usize];
        for (t, r) in ranges.iter().enumerate() {
            for y in r[2]..=r[3] {
                for x in r[0]..=r[1] {
                    let c = y * dims[0] + x;
                    items[fill[c] as usize] = t as u32;
                    fill[c] += 1;
                }
            }
        }
        CageInterior {
            vertices: v.clone(),
            triangles: cage.triangles.clone(),
            bounds,
            origin,
            inverse_cell,
            dims,
            offsets,
            items,
        }
    }

    /// Where `p` is: inside, on the surface, or outside.
    pub fn locate(&self, p: [f64; 3]) -> Location {
        let b = &self.bounds;
        if (0..3).any(|k| !(p[k] >= b[0][k] && p[k] <= b[1][k])) {
            return Location::Outside;
        }
        let cell = |k: usize| {
            let i = ((p[k] - self.origin[k]) * self.inverse_cell).floor();
            (i.max(0.0) as usize).min(self.dims[k] - 1)
        };
        let c = cell(1) * self.dims[0] + cell(0);
        let mut winding = 0i32;
        for &t in &self.items[self.offsets[c] as usize..self.offsets[c + 1] as usize] {
            let corners = self.triangles[t as usize].map(|i| self.vertices[i as usize]);
            match ray_crossing(p, corners) {
                Crossing::Boundary => return Location::Boundary,
                Crossing::Count(k) => winding += k,
            }
        }
        if winding != 0 {
            Location::Inside
        } else {
            Location::Outside
        }
    }

    /// True when `p` is inside or on the surface.
    pub fn contains(&self, p: [f64; 3]) -> bool {
        self.locate(p) != Location::Outside
    }

    /// How many of `points` lie outside (boundary counts as inside), and the index of the
    /// first one; in parallel.
    pub fn outside(&self, points: &[[f64; 3]]) -> (usize, Option<usize>) {
        const CHUNK: usize = 4096;
        points
            .par_chunks(CHUNK)
            .enumerate()
            .map(|(c, chunk)| {
                let mut count = 0;
                let mut first = None;
                for (i, &p) in chunk.iter().enumerate() {
                    if !self.contains(p) {
                        count += 1;
                        first = first.or(Some(c * CHUNK + i));
                    }
                }
                (count, first)
            })
            .reduce(|| (0, None), |x, y| (x.0 + y.0, x.1.or(y.1)))
    }
}

/// Checks that every point is inside the cage or on its surface; otherwise
/// [`CageError::PointsOutside`] with the count and the first point.
pub fn check_enclosed(cage: &Cage3, points: &[[f64; 3]]) -> Result<(), CageError> {
    match CageInterior::new(cage).outside(points) {
        (count, Some(first)) => Err(CageError::PointsOutside {
            count,
            first,
            point: points[first],
        }),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::super::simplify::solid_angle;
    use super::*;
    use crate::mesh::primitives::{icosphere, torus};
    use crate::random::Rng;
    use proptest::prelude::*;

    fn cage_of(m: crate::mesh::Mesh) -> Cage3 {
        Cage3 {
            triangles: m.triangles().collect(),
            vertices: m.positions,
        }
    }

    /// The reference: the generalised winding number Σ solid angles / 4π over every face.
    fn winding_by_solid_angles(cage: &Cage3, p: [f64; 3]) -> f64 {
        let total: f64 = cage
            .triangles
            .iter()
            .map(|t| solid_angle(p, t.map(|i| cage.vertices[i as usize])))
            .sum();
        total / (4.0 * std::f64::consts::PI)
    }

    #[test]
    fn random_points_against_solid_angles() {
        let mut rng = Rng::new(11);
        for cage in [cage_of(icosphere(2, 1.0).unwrap()), {
            let t = torus(1.0, 0.4, 12, 8).unwrap();
            cage_of(t)
        }] {
            let interior = CageInterior::new(&cage);
            for _ in 0..3000 {
                let p = std::array::from_fn(|_| rng.uniform() * 3.0 - 1.5);
                let w = winding_by_solid_angles(&cage, p);
                let expected = w > 0.5;
                if (w - w.round()).abs() > 1e-6 {
                    continue; // too close to the surface for the reference
                }
                assert_eq!(interior.contains(p), expected, "{p:?}: winding {w}");
            }
        }
    }

    #[test]
    fn rays_through_vertices_and_edges() {
        // A box cage with a grid of vertices: points straight below vertices and edges.
        let cage = super::super::make::box_cage([[0.0; 3], [4.0; 3]], 4, 0.0).unwrap();
        let interior = CageInterior::new(&cage);
        for x in 0..=8 {
            for y in 0..=8 {
                let (x, y) = (x as f64 * 0.5, y as f64 * 0.5);
                let on_side = x == 0.0 || x == 4.0 || y == 0.0 || y == 4.0;
                let expected = if on_side {
                    Location::Boundary
                } else {
                    Location::Inside
                };
                assert_eq!(interior.locate([x, y, 2.0]), expected, "{x} {y}");
                assert_eq!(interior.locate([x, y, 4.0]), Location::Boundary);
                assert_eq!(interior.locate([x, y, 4.5]), Location::Outside);
                assert_eq!(interior.locate([x, y, -0.5]), Location::Outside);
            }
        }
        assert_eq!(interior.locate([4.5, 2.0, 2.0]), Location::Outside);
        let points = vec![[1.0; 3], [5.0, 1.0, 1.0], [2.0; 3], [1.0, 1.0, -1.0]];
        assert_eq!(interior.outside(&points), (2, Some(1)));
        let e = check_enclosed(&cage, &points).unwrap_err();
        assert!(e.to_string().contains("2 model point(s)"), "{e}");
        assert!(e.to_string().contains("point 1"), "{e}");
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        /// Moving a whole cage and the point together does not change the answer, and a
        /// sphere's inside is where the inscribed/circumscribed radii say.
        #[test]
        fn sphere_inside_by_radius(x in -1.2f64..1.2, y in -1.2f64..1.2, z in -1.2f64..1.2,
                                   dx in -100.0f64..100.0) {
            let mut cage = cage_of(icosphere(3, 1.0).unwrap());
            let r = (x * x + y * y + z * z).sqrt();
            prop_assume!(!(0.98..=1.0).contains(&r));
            for v in &mut cage.vertices { v[0] += dx; }
            let interior = CageInterior::new(&cage);
            prop_assert_eq!(interior.contains([x + dx, y, z]), r < 0.98);
        }
    }
}
