//! A mesh rendered with what helps to see an edit: a ground plane under it, line drawings
//! over it (a lattice's control net, a cage, the mesh's own edges), and a camera framed on
//! something else (another mesh, so that renders before and after an edit share one
//! framing) or given outright (a saved camera). The job of `morphkit render`, as one call.
//!
//! The mesh is fan-triangulated and drawn with its per-vertex colours and normals when it
//! has them (else [`RenderOptions::albedo`] and smooth normals); the ground
//! ([`ground`](super::ground)) is a grid of more triangles, under the framed points, that
//! takes part in shadows; the overlays are drawn last ([`overlay`](super::overlay)). An opaque
//! image drops its alpha channel.
//!
//! Costs one [`render`] plus O(vertices) for the framing, O(pixels) for the coverage count
//! and O(pixels along the segments) for the overlays.
//!
//! ```
//! use morphkit::mesh::primitives::torus;
//! use morphkit::render::{render_scene, Illumination, Overlay, RenderOptions, Scene, Up, View};
//! let t = torus(1.0, 0.3, 32, 12).unwrap();
//! let scene = Scene {
//!     ground: true,
//!     overlays: vec![Overlay::segments(vec![[[-1.5, 0.0, 0.0], [1.5, 0.0, 0.0]]], [255, 0, 0])],
//!     ..Scene::default()
//! };
//! let view = View { up: Up::Z, ..View::default() };
//! let options = RenderOptions { width: 64, height: 48, ..RenderOptions::default() };
//! let out = render_scene(&t, &scene, &view, &Illumination::default(), &options).unwrap();
//! assert_eq!(out.triangles, t.triangles().count()); // the ground's are not counted
//! ```

use super::camera::Camera;
use super::ground::{ground_under, GROUND_COLOR};
use super::lights::Illumination;
use super::overlay::{draw_overlay, Overlay};
use super::pipeline::{render, Background, MeshData, RenderOptions};
use super::render_mesh::{MeshRender, Up, View};
use super::zbuffer::NO_TRIANGLE;
use super::RenderError;
use crate::mesh::Mesh;
use crate::raster::Image;

/// What is rendered besides the mesh, and how the camera is chosen.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Scene {
    /// Frame the camera on these points instead of the mesh's vertices (e.g. the mesh
    /// before an edit). Default value: `None` (the mesh's vertices). Ignored with
    /// [`camera`](Self::camera).
    pub frame_on: Option<Vec<[f64; 3]>>,
    /// This camera instead of a framing (a saved one; the view's rotation and projection
    /// are then not used). Default value: `None`.
    pub camera: Option<Camera>,
    /// A ground plane under the framed points, perpendicular to the view's up axis. Default
    /// value: false.
    pub ground: bool,
    /// Drawn over the image in order. Default value: none.
    pub overlays: Vec<Overlay>,
}

/// Renders `mesh` with `scene` as `view` says (see the module docs). A mesh without faces
/// is [`RenderError::NoFaces`].
pub fn render_scene(
    mesh: &Mesh,
    scene: &Scene,
    view: &View,
    illumination: &Illumination,
    options: &RenderOptions,
) -> Result<MeshRender, RenderError> {
    let mut triangles: Vec<[u32; 3]> = mesh.triangles().collect();
    if triangles.is_empty() {
        return Err(RenderError::NoFaces);
    }
    let mesh_triangles = triangles.len();
    let framed: &[[f64; 3]] = scene.frame_on.as_deref().unwrap_or(&mesh.positions);
    let camera = match scene.camera {
        Some(c) => c,
        None => view.camera_framing(framed, options.width, options.height),
    };
    let has_colors = mesh.colors.len() == mesh.positions.len();
    let has_normals = mesh.has_per_vertex_normals();
    if scene.ground {
        let [lo, hi] = bounding_box(framed)
            .or_else(|| bounding_box(&mesh.positions))
            .unwrap_or([[-1.0; 3], [1.0; 3]]);
        let n = u32::try_from(mesh.positions.len())
            .ok()
            .filter(|&n| n <= u32::MAX - 1024)
            .ok_or(RenderError::TooManyTriangles(mesh_triangles))?;
        let (ground, ground_triangles) = ground_under(lo, hi, view.up, n);
        triangles.extend(ground_triangles);
        let g = ground.len();
        let positions: Vec<[f64; 3]> = mesh.positions.iter().chain(&ground).copied().collect();
        let mesh_colors = if has_colors {
            mesh.colors.clone()
        } else {
            vec![options.albedo; mesh.positions.len()]
        };
        let colors: Vec<[f32; 3]> = mesh_colors
            .into_iter()
            .chain(vec![GROUND_COLOR; g])
            .collect();
        let normals: Option<Vec<[f64; 3]>> = has_normals.then(|| {
            let mut up = [0.0; 3];
            up[match view.up {
                Up::Y => 1,
                Up::Z => 2,
            }] = 1.0;
            mesh.normals.iter().copied().chain(vec![up; g]).collect()
        });
        let mut d = MeshData::new(&positions, &triangles).with_colors(&colors);
        if let Some(n) = &normals {
            d = d.with_normals(n);
        }
        return finish(d, mesh_triangles, scene, &camera, illumination, options);
    }
    let mut d = MeshData::new(&mesh.positions, &triangles);
    if has_colors {
        d = d.with_colors(&mesh.colors);
    }
    if has_normals {
        d = d.with_normals(&mesh.normals);
    }
    finish(d, mesh_triangles, scene, &camera, illumination, options)
}

/// Renders `data`, counts the pixels of its first `mesh_triangles` triangles, draws the
/// overlays and drops an opaque image's alpha.
fn finish(
    data: MeshData,
    mesh_triangles: usize,
    scene: &Scene,
    camera: &Camera,
    illumination: &Illumination,
    options: &RenderOptions,
) -> Result<MeshRender, RenderError> {
    let rendered = render(&data, camera, illumination, options)?;
    let mut image = if options.background == Background::Transparent {
        rendered.image.clone()
    } else {
        Image {
            width: options.width,
            height: options.height,
            channels: 3,
            data: rendered
                .image
                .data
                .chunks_exact(4)
                .flat_map(|p| [p[0], p[1], p[2]])
                .collect(),
        }
    };
    for overlay in &scene.overlays {
        draw_overlay(&mut image, camera, overlay, Some(&rendered.buffers));
    }
    let covered = rendered
        .buffers
        .triangle
        .iter()
        .filter(|&&t| t != NO_TRIANGLE && (t as usize) < mesh_triangles)
        .count();
    Ok(MeshRender {
        image,
        rendered,
        camera: *camera,
        triangles: mesh_triangles,
        covered,
    })
}

/// The bounding box of the finite points, if any.
fn bounding_box(points: &[[f64; 3]]) -> Option<[[f64; 3]; 2]> {
    let mut b: Option<[[f64; 3]; 2]> = None;
    for p in points.iter().filter(|p| p.iter().all(|c| c.is_finite())) {
        let [lo, hi] = b.get_or_insert([*p, *p]);
        for c in 0..3 {
            lo[c] = lo[c].min(p[c]);
            hi[c] = hi[c].max(p[c]);
        }
    }
    b
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::primitives::icosphere;
    use crate::render::Pose;

    fn options() -> RenderOptions {
        RenderOptions {
            width: 80,
            height: 60,
            background: Background::Color([0.0; 3]),
            ..RenderOptions::default()
        }
    }

    #[test]
    fn framing_on_other_points_and_a_given_camera() {
        let small = icosphere(2, 1.0).unwrap();
        let mut big = small.clone();
        for p in &mut big.positions {
            *p = p.map(|c| 2.0 * c);
        }
        let view = View::default();
        let il = Illumination::default();
        let own = render_scene(&small, &Scene::default(), &view, &il, &options()).unwrap();
        let framed = Scene {
            frame_on: Some(big.positions.clone()),
            ..Scene::default()
        };
        let on_big = render_scene(&small, &framed, &view, &il, &options()).unwrap();
        // Framed on a sphere twice as large, the small one covers about a quarter as much.
        let ratio = on_big.covered as f64 / own.covered as f64;
        assert!((0.2..0.3).contains(&ratio), "{ratio}");
        // The big sphere framed on itself has the same camera as the small one framed on it.
        let big_own = render_scene(&big, &Scene::default(), &view, &il, &options()).unwrap();
        assert_eq!(big_own.camera, on_big.camera);
        let given = Scene {
            camera: Some(on_big.camera),
            ..Scene::default()
        };
        let again = render_scene(&small, &given, &view, &il, &options()).unwrap();
        assert_eq!(again.image, on_big.image);
    }

    #[test]
    fn the_ground_shows_below_the_model_and_is_not_counted() {
        let sphere = icosphere(2, 1.0).unwrap();
        for up in [Up::Y, Up::Z] {
            // Seen from 30° above the horizon (the front turned down, towards the floor).
            let view = View {
                up,
                rotation: Pose::from_euler_deg(0.0, -30.0, 0.0),
                ..View::default()
            };
            let il = Illumination::default();
            let plain = render_scene(&sphere, &Scene::default(), &view, &il, &options()).unwrap();
            let scene = Scene {
                ground: true,
                ..Scene::default()
            };
            let out = render_scene(&sphere, &scene, &view, &il, &options()).unwrap();
            assert_eq!(out.covered, plain.covered, "{up:?}");
            // The bottom row is ground (lit off-white), not the black background.
            let bottom = out.image.pixel(40, 59);
            assert!(bottom.iter().all(|&v| v > 100), "{up:?}: {bottom:?}");
            assert_eq!(plain.image.pixel(40, 59), &[0, 0, 0]);
        }
    }
}
