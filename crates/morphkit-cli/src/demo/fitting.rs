//! The demo's fitting page: the demo's face model fitted to a public-domain portrait
//! (scikit-image's astronaut, Eileen Collins) from its automatic landmarks, its texture read
//! from the photo, and the face drawn anew — turned, relit, smiling — in the photo.

use super::strips::rgb_over_white;
use anyhow::Result;
use morphkit::face::fit::face_fit::FaceFit;
use morphkit::face::fit::rerender::{residual_image, transfer_colors, with_opacity};
use morphkit::face::fit::{
    composite, fit_face, rerender, rerender_mapped, FitInput, FitOptions, LandmarkMap, Photo,
    Rerender,
};
use morphkit::face::{AttributeDirection, FaceModel};
use morphkit::landmarks::{self, Rgb8};
use morphkit::mesh::Mesh;
use morphkit::raster::io::decode_image;
use morphkit::raster::resize::resize;
use morphkit::raster::{Image, Interpolation};

const ASTRONAUT: &[u8] = include_bytes!("../../../morphkit/tests/data/landmarks/astronaut.png");

/// Each picture of the strip, this size.
const SIZE: (usize, usize) = (200, 240);

/// (the pictures of the strip, the caption).
pub fn fitting(model: &FaceModel, smile: &AttributeDirection) -> Result<(Vec<Image<u8>>, String)> {
    let image = decode_image(ASTRONAUT, "astronaut.png")?;
    let photo = Photo::from_image(&image);
    let rgb = Rgb8::from_image(&image);
    let photo8 = Image {
        width: rgb.width,
        height: rgb.height,
        channels: 3,
        data: rgb.data,
    };
    let face = landmarks::shared()?.largest_face(&image)?;
    let correspondences = LandmarkMap::MediaPipe468.resolve(model, face.points.len())?;
    let input = FitInput {
        photo: &photo,
        points: &face.points,
        correspondences: &correspondences,
    };
    let options = FitOptions {
        texture_map: (!model.uvs.is_empty()).then_some(512),
        ..FitOptions::default()
    };
    let fit = fit_face(model, &[input], &options)?;
    let view = &fit.views[0];

    // The crop around the face that every picture shows.
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in &face.points {
        lo = [lo[0].min(p.x), lo[1].min(p.y)];
        hi = [hi[0].max(p.x), hi[1].max(p.y)];
    }
    let (cx, cy) = (0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]));
    let h = 1.9 * (hi[1] - lo[1]);
    let w = h * SIZE.0 as f64 / SIZE.1 as f64;
    let crop = |img: &Image<u8>| -> Image<u8> {
        let (x0, y0) = (
            (cx - 0.5 * w).max(0.0) as usize,
            (cy - 0.5 * h).max(0.0) as usize,
        );
        let (cw, ch) = (
            (w as usize).min(img.width - x0),
            (h as usize).min(img.height - y0),
        );
        let c = img.channels;
        let mut out = Image::<u8>::new(cw, ch, c);
        for y in 0..ch {
            let src = ((y0 + y) * img.width + x0) * c;
            out.data[y * cw * c..(y + 1) * cw * c].copy_from_slice(&img.data[src..src + cw * c]);
        }
        resize(&out, SIZE.0, SIZE.1, Interpolation::Bilinear)
    };

    let model_face = model.instance(&fit.coefficients)?;
    let textured = with_colors(&model_face, &fit.texture.colors);
    let draw =
        |mesh: &Mesh, how: &Rerender| -> Result<Image<u8>> { Ok(rerender(mesh, view, how)?.image) };
    // The re-renders read the texture map where there is one (it keeps the photo's detail).
    let draw_textured = |how: &Rerender| -> Result<Image<u8>> {
        Ok(match &fit.texture_map {
            Some(map) => rerender_mapped(&textured, view, how, &model.uvs, map, &[])?.image,
            None => draw(&textured, how)?,
        })
    };
    let at_fit = Rerender::default();
    let over = |layer: &Image<u8>, feather: f64| composite(&photo8, layer, feather);
    let feather = 0.015 * photo8.width.min(photo8.height) as f64;

    // 1. The photo; 2. the landmark fit (model colours) over it; 3. the residual.
    let model_drawn = draw(&model_face, &at_fit)?;
    let fitted_over = over(&with_opacity(&model_drawn, 0.75), 0.0)?;
    let textured_drawn = draw_textured(&at_fit)?;
    let residual = residual_image(&photo8, &model_drawn);
    // 4. The extracted texture alone; 5–6. turned ±30°; 7. a new light; 8. smiling.
    let turned = |yaw: f64| -> Result<Image<u8>> {
        let how = Rerender {
            turn_deg: [yaw, 0.0, 0.0],
            ..Rerender::default()
        };
        over(&draw_textured(&how)?, feather).map_err(Into::into)
    };
    // The fitted light's strength from the right: albedo and light are only known up to a
    // common scale, so a new light keeps the fitted one's intensities.
    let mut side_light = view.illumination.clone();
    if let Some(l) = side_light.lights.first_mut() {
        l.direction = [0.9, 0.25, 0.35];
    }
    let relit = over(
        &draw_textured(&Rerender {
            illumination: Some(side_light),
            ..Rerender::default()
        })?,
        feather,
    )?;
    let smiling = smiling(model, smile, &fit, &model_face)?;
    let smiling = over(&draw(&smiling, &at_fit)?, feather)?;
    let pictures = vec![
        crop(&photo8),
        crop(&fitted_over),
        crop(&residual),
        crop(&rgb_over_white(&textured_drawn)),
        crop(&turned(-30.0)?),
        crop(&turned(30.0)?),
        crop(&relit),
        crop(&smiling),
    ];
    let e = &view.landmark_error;
    let caption = format!(
        "the face model fitted to a public-domain portrait from its 468 automatic landmarks (`morphkit face fit`): photo | the fit (landmarks, then analysis-by-synthesis against the photo), model colours over the photo ({:.2} px RMS landmark error) | |photo − fit| × 4 | the texture map read from the photo, the fitted light divided out | drawn again turned −30° and +30° | under a new light from the right | with +3σ of the learnt smile direction (per-vertex texture), each pasted back into the photo (`face render --fit … --composite`); camera, shape, light and colour in {:.0} ms",
        e.rms_px,
        fit.stages.iter().map(|s| s.seconds).sum::<f64>() * 1e3
    );
    Ok((pictures, caption))
}

fn with_colors(mesh: &Mesh, colors: &[[f32; 3]]) -> Mesh {
    let mut m = mesh.clone();
    m.colors = colors.to_vec();
    m
}

/// The fitted face moved along `smile` by 3 label standard deviations, with the photo's
/// texture plus the direction's colour change.
fn smiling(
    model: &FaceModel,
    smile: &AttributeDirection,
    fit: &FaceFit,
    fitted: &Mesh,
) -> Result<Mesh> {
    let (mut mesh, _) = smile.apply(model, &fit.coefficients, 3.0 * smile.label_std)?;
    mesh.colors = transfer_colors(&fit.texture.colors, &fitted.colors, &mesh.colors);
    Ok(mesh)
}
