//! The deformation of space by a lattice: X̂ = Σᵢⱼₖ Bᵢ(s) Bⱼ(t) Bₖ(u) P̂ᵢⱼₖ
//! (Sederberg & Parry 1986, eq. 2), for points in the lattice; points outside are unchanged.
//!
//! [`Ffd`] is the precomputed form of a [`Lattice`]: the local-coordinate matrix and the
//! control-point displacements. It evaluates the equivalent *displacement form*
//! X̂ = X + Σ wᵢⱼₖ (P̂ᵢⱼₖ − Pᵢⱼₖ), which equals the paper's formula inside the lattice (the
//! rest lattice reproduces X, linear precision of both bases) and is exactly the identity
//! for a lattice at rest, whatever the rounding.
//!
//! **Continuity across the boundary.** On a face of the lattice only the control points of
//! that face have non-zero weight (Bernstein and our B-splines both interpolate their end
//! points), so when they are unmoved the displacement is zero there and the map is continuous
//! with the identity outside. A point exactly on a face counts as inside.
//!
//! Cost per point: O((l+1)(m+1)(n+1)) for Bernstein, O(64) for B-splines; the batch kernels
//! in [`apply`](super::apply) are the fast path for many points.
//!
//! ```
//! use morphkit::ffd::{Basis, Ffd, Lattice};
//! let mut lat = Lattice::rest(Basis::Bernstein, [0.0; 3],
//!     [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], [2, 2, 2]).unwrap();
//! let centre = lat.index(1, 1, 1);
//! lat.control_points[centre][2] += 0.8;
//! let ffd = Ffd::new(&lat).unwrap();
//! let p = ffd.deform([0.5, 0.5, 0.5]);
//! assert!((p[2] - (0.5 + 0.8 * 0.125)).abs() < 1e-15); // B₁²(½)³ = 1/8
//! assert_eq!(ffd.deform([2.0, 0.0, 0.0]), [2.0, 0.0, 0.0]); // outside: unchanged
//! ```

use super::bernstein::{bernstein, bernstein_with_derivative};
use super::bspline::{bspline_weights, bspline_weights_with_derivative};
use super::lattice::{Basis, Lattice, MAX_DIVISIONS};
use super::FfdError;
use crate::geom::vec3::{cross, dot};

/// A lattice prepared for evaluation (see the module docs).
#[derive(Clone, Debug)]
pub struct Ffd {
    pub(crate) basis: Basis,
    pub(crate) dim: usize,
    pub(crate) origin: [f64; 3],
    /// Rows of ∂(s, t, u)/∂X.
    pub(crate) rows: [[f64; 3]; 3],
    pub(crate) divisions: [usize; 3],
    /// P̂ᵢⱼₖ − Pᵢⱼₖ in storage order.
    pub(crate) displacement: Vec<[f64; 3]>,
}

/// The non-zero basis weights along one axis: indices start … start + len − 1.
#[derive(Clone, Copy)]
pub(crate) struct AxisWeights {
    pub start: usize,
    pub len: usize,
    pub w: [f64; MAX_DIVISIONS + 1],
    pub dw: [f64; MAX_DIVISIONS + 1],
}

impl Ffd {
    /// Validates `lattice` and precomputes its map.
    pub fn new(lattice: &Lattice) -> Result<Ffd, FfdError> {
        lattice.validate()?;
        let [s, t, u] = lattice.axes;
        let (ts, su, st) = (cross(t, u), cross(s, u), cross(s, t));
        let rows = [
            ts.map(|v| v / dot(ts, s)),
            su.map(|v| v / dot(su, t)),
            st.map(|v| v / dot(st, u)),
        ];
        Ok(Ffd {
            basis: lattice.basis,
            dim: lattice.dim,
            origin: lattice.origin,
            rows,
            divisions: lattice.divisions,
            displacement: lattice.displacements(),
        })
    }

    /// 2 or 3.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The local coordinates (s, t, u) of X.
    pub fn local_coords(&self, x: [f64; 3]) -> [f64; 3] {
        let d = [
            x[0] - self.origin[0],
            x[1] - self.origin[1],
            x[2] - self.origin[2],
        ];
        self.rows.map(|r| dot(r, d))
    }

    /// Whether local coordinates (s, t, u) are in the lattice (faces included).
    pub fn contains(&self, stu: [f64; 3]) -> bool {
        stu.iter().all(|&c| (0.0..=1.0).contains(&c))
    }

    /// The deformed position of X (X itself outside the lattice).
    pub fn deform(&self, x: [f64; 3]) -> [f64; 3] {
        let stu = self.local_coords(x);
        if !self.contains(stu) {
            return x;
        }
        let w = self.weights(stu, false);
        let mut d = [0.0; 3];
        self.for_each_weight(&w, |index, weight, _| {
            let p = self.displacement[index];
            for c in 0..3 {
                d[c] += weight * p[c];
            }
        });
        [x[0] + d[0], x[1] + d[1], x[2] + d[2]]
    }

    /// The control points with non-zero weight at X and their weights
    /// (X̂ = X + Σ weight · displacement); empty outside the lattice.
    pub fn weights_at(&self, x: [f64; 3]) -> Vec<(usize, f64)> {
        let stu = self.local_coords(x);
        let mut out = Vec::new();
        if self.contains(stu) {
            let w = self.weights(stu, false);
            self.for_each_weight(&w, |index, weight, _| out.push((index, weight)));
        }
        out
    }

    /// The per-axis weights at local coordinates `stu` (and their derivatives when asked).
    pub(crate) fn weights(&self, stu: [f64; 3], derivative: bool) -> [AxisWeights; 3] {
        std::array::from_fn(|axis| self.axis_weights(axis, stu[axis], derivative))
    }

    fn axis_weights(&self, axis: usize, t: f64, derivative: bool) -> AxisWeights {
        let d = self.divisions[axis];
        let mut a = AxisWeights {
            start: 0,
            len: d + 1,
            w: [0.0; MAX_DIVISIONS + 1],
            dw: [0.0; MAX_DIVISIONS + 1],
        };
        if d == 0 {
            a.w[0] = 1.0;
            return a;
        }
        match self.basis {
            Basis::Bernstein if derivative => bernstein_with_derivative(d, t, &mut a.w, &mut a.dw),
            Basis::Bernstein => bernstein(d, t, &mut a.w),
            Basis::BSpline => {
                let (start, w, dw) = if derivative {
                    bspline_weights_with_derivative(d + 1, t)
                } else {
                    let (s, w) = bspline_weights(d + 1, t);
                    (s, w, [0.0; 4])
                };
                a.start = start;
                a.len = 4.min(d + 1);
                a.w[..4].copy_from_slice(&w);
                a.dw[..4].copy_from_slice(&dw);
            }
        }
        a
    }

    /// Calls `f(index, w, ∇w)` for every control point with a weight at these axis weights,
    /// where ∇w = (∂w/∂s, ∂w/∂t, ∂w/∂u) (zero unless the weights carry derivatives).
    pub(crate) fn for_each_weight(
        &self,
        w: &[AxisWeights; 3],
        mut f: impl FnMut(usize, f64, [f64; 3]),
    ) {
        let [_, cm, cn] = self.divisions.map(|d| d + 1);
        for a in 0..w[0].len {
            let i = w[0].start + a;
            for b in 0..w[1].len {
                let j = w[1].start + b;
                let (wij, dsij, dtij) = (
                    w[0].w[a] * w[1].w[b],
                    w[0].dw[a] * w[1].w[b],
                    w[0].w[a] * w[1].dw[b],
                );
                for c in 0..w[2].len {
                    let k = w[2].start + c;
                    let wk = w[2].w[c];
                    f(
                        (i * cm + j) * cn + k,
                        wij * wk,
                        [dsij * wk, dtij * wk, wij * w[2].dw[c]],
                    );
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn skew_lattice(basis: Basis, divisions: [usize; 3]) -> Lattice {
        Lattice::rest(
            basis,
            [1.0, -2.0, 0.5],
            [[3.0, 0.5, 0.0], [0.2, 2.0, 0.3], [0.1, -0.4, 1.5]],
            divisions,
        )
        .unwrap()
    }

    #[test]
    fn local_coordinates_of_the_corners() {
        let lat = skew_lattice(Basis::Bernstein, [2, 3, 1]);
        let ffd = Ffd::new(&lat).unwrap();
        for (i, j, k) in [(0, 0, 0), (2, 0, 0), (0, 3, 0), (2, 3, 1), (1, 2, 1)] {
            let stu = ffd.local_coords(lat.rest_point(i, j, k));
            let expect = [i as f64 / 2.0, j as f64 / 3.0, k as f64];
            for c in 0..3 {
                assert!((stu[c] - expect[c]).abs() < 1e-14, "{stu:?} {expect:?}");
            }
        }
    }

    #[test]
    fn the_paper_form_equals_the_displacement_form() {
        // Σ w P̂ (the paper) against X + Σ w (P̂ − P).
        for basis in [Basis::Bernstein, Basis::BSpline] {
            let mut lat = skew_lattice(basis, [3, 4, 2]);
            for (n, p) in lat.control_points.iter_mut().enumerate() {
                p[0] += (n as f64 * 0.37).sin() * 0.3;
                p[2] += (n as f64 * 0.11).cos() * 0.2;
            }
            let ffd = Ffd::new(&lat).unwrap();
            for x in [[2.0, -1.0, 1.0], [2.5, 0.0, 1.2], [1.3, -1.7, 0.7]] {
                let stu = ffd.local_coords(x);
                assert!(ffd.contains(stu));
                let mut paper = [0.0; 3];
                for (index, w) in ffd.weights_at(x) {
                    for c in 0..3 {
                        paper[c] += w * lat.control_points[index][c];
                    }
                }
                let ours = ffd.deform(x);
                for c in 0..3 {
                    assert!((paper[c] - ours[c]).abs() < 1e-12, "{basis:?}");
                }
            }
        }
    }

    #[test]
    fn boundary_points_are_inside() {
        let lat = skew_lattice(Basis::Bernstein, [1, 1, 1]);
        let ffd = Ffd::new(&lat).unwrap();
        assert!(ffd.contains([0.0, 1.0, 0.5]));
        assert!(!ffd.contains([0.0, 1.0 + 1e-12, 0.5]));
    }
}
