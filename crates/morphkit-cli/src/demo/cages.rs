//! The deformation-handle pictures of the demo: a detailed mesh driven by a coarse box cage
//! (mean value beside Green coordinates), and an image warped by moving a polygon cage.

use super::scene::z_up_view;
use anyhow::{Context, Result};
use morphkit::cage::binding::{Binding, Coords};
use morphkit::cage::make::box_cage;
use morphkit::cage::validate::validate;
use morphkit::cage::{warp_image_by_cage, Cage2, Cage3, CageOutside, Green2, MeanValue2};
use morphkit::geom::Point2;
use morphkit::mesh::Mesh;
use morphkit::raster::draw::draw_line;
use morphkit::raster::{Image, Interpolation};
use morphkit::render::overlay::LATTICE_COLOR;
use morphkit::render::{draw_overlay, render, Camera, MeshData, Overlay, Projection, Segment};

/// A slab of round bumps in a 98-vertex box cage; the cage's right half stretched to twice
/// its length; the slab deformed by mean value and by Green coordinates. Returns the three
/// pictures and a caption.
pub fn mesh_cage() -> Result<(Vec<Image<u8>>, String)> {
    let slab = bumpy_slab()?;
    let [min, max] = slab.bounding_box().context("the slab has vertices")?;
    let cage = box_cage([min, max], 4, 0.1)?;
    validate(&cage)?;
    let stretched: Vec<[f64; 3]> = cage
        .vertices
        .iter()
        .map(|&[x, y, z]| [x + x.max(0.0), y, z])
        .collect();
    let mut results = Vec::new();
    for coords in [Coords::MeanValue, Coords::Green] {
        let binding = Binding::with_coords(coords, &cage, &slab.positions, &|_| {})?;
        results.push(binding.deform_cage(&stretched)?.positions);
    }
    let triangles: Vec<[u32; 3]> = slab.triangles().collect();
    let mut everything: Vec<[f64; 3]> = stretched.clone();
    everything.extend(&results[1]);
    let (w, h) = (560, 300);
    let view = z_up_view(50.0, -8.0);
    let mut camera = Camera::framing(
        &everything,
        view,
        Projection::PerspectiveFov { fov_y_deg: 30.0 },
        w,
        h,
        1.0,
    );
    // A long, flat scene: its bounding sphere is mostly empty, so come nearer than it needs.
    camera.pose.translation[2] *= 0.62;
    let illumination = super::key_light(0.3, view.rotate([-0.6, 0.3, 0.8]), 0.8, 0.3, 40.0);
    let options = super::picture_options(w, h);
    let colors = vec![[0.62f32, 0.72, 0.86]; slab.positions.len()];
    let picture = |positions: &[[f64; 3]], cage_vertices: &[[f64; 3]]| -> Result<Image<u8>> {
        let data = MeshData::new(positions, &triangles).with_colors(&colors);
        let mut img = super::rgb(&render(&data, &camera, &illumination, &options)?.image);
        let wire = Overlay::segments(edges(&cage, cage_vertices), LATTICE_COLOR);
        draw_overlay(&mut img, &camera, &wire, None);
        Ok(img)
    };
    let pictures = vec![
        picture(&slab.positions, &cage.vertices)?,
        picture(&results[0], &stretched)?,
        picture(&results[1], &stretched)?,
    ];
    let caption = format!(
        "deformation handles: a slab of round bumps ({} vertices) in a box cage of {} vertices | the cage's right half stretched to twice its length: mean value coordinates stretch the bumps into ridges | the same cage, Green coordinates: the bumps stay round and grow (conformal, detail-preserving)",
        slab.positions.len(),
        cage.vertices.len(),
    );
    Ok((pictures, caption))
}

/// A 4 × 2 heightfield with a 8 × 4 grid of round bumps (the detail to preserve), faces
/// counter-clockwise seen from above.
fn bumpy_slab() -> Result<Mesh> {
    let (nx, ny) = (240usize, 120usize);
    let mut positions = Vec::with_capacity((nx + 1) * (ny + 1));
    for j in 0..=ny {
        for i in 0..=nx {
            let (x, y) = (
                4.0 * i as f64 / nx as f64 - 2.0,
                2.0 * j as f64 / ny as f64 - 1.0,
            );
            let wave = |t: f64| 0.5 - 0.5 * (std::f64::consts::TAU * t / 0.5).cos();
            let bump = (wave(x + 0.25) * wave(y + 0.25)).powi(2);
            positions.push([x, y, 0.12 * bump]);
        }
    }
    let at = |i: usize, j: usize| (j * (nx + 1) + i) as u32;
    let mut triangles = Vec::with_capacity(2 * nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            triangles.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
            triangles.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
        }
    }
    Ok(Mesh::from_triangles(positions, &triangles))
}

/// The quad edges (not the diagonals that split the quads into triangles: at rest, a quad
/// edge is parallel to an axis) of the box cage's top and bottom faces, once each, at the
/// given vertex positions.
fn edges(cage: &Cage3, at: &[[f64; 3]]) -> Vec<Segment> {
    let (lo, hi) = cage
        .vertices
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(v[2]), h.max(v[2]))
        });
    let mut seen = std::collections::BTreeSet::new();
    for t in &cage.triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            let (p, q) = (cage.vertices[a as usize], cage.vertices[b as usize]);
            let moving = (0..3).filter(|&c| (p[c] - q[c]).abs() > 1e-12).count();
            let cap = [lo, hi].iter().any(|&z| p[2] == z && q[2] == z);
            if moving == 1 && cap {
                seen.insert((a.min(b), a.max(b)));
            }
        }
    }
    seen.into_iter()
        .map(|(a, b)| [at[a as usize], at[b as usize]])
        .collect()
}

/// The grid image with a polygon cage drawn; the cage's right part bent up and squeezed, the
/// image warped by mean value coordinates (the whole frame follows) and by Green
/// coordinates (inside the cage). Returns the three pictures and a caption.
pub fn image_cage(img: &Image<u8>) -> Result<(Vec<Image<u8>>, String)> {
    let rest: Vec<Point2> = [
        (60.0, 80.0),
        (240.0, 60.0),
        (420.0, 80.0),
        (420.0, 280.0),
        (240.0, 300.0),
        (60.0, 280.0),
    ]
    .map(|(x, y)| Point2::new(x, y))
    .to_vec();
    let moved: Vec<Point2> = [
        (60.0, 80.0),
        (250.0, 40.0),
        (430.0, 20.0),
        (400.0, 200.0),
        (230.0, 280.0),
        (60.0, 280.0),
    ]
    .map(|(x, y)| Point2::new(x, y))
    .to_vec();
    let cage = Cage2 {
        vertices: rest.clone(),
    };
    let (mvc, _) = warp_image_by_cage(
        &MeanValue2::new(&cage)?,
        &moved,
        img,
        CageOutside::Extend,
        Interpolation::Bilinear,
        0.25,
    )?;
    let (green, _) = warp_image_by_cage(
        &Green2::new(&cage)?,
        &moved,
        img,
        CageOutside::Keep,
        Interpolation::Bilinear,
        0.25,
    )?;
    let mut input = img.clone();
    draw_polygon(&mut input, &rest);
    let mut mvc = super::rgb_over_white(&mvc);
    draw_polygon(&mut mvc, &moved);
    let mut green = super::rgb_over_white(&green);
    draw_polygon(&mut green, &moved);
    let caption = "an image warped by a polygon cage (6 vertices): the input and its cage | the cage's right side lifted, the image moved by mean value coordinates (defined everywhere: the whole frame follows) | Green coordinates, inside the cage, over the input (conformal: straight lines stay nearly straight and angles are kept; they do not interpolate the cage, so the region follows the moved cage loosely)".to_string();
    Ok((vec![input, mvc, green], caption))
}

fn draw_polygon(img: &mut Image<u8>, polygon: &[Point2]) {
    let colour = LATTICE_COLOR.map(f32::from);
    for (k, &a) in polygon.iter().enumerate() {
        let b = polygon[(k + 1) % polygon.len()];
        for d in [-0.5, 0.5] {
            draw_line(
                img,
                Point2::new(a.x + d, a.y),
                Point2::new(b.x + d, b.y),
                &colour,
            );
        }
    }
}
