//! The software renderer and its buffers.

use super::*;

/// Renders a triangle mesh with per-vertex colours [n, 3] in [0, 1] (albedo 0.8 without)
/// and returns a dict: "image" [h, w, 4] uint8 (RGBA), "color" [h, w, 4] float32 (linear),
/// "depth" [h, w] float32 (view depth, inf where empty), "triangle" [h, w] uint32 (the
/// visible triangle, 4294967295 where empty), "barycentric" [h, w, 3] float32.
///
/// The camera frames the mesh (its bounding box fills `fill` of the image) after rotating
/// it by yaw, pitch, roll (degrees); projection "orthographic" or "perspective" (vertical
/// field of view fov_y_deg). ambient: RGB; lights: a list of (direction, intensity RGB)
/// pairs, direction towards the light in camera coordinates (x right, y up, z towards the
/// viewer). Default illumination: the library's (one light from the camera).
#[pyfunction]
#[pyo3(signature = (vertices, triangles, colors = None, width = 512, height = 512, yaw = 0.0, pitch = 0.0, roll = 0.0, projection = "orthographic", fov_y_deg = 30.0, fill = 0.9, ambient = None, lights = None, background = (0.0, 0.0, 0.0), supersample = 1, shadows = false, cull = true))]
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
) -> PyResult<Bound<'py, PyDict>> {
    use morphkit::render::{
        render as draw, Background, Camera, Culling, DirectedLight, Illumination, MeshData, Pose,
        Projection, RenderOptions,
    };
    let pos = rows::<3>(vertices, "vertices")?;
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
        let camera = Camera::framing(
            &pos,
            Pose::from_euler_deg(yaw, pitch, roll),
            proj,
            width,
            height,
            fill,
        );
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
