//! The camera, lights and image options of `morphkit render` and `morphkit face render`
//! (`View`), checked and turned into the renderer's options (`Prepared`), and the render of a
//! mesh to an image file.

use crate::failure::bad_input;
use crate::output::write_atomic;
use anyhow::{Context, Result};
use morphkit::mesh::Mesh;
use morphkit::raster::io::encode_image;
use morphkit::raster::AnyImage;
use morphkit::render::{
    render_scene, Background, Camera, Culling, DirectedLight, Illumination, Pose, Projection,
    RenderOptions, Scene,
};
use std::path::Path;
use std::time::Instant;

/// The camera, lights and image options shared by `morphkit render` and `morphkit face
/// render`.
#[derive(clap::Args)]
pub struct View {
    /// Image size in pixels [default: 512x512; `face render --fit`: the photo's size].
    #[arg(long, value_name = "WxH")]
    size: Option<String>,
    /// Turn about the vertical axis, degrees (positive turns the front to the right).
    #[arg(
        long,
        default_value_t = 0.0,
        allow_hyphen_values = true,
        value_name = "DEG"
    )]
    yaw: f64,
    /// Nod about the horizontal axis, degrees (positive turns the front up).
    #[arg(
        long,
        default_value_t = 0.0,
        allow_hyphen_values = true,
        value_name = "DEG"
    )]
    pitch: f64,
    /// Turn about the viewing axis, degrees (positive is counter-clockwise).
    #[arg(
        long,
        default_value_t = 0.0,
        allow_hyphen_values = true,
        value_name = "DEG"
    )]
    roll: f64,
    /// Perspective camera with this vertical field of view, degrees.
    #[arg(
        long,
        default_value_t = 30.0,
        value_name = "DEG",
        conflicts_with = "ortho"
    )]
    fov: f64,
    /// Scaled orthographic camera instead of perspective.
    #[arg(long)]
    ortho: bool,
    /// A directed light: the direction towards the light in camera coordinates (any length),
    /// optionally its linear RGB intensity (0 to 1 each; default 0.7,0.7,0.7). Repeat for more
    /// lights. Default: one light 0.7 from the camera.
    #[arg(
        long = "light",
        value_name = "DX,DY,DZ[:R,G,B]",
        allow_hyphen_values = true
    )]
    lights: Vec<String>,
    /// Ambient linear RGB intensity, 0 to 1 each [default: 0.3,0.3,0.3; `face render --fit`:
    /// the fitted one].
    #[arg(long, value_name = "R,G,B", allow_hyphen_values = true)]
    ambient: Option<String>,
    /// Phong specular strength k_s (≥ 0, a factor: 0 is matte, 1 adds the light's full
    /// intensity at the highlight).
    #[arg(
        long,
        default_value_t = 0.0,
        value_name = "K",
        allow_hyphen_values = true
    )]
    specular: f32,
    /// Phong shininess ν (≥ 0, the exponent of the cosine: larger is a smaller, sharper
    /// highlight).
    #[arg(
        long,
        default_value_t = 20.0,
        value_name = "NU",
        allow_hyphen_values = true
    )]
    shininess: f32,
    /// Cast shadows (a shadow map per light).
    #[arg(long)]
    shadows: bool,
    /// Anti-aliasing: N × N samples per pixel (1 to 16).
    #[arg(long, default_value_t = 1, value_name = "N")]
    supersample: usize,
    /// Background: an RGB colour (0 to 1 each) or `transparent`.
    #[arg(
        long,
        default_value = "0,0,0",
        value_name = "R,G,B|transparent",
        allow_hyphen_values = true
    )]
    background: String,
    /// Draw back faces too (two-sided lighting), e.g. for open or inconsistently oriented
    /// meshes.
    #[arg(long)]
    no_cull: bool,
}

/// Three comma-separated finite numbers, named `flag` in errors; each within `range` if given.
fn parse_triple(text: &str, flag: &str, range: Option<(f64, f64)>) -> Result<[f64; 3]> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(bad_input(format!(
            "{flag} {text}: expected 3 comma-separated numbers"
        )));
    }
    let mut out = [0.0; 3];
    for (o, p) in out.iter_mut().zip(&parts) {
        let v = p
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| bad_input(format!("{flag} {text}: '{p}' is not a finite number")))?;
        if let Some((lo, hi)) = range {
            if !(lo..=hi).contains(&v) {
                return Err(bad_input(format!(
                    "{flag} {text}: {p} is outside {lo} to {hi}"
                )));
            }
        }
        *o = v;
    }
    Ok(out)
}

fn parse_size(text: &str) -> Result<(usize, usize)> {
    let bad = || {
        bad_input(format!(
            "--size {text}: expected WxH with whole numbers ≥ 1, e.g. 512x512"
        ))
    };
    let (w, h) = text.split_once(['x', 'X']).ok_or_else(bad)?;
    let parse = |s: &str| s.trim().parse::<usize>().ok().filter(|&v| v >= 1);
    Ok((parse(w).ok_or_else(bad)?, parse(h).ok_or_else(bad)?))
}

fn parse_light(text: &str) -> Result<DirectedLight> {
    let (dir, intensity) = match text.split_once(':') {
        Some((d, i)) => (d, Some(i)),
        None => (text, None),
    };
    let direction = parse_triple(dir, "--light", None)?;
    if direction.iter().all(|&c| c == 0.0) {
        return Err(bad_input(format!(
            "--light {text}: the direction must not be zero"
        )));
    }
    let intensity = match intensity {
        Some(i) => parse_triple(i, "--light", Some((0.0, f64::MAX)))?.map(|c| c as f32),
        None => [0.7; 3],
    };
    Ok(DirectedLight {
        direction,
        intensity,
    })
}

impl View {
    /// (yaw, pitch, roll) in degrees.
    pub fn turn_deg(&self) -> [f64; 3] {
        [self.yaw, self.pitch, self.roll]
    }

    /// The size, if `--size` was given.
    pub fn size_given(&self) -> Result<Option<(usize, usize)>> {
        self.size.as_deref().map(parse_size).transpose()
    }

    /// Whether `--light` or `--ambient` was given (they replace a fitted light).
    pub fn light_given(&self) -> bool {
        !self.lights.is_empty() || self.ambient.is_some()
    }

    /// N of `--supersample`.
    pub fn supersample(&self) -> usize {
        self.supersample
    }
}

/// The checked options of a [`View`].
pub struct Prepared {
    pub illumination: Illumination,
    pub(super) options: RenderOptions,
    pub(super) framing: morphkit::render::View,
}

impl View {
    /// Checks every option and turns them into the renderer's.
    pub fn prepare(&self) -> Result<Prepared> {
        let a = self;
        let (width, height) = parse_size(a.size.as_deref().unwrap_or("512x512"))?;
        if !(a.fov > 0.0 && a.fov < 180.0) {
            return Err(bad_input(format!(
                "--fov {}: expected degrees between 0 and 180",
                morphkit::number_text::shown_number(a.fov)
            )));
        }
        for (flag, v) in [("--yaw", a.yaw), ("--pitch", a.pitch), ("--roll", a.roll)] {
            if !v.is_finite() {
                return Err(bad_input(format!("{flag} {v}: not a finite angle")));
            }
        }
        for (flag, v) in [("--specular", a.specular), ("--shininess", a.shininess)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(bad_input(format!("{flag} {v}: expected a number ≥ 0")));
            }
        }
        if !(1..=morphkit::render::MAX_SUPERSAMPLE).contains(&a.supersample) {
            return Err(bad_input(format!(
                "--supersample {}: expected 1 to {}",
                a.supersample,
                morphkit::render::MAX_SUPERSAMPLE
            )));
        }
        let background = if a.background.trim().eq_ignore_ascii_case("transparent") {
            Background::Transparent
        } else {
            Background::Color(
                parse_triple(&a.background, "--background", Some((0.0, 1.0)))?.map(|c| c as f32),
            )
        };
        let ambient = parse_triple(
            a.ambient.as_deref().unwrap_or("0.3,0.3,0.3"),
            "--ambient",
            Some((0.0, f64::MAX)),
        )?
        .map(|c| c as f32);
        let lights = if a.lights.is_empty() {
            Illumination::default().lights
        } else {
            a.lights
                .iter()
                .map(|l| parse_light(l))
                .collect::<Result<_>>()?
        };
        let illumination = Illumination {
            ambient,
            lights,
            specular: a.specular,
            shininess: a.shininess,
            ..Illumination::default()
        };
        let options = RenderOptions {
            width,
            height,
            supersample: a.supersample,
            background,
            culling: if a.no_cull {
                Culling::None
            } else {
                Culling::BackFaces
            },
            shadows: a.shadows,
            ..RenderOptions::default()
        };
        options.validate()?;
        let projection = if a.ortho {
            Projection::Orthographic {
                pixels_per_unit: 1.0,
            }
        } else {
            Projection::PerspectiveFov { fov_y_deg: a.fov }
        };
        let framing = morphkit::render::View {
            rotation: Pose::from_euler_deg(a.yaw, a.pitch, a.roll),
            projection,
            ..morphkit::render::View::default()
        };
        Ok(Prepared {
            illumination,
            options,
            framing,
        })
    }
}

/// Renders `mesh` (named `name` in messages) as `view` says and writes the image to `output`.
pub fn render_to_file(
    mesh: &Mesh,
    name: &str,
    view: &View,
    prepared: &Prepared,
    output: &Path,
) -> Result<()> {
    render_scene_to_file(mesh, &Scene::default(), name, view, prepared, output).map(|_| ())
}

/// Renders `mesh` (named `name` in messages) with `scene` as `view` says, writes the image
/// to `output` and returns the camera used.
pub(super) fn render_scene_to_file(
    mesh: &Mesh,
    scene: &Scene,
    name: &str,
    view: &View,
    prepared: &Prepared,
    output: &Path,
) -> Result<Camera> {
    let Prepared {
        illumination,
        options,
        framing,
    } = prepared;
    let start = Instant::now();
    let out = render_scene(mesh, scene, framing, illumination, options)
        .with_context(|| name.to_string())?;
    let elapsed = start.elapsed();
    write_atomic(output, &encode_image(&AnyImage::U8(out.image), output)?)?;
    say!(
        "rendered {} triangles at {}×{} ({} sample{} per pixel{}) in {:.1} ms: {} pixels covered → {}",
        out.triangles,
        options.width,
        options.height,
        view.supersample * view.supersample,
        if view.supersample == 1 { "" } else { "s" },
        if view.shadows { ", shadows" } else { "" },
        elapsed.as_secs_f64() * 1e3,
        out.covered,
        output.display()
    );
    Ok(out.camera)
}
