//! The thin-plate spline warp (Bookstein 1989): smooth everywhere and exact at the control
//! points, so straight lines are not kinked at triangle edges as in the piecewise affine warp.
//!
//! # Definition
//! The backward map s(p), from an output pixel p to its source position, is
//! s(p) = a₀ + a₁x + a₂y + Σᵢ wᵢ U(|p − x′ᵢ|), with U(r) = r² log r² and x′ᵢ the destination
//! points; the wᵢ and a are the solution of the (n + 3)² system
//! `[K + λI, P; Pᵀ, 0] [w; a] = [s; 0]`, Kᵢⱼ = U(|x′ᵢ − x′ⱼ|), Pᵢ = (1, x′ᵢ, y′ᵢ), solved once
//! per coordinate by LU with partial pivoting (faer). λ = 0 interpolates exactly; λ > 0 gives a
//! smoothing spline. Coordinates are centred and scaled to unit size first, which changes the
//! spline only by an affine term it absorbs, and keeps the system well conditioned.
//!
//! # Evaluation within a tolerance
//! Evaluating s(p) costs O(n) per pixel. Instead it is evaluated exactly at the corners of
//! 32 × 32-pixel cells and interpolated bilinearly inside, which along each pixel row is an
//! affine span (the fast inner loop of the piecewise affine warp). Each cell is checked: the
//! exact map at its centre and edge midpoints — where bilinear interpolation of a locally
//! quadratic map errs most — is compared with the interpolation, and a cell that deviates by
//! more than half the tolerance is split in four (the check points become the new corners),
//! down to single pixels, which are evaluated exactly. The largest deviation measured at the
//! check points is returned. It is a measurement, not a proof: between check points the
//! deviation can be larger, which the factor-two margin covers for smooth maps (the tests
//! compare every pixel with the exact spline).
//!
//! # Complexity
//! O(n³) setup (n = 2,000 control points takes about a second); evaluation O(n) per grid node,
//! O(1) per pixel.

use super::resample::{affine_span, Span};
use super::{ControlPoints, WarpError};
use crate::geom::{orient2d, Point2};
use crate::raster::{Image, Interpolation, Sample};
use faer::linalg::solvers::Solve;
use faer::Mat;
use rayon::prelude::*;

/// Side of the coarse evaluation cells, pixels.
const CELL: usize = 32;
/// A cell is interpolated when its measured deviation is below this fraction of the
/// tolerance (a safety margin for points between the check points).
const ACCEPT: f64 = 0.5;

/// U(r) = r² log r², as a function of r².
#[inline(always)]
fn kernel(r2: f64) -> f64 {
    if r2 > 0.0 {
        r2 * r2.ln()
    } else {
        0.0
    }
}

/// A fitted thin-plate spline backward map.
#[derive(Clone, Debug)]
pub struct ThinPlateSpline {
    /// Destination points, normalised: (p − centre) · scale.
    centres: Vec<[f64; 2]>,
    /// Kernel weights, for the x and y source coordinate.
    weights: Vec<[f64; 2]>,
    /// Affine part: source = a[0] + a[1]·x̂ + a[2]·ŷ per coordinate (normalised x̂, ŷ).
    affine: [[f64; 3]; 2],
    centre: [f64; 2],
    scale: f64,
}

impl ThinPlateSpline {
    /// Fits the spline through the control points (destination → source) with smoothing
    /// `regularization` (λ ≥ 0, 0 = exact interpolation, in units of the normalised kernel).
    pub fn new(points: &ControlPoints, regularization: f64) -> Result<Self, WarpError> {
        let (dst, src) = (&points.dst, &points.src);
        let n = dst.len();
        if n < 3 {
            return Err(WarpError::TooFewPoints {
                count: n,
                needed: 3,
            });
        }
        if dst.iter().all(|&p| orient2d(dst[0], dst[1], p) == 0.0) {
            return Err(WarpError::Degenerate("all destination points are collinear; a thin-plate spline needs three that are not"));
        }
        let (lo, hi) = crate::geom::bounding_box(dst).expect("non-empty");
        let centre = [(lo.x + hi.x) / 2.0, (lo.y + hi.y) / 2.0];
        let scale = 1.0 / (hi.x - lo.x).max(hi.y - lo.y).max(f64::MIN_POSITIVE);
        let centres: Vec<[f64; 2]> = dst
            .iter()
            .map(|p| [(p.x - centre[0]) * scale, (p.y - centre[1]) * scale])
            .collect();
        let m = n + 3;
        let a = Mat::<f64>::from_fn(m, m, |i, j| match (i < n, j < n) {
            (true, true) => {
                let (p, q) = (centres[i], centres[j]);
                kernel((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2))
                    + if i == j { regularization } else { 0.0 }
            }
            (true, false) => [1.0, centres[i][0], centres[i][1]][j - n],
            (false, true) => [1.0, centres[j][0], centres[j][1]][i - n],
            (false, false) => 0.0,
        });
        let b = Mat::<f64>::from_fn(m, 2, |i, k| {
            if i < n {
                if k == 0 {
                    src[i].x
                } else {
                    src[i].y
                }
            } else {
                0.0
            }
        });
        let x = a.partial_piv_lu().solve(&b);
        if (0..m).any(|i| !x[(i, 0)].is_finite() || !x[(i, 1)].is_finite()) {
            return Err(WarpError::Degenerate(
                "the thin-plate spline system is singular for these points",
            ));
        }
        let weights = (0..n).map(|i| [x[(i, 0)], x[(i, 1)]]).collect();
        let affine = [
            [x[(n, 0)], x[(n + 1, 0)], x[(n + 2, 0)]],
            [x[(n, 1)], x[(n + 1, 1)], x[(n + 2, 1)]],
        ];
        Ok(ThinPlateSpline {
            centres,
            weights,
            affine,
            centre,
            scale,
        })
    }

    #[inline]
    fn normalise(&self, x: f64, y: f64) -> [f64; 2] {
        [
            (x - self.centre[0]) * self.scale,
            (y - self.centre[1]) * self.scale,
        ]
    }

    /// The exact source position of output point (x, y): O(n).
    pub fn source_at(&self, x: f64, y: f64) -> [f64; 2] {
        let [u, v] = self.normalise(x, y);
        let (mut sx, mut sy) = (
            self.affine[0][0] + self.affine[0][1] * u + self.affine[0][2] * v,
            self.affine[1][0] + self.affine[1][1] * u + self.affine[1][2] * v,
        );
        for (c, w) in self.centres.iter().zip(&self.weights) {
            let k = kernel((u - c[0]).powi(2) + (v - c[1]).powi(2));
            sx += w[0] * k;
            sy += w[1] * k;
        }
        [sx, sy]
    }

    /// The exact source position of output point `p`.
    pub fn source_of(&self, p: Point2) -> Point2 {
        let [x, y] = self.source_at(p.x, p.y);
        Point2::new(x, y)
    }

    /// Warps `img` into an image of the same size, interpolating the map within `tolerance`
    /// pixels of the exact spline. Returns the image and the largest deviation measured at
    /// the check points (see the module docs).
    pub fn warp<T: Sample>(
        &self,
        img: &Image<T>,
        interpolation: Interpolation,
        tolerance: f64,
    ) -> (Image<T>, f64) {
        let mut out = Image::new(img.width, img.height, img.channels);
        let bound = self.warp_into(img, &mut out, interpolation, tolerance);
        (out, bound)
    }

    /// [`warp`](Self::warp) into a given output image (any size; the input's channels or one
    /// more, an opaque alpha). Every output pixel is written. Returns the largest measured
    /// deviation.
    pub fn warp_into<T: Sample>(
        &self,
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
            .map(|(i, j)| self.source_at((i * CELL) as f64, (j * CELL) as f64))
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
                    worst = worst.max(self.fill(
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
    fn fill<T: Sample>(
        &self,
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
            let s = self.source_at(x0 as f64, y0 as f64);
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
        let exact = |x: usize, y: usize| self.source_at(x as f64, y as f64);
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
                .map(|sub| self.fill(img, band, band_y, w, oc, sub, interpolation, tolerance))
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
