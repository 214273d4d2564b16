//! The piecewise affine warp against its definition: identity when source = destination,
//! control points mapped exactly, and every pixel equal to a high-precision reference
//! (per-pixel source position in f64 by point location and barycentric coordinates).

use morphkit::geom::{orient2d, Point2};
use morphkit::random::{self as samples, Rng};
use morphkit::raster::sample::sample;
use morphkit::raster::{Image, Interpolation};
use morphkit::warp::{ControlPoints, Outside, PiecewiseAffine};
use proptest::prelude::*;
mod common;
use common::coordinate_image;

/// A smooth test pattern (gradients and low-frequency waves), RGB.
fn pattern(w: usize, h: usize) -> Image<u8> {
    let mut img = Image::<u8>::new(w, h, 3);
    for y in 0..h {
        for x in 0..w {
            let (fx, fy) = (x as f64 / w as f64, y as f64 / h as f64);
            let px = &mut img.data[(y * w + x) * 3..(y * w + x) * 3 + 3];
            px[0] = (255.0 * fx) as u8;
            px[1] = (127.5 + 127.0 * (6.0 * fx + 4.0 * fy).sin()) as u8;
            px[2] = (255.0 * fy) as u8;
        }
    }
    img
}

fn random_pairs(
    n: usize,
    w: usize,
    h: usize,
    move_by: f64,
    seed: u64,
) -> (Vec<Point2>, Vec<Point2>) {
    let mut r = Rng::new(seed);
    let src: Vec<Point2> = (0..n)
        .map(|_| {
            Point2::new(
                4.0 + r.uniform() * (w as f64 - 8.0),
                4.0 + r.uniform() * (h as f64 - 8.0),
            )
        })
        .collect();
    let dst = src
        .iter()
        .map(|p| {
            Point2::new(
                p.x + move_by * (r.uniform() - 0.5),
                p.y + move_by * (r.uniform() - 0.5),
            )
        })
        .collect();
    (src, dst)
}

#[test]
fn identity_when_source_equals_destination() {
    let img = pattern(97, 61);
    let pts = samples::uniform(30, 5, 60.0);
    for interp in [
        Interpolation::Nearest,
        Interpolation::Bilinear,
        Interpolation::Bicubic,
    ] {
        let cp = ControlPoints::new(&pts, &pts, 97, 61, Outside::Anchor, 3).unwrap();
        let out = PiecewiseAffine::new(cp).unwrap().warp(&img, interp, false);
        assert_eq!(out, img, "{interp:?}");
    }
}

#[test]
fn every_pixel_matches_the_f64_reference() {
    let (w, h) = (160, 120);
    let img = pattern(w, h);
    let (src, dst) = random_pairs(40, w, h, 12.0, 9);
    let cp = ControlPoints::new(&src, &dst, w, h, Outside::Anchor, 3).unwrap();
    let warp = PiecewiseAffine::new(cp).unwrap();
    let out = warp.warp(&img, Interpolation::Bilinear, false);
    let mut value = [0.0f32; 4];
    let mut worst = 0.0f32;
    for y in 0..h {
        for x in 0..w {
            let s = warp
                .source_of(Point2::new(x as f64, y as f64))
                .expect("anchors cover the image");
            sample(
                &img,
                s.x as f32,
                s.y as f32,
                Interpolation::Bilinear,
                &mut value,
            );
            for (o, v) in out.pixel(x, y).iter().zip(&value) {
                worst = worst.max((f32::from(*o) - v).abs());
            }
        }
    }
    assert!(
        worst <= 2.0,
        "largest difference from the reference: {worst} levels"
    );
}

#[test]
fn transparent_outside_the_hull_and_opaque_inside() {
    let (w, h) = (80, 60);
    let img = pattern(w, h);
    let src = vec![
        Point2::new(20.0, 15.0),
        Point2::new(60.0, 12.0),
        Point2::new(40.0, 50.0),
        Point2::new(35.0, 30.0),
    ];
    let dst = vec![
        Point2::new(22.0, 14.0),
        Point2::new(58.0, 15.0),
        Point2::new(41.0, 48.0),
        Point2::new(37.0, 29.0),
    ];
    let cp = ControlPoints::new(&src, &dst, w, h, Outside::Transparent, 3).unwrap();
    let warp = PiecewiseAffine::new(cp).unwrap();
    let out = warp.warp(&img, Interpolation::Bilinear, true);
    assert_eq!(out.channels, 4);
    let hull = &warp.triangulation.hull;
    for y in 0..h {
        for x in 0..w {
            let p = Point2::new(x as f64, y as f64);
            let sides: Vec<f64> = (0..hull.len())
                .map(|i| {
                    orient2d(
                        dst[hull[i] as usize],
                        dst[hull[(i + 1) % hull.len()] as usize],
                        p,
                    )
                })
                .collect();
            let alpha = out.pixel(x, y)[3];
            if sides.iter().all(|&s| s > 1.0) {
                assert_eq!(alpha, 255, "inside at ({x}, {y})");
            } else if sides.iter().any(|&s| s < -1.0) {
                assert_eq!(out.pixel(x, y), &[0, 0, 0, 0], "outside at ({x}, {y})");
            }
        }
    }
}

#[test]
fn fold_overs_are_reported() {
    // Swap two source points: the triangles between them flip.
    let src = vec![
        Point2::new(10.0, 10.0),
        Point2::new(30.0, 10.0),
        Point2::new(20.0, 30.0),
    ];
    let dst = vec![
        Point2::new(30.0, 10.0),
        Point2::new(10.0, 10.0),
        Point2::new(20.0, 30.0),
    ];
    let cp = ControlPoints::new(&src, &dst, 40, 40, Outside::Transparent, 3).unwrap();
    let warp = PiecewiseAffine::new(cp).unwrap();
    assert!(warp
        .warnings()
        .iter()
        .any(|w| matches!(w, morphkit::warp::WarpWarning::FoldOver { .. })));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// The map takes every destination control point exactly to its source point.
    #[test]
    fn control_points_map_exactly(n in 3usize..40, seed in any::<u64>(), move_by in 0.0f64..30.0) {
        let (src, dst) = random_pairs(n, 200, 150, move_by, seed);
        // Only repeated destination points are rejected (points outside the image are
        // warnings), and random f64 points do not repeat: construction always succeeds.
        let cp = ControlPoints::new(&src, &dst, 200, 150, Outside::Anchor, 3).unwrap();
        let warp = PiecewiseAffine::new(cp).unwrap();
        for (s, d) in src.iter().zip(&dst) {
            let m = warp.source_of(*d).unwrap();
            prop_assert!((m.x - s.x).abs() < 1e-9 && (m.y - s.y).abs() < 1e-9, "{d:?} → {m:?}, expected {s:?}");
        }
    }
}

/// The largest distance between where each pixel of a warped [`coordinate_image`] came from
/// (its red and green channels / 16) and the exact source position `exact` gives, over the
/// pixels whose exact source is inside the image (elsewhere sampling clamps).
fn worst_position_error(out: &Image<u16>, exact: impl Fn(Point2) -> Option<Point2>) -> f64 {
    let (w, h) = (out.width, out.height);
    let mut worst = 0.0f64;
    for y in 0..h {
        for x in 0..w {
            let Some(e) = exact(Point2::new(x as f64, y as f64)) else {
                continue;
            };
            if e.x < 0.0 || e.y < 0.0 || e.x > (w - 1) as f64 || e.y > (h - 1) as f64 {
                continue;
            }
            let px = out.pixel(x, y);
            let got = Point2::new(f64::from(px[0]) / 16.0, f64::from(px[1]) / 16.0);
            worst = worst.max(got.distance_squared(e).sqrt());
        }
    }
    worst
}

mod thin_plate_spline {
    use super::*;
    use morphkit::warp::ThinPlateSpline;

    #[test]
    fn exact_at_control_points_and_identity_without_motion() {
        let (src, dst) = random_pairs(30, 200, 150, 20.0, 4);
        let cp = ControlPoints::new(&src, &dst, 200, 150, Outside::Transparent, 3).unwrap();
        let tps = ThinPlateSpline::new(&cp, 0.0).unwrap();
        for (s, d) in src.iter().zip(&dst) {
            let m = tps.source_of(*d);
            assert!(
                (m.x - s.x).abs() < 1e-6 && (m.y - s.y).abs() < 1e-6,
                "{d:?} → {m:?}, expected {s:?}"
            );
        }
        let img = pattern(97, 61);
        let cp = ControlPoints::new(&src[..10], &src[..10], 97, 61, Outside::Anchor, 3).unwrap();
        let (out, bound) =
            ThinPlateSpline::new(&cp, 0.0)
                .unwrap()
                .warp(&img, Interpolation::Bilinear, 0.05);
        assert_eq!(out, img);
        assert!(bound < 1e-9, "no motion, no deviation: {bound}");
    }

    #[test]
    fn every_pixel_within_the_tolerance_of_the_exact_spline() {
        let (w, h) = (300, 220);
        let img = coordinate_image(w, h);
        let (src, dst) = random_pairs(25, w, h, 30.0, 11);
        let cp = ControlPoints::new(&src, &dst, w, h, Outside::Anchor, 3).unwrap();
        let tps = ThinPlateSpline::new(&cp, 0.0).unwrap();
        for tolerance in [0.1, 0.02] {
            let (out, bound) = tps.warp(&img, Interpolation::Bilinear, tolerance);
            assert!(
                bound <= tolerance,
                "measured deviation {bound} > tolerance {tolerance}"
            );
            let worst = worst_position_error(&out, |p| Some(tps.source_of(p)));
            // Sample rounding: 1/32 px per channel in 16-bit, 1/4096 px position quantisation.
            assert!(
                worst <= tolerance + 0.04,
                "tolerance {tolerance}: deviation {worst} px (measured {bound})"
            );
        }
    }

    #[test]
    fn two_thousand_control_points() {
        let (src, dst) = random_pairs(2000, 1000, 1000, 4.0, 5);
        let cp = ControlPoints::new(&src, &dst, 1000, 1000, Outside::Transparent, 3).unwrap();
        let tps = ThinPlateSpline::new(&cp, 0.0).unwrap();
        for (s, d) in src.iter().zip(&dst).step_by(97) {
            let m = tps.source_of(*d);
            assert!(
                (m.x - s.x).abs() < 1e-5 && (m.y - s.y).abs() < 1e-5,
                "{d:?} → {m:?}, expected {s:?}"
            );
        }
    }

    #[test]
    fn collinear_destinations_are_an_error() {
        let line: Vec<Point2> = (0..5)
            .map(|i| Point2::new(i as f64, 2.0 * i as f64))
            .collect();
        let cp = ControlPoints::new(&line, &line, 20, 20, Outside::Transparent, 3).unwrap();
        assert!(ThinPlateSpline::new(&cp, 0.0).is_err());
    }
}

#[test]
fn piecewise_affine_positions_match_the_definition() {
    let (w, h) = (200, 160);
    let img = coordinate_image(w, h);
    let (src, dst) = random_pairs(30, w, h, 20.0, 13);
    let cp = ControlPoints::new(&src, &dst, w, h, Outside::Anchor, 3).unwrap();
    let warp = PiecewiseAffine::new(cp).unwrap();
    let out = warp.warp(&img, Interpolation::Bilinear, false);
    let worst = worst_position_error(&out, |p| warp.source_of(p));
    assert!(
        worst <= 0.05,
        "largest deviation from the f64 definition: {worst} px"
    );
}

#[test]
fn moving_least_squares_within_the_tolerance_of_the_exact_map() {
    use morphkit::warp::{MlsKind, MovingLeastSquares};
    let (w, h) = (240, 180);
    let img = coordinate_image(w, h);
    let (src, dst) = random_pairs(20, w, h, 25.0, 21);
    let cp = ControlPoints::new(&src, &dst, w, h, Outside::Anchor, 3).unwrap();
    for kind in [MlsKind::Affine, MlsKind::Similarity, MlsKind::Rigid] {
        let mls = MovingLeastSquares::new(&cp, kind).unwrap();
        for (s, d) in src.iter().zip(&dst) {
            assert!(
                mls.source_of(*d).distance_squared(*s) < 1e-12,
                "{kind:?} interpolates"
            );
        }
        let (out, measured) = mls.warp(&img, Interpolation::Bilinear, 0.05);
        assert!(measured <= 0.05);
        let worst = worst_position_error(&out, |p| Some(mls.source_of(p)));
        assert!(worst <= 0.05 + 0.04, "{kind:?}: deviation {worst} px");
    }
}

/// OpenCV's remap stops at 32,767 px a side; morphkit has no such limit.
#[test]
fn a_40000_pixel_wide_image_warps() {
    let (w, h) = (40_000, 600);
    let mut img = Image::<u8>::new(w, h, 1);
    img.data
        .iter_mut()
        .enumerate()
        .for_each(|(i, v)| *v = ((i % w) / 157) as u8);
    let src = vec![
        Point2::new(5_000.0, 300.0),
        Point2::new(20_000.0, 200.0),
        Point2::new(35_000.0, 400.0),
    ];
    let dst = vec![
        Point2::new(5_100.0, 310.0),
        Point2::new(20_000.0, 220.0),
        Point2::new(34_900.0, 390.0),
    ];
    let cp = ControlPoints::new(&src, &dst, w, h, Outside::Anchor, 3).unwrap();
    let warp = PiecewiseAffine::new(cp).unwrap();
    let out = warp.warp(&img, Interpolation::Nearest, false);
    for (s, d) in src.iter().zip(&dst) {
        assert_eq!(
            out.pixel(d.x as usize, d.y as usize),
            img.pixel(s.x as usize, s.y as usize)
        );
    }
    // The frame stays in place.
    assert_eq!(out.pixel(w - 1, h - 1), img.pixel(w - 1, h - 1));
}

/// A one-pixel grey checkerboard, 0 and 255.
fn checkerboard(w: usize, h: usize) -> Image<u8> {
    let mut img = Image::<u8>::new(w, h, 1);
    img.data.iter_mut().enumerate().for_each(|(i, v)| {
        *v = if (i % w + i / w).is_multiple_of(2) {
            0
        } else {
            255
        }
    });
    img
}

/// The mean distance from mid-grey inside the shrunk copy (pixels 4–59): about 127 where
/// point sampling aliases, near 0 where each footprint is averaged.
fn spread(out: &Image<u8>) -> f64 {
    let inner: Vec<f64> = (4..60)
        .flat_map(|y| (4..60).map(move |x| (x, y)))
        .map(|(x, y)| f64::from(out.pixel(x, y)[0]))
        .collect();
    inner.iter().map(|v| (v - 127.5).abs()).sum::<f64>() / inner.len() as f64
}

#[test]
fn antialiasing_where_the_warp_shrinks() {
    // A one-pixel checkerboard shrunk four times: point sampling aliases (values far from
    // the mean), the supersampled warp averages each footprint to mid-grey.
    let (w, h) = (256, 256);
    let img = checkerboard(w, h);
    // Destination square a quarter of the size of the source square.
    let src = vec![
        Point2::new(0.0, 0.0),
        Point2::new(255.0, 0.0),
        Point2::new(0.0, 255.0),
        Point2::new(255.0, 255.0),
    ];
    let dst: Vec<Point2> = src
        .iter()
        .map(|p| Point2::new(p.x / 4.0, p.y / 4.0))
        .collect();
    let cp = ControlPoints::new(&src, &dst, w, h, Outside::Transparent, 3).unwrap();
    let mut warp = PiecewiseAffine::new(cp).unwrap();
    let plain = warp.warp(&img, Interpolation::Nearest, false);
    warp.antialias = true;
    let smooth = warp.warp(&img, Interpolation::Nearest, false);
    assert!(
        spread(&plain) > 100.0,
        "point sampling aliases: {}",
        spread(&plain)
    );
    assert!(spread(&smooth) < 5.0, "supersampled: {}", spread(&smooth));
    assert_eq!(
        morphkit::raster::affine_triangles::supersampling(&[4.0, 0.0, 0.0, 0.0, 4.0, 0.0]),
        4
    );
    assert_eq!(
        morphkit::raster::affine_triangles::supersampling(&[0.5, 0.0, 0.0, 0.0, 1.0, 0.0]),
        1
    );
}

#[test]
fn antialiasing_of_the_smooth_warps() {
    // The same shrink by four with the thin-plate spline and moving least squares (both
    // reproduce the affine map exactly): supersampling averages the checkerboard to grey.
    use morphkit::warp::{MlsKind, MovingLeastSquares};
    let (w, h) = (256, 256);
    let img = checkerboard(w, h);
    let src: Vec<Point2> = [
        (0.0, 0.0),
        (255.0, 0.0),
        (0.0, 255.0),
        (255.0, 255.0),
        (100.0, 60.0),
    ]
    .map(|(x, y)| Point2::new(x, y))
    .to_vec();
    let dst: Vec<Point2> = src
        .iter()
        .map(|p| Point2::new(p.x / 4.0, p.y / 4.0))
        .collect();
    let cp = ControlPoints::new(&src, &dst, w, h, Outside::Transparent, 3).unwrap();
    let mut tps = morphkit::warp::ThinPlateSpline::new(&cp, 0.0).unwrap();
    let plain = tps.warp(&img, Interpolation::Nearest, 0.05).0;
    tps.antialias = true;
    let smooth = tps.warp(&img, Interpolation::Nearest, 0.05).0;
    assert!(
        spread(&plain) > 100.0,
        "TPS point sampling aliases: {}",
        spread(&plain)
    );
    assert!(
        spread(&smooth) < 5.0,
        "TPS supersampled: {}",
        spread(&smooth)
    );
    let mut mls = MovingLeastSquares::new(&cp, MlsKind::Affine).unwrap();
    mls.antialias = true;
    let smooth = mls.warp(&img, Interpolation::Nearest, 0.05).0;
    assert!(
        spread(&smooth) < 5.0,
        "MLS supersampled: {}",
        spread(&smooth)
    );
}
