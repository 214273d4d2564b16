//! The whole fit of the model to one or more photos of one face: stage 1 ([`fit_landmarks`]:
//! cameras and shape), the light and the colour coefficients ([`fit_light_and_color`], per
//! photo; with several photos the colour coefficients of the first start stage 2), stage 2
//! ([`fit_image`], analysis-by-synthesis: everything refined together against the photos;
//! skipped when [`FitOptions::image`] is `None`), and the texture ([`extract_texture`]; with
//! several photos, per vertex the weighted mean of what each photo shows).

use super::camera::FitCamera;
use super::image_fit::{fit_image, FitState, ImageFitOptions, LandmarkedPhoto};
use super::landmark_fit::{fit_landmarks, LandmarkFitOptions, LandmarkView, ReprojectionError};
use super::landmark_map::Correspondence;
use super::light_fit::{fit_light_and_color, illumination_of, photometric_rms, LightFitOptions};
use super::photo::Photo;
use super::texture::{extract_texture, Texture};
use super::texture_map::{extract_texture_map, MappedFace, TextureMap};
use super::visibility::{vertex_views, VertexViews};
use crate::face::{Coefficients, FaceError, FaceModel};
use crate::geom::Point2;
use crate::mesh::vertex_normals::vertex_normals;
use crate::mesh::Mesh;
use crate::render::Illumination;
use std::time::Instant;

/// One photo and its landmarks.
#[derive(Clone, Copy, Debug)]
pub struct FitInput<'a> {
    pub photo: &'a Photo,
    pub points: &'a [Point2],
    pub correspondences: &'a [Correspondence],
}

/// Options of [`fit_face`].
#[derive(Clone, Debug, PartialEq)]
pub struct FitOptions {
    pub landmarks: LandmarkFitOptions,
    pub light: LightFitOptions,
    /// Stage 2, analysis-by-synthesis; `None`: stop after the landmark and light fits.
    pub image: Option<ImageFitOptions>,
    /// The side of a texture map to extract (texels), for a model with texture coordinates;
    /// `None`: no map.
    pub texture_map: Option<usize>,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            landmarks: LandmarkFitOptions::default(),
            light: LightFitOptions::default(),
            image: Some(ImageFitOptions::default()),
            texture_map: None,
        }
    }
}

/// What was fitted for one photo.
#[derive(Clone, Debug)]
pub struct ViewFit {
    pub width: usize,
    pub height: usize,
    pub camera: FitCamera,
    pub illumination: Illumination,
    pub landmark_error: ReprojectionError,
    /// RMS colour difference model − photo at the visible vertices (colour units, 0–1).
    pub photometric_rms: f64,
    /// The model vertex of each landmark at the end (contour landmarks re-assigned).
    pub landmark_vertices: Vec<u32>,
}

/// One stage's report.
#[derive(Clone, Debug, PartialEq)]
pub struct Stage {
    pub name: &'static str,
    pub iterations: usize,
    pub seconds: f64,
    /// The stage's loss after each iteration.
    pub losses: Vec<f64>,
}

/// The result of [`fit_face`].
#[derive(Clone, Debug)]
pub struct FaceFit {
    pub coefficients: Coefficients,
    pub views: Vec<ViewFit>,
    /// Per-vertex colours read from the photos, illumination divided out.
    pub texture: Texture,
    /// The texture map ([`FitOptions::texture_map`]; with several photos, per texel the
    /// weighted mean).
    pub texture_map: Option<TextureMap>,
    pub stages: Vec<Stage>,
}

/// Fits `model` to the photos (see the module docs).
pub fn fit_face(
    model: &FaceModel,
    inputs: &[FitInput],
    options: &FitOptions,
) -> Result<FaceFit, FaceError> {
    fit_face_with_progress(model, inputs, options, &crate::progress::silent)
}

/// [`fit_face`], telling `progress` of each analysis-by-synthesis iteration (as many as
/// [`ImageFitOptions::iterations`]).
pub fn fit_face_with_progress(
    model: &FaceModel,
    inputs: &[FitInput],
    options: &FitOptions,
    progress: &crate::progress::Progress,
) -> Result<FaceFit, FaceError> {
    if options.texture_map.is_some() && model.uvs.is_empty() {
        return Err(FaceError::Invalid(
            "the model has no texture coordinates, so no texture map can be made (models built from faces on the canonical topology have them)".into(),
        ));
    }
    if let Some(size) = options.texture_map.filter(|s| !(1..=8192).contains(s)) {
        return Err(FaceError::Invalid(format!(
            "texture map size {size}: expected 1 to 8192 texels"
        )));
    }
    let t = Instant::now();
    let views: Vec<LandmarkView> = inputs
        .iter()
        .map(|i| LandmarkView {
            points: i.points,
            correspondences: i.correspondences,
            width: i.photo.width,
            height: i.photo.height,
        })
        .collect();
    let lf = fit_landmarks(model, &views, &options.landmarks)?;
    let mut stages = vec![Stage {
        name: "landmarks",
        iterations: lf.losses.len(),
        seconds: t.elapsed().as_secs_f64(),
        losses: lf.losses.clone(),
    }];

    let t = Instant::now();
    let shape = model.shape_vector(&lf.shape, &lf.expression);
    let positions: Vec<[f64; 3]> = shape.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect();
    let normals = vertex_normals(&Mesh::from_triangles(positions.clone(), &model.triangles));
    let seen: Vec<VertexViews> = inputs
        .iter()
        .zip(&lf.cameras)
        .map(|(i, cam)| {
            vertex_views(
                &positions,
                &normals,
                &model.triangles,
                cam,
                i.photo.width,
                i.photo.height,
            )
        })
        .collect();
    let mut lights = Vec::with_capacity(inputs.len());
    for (k, (i, v)) in inputs.iter().zip(&seen).enumerate() {
        let fitted = fit_light_and_color(model, v, i.photo, &options.light)
            .map_err(|e| FaceError::Invalid(format!("image {}: {e}", k + 1)))?;
        lights.push(fitted);
    }
    stages.push(Stage {
        name: "light-and-color",
        iterations: options.light.rounds.max(1),
        seconds: t.elapsed().as_secs_f64(),
        losses: lights.iter().map(|l| l.rms).collect(),
    });

    let mut state = FitState {
        shape: lf.shape,
        expression: lf.expression,
        color: lights[0].color.clone(),
        cameras: lf.cameras,
        lights: lights.iter().map(|l| light_of(&l.illumination)).collect(),
    };
    let vertices = lf.vertices;
    if let Some(image) = &options.image {
        let t = Instant::now();
        let points: Vec<Vec<Point2>> = inputs
            .iter()
            .map(|i| {
                i.correspondences
                    .iter()
                    .map(|c| i.points[c.point])
                    .collect()
            })
            .collect();
        let photos: Vec<LandmarkedPhoto> = inputs
            .iter()
            .enumerate()
            .map(|(k, i)| LandmarkedPhoto {
                photo: i.photo,
                points: &points[k],
                landmark_vertices: &vertices[k],
                sigma_px: lf.sigma_px[k],
            })
            .collect();
        let fitted = fit_image(model, &photos, &state, image, progress)?;
        stages.push(Stage {
            name: "analysis-by-synthesis",
            iterations: fitted.losses.len(),
            seconds: t.elapsed().as_secs_f64(),
            losses: fitted.losses,
        });
        state = fitted.state;
    }
    let coefficients = Coefficients {
        shape: state.shape.clone(),
        color: state.color.clone(),
        expression: state.expression.clone(),
    };
    let face = model.instance(&coefficients)?;
    let seen: Vec<VertexViews> = if options.image.is_some() {
        let normals = vertex_normals(&face);
        inputs
            .iter()
            .zip(&state.cameras)
            .map(|(i, cam)| {
                vertex_views(
                    &face.positions,
                    &normals,
                    &model.triangles,
                    cam,
                    i.photo.width,
                    i.photo.height,
                )
            })
            .collect()
    } else {
        seen
    };
    let mut sum = vec![[0.0f64; 3]; face.colors.len()];
    let mut weight = vec![0.0f64; face.colors.len()];
    for ((i, v), &l) in inputs.iter().zip(&seen).zip(&state.lights) {
        let tex = extract_texture(v, &face.colors, i.photo, l);
        for (k, (c, w)) in tex.colors.iter().zip(&tex.from_photo).enumerate() {
            let w = f64::from(*w).max(1e-6);
            for ch in 0..3 {
                sum[k][ch] += w * c[ch] as f64;
            }
            weight[k] += w;
        }
    }
    let texture = Texture {
        colors: sum
            .iter()
            .zip(&weight)
            .map(|(s, w)| s.map(|v| (v / w) as f32))
            .collect(),
        from_photo: weight
            .iter()
            .map(|&w| (w / inputs.len() as f64).min(1.0) as f32)
            .collect(),
    };
    let texture_map = options.texture_map.map(|size| {
        let normals = vertex_normals(&face);
        let mapped = MappedFace {
            positions: &face.positions,
            normals: &normals,
            colors: &face.colors,
            triangles: &model.triangles,
            uvs: &model.uvs,
        };
        let maps: Vec<TextureMap> = inputs
            .iter()
            .zip(&state.cameras)
            .zip(&state.lights)
            .map(|((i, cam), &light)| extract_texture_map(mapped, cam, light, i.photo, size))
            .collect();
        mean_map(&maps)
    });
    let views = inputs
        .iter()
        .enumerate()
        .map(|(k, i)| {
            let camera = state.cameras[k];
            let distances: Vec<f64> = i
                .correspondences
                .iter()
                .zip(&vertices[k])
                .map(|(c, &v)| {
                    let [u, w] = camera.project(face.positions[v as usize]);
                    let p = i.points[c.point];
                    ((u - p.x).powi(2) + (w - p.y).powi(2)).sqrt()
                })
                .collect();
            ViewFit {
                width: i.photo.width,
                height: i.photo.height,
                camera,
                illumination: illumination_of(state.lights[k]),
                landmark_error: ReprojectionError::of(&distances),
                photometric_rms: photometric_rms(
                    model,
                    &seen[k],
                    i.photo,
                    &state.color,
                    state.lights[k],
                ),
                landmark_vertices: vertices[k].clone(),
            }
        })
        .collect();
    Ok(FaceFit {
        coefficients,
        views,
        texture,
        texture_map,
        stages,
    })
}

/// Per texel the mean of `maps` weighted by how much each took from its photo.
fn mean_map(maps: &[TextureMap]) -> TextureMap {
    let mut out = maps[0].clone();
    if maps.len() == 1 {
        return out;
    }
    for t in 0..out.rgb.len() {
        let (mut sum, mut weight, mut most) = ([0.0f32; 3], 0.0f32, -1.0f32);
        for m in maps {
            let w = m.from_photo[t].max(1e-6);
            for c in 0..3 {
                sum[c] += w * m.rgb[t][c];
            }
            weight += w;
            most = most.max(m.from_photo[t]);
        }
        out.rgb[t] = sum.map(|s| s / weight);
        out.from_photo[t] = most;
    }
    out
}

/// The (ambient, intensity, direction) of the first directed light of `i` (no light: zero
/// intensity from the camera).
pub fn light_of(i: &Illumination) -> super::light_fit::Light {
    let a = i.ambient.map(f64::from);
    match i.lights.first() {
        Some(l) => (
            a,
            l.intensity.map(f64::from),
            crate::geom::vec3::normalize(l.direction),
        ),
        None => (a, [0.0; 3], [0.0, 0.0, 1.0]),
    }
}
