//! The software renderer and its buffers.

use super::*;

/// Renders a triangle mesh with per-vertex colours [n, 3] in [0, 1] (albedo 0.8 without)
/// and returns a dict: "image" [h, w, 4] uint8 (RGBA), "color" [h, w, 4] float32 (linear),
/// "depth" [h, w] float32 (view depth, inf where empty), "triangle" [h, w] uint32 (the
/// visible triangle, 4294967295 where empty), "barycentric" [h, w, 3] float32.
///
/// The camera frames the mesh (its bounding box fills `fill` of the image) after rotating
/// it by yaw, pitch, roll (degrees); projection "orthographic" or "perspective" (vertical
/// field of view fov_y_deg). Or camera: a fitted camera, the "camera" dict of `fit`
/// ("rotation" [3, 3], "translation" [3], "model" "orthographic" with "scale", or
/// "perspective" with "focal_px" and "principal"): the mesh is drawn exactly where that
/// camera projects it (its "matrix"), e.g. a fitted face, edited, back into its photo's frame;
/// then yaw, pitch, roll, projection, fov_y_deg and fill are not used. ambient: RGB; lights: a list of (direction, intensity RGB)
/// pairs, direction towards the light in camera coordinates (x right, y up, z towards the
/// viewer). Default illumination: the library's (one light from the camera).
#[pyfunction]
#[pyo3(signature = (vertices, triangles, colors = None, width = 512, height = 512, yaw = 0.0, pitch = 0.0, roll = 0.0, projection = "orthographic", fov_y_deg = 30.0, fill = 0.9, ambient = None, lights = None, background = (0.0, 0.0, 0.0), supersample = 1, shadows = false, cull = true, camera = None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn render<'py>(
    py: Python<'py>,
    vertices: &Bound<'py, PyAny>,
    triangles: &Bound<'py, PyAny>,
    colors: Option<&Bound<'py, PyAny>>,
    width: usize,
    height: usize,
    yaw: f64,
    pitch: f64,
    roll: f64,
    projection: &str,
    fov_y_deg: f64,
    fill: f64,
    ambient: Option<[f32; 3]>,
    lights: Option<Vec<([f64; 3], [f32; 3])>>,
    background: (f32, f32, f32),
    supersample: usize,
    shadows: bool,
    cull: bool,
    camera: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    use morphkit::render::{
        render as draw, Background, Camera, Culling, DirectedLight, Illumination, MeshData, Pose,
        Projection, RenderOptions,
    };
    let pos = rows::<3>(vertices, "vertices")?;
    let fitted = camera.map(fit_camera).transpose()?;
    let tris = self::triangles(triangles, "triangles")?;
    let cols = colors.map(|c| colors_in(c, "colors")).transpose()?;
    let proj = match projection {
        "orthographic" => Projection::Orthographic {
            pixels_per_unit: 1.0,
        },
        "perspective" => Projection::PerspectiveFov { fov_y_deg },
        other => {
            return Err(input(format!(
                "projection '{other}': expected orthographic or perspective"
            )))
        }
    };
    let mut illumination = Illumination::default();
    if let Some(a) = ambient {
        illumination.ambient = a;
    }
    if let Some(l) = lights {
        illumination.lights = l
            .into_iter()
            .map(|(direction, intensity)| DirectedLight {
                direction,
                intensity,
            })
            .collect();
    }
    let options = RenderOptions {
        width,
        height,
        supersample,
        background: Background::Color([background.0, background.1, background.2]),
        culling: if cull {
            Culling::BackFaces
        } else {
            Culling::None
        },
        shadows,
        ..RenderOptions::default()
    };
    let out = py.allow_threads(|| {
        let camera = match &fitted {
            Some(c) => c.render_camera(width, height, extent(&pos)),
            None => Camera::framing(
                &pos,
                Pose::from_euler_deg(yaw, pitch, roll),
                proj,
                width,
                height,
                fill,
            ),
        };
        let mut mesh = MeshData::new(&pos, &tris);
        if let Some(c) = &cols {
            mesh = mesh.with_colors(c);
        }
        draw(&mesh, &camera, &illumination, &options)
    });
    let r = out.map_err(input)?;
    let (w, h) = (r.buffers.width, r.buffers.height);
    let d = PyDict::new(py);
    d.set_item("image", image_out_t(py, r.image, false)?)?;
    d.set_item(
        "color",
        array_out(py, r.color.into_iter().flatten().collect(), &[h, w, 4])?,
    )?;
    d.set_item("depth", array_out(py, r.buffers.depth, &[h, w])?)?;
    d.set_item("triangle", array_out(py, r.buffers.triangle, &[h, w])?)?;
    d.set_item(
        "barycentric",
        array_out(
            py,
            r.buffers.bary.into_iter().flatten().collect(),
            &[h, w, 3],
        )?,
    )?;
    Ok(d)
}

/// The diagonal of the points' bounding box (1 without points): the depth scale of a fitted
/// orthographic camera.
fn extent(points: &[[f64; 3]]) -> f64 {
    let Some(&first) = points.first() else {
        return 1.0;
    };
    let (lo, hi) = points.iter().fold((first, first), |(lo, hi), p| {
        (
            std::array::from_fn(|k| lo[k].min(p[k])),
            std::array::from_fn(|k| hi[k].max(p[k])),
        )
    });
    (0..3)
        .map(|k| (hi[k] - lo[k]).powi(2))
        .sum::<f64>()
        .sqrt()
        .max(1e-9)
}

/// A fitted camera from the "camera" dict of `fit` (the inverse of `camera_out`).
fn fit_camera(obj: &Bound<'_, PyAny>) -> PyResult<morphkit::face::fit::FitCamera> {
    use morphkit::face::fit::{CameraModel, FitCamera};
    let d = obj.downcast::<PyDict>().map_err(|_| {
        input("camera: expected the \"camera\" dict of fit (rotation, translation, model, …)")
    })?;
    let item = |key: &str| -> PyResult<Bound<'_, PyAny>> {
        d.get_item(key)?
            .ok_or_else(|| input(format!("camera: no \"{key}\"")))
    };
    let positive = |key: &str| -> PyResult<f64> {
        match item(key)?.extract::<f64>() {
            Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
            _ => Err(input(format!("camera: \"{key}\" must be a number > 0"))),
        }
    };
    let rotation = rows::<3>(&item("rotation")?, "camera rotation")?;
    let rotation: [[f64; 3]; 3] = rotation.try_into().map_err(|r: Vec<[f64; 3]>| {
        input(format!("camera rotation: {} rows; expected 3", r.len()))
    })?;
    let translation: [f64; 3] = item("translation")?
        .extract()
        .map_err(|_| input("camera: \"translation\" must be 3 numbers"))?;
    let model = match item("model")?.extract::<String>()?.as_str() {
        "orthographic" => CameraModel::Orthographic {
            scale: positive("scale")?,
        },
        "perspective" => CameraModel::Perspective {
            focal_px: positive("focal_px")?,
            principal: item("principal")?
                .extract()
                .map_err(|_| input("camera: \"principal\" must be 2 numbers"))?,
        },
        other => {
            return Err(input(format!(
                "camera model '{other}': expected orthographic or perspective"
            )))
        }
    };
    let finite = rotation
        .iter()
        .flatten()
        .chain(&translation)
        .all(|v| v.is_finite());
    if !finite {
        return Err(input("camera: rotation and translation must be finite"));
    }
    Ok(FitCamera {
        rotation,
        translation,
        model,
    })
}

/// `photo` (uint8, [h, w] grey, [h, w, 3] or [h, w, 4]) with the RGBA `layer` ([h, w, 4]
/// uint8, the "image" of `render`) drawn over it, the layer's edge feathered over
/// `feather_px` pixels (default: 1.5 % of the shorter side, as `morphkit face render
/// --composite`). Returns [h, w, 3] uint8.
#[pyfunction]
#[pyo3(signature = (photo, layer, feather_px = None))]
pub(crate) fn composite<'py>(
    py: Python<'py>,
    photo: &Bound<'py, PyAny>,
    layer: &Bound<'py, PyAny>,
    feather_px: Option<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    let u8_image = |obj: &Bound<'py, PyAny>, name: &str| match image_in(obj, name)?.image {
        AnyImg::U8(i) => Ok(i),
        _ => Err(input(format!("{name}: expected uint8"))),
    };
    let (photo, layer) = (u8_image(photo, "photo")?, u8_image(layer, "layer")?);
    if photo.channels == 2 {
        return Err(input("photo: grey with alpha; expected grey, RGB or RGBA"));
    }
    if layer.channels != 4 {
        return Err(input(format!(
            "layer: {} channels; expected RGBA (the \"image\" of render)",
            layer.channels
        )));
    }
    if let Some(f) = feather_px {
        if !(f.is_finite() && f >= 0.0) {
            return Err(input(format!("feather_px {f}: expected pixels ≥ 0")));
        }
    }
    let feather = feather_px.unwrap_or(0.015 * layer.width.min(layer.height) as f64);
    let out = py
        .allow_threads(|| morphkit::face::fit::rerender::composite(&photo, &layer, feather))
        .map_err(input)?;
    image_out_t(py, out, false)
}
