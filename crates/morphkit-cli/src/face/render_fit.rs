//! `morphkit face render --fit`: a fitted face drawn anew — turned, relit, changed along an
//! attribute — and optionally pasted into the photo.

use super::load_model;
use crate::failure::bad_input;
use crate::output::{check_not_input, check_output, write_atomic};
use anyhow::{Context, Result};
use clap::ValueEnum;
use morphkit::face::fit::rerender::transfer_colors;
use morphkit::face::fit::{
    composite, fit_from_json, rerender, rerender_mapped, Rerender, TextureMap,
};
use morphkit::face::AttributeDirection;
use morphkit::landmarks::models::sha256_hex;
use morphkit::raster::image::{AnyImage, Image};
use morphkit::raster::io::{encode_image, output_format, read_image};
use std::path::Path;
use std::time::Instant;

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TextureArg {
    /// The colours read from the photo (FIT.json's texture).
    Extracted,
    /// The model's colours for the fitted colour coefficients.
    Model,
}

/// The `--fit` arguments of `face render`.
pub struct FitRender<'a> {
    pub model: &'a Path,
    pub fit: &'a Path,
    pub attribute: Option<&'a Path>,
    pub amount: f64,
    pub texture: TextureArg,
    pub texture_map: Option<&'a Path>,
    pub composite: Option<&'a Path>,
    pub feather: Option<f64>,
    pub output: &'a Path,
}

pub fn render_fit(a: &FitRender, view: &crate::render::View) -> Result<()> {
    let prepared = view.prepare()?;
    output_format(a.output)?;
    let mut inputs: Vec<&Path> = vec![a.model, a.fit];
    inputs.extend(a.attribute);
    inputs.extend(a.composite);
    inputs.extend(a.texture_map);
    check_output(a.output, &inputs)?;
    if a.texture_map.is_some() && a.texture == TextureArg::Model {
        return Err(bad_input(
            "--texture-map with --texture model: the map is the photo's texture; drop one",
        ));
    }
    if !a.amount.is_finite() {
        return Err(bad_input(format!(
            "--amount {}: not a finite number",
            a.amount
        )));
    }
    if let Some(f) = a.feather {
        if !(f.is_finite() && f >= 0.0) {
            return Err(bad_input(format!("--feather {f}: expected pixels ≥ 0")));
        }
    }
    let model = load_model(a.model)?;
    let name = a.fit.display().to_string();
    let text = std::fs::read_to_string(a.fit)
        .map_err(|e| bad_input(format!("{name}: cannot read: {e}")))?;
    let fit = fit_from_json(&text, &name)?;
    let checksum = sha256_hex(&std::fs::read(a.model)?);
    if !fit.provenance.model_sha256.is_empty() && fit.provenance.model_sha256 != checksum {
        return Err(bad_input(format!(
            "{name} was fitted with another model ({}, sha256 {}…), not {}",
            fit.provenance.model_file,
            &fit.provenance.model_sha256[..12.min(fit.provenance.model_sha256.len())],
            a.model.display()
        )));
    }
    let (mut face, _) = match a.attribute {
        Some(dir) => {
            let dname = dir.display().to_string();
            let dtext = std::fs::read_to_string(dir)
                .map_err(|e| bad_input(format!("{dname}: cannot read: {e}")))?;
            let d = AttributeDirection::from_json(&dtext, &dname)?;
            d.check(&model, &dname)?;
            d.apply(&model, &fit.coefficients, a.amount)
                .with_context(|| name.clone())?
        }
        None => (
            model
                .instance(&fit.coefficients)
                .with_context(|| name.clone())?,
            fit.coefficients.clone(),
        ),
    };
    // The map given, or else the one FIT.json names (as given to `face fit`, or beside
    // FIT.json), unless the model's colours are asked for.
    let recorded = match (&fit.provenance.texture_map, a.texture) {
        (Some(p), TextureArg::Extracted) if a.texture_map.is_none() => {
            let beside = a.fit.parent().map(|d| d.join(p));
            let found = [Some(std::path::PathBuf::from(p)), beside]
                .into_iter()
                .flatten()
                .find(|c| c.is_file());
            if found.is_none() {
                eprintln!(
                    "note: {name} names the texture map {p}, which is not there; drawing with the per-vertex texture"
                );
            }
            found
        }
        _ => None,
    };
    if let Some(r) = &recorded {
        check_not_input(a.output, &[r.as_path()])?;
    }
    let map = match a.texture_map.or(recorded.as_deref()) {
        None => None,
        Some(p) => {
            if model.uvs.is_empty() {
                return Err(bad_input(format!(
                    "--texture-map {}: {} has no texture coordinates",
                    p.display(),
                    a.model.display()
                )));
            }
            let img = read_image(p)?;
            Some(TextureMap::from_image(&img).ok_or_else(|| {
                let (w, h) = img.size();
                bad_input(format!(
                    "--texture-map {}: {w}×{h}; a texture map is square",
                    p.display()
                ))
            })?)
        }
    };
    // With a map, the attribute's colour change is added per pixel on top of it.
    let offsets: Vec<[f32; 3]> = match (&map, a.attribute) {
        (Some(_), Some(_)) => {
            let base = model.instance(&fit.coefficients)?.colors;
            face.colors
                .iter()
                .zip(&base)
                .map(|(c, b)| [0, 1, 2].map(|k| c[k] - b[k]))
                .collect()
        }
        _ => Vec::new(),
    };
    if a.texture == TextureArg::Extracted {
        match &fit.texture {
            Some(t) if t.colors.len() == face.positions.len() => {
                // The attribute's colour change applies on top of the photo's colours.
                let model_colors = model.instance(&fit.coefficients)?.colors;
                face.colors = transfer_colors(&t.colors, &model_colors, &face.colors);
            }
            _ => {
                return Err(bad_input(format!(
                    "{name} has no texture for this model's {} vertices; use --texture model",
                    face.positions.len()
                )))
            }
        }
    }
    let mut v = fit.views[0].clone();
    if let Some((w, h)) = view.size_given()? {
        // Scale the camera with the image.
        let k = w as f64 / v.width as f64;
        v.camera = scaled(&v.camera, k, h as f64 / v.height as f64);
        v.width = w;
        v.height = h;
    }
    let how = Rerender {
        turn_deg: view.turn_deg(),
        illumination: view.light_given().then(|| prepared.illumination.clone()),
        supersample: view.supersample().max(2),
    };
    let start = Instant::now();
    let drawn = match &map {
        Some(m) => rerender_mapped(&face, &v, &how, &model.uvs, m, &offsets),
        None => rerender(&face, &v, &how),
    }
    .with_context(|| name.clone())?;
    let image = match a.composite {
        None => drawn.image,
        Some(photo_path) => {
            let photo = read_image(photo_path)?;
            let rgb = morphkit::landmarks::Rgb8::from_image(&photo);
            if (rgb.width, rgb.height) != (v.width, v.height) {
                return Err(bad_input(format!(
                    "--composite {}: {}×{}, but the rendering is {}×{} (the fitted photo's size, or --size)",
                    photo_path.display(),
                    rgb.width,
                    rgb.height,
                    v.width,
                    v.height
                )));
            }
            let under = Image {
                width: rgb.width,
                height: rgb.height,
                channels: 3,
                data: rgb.data,
            };
            let feather = a.feather.unwrap_or(0.015 * v.width.min(v.height) as f64);
            composite(&under, &drawn.image, feather)?
        }
    };
    write_atomic(a.output, &encode_image(&AnyImage::U8(image), a.output)?)?;
    let covered = drawn
        .buffers
        .triangle
        .iter()
        .filter(|&&t| t != morphkit::render::NO_TRIANGLE)
        .count();
    say!(
        "rendered the fitted face at {}×{} in {:.1} ms: {covered} pixels covered → {}",
        v.width,
        v.height,
        start.elapsed().as_secs_f64() * 1e3,
        a.output.display()
    );
    Ok(())
}

/// `camera` for an image scaled by (kx, ky) (the same face, bigger or smaller).
fn scaled(
    camera: &morphkit::face::fit::FitCamera,
    kx: f64,
    ky: f64,
) -> morphkit::face::fit::FitCamera {
    use morphkit::face::fit::CameraModel;
    let k = kx.min(ky);
    let mut c = *camera;
    match &mut c.model {
        CameraModel::Orthographic { scale } => {
            *scale *= k;
            c.translation[0] = (c.translation[0] + 0.5) * kx - 0.5;
            c.translation[1] = (c.translation[1] + 0.5) * ky - 0.5;
        }
        CameraModel::Perspective {
            focal_px,
            principal,
        } => {
            *focal_px *= k;
            principal[0] = (principal[0] + 0.5) * kx - 0.5;
            principal[1] = (principal[1] + 0.5) * ky - 0.5;
        }
    }
    c
}
