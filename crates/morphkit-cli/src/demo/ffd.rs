//! The free-form deformation pictures of the demo.

use super::wireframe::{panels_svg, Panel, View};
use anyhow::{Context, Result};
use morphkit::ffd::image_warp::warp_image;
use morphkit::ffd::jacobian::det_colour;
use morphkit::ffd::{Basis, Ffd, JacobianStats, Lattice, Sequence};
use morphkit::geom::Point2;
use morphkit::mesh::primitives::torus;
use morphkit::raster::draw::draw_line;
use morphkit::raster::{Image, Interpolation};

/// The grid image bent by a 2D Bernstein lattice: the input with the lattice at rest, and
/// the output with the moved lattice. Returns the two pictures and a caption.
pub fn image_ffd(img: &Image<u8>) -> Result<(Vec<Image<u8>>, String)> {
    let (w, h) = (img.width as f64, img.height as f64);
    let rest = Lattice::around_box(
        Basis::Bernstein,
        2,
        [-0.5, -0.5, 0.0],
        [w - 0.5, h - 0.5, 0.0],
        [3, 3, 0],
        0.0,
    )?;
    let mut moved = rest.clone();
    for (i, j, dx, dy) in [
        (1, 1, 70.0, -45.0),
        (2, 1, 45.0, 70.0),
        (2, 2, -70.0, 45.0),
        (1, 2, -45.0, -70.0),
    ] {
        let p = moved.index(i, j, 0);
        moved.control_points[p][0] += dx;
        moved.control_points[p][1] += dy;
    }
    let seq = Sequence::new(vec![Ffd::new(&moved)?]);
    let (mut out, deviation) = warp_image(&seq, img, Interpolation::Bilinear, 0.05, false)?;
    let mut input = img.clone();
    draw_lattice(&mut input, &rest);
    draw_lattice(&mut out, &moved);
    let caption = format!(
        "free-form deformation of the grid image: a 2D Bernstein lattice of degree (3, 3) at rest | the four inner control points turned about the centre: a swirl (the image is resampled through the inverse map, found by Newton's method; within {deviation:.3} px)"
    );
    Ok((vec![input, out], caption))
}

/// Draws a 2D lattice's control net (lines between neighbouring control points, and a small
/// square at each).
pub fn draw_lattice(img: &mut Image<u8>, lattice: &Lattice) {
    let [cl, cm, _] = lattice.counts();
    let at = |i: usize, j: usize| {
        let p = lattice.control_points[lattice.index(i, j, 0)];
        Point2::new(p[0], p[1])
    };
    let colour = [200.0, 30.0, 160.0];
    for i in 0..cl {
        for j in 0..cm {
            if i + 1 < cl {
                draw_line(img, at(i, j), at(i + 1, j), &colour);
            }
            if j + 1 < cm {
                draw_line(img, at(i, j), at(i, j + 1), &colour);
            }
            let c = at(i, j);
            for d in -3..=3 {
                let d = d as f64;
                draw_line(
                    img,
                    Point2::new(c.x - 3.0, c.y + d),
                    Point2::new(c.x + 3.0, c.y + d),
                    &colour,
                );
            }
        }
    }
}

/// A torus bent and pinched by a 3D Bernstein lattice, drawn before and after, the deformed
/// one coloured by det J. Returns the SVG and a caption.
pub fn mesh_ffd() -> Result<(String, String)> {
    let mesh = torus(1.0, 0.38, 72, 28)?;
    let [min, max] = mesh.bounding_box().context("the torus has vertices")?;
    let rest = Lattice::around_box(Basis::Bernstein, 3, min, max, [3, 2, 2], 0.08)?;
    let mut lat = rest.clone();
    let [l, m, n] = lat.divisions;
    for i in 0..=l {
        for j in 0..=m {
            for k in 0..=n {
                let s = i as f64 / l as f64;
                let p = lat.index(i, j, k);
                // Bend: lift the ends, and pinch the middle in y (det J < 1 there) while the
                // ends spread (det J > 1).
                lat.control_points[p][2] += 0.9 * (2.0 * s - 1.0).powi(2);
                let y = lat.control_points[p][1];
                lat.control_points[p][1] = y * (0.55 + 0.9 * (2.0 * s - 1.0).powi(2));
            }
        }
    }
    let ffd = Ffd::new(&lat)?;
    let mut deformed = mesh.positions.clone();
    ffd.deform_points(&mut deformed);
    let dets: Vec<f64> = mesh
        .positions
        .iter()
        .map(|&x| ffd.jacobian_det(x))
        .collect();
    let stats = JacobianStats::of(&dets);
    let colors: Vec<[f32; 3]> = dets.iter().map(|&d| det_colour(d)).collect();
    let grey = vec![[0.8f32, 0.8, 0.8]; mesh.positions.len()];
    let triangles: Vec<[u32; 3]> = mesh.triangles().collect();
    let (rest_net, rest_pts) = net(&rest);
    let (moved_net, moved_pts) = net(&lat);
    let v0 = morphkit::mesh::volume::signed_volume(&mesh);
    let mut after = mesh.clone();
    after.positions = deformed.clone();
    let v1 = morphkit::mesh::volume::signed_volume(&after);
    let title_after = format!(
        "after: det J from {:.2} to {:.2} (blue shrinks, red grows); volume {:.3} → {:.3}",
        stats.min, stats.max, v0, v1
    );
    let svg = panels_svg(
        &[
            Panel {
                positions: &mesh.positions,
                triangles: &triangles,
                colors: &grey,
                lines: &rest_net,
                markers: &rest_pts,
                title: "a torus in a degree (3, 2, 2) Bernstein lattice",
            },
            Panel {
                positions: &deformed,
                triangles: &triangles,
                colors: &colors,
                lines: &moved_net,
                markers: &moved_pts,
                title: &title_after,
            },
        ],
        &View {
            yaw: -25.0,
            pitch: 55.0,
        },
        1200.0,
    );
    let caption = format!(
        "free-form deformation of a mesh ({} vertices): the lattice's ends lifted and its middle pinched; the deformed torus coloured by det J, the local volume change",
        mesh.positions.len()
    );
    Ok((svg, caption))
}

/// A line segment in space.
type Segment = ([f64; 3], [f64; 3]);

/// The control net of a 3D lattice: segments between neighbouring control points, and the
/// points.
fn net(lattice: &Lattice) -> (Vec<Segment>, Vec<[f64; 3]>) {
    let [cl, cm, cn] = lattice.counts();
    let p = |i, j, k| lattice.control_points[lattice.index(i, j, k)];
    let mut lines = Vec::new();
    for i in 0..cl {
        for j in 0..cm {
            for k in 0..cn {
                if i + 1 < cl {
                    lines.push((p(i, j, k), p(i + 1, j, k)));
                }
                if j + 1 < cm {
                    lines.push((p(i, j, k), p(i, j + 1, k)));
                }
                if k + 1 < cn {
                    lines.push((p(i, j, k), p(i, j, k + 1)));
                }
            }
        }
    }
    (lines, lattice.control_points.clone())
}
