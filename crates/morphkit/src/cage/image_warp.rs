//! An image warped by moving a polygon cage: the content at x moves to
//! x′ = Σᵢ wᵢ(x) vᵢ′ (+ Σⱼ ψⱼ(x) sⱼ nⱼ′ for Green coordinates).
//!
//! # Algorithm
//! The map is *forward* (source → output), so it is drawn as a mesh: a triangle mesh of the
//! source region is mapped through the coordinates vertex by vertex, and each mapped
//! triangle is scan-converted with the warp module's triangle rasteriser (exact fixed-point
//! edge functions, top-left fill rule: [`AffineTriangles`], the drawing half of the piecewise
//! affine warp), every covered pixel sampling the input at its barycentric source position.
//! The mapped mesh tiles the image of the source region without gaps, so no pixel inside it
//! is left undefined.
//!
//! The mesh is refined adaptively until it is within `tolerance` of the exact map. The
//! decision is made **per edge**, from the edge alone: an edge is split at its midpoint when
//! it is longer than 32 px in the source, or when the exact map at ¼, ½ and ¾ along it
//! deviates from the mapped chord by more than half the tolerance (and its image is longer
//! than ¼ px). A triangle whose edges split is divided by the split pattern (one, two or three
//! midpoints: 2, 3 or 4 children), and the children are refined in turn. Since a shared edge
//! makes the same decision from both sides, the mesh stays conforming — no T-junctions, so no
//! cracks. The deviation is then *measured* at the checks of the accepted edges and at each
//! final triangle's centroid and returned (the tests also check random points of every
//! triangle); the remaining half of the tolerance covers deviations between check points of
//! a smooth map.
//!
//! # The source region and what lies outside it
//! - [`CageOutside::Extend`]: the whole image frame [−½, w − ½] × [−½, h − ½] is meshed (a
//!   32 px grid) and mapped. Only for mean value coordinates, which are defined everywhere:
//!   the content outside the cage moves too (smoothly, by MVC's extrapolation), and the
//!   image frame in general moves with it; output pixels no mapped triangle reaches are
//!   transparent (black without alpha).
//! - [`CageOutside::Transparent`]: only the inside of the rest cage is meshed (ear clipping,
//!   then refinement) and drawn; every other pixel is transparent (black without alpha).
//! - [`CageOutside::Keep`]: as `Transparent`, drawn over a copy of the input, so the
//!   background stays where it is (and the original content inside the rest cage shows
//!   wherever the deformed cage no longer covers it).
//!
//! Green coordinates are defined only inside the cage, so `Extend` is refused for them. With
//! mean value coordinates the mapped cage boundary is exactly the deformed cage (MVC
//! interpolate linearly along edges); Green coordinates do not interpolate, so the drawn
//! region is close to, not exactly, the deformed cage.
//!
//! # A bounded mesh
//! Refinement stops at a budget of triangles (2¹⁸, or one per 16 pixels of a bigger image).
//! A cage vertex dragged far away (x = 10⁵ … 10⁹) makes the map huge and steep, and
//! refinement to the tolerance would need billions of triangles; when the budget runs out,
//! the mesh is rebuilt with a floor on the edge length in the source, chosen so that it fits
//! (edges at the floor are not split, whatever their deviation, and are measured like every
//! accepted edge). The floor is a property of the edge alone, so the mesh stays conforming.
//! [`CageWarp::max_deviation`] then says how close the mesh came, and
//! [`CageWarp::budget_reached`] that the tolerance could not be asked for.
//!
//! # Failure modes
//! Where the deformation folds (a mapped triangle flips orientation, e.g. when the deformed
//! cage self-intersects) the output shows whichever layer is drawn last; such triangles are
//! counted in [`CageWarp::fold_overs`]. Near a cage vertex the MVC map is only continuous,
//! so refinement goes down to the ¼ px floor there.
//!
//! # Complexity
//! O(n) per map evaluation for an n-vertex cage, a few evaluations per mesh edge; meshes are
//! refined in parallel per initial triangle; drawing is O(pixels), in parallel bands.
//!
//! ```
//! use morphkit::cage::{Cage2, CageOutside, CageWarp, MeanValue2};
//! use morphkit::geom::Point2;
//! use morphkit::raster::{Image, Interpolation};
//! let rect = [(8.0, 8.0), (56.0, 8.0), (56.0, 40.0), (8.0, 40.0)].map(|(x, y)| Point2::new(x, y));
//! let mvc = MeanValue2::new(&Cage2 { vertices: rect.to_vec() }).unwrap();
//! let mut moved = rect.to_vec();
//! moved[2].x += 6.0; // drag one corner
//! let warp = CageWarp::new(&mvc, &moved, 64, 48, CageOutside::Keep, 0.25).unwrap();
//! assert!(warp.max_deviation <= 0.25 && warp.fold_overs == 0);
//! let out = warp.warp(&Image::<u8>::new(64, 48, 3), Interpolation::Bilinear, false);
//! assert_eq!((out.width, out.height, out.channels), (64, 48, 3));
//! ```

use super::polygon::ear_clipping;
use super::{check_deformed, CageError, Coordinates2};
use crate::geom::{barycentric, from_barycentric, orient2d, Point2};
use crate::raster::affine_triangles::AffineTriangles;
use crate::raster::image_warp::{Warp, WarpSettings, Warped};
use crate::raster::{Image, ImageView, Interpolation, Sample};
use rayon::prelude::*;
use std::sync::atomic::{AtomicIsize, Ordering};

/// Edges longer than this in the source (pixels) are always split.
const MAX_EDGE: f64 = 32.0;
/// Edges whose image is at most this long (output pixels) are not split further.
const MIN_EDGE: f64 = 0.25;
/// An edge is accepted when its checks deviate by at most this fraction of the tolerance.
const ACCEPT: f64 = 0.5;
/// Safety bound on the refinement depth (a 32 px edge reaches ¼ px in 7 halvings).
const MAX_DEPTH: u32 = 40;
/// The smallest triangle budget (module docs: a bounded mesh).
const MIN_BUDGET: usize = 1 << 18;
/// Images bigger than [`MIN_BUDGET`] × this many pixels get one triangle per this many pixels.
const PIXELS_PER_TRIANGLE: usize = 16;

/// What the warp does outside the rest cage (module docs). Default value: transparent.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum CageOutside {
    /// Map the whole image frame (mean value coordinates only).
    Extend,
    /// Warp the inside of the cage; everything else is transparent (black without alpha).
    #[default]
    Transparent,
    /// Warp the inside of the cage over a copy of the input.
    Keep,
}

/// One triangle of the refined mesh: its source positions and where the map takes them,
/// both positively oriented unless the map folds there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MappedTriangle {
    pub source: [Point2; 3],
    pub mapped: [Point2; 3],
}

/// A cage warp prepared for one image size: the refined, mapped mesh (module docs).
#[derive(Clone, Debug)]
pub struct CageWarp {
    /// The mesh, in drawing order.
    pub triangles: Vec<MappedTriangle>,
    /// How many mapped triangles have the opposite orientation of their source: where the
    /// warp folds the image over itself.
    pub fold_overs: usize,
    /// The largest deviation of the mesh from the exact map measured at the check points
    /// (output pixels; module docs).
    pub max_deviation: f64,
    /// True when refinement ran into its triangle budget (module docs: a bounded mesh): the
    /// mesh was made coarser than the tolerance asks, and `max_deviation` says how close it is.
    pub budget_reached: bool,
    /// What happens outside the cage.
    pub outside: CageOutside,
    /// Anti-alias where the warp shrinks the image: triangles whose map stretches an output
    /// pixel over more than one source pixel are supersampled (as
    /// [`supersampling`](crate::raster::affine_triangles::supersampling)). Default value: false.
    pub antialias: bool,
    drawing: AffineTriangles,
}

/// The map, the refinement's criteria and its budget.
struct Map<'a> {
    coords: &'a dyn Coordinates2,
    basis: Vec<Point2>,
    tolerance: f64,
    /// Edges at most this long in the source are not split.
    floor: f64,
    /// Triangles the mesh may still take; refinement gives up when it runs out.
    left: AtomicIsize,
}

impl Map<'_> {
    fn at(&self, x: Point2, scratch: &mut [f64]) -> Point2 {
        self.coords.map(&self.basis, x, scratch)
    }

    /// The split decision for edge (p, q) with images (fp, fq): `Some((midpoint, its
    /// image))` when it splits, else `None`; also raises `worst` to the deviation of an
    /// accepted edge. Symmetric in the two ends, so both triangles of an edge agree.
    fn split(
        &self,
        (p, fp): (Point2, Point2),
        (q, fq): (Point2, Point2),
        scratch: &mut [f64],
        worst: &mut f64,
    ) -> Option<(Point2, Point2)> {
        // Canonical order, so that the check points are bit-identical from either side.
        let ((p, fp), (q, fq)) = if (p.x, p.y) <= (q.x, q.y) {
            ((p, fp), (q, fq))
        } else {
            ((q, fq), (p, fp))
        };
        let at_t = |t: f64| Point2::new(p.x + t * (q.x - p.x), p.y + t * (q.y - p.y));
        let mid = Point2::new(0.5 * (p.x + q.x), 0.5 * (p.y + q.y));
        let fmid = self.at(mid, scratch);
        let source_len = p.distance_squared(q).sqrt();
        let at_floor = source_len <= self.floor;
        if source_len > MAX_EDGE && !at_floor {
            return Some((mid, fmid));
        }
        if fp.distance_squared(fq).sqrt() <= MIN_EDGE && !at_floor {
            return None;
        }
        let mut deviation = 0.0f64;
        for (t, f) in [
            (0.25, self.at(at_t(0.25), scratch)),
            (0.5, fmid),
            (0.75, self.at(at_t(0.75), scratch)),
        ] {
            let chord = Point2::new(fp.x + t * (fq.x - fp.x), fp.y + t * (fq.y - fp.y));
            deviation = deviation.max(chord.distance_squared(f).sqrt());
        }
        if deviation > self.tolerance * ACCEPT && !at_floor {
            Some((mid, fmid))
        } else {
            *worst = worst.max(deviation);
            None
        }
    }

    /// Refines one positively oriented source triangle (with its images) into `out`.
    /// Returns false when the triangle budget ran out (the mesh is then incomplete).
    fn refine(
        &self,
        s: [Point2; 3],
        f: [Point2; 3],
        depth: u32,
        scratch: &mut [f64],
        worst: &mut f64,
        out: &mut Vec<MappedTriangle>,
    ) -> bool {
        if self.left.load(Ordering::Relaxed) <= 0 {
            return false;
        }
        let mids: [Option<(Point2, Point2)>; 3] = if depth >= MAX_DEPTH {
            [None; 3]
        } else {
            std::array::from_fn(|k| {
                let l = (k + 1) % 3;
                self.split((s[k], f[k]), (s[l], f[l]), scratch, worst)
            })
        };
        let v = |k: usize| (s[k % 3], f[k % 3]);
        let mut children: Vec<[(Point2, Point2); 3]> = Vec::with_capacity(4);
        match mids.iter().filter(|m| m.is_some()).count() {
            0 => {
                // Measure at the centroid.
                let c = Point2::new(
                    (s[0].x + s[1].x + s[2].x) / 3.0,
                    (s[0].y + s[1].y + s[2].y) / 3.0,
                );
                let lin = Point2::new(
                    (f[0].x + f[1].x + f[2].x) / 3.0,
                    (f[0].y + f[1].y + f[2].y) / 3.0,
                );
                *worst = worst.max(self.at(c, scratch).distance_squared(lin).sqrt());
                out.push(MappedTriangle {
                    source: s,
                    mapped: f,
                });
                return self.left.fetch_sub(1, Ordering::Relaxed) > 0;
            }
            3 => {
                let m = mids.map(|m| m.expect("all three split"));
                children.extend([
                    [v(0), m[0], m[2]],
                    [m[0], v(1), m[1]],
                    [m[2], m[1], v(2)],
                    [m[0], m[1], m[2]],
                ]);
            }
            1 => {
                let k = mids.iter().position(|m| m.is_some()).expect("one split");
                let m = mids[k].expect("split");
                children.extend([[v(k), m, v(k + 2)], [m, v(k + 1), v(k + 2)]]);
            }
            _ => {
                // Edge k unsplit; edges k + 1 (from vertex k + 1) and k + 2 split.
                let k = mids.iter().position(|m| m.is_none()).expect("one unsplit");
                let (a, b, c) = (v(k), v(k + 1), v(k + 2));
                let (mb, mc) = (
                    mids[(k + 1) % 3].expect("split"),
                    mids[(k + 2) % 3].expect("split"),
                );
                // Triangle (a, b, c) with midpoints mb on b–c and mc on c–a: the corner
                // (mc, mb, c) and the quad (a, b, mb, mc), cut along its shorter diagonal.
                children.push([mc, mb, c]);
                if a.0.distance_squared(mb.0) <= b.0.distance_squared(mc.0) {
                    children.extend([[a, b, mb], [a, mb, mc]]);
                } else {
                    children.extend([[a, b, mc], [b, mb, mc]]);
                }
            }
        }
        children.into_iter().all(|child| {
            self.refine(
                child.map(|c| c.0),
                child.map(|c| c.1),
                depth + 1,
                scratch,
                worst,
                out,
            )
        })
    }

    /// The mesh of `initial` refined (module docs) with this map's floor, and the largest
    /// deviation measured; `None` when it needs more triangles than the budget.
    fn mesh(&self, initial: &[[Point2; 3]]) -> Option<(Vec<MappedTriangle>, f64)> {
        let refined: Vec<Option<(Vec<MappedTriangle>, f64)>> = initial
            .par_iter()
            .map(|&s| {
                let mut scratch = vec![0.0; self.coords.len()];
                let f = s.map(|p| self.at(p, &mut scratch));
                let (mut out, mut worst) = (Vec::new(), 0.0);
                self.refine(s, f, 0, &mut scratch, &mut worst, &mut out)
                    .then_some((out, worst))
            })
            .collect();
        let mut triangles = Vec::new();
        let mut max_deviation = 0.0f64;
        for r in refined {
            let (t, worst) = r?;
            triangles.extend(t);
            max_deviation = max_deviation.max(worst);
        }
        Some((triangles, max_deviation))
    }
}

impl CageWarp {
    /// Builds the refined mesh for a `width` × `height` image from the rest cage's
    /// coordinates and the deformed cage (same vertex count and order), within `tolerance`
    /// output pixels of the exact map (module docs).
    ///
    /// # Errors
    /// A deformed cage with another vertex count or a non-finite vertex; an empty image; a
    /// tolerance that is not a positive number; [`CageOutside::Extend`] with coordinates not
    /// defined outside the cage (Green).
    pub fn new(
        coords: &dyn Coordinates2,
        deformed: &[Point2],
        width: usize,
        height: usize,
        outside: CageOutside,
        tolerance: f64,
    ) -> Result<Self, CageError> {
        let rest = coords.rest_vertices();
        check_deformed(rest.len(), deformed)?;
        if width == 0 || height == 0 {
            return Err(CageError::Invalid(format!(
                "the image is empty ({width} × {height})"
            )));
        }
        if !(tolerance > 0.0 && tolerance.is_finite()) {
            return Err(CageError::Invalid(format!(
                "tolerance {tolerance}: expected a positive number of pixels"
            )));
        }
        let (w, h) = (width as f64 - 0.5, height as f64 - 0.5);
        let corners = [
            Point2::new(-0.5, -0.5),
            Point2::new(w, -0.5),
            Point2::new(w, h),
            Point2::new(-0.5, h),
        ];
        if outside == CageOutside::Extend && !corners.iter().all(|&c| coords.defined_at(c)) {
            return Err(CageError::Invalid(
                "these coordinates are defined only inside the cage (Green coordinates), so the \
                 image outside it cannot be mapped; keep the outside or make it transparent"
                    .into(),
            ));
        }
        let initial = match outside {
            CageOutside::Extend => frame_grid(width, height),
            _ => ear_clipping(rest)
                .iter()
                .map(|t| t.map(|i| rest[i as usize]))
                .collect(),
        };
        let budget = MIN_BUDGET.max(width.saturating_mul(height) / PIXELS_PER_TRIANGLE);
        let mut map = Map {
            coords,
            basis: coords.basis(deformed),
            tolerance,
            floor: MIN_EDGE / 16.0,
            left: AtomicIsize::new(budget as isize),
        };
        let mut budget_reached = false;
        let (triangles, max_deviation) = loop {
            if let Some(mesh) = map.mesh(&initial) {
                break mesh;
            }
            // Over budget: a floor at which a uniform mesh of the source area takes a
            // sixteenth of the budget (triangles of side L have area ≥ L²/8 or so), doubled
            // until the mesh fits.
            let area: f64 = initial
                .iter()
                .map(|t| 0.5 * orient2d(t[0], t[1], t[2]).abs())
                .sum();
            let fitting = (16.0 * 8.0 * area / budget as f64).sqrt();
            map.floor = if budget_reached {
                2.0 * map.floor
            } else {
                fitting.max(2.0 * map.floor)
            };
            map.left = AtomicIsize::new(budget as isize);
            budget_reached = true;
        };
        let mut drawing = AffineTriangles::default();
        let mut fold_overs = 0;
        for t in &triangles {
            let [a, b, c] = t.mapped;
            fold_overs += usize::from(orient2d(a, b, c) < 0.0);
            drawing.push(t.mapped, t.source);
        }
        Ok(CageWarp {
            triangles,
            fold_overs,
            max_deviation,
            budget_reached,
            outside,
            antialias: false,
            drawing,
        })
    }

    /// The piecewise linear map at source point `x` when `x` lies in a mesh triangle
    /// (the first that contains it): what the drawn image shows, for measuring it against the
    /// exact map.
    pub fn mesh_map(&self, x: Point2) -> Option<Point2> {
        self.triangles.iter().find_map(|t| {
            let l = barycentric(x, t.source)?;
            l.iter()
                .all(|&l| l >= -1e-12)
                .then(|| from_barycentric(l, t.mapped))
        })
    }

    /// Warps `img` (of the size the warp was built for; another size works but the mesh
    /// covers the frame it was built for). Outside the mapped region: the input
    /// ([`CageOutside::Keep`]) or 0 in every channel; with `add_alpha` and
    /// [`CageOutside::Extend`] or [`CageOutside::Transparent`] an image without alpha gets an
    /// alpha channel, opaque where the mesh is drawn.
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
}

/// The image frame cut into a grid of cells of at most [`MAX_EDGE`] px, two positively
/// oriented triangles each.
fn frame_grid(width: usize, height: usize) -> Vec<[Point2; 3]> {
    let (w, h) = (width as f64, height as f64);
    let (nx, ny) = (
        (w / MAX_EDGE).ceil().max(1.0) as usize,
        (h / MAX_EDGE).ceil().max(1.0) as usize,
    );
    let node = |i: usize, j: usize| {
        Point2::new(
            -0.5 + w * i as f64 / nx as f64,
            -0.5 + h * j as f64 / ny as f64,
        )
    };
    let mut tris = Vec::with_capacity(2 * nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            let (a, b, c, d) = (
                node(i, j),
                node(i + 1, j),
                node(i + 1, j + 1),
                node(i, j + 1),
            );
            for t in [[a, b, c], [a, c, d]] {
                tris.push(if orient2d(t[0], t[1], t[2]) > 0.0 {
                    t
                } else {
                    [t[0], t[2], t[1]]
                });
            }
        }
    }
    tris
}

/// Warps `img` by moving the cage of `coords` to `deformed`: [`CageWarp::new`] then
/// [`CageWarp::warp`]. Returns the image and the prepared warp (its fold-over count and
/// measured deviation).
pub fn warp_image_by_cage<'v, T: Sample>(
    coords: &dyn Coordinates2,
    deformed: &[Point2],
    img: impl Into<ImageView<'v, T>>,
    outside: CageOutside,
    interpolation: Interpolation,
    tolerance: f64,
) -> Result<(Image<T>, CageWarp), CageError> {
    let img = img.into();
    let warp = CageWarp::new(coords, deformed, img.width, img.height, outside, tolerance)?;
    let out = warp.warp(img, interpolation, true);
    Ok((out, warp))
}

impl Warp for CageWarp {
    /// [`CageWarp::warp`] with `settings`' interpolation, anti-aliasing and alpha; the mesh
    /// was refined to the tolerance given to [`CageWarp::new`], and
    /// [`max_deviation`](Warped::max_deviation) is the one measured then.
    fn warp_view<T: Sample>(&self, img: ImageView<'_, T>, settings: &WarpSettings) -> Warped<T> {
        let mut out = if self.outside == CageOutside::Keep {
            img.to_image()
        } else {
            let alpha = settings.add_alpha && !img.has_alpha();
            Image::new(img.width, img.height, img.channels + usize::from(alpha))
        };
        self.drawing
            .draw_into(img, &mut out, settings.interpolation, settings.antialias);
        Warped {
            image: out,
            max_deviation: self.max_deviation,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cage::polygon::{locate_in_polygon, PointInPolygon};
    use crate::cage::{Cage2, Green2, MeanValue2};
    use crate::random::Rng;

    fn pts(v: &[(f64, f64)]) -> Vec<Point2> {
        v.iter().map(|&(x, y)| Point2::new(x, y)).collect()
    }

    /// A rectangle cage with midpoints on its long sides, and the same cage bent: the
    /// midpoints pushed down by 12 px, the right side sheared.
    fn bend() -> (Vec<Point2>, Vec<Point2>) {
        let rest = pts(&[
            (10.0, 12.0),
            (40.0, 12.0),
            (70.0, 12.0),
            (70.0, 50.0),
            (40.0, 50.0),
            (10.0, 50.0),
        ]);
        let mut moved = rest.clone();
        moved[1].y += 12.0;
        moved[4].y += 12.0;
        moved[2].x += 5.0;
        moved[3].x -= 4.0;
        (rest, moved)
    }

    fn picture(w: usize, h: usize) -> Image<u8> {
        let mut img = Image::<u8>::new(w, h, 3);
        for (i, v) in img.data.iter_mut().enumerate() {
            let (x, y, c) = ((i / 3) % w, i / 3 / w, i % 3);
            *v = ((x * 13 + y * 7 + c * 80) % 251) as u8;
        }
        img
    }

    /// The largest |mesh − exact| over `per` random points of every triangle.
    fn measured(
        warp: &CageWarp,
        coords: &dyn Coordinates2,
        deformed: &[Point2],
        per: usize,
    ) -> f64 {
        let basis = coords.basis(deformed);
        let mut scratch = vec![0.0; coords.len()];
        let mut rng = Rng::new(7);
        let mut worst = 0.0f64;
        for t in &warp.triangles {
            for _ in 0..per {
                let (mut a, mut b) = (rng.uniform(), rng.uniform());
                if a + b > 1.0 {
                    (a, b) = (1.0 - a, 1.0 - b);
                }
                let l = [1.0 - a - b, a, b];
                let (x, lin) = (from_barycentric(l, t.source), from_barycentric(l, t.mapped));
                worst = worst.max(
                    coords
                        .map(&basis, x, &mut scratch)
                        .distance_squared(lin)
                        .sqrt(),
                );
            }
        }
        worst
    }

    #[test]
    fn the_mesh_is_within_the_tolerance_of_the_exact_map() {
        let (rest, moved) = bend();
        let mvc = MeanValue2::new(&Cage2 {
            vertices: rest.clone(),
        })
        .unwrap();
        let green = Green2::new(&Cage2 { vertices: rest }).unwrap();
        for (coords, outside) in [
            (&mvc as &dyn Coordinates2, CageOutside::Extend),
            (&mvc, CageOutside::Transparent),
            (&green, CageOutside::Keep),
        ] {
            for tolerance in [0.5, 0.1] {
                let warp = CageWarp::new(coords, &moved, 80, 64, outside, tolerance).unwrap();
                let worst = measured(&warp, coords, &moved, 6);
                assert!(
                    worst <= tolerance && warp.max_deviation <= tolerance,
                    "{outside:?} at {tolerance}: random points {worst}, checks {}",
                    warp.max_deviation
                );
                assert_eq!(warp.fold_overs, 0);
            }
        }
    }

    #[test]
    fn an_unmoved_cage_gives_the_input_back() {
        let (rest, _) = bend();
        let img = picture(80, 64);
        let mvc = MeanValue2::new(&Cage2 {
            vertices: rest.clone(),
        })
        .unwrap();
        let green = Green2::new(&Cage2 {
            vertices: rest.clone(),
        })
        .unwrap();
        for (coords, outside) in [
            (&mvc as &dyn Coordinates2, CageOutside::Extend),
            (&mvc, CageOutside::Keep),
            (&green, CageOutside::Keep),
        ] {
            let (out, _) =
                warp_image_by_cage(coords, &rest, &img, outside, Interpolation::Bilinear, 0.25)
                    .unwrap();
            let out = if out.channels == 4 {
                // Extend adds an alpha channel: opaque everywhere (the frame maps onto itself).
                assert!(out.data.chunks(4).all(|p| p[3] == 255), "{outside:?}");
                Image {
                    channels: 3,
                    data: out.data.chunks(4).flat_map(|p| p[..3].to_vec()).collect(),
                    ..out
                }
            } else {
                out
            };
            let diff = out
                .data
                .iter()
                .zip(&img.data)
                .map(|(&a, &b)| a.abs_diff(b))
                .max()
                .unwrap();
            assert!(diff <= 1, "{outside:?}: {diff}");
        }
    }

    #[test]
    fn every_pixel_inside_the_deformed_cage_is_drawn_and_content_moves_with_the_cage() {
        let (rest, moved) = bend();
        let mvc = MeanValue2::new(&Cage2 {
            vertices: rest.clone(),
        })
        .unwrap();
        let mut img = Image::<u8>::new(80, 64, 1);
        let dot = Point2::new(40.0, 30.0);
        img.data[30 * 80 + 40] = 255;
        let (out, warp) = warp_image_by_cage(
            &mvc,
            &moved,
            &img,
            CageOutside::Transparent,
            Interpolation::Bilinear,
            0.25,
        )
        .unwrap();
        assert_eq!(out.channels, 2);
        for y in 0..64 {
            for x in 0..80 {
                let p = Point2::new(x as f64, y as f64);
                let opaque = out.data[(y * 80 + x) * 2 + 1] == 255;
                match locate_in_polygon(&moved, p) {
                    PointInPolygon::Inside => assert!(opaque, "({x}, {y}) inside is undefined"),
                    PointInPolygon::Outside => assert!(!opaque, "({x}, {y}) outside is drawn"),
                    PointInPolygon::OnBoundary => {}
                }
            }
        }
        // The bright pixel lands where the exact map takes it.
        let expected = mvc.map(&moved, dot, &mut [0.0; 6]);
        let brightest = (0..80 * 64).max_by_key(|&i| out.data[2 * i]).unwrap();
        let (bx, by) = ((brightest % 80) as f64, (brightest / 80) as f64);
        assert!(
            (bx - expected.x).abs() <= 1.0 && (by - expected.y).abs() <= 1.0,
            "{bx} {by} vs {expected:?}"
        );
        assert!(warp.triangles.len() > 4);
    }

    #[test]
    fn a_vertex_dragged_far_away_gives_a_bounded_mesh_that_says_how_close_it_is() {
        let (rest, moved) = bend();
        let mvc = MeanValue2::new(&Cage2 {
            vertices: rest.clone(),
        })
        .unwrap();
        let mut far = moved.clone();
        far[2].x = 1e9;
        let start = std::time::Instant::now();
        let warp = CageWarp::new(&mvc, &far, 80, 64, CageOutside::Transparent, 0.05).unwrap();
        assert!(warp.budget_reached);
        assert!(
            warp.triangles.len() <= MIN_BUDGET,
            "{}",
            warp.triangles.len()
        );
        // The deviation is measured, and far from the tolerance: the caller can tell.
        assert!(warp.max_deviation > 0.05, "{}", warp.max_deviation);
        assert!(start.elapsed().as_secs() < 60, "{:?}", start.elapsed());
        // An ordinary deformation stays within the budget and the tolerance.
        let warp = CageWarp::new(&mvc, &moved, 80, 64, CageOutside::Transparent, 0.05).unwrap();
        assert!(!warp.budget_reached && warp.max_deviation <= 0.05);
    }

    #[test]
    fn fold_overs_are_counted_and_bad_requests_rejected() {
        let (rest, mut moved) = bend();
        let mvc = MeanValue2::new(&Cage2 {
            vertices: rest.clone(),
        })
        .unwrap();
        // Pull the top midpoint far below the bottom edge: the cage turns inside out there.
        moved[1].y = 90.0;
        let warp = CageWarp::new(&mvc, &moved, 80, 64, CageOutside::Transparent, 0.5).unwrap();
        assert!(warp.fold_overs > 0);
        let green = Green2::new(&Cage2 {
            vertices: rest.clone(),
        })
        .unwrap();
        let e = CageWarp::new(&green, &rest, 80, 64, CageOutside::Extend, 0.5).unwrap_err();
        assert!(e.to_string().contains("only inside the cage"), "{e}");
        let e = CageWarp::new(&mvc, &rest[..5], 80, 64, CageOutside::Keep, 0.5).unwrap_err();
        assert_eq!(
            e,
            CageError::VertexCountMismatch {
                expected: 6,
                got: 5
            }
        );
        assert!(CageWarp::new(&mvc, &rest, 80, 64, CageOutside::Keep, 0.0).is_err());
    }
}
