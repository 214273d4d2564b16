//! The free-form deformation pictures of the demo.

use super::scene::z_up_view;
use anyhow::{Context, Result};
use morphkit::ffd::deform_mesh::{deform_mesh, jacobian_dets};
use morphkit::ffd::image_warp::warp_image;
use morphkit::ffd::jacobian::det_colour;
use morphkit::ffd::{Basis, Ffd, JacobianStats, Lattice, Sequence};
use morphkit::geom::Point2;
use morphkit::mesh::primitives::torus;
use morphkit::mesh::volume::signed_volume;
use morphkit::raster::draw::draw_line;
use morphkit::raster::{Image, Interpolation};
use morphkit::render::ground::{ground_under, GROUND_COLOR};
use morphkit::render::overlay::LATTICE_COLOR;
use morphkit::render::{draw_overlay, render, Camera, MeshData, Overlay, Projection};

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
    let at = |i: usize| {
        let p = lattice.control_points[i];
        Point2::new(p[0], p[1])
    };
    let colour = LATTICE_COLOR.map(f32::from);
    for [a, b] in lattice.net_edges() {
        draw_line(img, at(a), at(b), &colour);
    }
    for i in 0..lattice.control_points.len() {
        let c = at(i);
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

/// A torus bent and pinched by a 3D Bernstein lattice, rendered before and after (with the
/// lattice's control net drawn over it), the deformed one coloured by det J. Returns the two
/// pictures and a caption.
pub fn mesh_ffd() -> Result<(Vec<Image<u8>>, String)> {
    let mesh = torus(1.0, 0.38, 144, 56)?;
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
                lat.control_points[p][2] += 0.8 * (2.0 * s - 1.0).powi(2);
                let y = lat.control_points[p][1];
                lat.control_points[p][1] = y * (0.35 + 1.3 * (2.0 * s - 1.0).powi(2));
            }
        }
    }
    let seq = Sequence::new(vec![Ffd::new(&lat)?]);
    let dets = jacobian_dets(&seq, &mesh.positions);
    let stats = JacobianStats::of(&dets);
    let mut deformed = mesh.clone();
    deform_mesh(&seq, &mut deformed, &|_| {});
    let colors: Vec<[f32; 3]> = dets.iter().map(|&d| det_colour(d)).collect();
    let grey = vec![[0.75f32, 0.75, 0.75]; mesh.positions.len()];
    // Both pictures framed alike: around the torus and both lattices; the library's ground
    // under all of them catches the shadow (its triangles after the torus's).
    let mut all = deformed.positions.clone();
    all.extend(&rest.control_points);
    all.extend(&lat.control_points);
    let (lo, hi) = all.iter().fold((min, max), |(lo, hi), p| {
        (
            std::array::from_fn(|c| lo[c].min(p[c])),
            std::array::from_fn(|c| hi[c].max(p[c])),
        )
    });
    let mut triangles: Vec<[u32; 3]> = mesh.triangles().collect();
    let (floor, floor_triangles) =
        ground_under(lo, hi, morphkit::render::Up::Z, mesh.positions.len() as u32);
    triangles.extend(floor_triangles);
    let with_floor =
        |p: &[[f64; 3]]| -> Vec<[f64; 3]> { p.iter().chain(&floor).copied().collect() };
    let floor_colors = vec![GROUND_COLOR; floor.len()];
    let colors: Vec<[f32; 3]> = colors.into_iter().chain(floor_colors.clone()).collect();
    let grey: Vec<[f32; 3]> = grey.into_iter().chain(floor_colors).collect();
    let (w, h) = (520, 400);
    let camera = Camera::framing(
        &all,
        z_up_view(35.0, 30.0),
        Projection::PerspectiveFov { fov_y_deg: 30.0 },
        w,
        h,
        1.0,
    );
    let illumination = super::key_light(
        0.35,
        z_up_view(35.0, 30.0).rotate([-0.4, -0.3, 1.0]),
        0.75,
        0.15,
        30.0,
    );
    let options = super::picture_options(w, h);
    let picture =
        |positions: &[[f64; 3]], colors: &[[f32; 3]], lattice: &Lattice| -> Result<Image<u8>> {
            let data = MeshData::new(positions, &triangles).with_colors(colors);
            let mut img = super::rgb(&render(&data, &camera, &illumination, &options)?.image);
            let net = Overlay {
                points: lattice.control_points.clone(),
                ..Overlay::segments(lattice.net_segments(), LATTICE_COLOR)
            };
            draw_overlay(&mut img, &camera, &net, None);
            Ok(img)
        };
    let before = picture(&with_floor(&mesh.positions), &grey, &rest)?;
    let after = picture(&with_floor(&deformed.positions), &colors, &lat)?;
    let caption = format!(
        "free-form deformation of a mesh ({} vertices, rendered by morphkit with a cast shadow): a torus in a degree (3, 2, 2) Bernstein lattice | the lattice's ends lifted and its middle pinched, the torus coloured by det J, from {:.2} to {:.2} (white: volume kept, blue: shrunk, red: grown); volume {:.3} → {:.3}",
        mesh.positions.len(),
        stats.min,
        stats.max,
        signed_volume(&mesh),
        signed_volume(&deformed)
    );
    Ok((vec![before, after], caption))
}
