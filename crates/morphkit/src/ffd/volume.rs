//! Volume-preserving free-form deformation: change a lattice as little as possible so that
//! a closed mesh keeps its enclosed volume (Sederberg & Parry §4 discuss volume change
//! through det J; this is the discrete, whole-mesh version, in the spirit of Hirota et al.'s
//! "Fast volume-preserving free-form deformation using multi-level optimization", 1999).
//!
//! # Algorithm
//! The enclosed volume of the deformed mesh, V = ⅙ Σ_triangles X̂ₐ · (X̂_b × X̂_c), is a cubic
//! polynomial in the control-point displacements D, because each X̂ is linear in D. Its
//! gradient is ∂V/∂Dₚ = Σᵥ wₚ(Xᵥ) ∂V/∂X̂ᵥ, with ∂V/∂X̂ᵥ = ⅙ Σ_{triangles ∋ v} (the cross
//! product of the other two corners, in order). Newton's method on the single constraint
//! V(D) = V₀ along the gradient, D ← D − (V − V₀) g / ‖g‖², is the minimal-norm correction at
//! each step; it converges quadratically and stops when |V − V₀| ≤ `tolerance`·|V₀| (a few
//! iterations). Each iteration costs one deformation of the mesh and one pass over its
//! triangles and weights.
//!
//! **Failure modes.** A mesh whose vertices are all outside the lattice cannot be changed
//! (error); a correction so large that the lattice folds is not prevented.

use super::{Ffd, FfdError, Lattice};
use crate::mesh::volume::triangles_volume;

/// The outcome of [`preserve_volume`].
#[derive(Clone, Debug)]
pub struct VolumePreserved {
    pub lattice: Lattice,
    /// The volume asked for.
    pub target: f64,
    /// The volume with the lattice as given.
    pub before: f64,
    /// The volume with the corrected lattice.
    pub after: f64,
    pub iterations: usize,
}

/// Adjusts `lattice` minimally so that the mesh (`positions` as they enter the lattice, and
/// `triangles`) encloses `target` volume after the deformation, to within `tolerance`
/// (relative, e.g. 1e-4). `target` is usually the volume of the undeformed mesh
/// ([`signed_volume`](crate::mesh::volume::signed_volume)).
///
/// # Errors
/// The mesh encloses no volume, no vertex is inside the lattice, or Newton's method does not
/// reach the tolerance in 50 iterations.
pub fn preserve_volume(
    lattice: &Lattice,
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    target: f64,
    tolerance: f64,
) -> Result<VolumePreserved, FfdError> {
    if !(target.abs() > 0.0 && target.is_finite()) {
        return Err(FfdError::Invalid(format!(
            "the mesh encloses no volume ({target}); volume preservation needs a closed mesh"
        )));
    }
    let mut out = lattice.clone();
    let mut before = f64::NAN;
    for iteration in 0..50 {
        let ffd = Ffd::new(&out)?;
        let mut deformed = positions.to_vec();
        ffd.deform_points(&mut deformed);
        let v = triangles_volume(&deformed, triangles.iter().copied());
        if iteration == 0 {
            before = v;
        }
        if (v - target).abs() <= tolerance * target.abs() {
            return Ok(VolumePreserved {
                lattice: out,
                target,
                before,
                after: v,
                iterations: iteration,
            });
        }
        // ∂V/∂X̂ᵥ, then chained through the weights to the control points.
        let mut dv = vec![[0.0f64; 3]; positions.len()];
        for t in triangles {
            let [a, b, c] = t.map(|i| deformed[i as usize]);
            for (v, [p, q]) in [(t[0], [b, c]), (t[1], [c, a]), (t[2], [a, b])] {
                let g = &mut dv[v as usize];
                g[0] += (p[1] * q[2] - p[2] * q[1]) / 6.0;
                g[1] += (p[2] * q[0] - p[0] * q[2]) / 6.0;
                g[2] += (p[0] * q[1] - p[1] * q[0]) / 6.0;
            }
        }
        let mut grad = vec![[0.0f64; 3]; out.control_points.len()];
        for (x, g) in positions.iter().zip(&dv) {
            for (p, w) in ffd.weights_at(*x) {
                for c in 0..3 {
                    grad[p][c] += w * g[c];
                }
            }
        }
        let norm2: f64 = grad.iter().flatten().map(|g| g * g).sum();
        if norm2 == 0.0 {
            return Err(FfdError::Invalid(
                "no mesh vertex is inside the lattice, so the lattice cannot change the volume"
                    .into(),
            ));
        }
        let step = (v - target) / norm2;
        for (p, g) in out.control_points.iter_mut().zip(&grad) {
            for c in 0..out.dim {
                p[c] -= step * g[c];
            }
        }
    }
    Err(FfdError::Invalid(format!(
        "volume preservation did not converge to {tolerance} in 50 iterations"
    )))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ffd::Basis;

    /// An octahedron-based closed mesh (outward, counter-clockwise).
    fn octahedron() -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        let m = crate::mesh::primitives::octahedron([1.0; 3], 0.5).unwrap();
        let t = m.triangles().collect();
        (m.positions, t)
    }

    #[test]
    fn volume_of_the_octahedron() {
        let (p, t) = octahedron();
        // 4/3 r³ with r = 0.5.
        let v = triangles_volume(&p, t.iter().copied());
        assert!((v - 4.0 / 3.0 * 0.125).abs() < 1e-15);
    }

    #[test]
    fn a_stretch_is_corrected_to_the_original_volume() {
        let (p, t) = octahedron();
        let mut lat = Lattice::rest(
            Basis::Bernstein,
            [0.0; 3],
            [[2.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 2.0]],
            [3, 3, 3],
        )
        .unwrap();
        for i in 0..4 {
            for j in 0..4 {
                for k in 1..3 {
                    let q = lat.index(i, j, k);
                    lat.control_points[q][2] += (k as f64 - 1.5) * 0.6;
                }
            }
        }
        let v0 = triangles_volume(&p, t.iter().copied());
        let r = preserve_volume(&lat, &p, &t, v0, 1e-6).unwrap();
        assert!(
            (r.before - r.target).abs() > 0.1 * r.target,
            "the edit changes volume"
        );
        assert!((r.after - r.target).abs() <= 1e-6 * r.target);
        assert!(r.iterations >= 1);
    }
}
