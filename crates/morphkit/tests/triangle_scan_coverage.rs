//! The triangle scan converter against triangulations: the top-left fill rule covers every
//! pixel of a triangulated region exactly once (the property the piecewise affine warp, the
//! cage warp and the renderer rely on for seamless output).

use morphkit::geom::Point2;
use morphkit::random;
use morphkit::raster::triangle_scan::ScanTriangle;
use morphkit::triangulation::delaunay;

/// Coverage counts of a triangulation's triangles over a w × h grid.
fn coverage(points: &[Point2], w: usize, h: usize) -> Vec<u8> {
    let t = delaunay(points).unwrap();
    let mut count = vec![0u8; w * h];
    for tri in t.iter() {
        let Some(s) = ScanTriangle::new(tri.map(|v| points[v as usize])) else {
            continue;
        };
        let (r0, r1) = s.rows();
        for y in r0.max(0)..r1.min(h as i64) {
            let (x0, x1) = s.span(y);
            for x in x0.max(0)..x1.min(w as i64) {
                count[y as usize * w + x as usize] += 1;
            }
        }
    }
    count
}

#[test]
fn a_triangulation_covers_every_pixel_exactly_once() {
    // Vertices on pixel centres, on half pixels and random: the hard cases are pixels
    // exactly on edges and vertices.
    let (w, h) = (64usize, 48usize);
    let frame = [(-0.5, -0.5), (63.5, -0.5), (-0.5, 47.5), (63.5, 47.5)];
    for seed in 0..20u64 {
        let mut pts: Vec<Point2> = frame.iter().map(|&(x, y)| Point2::new(x, y)).collect();
        let mut r = random::Rng::new(seed);
        for k in 0..40 {
            let (x, y) = (r.uniform() * 63.0, r.uniform() * 47.0);
            pts.push(match k % 3 {
                0 => Point2::new(x.round(), y.round()),
                1 => Point2::new(x.round() + 0.5, y.round()),
                _ => Point2::new(x, y),
            });
        }
        let count = coverage(&pts, w, h);
        if let Some(i) = count.iter().position(|&c| c != 1) {
            panic!(
                "seed {seed}: pixel ({}, {}) covered {} times",
                i % w,
                i / w,
                count[i]
            );
        }
    }
}

#[test]
fn lattice_triangulation_with_every_pixel_on_an_edge() {
    // All vertices and many pixel centres lie exactly on edges of an integer lattice.
    let pts: Vec<Point2> = (0..=8)
        .flat_map(|j| (0..=8).map(move |i| Point2::new(4.0 * i as f64, 4.0 * j as f64)))
        .collect();
    let count = coverage(&pts, 33, 33);
    for (i, &c) in count.iter().enumerate() {
        let (x, y) = (i % 33, i / 33);
        // Pixels on the hull's right and bottom edges belong to no triangle (top-left rule).
        let expected = u8::from(x < 32 && y < 32);
        assert_eq!(c, expected, "pixel ({x}, {y})");
    }
}
