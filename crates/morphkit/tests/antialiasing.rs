//! Anti-aliasing of every warp that offers it, against a brute-force reference.
//!
//! The input has horizontal stripes one pixel wide (period 2 px along y, constant along x).
//! The map from output to source is affine about the image centre m, s = m + A·(p − m) with
//! A = R(20°)·diag(1, 3): rotated and anisotropic — an output pixel's vertical footprint
//! crosses about 2.8 source rows (so the stripes must average to grey), its horizontal one only
//! 0.34. Averaging along one axis of the footprint alone leaves stripes; the reference averages
//! 16 × 16 samples of the exact map over each output pixel. Every warp that offers
//! anti-aliasing reproduces this affine map exactly (piecewise affine, thin-plate spline and
//! affine moving least squares through control points, mean value coordinates of a cage, a
//! Bernstein lattice), so each is compared with the same reference near the centre.

use morphkit::cage::{Cage2, CageOutside, CageWarp, MeanValue2};
use morphkit::ffd::image_warp::warp_image;
use morphkit::ffd::{Basis, Ffd, Lattice, Sequence};
use morphkit::geom::Point2;
use morphkit::raster::sample::sample;
use morphkit::raster::{Image, Interpolation};
use morphkit::warp::{ControlPoints, Method, MlsKind, Outside, Warp, WarpSettings};

/// 130 × 200 stripes; the map's centre m is the image centre.
fn stripes() -> Image<u8> {
    let mut img = Image::<u8>::new(130, 200, 1);
    for (i, v) in img.data.iter_mut().enumerate() {
        *v = if (i / img.width).is_multiple_of(2) {
            255
        } else {
            0
        };
    }
    img
}

const M: Point2 = Point2 { x: 65.0, y: 100.0 };

/// A = R(20°)·diag(1, 3).
fn linear() -> [[f64; 2]; 2] {
    let (s, c) = 20f64.to_radians().sin_cos();
    [[c, -3.0 * s], [s, 3.0 * c]]
}

/// The source of output point p: m + A·(p − m).
fn source_of(p: Point2) -> Point2 {
    let a = linear();
    let (dx, dy) = (p.x - M.x, p.y - M.y);
    Point2::new(
        M.x + a[0][0] * dx + a[0][1] * dy,
        M.y + a[1][0] * dx + a[1][1] * dy,
    )
}

/// Where the content at source x goes: the inverse map, m + A⁻¹·(x − m).
fn forward(x: Point2) -> Point2 {
    let a = linear();
    let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    let (dx, dy) = (x.x - M.x, x.y - M.y);
    Point2::new(
        M.x + (a[1][1] * dx - a[0][1] * dy) / det,
        M.y + (-a[1][0] * dx + a[0][0] * dy) / det,
    )
}

/// The brute-force pixel: the mean of 16 × 16 bilinear samples over the pixel's footprint.
fn reference(img: &Image<u8>, x: usize, y: usize) -> f64 {
    let mut sum = 0.0;
    let mut v = [0.0f32];
    for j in 0..16 {
        for i in 0..16 {
            let q = Point2::new(
                x as f64 + (i as f64 + 0.5) / 16.0 - 0.5,
                y as f64 + (j as f64 + 0.5) / 16.0 - 0.5,
            );
            let s = source_of(q);
            sample(img, s.x as f32, s.y as f32, Interpolation::Bilinear, &mut v);
            sum += f64::from(v[0]);
        }
    }
    sum / 256.0
}

/// Mean |out − reference| over the 20 × 20 pixels around m (inside every warp's region).
fn error(img: &Image<u8>, out: &Image<u8>) -> f64 {
    let mut total = 0.0;
    let mut n = 0;
    for y in 90..110 {
        for x in 55..75 {
            total += (f64::from(out.pixel(x, y)[0]) - reference(img, x, y)).abs();
            n += 1;
        }
    }
    total / n as f64
}

/// Checks one warp: anti-aliased within 10 levels of the reference on average, while point
/// sampling is far from it (so the test tells the two apart).
fn check(name: &str, warp: impl Fn(bool) -> Image<u8>, img: &Image<u8>) {
    let plain = error(img, &warp(false));
    let smooth = error(img, &warp(true));
    eprintln!(
        "{name}: point sampling {plain:.1}, anti-aliased {smooth:.1} levels from the reference"
    );
    assert!(
        plain > 40.0,
        "{name}: point sampling is only {plain:.1} from the reference"
    );
    assert!(
        smooth < 10.0,
        "{name}: anti-aliased is {smooth:.1} levels from the reference"
    );
}

fn settings(antialias: bool) -> WarpSettings {
    WarpSettings {
        antialias,
        ..WarpSettings::default()
    }
}

/// The square m ± r, corners in order.
fn square(r: f64) -> Vec<Point2> {
    [(-r, -r), (r, -r), (r, r), (-r, r)]
        .map(|(x, y)| Point2::new(M.x + x, M.y + y))
        .to_vec()
}

#[test]
fn control_point_warps_average_the_whole_footprint() {
    let img = stripes();
    let mut dst = square(30.0);
    dst.push(Point2::new(M.x + 7.0, M.y - 11.0));
    let src: Vec<Point2> = dst.iter().map(|&p| source_of(p)).collect();
    let cp =
        ControlPoints::new(&src, &dst, img.width, img.height, Outside::Transparent, 3).unwrap();
    for method in [
        Method::PiecewiseAffine,
        Method::ThinPlateSpline {
            regularization: 0.0,
        },
        Method::MovingLeastSquares(MlsKind::Affine),
    ] {
        let warp = method.prepare(&cp).unwrap();
        check(
            method.name(),
            |aa| warp.warp_image(&img, &settings(aa)).image,
            &img,
        );
    }
}

#[test]
fn cage_warp_averages_the_whole_footprint() {
    let img = stripes();
    let moved = square(25.0);
    let rest: Vec<Point2> = moved.iter().map(|&p| source_of(p)).collect();
    let coords = MeanValue2::new(&Cage2 { vertices: rest }).unwrap();
    let (w, h) = (img.width, img.height);
    let warp = CageWarp::new(&coords, &moved, w, h, CageOutside::Transparent, 0.05).unwrap();
    check(
        "cage (MVC)",
        |aa| warp.warp_image(&img, &settings(aa)).image,
        &img,
    );
}

#[test]
fn image_ffd_averages_the_whole_footprint() {
    let img = stripes();
    // The lattice m + A·[−25, 25]² in the source, every control point moved by the forward
    // map (onto the square m ± 25): a Bernstein lattice reproduces an affine map exactly.
    let a = linear();
    let corner = source_of(Point2::new(M.x - 25.0, M.y - 25.0));
    let axes = [
        [a[0][0] * 50.0, a[1][0] * 50.0],
        [a[0][1] * 50.0, a[1][1] * 50.0],
    ];
    let mut lat = Lattice::rest_2d(Basis::Bernstein, [corner.x, corner.y], axes, [2, 2]).unwrap();
    for p in lat.control_points.iter_mut() {
        let f = forward(Point2::new(p[0], p[1]));
        (p[0], p[1]) = (f.x, f.y);
    }
    let seq = Sequence::new(vec![Ffd::new(&lat).unwrap()]);
    check(
        "image FFD",
        |aa| {
            warp_image(&seq, &img, Interpolation::Bilinear, 0.05, aa)
                .unwrap()
                .0
        },
        &img,
    );
}
