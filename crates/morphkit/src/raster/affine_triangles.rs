//! Drawing a triangle mesh whose triangles each carry an affine map onto a source image: the
//! drawing half of the piecewise affine warp, shared by every warp that maps a triangle mesh
//! (the control-point warp, the cage image warp, the morph frame).
//!
//! Each destination triangle is scan-converted once with exact fixed-point edge functions and
//! a top-left fill rule ([`triangle_scan`](super::triangle_scan)), so every pixel of a
//! triangulated region is written exactly once (no seams, no per-pixel triangle lookup).
//! Triangles are bucketed into bands of 16 rows that run in parallel. O(pixels) with a small
//! constant, plus O(triangles) setup. Where triangles overlap (a folded mesh) the later one
//! wins. With anti-aliasing, triangles whose map stretches an output pixel over more than one
//! source pixel are supersampled ([`supersampling`]).
//!
//! ```
//! use morphkit::geom::Point2;
//! use morphkit::raster::{affine_triangles::AffineTriangles, Image, Interpolation};
//! let p = |x, y| Point2::new(x, y);
//! let mut tris = AffineTriangles::default();
//! // Destination triangle, and the source triangle its pixels sample (a 2× enlargement).
//! assert!(tris.push([p(0.0, 0.0), p(20.0, 0.0), p(0.0, 20.0)], [p(0.0, 0.0), p(10.0, 0.0), p(0.0, 10.0)]));
//! let src = Image::<u8>::new(16, 16, 1);
//! let mut out = Image::<u8>::new(24, 24, 1);
//! tris.draw_into(&src, &mut out, Interpolation::Bilinear, false);
//! assert_eq!(tris.map(0), &[0.5, 0.0, 0.0, 0.0, 0.5, 0.0]);
//! ```

use super::span::{affine_span, supersampled_span, Span};
use super::triangle_scan::ScanTriangle;
use super::{Image, ImageView, Interpolation, Sample};
use crate::geom::Point2;
use rayon::prelude::*;

/// Rows per parallel work item.
const BAND: usize = 16;

/// The source position of pixel (x, y) under map `m`.
#[inline]
pub(crate) fn start_of(m: &[f64; 6], x: usize, y: usize) -> [f64; 2] {
    let (xf, yf) = (x as f64, y as f64);
    [m[0] * xf + m[1] * yf + m[2], m[3] * xf + m[4] * yf + m[5]]
}

/// Supersampling factor per axis for an affine map's linear part [[a, b], [d, e]]: ⌈σ_max⌉,
/// at most 8.
pub fn supersampling(m: &[f64; 6]) -> usize {
    let (a, b, d, e) = (m[0], m[1], m[3], m[4]);
    // Largest eigenvalue of JᵀJ.
    let (p, q, r) = (a * a + d * d, a * b + d * e, b * b + e * e);
    let sigma2 = 0.5 * (p + r) + (0.25 * (p - r).powi(2) + q * q).sqrt();
    (sigma2.sqrt() - 1e-9).ceil().clamp(1.0, 8.0) as usize
}

/// The affine map taking triangle `d` onto triangle `s` (vertex i to vertex i), as
/// `[a, b, c, d, e, f]` with s = (a·x + b·y + c, d·x + e·y + f).
pub fn affine_between(d: [Point2; 3], s: [Point2; 3]) -> Option<[f64; 6]> {
    let det = (d[1].x - d[0].x) * (d[2].y - d[0].y) - (d[1].y - d[0].y) * (d[2].x - d[0].x);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    // Barycentric α, β of p are linear in p: α = ((p − d0) × (d2 − d0)) / det, etc.
    let (ex, ey) = (d[2].x - d[0].x, d[2].y - d[0].y); // d2 − d0
    let (fx, fy) = (d[1].x - d[0].x, d[1].y - d[0].y); // d1 − d0
                                                       // α = (ey·(x − d0x) − ex·(y − d0y)) / det; β = (fx·(y − d0y) − fy·(x − d0x)) / det
    let (ax, ay) = (ey / det, -ex / det);
    let (bx, by) = (-fy / det, fx / det);
    let a0 = -(ax * d[0].x + ay * d[0].y);
    let b0 = -(bx * d[0].x + by * d[0].y);
    // s = s0 + α (s1 − s0) + β (s2 − s0)
    let (ux, uy) = (s[1].x - s[0].x, s[1].y - s[0].y);
    let (vx, vy) = (s[2].x - s[0].x, s[2].y - s[0].y);
    Some([
        ux * ax + vx * bx,
        ux * ay + vx * by,
        s[0].x + ux * a0 + vx * b0,
        uy * ax + vy * bx,
        uy * ay + vy * by,
        s[0].y + uy * a0 + vy * b0,
    ])
}

/// Destination triangles, each with the affine map onto its source triangle, prepared for
/// scan conversion: the drawing half of the piecewise affine warp, shared with every warp
/// that maps a triangle mesh (the cage warp).
#[derive(Clone, Debug, Default)]
pub struct AffineTriangles {
    /// Per triangle, the affine map from destination to source: s = M·(x, y, 1).
    maps: Vec<[f64; 6]>,
    scans: Vec<Option<ScanTriangle>>,
}

impl AffineTriangles {
    /// Adds destination triangle `d` (either orientation), whose pixels take the input's
    /// value at the same barycentric combination of source triangle `s`. Returns false when
    /// `d` is degenerate; it then covers no pixel (its slot is kept, so indices follow the
    /// calls).
    pub fn push(&mut self, d: [Point2; 3], s: [Point2; 3]) -> bool {
        match affine_between(d, s) {
            Some(m) => {
                self.maps.push(m);
                self.scans.push(ScanTriangle::new(d));
                true
            }
            None => {
                self.maps.push([0.0; 6]);
                self.scans.push(None);
                false
            }
        }
    }

    /// Triangle `t`'s affine map from destination to source, s = M·(x, y, 1), as
    /// `[a, b, c, d, e, f]` (zeros for a degenerate triangle).
    pub fn map(&self, t: usize) -> &[f64; 6] {
        &self.maps[t]
    }

    /// The number of triangles pushed.
    pub fn len(&self) -> usize {
        self.maps.len()
    }

    /// True when no triangle was pushed.
    pub fn is_empty(&self) -> bool {
        self.maps.is_empty()
    }

    /// Draws every triangle into `out` (any size; its channels must be the input's, or one
    /// more for an added alpha channel), sampling `img`; pixels no triangle covers are left
    /// as they are. Where triangles overlap (a folded mesh) the later one wins. With
    /// `antialias`, triangles whose map stretches an output pixel over more than one source
    /// pixel are supersampled (see [`supersampling`]).
    ///
    /// # Panics
    /// When `out.channels` is neither `img.channels` nor `img.channels + 1`.
    pub fn draw_into<'v, T: Sample>(
        &self,
        img: impl Into<ImageView<'v, T>>,
        out: &mut Image<T>,
        interpolation: Interpolation,
        antialias: bool,
    ) {
        let img = img.into();
        assert!(
            out.channels == img.channels || out.channels == img.channels + 1,
            "output channels"
        );
        let (w, h, oc) = (out.width, out.height, out.channels);
        if w == 0 || h == 0 {
            return;
        }
        self.for_each_span(&mut out.data, w, h, oc, |t, y, x0, pixels| {
            let m = &self.maps[t];
            let span = Span {
                out: pixels,
                out_channels: oc,
                start: start_of(m, x0, y),
                step: [m[0], m[3]],
            };
            let k = if antialias { supersampling(m) } else { 1 };
            if k == 1 {
                affine_span(img, span, interpolation);
            } else {
                supersampled_span(img, span, [[m[0], m[1]], [m[3], m[4]]], k, interpolation);
            }
        });
    }

    /// Calls `fill(triangle, y, x0, pixels)` for every covered span of every destination
    /// triangle, where `pixels` is row y's samples from column x0 on (`oc` per pixel); bands
    /// of rows run in parallel, each pixel covered by the triangles in one call per covering triangle (exactly one for a
    /// triangulation), in the order the triangles were pushed.
    pub(crate) fn for_each_span<T: Send>(
        &self,
        data: &mut [T],
        w: usize,
        h: usize,
        oc: usize,
        fill: impl Fn(usize, usize, usize, &mut [T]) + Sync,
    ) {
        // Which triangles touch which band of rows.
        let bands = h.div_ceil(BAND);
        let mut buckets: Vec<Vec<u32>> = vec![Vec::new(); bands];
        for (t, scan) in self.scans.iter().enumerate() {
            let Some(scan) = scan else { continue };
            let (r0, r1) = scan.rows();
            let (r0, r1) = (r0.max(0) as usize, (r1.min(h as i64)).max(0) as usize);
            if r0 < r1 {
                for bucket in &mut buckets[r0 / BAND..=(r1 - 1) / BAND] {
                    bucket.push(t as u32);
                }
            }
        }
        data.par_chunks_mut(BAND * w * oc)
            .zip(buckets.par_iter())
            .enumerate()
            .for_each(|(band, (rows, bucket))| {
                let y_start = band * BAND;
                let y_end = (y_start + BAND).min(h);
                for &t in bucket {
                    let scan = self.scans[t as usize]
                        .as_ref()
                        .expect("bucketed triangles have a scan");
                    let (r0, r1) = scan.rows();
                    for y in
                        (r0.max(y_start as i64) as usize)..(r1.min(y_end as i64).max(0) as usize)
                    {
                        let (x0, x1) = scan.span(y as i64);
                        let (x0, x1) = (x0.max(0) as usize, x1.min(w as i64).max(0) as usize);
                        if x0 < x1 {
                            let row = &mut rows[(y - y_start) * w * oc..(y - y_start + 1) * w * oc];
                            fill(t as usize, y, x0, &mut row[x0 * oc..x1 * oc]);
                        }
                    }
                }
            });
    }
}
