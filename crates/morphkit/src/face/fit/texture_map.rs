//! A texture map from the photo: the illumination-corrected texture extraction of
//! [`super::texture`] done per texel of the model's texture coordinates instead of per
//! vertex, so the map keeps the detail of a photo in which the face covers many more pixels
//! than the mesh has vertices.
//!
//! Every triangle is rasterised in texture space (texel centres; u right, v up, v = 1 the
//! map's top row). A texel's surface point X = Σ bᵢxᵢ and normal n ∝ Σ bᵢnᵢ (barycentric b)
//! are projected by the fitted camera; where the photo's z-buffer shows X, the texel is the
//! photo's colour there divided by the fitted shading of n and blended with the model's
//! colour Σ bᵢAᵢ by the viewing-angle weight of [`super::texture`]; elsewhere (hidden, facing
//! away, outside the photo) it is the model's colour. Texels no triangle covers are filled
//! from their covered neighbours (a few texels deep, so bilinear lookups at seams stay clean).
//! O(size² + triangles + photo pixels).

use super::camera::{mat_vec, FitCamera};
use super::light_fit::Light;
use super::photo::Photo;
use super::texture::{corrected, photo_weight};
use super::visibility::FaceDepth;
use crate::geom::vec3::{dot, normalize};

/// A square RGB texture map (row 0 at v = 1) and, per texel, how much came from the photo
/// (0 … 1; negative: no triangle covers it).
#[derive(Clone, Debug, PartialEq)]
pub struct TextureMap {
    pub size: usize,
    pub rgb: Vec<[f32; 3]>,
    pub from_photo: Vec<f32>,
}

impl TextureMap {
    /// A map from a square image (e.g. a PNG written by [`TextureMap::to_rgb8`]); every
    /// texel counts as read from the photo. `None` if the image is not square.
    pub fn from_image(img: &crate::raster::AnyImage) -> Option<TextureMap> {
        let photo = Photo::from_image(img);
        (photo.width == photo.height && photo.width > 0).then(|| TextureMap {
            size: photo.width,
            from_photo: vec![1.0; photo.rgb.len()],
            rgb: photo.rgb,
        })
    }

    /// The colour at texture coordinates (u, v), bilinear between texel centres (clamped at
    /// the map's edges).
    pub fn sample(&self, uv: [f32; 2]) -> [f32; 3] {
        let n = self.size as f64;
        let x = (uv[0] as f64 * n - 0.5).clamp(0.0, n - 1.0);
        let y = ((1.0 - uv[1] as f64) * n - 0.5).clamp(0.0, n - 1.0);
        super::photo::bilinear(&self.rgb, self.size, self.size, x, y)
    }

    /// The map as 8-bit RGB rows.
    pub fn to_rgb8(&self) -> crate::raster::Image<u8> {
        crate::raster::Image {
            width: self.size,
            height: self.size,
            channels: 3,
            data: self
                .rgb
                .iter()
                .flat_map(|c| c.map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8))
                .collect(),
        }
    }
}

/// The face the map is read from: fitted positions, model-frame unit normals, the model's
/// colours (albedo), triangles and texture coordinates, one per vertex.
#[derive(Clone, Copy, Debug)]
pub struct MappedFace<'a> {
    pub positions: &'a [[f64; 3]],
    pub normals: &'a [[f64; 3]],
    pub colors: &'a [[f32; 3]],
    pub triangles: &'a [[u32; 3]],
    pub uvs: &'a [[f32; 2]],
}

/// Texels filled around the covered ones.
const DILATE: usize = 4;

/// The `size` × `size` texture map of `face` from `photo`, seen by `camera` under `light`
/// (see the module docs).
pub fn extract_texture_map(
    face: MappedFace,
    camera: &FitCamera,
    light: Light,
    photo: &Photo,
    size: usize,
) -> TextureMap {
    let depth = FaceDepth::new(
        face.positions,
        face.triangles,
        camera,
        photo.width,
        photo.height,
    );
    let mut map = TextureMap {
        size,
        rgb: vec![[0.0; 3]; size * size],
        from_photo: vec![-1.0; size * size],
    };
    let texel = |uv: [f32; 2]| {
        [
            uv[0] as f64 * size as f64 - 0.5,
            (1.0 - uv[1] as f64) * size as f64 - 0.5,
        ]
    };
    for t in face.triangles {
        let [a, b, c] = t.map(|v| texel(face.uvs[v as usize]));
        let area = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
        if area.abs() < 1e-12 {
            continue;
        }
        let lo = |k: usize| a[k].min(b[k]).min(c[k]).ceil().max(0.0) as usize;
        let hi = |k: usize| (a[k].max(b[k]).max(c[k]).floor()).min(size as f64 - 1.0);
        let (x1, y1) = (hi(0), hi(1));
        if x1 < 0.0 || y1 < 0.0 {
            continue;
        }
        for y in lo(1)..=y1 as usize {
            for x in lo(0)..=x1 as usize {
                let p = [x as f64, y as f64];
                let edge = |u: [f64; 2], v: [f64; 2]| {
                    ((v[0] - u[0]) * (p[1] - u[1]) - (v[1] - u[1]) * (p[0] - u[0])) / area
                };
                let bary = [edge(b, c), edge(c, a), edge(a, b)];
                if bary.iter().any(|&w| w < -1e-9) {
                    continue;
                }
                let at = y * size + x;
                let (colour, w) = texel_colour(face, t, bary, camera, light, photo, &depth);
                map.rgb[at] = colour;
                map.from_photo[at] = w;
            }
        }
    }
    dilate(&mut map);
    map
}

/// The colour of the surface point with barycentric `bary` in triangle `t`, and its photo
/// weight.
fn texel_colour(
    face: MappedFace,
    t: &[u32; 3],
    bary: [f64; 3],
    camera: &FitCamera,
    light: Light,
    photo: &Photo,
    depth: &FaceDepth,
) -> ([f32; 3], f32) {
    let mix3 = |v: &[[f64; 3]]| {
        let mut p = [0.0; 3];
        for (k, &i) in t.iter().enumerate() {
            for d in 0..3 {
                p[d] += bary[k] * v[i as usize][d];
            }
        }
        p
    };
    let x = mix3(face.positions);
    let model: [f32; 3] = std::array::from_fn(|d| {
        t.iter()
            .enumerate()
            .map(|(k, &i)| bary[k] as f32 * face.colors[i as usize][d])
            .sum()
    });
    let n = normalize(mat_vec(&camera.rotation, mix3(face.normals)));
    let w = photo_weight(dot(n, camera.towards_viewer(x)));
    if w > 0.0 {
        let s = depth.screen(x);
        if depth.shows(s) {
            if let Some(observed) = photo.sample(s.x, s.y) {
                return (corrected(observed, model, n, light, w), w as f32);
            }
        }
    }
    (model, 0.0)
}

/// Fills uncovered texels from covered neighbours, [`DILATE`] rings deep (their weight
/// stays negative: no triangle covers them).
fn dilate(map: &mut TextureMap) {
    let n = map.size;
    let mut known: Vec<bool> = map.from_photo.iter().map(|&w| w >= 0.0).collect();
    for _ in 0..DILATE {
        let before = known.clone();
        let colours = map.rgb.clone();
        for y in 0..n {
            for x in 0..n {
                if before[y * n + x] {
                    continue;
                }
                let (mut sum, mut count) = ([0.0f32; 3], 0);
                for (dx, dy) in [(-1i64, 0i64), (1, 0), (0, -1), (0, 1)] {
                    let (u, v) = (x as i64 + dx, y as i64 + dy);
                    if u >= 0 && v >= 0 && (u as usize) < n && (v as usize) < n {
                        let at = v as usize * n + u as usize;
                        if before[at] {
                            for c in 0..3 {
                                sum[c] += colours[at][c];
                            }
                            count += 1;
                        }
                    }
                }
                if count > 0 {
                    map.rgb[y * n + x] = sum.map(|s| s / count as f32);
                    known[y * n + x] = true;
                }
            }
        }
    }
}
