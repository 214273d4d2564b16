//! Green coordinates of a closed triangle cage (Lipman, Levin & Cohen-Or, "Green
//! Coordinates", SIGGRAPH 2008).
//!
//! Green's third identity for the linear function f(ξ) = ξ inside the cage,
//! η = Σᵢ φᵢ(η) vᵢ + Σⱼ ψⱼ(η) n(tⱼ), gives one coordinate per vertex and one per triangle:
//!
//! φᵢ(η) = Σ_{tⱼ ∋ vᵢ} ∫_{tⱼ} Γᵢ(ξ) ∂G/∂n(ξ, η) dσ,   ψⱼ(η) = −∫_{tⱼ} G(ξ, η) dσ,
//!
//! with G(ξ, η) = −1/(4π‖ξ − η‖) and Γᵢ the linear hat function of vertex i. A deformed cage
//! maps η to Σ φᵢ vᵢ' + Σ ψⱼ sⱼ n(tⱼ'), with n(tⱼ') the unit outward normal of the deformed
//! triangle and sⱼ = √(‖u'‖²‖v‖² − 2(u'·v')(u·v) + ‖v'‖²‖u‖²) / (√8 · area(tⱼ)) (u, v the
//! edge vectors p₁ − p₀, p₂ − p₀ of tⱼ at rest, u', v' deformed), the paper's stretch
//! factor that makes the map commute with similarities (rotation, uniform scale,
//! translation) and quasi-conformal in general. [`Green3::basis`] returns the deformed
//! vertices followed by the sⱼ n(tⱼ').
//!
//! **Evaluation.** The paper's Algorithm 1 evaluates, per triangle, six planar integrals
//! (its `GCTriInt`, two acos, two atan and two log each). The same integrals in closed form
//! take, per triangle tⱼ with corners aₗ = pₗ − η (z = n · a₀ > 0 the height of η under
//! the plane, νₗ the in-plane outward unit normal of edge l):
//! - the solid angle Ω = 2 atan2(det(a₀, a₁, a₂), ‖a₀‖‖a₁‖‖a₂‖ + Σ (aₗ · aₗ₊₁)‖aₗ₊₂‖)
//!   (Van Oosterom & Strackee 1983), with Σ Ω = 4π over the cage;
//! - per edge (shared by its two triangles) Lₑ = ∫ₑ dξ/‖ξ − η‖ = ln((R_b + l_b)/(R_a + l_a)),
//!   R the distances to the ends and l their signed positions along the edge from the foot of
//!   η, evaluated without cancellation on each side of the foot;
//! - V = ∫ₜ (ξ − η)/‖ξ − η‖³ dσ = Ω n − Σₗ νₗ L_{eₗ} (the in-plane part by the divergence
//!   theorem), and φ's triangle share z∫Γₗ/r³ = V · (aₗ₊₁ × aₗ₊₂)/(2·area), which is the
//!   paper's (N·w)/(N·v) with its factor z cancelled;
//! - ∫ₜ dσ/‖ξ − η‖ = Σₗ (νₗ · aₗ) L_{eₗ} − z Ω, so ψⱼ = that / 4π.
//!
//! The unit tests check this against the paper's Algorithm 1 literally to 10⁻¹⁰. Cost per
//! point: V square roots, E logs, T atan2 and about 80 flops per triangle, no allocation.
//!
//! **Domain.** Green coordinates are defined *inside* the cage only: outside, the identity
//! no longer holds (Σφᵢ = 0 there, and the deformation is not the continuation of the inside
//! one). This type does not test inside-ness; the caller does. Points on a triangle get the
//! limit from inside (Ω = 2π on the triangle's own plane) and finite weights; on an edge the
//! log terms, whose factors vanish there, are dropped.
//!
//! ```
//! use morphkit::cage::green_3d::Green3;
//! use morphkit::cage::{Cage3, Coordinates3};
//! let cage = Cage3 {
//!     vertices: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
//!     triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
//! };
//! let gc = Green3::new(&cage).unwrap();
//! let mut w = vec![0.0; gc.len()];
//! let x = [0.1, 0.2, 0.3];
//! gc.weights(x, &mut w);
//! // At rest the basis reproduces the point.
//! let basis = gc.basis(&cage.vertices);
//! for c in 0..3 {
//!     let y: f64 = w.iter().zip(&basis).map(|(w, b)| w * b[c]).sum();
//!     assert!((y - x[c]).abs() < 1e-12);
//! }
//! ```

use super::triangle_cage::{with_scratch, RestTriangles};
use super::{Cage3, CageError, Coordinates3};
use crate::geom::vec3::{cross, dot, sub};
use std::f64::consts::PI;

/// Green coordinates of a rest [`Cage3`]: V vertex coordinates φ followed by T face
/// coordinates ψ. Defined inside the cage only (see the module docs).
#[derive(Clone, Debug)]
pub struct Green3 {
    rest: RestTriangles,
    /// Per triangle, the in-plane outward unit normals νₗ of its edges l = (pₗ, pₗ₊₁).
    edge_normals: Vec<[[f64; 3]; 3]>,
    /// Per edge, its unit direction a → b.
    edge_dirs: Vec<[f64; 3]>,
    /// Per triangle, (‖u‖², u·v, ‖v‖²) of its rest edge vectors u = p₁ − p₀, v = p₂ − p₀.
    rest_metric: Vec<[f64; 3]>,
}

impl Green3 {
    /// Checks the cage (as [`MeanValue3::new`](super::mean_value_3d::MeanValue3::new)) and
    /// precomputes its edges, normals and edge normals.
    pub fn new(cage: &Cage3) -> Result<Self, CageError> {
        let rest = RestTriangles::new(cage)?;
        let edge_dirs = rest
            .edges
            .iter()
            .map(|&[a, b]| {
                let e = sub(rest.vertices[b as usize], rest.vertices[a as usize]);
                let l = dot(e, e).sqrt();
                e.map(|c| c / l)
            })
            .collect();
        let mut edge_normals = Vec::with_capacity(rest.triangles.len());
        let mut rest_metric = Vec::with_capacity(rest.triangles.len());
        for t in 0..rest.triangles.len() {
            let p = rest.corners(t);
            let n = rest.normals[t];
            edge_normals.push(std::array::from_fn(|l| {
                let nu = cross(sub(p[(l + 1) % 3], p[l]), n);
                let len = dot(nu, nu).sqrt();
                nu.map(|c| c / len)
            }));
            let (u, v) = (sub(p[1], p[0]), sub(p[2], p[0]));
            rest_metric.push([dot(u, u), dot(u, v), dot(v, v)]);
        }
        Ok(Green3 {
            rest,
            edge_normals,
            edge_dirs,
            rest_metric,
        })
    }

    fn weights_with(&self, eta: [f64; 3], out: &mut [f64], scratch: &mut [f64]) {
        let r = &self.rest;
        let nv = r.vertices.len();
        let (ar, logs) = scratch.split_at_mut(4 * nv);
        for (k, p) in r.vertices.iter().enumerate() {
            let a = sub(*p, eta);
            ar[4 * k..4 * k + 4].copy_from_slice(&[a[0], a[1], a[2], dot(a, a).sqrt()]);
        }
        let vertex = |k: u32| -> ([f64; 3], f64) {
            let k = 4 * k as usize;
            ([ar[k], ar[k + 1], ar[k + 2]], ar[k + 3])
        };
        for (e, &[a, b]) in r.edges.iter().enumerate() {
            let ((pa, ra), (pb, rb)) = (vertex(a), vertex(b));
            logs[e] = edge_log(pa, ra, pb, rb, self.edge_dirs[e]);
        }
        let (phi, psi) = out.split_at_mut(nv);
        phi.fill(0.0);
        let inv_4pi = 0.25 / PI;
        for (t, psi) in psi.iter_mut().enumerate() {
            let tri = r.triangles[t];
            let [(a0, r0), (a1, r1), (a2, r2)] = tri.map(vertex);
            let n = r.normals[t];
            let z = dot(n, a0);
            let det = r.double_areas[t] * z;
            let den = r0 * r1 * r2 + dot(a0, a1) * r2 + dot(a0, a2) * r1 + dot(a1, a2) * r0;
            let omega = if det == 0.0 && den < 0.0 {
                2.0 * PI // on the triangle itself: the limit from inside
            } else {
                2.0 * det.atan2(den)
            };
            let e = r.face_edges[t];
            let l = e.map(|e| logs[e as usize]);
            let nu = &self.edge_normals[t];
            let mut v = n.map(|c| c * omega);
            for k in 0..3 {
                for q in 0..3 {
                    v[q] -= nu[k][q] * l[k];
                }
            }
            let f = inv_4pi / r.double_areas[t];
            phi[tri[0] as usize] += dot(v, cross(a1, a2)) * f;
            phi[tri[1] as usize] += dot(v, cross(a2, a0)) * f;
            phi[tri[2] as usize] += dot(v, cross(a0, a1)) * f;
            *psi = (dot(nu[0], a0) * l[0] + dot(nu[1], a1) * l[1] + dot(nu[2], a2) * l[2]
                - z * omega)
                * inv_4pi;
        }
    }

    /// The paper's stretch factor sⱼ of triangle `t` for the deformed edge vectors u', v'.
    fn stretch(&self, t: usize, u1: [f64; 3], v1: [f64; 3]) -> f64 {
        let [uu, uv, vv] = self.rest_metric[t];
        let s2 = dot(u1, u1) * vv - 2.0 * dot(u1, v1) * uv + dot(v1, v1) * uu;
        s2.max(0.0).sqrt() / (8f64.sqrt() * 0.5 * self.rest.double_areas[t])
    }
}

/// ∫ over the segment a → b of 1/‖ξ − η‖, with `pa`, `pb` the ends minus η, `ra`, `rb` their
/// lengths and `dir` the unit direction a → b. 0 when η lies on the segment (the callers'
/// factors of it vanish there).
fn edge_log(pa: [f64; 3], ra: f64, pb: [f64; 3], rb: f64, dir: [f64; 3]) -> f64 {
    let (la, lb) = (dot(pa, dir), dot(pb, dir));
    let value = if la >= 0.0 {
        ((rb + lb) / (ra + la)).ln()
    } else if lb <= 0.0 {
        ((ra - la) / (rb - lb)).ln()
    } else {
        // The foot of η lies inside the segment: R + l = ρ²/(R − l) at the start.
        let c = cross(pa, dir);
        let rho2 = dot(c, c);
        ((rb + lb) * (ra - la) / rho2).ln()
    };
    if value.is_finite() {
        value
    } else {
        0.0
    }
}

impl Coordinates3 for Green3 {
    /// V + T: the vertex coordinates, then the face coordinates.
    fn len(&self) -> usize {
        self.rest.vertices.len() + self.rest.triangles.len()
    }

    /// The coordinates (φ₀ … φ_{V−1}, ψ₀ … ψ_{T−1}) of `x`, which must be inside the cage
    /// (not checked).
    ///
    /// # Panics
    /// If `out.len() != self.len()`.
    fn weights(&self, x: [f64; 3], out: &mut [f64]) {
        assert_eq!(
            out.len(),
            self.len(),
            "one weight per cage vertex and triangle"
        );
        let need = 4 * self.rest.vertices.len() + self.rest.edges.len();
        with_scratch(need, |s| self.weights_with(x, out, s));
    }

    /// The deformed vertices, then sⱼ n(tⱼ') per triangle (0 for a deformed triangle of
    /// zero area).
    ///
    /// # Panics
    /// If `deformed` does not have one position per cage vertex.
    fn basis(&self, deformed: &[[f64; 3]]) -> Vec<[f64; 3]> {
        assert_eq!(
            deformed.len(),
            self.rest.vertices.len(),
            "one position per cage vertex"
        );
        let mut out = Vec::with_capacity(self.len());
        out.extend_from_slice(deformed);
        for (t, tri) in self.rest.triangles.iter().enumerate() {
            let p = tri.map(|i| deformed[i as usize]);
            let (u1, v1) = (sub(p[1], p[0]), sub(p[2], p[0]));
            let c = cross(u1, v1);
            let len = dot(c, c).sqrt();
            let s = self.stretch(t, u1, v1);
            out.push(if len > 0.0 {
                c.map(|c| c * s / len)
            } else {
                [0.0; 3]
            });
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cage::triangle_cage::tests::{block, sphere, weights};

    fn gc_tri_int(p: [f64; 3], v1: [f64; 3], v2: [f64; 3], eta: [f64; 3]) -> f64 {
        let norm = |a: [f64; 3]| dot(a, a).sqrt();
        let angle =
            |a: [f64; 3], b: [f64; 3]| (dot(a, b) / (norm(a) * norm(b))).clamp(-1.0, 1.0).acos();
        let alpha = angle(sub(v2, v1), sub(p, v1));
        let beta = angle(sub(v1, p), sub(v2, p));
        let lambda = dot(sub(p, v1), sub(p, v1)) * alpha.sin().powi(2);
        let c = dot(sub(p, eta), sub(p, eta));
        let integral = |theta: f64| {
            let (s, co) = (theta.sin(), theta.cos());
            -s.signum() / 2.0
                * (2.0 * c.sqrt() * (c.sqrt() * co / (lambda + s * s * c).sqrt()).atan()
                    + lambda.sqrt()
                        * (2.0 * lambda.sqrt() * s * s / (1.0 - co).powi(2)
                            * (1.0
                                - 2.0 * c * co
                                    / (c * (1.0 + co)
                                        + lambda
                                        + (lambda * lambda + lambda * c * s * s).sqrt())))
                        .ln())
        };
        -1.0 / (4.0 * PI)
            * (integral(PI - alpha) - integral(PI - alpha - beta) - c.sqrt() * beta).abs()
    }

    /// The paper's Algorithm 1, literally, as a reference.
    fn paper_weights(cage: &Cage3, eta: [f64; 3]) -> Vec<f64> {
        let nv = cage.vertices.len();
        let mut out = vec![0.0; nv + cage.triangles.len()];
        for (j, tri) in cage.triangles.iter().enumerate() {
            let v = tri.map(|i| sub(cage.vertices[i as usize], eta));
            let nn = cross(sub(v[1], v[0]), sub(v[2], v[0]));
            let n = nn.map(|c| c / dot(nn, nn).sqrt());
            let p = n.map(|c| c * dot(v[0], n));
            let mut s = [0.0; 3];
            let mut i1 = [0.0; 3];
            let mut i2 = [0.0; 3];
            let mut nl = [[0.0; 3]; 3];
            for l in 0..3 {
                let l1 = (l + 1) % 3;
                s[l] = dot(cross(sub(v[l], p), sub(v[l1], p)), n).signum();
                i1[l] = gc_tri_int(p, v[l], v[l1], [0.0; 3]);
                i2[l] = gc_tri_int([0.0; 3], v[l1], v[l], [0.0; 3]);
                let q = cross(v[l1], v[l]);
                nl[l] = q.map(|c| c / dot(q, q).sqrt());
            }
            let i = -(s[0] * i1[0] + s[1] * i1[1] + s[2] * i1[2]).abs();
            out[nv + j] = -i;
            let w: [f64; 3] = std::array::from_fn(|q| {
                n[q] * i + nl[0][q] * i2[0] + nl[1][q] * i2[1] + nl[2][q] * i2[2]
            });
            for l in 0..3 {
                let l1 = (l + 1) % 3;
                out[tri[l] as usize] += dot(nl[l1], w) / dot(nl[l1], v[l]);
            }
        }
        out
    }

    #[test]
    fn closed_forms_match_the_papers_algorithm() {
        for (cage, x) in [
            (sphere(), [0.11, 0.23, 0.37]),
            (sphere(), [-0.5, 0.1, 0.2]),
            (block(), [0.3, 0.4, 0.5]),
            (block(), [0.9, 0.1, 0.05]),
        ] {
            let gc = Green3::new(&cage).unwrap();
            let a = weights(&gc, x);
            let b = paper_weights(&cage, x);
            for (k, (a, b)) in a.iter().zip(&b).enumerate() {
                assert!((a - b).abs() < 1e-10, "{x:?} coordinate {k}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn reproduces_linear_functions_and_sums_to_one() {
        for cage in [sphere(), block()] {
            let gc = Green3::new(&cage).unwrap();
            let basis = gc.basis(&cage.vertices);
            for x in [[0.11, 0.23, 0.37], [0.5, 0.6, 0.45], [0.05, 0.02, 0.85]] {
                let w = weights(&gc, x);
                let nv = cage.vertices.len();
                assert!((w[..nv].iter().sum::<f64>() - 1.0).abs() < 1e-12);
                for q in 0..3 {
                    let y: f64 = w.iter().zip(&basis).map(|(w, b)| w * b[q]).sum();
                    assert!((y - x[q]).abs() < 1e-12, "{x:?}");
                }
            }
        }
    }

    #[test]
    fn face_coordinate_is_the_single_layer_potential() {
        // ψ of the block's first triangle against a midpoint-rule quadrature of ∫ 1/(4πr).
        let cage = block();
        let gc = Green3::new(&cage).unwrap();
        let x = [0.3, 0.4, 0.5];
        let psi = weights(&gc, x)[8];
        let p = cage.triangles[0].map(|i| cage.vertices[i as usize]);
        let (m, mut sum) = (400, 0.0);
        for i in 0..m {
            for j in 0..m - i {
                for (a, b) in [
                    (i as f64 + 1.0 / 3.0, j as f64 + 1.0 / 3.0),
                    (i as f64 + 2.0 / 3.0, j as f64 + 2.0 / 3.0),
                ] {
                    if a + b > m as f64 {
                        continue;
                    }
                    let (s, t) = (a / m as f64, b / m as f64);
                    let y: [f64; 3] = std::array::from_fn(|q| {
                        p[0][q] + s * (p[1][q] - p[0][q]) + t * (p[2][q] - p[0][q])
                    });
                    let d = sub(y, x);
                    sum += 1.0 / dot(d, d).sqrt();
                }
            }
        }
        let area = 0.5 * 1.2 * 0.9;
        let quad = sum * area / (m * m) as f64 / (4.0 * PI);
        assert!((psi - quad).abs() < 1e-5 * quad, "{psi} vs {quad}");
    }

    #[test]
    fn stretch_is_one_at_rest_and_the_scale_under_similarity() {
        let cage = sphere();
        let gc = Green3::new(&cage).unwrap();
        let nv = cage.vertices.len();
        let b = gc.basis(&cage.vertices);
        for (t, n) in b[nv..].iter().enumerate() {
            let s = dot(*n, *n).sqrt();
            assert!((s - 1.0).abs() < 1e-12, "triangle {t}: {s}");
        }
        let scaled: Vec<[f64; 3]> = cage.vertices.iter().map(|p| p.map(|c| 2.5 * c)).collect();
        for n in &gc.basis(&scaled)[nv..] {
            assert!((dot(*n, *n).sqrt() - 2.5).abs() < 1e-12);
        }
    }

    #[test]
    fn on_the_boundary_weights_are_finite() {
        let cage = block();
        let gc = Green3::new(&cage).unwrap();
        for x in [
            [0.5, 0.5, 0.0],
            [0.5, 0.0, 0.0],
            [0.0, 0.0, 0.0],
            [0.3, 0.2, 0.9],
        ] {
            assert!(weights(&gc, x).iter().all(|w| w.is_finite()), "{x:?}");
        }
    }
}
