//! `morphkit render`: a mesh file to an image, through the library's software renderer.

use crate::failure::bad_input;
use crate::output::{check_output, write_atomic};
use anyhow::{Context, Result};
use morphkit::ffd::lattice_file::read_lattice;
use morphkit::mesh::{read_mesh, Mesh};
use morphkit::raster::io::{encode_image, output_format};
use morphkit::raster::AnyImage;
use morphkit::render::camera_file::{camera_to_json, read_camera};
use morphkit::render::overlay::{CAGE_COLOR, LATTICE_COLOR, WIREFRAME_COLOR};
use morphkit::render::{
    render_scene, Background, Camera, Culling, DirectedLight, Illumination, Overlay, Pose,
    Projection, RenderOptions, Scene, Up,
};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Render a mesh (.obj, .ply, .stl, .off, .gltf, .glb) to an image, with per-vertex colours,
/// Phong lighting and optional cast shadows, a ground plane, and a lattice, cage or wireframe
/// drawn over it.
#[derive(clap::Args)]
#[command(after_help = "Examples:
  morphkit render examples/data/face.ply -o face.png
  morphkit render examples/data/face.ply --size 800x600 --yaw 30 --pitch -10 --light 1,1,1 --shadows -o face_turned.png
  morphkit render examples/data/peanut.obj --ortho --light -1,0,1:1,0.8,0.6 --light 1,0,1:0.3,0.3,0.5 \\
      --ambient 0.1,0.1,0.1 --specular 0.4 --shininess 30 --supersample 3 --background transparent -o peanut.png
  morphkit ffd init examples/data/peanut.obj --degree 2,1,1 -o lattice.json
  morphkit ffd move lattice.json --point '2,*,*' --by 0,0,1 -o lifted.json
  morphkit ffd apply examples/data/peanut.obj --lattice lifted.json -o lifted.ply
  morphkit render examples/data/peanut.obj --up z --pitch -30 --yaw 30 --ground --light -1,1,1 --shadows \\
      --lattice lattice.json --save-camera cam.json -o before.png
  morphkit render lifted.ply --up z --ground --light -1,1,1 --shadows --lattice lifted.json --camera-from cam.json -o after.png
  morphkit render examples/data/peanut.obj --cage examples/data/peanut_cage.obj --wireframe --camera-from lifted.ply -o cage.png

The mesh is turned so that its --up axis points up on screen, then by yaw (about that axis),
pitch, then roll, and framed to fill 90% of the smaller image side with everything drawn
(or with the mesh of --camera-from, or seen by its saved camera: --save-camera, then
--camera-from CAM.json, gives before and after pictures one camera exactly). Light directions point from the model towards
the light in camera coordinates: x right, y up, z towards the viewer (0,0,1 lights from the
camera). Colours and intensities are linear, 0 to 1. Without colours in the file the model is
grey (0.8). --lattice (magenta) and --cage (blue) are drawn on top of the model, --wireframe
(dark) only where the surface is visible.")]
pub struct Args {
    /// Mesh file (.obj, .ply, .stl, .off, .gltf or .glb); polygons are fan-triangulated.
    mesh: PathBuf,
    /// Output image; its extension chooses the format (.png keeps transparency).
    #[arg(short, long = "output", value_name = "OUT")]
    output: PathBuf,
    #[command(flatten)]
    view: View,
    #[command(flatten)]
    scene: SceneArgs,
}

/// What `morphkit render` draws besides the mesh, and where its camera comes from.
#[derive(clap::Args)]
struct SceneArgs {
    /// The model's up axis: y (OBJ/glTF convention, seen from +z) or z (Blender/CAD, seen
    /// from −y); yaw turns about it and --ground lies across it.
    #[arg(long, value_enum, default_value_t = UpArg::Y)]
    up: UpArg,
    /// Draw an FFD lattice's control net (a 3D lattice file from `morphkit ffd`, in the
    /// mesh's units) over the model: its control points and the segments between
    /// neighbours, in magenta.
    #[arg(long, value_name = "L.json")]
    lattice: Option<PathBuf>,
    /// Draw a cage's edges (a mesh file, e.g. from `morphkit cage make`, in the mesh's units)
    /// over the model, in blue.
    #[arg(long, value_name = "C.obj")]
    cage: Option<PathBuf>,
    /// Draw the mesh's polygon edges where they are visible, in dark grey.
    #[arg(long)]
    wireframe: bool,
    /// A ground plane under the model, across the --up axis (4 bounding radii to each side),
    /// to catch its shadow (with --shadows and a light from above).
    #[arg(long)]
    ground: bool,
    /// Frame the camera on another mesh's vertices alone (e.g. the mesh before an edit, so
    /// before and after renders of the bare meshes share one framing), or use the camera
    /// of a camera file (.json) written by --save-camera, exactly (then --yaw, --pitch,
    /// --roll, --fov and --ortho are not used). Without it the framing takes in the mesh,
    /// the --lattice and the --cage.
    #[arg(long, value_name = "OTHER")]
    camera_from: Option<PathBuf>,
    /// Also write the camera used to a camera file (.json) for --camera-from.
    #[arg(long, value_name = "CAM.json")]
    save_camera: Option<PathBuf>,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum UpArg {
    /// +y is up.
    Y,
    /// +z is up.
    Z,
}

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

pub fn run(a: Args) -> Result<()> {
    // Everything about the arguments is checked before the mesh is read.
    let mut prepared = a.view.prepare()?;
    prepared.framing.up = match a.scene.up {
        UpArg::Y => Up::Y,
        UpArg::Z => Up::Z,
    };
    output_format(&a.output)?;
    let s = &a.scene;
    let mut inputs: Vec<&Path> = vec![&a.mesh];
    inputs.extend(s.lattice.as_deref());
    inputs.extend(s.cage.as_deref());
    inputs.extend(s.camera_from.as_deref());
    check_output(&a.output, &inputs)?;
    if let Some(cam) = &s.save_camera {
        if !has_extension(cam, "json") {
            return Err(bad_input(format!(
                "--save-camera '{}': a camera file is .json",
                cam.display()
            )));
        }
        check_output(cam, &inputs)?;
        if cam == &a.output {
            return Err(bad_input("--save-camera and -o name the same file"));
        }
    }
    let (width, height) = (prepared.options.width, prepared.options.height);
    let mut scene = Scene {
        ground: s.ground,
        ..Scene::default()
    };
    let mut other_mesh = None;
    match &s.camera_from {
        Some(p) if has_extension(p, "json") => {
            let (camera, w, h) = read_camera(p)?;
            if (w, h) != (width, height) {
                return Err(bad_input(format!(
                    "--camera-from {}: the camera was saved for {w}×{h} images, this render is {width}×{height}; give --size {w}x{h}",
                    p.display()
                )));
            }
            scene.camera = Some(camera);
        }
        Some(p) => other_mesh = Some(read_mesh(p)?.positions),
        None => {}
    }
    // Without another mesh to frame on, the framing (and the ground) take in everything
    // drawn: the mesh, the lattice's control points and the cage's vertices.
    let mut drawn_points: Vec<[f64; 3]> = Vec::new();
    if let Some(p) = &s.lattice {
        let lattice = read_lattice(p)?;
        if lattice.dim != 3 {
            return Err(bad_input(format!(
                "--lattice {}: a 2D lattice (for images and point files); a mesh needs a 3D lattice (`morphkit ffd init MESH`)",
                p.display()
            )));
        }
        drawn_points.extend(&lattice.control_points);
        scene.overlays.push(Overlay {
            points: lattice.control_points.clone(),
            ..Overlay::segments(lattice.net_segments(), LATTICE_COLOR)
        });
    }
    if let Some(p) = &s.cage {
        let cage = read_mesh(p)?;
        if cage.num_faces() == 0 {
            return Err(bad_input(format!(
                "--cage {}: the cage has no faces (no edges to draw)",
                p.display()
            )));
        }
        drawn_points.extend(&cage.positions);
        scene
            .overlays
            .push(Overlay::segments(cage.edge_segments(), CAGE_COLOR));
    }
    let mesh = read_mesh(&a.mesh)?;
    scene.frame_on = Some(match other_mesh {
        Some(points) => points,
        None if drawn_points.is_empty() => mesh.positions.clone(),
        None => mesh
            .positions
            .iter()
            .chain(&drawn_points)
            .copied()
            .collect(),
    });
    if s.wireframe {
        scene.overlays.insert(
            0,
            Overlay {
                depth_test: true,
                ..Overlay::segments(mesh.edge_segments(), WIREFRAME_COLOR)
            },
        );
    }
    let camera = render_scene_to_file(
        &mesh,
        &scene,
        &a.mesh.display().to_string(),
        &a.view,
        &prepared,
        &a.output,
    )?;
    if let Some(p) = &s.save_camera {
        write_atomic(p, camera_to_json(&camera, width, height).as_bytes())?;
    }
    Ok(())
}

/// Whether `path` ends in `.ext` (any case).
fn has_extension(path: &Path, ext: &str) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case(ext))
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
    options: RenderOptions,
    framing: morphkit::render::View,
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
fn render_scene_to_file(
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
