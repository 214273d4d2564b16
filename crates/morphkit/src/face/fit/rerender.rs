//! Drawing a fitted face anew (Blanz & Vetter 1999, §6): with the fit's camera, turned about
//! its own centre, under the fitted or a new light, and pasted back into the photo with a
//! soft edge.
//!
//! The turn keeps the face's centre where the fit put it in the photo; lights stay in camera
//! coordinates, so a turned face is lit as the scene lights it. [`composite`] blends the
//! rendering over the photo with alpha = the coverage, feathered over `feather_px` pixels
//! inside its edge (two box blurs of the coverage mask, then a ramp), O(pixels).

use super::camera::{mat_vec, CameraModel, FitCamera};
use super::face_fit::ViewFit;
use super::texture_map::TextureMap;
use crate::face::FaceError;
use crate::mesh::Mesh;
use crate::raster::Image;
use crate::render::{render, Background, Illumination, MeshData, Pose, RenderOptions, Rendered};

/// How to draw the face again.
#[derive(Clone, Debug, PartialEq)]
pub struct Rerender {
    /// (yaw, pitch, roll) in degrees, added to the fitted pose about the face's centre.
    pub turn_deg: [f64; 3],
    /// `None`: the fitted light.
    pub illumination: Option<Illumination>,
    /// n × n samples per pixel (default 2).
    pub supersample: usize,
}

impl Default for Rerender {
    fn default() -> Self {
        Rerender {
            turn_deg: [0.0; 3],
            illumination: None,
            supersample: 2,
        }
    }
}

/// `camera` turned by `turn` (a rotation in camera coordinates) about model point `centre`,
/// which keeps its place in the image.
pub fn turned(
    camera: &FitCamera,
    turn: &crate::render::camera::Mat3,
    centre: [f64; 3],
) -> FitCamera {
    let mut rotation = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            rotation[i][j] = (0..3).map(|k| turn[i][k] * camera.rotation[k][j]).sum();
        }
    }
    let (before, after) = (
        mat_vec(&camera.rotation, centre),
        mat_vec(&rotation, centre),
    );
    let mut t = camera.translation;
    match camera.model {
        CameraModel::Orthographic { scale } => {
            t[0] += scale * (before[0] - after[0]);
            t[1] -= scale * (before[1] - after[1]);
        }
        CameraModel::Perspective { .. } => {
            for k in 0..3 {
                t[k] += before[k] - after[k];
            }
        }
    }
    FitCamera {
        rotation,
        translation: t,
        model: camera.model,
    }
}

/// Renders `face` (model coordinates, with colours) as `view` saw it, changed by `how`, at
/// the photo's size, with a transparent background.
pub fn rerender(face: &Mesh, view: &ViewFit, how: &Rerender) -> Result<Rendered, FaceError> {
    let centre = crate::geom::vec3::bounding_box(&face.positions)
        .map(|[lo, hi]| [0, 1, 2].map(|k| 0.5 * (lo[k] + hi[k])))
        .unwrap_or([0.0; 3]);
    let size = crate::geom::vec3::bounding_box(&face.positions)
        .map(|[lo, hi]| (0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f64>().sqrt())
        .unwrap_or(1.0);
    let [y, p, r] = how.turn_deg;
    let camera = turned(
        &view.camera,
        &Pose::from_euler_deg(y, p, r).rotation,
        centre,
    );
    let triangles: Vec<[u32; 3]> = face.triangles().collect();
    let mesh = MeshData::new(&face.positions, &triangles).with_colors(&face.colors);
    let options = RenderOptions {
        width: view.width,
        height: view.height,
        supersample: how.supersample.max(1),
        background: Background::Transparent,
        ..RenderOptions::default()
    };
    let illumination = how.illumination.as_ref().unwrap_or(&view.illumination);
    render(
        &mesh,
        &camera.render_camera(view.width, view.height, size),
        illumination,
        &options,
    )
    .map_err(|e| FaceError::Invalid(format!("cannot render the fitted face: {e}")))
}

/// [`rerender`] with the colours read per pixel from a texture map at the model's texture
/// coordinates `uvs`: the face is drawn in white (its shading), and every pixel whose centre
/// a triangle covers becomes that shading times the map's colour there (bilinear, at the
/// barycentric mix of the triangle's coordinates) plus `offsets` mixed the same way (per
/// vertex, e.g. an attribute's colour change; empty for none). Edge pixels no triangle
/// centre covers keep `face`'s vertex colours. O(pixels) on top of two renders.
pub fn rerender_mapped(
    face: &Mesh,
    view: &ViewFit,
    how: &Rerender,
    uvs: &[[f32; 2]],
    map: &TextureMap,
    offsets: &[[f32; 3]],
) -> Result<Rendered, FaceError> {
    if uvs.len() != face.positions.len() || !(offsets.is_empty() || offsets.len() == uvs.len()) {
        return Err(FaceError::Invalid(format!(
            "{} texture coordinates and {} colour offsets for a face of {} vertices",
            uvs.len(),
            offsets.len(),
            face.positions.len()
        )));
    }
    let mut drawn = rerender(face, view, how)?;
    let mut white = face.clone();
    white.colors = vec![[1.0; 3]; face.positions.len()];
    let shade = rerender(&white, view, how)?;
    let triangles: Vec<[u32; 3]> = face.triangles().collect();
    let b = &drawn.buffers;
    for (i, &t) in b.triangle.iter().enumerate() {
        if t == crate::render::NO_TRIANGLE {
            continue;
        }
        let corners = triangles[t as usize];
        let l = b.bary[i];
        let mix2 = |k: usize| -> f32 { (0..3).map(|c| l[c] * uvs[corners[c] as usize][k]).sum() };
        let mut albedo = map.sample([mix2(0), mix2(1)]);
        if !offsets.is_empty() {
            for (k, a) in albedo.iter_mut().enumerate() {
                *a += (0..3)
                    .map(|c| l[c] * offsets[corners[c] as usize][k])
                    .sum::<f32>();
            }
        }
        let s = shade.color[i];
        for k in 0..3 {
            let v = s[k] * albedo[k];
            drawn.color[i][k] = v;
            drawn.image.data[4 * i + k] = (v.clamp(0.0, 1.0) * 255.0).round() as u8;
        }
    }
    Ok(drawn)
}

/// `photo` (8-bit RGB or RGBA, the size of `layer`) with the RGBA `layer` drawn over it, its
/// edge feathered over `feather_px` pixels (see the module docs). The result is RGB.
pub fn composite(
    photo: &Image<u8>,
    layer: &Image<u8>,
    feather_px: f64,
) -> Result<Image<u8>, FaceError> {
    let (w, h) = (layer.width, layer.height);
    if photo.width != w || photo.height != h || layer.channels != 4 {
        return Err(FaceError::Invalid(format!(
            "the photo is {}×{}, the rendering {}×{}; they must be the same size",
            photo.width, photo.height, w, h
        )));
    }
    let mut alpha: Vec<f32> = layer
        .data
        .chunks_exact(4)
        .map(|p| p[3] as f32 / 255.0)
        .collect();
    // A radius past the image's size blurs no further (and keeps the cost bounded).
    let radius = (feather_px.max(0.0) / 2.0).min(w.max(h) as f64).round() as usize;
    if radius > 0 {
        let mask = alpha.clone();
        let mut blurred = box_blur(&mask, w, h, radius);
        blurred = box_blur(&blurred, w, h, radius);
        // Inside the mask, ramp from 0 at the edge (blurred = ½) to 1 a feather inside.
        for (a, (&m, &b)) in alpha.iter_mut().zip(mask.iter().zip(&blurred)) {
            *a = m * ((b - 0.5) * 2.0).clamp(0.0, 1.0);
        }
    }
    let mut out = Image::<u8>::new(w, h, 3);
    let pc = photo.channels;
    for i in 0..w * h {
        let a = alpha[i];
        for c in 0..3 {
            let under = photo.data[i * pc + c.min(pc - 1)] as f32;
            let over = layer.data[4 * i + c] as f32;
            out.data[3 * i + c] = (a * over + (1.0 - a) * under).round().clamp(0.0, 255.0) as u8;
        }
    }
    Ok(out)
}

/// A (2r+1)² box mean, clamped at the borders; O(pixels).
fn box_blur(v: &[f32], w: usize, h: usize, r: usize) -> Vec<f32> {
    let pass = |src: &[f32], len: usize, count: usize, at: &dyn Fn(usize, usize) -> usize| {
        let mut dst = vec![0.0f32; src.len()];
        for line in 0..count {
            let mut sum = 0.0f32;
            let get = |i: isize| src[at(line, i.clamp(0, len as isize - 1) as usize)];
            for i in -(r as isize)..=(r as isize) {
                sum += get(i);
            }
            for i in 0..len {
                dst[at(line, i)] = sum / (2 * r + 1) as f32;
                sum += get(i as isize + r as isize + 1) - get(i as isize - r as isize);
            }
        }
        dst
    };
    let rows = pass(v, w, h, &|line, i| line * w + i);
    pass(&rows, h, w, &|line, i| i * w + line)
}

/// `texture` changed as the model's colours changed from `before` to `after` (an attribute
/// edit): texture + (after − before), clamped to [0, 1].
pub fn transfer_colors(
    texture: &[[f32; 3]],
    before: &[[f32; 3]],
    after: &[[f32; 3]],
) -> Vec<[f32; 3]> {
    texture
        .iter()
        .zip(before.iter().zip(after))
        .map(|(t, (b, a))| std::array::from_fn(|k| (t[k] + a[k] - b[k]).clamp(0.0, 1.0)))
        .collect()
}

/// `layer` (RGBA) with its alpha scaled by `opacity` (0 … 1).
pub fn with_opacity(layer: &Image<u8>, opacity: f32) -> Image<u8> {
    let mut out = layer.clone();
    if out.channels == 4 {
        for px in out.data.chunks_exact_mut(4) {
            px[3] = (px[3] as f32 * opacity.clamp(0.0, 1.0)).round() as u8;
        }
    }
    out
}

/// |photo − drawn| × 4 per channel where `drawn` (RGBA, the photo's size) covers the photo
/// (8-bit RGB), the photo at a quarter of its brightness elsewhere: where a fit misses.
pub fn residual_image(photo: &Image<u8>, drawn: &Image<u8>) -> Image<u8> {
    let mut out = Image::<u8>::new(photo.width, photo.height, 3);
    let pc = photo.channels;
    for i in 0..photo.width * photo.height {
        let d = &drawn.data[4 * i..4 * i + 4];
        for c in 0..3 {
            let p = photo.data[i * pc + c.min(pc - 1)];
            out.data[3 * i + c] = if d[3] > 0 {
                (u32::from(p.abs_diff(d[c])) * 4).min(255) as u8
            } else {
                p / 4
            };
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_turn_keeps_the_centre_in_place() {
        let c = [1.0, 2.0, 3.0];
        for model in [
            CameraModel::Orthographic { scale: 10.0 },
            CameraModel::Perspective {
                focal_px: 500.0,
                principal: [100.0, 80.0],
            },
        ] {
            let cam = FitCamera {
                rotation: Pose::from_euler_deg(10.0, 5.0, 0.0).rotation,
                translation: [50.0, 40.0, -80.0],
                model,
            };
            let t = turned(&cam, &Pose::from_euler_deg(30.0, 0.0, 0.0).rotation, c);
            let (a, b) = (cam.project(c), t.project(c));
            assert!((a[0] - b[0]).abs() < 1e-9 && (a[1] - b[1]).abs() < 1e-9);
            assert!((t.euler_deg()[0] - cam.euler_deg()[0]).abs() > 1.0);
        }
    }

    #[test]
    fn composite_keeps_the_photo_outside_and_the_layer_deep_inside() {
        let (w, h) = (40, 30);
        let mut photo = Image::<u8>::new(w, h, 3);
        photo.data.fill(10);
        let mut layer = Image::<u8>::new(w, h, 4);
        for y in 5..25 {
            for x in 5..35 {
                let i = 4 * (y * w + x);
                layer.data[i..i + 4].copy_from_slice(&[200, 200, 200, 255]);
            }
        }
        let out = composite(&photo, &layer, 6.0).unwrap();
        let at = |x: usize, y: usize| out.data[3 * (y * w + x)];
        assert_eq!(at(1, 1), 10);
        assert_eq!(at(20, 15), 200);
        let edge = at(5, 15);
        assert!(edge > 10 && edge < 200, "{edge}"); // feathered
        assert!(composite(&photo, &Image::<u8>::new(4, 4, 4), 2.0).is_err());
    }
}
