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
use crate::raster::affine_triangles::{affine_between, start_of, AffineTriangles};
use crate::raster::image_warp::{Warp, WarpSettings, Warped};
use crate::raster::span::{affine_span, Span};
use crate::raster::{Image, ImageView, Interpolation, Sample};
use crate::triangulation::{delaunay, locate, Triangulation};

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
    pub fn warp<'v, T: Sample>(
        &self,
        img: impl Into<ImageView<'v, T>>,
        interpolation: Interpolation,
        add_alpha: bool,
    ) -> Image<T> {
        let img = img.into();
        let settings = WarpSettings {
            interpolation,
            antialias: self.antialias,
            add_alpha,
            ..WarpSettings::default()
        };
        self.warp_image(img, &settings).image
    }

    /// Warps `img` into `out` (any size; its channels must be the input's, or one more for
    /// an added alpha channel). Pixels outside the hull are left as they are.
    ///
    /// # Panics
    /// When `out.channels` is neither `img.channels` nor `img.channels + 1`.
    pub fn warp_into<'v, T: Sample>(
        &self,
        img: impl Into<ImageView<'v, T>>,
        out: &mut Image<T>,
        interpolation: Interpolation,
    ) {
        let img = img.into();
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
    pub fn warp_blend<'v, T: Sample>(
        &self,
        img_a: impl Into<ImageView<'v, T>>,
        img_b: impl Into<ImageView<'v, T>>,
        sources_b: &[Point2],
        t: f64,
        interpolation: Interpolation,
    ) -> Image<T> {
        let img_a = img_a.into();
        let img_b = img_b.into();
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
            let (ma, mb) = (triangles.map(tri), &maps_b[tri]);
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

impl PiecewiseAffine {
    /// Draws the destination triangulation (user points' and anchors' edges alike) over
    /// `img` in the overlay colour: the `--overlay` picture of the warp.
    pub fn draw_triangulation<T: Sample>(&self, img: &mut Image<T>) {
        let color = crate::raster::draw::overlay_color::<T>();
        let dst = &self.points.dst;
        for (a, b) in self.triangulation.edges() {
            crate::raster::draw::draw_line(img, dst[a as usize], dst[b as usize], &color);
        }
    }
}

impl Warp for PiecewiseAffine {
    /// The warp with `settings` (its anti-aliasing replaces [`PiecewiseAffine::antialias`];
    /// the tolerance is not used: the map is exact).
    fn warp_view<T: Sample>(&self, img: ImageView<'_, T>, settings: &WarpSettings) -> Warped<T> {
        let alpha = settings.add_alpha && !img.has_alpha();
        let mut out = Image::new(img.width, img.height, img.channels + usize::from(alpha));
        self.triangles
            .draw_into(img, &mut out, settings.interpolation, settings.antialias);
        Warped {
            image: out,
            max_deviation: 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::warp::Outside;

    /// An affine map of the plane.
    fn affine(p: Point2) -> Point2 {
        Point2::new(0.9 * p.x + 0.2 * p.y + 3.0, -0.1 * p.x + 1.1 * p.y - 2.0)
    }

    fn dst_points() -> Vec<Point2> {
        [
            (8.0, 6.0),
            (56.0, 5.0),
            (58.0, 42.0),
            (6.0, 40.0),
            (30.0, 22.0),
            (41.0, 30.0),
        ]
        .map(|(x, y)| Point2::new(x, y))
        .to_vec()
    }

    #[test]
    fn source_of_is_the_exact_map_inside_the_hull_and_none_outside() {
        let dst = dst_points();
        let src: Vec<Point2> = dst.iter().map(|&p| affine(p)).collect();
        let warp = PiecewiseAffine::new(
            ControlPoints::new(&src, &dst, 64, 48, Outside::Extend, 3).unwrap(),
        )
        .unwrap();
        // Points of one global affine map: every triangle's map is that map.
        for p in [(20.0, 15.0), (45.0, 35.0), (30.0, 22.0), (50.0, 10.0)] {
            let p = Point2::new(p.0, p.1);
            let s = warp.source_of(p).expect("inside the hull");
            let want = affine(p);
            assert!(
                (s.x - want.x).abs() < 1e-9 && (s.y - want.y).abs() < 1e-9,
                "{p:?}: {s:?}"
            );
        }
        assert_eq!(warp.source_of(Point2::new(1.0, 1.0)), None);
        assert_eq!(warp.source_of(Point2::new(63.0, 47.0)), None);
    }

    #[test]
    fn folded_triangles_are_reported_and_unfolded_ones_are_not() {
        let dst = dst_points();
        let src: Vec<Point2> = dst.iter().map(|&p| affine(p)).collect();
        let cp =
            |src: &[Point2]| ControlPoints::new(src, &dst, 64, 48, Outside::Extend, 3).unwrap();
        let fold_overs = |w: &PiecewiseAffine| {
            w.warnings()
                .iter()
                .filter(|w| matches!(w, WarpWarning::FoldOver { .. }))
                .count()
        };
        assert_eq!(fold_overs(&PiecewiseAffine::new(cp(&src)).unwrap()), 0);
        // The inner point pushed far past a corner: its triangles turn over.
        let mut folded = src.clone();
        folded[4] = Point2::new(90.0, 80.0);
        let w = PiecewiseAffine::new(cp(&folded)).unwrap();
        assert!(fold_overs(&w) >= 1, "{:?}", w.warnings());
    }

    #[test]
    fn warp_uses_its_interpolation_alpha_and_antialiasing() {
        // A 1-pixel checkerboard shrunk 3× and shifted by a fraction of a pixel: nearest,
        // bilinear and anti-aliased sampling all differ.
        let mut img = Image::<u8>::new(64, 48, 3);
        for (k, px) in img.data.chunks_exact_mut(3).enumerate() {
            let (x, y) = (k % 64, k / 64);
            px.fill(if (x + y) % 2 == 0 { 250 } else { 5 });
        }
        let dst = dst_points();
        let src: Vec<Point2> = dst
            .iter()
            .map(|p| Point2::new(3.0 * (p.x - 30.0) + 30.3, 3.0 * (p.y - 22.0) + 22.4))
            .collect();
        let mut warp = PiecewiseAffine::new(
            ControlPoints::new(&src, &dst, 64, 48, Outside::Extend, 3).unwrap(),
        )
        .unwrap();
        let by_settings = |w: &PiecewiseAffine, interpolation, antialias, add_alpha| {
            let settings = WarpSettings {
                interpolation,
                antialias,
                add_alpha,
                ..WarpSettings::default()
            };
            w.warp_image(&img, &settings).image
        };
        for antialias in [false, true] {
            warp.antialias = antialias;
            for (interp, alpha) in [
                (Interpolation::Nearest, true),
                (Interpolation::Bilinear, false),
                (Interpolation::Bicubic, true),
            ] {
                let out = warp.warp(&img, interp, alpha);
                assert_eq!(out.channels, if alpha { 4 } else { 3 });
                assert_eq!(out, by_settings(&warp, interp, antialias, alpha));
            }
        }
        // The settings change the picture, so the comparison above tells them apart.
        warp.antialias = false;
        let nearest = warp.warp(&img, Interpolation::Nearest, false);
        assert_ne!(nearest, warp.warp(&img, Interpolation::Bilinear, false));
        warp.antialias = true;
        assert_ne!(nearest, warp.warp(&img, Interpolation::Nearest, false));
    }

    #[test]
    fn warp_into_writes_the_hull_and_leaves_the_rest() {
        let mut img = Image::<u8>::new(64, 48, 3);
        for (k, v) in img.data.iter_mut().enumerate() {
            *v = (k * 7 % 251) as u8;
        }
        let dst = dst_points();
        let src: Vec<Point2> = dst.iter().map(|&p| affine(p)).collect();
        let warp = PiecewiseAffine::new(
            ControlPoints::new(&src, &dst, 64, 48, Outside::Extend, 3).unwrap(),
        )
        .unwrap();
        let plain = warp.warp(&img, Interpolation::Bilinear, false);
        let mut out = Image::<u8>::new(64, 48, 3);
        out.data.fill(77);
        warp.warp_into(&img, &mut out, Interpolation::Bilinear);
        // Every pixel is the plain warp's (written) or still 77 where the plain warp left 0
        // (outside the hull).
        let (mut inside, mut outside) = (0, 0);
        for (o, w) in out.data.chunks_exact(3).zip(plain.data.chunks_exact(3)) {
            if o == w {
                inside += 1;
            } else {
                assert!(o == [77; 3] && w == [0; 3], "{o:?} {w:?}");
                outside += 1;
            }
        }
        assert!(inside > 1000 && outside > 100, "{inside} {outside}");
    }

    #[test]
    fn a_blended_frame_at_its_ends_is_either_warp_for_any_channel_count() {
        // 600 px wide: spans longer than the blend's scratch chunks, for every channel count.
        let (w, h) = (600, 40);
        let dst: Vec<Point2> = [
            (10.0, 3.0),
            (590.0, 4.0),
            (585.0, 36.0),
            (12.0, 37.0),
            (300.0, 20.0),
            (420.0, 28.0),
        ]
        .map(|(x, y)| Point2::new(x, y))
        .to_vec();
        let src_a: Vec<Point2> = dst
            .iter()
            .map(|p| Point2::new(0.97 * p.x + 4.0, p.y + 0.02 * p.x - 3.0))
            .collect();
        let src_b: Vec<Point2> = dst
            .iter()
            .map(|p| Point2::new(p.x + 3.0 * (p.y / 7.0).sin(), p.y - 1.5))
            .collect();
        let cp = |src: &[Point2]| ControlPoints::new(src, &dst, w, h, Outside::Extend, 3).unwrap();
        let (warp_a, warp_b) = (
            PiecewiseAffine::new(cp(&src_a)).unwrap(),
            PiecewiseAffine::new(cp(&src_b)).unwrap(),
        );
        for c in 1..=4 {
            let image = |seed: usize| {
                let mut img = Image::<u8>::new(w, h, c);
                for (k, v) in img.data.iter_mut().enumerate() {
                    *v = ((k * 13 + seed) % 253) as u8;
                }
                img
            };
            let (a, b) = (image(0), image(99));
            for interp in [Interpolation::Nearest, Interpolation::Bilinear] {
                let at = |t| warp_a.warp_blend(&a, &b, &warp_b.points.src, t, interp);
                // Exact but for the fused 8-bit blend's rounding (bilinear RGB: ±1 level).
                let tolerance = u8::from(interp == Interpolation::Bilinear);
                let near = |x: &Image<u8>, y: &Image<u8>| {
                    x.data
                        .iter()
                        .zip(&y.data)
                        .map(|(p, q)| p.abs_diff(*q))
                        .max()
                };
                let (a0, a1) = (at(0.0), at(1.0));
                let (wa, wb) = (
                    warp_a.warp(&a, interp, false),
                    warp_b.warp(&b, interp, false),
                );
                assert!(near(&a0, &wa) <= Some(tolerance), "{c} {interp:?} t = 0");
                assert!(near(&a1, &wb) <= Some(tolerance), "{c} {interp:?} t = 1");
            }
        }
    }

    #[test]
    fn the_triangulation_is_drawn_along_its_edges() {
        let dst = dst_points();
        let warp = PiecewiseAffine::new(
            ControlPoints::new(&dst, &dst, 64, 48, Outside::Extend, 3).unwrap(),
        )
        .unwrap();
        let mut img = Image::<u8>::new(64, 48, 3);
        warp.draw_triangulation(&mut img);
        let lit = |p: Point2| {
            img.data[3 * (p.y.round() as usize * 64 + p.x.round() as usize)..][..3] != [0; 3]
        };
        let mut edges = 0;
        for (a, b) in warp.triangulation.edges() {
            let (a, b) = (dst[a as usize], dst[b as usize]);
            assert!(
                lit(Point2::new((a.x + b.x) / 2.0, (a.y + b.y) / 2.0)),
                "{a:?}–{b:?}"
            );
            edges += 1;
        }
        assert!(edges >= 9, "{edges}");
        // Far from every edge the picture is untouched.
        assert!(!lit(Point2::new(1.0, 46.0)));
    }
}
