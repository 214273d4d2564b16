//! The lattice of control points: Sederberg & Parry's parallelepiped, in 2D or 3D.
//!
//! A lattice has an origin X₀, edge vectors S, T, U and divisions (l, m, n). At rest its
//! control points are Pᵢⱼₖ = X₀ + (i/l)S + (j/m)T + (k/n)U, i = 0 … l, j = 0 … m, k = 0 … n,
//! stored at index (i·(m+1) + j)·(n+1) + k. For the Bernstein basis (l, m, n) are the
//! degrees; for the B-spline basis the lattice has l + 1, m + 1, n + 1 control points per
//! axis (uniform cubic B-splines, [`bspline`](super::bspline)).
//!
//! A **2D** lattice (for images and point sets) is stored as a 3D one with U = (0, 0, 1),
//! n = 0 and every z zero, so the same code serves both.
//!
//! A point X has local coordinates (paper, eq. 1)
//! s = (T×U)·(X − X₀) / ((T×U)·S), t = (S×U)·(X − X₀) / ((S×U)·T),
//! u = (S×T)·(X − X₀) / ((S×T)·U), and lies in the lattice when 0 ≤ s, t, u ≤ 1 (a point
//! exactly on a face is inside).
//!
//! ```
//! use morphkit::ffd::{Basis, Lattice};
//! let mut lat = Lattice::rest(Basis::Bernstein, [0.0; 3],
//!     [[2.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 2.0]], [3, 3, 3]).unwrap();
//! assert_eq!(lat.control_points.len(), 64);
//! let p = lat.index(1, 2, 3);
//! lat.control_points[p][0] += 0.5;
//! lat.validate().unwrap();
//! ```

use super::FfdError;
use crate::ffd::bernstein;
use crate::geom::vec3::{det3, norm};

/// The basis functions of a lattice.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Basis {
    /// Bernstein polynomials of degree (l, m, n): every control point moves every point.
    Bernstein,
    /// Uniform cubic B-splines over (l + 1, m + 1, n + 1) control points: local control.
    BSpline,
}

impl Basis {
    /// The name used in lattice files: `bernstein` or `bspline`.
    pub fn name(self) -> &'static str {
        match self {
            Basis::Bernstein => "bernstein",
            Basis::BSpline => "bspline",
        }
    }
}

/// Highest Bernstein degree (and highest B-spline division count) per axis.
pub const MAX_DIVISIONS: usize = 64;
/// Most control points a lattice may have.
pub const MAX_CONTROL_POINTS: usize = 1 << 22;

/// A lattice of control points (see the module docs for the meaning of each field).
#[derive(Clone, Debug, PartialEq)]
pub struct Lattice {
    pub basis: Basis,
    /// 2 or 3.
    pub dim: usize,
    /// X₀.
    pub origin: [f64; 3],
    /// S, T, U. In 2D, U = (0, 0, 1).
    pub axes: [[f64; 3]; 3],
    /// (l, m, n); in 2D n = 0.
    pub divisions: [usize; 3],
    /// Pᵢⱼₖ at index (i·(m+1) + j)·(n+1) + k.
    pub control_points: Vec<[f64; 3]>,
}

impl Lattice {
    /// A 3D lattice at rest.
    pub fn rest(
        basis: Basis,
        origin: [f64; 3],
        axes: [[f64; 3]; 3],
        divisions: [usize; 3],
    ) -> Result<Lattice, FfdError> {
        Self::rest_dim(basis, 3, origin, axes, divisions)
    }

    /// A 2D lattice at rest: origin X₀ and edges S, T in the plane, divisions (l, m).
    pub fn rest_2d(
        basis: Basis,
        origin: [f64; 2],
        axes: [[f64; 2]; 2],
        divisions: [usize; 2],
    ) -> Result<Lattice, FfdError> {
        Self::rest_dim(
            basis,
            2,
            [origin[0], origin[1], 0.0],
            [
                [axes[0][0], axes[0][1], 0.0],
                [axes[1][0], axes[1][1], 0.0],
                [0.0, 0.0, 1.0],
            ],
            [divisions[0], divisions[1], 0],
        )
    }

    fn rest_dim(
        basis: Basis,
        dim: usize,
        origin: [f64; 3],
        axes: [[f64; 3]; 3],
        divisions: [usize; 3],
    ) -> Result<Lattice, FfdError> {
        let mut lattice = Lattice {
            basis,
            dim,
            origin,
            axes,
            divisions,
            control_points: Vec::new(),
        };
        lattice.check_shape()?;
        lattice.control_points = lattice.rest_points();
        lattice.validate()?;
        Ok(lattice)
    }

    /// An axis-aligned lattice around the box [min, max], grown by `margin` (a fraction of
    /// each side; a flat side gets `margin` of the largest side, or 1 if all are zero).
    pub fn around_box(
        basis: Basis,
        dim: usize,
        min: [f64; 3],
        max: [f64; 3],
        divisions: [usize; 3],
        margin: f64,
    ) -> Result<Lattice, FfdError> {
        if !(margin.is_finite() && margin >= 0.0) {
            return Err(FfdError::Invalid(format!(
                "margin {margin}; expected a non-negative fraction"
            )));
        }
        let largest = (0..dim).map(|c| max[c] - min[c]).fold(0.0, f64::max);
        let mut origin = [0.0; 3];
        let mut axes = [[0.0; 3]; 3];
        for c in 0..dim {
            let side = max[c] - min[c];
            let grow = if side > 0.0 {
                side * margin
            } else if largest > 0.0 {
                largest * margin.max(1e-3)
            } else {
                1.0
            };
            origin[c] = min[c] - grow;
            axes[c][c] = side + 2.0 * grow;
        }
        if dim == 2 {
            axes[2] = [0.0, 0.0, 1.0];
            return Self::rest_dim(basis, 2, origin, axes, [divisions[0], divisions[1], 0]);
        }
        Self::rest_dim(basis, 3, origin, axes, divisions)
    }

    /// Control points per axis: (l + 1, m + 1, n + 1).
    pub fn counts(&self) -> [usize; 3] {
        self.divisions.map(|d| d + 1)
    }

    /// The storage index of control point (i, j, k).
    pub fn index(&self, i: usize, j: usize, k: usize) -> usize {
        let [_, cm, cn] = self.counts();
        (i * cm + j) * cn + k
    }

    /// The rest position of control point (i, j, k): X₀ + (i/l)S + (j/m)T + (k/n)U.
    pub fn rest_point(&self, i: usize, j: usize, k: usize) -> [f64; 3] {
        let f = |q: usize, d: usize| if d == 0 { 0.0 } else { q as f64 / d as f64 };
        let (a, b, c) = (
            f(i, self.divisions[0]),
            f(j, self.divisions[1]),
            f(k, self.divisions[2]),
        );
        std::array::from_fn(|x| {
            self.origin[x] + a * self.axes[0][x] + b * self.axes[1][x] + c * self.axes[2][x]
        })
    }

    /// Every rest position, in storage order.
    pub fn rest_points(&self) -> Vec<[f64; 3]> {
        let [cl, cm, cn] = self.counts();
        let mut out = Vec::with_capacity(cl * cm * cn);
        for i in 0..cl {
            for j in 0..cm {
                for k in 0..cn {
                    out.push(self.rest_point(i, j, k));
                }
            }
        }
        out
    }

    /// Pᵢⱼₖ minus its rest position, in storage order.
    pub fn displacements(&self) -> Vec<[f64; 3]> {
        self.control_points
            .iter()
            .zip(self.rest_points())
            .map(|(p, r)| [p[0] - r[0], p[1] - r[1], p[2] - r[2]])
            .collect()
    }

    /// Whether no control point has moved.
    pub fn is_at_rest(&self) -> bool {
        self.displacements().iter().all(|d| *d == [0.0; 3])
    }

    fn check_shape(&self) -> Result<(), FfdError> {
        let bad = |m: String| Err(FfdError::Invalid(m));
        if self.dim != 2 && self.dim != 3 {
            return bad(format!("dimension {}; expected 2 or 3", self.dim));
        }
        let name = ["l", "m", "n"];
        for c in 0..self.dim {
            let d = self.divisions[c];
            if d == 0 || d > MAX_DIVISIONS {
                let what = match self.basis {
                    Basis::Bernstein => "degree",
                    Basis::BSpline => "divisions",
                };
                return bad(format!(
                    "{what} {} = {d}; expected 1 … {MAX_DIVISIONS}",
                    name[c]
                ));
            }
        }
        if self.dim == 2 && (self.divisions[2] != 0 || self.axes[2] != [0.0, 0.0, 1.0]) {
            return bad("a 2D lattice has n = 0 and U = (0, 0, 1)".into());
        }
        let total = self.counts().iter().product::<usize>();
        if total > MAX_CONTROL_POINTS {
            return bad(format!(
                "{total} control points; at most {MAX_CONTROL_POINTS} are supported"
            ));
        }
        for (v, what) in [
            (&self.origin, "origin"),
            (&self.axes[0], "axis S"),
            (&self.axes[1], "axis T"),
            (&self.axes[2], "axis U"),
        ] {
            if v.iter().any(|x| !x.is_finite()) {
                return bad(format!("{what} {v:?} is not finite"));
            }
        }
        let det = det3(self.axes);
        let scale: f64 = self.axes.iter().map(|a| norm(*a)).product();
        if det.abs() <= 1e-12 * scale || scale == 0.0 {
            return bad(format!(
                "the axes {:?} span no volume (they are zero or parallel)",
                &self.axes[..self.dim]
            ));
        }
        Ok(())
    }

    /// Checks the lattice: dimension, divisions, finite non-degenerate axes, the number of
    /// control points, and finite control points (z = 0 in 2D).
    pub fn validate(&self) -> Result<(), FfdError> {
        self.check_shape()?;
        let expected = self.counts().iter().product::<usize>();
        if self.control_points.len() != expected {
            return Err(FfdError::Invalid(format!(
                "{} control points; divisions {:?} need {expected}",
                self.control_points.len(),
                &self.divisions[..self.dim]
            )));
        }
        for (index, p) in self.control_points.iter().enumerate() {
            if p.iter().any(|x| !x.is_finite()) || (self.dim == 2 && p[2] != 0.0) {
                return Err(FfdError::Invalid(format!(
                    "control point {index} {:?} is not finite{}",
                    &p[..self.dim],
                    if self.dim == 2 {
                        " (or has z ≠ 0)"
                    } else {
                        ""
                    }
                )));
            }
        }
        Ok(())
    }

    /// The (i, j, k) of storage index `index`.
    pub fn ijk(&self, index: usize) -> [usize; 3] {
        let [_, cm, cn] = self.counts();
        [index / (cm * cn), index / cn % cm, index % cn]
    }

    /// The same deformation with the Bernstein degree of `axis` (0, 1, 2) raised by one.
    ///
    /// # Errors
    /// For a B-spline lattice (whose refinement is knot insertion, not degree elevation), an
    /// axis beyond the dimension, or a degree above [`MAX_DIVISIONS`].
    pub fn elevate(&self, axis: usize) -> Result<Lattice, FfdError> {
        if self.basis != Basis::Bernstein || axis >= self.dim {
            return Err(FfdError::Invalid(format!(
                "degree elevation needs a Bernstein lattice and an axis below {}",
                self.dim
            )));
        }
        let mut divisions = self.divisions;
        divisions[axis] += 1;
        let mut out = Self::rest_dim(self.basis, self.dim, self.origin, self.axes, divisions)?;
        // Elevate the displacement field (the rest lattice elevates to the rest lattice).
        let d = self.displacements();
        let [cl, cm, cn] = self.counts();
        let stride = [cm * cn, cn, 1];
        let lines: Vec<usize> = (0..d.len()).filter(|&p| self.ijk(p)[axis] == 0).collect();
        let new_counts = out.counts();
        let new_stride = [new_counts[1] * new_counts[2], new_counts[2], 1];
        let len = [cl, cm, cn][axis];
        for start in lines {
            let [i, j, k] = self.ijk(start);
            let line: Vec<[f64; 3]> = (0..len).map(|q| d[start + q * stride[axis]]).collect();
            let new_start = i * new_stride[0] + j * new_stride[1] + k * new_stride[2];
            for (q, v) in bernstein::elevate(&line).into_iter().enumerate() {
                let p = &mut out.control_points[new_start + q * new_stride[axis]];
                for c in 0..3 {
                    p[c] += v[c];
                }
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit() -> [[f64; 3]; 3] {
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    }

    #[test]
    fn rest_points_and_indexing() {
        let lat = Lattice::rest(Basis::Bernstein, [1.0, 2.0, 3.0], unit(), [2, 3, 4]).unwrap();
        assert_eq!(lat.control_points.len(), 3 * 4 * 5);
        let p = lat.index(2, 1, 3);
        assert_eq!(lat.ijk(p), [2, 1, 3]);
        assert_eq!(lat.control_points[p], [2.0, 2.0 + 1.0 / 3.0, 3.75]);
        assert!(lat.is_at_rest());
    }

    #[test]
    fn bad_lattices_are_rejected() {
        let e = Lattice::rest(Basis::Bernstein, [0.0; 3], unit(), [0, 3, 3]).unwrap_err();
        assert!(e.to_string().contains("degree l = 0"), "{e}");
        let mut flat = unit();
        flat[2] = [1.0, 1.0, 0.0];
        let e = Lattice::rest(Basis::Bernstein, [0.0; 3], flat, [1, 1, 1]).unwrap_err();
        assert!(e.to_string().contains("span no volume"), "{e}");
        let mut lat = Lattice::rest(Basis::BSpline, [0.0; 3], unit(), [4, 4, 4]).unwrap();
        lat.control_points.pop();
        assert!(lat.validate().unwrap_err().to_string().contains("need 125"));
        let e = Lattice::rest(Basis::Bernstein, [0.0; 3], unit(), [1000, 1000, 1000]);
        assert!(e.is_err());
    }

    #[test]
    fn around_box_grows_by_margin_and_handles_flat_boxes() {
        let lat = Lattice::around_box(
            Basis::Bernstein,
            3,
            [0.0, 0.0, 5.0],
            [10.0, 20.0, 5.0],
            [2, 2, 2],
            0.1,
        )
        .unwrap();
        assert_eq!(lat.origin, [-1.0, -2.0, 5.0 - 2.0]);
        assert_eq!(lat.axes[0], [12.0, 0.0, 0.0]);
        assert_eq!(lat.axes[2], [0.0, 0.0, 4.0]);
        let lat2 =
            Lattice::around_box(Basis::BSpline, 2, [0.0; 3], [4.0, 2.0, 0.0], [5, 3, 9], 0.0)
                .unwrap();
        assert_eq!(lat2.divisions, [5, 3, 0]);
        assert_eq!(lat2.control_points.len(), 24);
    }
}
