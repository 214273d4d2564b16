//! A 2D free-form deformation applied to an image, by inverse mapping.
//!
//! The lattice moves points *forward*, X ↦ F(X); an image is warped *backward*: each output
//! pixel p takes the colour of the input at F⁻¹(p), so the output has no holes. F⁻¹(p) is
//! found by Newton's method, Xₖ₊₁ = Xₖ − J(Xₖ)⁻¹ (F(Xₖ) − p), started at p − (F(p) − p)
//! (exact to first order for small displacements) and halving steps that do not reduce the
//! residual; it stops when |F(X) − p| < 10⁻⁹ px (usually 2–4 iterations). Because even that
//! is O(lattice size) per evaluation, the inverse is evaluated on the refined grid of
//! [`warp_by_map`] and interpolated within a stated tolerance, with the warp module's
//! samplers.
//!
//! **Failure modes.** Where the deformation folds (det J ≤ 0) a pixel has several preimages
//! and Newton finds one of them; where the lattice moves its boundary, the map is
//! discontinuous and a pixel may have a preimage inside and itself outside (the inside one is
//! preferred when Newton finds it). [`fold_count`] tells whether the lattice folds over the
//! image.

use super::{FfdError, Sequence};
use crate::raster::refined_grid::warp_by_map;
use crate::raster::{Image, ImageView, Interpolation, Sample};

/// Newton iterations before giving up on a pixel (the best iterate is used).
const MAX_ITERATIONS: usize = 40;

/// F⁻¹(p) for a 2D sequence of lattices (see the module docs).
pub fn inverse(seq: &Sequence, p: [f64; 2]) -> [f64; 2] {
    let target = [p[0], p[1], 0.0];
    let f0 = seq.deform(target);
    let mut x = [2.0 * p[0] - f0[0], 2.0 * p[1] - f0[1], 0.0];
    let residual = |x: [f64; 3]| {
        let f = seq.deform(x);
        [f[0] - p[0], f[1] - p[1]]
    };
    let norm = |r: [f64; 2]| r[0].hypot(r[1]);
    let mut r = residual(x);
    let mut best = (norm(r), x);
    if norm([f0[0] - p[0], f0[1] - p[1]]) < best.0 {
        best = (norm([f0[0] - p[0], f0[1] - p[1]]), target);
    }
    for _ in 0..MAX_ITERATIONS {
        if best.0 < 1e-9 {
            break;
        }
        let j = seq.jacobian(x);
        let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        if det.abs() < 1e-300 || !det.is_finite() {
            break;
        }
        let step = [
            (j[1][1] * r[0] - j[0][1] * r[1]) / det,
            (-j[1][0] * r[0] + j[0][0] * r[1]) / det,
        ];
        let mut scale = 1.0;
        let mut improved = false;
        for _ in 0..20 {
            let cand = [x[0] - scale * step[0], x[1] - scale * step[1], 0.0];
            let rc = residual(cand);
            if norm(rc) < norm(r) {
                (x, r, improved) = (cand, rc, true);
                break;
            }
            scale *= 0.5;
        }
        if norm(r) < best.0 {
            best = (norm(r), x);
        }
        if !improved {
            break;
        }
    }
    [best.1[0], best.1[1]]
}

/// Warps `img` by the 2D lattices `seq` (the content at X moves to F(X)); returns the output
/// (same size and channels) and the largest interpolation deviation measured (pixels), which
/// is within `tolerance`. With `antialias`, pixels where the deformation shrinks the image are
/// supersampled over their footprint.
///
/// # Errors
/// A 3D lattice in the sequence, or an empty image.
pub fn warp_image<'v, T: Sample>(
    seq: &Sequence,
    img: impl Into<ImageView<'v, T>>,
    interpolation: Interpolation,
    tolerance: f64,
    antialias: bool,
) -> Result<(Image<T>, f64), FfdError> {
    let img = img.into();
    if let Some(i) = seq.stages.iter().position(|f| f.dim() != 2) {
        return Err(FfdError::Invalid(format!(
            "lattice {} is 3D; an image needs 2D lattices",
            i + 1
        )));
    }
    if img.width == 0 || img.height == 0 {
        return Err(FfdError::Invalid(format!(
            "the image is empty ({} × {})",
            img.width, img.height
        )));
    }
    let mut out = Image::new(img.width, img.height, img.channels);
    let deviation = warp_by_map(
        &|x, y| inverse(seq, [x, y]),
        img,
        &mut out,
        interpolation,
        tolerance,
        antialias,
    );
    Ok((out, deviation))
}

/// The number of points of a `step`-pixel grid over a `width` × `height` image where the
/// deformation folds (det J ≤ 0), and the smallest det J seen.
pub fn fold_count(seq: &Sequence, width: usize, height: usize, step: usize) -> (usize, f64) {
    let step = step.max(1);
    let mut folds = 0;
    let mut min = f64::INFINITY;
    for y in (0..height).step_by(step) {
        for x in (0..width).step_by(step) {
            let d = seq.jacobian_det([x as f64, y as f64, 0.0]);
            min = min.min(d);
            folds += usize::from(d <= 0.0);
        }
    }
    (folds, min)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ffd::{Basis, Ffd, Lattice};

    fn bulge() -> Sequence {
        let mut lat = Lattice::rest_2d(
            Basis::Bernstein,
            [8.0, 8.0],
            [[48.0, 0.0], [0.0, 48.0]],
            [3, 3],
        )
        .unwrap();
        for (i, j, dx, dy) in [(1, 1, 4.0, 3.0), (2, 1, -3.0, 5.0), (2, 2, 6.0, -2.0)] {
            let p = lat.index(i, j, 0);
            lat.control_points[p][0] += dx;
            lat.control_points[p][1] += dy;
        }
        Sequence::new(vec![Ffd::new(&lat).unwrap()])
    }

    #[test]
    fn inverse_inverts() {
        let seq = bulge();
        for p in [
            [20.0, 20.0],
            [30.5, 41.0],
            [8.0, 30.0],
            [2.0, 2.0],
            [55.0, 12.0],
        ] {
            let x = inverse(&seq, p);
            let f = seq.deform([x[0], x[1], 0.0]);
            assert!(
                (f[0] - p[0]).hypot(f[1] - p[1]) < 1e-8,
                "{p:?} → {x:?} → {f:?}"
            );
        }
    }

    #[test]
    fn image_warp_moves_content_forward() {
        // A single bright pixel at X moves to F(X).
        let seq = bulge();
        let mut img = Image::<u8>::new(64, 64, 1);
        let x = [30.0, 27.0];
        img.data[27 * 64 + 30] = 255;
        let (out, dev) = warp_image(&seq, &img, Interpolation::Bilinear, 0.05, false).unwrap();
        assert!(dev <= 0.05);
        let f = seq.deform([x[0], x[1], 0.0]);
        let (bx, by) = (0..64 * 64)
            .max_by_key(|&i| out.data[i])
            .map(|i| (i % 64, i / 64))
            .unwrap();
        assert!((bx as f64 - f[0]).abs() <= 1.0 && (by as f64 - f[1]).abs() <= 1.0);
        assert_eq!(fold_count(&seq, 64, 64, 4).0, 0);
    }
}
