//! Warping by any backward map, evaluated exactly on a refined grid of cells and
//! interpolated in between — shared by the thin-plate spline, moving least squares and
//! image FFD warps, whose maps cost O(n) per point.
//!
//! # Algorithm
//! The map is evaluated exactly on a grid of nodes every 32 pixels: the corners, edge
//! midpoints and centre of 64 × 64-pixel cells. Inside a cell it is interpolated by the
//! **biquadratic** through those nine values (Lagrange, error O(h³) for a smooth map against
//! bilinear interpolation's O(h²), so far fewer cells need refining). Each cell is checked at
//! the sixteen other points of its grid of quarter steps (¼, ¾ of the way along and across
//! — close to where the cubic error term of quadratic interpolation peaks — on its edges and
//! inside), and a cell that deviates by more than 0.4 of the tolerance is split in four (the
//! check points become the sub-cells' nodes, so a split costs no extra evaluations), down to
//! 4 × 4 pixels, which are evaluated exactly at every pixel.
//!
//! An accepted cell is drawn row by row: along a row the biquadratic is a quadratic q(x), and
//! it is followed by affine spans (the fast inner loop of the piecewise affine warp) of a
//! length L chosen per row so that the chord error L²·|q″|/8 stays within 0.15 of the
//! tolerance (chords cost no evaluations, so this margin is cheap).
//!
//! The returned deviation is the largest measured at the check points plus the largest
//! chord bound. It is a measurement, not a proof: between check points the deviation can be
//! larger, which the remaining 45 % of the tolerance covers for smooth maps (the tests
//! compare every pixel with the exact map; the benchmark measures the worst pixel).
//!
//! # Complexity
//! 16 exact evaluations per checked cell plus the shared node grid (4 per 64 × 64 cell),
//! O(1) per pixel; rows of cells run in parallel. For the 100-point thin-plate spline of the
//! benchmark at 4096² and 0.1 px: 176k evaluations, against 795k for the bilinear scheme
//! with 32-pixel cells it replaces.

use super::affine_triangles::supersampling;
use super::image_warp::{WarpSettings, Warped};
use super::span::{affine_span, supersampled_span, Span};
use super::{Image, ImageView, Interpolation, Sample};
use rayon::prelude::*;

/// Side of the coarse evaluation cells, pixels.
const CELL: usize = 64;
/// A cell is accepted when its measured deviation is below this fraction of the tolerance.
const ACCEPT: f64 = 0.4;
/// The chords along each row stay within this fraction of the tolerance. With [`ACCEPT`]
/// that leaves 45 % of the tolerance for deviations between the check points.
const CHORD: f64 = 0.15;
/// A failing cell this small (pixels a side) is evaluated exactly at every pixel.
const EXACT_AT: usize = 4;

/// Warps `img` into `out` through the backward map `map` (output pixel (x, y) → source
/// position), interpolated within `tolerance` pixels as described in the module docs. `out`
/// may have any size; its channels are the input's, or one more for an opaque alpha. Every
/// output pixel is written. Returns the largest deviation measured (module docs).
///
/// With `antialias`, where the map shrinks the image each output pixel averages k × k
/// samples over its footprint (k from the map's local Jacobian, as for the piecewise affine
/// warp; the Jacobian is taken by differences of the interpolated map, one pixel apart).
///
/// # Panics
/// When `out.channels` is neither `img.channels` nor `img.channels + 1`.
pub fn warp_by_map<'v, T: Sample, F: Fn(f64, f64) -> [f64; 2] + Sync>(
    map: &F,
    img: impl Into<ImageView<'v, T>>,
    out: &mut Image<T>,
    interpolation: Interpolation,
    tolerance: f64,
    antialias: bool,
) -> f64 {
    let img = img.into();
    assert!(
        out.channels == img.channels || out.channels == img.channels + 1,
        "output channels"
    );
    let (w, h, oc) = (out.width, out.height, out.channels);
    if w == 0 || h == 0 {
        return 0.0;
    }
    let (cols, rows) = (w.div_ceil(CELL), h.div_ceil(CELL));
    // Exact values on the half-cell grid (2 cols + 1) × (2 rows + 1).
    let half = CELL / 2;
    let stride = 2 * cols + 1;
    let nodes: Vec<[f64; 2]> = (0..=2 * rows)
        .into_par_iter()
        .flat_map_iter(|j| (0..stride).map(move |i| (i, j)))
        .map(|(i, j)| map((i * half) as f64, (j * half) as f64))
        .collect();
    let node = |i: usize, j: usize| nodes[j * stride + i];
    let ctx = Context {
        map,
        img,
        w,
        oc,
        interpolation,
        tolerance,
        antialias,
    };
    let bounds: Vec<f64> = out
        .data
        .par_chunks_mut(CELL * w * oc)
        .enumerate()
        .map(|(j, band)| {
            let mut worst = 0.0f64;
            for i in 0..cols {
                let v =
                    std::array::from_fn(|r| std::array::from_fn(|c| node(2 * i + c, 2 * j + r)));
                let cell = Cell {
                    x0: i * CELL,
                    y0: j * CELL,
                    size: CELL,
                    v,
                };
                worst = worst.max(ctx.fill(band, j * CELL, cell));
            }
            worst
        })
        .collect();
    bounds.into_iter().fold(0.0, f64::max)
}

/// [`warp_by_map`] into a new image of `img`'s size and channels, with `settings`'
/// interpolation, tolerance and anti-aliasing: the [`Warp`](super::image_warp::Warp) of
/// every map warped on the refined grid (thin-plate spline, moving least squares).
pub fn warped_by_map<'v, T: Sample, F: Fn(f64, f64) -> [f64; 2] + Sync>(
    map: &F,
    img: impl Into<ImageView<'v, T>>,
    settings: &WarpSettings,
) -> Warped<T> {
    let img = img.into();
    let mut image = Image::new(img.width, img.height, img.channels);
    let max_deviation = warp_by_map(
        map,
        img,
        &mut image,
        settings.interpolation,
        settings.tolerance,
        settings.antialias,
    );
    Warped {
        image,
        max_deviation,
    }
}

/// What every cell of one warp shares.
struct Context<'a, T, F> {
    map: &'a F,
    img: ImageView<'a, T>,
    w: usize,
    oc: usize,
    interpolation: Interpolation,
    tolerance: f64,
    antialias: bool,
}

/// A square cell with the exact map at its 3 × 3 nodes: `v[row][column]` at
/// (x0 + column·size/2, y0 + row·size/2).
#[derive(Clone, Copy)]
struct Cell {
    x0: usize,
    y0: usize,
    size: usize,
    v: [[[f64; 2]; 3]; 3],
}

/// The quadratic Lagrange basis on the nodes 0, ½, 1.
#[inline]
fn lagrange(t: f64) -> [f64; 3] {
    [
        2.0 * (t - 0.5) * (t - 1.0),
        -4.0 * t * (t - 1.0),
        2.0 * t * (t - 0.5),
    ]
}

impl Cell {
    /// The values of the biquadratic at u = 0, ½, 1 along the row at v.
    #[inline]
    fn row(&self, v: f64) -> [[f64; 2]; 3] {
        let l = lagrange(v);
        std::array::from_fn(|c| {
            std::array::from_fn(|k| {
                l[0] * self.v[0][c][k] + l[1] * self.v[1][c][k] + l[2] * self.v[2][c][k]
            })
        })
    }

    /// The biquadratic at (u, v) in cell units.
    #[inline]
    fn at(&self, u: f64, v: f64) -> [f64; 2] {
        quadratic(&self.row(v), u)
    }
}

/// The quadratic through `g` (values at 0, ½, 1) at t.
#[inline]
fn quadratic(g: &[[f64; 2]; 3], t: f64) -> [f64; 2] {
    let l = lagrange(t);
    std::array::from_fn(|k| l[0] * g[0][k] + l[1] * g[1][k] + l[2] * g[2][k])
}

impl<T: Sample, F: Fn(f64, f64) -> [f64; 2] + Sync> Context<'_, T, F> {
    fn exact(&self, x: f64, y: f64) -> [f64; 2] {
        (self.map)(x, y)
    }

    /// Fills one cell (clipped to the image) of a band starting at row `band_y`, refining
    /// while the measured deviation exceeds the tolerance. Returns the deviation.
    fn fill(&self, band: &mut [T], band_y: usize, cell: Cell) -> f64 {
        let (w, oc) = (self.w, self.oc);
        let band_rows = band.len() / (w * oc);
        let Cell { x0, y0, size, .. } = cell;
        if x0 >= w || y0 >= band_y + band_rows {
            return 0.0;
        }
        let s = size as f64;
        let (xf, yf) = (x0 as f64, y0 as f64);
        // The 5 × 5 grid at quarter steps: the nine nodes known, the other sixteen points
        // are the checks (and, if the cell splits, the sub-cells' nodes).
        let mut g = [[[0.0; 2]; 5]; 5];
        let mut deviation = 0.0f64;
        let q = s / 4.0;
        for (r, grow) in g.iter_mut().enumerate() {
            for (c, gv) in grow.iter_mut().enumerate() {
                *gv = if r % 2 == 0 && c % 2 == 0 {
                    cell.v[r / 2][c / 2]
                } else {
                    let e = self.exact(xf + c as f64 * q, yf + r as f64 * q);
                    let i = cell.at(c as f64 / 4.0, r as f64 / 4.0);
                    deviation = deviation.max((e[0] - i[0]).hypot(e[1] - i[1]));
                    e
                };
            }
        }
        if deviation > self.tolerance * ACCEPT {
            if size <= EXACT_AT {
                self.exact_pixels(band, band_y, x0, y0, size);
                return 0.0;
            }
            return self.split(band, band_y, cell, &g);
        }
        deviation + self.draw(band, band_y, &cell)
    }

    /// Splits a cell in four, given its 5 × 5 grid of exact values at quarter steps (the
    /// sub-cells' nodes).
    fn split(&self, band: &mut [T], band_y: usize, cell: Cell, g: &[[[f64; 2]; 5]; 5]) -> f64 {
        let Cell { x0, y0, size, .. } = cell;
        let half = size / 2;
        [(0, 0), (0, 1), (1, 0), (1, 1)]
            .into_iter()
            .map(|(r, c)| {
                let sub = Cell {
                    x0: x0 + c * half,
                    y0: y0 + r * half,
                    size: half,
                    v: std::array::from_fn(|i| std::array::from_fn(|j| g[2 * r + i][2 * c + j])),
                };
                self.fill(band, band_y, sub)
            })
            .fold(0.0, f64::max)
    }

    /// Draws an accepted cell: per row, affine spans along the row's quadratic, short enough
    /// that the chords stay within [`CHORD`] of the tolerance. Returns the largest chord bound.
    fn draw(&self, band: &mut [T], band_y: usize, cell: &Cell) -> f64 {
        let (w, oc) = (self.w, self.oc);
        let band_rows = band.len() / (w * oc);
        let Cell { x0, y0, size, .. } = *cell;
        let s = size as f64;
        let x_end = (x0 + size).min(w);
        let budget = self.tolerance * CHORD;
        let mut worst = 0.0f64;
        for y in y0..(y0 + size).min(band_y + band_rows) {
            let g = cell.row((y - y0) as f64 / s);
            // q(x) along the row: q″ = 4 (g₀ − 2g₁ + g₂) / s² per pixel²; a chord of L pixels
            // errs by at most L² |q″| / 8.
            let d2 = (g[0][0] - 2.0 * g[1][0] + g[2][0]).hypot(g[0][1] - 2.0 * g[1][1] + g[2][1]);
            let mut pieces = 1;
            let chord = |pieces: usize| {
                if pieces >= size {
                    return 0.0; // every pixel on the quadratic itself
                }
                let l = s / pieces as f64;
                l * l * 4.0 * d2 / (s * s) / 8.0
            };
            while pieces < size && chord(pieces) > budget {
                pieces *= 2;
            }
            worst = worst.max(chord(pieces));
            let len = size / pieces;
            let row = &mut band[(y - band_y) * w * oc..(y - band_y + 1) * w * oc];
            let mut start = quadratic(&g, 0.0);
            for k in 0..pieces {
                let xa = x0 + k * len;
                if xa >= x_end {
                    break;
                }
                let end = quadratic(&g, ((k + 1) * len) as f64 / s);
                let step = [
                    (end[0] - start[0]) / len as f64,
                    (end[1] - start[1]) / len as f64,
                ];
                let span = Span {
                    out: &mut row[xa * oc..(xa + len).min(x_end) * oc],
                    out_channels: oc,
                    start,
                    step,
                };
                if self.antialias {
                    // ∂/∂y by a one-pixel difference of the biquadratic.
                    let u = (k * len) as f64 / s;
                    let below = cell.at(u, (y - y0 + 1) as f64 / s);
                    let dy = [below[0] - start[0], below[1] - start[1]];
                    self.span_antialiased(span, [[step[0], dy[0]], [step[1], dy[1]]]);
                } else {
                    affine_span(self.img, span, self.interpolation);
                }
                start = end;
            }
        }
        worst
    }

    /// A span supersampled by the local Jacobian `j` (output → source) when it shrinks.
    fn span_antialiased(&self, span: Span<'_, T>, j: [[f64; 2]; 2]) {
        let k = supersampling(&[j[0][0], j[0][1], 0.0, j[1][0], j[1][1], 0.0]);
        if k == 1 {
            affine_span(self.img, span, self.interpolation);
        } else {
            supersampled_span(self.img, span, j, k, self.interpolation);
        }
    }

    /// Every pixel of a (clipped) cell mapped exactly.
    fn exact_pixels(&self, band: &mut [T], band_y: usize, x0: usize, y0: usize, size: usize) {
        let (w, oc) = (self.w, self.oc);
        let band_rows = band.len() / (w * oc);
        for y in y0..(y0 + size).min(band_y + band_rows) {
            let row = &mut band[(y - band_y) * w * oc..(y - band_y + 1) * w * oc];
            for x in x0..(x0 + size).min(w) {
                let (xf, yf) = (x as f64, y as f64);
                let start = self.exact(xf, yf);
                let span = Span {
                    out: &mut row[x * oc..(x + 1) * oc],
                    out_channels: oc,
                    start,
                    step: [0.0, 0.0],
                };
                if self.antialias {
                    let (right, below) = (self.exact(xf + 1.0, yf), self.exact(xf, yf + 1.0));
                    let j = [
                        [right[0] - start[0], below[0] - start[0]],
                        [right[1] - start[1], below[1] - start[1]],
                    ];
                    self.span_antialiased(span, j);
                } else {
                    affine_span(self.img, span, self.interpolation);
                }
            }
        }
    }
}
