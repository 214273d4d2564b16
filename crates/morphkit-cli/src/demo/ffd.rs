//! The free-form deformation pictures of the demo.

use anyhow::Result;
use morphkit::ffd::image_warp::warp_image;
use morphkit::ffd::{Basis, Ffd, Lattice, Sequence};
use morphkit::geom::Point2;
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
