//! Texture extraction (Blanz & Vetter 1999, §4, "illumination-corrected texture
//! extraction"): the face's own colours read from the photo, with the fitted light divided
//! out so that the face can be lit anew.
//!
//! At a visible vertex the photo shows I = A · shade (see [`super::light_fit`]), so the
//! albedo there is I / shade per channel. The extracted colour is that albedo blended with
//! the model's fitted colour by the weight w = smoothstep(cos 80°, cos 60°, cos θ) of the
//! angle θ between the normal and the view direction — a grazing view gives mostly the
//! model — and is the model's colour where the vertex is hidden or outside the photo.
//! O(n).

use super::light_fit::{shading, Light};
use super::photo::Photo;
use super::visibility::VertexViews;

/// The extracted per-vertex colours (clamped to [0, 1]) and, per vertex, how much of it came
/// from the photo (0 … 1).
#[derive(Clone, Debug)]
pub struct Texture {
    pub colors: Vec<[f32; 3]>,
    pub from_photo: Vec<f32>,
}

/// The texture of the face whose vertices are seen as `views`, under `light`, with the
/// model's colours `model_colors` where the photo does not show it (see the module docs).
pub fn extract_texture(
    views: &VertexViews,
    model_colors: &[[f32; 3]],
    photo: &Photo,
    light: Light,
) -> Texture {
    let mut colors = Vec::with_capacity(model_colors.len());
    let mut from_photo = Vec::with_capacity(model_colors.len());
    for (i, &m) in model_colors.iter().enumerate() {
        let w = photo_weight(views.cos_view[i]);
        let seen = if views.visible[i] && w > 0.0 {
            let [x, y] = views.pixel[i];
            photo.sample(x, y)
        } else {
            None
        };
        match seen {
            Some(observed) => {
                colors.push(corrected(observed, m, views.normal[i], light, w));
                from_photo.push(w as f32);
            }
            None => {
                colors.push(m);
                from_photo.push(0.0);
            }
        }
    }
    Texture { colors, from_photo }
}

/// w = smoothstep(cos 80°, cos 60°, cos θ): how much of a surface point's colour comes from
/// the photo when it is seen at angle θ from its normal.
pub(crate) fn photo_weight(cos_view: f64) -> f64 {
    let (lo, hi) = (80f64.to_radians().cos(), 60f64.to_radians().cos());
    let t = ((cos_view - lo) / (hi - lo)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// The photo's colour with the shading at camera-frame `normal` divided out, blended by `w`
/// with the model's colour `model`, clamped to [0, 1].
pub(crate) fn corrected(
    observed: [f32; 3],
    model: [f32; 3],
    normal: [f64; 3],
    light: Light,
    w: f64,
) -> [f32; 3] {
    let s = shading(normal, light);
    std::array::from_fn(|c| {
        let albedo = if s[c] > 1e-3 {
            observed[c] as f64 / s[c]
        } else {
            model[c] as f64
        };
        (w * albedo + (1.0 - w) * model[c] as f64).clamp(0.0, 1.0) as f32
    })
}
