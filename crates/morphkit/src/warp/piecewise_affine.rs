//! The piecewise affine warp, exactly as in the lecture.
//!
//! # Definition
//! Triangulate the destination points x′ᵢ (Delaunay). An output pixel p inside destination
//! triangle (x′₁, x′₂, x′₃) is written in barycentric coordinates, p = γx′₁ + αx′₂ + βx′₃,
//! and takes the input's value at γx₁ + αx₂ + βx₃, the same combination of the source
//! points. Inside each triangle this is one affine map, dst → src, so it is precomputed per
//! triangle (six numbers) and applied incrementally along each pixel row.
//!
//! # Algorithm and complexity
//! Each destination triangle is scan-converted once with exact fixed-point edge functions and
//! a top-left fill rule ([`triangle_scan`](crate::raster::triangle_scan)): every output pixel
//! inside the hull is written exactly once, with no per-pixel triangle lookup. Rows are cut
//! into bands that are processed in parallel. O(n log n) setup for n control points, then
//! O(pixels) with a small constant.
//!
//! # Failure modes
//! The map is continuous but kinks straight lines where they cross triangle edges (use the
//! thin-plate spline for a smooth warp). Where a source triangle has the opposite orientation
//! of its destination triangle the image folds over; such triangles are reported as
//! [`WarpWarning::FoldOver`] and still warped.
//!
//! ```
//! use morphkit::geom::Point2;
//! use morphkit::raster::{Image, Interpolation};
//! use morphkit::warp::{ControlPoints, Outside, PiecewiseAffine};
//! let img = Image::<u8>::new(64, 48, 3);
//! let src = [Point2::new(20.0, 20.0), Point2::new(40.0, 25.0), Point2::new(30.0, 35.0)];
//! let dst = [Point2::new(22.0, 18.0), Point2::new(40.0, 25.0), Point2::new(31.0, 36.0)];
//! let cp = ControlPoints::new(&src, &dst, 64, 48, Outside::Anchor, 3).unwrap();
//! let warp = PiecewiseAffine::new(cp).unwrap();
//! let out = warp.warp(&img, Interpolation::Bilinear, false);
//! assert_eq!((out.width, out.height, out.channels), (64, 48, 3));
//! ```

use super::{ControlPoints, WarpError, WarpWarning};
use crate::geom::{from_barycentric, orient2d, Point2};
use crate::raster::span::{affine_span, supersampled_span, Span};
use crate::raster::triangle_scan::ScanTriangle;
use crate::raster::{Image, Interpolation, Sample};
use crate::triangulation::{delaunay, locate, Triangulation};
use rayon::prelude::*;

/// Rows per parallel work item.
const BAND: usize = 16;

/// A piecewise affine warp, prepared once and applicable to any number of images.
#[derive(Clone, Debug)]
pub struct PiecewiseAffine {
    /// The control points (with anchors, if any).
    pub points: ControlPoints,
    /// The Delaunay triangulation of the destination points.
    pub triangulation: Triangulation,
    /// Per triangle, the affine map from destination to source and its scan conversion.
    triangles: AffineTriangles,
    warnings: Vec<WarpWarning>,
    /// Anti-alias where the warp shrinks the image: each triangle whose map stretches an
    /// output pixel over more than one source pixel (largest singular value σ of its linear
    /// part > 1) is supersampled with ⌈σ⌉² samples per pixel (at most 8²), a box filter over
    /// the pixel's footprint. Default value: false (the plain definition).
    pub antialias: bool,
}

/// The source position of pixel (x, y) under map `m`.
#[inline]
fn start_of(m: &[f64; 6], x: usize, y: usize) -> [f64; 2] {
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

impl PiecewiseAffine {
    /// Triangulates the destination points and prepares each triangle's map.
    pub fn new(points: ControlPoints) -> Result<Self, WarpError> {
        let triangulation = delaunay(&points.dst)?;
        let mut warnings = points.warnings.clone();
        let mut triangles = AffineTriangles::default();
        for tri in triangulation.iter() {
            let d = tri.map(|v| points.dst[v as usize]);
            let s = tri.map(|v| points.src[v as usize]);
            if orient2d(s[0], s[1], s[2]) <= 0.0 {
                warnings.push(WarpWarning::FoldOver { triangle: tri });
            }
            assert!(
                triangles.push(d, s),
                "Delaunay triangles have positive area"
            );
        }
        Ok(PiecewiseAffine {
            antialias: false,
            points,
            triangulation,
            triangles,
            warnings,
        })
    }

    /// Warnings from the control points and the triangulation (fold-overs).
    pub fn warnings(&self) -> &[WarpWarning] {
        &self.warnings
    }

    /// The source position of destination point `p`, exactly by the definition (point
    /// location and barycentric coordinates in f64); `None` outside the hull. This is the
    /// reference the fast warp is tested against.
    pub fn source_of(&self, p: Point2) -> Option<Point2> {
        let hit = locate(&self.points.dst, &self.triangulation, p, None)?;
        let s = self
            .triangulation
            .triangle(hit.triangle)
            .map(|v| self.points.src[v as usize]);
        Some(from_barycentric(hit.barycentric, s))
    }

    /// Warps `img` into an image of the same size. With `add_alpha` an image without alpha
    /// gets an alpha channel: opaque inside the hull, transparent (0) outside; pixels outside
    /// the hull are 0 in every channel either way.
    pub fn warp<T: Sample>(
        &self,
        img: &Image<T>,
        interpolation: Interpolation,
        add_alpha: bool,
    ) -> Image<T> {
        let channels = if add_alpha && !img.has_alpha() {
            img.channels + 1
        } else {
            img.channels
        };
        let mut out = Image::new(img.width, img.height, channels);
        self.warp_into(img, &mut out, interpolation);
        out
    }

    /// Warps `img` into `out` (any size; its channels must be the input's, or one more for
    /// an added alpha channel). Pixels outside the hull are left as they are.
    ///
    /// # Panics
    /// When `out.channels` is neither `img.channels` nor `img.channels + 1`.
    pub fn warp_into<T: Sample>(
        &self,
        img: &Image<T>,
        out: &mut Image<T>,
        interpolation: Interpolation,
    ) {
        self.triangles
            .draw_into(img, out, interpolation, self.antialias);
    }

    /// One fused morph frame: (1 − t)·A′ + t·B′, where A′ is `img_a` warped by this warp and
    /// B′ is `img_b` warped over the same destination triangulation from `sources_b` (one per
    /// control point, anchors included, in the order of `self.points.src`). One scan of the
    /// triangles, both images sampled per span and blended before the single write.
    ///
    /// # Panics
    /// When `sources_b` has a different length from the control points, or the images differ
    /// in size or channels.
    pub fn warp_blend<T: Sample>(
        &self,
        img_a: &Image<T>,
        img_b: &Image<T>,
        sources_b: &[Point2],
        t: f64,
        interpolation: Interpolation,
    ) -> Image<T> {
        assert_eq!(
            sources_b.len(),
            self.points.src.len(),
            "one source per control point"
        );
        assert!(
            (img_a.width, img_a.height, img_a.channels)
                == (img_b.width, img_b.height, img_b.channels),
            "same image shapes"
        );
        let triangles = &self.triangles;
        let maps_b: Vec<[f64; 6]> = self
            .triangulation
            .iter()
            .map(|tri| {
                let d = tri.map(|v| self.points.dst[v as usize]);
                affine_between(d, tri.map(|v| sources_b[v as usize]))
                    .expect("Delaunay triangles have positive area")
            })
            .collect();
        let (w, h, c) = (img_a.width, img_a.height, img_a.channels);
        let mut out = Image::new(w, h, c);
        let tb = (t.clamp(0.0, 1.0) * 65536.0).round() as u32;
        const CHUNK: usize = 1024; // samples per scratch buffer (a multiple of 1, 2, 3 and 4)
        let chunk_pixels = CHUNK / c / 4 * 4;
        let t8 = (t.clamp(0.0, 1.0) * 256.0).round() as u32;
        let fused = interpolation == Interpolation::Bilinear && !img_a.has_alpha();
        triangles.for_each_span(&mut out.data, w, h, c, |tri, y, x0, pixels| {
            let (ma, mb) = (&triangles.maps[tri], &maps_b[tri]);
            let spans = [
                (start_of(ma, x0, y), [ma[0], ma[3]]),
                (start_of(mb, x0, y), [mb[0], mb[3]]),
            ];
            // 8-bit RGB: both samplings and the blend in one vector loop over a run of whole
            // groups of 8; the pixels before and after it sample into scratch and blend.
            let fused = if fused {
                T::bilinear_blend_span(img_a, img_b, pixels, spans, t8)
            } else {
                0..0
            };
            let (head, rest) = pixels.split_at_mut(fused.start * c);
            let tail = &mut rest[fused.len() * c..];
            for (first, part) in [(0, head), (fused.end, tail)] {
                if part.is_empty() {
                    continue;
                }
                let mut a = [T::default(); CHUNK];
                let mut b = [T::default(); CHUNK];
                for (k, part) in part.chunks_mut(chunk_pixels * c).enumerate() {
                    let x = x0 + first + k * chunk_pixels;
                    let len = part.len();
                    affine_span(
                        img_a,
                        Span {
                            out: &mut a[..len],
                            out_channels: c,
                            start: start_of(ma, x, y),
                            step: [ma[0], ma[3]],
                        },
                        interpolation,
                    );
                    affine_span(
                        img_b,
                        Span {
                            out: &mut b[..len],
                            out_channels: c,
                            start: start_of(mb, x, y),
                            step: [mb[0], mb[3]],
                        },
                        interpolation,
                    );
                    for ((o, u), v) in part.iter_mut().zip(&a[..len]).zip(&b[..len]) {
                        *o = T::blend(*u, *v, tb);
                    }
                }
            }
        });
        out
    }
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
    /// pixel are supersampled (see [`PiecewiseAffine::antialias`]).
    ///
    /// # Panics
    /// When `out.channels` is neither `img.channels` nor `img.channels + 1`.
    pub fn draw_into<T: Sample>(
        &self,
        img: &Image<T>,
        out: &mut Image<T>,
        interpolation: Interpolation,
        antialias: bool,
    ) {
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
    fn for_each_span<T: Send>(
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
