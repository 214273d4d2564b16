//! Mean value coordinates of a closed triangle cage (Ju, Schaefer & Warren, "Mean value
//! coordinates for closed triangular meshes", SIGGRAPH 2005).
//!
//! Project the cage onto the unit sphere around x. Triangle t = (p₀, p₁, p₂) becomes a
//! spherical triangle whose *mean vector* (the integral of the unit direction over it) is
//! mₜ = ½ Σₗ θₗ nₗ, with θₗ the angle the edge pₗpₗ₊₁ subtends at x and nₗ the unit normal of
//! the plane through x and that edge (paper §3.2). Writing mₜ = Σₗ wₗ (pₗ − x) gives the
//! triangle's share of the weights,
//!
//! wₗ = (cₗ₊₁ · mₜ) / (dₗ · (cₗ₊₁ · uₗ)),  uₗ = (pₗ − x)/dₗ, dₗ = ‖pₗ − x‖, cₗ₊₁ = uₗ₊₁ × uₗ₊₂,
//!
//! and the coordinates are λᵢ = wᵢ / Σⱼ wⱼ, summed over the triangles around each vertex.
//! They interpolate the cage vertices, reproduce linear functions (Σλᵢpᵢ = x, Σλᵢ = 1),
//! are smooth away from the cage, and are defined (and positive in sum) outside it too.
//!
//! **Evaluation.** This is the paper's vector form rather than its trigonometric
//! pseudo-code (θ = 2 asin(‖uₗ − uₗ₊₁‖/2), cᵢ = 2 sin h sin(h − θᵢ)/(sin θᵢ₊₁ sin θᵢ₋₁) − 1,
//! …): the two give the same weights (the unit tests compare them to 10⁻¹²), but the vector
//! form lets each edge's angle and plane normal be computed once for the two triangles on
//! it. Angles are θ = atan2(‖uₐ × u_b‖, uₐ · u_b), accurate to rounding over all of [0, π]
//! (the asin form loses half the digits near π). The common factor cₗ₊₁ · uₗ = det(u₀, u₁, u₂)
//! of a triangle is taken from its precomputed plane, det = −2·area·z/(d₀d₁d₂) with z the
//! signed height of x over the plane, so the three weights of a triangle share one rounding.
//! Cost per point: V square roots, E = 3T/2 atan2, and about 60 flops per triangle, with no
//! allocation (scratch lives in a thread-local buffer).
//!
//! **Special cases** (tolerance δ = 10⁻⁹ × the diagonal of the cage's bounding box):
//! - x within δ of a vertex: that vertex's weight is 1.
//! - x within δ of a triangle (its interior or an edge): the barycentric coordinates of the
//!   closest point of the triangle (the linear interpolation along an edge).
//! - x close to a triangle's plane but outside it (|z| < τρ, ρ the in-plane distance to the
//!   triangle, τ = 10⁻⁴): the triangle's share is an odd, analytic function of z that
//!   vanishes on the plane, but the vector form computes it as a ratio of two O(z) numbers.
//!   There it is taken as (z/z₀)·w(x at height ±z₀ = τρ), exact at |z| = z₀ (so the weights
//!   stay continuous) and off by O(τ²) relatively below, 10⁻⁸ of a share that is itself at
//!   most O(τ) of the weights. The paper instead drops the triangle when |sᵢ| ≤ ε.
//!
//! **Failure modes.** The cage must be closed and consistently oriented (not checked here);
//! an open or inconsistently oriented cage gives weights that do not reproduce x. Within a
//! few δ of an edge the weights lose digits (about ε·d/δ relative, 10⁻⁷ at δ).
//!
//! ```
//! use morphkit::cage::mean_value_3d::MeanValue3;
//! use morphkit::cage::{Cage3, Coordinates3};
//! let cage = Cage3 {
//!     vertices: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
//!     triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
//! };
//! let mvc = MeanValue3::new(&cage).unwrap();
//! let mut w = vec![0.0; mvc.len()];
//! mvc.weights([0.1, 0.2, 0.3], &mut w);
//! // A tetrahedron's mean value coordinates are its barycentric coordinates.
//! for (a, b) in w.iter().zip([0.4, 0.1, 0.2, 0.3]) {
//!     assert!((a - b).abs() < 1e-12);
//! }
//! ```

use super::triangle_cage::{closest_on_triangle, with_scratch, RestTriangles};
use super::{Cage3, CageError, Coordinates3};
use crate::geom::vec3::{cross, dot, sub};

/// Points within this times the cage's bounding-box diagonal of a vertex, edge or triangle
/// take that element's linear weights.
pub const SNAP_TOLERANCE: f64 = 1e-9;
/// Below |z| < τ·ρ (height over a triangle's plane vs. in-plane distance to the triangle)
/// the triangle's share is extrapolated from height τ·ρ (dimensionless).
const NEAR_PLANE: f64 = 1e-4;

/// Mean value coordinates of a rest [`Cage3`]: one weight per cage vertex, Σ = 1.
#[derive(Clone, Debug)]
pub struct MeanValue3 {
    rest: RestTriangles,
    /// SNAP_TOLERANCE × scale, in the cage's length unit.
    snap: f64,
}

impl MeanValue3 {
    /// Checks the cage (at least 4 vertices and triangles, finite coordinates, indices in
    /// range, no zero-area triangle; errors name the vertex or triangle) and precomputes its
    /// edges and triangle planes. Closedness and orientation are the caller's to check.
    pub fn new(cage: &Cage3) -> Result<Self, CageError> {
        let rest = RestTriangles::new(cage)?;
        let snap = SNAP_TOLERANCE * rest.scale;
        Ok(MeanValue3 { rest, snap })
    }

    fn weights_with(&self, x: [f64; 3], out: &mut [f64], scratch: &mut [f64]) {
        let r = &self.rest;
        let nv = r.vertices.len();
        let (ud, edge_data) = scratch.split_at_mut(4 * nv);
        // Unit directions and distances to the vertices.
        for (k, p) in r.vertices.iter().enumerate() {
            let a = sub(*p, x);
            let d = dot(a, a).sqrt();
            if d <= self.snap {
                out.fill(0.0);
                out[k] = 1.0;
                return;
            }
            let inv = 1.0 / d;
            ud[4 * k..4 * k + 4].copy_from_slice(&[a[0] * inv, a[1] * inv, a[2] * inv, d]);
        }
        // On a triangle (or an edge): its barycentric coordinates.
        for t in 0..r.triangles.len() {
            let z = dot(r.normals[t], x) - r.offsets[t];
            if z.abs() <= self.snap {
                let (bary, dist2) = closest_on_triangle(x, r.corners(t));
                if dist2 <= self.snap * self.snap {
                    out.fill(0.0);
                    for (l, &i) in r.triangles[t].iter().enumerate() {
                        out[i as usize] += bary[l];
                    }
                    return;
                }
            }
        }
        let u = |k: u32| -> [f64; 3] {
            let k = 4 * k as usize;
            [ud[k], ud[k + 1], ud[k + 2]]
        };
        // Per edge: c = uₐ × u_b and (θ/2)·c/‖c‖.
        for (e, &[a, b]) in r.edges.iter().enumerate() {
            let (ua, ub) = (u(a), u(b));
            let c = cross(ua, ub);
            let s = dot(c, c).sqrt();
            let theta = s.atan2(dot(ua, ub));
            let f = if s > 0.0 { 0.5 * theta / s } else { 0.0 };
            edge_data[6 * e..6 * e + 6].copy_from_slice(&[
                c[0],
                c[1],
                c[2],
                c[0] * f,
                c[1] * f,
                c[2] * f,
            ]);
        }
        out.fill(0.0);
        for t in 0..r.triangles.len() {
            let tri = r.triangles[t];
            let d = tri.map(|i| ud[4 * i as usize + 3]);
            let n = r.normals[t];
            let z = dot(n, x) - r.offsets[t];
            let w = if z.abs() < NEAR_PLANE * d[0].min(d[1]).min(d[2]) {
                self.near_plane_share(x, t, z)
                    .unwrap_or_else(|| shared_edge_share(r, edge_data, t, z, d))
            } else {
                shared_edge_share(r, edge_data, t, z, d)
            };
            for l in 0..3 {
                out[tri[l] as usize] += w[l];
            }
        }
        let total: f64 = out.iter().sum();
        let inv = 1.0 / total;
        for w in out.iter_mut() {
            *w *= inv;
        }
    }

    /// Triangle t's share when x is within |z| < τρ of its plane, outside it: the share at
    /// height ±τρ scaled by z/(±τρ). `None` when x is not in that zone.
    fn near_plane_share(&self, x: [f64; 3], t: usize, z: f64) -> Option<[f64; 3]> {
        let corners = self.rest.corners(t);
        let (_, dist2) = closest_on_triangle(x, corners);
        let rho = (dist2 - z * z).max(0.0).sqrt();
        let z0 = NEAR_PLANE * rho;
        if z.abs() >= z0 || z0.is_nan() {
            return None;
        }
        let n = self.rest.normals[t];
        let side = if z < 0.0 { -1.0 } else { 1.0 };
        let lift = side * z0 - z;
        let lifted = [x[0] + lift * n[0], x[1] + lift * n[1], x[2] + lift * n[2]];
        let w = triangle_share(lifted, corners, side * z0, self.rest.double_areas[t]);
        let f = z / (side * z0);
        Some(w.map(|w| w * f))
    }
}

/// Triangle t's share of the (unnormalised) weights from the per-edge data.
#[inline]
fn shared_edge_share(
    r: &RestTriangles,
    edge_data: &[f64],
    t: usize,
    z: f64,
    d: [f64; 3],
) -> [f64; 3] {
    let e = r.face_edges[t];
    let s = r.face_signs[t];
    let c = e.map(|e| {
        let k = 6 * e as usize;
        [edge_data[k], edge_data[k + 1], edge_data[k + 2]]
    });
    let mut m = [0.0; 3];
    for l in 0..3 {
        let k = 6 * e[l] as usize + 3;
        for q in 0..3 {
            m[q] += s[l] * edge_data[k + q];
        }
    }
    // cₗ₊₁ · uₗ = σₗ₊₁ det(u₀, u₁, u₂) = −σₗ₊₁ · 2·area·z / (d₀d₁d₂).
    let k = -1.0 / (r.double_areas[t] * z);
    [
        s[1] * dot(c[1], m) * d[1] * d[2] * k,
        s[2] * dot(c[2], m) * d[2] * d[0] * k,
        s[0] * dot(c[0], m) * d[0] * d[1] * k,
    ]
}

/// A triangle's share of the weights of x, computed from scratch (x at signed height `z`
/// over the plane of `p`, `double_area` = ‖(p₁ − p₀) × (p₂ − p₀)‖).
fn triangle_share(x: [f64; 3], p: [[f64; 3]; 3], z: f64, double_area: f64) -> [f64; 3] {
    let a = p.map(|p| sub(p, x));
    let d = a.map(|a| dot(a, a).sqrt());
    let u: [[f64; 3]; 3] = std::array::from_fn(|l| a[l].map(|c| c / d[l]));
    let c: [[f64; 3]; 3] = std::array::from_fn(|l| cross(u[l], u[(l + 1) % 3]));
    let mut m = [0.0; 3];
    for l in 0..3 {
        let s = dot(c[l], c[l]).sqrt();
        let f = 0.5 * s.atan2(dot(u[l], u[(l + 1) % 3])) / s;
        for q in 0..3 {
            m[q] += f * c[l][q];
        }
    }
    let k = -1.0 / (double_area * z);
    std::array::from_fn(|l| {
        let (l1, l2) = ((l + 1) % 3, (l + 2) % 3);
        dot(c[l1], m) * d[l1] * d[l2] * k
    })
}

impl Coordinates3 for MeanValue3 {
    fn len(&self) -> usize {
        self.rest.vertices.len()
    }

    /// # Panics
    /// If `out.len() != self.len()`.
    fn weights(&self, x: [f64; 3], out: &mut [f64]) {
        assert_eq!(out.len(), self.len(), "one weight per cage vertex");
        let need = 4 * self.rest.vertices.len() + 6 * self.rest.edges.len();
        with_scratch(need, |s| self.weights_with(x, out, s));
    }

    /// The deformed vertices themselves.
    ///
    /// # Panics
    /// If `deformed` does not have one position per cage vertex.
    fn basis(&self, deformed: &[[f64; 3]]) -> Vec<[f64; 3]> {
        assert_eq!(deformed.len(), self.len(), "one position per cage vertex");
        deformed.to_vec()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cage::triangle_cage::tests::{block, sphere, weights};

    /// The paper's pseudo-code (Fig. 4/5 of Ju et al.), term by term, as a reference.
    fn paper_weights(cage: &Cage3, x: [f64; 3]) -> Vec<f64> {
        let n = cage.vertices.len();
        let mut d = vec![0.0; n];
        let mut u = vec![[0.0; 3]; n];
        for (k, p) in cage.vertices.iter().enumerate() {
            let a = sub(*p, x);
            d[k] = dot(a, a).sqrt();
            u[k] = a.map(|c| c / d[k]);
        }
        let mut w = vec![0.0; n];
        let eps = 1e-12;
        for tri in &cage.triangles {
            let i = tri.map(|i| i as usize);
            let mut theta = [0.0; 3];
            for l in 0..3 {
                let e = sub(u[i[(l + 1) % 3]], u[i[(l + 2) % 3]]);
                theta[l] = 2.0 * (dot(e, e).sqrt() / 2.0).asin();
            }
            let h = (theta[0] + theta[1] + theta[2]) / 2.0;
            assert!(std::f64::consts::PI - h > eps, "not on a triangle");
            let mut c = [0.0; 3];
            let mut s = [0.0; 3];
            let det = dot(u[i[0]], cross(u[i[1]], u[i[2]]));
            for l in 0..3 {
                let (l1, l2) = ((l + 1) % 3, (l + 2) % 3);
                c[l] = 2.0 * h.sin() * (h - theta[l]).sin() / (theta[l1].sin() * theta[l2].sin())
                    - 1.0;
                s[l] = det.signum() * (1.0 - c[l] * c[l]).max(0.0).sqrt();
            }
            if s.iter().any(|s| s.abs() <= eps) {
                continue;
            }
            for l in 0..3 {
                let (l1, l2) = ((l + 1) % 3, (l + 2) % 3);
                w[i[l]] += (theta[l] - c[l1] * theta[l2] - c[l2] * theta[l1])
                    / (d[i[l]] * theta[l1].sin() * s[l2]);
            }
        }
        let total: f64 = w.iter().sum();
        w.iter().map(|w| w / total).collect()
    }

    fn reproduce(cage: &Cage3, w: &[f64]) -> [f64; 3] {
        let mut y = [0.0; 3];
        for (p, w) in cage.vertices.iter().zip(w) {
            for q in 0..3 {
                y[q] += w * p[q];
            }
        }
        y
    }

    fn max_diff(a: &[f64], b: &[f64]) -> f64 {
        a.iter()
            .zip(b)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn vector_form_matches_the_papers_pseudo_code() {
        for cage in [sphere(), block()] {
            let mvc = MeanValue3::new(&cage).unwrap();
            for x in [[0.11, 0.23, 0.37], [0.3, -0.2, 0.1], [2.5, 1.7, -3.1]] {
                let a = weights(&mvc, x);
                let b = paper_weights(&cage, x);
                assert!(max_diff(&a, &b) < 1e-12, "{x:?}: {}", max_diff(&a, &b));
            }
        }
    }

    #[test]
    fn reproduces_points_inside_and_outside() {
        for cage in [sphere(), block()] {
            let mvc = MeanValue3::new(&cage).unwrap();
            for x in [[0.11, 0.23, 0.37], [-0.3, 0.2, -0.1], [3.5, 1.7, -3.1]] {
                let w = weights(&mvc, x);
                assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-12);
                let y = reproduce(&cage, &w);
                for q in 0..3 {
                    assert!((y[q] - x[q]).abs() < 1e-9, "{x:?} -> {y:?}");
                }
            }
        }
    }

    #[test]
    fn vertices_edges_and_faces_get_their_linear_weights() {
        let cage = sphere();
        let mvc = MeanValue3::new(&cage).unwrap();
        // A vertex.
        let w = weights(&mvc, cage.vertices[5]);
        assert_eq!(w[5], 1.0);
        assert_eq!(w.iter().sum::<f64>(), 1.0);
        // A point on a triangle, and 10⁻¹⁰ off it: both its barycentric coordinates.
        for t in [0, 7, 61] {
            let tri = cage.triangles[t];
            let p = tri.map(|i| cage.vertices[i as usize]);
            let b = [0.2, 0.5, 0.3];
            let n = crate::cage::triangle_cage::RestTriangles::new(&cage)
                .unwrap()
                .normals[t];
            for off in [0.0, 1e-10, -1e-10] {
                let x: [f64; 3] = std::array::from_fn(|q| {
                    b[0] * p[0][q] + b[1] * p[1][q] + b[2] * p[2][q] + off * n[q]
                });
                let w = weights(&mvc, x);
                for l in 0..3 {
                    assert!((w[tri[l] as usize] - b[l]).abs() < 1e-9);
                }
                assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-12);
            }
            // The middle of an edge: half and half.
            let x: [f64; 3] = std::array::from_fn(|q| 0.5 * (p[0][q] + p[1][q]));
            let w = weights(&mvc, x);
            assert!((w[tri[0] as usize] - 0.5).abs() < 1e-12);
            assert!((w[tri[1] as usize] - 0.5).abs() < 1e-12);
        }
    }

    #[test]
    fn near_a_plane_outside_its_triangle_weights_are_continuous() {
        // Outside the block, through the plane z = 0.9 of its top.
        let cage = block();
        let mvc = MeanValue3::new(&cage).unwrap();
        let base = [2.0, 0.5, 0.9];
        let reference = weights(&mvc, base);
        let steps = [
            -1e-3, -1e-5, -1e-7, -1e-9, -1e-12, 0.0, 1e-12, 1e-9, 1e-7, 1e-5, 1e-3,
        ];
        for s in steps {
            let x = [base[0], base[1], base[2] + s];
            let w = weights(&mvc, x);
            assert!(w.iter().all(|w| w.is_finite()));
            let y = reproduce(&cage, &w);
            for q in 0..3 {
                assert!((y[q] - x[q]).abs() < 1e-9, "{s}: {x:?} -> {y:?}");
            }
            // Lipschitz: the weights move by about the step, not more.
            assert!(max_diff(&w, &reference) < 10.0 * s.abs() + 1e-12, "{s}");
        }
    }

    #[test]
    fn bad_cage_is_an_error() {
        let mut c = block();
        c.triangles[3][1] = 40;
        assert!(matches!(
            MeanValue3::new(&c).unwrap_err(),
            CageError::IndexOutOfRange {
                face: 3,
                index: 40,
                ..
            }
        ));
    }
}
