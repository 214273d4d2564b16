//! `morphkit render`: a mesh file to an image, through the library's software renderer.

use crate::failure::bad_input;
use crate::output::{check_output, write_atomic};
use anyhow::Result;
use morphkit::ffd::lattice_file::read_lattice;
use morphkit::mesh::read_mesh;
use morphkit::raster::io::output_format;
use morphkit::render::camera_file::{camera_to_json, read_camera};
use morphkit::render::overlay::{CAGE_COLOR, LATTICE_COLOR, WIREFRAME_COLOR};
use morphkit::render::{Overlay, Scene, Up};
use std::path::{Path, PathBuf};

mod view;
use view::render_scene_to_file;
pub use view::{render_to_file, View};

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
