//! The piecewise affine warp against its definition: identity when source = destination,
//! control points mapped exactly, and every pixel equal to a high-precision reference
//! (per-pixel source position in f64 by point location and barycentric coordinates).

use morphkit::geom::{orient2d, Point2};
use morphkit::raster::sample::sample;
use morphkit::raster::{Image, Interpolation};
use morphkit::sample::{self as samples, Rng};
use morphkit::warp::{ControlPoints, Outside, PiecewiseAffine};
use proptest::prelude::*;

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
        let Ok(cp) = ControlPoints::new(&src, &dst, 200, 150, Outside::Anchor, 3) else { return Ok(()) };
        let warp = PiecewiseAffine::new(cp).unwrap();
        for (s, d) in src.iter().zip(&dst) {
            let m = warp.source_of(*d).unwrap();
            prop_assert!((m.x - s.x).abs() < 1e-9 && (m.y - s.y).abs() < 1e-9, "{d:?} → {m:?}, expected {s:?}");
        }
    }
}
