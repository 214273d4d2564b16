//! The fit file (FIT.json): what a fit found, for `face render --fit` and for other tools.
//!
//! ```text
//! {
//!   "format": "morphkit-face-fit", "version": 1,
//!   "model": {"file": "model.safetensors", "sha256": "…", "vertices": 28881},
//!   "landmark_map": "mediapipe468",
//!   "shape": [α…], "color": [β…], "expression": [γ…],        // standard deviations
//!   "cameras": [{
//!     "image": "a.jpg", "width": 512, "height": 512,
//!     "P": [[…4], […4], […4]],        // (u, v, 1) ∝ P·(x, y, z, 1): model units → pixels
//!     "projection": "orthographic" | "perspective",
//!     "scale_px_per_unit": s | "focal_px": f, "principal_point": [c_x, c_y],
//!     "rotation": [[…3], […3], […3]], "yaw_deg": …, "pitch_deg": …, "roll_deg": …,
//!     "translation": [t_x, t_y, t_z],  // orthographic: pixels (t_z unused); perspective: model units
//!     "illumination": {"ambient": [r, g, b], "lights": [{"direction": […3], "intensity": […3]}],
//!                      "contrast": 1, "gains": [1, 1, 1], "offsets": [0, 0, 0]},
//!     "landmark_error_px": {"rms": …, "mean": …, "max": …},
//!     "photometric_rms": …            // colour units (0–1) at the visible vertices
//!   }],
//!   "stages": [{"name": "landmarks", "iterations": …, "seconds": …, "losses": […]}, …],
//!   "converged": true, "forced": false,
//!   "texture_map": "map.png",          // only when one was written (the path as given)
//!   "texture": [r, g, b, r, g, b, …]   // per vertex, 0–1, illumination divided out
//! }
//! ```
//! Pixels: x right, y down, pixel centres at integers (the point files' convention).

use super::camera::{CameraModel, FitCamera};
use super::face_fit::{FaceFit, ViewFit};
use super::landmark_fit::ReprojectionError;
use super::texture::Texture;
use crate::face::{Coefficients, FaceError};
use crate::render::{DirectedLight, Illumination};
use serde_json::{json, Value};

/// Where a fit came from: the model and photo files, and whether it met its threshold.
#[derive(Clone, Debug, PartialEq)]
pub struct FitProvenance {
    pub model_file: String,
    pub model_sha256: String,
    pub model_vertices: usize,
    pub landmark_map: String,
    /// One per view.
    pub images: Vec<String>,
    pub converged: bool,
    /// Written although it did not converge (`--force`).
    pub forced: bool,
    /// The texture map written with the fit, as its path was given.
    pub texture_map: Option<String>,
}

fn round(v: f64, digits: i32) -> f64 {
    let k = 10f64.powi(digits);
    (v * k).round() / k
}

fn illumination_json(i: &Illumination) -> Value {
    json!({
        "ambient": i.ambient,
        "lights": i.lights.iter().map(|l| json!({"direction": l.direction, "intensity": l.intensity})).collect::<Vec<_>>(),
        "contrast": i.contrast,
        "gains": i.gains,
        "offsets": i.offsets,
    })
}

/// The fit file's text.
pub fn fit_to_json(fit: &FaceFit, p: &FitProvenance) -> String {
    let cameras: Vec<Value> = fit
        .views
        .iter()
        .zip(&p.images)
        .map(|(v, image)| {
            let c = &v.camera;
            let [yaw, pitch, roll] = c.euler_deg();
            let mut o = json!({
                "image": image, "width": v.width, "height": v.height,
                "P": c.matrix(),
                "rotation": c.rotation, "yaw_deg": yaw, "pitch_deg": pitch, "roll_deg": roll,
                "translation": c.translation,
                "illumination": illumination_json(&v.illumination),
                "landmark_error_px": {"rms": v.landmark_error.rms_px, "mean": v.landmark_error.mean_px, "max": v.landmark_error.max_px},
                "photometric_rms": v.photometric_rms,
            });
            match c.model {
                CameraModel::Orthographic { scale } => {
                    o["projection"] = json!("orthographic");
                    o["scale_px_per_unit"] = json!(scale);
                }
                CameraModel::Perspective { focal_px, principal } => {
                    o["projection"] = json!("perspective");
                    o["focal_px"] = json!(focal_px);
                    o["principal_point"] = json!(principal);
                }
            }
            o
        })
        .collect();
    let c = &fit.coefficients;
    let texture: Vec<f64> = fit
        .texture
        .colors
        .iter()
        .flatten()
        .map(|&v| round(v as f64, 4))
        .collect();
    let mut out = json!({
        "format": "morphkit-face-fit",
        "version": 1,
        "model": {"file": p.model_file, "sha256": p.model_sha256, "vertices": p.model_vertices},
        "landmark_map": p.landmark_map,
        "shape": c.shape, "color": c.color, "expression": c.expression,
        "cameras": cameras,
        "stages": fit.stages.iter().map(|s| json!({"name": s.name, "iterations": s.iterations, "seconds": s.seconds, "losses": s.losses})).collect::<Vec<_>>(),
        "converged": p.converged,
        "forced": p.forced,
        "texture": texture,
    });
    if let Some(map) = &p.texture_map {
        out["texture_map"] = json!(map);
    }
    out.to_string()
}

/// A fit read back: coefficients, one camera + illumination + size per view, the texture.
#[derive(Clone, Debug)]
pub struct FitFile {
    pub coefficients: Coefficients,
    pub views: Vec<ViewFit>,
    pub texture: Option<Texture>,
    pub provenance: FitProvenance,
}

/// Parses a fit file (`file` names it in errors).
pub fn fit_from_json(text: &str, file: &str) -> Result<FitFile, FaceError> {
    let bad = |m: String| FaceError::file(file, m);
    let v: Value = serde_json::from_str(text).map_err(|e| bad(format!("not JSON: {e}")))?;
    if v.get("format").and_then(Value::as_str) != Some("morphkit-face-fit") {
        return Err(bad(
            "not a morphkit fit file (\"format\": \"morphkit-face-fit\" missing)".into(),
        ));
    }
    let num = |o: &Value, key: &str| -> Result<f64, FaceError> {
        o.get(key)
            .and_then(Value::as_f64)
            .filter(|x| x.is_finite())
            .ok_or_else(|| bad(format!("\"{key}\" must be a finite number")))
    };
    let list = |o: &Value, key: &str| -> Result<Vec<f64>, FaceError> {
        match o.get(key) {
            None | Some(Value::Null) => Ok(Vec::new()),
            Some(Value::Array(a)) => a
                .iter()
                .map(|x| x.as_f64().filter(|x| x.is_finite()))
                .collect::<Option<Vec<f64>>>()
                .ok_or_else(|| bad(format!("\"{key}\" must be a list of finite numbers"))),
            Some(_) => Err(bad(format!("\"{key}\" must be a list of numbers"))),
        }
    };
    let fixed = |o: &Value, key: &str, n: usize| -> Result<Vec<f64>, FaceError> {
        let l = list(o, key)?;
        if l.len() == n {
            Ok(l)
        } else {
            Err(bad(format!(
                "\"{key}\" must have {n} numbers, not {}",
                l.len()
            )))
        }
    };
    let model = v.get("model").cloned().unwrap_or(Value::Null);
    let cams = v
        .get("cameras")
        .and_then(Value::as_array)
        .filter(|a| !a.is_empty())
        .ok_or_else(|| bad("\"cameras\" must be a non-empty list".into()))?;
    let mut views = Vec::new();
    let mut images = Vec::new();
    for c in cams {
        let rows = c
            .get("rotation")
            .and_then(Value::as_array)
            .filter(|r| r.len() == 3)
            .ok_or_else(|| bad("\"rotation\" must be 3 rows".into()))?;
        let mut rotation = [[0.0; 3]; 3];
        for (i, r) in rows.iter().enumerate() {
            let r = fixed(&json!({"row": r}), "row", 3)?;
            rotation[i] = [r[0], r[1], r[2]];
        }
        let t = fixed(c, "translation", 3)?;
        let model = match c.get("projection").and_then(Value::as_str) {
            Some("orthographic") => CameraModel::Orthographic {
                scale: num(c, "scale_px_per_unit")?,
            },
            Some("perspective") => {
                let pp = fixed(c, "principal_point", 2)?;
                CameraModel::Perspective {
                    focal_px: num(c, "focal_px")?,
                    principal: [pp[0], pp[1]],
                }
            }
            _ => {
                return Err(bad(
                    "\"projection\" must be \"orthographic\" or \"perspective\"".into(),
                ))
            }
        };
        let size = |key: &str| -> Result<usize, FaceError> {
            c.get(key)
                .and_then(Value::as_u64)
                .filter(|&s| s > 0 && s <= 1 << 20)
                .map(|s| s as usize)
                .ok_or_else(|| bad(format!("\"{key}\" must be a positive integer")))
        };
        let il = c.get("illumination").cloned().unwrap_or(Value::Null);
        let v3 = |o: &Value, key: &str| -> Result<[f32; 3], FaceError> {
            let l = fixed(o, key, 3)?;
            Ok([l[0] as f32, l[1] as f32, l[2] as f32])
        };
        let lights = il
            .get("lights")
            .and_then(Value::as_array)
            .cloned()
            .unwrap_or_default()
            .iter()
            .map(|l| {
                let d = fixed(l, "direction", 3)?;
                Ok(DirectedLight {
                    direction: [d[0], d[1], d[2]],
                    intensity: v3(l, "intensity")?,
                })
            })
            .collect::<Result<Vec<_>, FaceError>>()?;
        let illumination = Illumination {
            ambient: v3(&il, "ambient")?,
            lights,
            contrast: num(&il, "contrast")? as f32,
            gains: v3(&il, "gains")?,
            offsets: v3(&il, "offsets")?,
            ..Illumination::default()
        };
        let err = c.get("landmark_error_px").cloned().unwrap_or(Value::Null);
        views.push(ViewFit {
            width: size("width")?,
            height: size("height")?,
            camera: FitCamera {
                rotation,
                translation: [t[0], t[1], t[2]],
                model,
            },
            illumination,
            landmark_error: ReprojectionError {
                rms_px: num(&err, "rms").unwrap_or(f64::NAN),
                mean_px: num(&err, "mean").unwrap_or(f64::NAN),
                max_px: num(&err, "max").unwrap_or(f64::NAN),
            },
            photometric_rms: num(c, "photometric_rms").unwrap_or(f64::NAN),
            landmark_vertices: Vec::new(),
        });
        images.push(
            c.get("image")
                .and_then(Value::as_str)
                .unwrap_or("")
                .to_string(),
        );
    }
    let tex = list(&v, "texture")?;
    let texture = (!tex.is_empty()).then(|| Texture {
        colors: tex
            .chunks_exact(3)
            .map(|c| [c[0] as f32, c[1] as f32, c[2] as f32])
            .collect(),
        from_photo: Vec::new(),
    });
    let model_vertices = model.get("vertices").and_then(Value::as_u64).unwrap_or(0) as usize;
    if let Some(t) = &texture {
        if tex.len() % 3 != 0 || (model_vertices > 0 && t.colors.len() != model_vertices) {
            return Err(bad(format!(
                "\"texture\" has {} values; expected 3 per model vertex ({model_vertices})",
                tex.len()
            )));
        }
    }
    Ok(FitFile {
        coefficients: Coefficients {
            shape: list(&v, "shape")?,
            color: list(&v, "color")?,
            expression: list(&v, "expression")?,
        },
        views,
        texture,
        provenance: FitProvenance {
            model_file: model
                .get("file")
                .and_then(Value::as_str)
                .unwrap_or("")
                .to_string(),
            model_sha256: model
                .get("sha256")
                .and_then(Value::as_str)
                .unwrap_or("")
                .to_string(),
            model_vertices,
            landmark_map: v
                .get("landmark_map")
                .and_then(Value::as_str)
                .unwrap_or("")
                .to_string(),
            images,
            converged: v.get("converged").and_then(Value::as_bool).unwrap_or(false),
            forced: v.get("forced").and_then(Value::as_bool).unwrap_or(false),
            texture_map: v
                .get("texture_map")
                .and_then(Value::as_str)
                .map(str::to_string),
        },
    })
}
