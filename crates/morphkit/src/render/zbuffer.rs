//! Visibility: which triangle is nearest at each pixel centre (a z-buffer), and the
//! perspective-correct barycentric coordinates there.
//!
//! # Algorithm
//! Each triangle is set up once (in parallel): culled when back-facing or wholly outside the
//! image, snapped to the fixed-point grid of [`ScanTriangle`] (1/256 px) with its exact
//! integer edge functions and top-left rule — so a closed mesh has no cracks and no doubly
//! written pixels — and given the plane of its *depth key* over the image. The key is affine
//! in image coordinates: the view depth d itself for orthographic projections, −1/d for
//! perspective ones (1/d, not d, is affine in the image after a perspective division);
//! smaller keys are nearer. The image is cut into bands of [`BAND_ROWS`] rows, each triangle
//! binned into the bands its rows touch, and the bands are filled in parallel, a pixel taking
//! the triangle when its key is strictly smaller than the stored one. Within a band triangles
//! are visited in index order, so on equal keys the lower index wins, whatever the thread
//! count.
//!
//! Coverage comes from `ScanTriangle` itself for triangles whose bounding box holds more
//! than [`SMALL_TRIANGLE_PIXELS`] pixels: one span per row from [`ScanTriangle::span`]. For
//! smaller ones — nearly all triangles of a dense mesh — the same edge functions are stepped
//! by additions over the pixels of the bounding box instead: `span` costs two or three 64-bit
//! divisions per row, which for a triangle of two or three pixels is more than testing its
//! whole box, and `ScanTriangle` keeps its edges private. Both give exactly the same pixels
//! (tested on random triangles).
//!
//! Nothing is interpolated here but the key: shading is deferred and recovers the
//! barycentric coordinates per pixel with [`barycentric`] — cost per pixel, not per
//! triangle. For image-space barycentrics e = (e₀, e₁, e₂) (the ratios of sub-triangle
//! areas), the perspective-correct ones are λᵢ = (eᵢ / dᵢ) / Σⱼ (eⱼ / dⱼ).
//!
//! # Cost
//! O(T + Σ rows + covered pixels) for T triangles, the per-triangle setup dominating for
//! dense meshes.
//!
//! # Failure modes
//! Triangles degenerate after snapping to 1/256 px, with a vertex that is not finite (a
//! perspective vertex behind the near plane is given NaN image coordinates) or beyond
//! ±2²² px are dropped. Depth keys are stored as f32: two surfaces closer than ≈ 1e-7 of
//! their depth (orthographic) or whose 1/d differ by less than that relative amount
//! (perspective) may z-fight.

use crate::geom::Point2;
use crate::raster::triangle_scan::ScanTriangle;
use rayon::prelude::*;

/// Rows per band: the unit of parallel work.
pub const BAND_ROWS: usize = 16;
/// The triangle id of pixels that no triangle covers.
pub const NO_TRIANGLE: u32 = u32::MAX;

/// A projected vertex: image position in pixels (y down, pixel centres at integers) and view
/// depth d (distance in front of the camera along its axis).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScreenVertex {
    pub x: f64,
    pub y: f64,
    pub depth: f64,
}

/// How depth varies over a triangle's image.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DepthInterpolation {
    /// Perspective projection: 1/d is affine in the image.
    Perspective,
    /// Orthographic projection: d is affine in the image.
    Linear,
}

impl DepthInterpolation {
    /// The depth key: increasing with d, affine in image coordinates.
    #[inline]
    pub fn key(self, depth: f64) -> f64 {
        match self {
            DepthInterpolation::Perspective => -1.0 / depth,
            DepthInterpolation::Linear => depth,
        }
    }

    /// The view depth of a key (+∞ for the background key +∞).
    #[inline]
    pub fn depth(self, key: f32) -> f32 {
        match self {
            DepthInterpolation::Perspective if key.is_finite() => -1.0 / key,
            _ => key,
        }
    }
}

/// Which triangles are skipped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Culling {
    /// Draw both sides.
    None,
    /// Skip triangles that face away: front faces are counter-clockwise as seen by the camera
    /// (their normal (v₁ − v₀) × (v₂ − v₀) points towards it), i.e. clockwise in image
    /// coordinates with y down.
    #[default]
    BackFaces,
}

/// The z-buffer of one image: per pixel, row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct Visibility {
    pub width: usize,
    pub height: usize,
    /// The nearest triangle, or [`NO_TRIANGLE`].
    pub triangle: Vec<u32>,
    /// Its depth key ([`DepthInterpolation::key`]), +∞ where no triangle is.
    pub key: Vec<f32>,
}

/// True when image-space triangle `v` is front-facing (see [`Culling::BackFaces`]).
#[inline]
pub fn is_front_facing(v: [ScreenVertex; 3]) -> bool {
    signed_area(v) < 0.0
}

/// Twice the signed area in image coordinates (y down).
#[inline]
fn signed_area([a, b, c]: [ScreenVertex; 3]) -> f64 {
    (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x)
}

/// The perspective-correct (for [`DepthInterpolation::Perspective`]) or affine barycentric
/// coordinates of image point (x, y) in triangle `v`: the weights λ with Σλ = 1 that
/// interpolate any vertex attribute linearly *on the 3D triangle*. Outside the triangle some
/// are negative; NaN for a degenerate triangle.
///
/// ```
/// use morphkit::render::zbuffer::{barycentric, DepthInterpolation, ScreenVertex};
/// let v = |x, y, depth| ScreenVertex { x, y, depth };
/// let t = [v(0.0, 0.0, 1.0), v(4.0, 0.0, 1.0), v(0.0, 4.0, 3.0)];
/// let l = barycentric(t, DepthInterpolation::Linear, 1.0, 2.0);
/// assert_eq!(l, [0.25, 0.25, 0.5]);
/// // With perspective, the far vertex gets less weight than its image-space share.
/// let p = barycentric(t, DepthInterpolation::Perspective, 1.0, 2.0);
/// assert!(p[2] < 0.5 && (p.iter().sum::<f64>() - 1.0).abs() < 1e-12);
/// ```
#[inline]
pub fn barycentric(v: [ScreenVertex; 3], mode: DepthInterpolation, x: f64, y: f64) -> [f64; 3] {
    let [a, b, c] = v;
    let area = signed_area(v);
    let e0 = ((b.x - x) * (c.y - y) - (b.y - y) * (c.x - x)) / area;
    let e1 = ((c.x - x) * (a.y - y) - (c.y - y) * (a.x - x)) / area;
    let e2 = 1.0 - e0 - e1;
    match mode {
        DepthInterpolation::Linear => [e0, e1, e2],
        DepthInterpolation::Perspective => {
            let w = [e0 / a.depth, e1 / b.depth, e2 / c.depth];
            let s = w[0] + w[1] + w[2];
            w.map(|wi| wi / s)
        }
    }
}

use crate::raster::triangle_scan::{Snapped, ONE, SUBPIXEL_BITS};
/// Triangles whose pixel bounding box has at most this many pixels are covered by testing
/// the edge functions at each pixel of the box.
pub const SMALL_TRIANGLE_PIXELS: i64 = 48;

/// E(X, Y) = a·X + b·Y + c on snapped coordinates, the top-left threshold folded into c:
/// a pixel centre is covered when E ≥ 0 for all three edges.
#[derive(Clone, Copy, Debug)]
struct Edge {
    a: i64,
    b: i64,
    c: i64,
}

/// The edge functions of snapped triangle `v`, exactly those of [`ScanTriangle`] (same
/// snapping, orientation and top-left rule), and its candidate rows and columns
/// `[first, end)`. `None` when degenerate after snapping or beyond the coordinate range.
fn snapped_edges(v: [ScreenVertex; 3]) -> Option<([Edge; 3], Range, Range)> {
    let Snapped { corners: s, edges } = Snapped::new(v.map(|p| (p.x, p.y)))?;
    let edges = edges.map(|(a, b, c, owns)| Edge {
        a,
        b,
        c: c - i64::from(!owns),
    });
    // ⌈lo / ONE⌉ and ⌊hi / ONE⌋ + 1 by arithmetic shifts.
    let range = |lo: i64, hi: i64| (-((-lo) >> SUBPIXEL_BITS), (hi >> SUBPIXEL_BITS) + 1);
    let rows = range(
        s.iter().map(|p| p.1).min().unwrap(),
        s.iter().map(|p| p.1).max().unwrap(),
    );
    let cols = range(
        s.iter().map(|p| p.0).min().unwrap(),
        s.iter().map(|p| p.0).max().unwrap(),
    );
    Some((edges, rows, cols))
}

/// A half-open range of pixel rows or columns.
type Range = (i64, i64);

/// How a triangle's covered pixels are found.
enum Coverage {
    /// Few pixels: the edge functions tested at every pixel of the bounding box (columns
    /// `[c0, c1)`, clipped to the image), stepped by additions — no division.
    Small {
        edges: [Edge; 3],
        c0: usize,
        c1: usize,
    },
    /// Many pixels: one span per row from the scan converter.
    Large(Box<ScanTriangle>),
}

/// A triangle prepared for the bands.
struct Setup {
    coverage: Coverage,
    /// Rows [r0, r1) clipped to the image.
    r0: usize,
    r1: usize,
    /// key(x, y) = k0 + ka·(x − x0) + kb·(y − y0).
    x0: f64,
    y0: f64,
    k0: f64,
    ka: f64,
    kb: f64,
    id: u32,
}

fn setup(
    id: u32,
    v: [ScreenVertex; 3],
    mode: DepthInterpolation,
    culling: Culling,
    width: usize,
    height: usize,
) -> Option<Setup> {
    let [a, b, c] = v;
    let (xmin, xmax) = (a.x.min(b.x).min(c.x), a.x.max(b.x).max(c.x));
    let (ymin, ymax) = (a.y.min(b.y).min(c.y), a.y.max(b.y).max(c.y));
    // Also false for NaN coordinates.
    let inside = xmax >= -0.5
        && xmin <= width as f64 - 0.5
        && ymax >= -0.5
        && ymin <= height as f64 - 0.5
        && a.x.is_finite()
        && b.x.is_finite()
        && c.x.is_finite();
    if !inside {
        return None;
    }
    let area = signed_area(v);
    if area == 0.0 || (culling == Culling::BackFaces && area > 0.0) {
        return None;
    }
    let (edges, rows, cols) = snapped_edges(v)?;
    let (r0, r1) = (
        rows.0.max(0) as usize,
        rows.1.clamp(0, height as i64) as usize,
    );
    let (c0, c1) = (
        cols.0.max(0) as usize,
        cols.1.clamp(0, width as i64) as usize,
    );
    if r0 >= r1 || c0 >= c1 {
        return None;
    }
    let coverage = if (rows.1 - rows.0) * (cols.1 - cols.0) <= SMALL_TRIANGLE_PIXELS {
        Coverage::Small { edges, c0, c1 }
    } else {
        Coverage::Large(Box::new(ScanTriangle::new(
            v.map(|p| Point2::new(p.x, p.y)),
        )?))
    };
    let k = v.map(|p| mode.key(p.depth));
    let (dx1, dy1, dk1) = (b.x - a.x, b.y - a.y, k[1] - k[0]);
    let (dx2, dy2, dk2) = (c.x - a.x, c.y - a.y, k[2] - k[0]);
    Some(Setup {
        coverage,
        r0,
        r1,
        x0: a.x,
        y0: a.y,
        k0: k[0],
        ka: (dk1 * dy2 - dy1 * dk2) / area,
        kb: (dx1 * dk2 - dk1 * dx2) / area,
        id,
    })
}

impl Setup {
    /// Depth-tests the covered pixels of row `y` (`keys`, `ids`: that row of the image; `ids`
    /// is not touched unless `IDS`).
    #[inline]
    fn fill_row<const IDS: bool>(&self, y: usize, keys: &mut [f32], ids: &mut [u32]) {
        let key_at =
            |x: usize| self.k0 + self.ka * (x as f64 - self.x0) + self.kb * (y as f64 - self.y0);
        match &self.coverage {
            Coverage::Small { edges, c0, c1 } => {
                let (yy, xx) = (y as i64 * ONE, *c0 as i64 * ONE);
                let mut e = edges.map(|e| e.a * xx + e.b * yy + e.c);
                let step = edges.map(|e| e.a * ONE);
                let mut k = key_at(*c0);
                for x in *c0..*c1 {
                    if (e[0] | e[1] | e[2]) >= 0 {
                        let kf = k as f32;
                        if kf < keys[x] {
                            keys[x] = kf;
                            if IDS {
                                ids[x] = self.id;
                            }
                        }
                    }
                    for j in 0..3 {
                        e[j] += step[j];
                    }
                    k += self.ka;
                }
            }
            Coverage::Large(scan) => {
                let (x0, x1) = scan.span(y as i64);
                let (x0, x1) = (x0.max(0), x1.min(keys.len() as i64));
                if x0 >= x1 {
                    return;
                }
                let (x0, x1) = (x0 as usize, x1 as usize);
                let mut k = key_at(x0);
                for x in x0..x1 {
                    let kf = k as f32;
                    if kf < keys[x] {
                        keys[x] = kf;
                        if IDS {
                            ids[x] = self.id;
                        }
                    }
                    k += self.ka;
                }
            }
        }
    }
}

/// The z-buffer of `triangles` over `vertices` on a `width` × `height` image.
///
/// # Panics
/// When a triangle's index is out of range of `vertices`, or there are ≥ 2³² − 1 triangles
/// (the renderer checks both first).
///
/// ```
/// use morphkit::render::zbuffer::{rasterize, Culling, DepthInterpolation, ScreenVertex, NO_TRIANGLE};
/// let v = |x, y| ScreenVertex { x, y, depth: 1.0 };
/// let verts = [v(0.0, 0.0), v(0.0, 4.0), v(4.0, 0.0)];
/// let vis = rasterize(&verts, &[[0, 1, 2]], 4, 4, DepthInterpolation::Linear, Culling::None);
/// assert_eq!(vis.triangle.iter().filter(|&&t| t == 0).count(), 4 + 3 + 2 + 1);
/// assert_eq!(vis.triangle[15], NO_TRIANGLE);
/// ```
pub fn rasterize(
    vertices: &[ScreenVertex],
    triangles: &[[u32; 3]],
    width: usize,
    height: usize,
    mode: DepthInterpolation,
    culling: Culling,
) -> Visibility {
    let (key, triangle) = z_buffer::<true>(vertices, triangles, width, height, mode, culling);
    Visibility {
        width,
        height,
        triangle,
        key,
    }
}

/// Only the depth keys of [`rasterize`] (no triangle ids): for shadow maps.
///
/// # Panics
/// As [`rasterize`].
pub fn depth_keys(
    vertices: &[ScreenVertex],
    triangles: &[[u32; 3]],
    width: usize,
    height: usize,
    mode: DepthInterpolation,
    culling: Culling,
) -> Vec<f32> {
    z_buffer::<false>(vertices, triangles, width, height, mode, culling).0
}

/// The z-buffer's keys and, with `IDS`, triangle ids (else an empty vector).
fn z_buffer<const IDS: bool>(
    vertices: &[ScreenVertex],
    triangles: &[[u32; 3]],
    width: usize,
    height: usize,
    mode: DepthInterpolation,
    culling: Culling,
) -> (Vec<f32>, Vec<u32>) {
    assert!(triangles.len() < NO_TRIANGLE as usize, "too many triangles");
    // Set up in chunks (kept as they are: no concatenation), in triangle order.
    const CHUNK: usize = 4096;
    let chunks: Vec<Vec<Setup>> = triangles
        .par_chunks(CHUNK)
        .enumerate()
        .map(|(c, ts)| {
            ts.iter()
                .enumerate()
                .filter_map(|(i, t)| {
                    let v = t.map(|k| vertices[k as usize]);
                    setup((c * CHUNK + i) as u32, v, mode, culling, width, height)
                })
                .collect()
        })
        .collect();
    let setups = || chunks.iter().flatten();

    // Bin the triangles into bands (counting sort keeps index order within each band).
    let bands = height.div_ceil(BAND_ROWS);
    let mut start = vec![0usize; bands + 1];
    for s in setups() {
        for b in s.r0 / BAND_ROWS..=(s.r1 - 1) / BAND_ROWS {
            start[b + 1] += 1;
        }
    }
    for b in 0..bands {
        start[b + 1] += start[b];
    }
    let mut fill = start.clone();
    let mut order: Vec<&Setup> = Vec::with_capacity(start[bands]);
    // Filled with any setup first, then every slot is overwritten.
    if let Some(first) = setups().next() {
        order.resize(start[bands], first);
    }
    for s in setups() {
        for b in s.r0 / BAND_ROWS..=(s.r1 - 1) / BAND_ROWS {
            order[fill[b]] = s;
            fill[b] += 1;
        }
    }

    let mut key = vec![f32::INFINITY; width * height];
    let mut triangle = if IDS {
        vec![NO_TRIANGLE; width * height]
    } else {
        Vec::new()
    };
    let fill_band = |b: usize, keys: &mut [f32], ids: &mut [u32]| {
        let y_start = b * BAND_ROWS;
        let y_end = (y_start + BAND_ROWS).min(height);
        for s in &order[start[b]..start[b + 1]] {
            for y in s.r0.max(y_start)..s.r1.min(y_end) {
                let row = (y - y_start) * width;
                let ids = if IDS {
                    &mut ids[row..row + width]
                } else {
                    &mut []
                };
                s.fill_row::<IDS>(y, &mut keys[row..row + width], ids);
            }
        }
    };
    if width > 0 {
        if IDS {
            key.par_chunks_mut(BAND_ROWS * width)
                .zip(triangle.par_chunks_mut(BAND_ROWS * width))
                .enumerate()
                .for_each(|(b, (keys, ids))| fill_band(b, keys, ids));
        } else {
            key.par_chunks_mut(BAND_ROWS * width)
                .enumerate()
                .for_each(|(b, keys)| fill_band(b, keys, &mut []));
        }
    }
    (key, triangle)
}

/// What the fitting of a model needs besides the image, per pixel centre of the output image
/// (row-major, `width` × `height`).
#[derive(Clone, Debug, PartialEq)]
pub struct Buffers {
    pub width: usize,
    pub height: usize,
    /// View depth d of the visible surface (camera units, along the optical axis); +∞ where
    /// no triangle is.
    pub depth: Vec<f32>,
    /// Index of the visible triangle into the mesh's triangle list, or [`NO_TRIANGLE`].
    pub triangle: Vec<u32>,
    /// Perspective-correct barycentric coordinates λ of the pixel centre in that triangle
    /// (weights of its three vertices, in the order the triangle lists them; Σλ = 1);
    /// zero where no triangle is. Coverage is decided on vertices snapped to 1/256 px, λ on
    /// the exact ones, so at a triangle's edges a weight may be very slightly negative.
    pub bary: Vec<[f32; 3]>,
}

impl Buffers {
    /// Depth and barycentrics at every pixel of `vis`, from the triangles' projected
    /// vertices.
    ///
    /// # Panics
    /// When a triangle id of `vis` or an index is out of range.
    pub fn from_visibility(
        vis: &Visibility,
        vertices: &[ScreenVertex],
        triangles: &[[u32; 3]],
        mode: DepthInterpolation,
    ) -> Buffers {
        let n = vis.width * vis.height;
        let mut depth = vec![f32::INFINITY; n];
        let mut bary = vec![[0.0f32; 3]; n];
        if vis.width > 0 {
            depth
                .par_chunks_mut(vis.width)
                .zip(bary.par_chunks_mut(vis.width))
                .enumerate()
                .for_each(|(y, (depth, bary))| {
                    for x in 0..vis.width {
                        let t = vis.triangle[y * vis.width + x];
                        if t == NO_TRIANGLE {
                            continue;
                        }
                        let v = triangles[t as usize].map(|i| vertices[i as usize]);
                        let l = barycentric(v, mode, x as f64, y as f64);
                        depth[x] =
                            (l[0] * v[0].depth + l[1] * v[1].depth + l[2] * v[2].depth) as f32;
                        bary[x] = l.map(|c| c as f32);
                    }
                });
        }
        Buffers {
            width: vis.width,
            height: vis.height,
            depth,
            triangle: vis.triangle.clone(),
            bary,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64, depth: f64) -> ScreenVertex {
        ScreenVertex { x, y, depth }
    }

    #[test]
    fn the_small_triangle_path_covers_exactly_what_the_scan_converter_covers() {
        // Random triangles of every size, vertices on pixel centres, half pixels and
        // anywhere: per pixel, the z-buffer's coverage equals ScanTriangle's spans.
        let mut r = crate::random::Rng::new(7);
        let (w, h) = (24usize, 24usize);
        let mut small = 0;
        for k in 0..3000 {
            let scale = [1.0, 3.0, 8.0, 20.0][k % 4];
            let (cx, cy) = (r.uniform() * 20.0 + 2.0, r.uniform() * 20.0 + 2.0);
            let mut pt = || {
                let (x, y) = (
                    cx + (r.uniform() - 0.5) * scale,
                    cy + (r.uniform() - 0.5) * scale,
                );
                match k % 3 {
                    0 => (x.round(), y.round()),
                    1 => (x.round() + 0.5, y.round()),
                    _ => (x, y),
                }
            };
            let pts = [pt(), pt(), pt()];
            let verts = pts.map(|(x, y)| v(x, y, 1.0));
            let vis = rasterize(
                &verts,
                &[[0, 1, 2]],
                w,
                h,
                DepthInterpolation::Linear,
                Culling::None,
            );
            let mut want = vec![NO_TRIANGLE; w * h];
            if let Some(s) = ScanTriangle::new(pts.map(|(x, y)| Point2::new(x, y))) {
                let (r0, r1) = s.rows();
                for y in r0.max(0)..r1.min(h as i64) {
                    let (x0, x1) = s.span(y);
                    for x in x0.max(0)..x1.min(w as i64) {
                        want[y as usize * w + x as usize] = 0;
                    }
                }
            }
            assert_eq!(vis.triangle, want, "triangle {pts:?}");
            if let Some((_, rows, cols)) = snapped_edges(verts) {
                small +=
                    usize::from((rows.1 - rows.0) * (cols.1 - cols.0) <= SMALL_TRIANGLE_PIXELS);
            }
        }
        assert!(small > 1000, "{small}");
    }

    #[test]
    fn depth_keys_equal_the_z_buffer_keys() {
        let verts = [
            v(0.0, 0.0, 2.0),
            v(30.0, 3.0, 1.0),
            v(4.0, 40.0, 3.0),
            v(20.0, 30.0, 0.5),
        ];
        let tris = [[0, 1, 2], [1, 3, 2], [0, 2, 1]];
        for mode in [DepthInterpolation::Linear, DepthInterpolation::Perspective] {
            let vis = rasterize(&verts, &tris, 33, 41, mode, Culling::None);
            assert_eq!(
                depth_keys(&verts, &tris, 33, 41, mode, Culling::None),
                vis.key
            );
        }
    }

    #[test]
    fn nearer_triangle_wins_in_either_order() {
        // Two overlapping triangles at depths 2 (far) and 1 (near), clockwise on the image.
        let verts = [
            v(0.0, 0.0, 2.0),
            v(0.0, 20.0, 2.0),
            v(20.0, 0.0, 2.0),
            v(5.0, 5.0, 1.0),
            v(5.0, 25.0, 1.0),
            v(25.0, 5.0, 1.0),
        ];
        for mode in [DepthInterpolation::Linear, DepthInterpolation::Perspective] {
            for tris in [[[0, 1, 2], [3, 4, 5]], [[3, 4, 5], [0, 1, 2]]] {
                let vis = rasterize(&verts, &tris, 32, 32, mode, Culling::BackFaces);
                let near = tris.iter().position(|t| t[0] == 3).unwrap() as u32;
                let far = 1 - near;
                let at = |x: usize, y: usize| vis.triangle[y * 32 + x];
                assert_eq!(at(7, 7), near); // the overlap
                assert_eq!(at(2, 2), far);
                assert_eq!(at(15, 10), near);
                assert_eq!(at(31, 31), NO_TRIANGLE);
                assert_eq!(mode.depth(vis.key[7 * 32 + 7]), 1.0);
                assert!((mode.depth(vis.key[2 * 32 + 2]) - 2.0).abs() < 1e-6);
            }
        }
    }

    #[test]
    fn a_slanted_plane_interpolates_depth_along_the_span() {
        // Depth 1 at x = 0 to 3 at x = 16: the key plane must reproduce it.
        let verts = [v(0.0, 0.0, 1.0), v(16.0, 0.0, 3.0), v(0.0, 16.0, 1.0)];
        let vis = rasterize(
            &verts,
            &[[0, 1, 2]],
            16,
            16,
            DepthInterpolation::Linear,
            Culling::None,
        );
        for x in 0..8 {
            let d = vis.key[2 * 16 + x];
            assert!((d - (1.0 + x as f32 / 8.0)).abs() < 1e-6);
        }
    }

    #[test]
    fn back_faces_are_culled_only_when_asked() {
        let verts = [v(0.0, 0.0, 1.0), v(8.0, 0.0, 1.0), v(0.0, 8.0, 1.0)];
        let mode = DepthInterpolation::Linear;
        // Counter-clockwise on the image = clockwise as seen by the camera: a back face.
        assert!(!is_front_facing([verts[0], verts[1], verts[2]]));
        let culled = rasterize(&verts, &[[0, 1, 2]], 8, 8, mode, Culling::BackFaces);
        assert!(culled.triangle.iter().all(|&t| t == NO_TRIANGLE));
        let drawn = rasterize(&verts, &[[0, 1, 2]], 8, 8, mode, Culling::None);
        assert!(drawn.triangle.contains(&0));
        let front = rasterize(&verts, &[[0, 2, 1]], 8, 8, mode, Culling::BackFaces);
        assert_eq!(front.triangle, drawn.triangle);
    }

    #[test]
    fn a_grid_mesh_covers_each_pixel_once_across_bands() {
        // A 2 × 2-pixel-cell grid over 50 × 40 px, crossing several bands: every pixel
        // centre inside gets a triangle (no cracks).
        let (w, h) = (50usize, 40usize);
        let (nx, ny) = (25, 20);
        let mut verts = vec![];
        for j in 0..=ny {
            for i in 0..=nx {
                verts.push(v(2.0 * i as f64 - 0.5, 2.0 * j as f64 - 0.5, 1.0));
            }
        }
        let mut tris = vec![];
        for j in 0..ny {
            for i in 0..nx {
                let a = (j * (nx + 1) + i) as u32;
                let (b, c, d) = (a + 1, a + nx as u32 + 1, a + nx as u32 + 2);
                tris.push([a, b, c]);
                tris.push([b, d, c]);
            }
        }
        let vis = rasterize(
            &verts,
            &tris,
            w,
            h,
            DepthInterpolation::Linear,
            Culling::None,
        );
        assert!(vis.triangle.iter().all(|&t| t != NO_TRIANGLE));
        // Each pixel lies in its own cell's triangles.
        for y in 0..h {
            for x in 0..w {
                let t = vis.triangle[y * w + x] as usize;
                let cell = (y / 2) * nx + x / 2;
                assert_eq!(t / 2, cell, "pixel ({x}, {y})");
            }
        }
    }

    #[test]
    fn perspective_barycentrics_reproduce_3d_interpolation() {
        // A 3D triangle seen by a pinhole camera (f = 100, centre (50, 50)): interpolating the
        // 3D vertices with λ gives the point whose projection is the pixel.
        let world = [[-1.0, -1.0, -2.0], [1.5, -0.5, -5.0], [0.0, 1.0, -3.0]];
        let project = |p: [f64; 3]| {
            let d = -p[2];
            v(50.0 + 100.0 * p[0] / d, 50.0 - 100.0 * p[1] / d, d)
        };
        let sv = world.map(project);
        for (x, y) in [(45.0, 60.0), (50.0, 50.0), (60.0, 55.0), (48.3, 41.7)] {
            let l = barycentric(sv, DepthInterpolation::Perspective, x, y);
            let p = [0, 1, 2].map(|c| (0..3).map(|i| l[i] * world[i][c]).sum::<f64>());
            let q = project(p);
            assert!((q.x - x).abs() < 1e-9 && (q.y - y).abs() < 1e-9, "{q:?}");
            // And the depth key is affine: the interpolated depth is 1 / Σ eᵢ/dᵢ.
            let e = barycentric(sv, DepthInterpolation::Linear, x, y);
            let inv: f64 = (0..3).map(|i| e[i] / sv[i].depth).sum();
            assert!((1.0 / inv - q.depth).abs() < 1e-9);
        }
    }
}
