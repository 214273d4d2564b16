//! Warping by any backward map, evaluated exactly on a refined grid of cells and
//! interpolated in between — shared by the thin-plate spline and moving least squares warps,
//! whose maps cost O(n) per point.
//!
//! # Algorithm
//! The map is evaluated exactly at the corners of 32 × 32-pixel cells and interpolated
//! bilinearly inside, which along each pixel row is an affine span (the fast inner loop of the
//! piecewise affine warp). Each cell is checked: the exact map at its centre and edge
//! midpoints — where bilinear interpolation of a locally quadratic map errs most — is compared
//! with the interpolation, and a cell that deviates by more than half the tolerance is split
//! in four (the check points become the new corners), down to single pixels, which are
//! evaluated exactly. The largest deviation measured at the check points is returned. It is a
//! measurement, not a proof: between check points the deviation can be larger, which the
//! factor-two margin covers for smooth maps (the tests compare every pixel with the exact
//! map).
//!
//! # Complexity
//! 5 exact evaluations per accepted cell, O(1) per pixel; rows of cells run in parallel.

use crate::raster::span::{affine_span, Span};
use crate::raster::{Image, Interpolation, Sample};
use rayon::prelude::*;

/// Side of the coarse evaluation cells, pixels.
const CELL: usize = 32;
/// A cell is interpolated when its measured deviation is below this fraction of the
/// tolerance (a safety margin for points between the check points).
const ACCEPT: f64 = 0.5;

/// Warps `img` into `out` through the backward map `map` (output pixel (x, y) → source
/// position), interpolated within `tolerance` pixels as described in the module docs. `out`
/// may have any size; its channels are the input's, or one more for an opaque alpha. Every
/// output pixel is written. Returns the largest deviation measured at the check points.
///
/// # Panics
/// When `out.channels` is neither `img.channels` nor `img.channels + 1`.
pub fn warp_by_map<T: Sample, F: Fn(f64, f64) -> [f64; 2] + Sync>(
    map: &F,
    img: &Image<T>,
    out: &mut Image<T>,
    interpolation: Interpolation,
    tolerance: f64,
) -> f64 {
    assert!(
        out.channels == img.channels || out.channels == img.channels + 1,
        "output channels"
    );
    let (w, h, oc) = (out.width, out.height, out.channels);
    if w == 0 || h == 0 {
        return 0.0;
    }
    let (cols, rows) = (w.div_ceil(CELL), h.div_ceil(CELL));
    // Exact values at the coarse nodes (cols + 1) × (rows + 1).
    let nodes: Vec<[f64; 2]> = (0..=rows)
        .into_par_iter()
        .flat_map_iter(|j| (0..=cols).map(move |i| (i, j)))
        .map(|(i, j)| map((i * CELL) as f64, (j * CELL) as f64))
        .collect();
    let node = |i: usize, j: usize| nodes[j * (cols + 1) + i];
    let bounds: Vec<f64> = out
        .data
        .par_chunks_mut(CELL * w * oc)
        .enumerate()
        .map(|(j, band)| {
            let mut worst = 0.0f64;
            for i in 0..cols {
                let cell = Cell {
                    x0: i * CELL,
                    y0: j * CELL,
                    size: CELL,
                    corners: [
                        node(i, j),
                        node(i + 1, j),
                        node(i, j + 1),
                        node(i + 1, j + 1),
                    ],
                };
                worst = worst.max(fill(
                    map,
                    img,
                    band,
                    j * CELL,
                    w,
                    oc,
                    cell,
                    interpolation,
                    tolerance,
                ));
            }
            worst
        })
        .collect();
    bounds.into_iter().fold(0.0, f64::max)
}

/// Fills one cell (clipped to the image) of a band starting at row `band_y`, refining
/// while the measured deviation exceeds the tolerance. Returns the deviation (0 when exact).
#[allow(clippy::too_many_arguments)]
fn fill<T: Sample, F: Fn(f64, f64) -> [f64; 2] + Sync>(
    map: &F,
    img: &Image<T>,
    band: &mut [T],
    band_y: usize,
    w: usize,
    oc: usize,
    cell: Cell,
    interpolation: Interpolation,
    tolerance: f64,
) -> f64 {
    let Cell {
        x0,
        y0,
        size,
        corners,
    } = cell;
    let band_rows = band.len() / (w * oc);
    if x0 >= w || y0 >= band_y + band_rows {
        return 0.0;
    }
    if size == 1 {
        // A single pixel, exactly.
        let s = map(x0 as f64, y0 as f64);
        let row = &mut band[(y0 - band_y) * w * oc..(y0 - band_y + 1) * w * oc];
        affine_span(
            img,
            Span {
                out: &mut row[x0 * oc..(x0 + 1) * oc],
                out_channels: oc,
                start: s,
                step: [0.0, 0.0],
            },
            interpolation,
        );
        return 0.0;
    }
    let h = size as f64;
    let half = size / 2;
    let exact = |x: usize, y: usize| map(x as f64, y as f64);
    let (xm, ym, x1, y1) = (x0 + half, y0 + half, x0 + size, y0 + size);
    let [a, b, c, d] = corners;
    let (top, left, centre, right, bottom) = (
        exact(xm, y0),
        exact(x0, ym),
        exact(xm, ym),
        exact(x1, ym),
        exact(xm, y1),
    );
    // Bilinear interpolation at the centre and the edge midpoints, against the exact map.
    let avg = |p: [f64; 2], q: [f64; 2]| [(p[0] + q[0]) / 2.0, (p[1] + q[1]) / 2.0];
    let off = |p: [f64; 2], q: [f64; 2]| (p[0] - q[0]).hypot(p[1] - q[1]);
    let deviation = [
        off(top, avg(a, b)),
        off(bottom, avg(c, d)),
        off(left, avg(a, c)),
        off(right, avg(b, d)),
        off(centre, avg(avg(a, b), avg(c, d))),
    ]
    .into_iter()
    .fold(0.0, f64::max);
    if deviation > tolerance * ACCEPT {
        let subcells = [
            Cell {
                x0,
                y0,
                size: half,
                corners: [a, top, left, centre],
            },
            Cell {
                x0: xm,
                y0,
                size: half,
                corners: [top, b, centre, right],
            },
            Cell {
                x0,
                y0: ym,
                size: half,
                corners: [left, centre, c, bottom],
            },
            Cell {
                x0: xm,
                y0: ym,
                size: half,
                corners: [centre, right, bottom, d],
            },
        ];
        return subcells
            .into_iter()
            .map(|sub| fill(map, img, band, band_y, w, oc, sub, interpolation, tolerance))
            .fold(0.0, f64::max);
    }
    let [a, b, c, d] = corners;
    let x_end = (x0 + size).min(w);
    for y in y0..(y0 + size).min(band_y + band_rows) {
        let t = (y - y0) as f64 / h;
        let left = [a[0] + t * (c[0] - a[0]), a[1] + t * (c[1] - a[1])];
        let right = [b[0] + t * (d[0] - b[0]), b[1] + t * (d[1] - b[1])];
        let step = [(right[0] - left[0]) / h, (right[1] - left[1]) / h];
        let row = &mut band[(y - band_y) * w * oc..(y - band_y + 1) * w * oc];
        affine_span(
            img,
            Span {
                out: &mut row[x0 * oc..x_end * oc],
                out_channels: oc,
                start: left,
                step,
            },
            interpolation,
        );
    }
    deviation
}

/// A square cell of the evaluation grid with the exact map at its corners
/// (top-left, top-right, bottom-left, bottom-right).
#[derive(Clone, Copy)]
struct Cell {
    x0: usize,
    y0: usize,
    size: usize,
    corners: [[f64; 2]; 4],
}
