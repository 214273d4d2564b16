//! The image FFD tested the way the control-point warps are: a 16-bit image whose red and
//! green channels encode each pixel's own position is warped, so every output pixel shows
//! where it came from; that source s must satisfy F(s) = p for its pixel p (F the lattice's
//! forward map, evaluated independently of the warp's Newton inverse), at every pixel, within
//! the stated tolerance, with displacements of tens of pixels.

use morphkit::ffd::image_warp::{fold_count, warp_image};
use morphkit::ffd::{Basis, Ffd, Lattice, Sequence};
use morphkit::raster::{Image, Interpolation};

mod common;
use common::coordinate_image;

/// A degree-3 lattice over the middle of a 320 × 240 image whose inner control points move
/// by 40–90 px, moving the image's content by up to about 20 px (no fold: det J stays
/// positive, which the test checks).
fn strong_bulge(basis: Basis) -> Sequence {
    // B-splines move the content more per control point (local support): half the moves.
    let scale = if basis == Basis::BSpline { 0.5 } else { 1.0 };
    let mut lat =
        Lattice::rest_2d(basis, [40.0, 30.0], [[240.0, 0.0], [0.0, 180.0]], [3, 3]).unwrap();
    for (i, j, dx, dy) in [
        (1, 1, 60.0, 40.0),
        (2, 1, -50.0, 70.0),
        (2, 2, 90.0, -40.0),
        (1, 2, -40.0, -60.0),
    ] {
        let p = lat.index(i, j, 0);
        lat.control_points[p][0] += scale * dx;
        lat.control_points[p][1] += scale * dy;
    }
    Sequence::new(vec![Ffd::new(&lat).unwrap()])
}

/// The largest |F(s) − p| over the output pixels p whose decoded source s lies strictly
/// inside the image (where sampling does not clamp), and how many pixels moved by more than
/// `far` px (so the test cannot pass on a warp that barely moves anything).
fn worst_forward_error(seq: &Sequence, out: &Image<u16>, far: f64) -> (f64, usize) {
    let (w, h) = (out.width, out.height);
    let (mut worst, mut moved) = (0.0f64, 0);
    for y in 0..h {
        for x in 0..w {
            let px = out.pixel(x, y);
            let s = [f64::from(px[0]) / 16.0, f64::from(px[1]) / 16.0];
            if s[0] <= 0.5 || s[1] <= 0.5 || s[0] >= (w - 2) as f64 || s[1] >= (h - 2) as f64 {
                continue;
            }
            let f = seq.deform([s[0], s[1], 0.0]);
            worst = worst.max((f[0] - x as f64).hypot(f[1] - y as f64));
            moved += usize::from((s[0] - x as f64).hypot(s[1] - y as f64) > far);
        }
    }
    (worst, moved)
}

#[test]
fn every_pixel_comes_from_its_exact_preimage() {
    let (w, h) = (320, 240);
    let img = coordinate_image(w, h);
    for basis in [Basis::Bernstein, Basis::BSpline] {
        let seq = strong_bulge(basis);
        assert_eq!(
            fold_count(&seq, w, h, 2).0,
            0,
            "{basis:?}: the lattice folds"
        );
        for tolerance in [0.1, 0.02] {
            let (out, bound) =
                warp_image(&seq, &img, Interpolation::Bilinear, tolerance, false).unwrap();
            assert!(
                bound <= tolerance,
                "{basis:?}: measured {bound} > {tolerance}"
            );
            let (worst, moved) = worst_forward_error(&seq, &out, 8.0);
            eprintln!("{basis:?}, tolerance {tolerance}: worst |F(s) − p| = {worst:.3} px, {moved} pixels moved > 8 px");
            assert!(
                moved > 2000,
                "{basis:?}: only {moved} pixels moved by more than 8 px"
            );
            // The decoded position is rounded to 1/16 px per channel (1/32 px error) and the
            // grid interpolates within the tolerance; F stretches either by at most ~1.6 here.
            let allowed = 1.6 * (tolerance + 0.045);
            assert!(
                worst <= allowed,
                "{basis:?}, tolerance {tolerance}: |F(s) − p| up to {worst:.3} px (allowed {allowed:.3})"
            );
        }
    }
}
