//! Line drawings over a rendered image: segments and points in model coordinates (a
//! lattice's control net, a cage's edges, the mesh's own edges) projected by the camera that
//! rendered it and drawn with the raster module's anti-aliased lines.
//!
//! An [`Overlay`] is drawn either on top of everything (a lattice or cage seen through the
//! model, as in the demo's pictures) or depth-tested against the rendering's z-buffer (a
//! wireframe of the visible surface). The depth test samples each segment once per pixel
//! along its image: the view depth d of the sample (1/d is linear in the image for a
//! perspective camera, d for an orthographic one) is compared with the z-buffer in the
//! sample's 3 × 3 pixel neighbourhood, and the sample is visible when some neighbour is
//! empty or no nearer than d·(1 − [`DEPTH_TOLERANCE`]) — so an edge lying on the surface
//! shows even where the surface is steep, and edges just behind a silhouette may show within
//! a pixel of it. Visible runs of samples are drawn as lines.
//!
//! Costs O(pixels along the segments) per overlay; segments with an end behind a
//! perspective camera's near plane are skipped.

use super::camera::{Camera, Projection};
use super::zbuffer::Buffers;
use crate::geom::Point2;
use crate::raster::draw::draw_line;
use crate::raster::Image;

/// A segment in model coordinates.
pub type Segment = [[f64; 3]; 2];

/// Relative depth slack of the depth test: a sample at view depth d is hidden only behind a
/// surface nearer than d·(1 − 0.003).
pub const DEPTH_TOLERANCE: f64 = 3e-3;

/// Half the side of the square drawn at each point, pixels (the square is 5 × 5).
const POINT_HALF: i64 = 2;

/// Segments and points to draw over a rendering, in one colour.
#[derive(Clone, Debug, PartialEq)]
pub struct Overlay {
    /// Segments, model coordinates.
    pub segments: Vec<Segment>,
    /// Points, model coordinates, each drawn as a 5 × 5 pixel square.
    pub points: Vec<[f64; 3]>,
    /// 8-bit RGB.
    pub color: [u8; 3],
    /// Skip what the rendered surface hides (see the module docs). Default value: false
    /// (everything drawn on top).
    pub depth_test: bool,
}

impl Overlay {
    /// Segments (and no points) in `color`, drawn on top.
    pub fn segments(segments: Vec<Segment>, color: [u8; 3]) -> Overlay {
        Overlay {
            segments,
            points: Vec::new(),
            color,
            depth_test: false,
        }
    }
}

/// The colour of lattices drawn over renderings (the demo's).
pub const LATTICE_COLOR: [u8; 3] = [200, 30, 160];
/// The colour of cages drawn over renderings.
pub const CAGE_COLOR: [u8; 3] = [0, 140, 210];
/// The colour of a mesh's wireframe.
pub const WIREFRAME_COLOR: [u8; 3] = [25, 25, 35];

/// Draws `overlay` over `image` (8-bit RGB or RGBA, `buffers`' size when given), which
/// `camera` rendered; with [`Overlay::depth_test`] and `buffers`, hidden parts are skipped.
pub fn draw_overlay(
    image: &mut Image<u8>,
    camera: &Camera,
    overlay: &Overlay,
    buffers: Option<&Buffers>,
) {
    let (w, h) = (image.width, image.height);
    let color = overlay.color.map(f32::from);
    let depth = buffers.filter(|b| overlay.depth_test && b.width == w && b.height == h);
    let orthographic = matches!(camera.projection, Projection::Orthographic { .. });
    let at = |p: [f64; 3]| camera.project(p, w, h);
    for &[a, b] in &overlay.segments {
        let (Some(pa), Some(pb)) = (at(a), at(b)) else {
            continue;
        };
        let Some(depth) = depth else {
            draw_line(image, xy(pa), xy(pb), &color);
            continue;
        };
        let length = ((pb[0] - pa[0]).powi(2) + (pb[1] - pa[1]).powi(2)).sqrt();
        if !length.is_finite() {
            continue;
        }
        let steps = (length.ceil() as usize).clamp(1, 1 << 16);
        let sample = |k: usize| {
            let t = k as f64 / steps as f64;
            let d = if orthographic {
                (1.0 - t) * pa[2] + t * pb[2]
            } else {
                1.0 / ((1.0 - t) / pa[2] + t / pb[2])
            };
            let p = [
                (1.0 - t) * pa[0] + t * pb[0],
                (1.0 - t) * pa[1] + t * pb[1],
                d,
            ];
            (p, visible(depth, p))
        };
        let mut run: Option<[f64; 3]> = None;
        let mut last = pa;
        for k in 0..=steps {
            let (p, seen) = sample(k);
            match (seen, run) {
                (true, None) => run = Some(p),
                (false, Some(start)) => {
                    draw_line(image, xy(start), xy(last), &color);
                    run = None;
                }
                _ => {}
            }
            last = p;
        }
        if let Some(start) = run {
            draw_line(image, xy(start), xy(last), &color);
        }
    }
    for &p in &overlay.points {
        let Some(q) = at(p) else { continue };
        if depth.is_some_and(|b| !visible(b, q)) {
            continue;
        }
        let (cx, cy) = (q[0].round() as i64, q[1].round() as i64);
        for y in cy - POINT_HALF..=cy + POINT_HALF {
            draw_line(
                image,
                Point2::new((cx - POINT_HALF) as f64, y as f64),
                Point2::new((cx + POINT_HALF) as f64, y as f64),
                &color,
            );
        }
    }
}

fn xy(p: [f64; 3]) -> Point2 {
    Point2::new(p[0], p[1])
}

/// Whether image point (u, v) at view depth d is not hidden (module docs).
fn visible(b: &Buffers, [u, v, d]: [f64; 3]) -> bool {
    let (x, y) = (u.round(), v.round());
    let limit = d * (1.0 - DEPTH_TOLERANCE);
    for dy in -1..=1 {
        for dx in -1..=1 {
            let (nx, ny) = (x + dx as f64, y + dy as f64);
            if nx < 0.0 || ny < 0.0 || nx >= b.width as f64 || ny >= b.height as f64 {
                continue;
            }
            let z = b.depth[ny as usize * b.width + nx as usize];
            if !z.is_finite() || f64::from(z) >= limit {
                return true;
            }
        }
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::primitives::icosphere;
    use crate::render::{render_mesh, Illumination, RenderOptions, View};

    #[test]
    fn depth_test_hides_what_is_behind_and_on_top_draws_everything() {
        let sphere = icosphere(3, 1.0).unwrap();
        let options = RenderOptions {
            width: 97,
            height: 97,
            background: crate::render::Background::Color([1.0; 3]),
            ..RenderOptions::default()
        };
        let out = render_mesh(
            &sphere,
            &View::default(),
            &Illumination::default(),
            &options,
        )
        .unwrap();
        // A segment through the sphere's centre, from the back pole outwards, drawn at the
        // centre of the image only when not depth-tested.
        let back = [[0.0, 0.0, -1.0], [0.0, 0.0, -0.2]];
        let front = [[-0.5, 0.0, 1.05], [0.5, 0.0, 1.05]];
        let centre = |img: &Image<u8>| img.pixel(48, 48).to_vec();
        for (segment, depth_test, drawn) in [
            (back, false, true),
            (back, true, false),
            (front, true, true),
        ] {
            let mut img = out.image.clone();
            let overlay = Overlay {
                depth_test,
                ..Overlay::segments(vec![segment], [255, 0, 0])
            };
            draw_overlay(&mut img, &out.camera, &overlay, Some(&out.rendered.buffers));
            let red = centre(&img) == [255, 0, 0];
            assert_eq!(red, drawn, "{segment:?}, depth test {depth_test}");
        }
        // Points: a square around the projected point.
        let mut img = out.image.clone();
        let overlay = Overlay {
            points: vec![[0.0, 0.0, 1.0]],
            ..Overlay::segments(vec![], [0, 255, 0])
        };
        draw_overlay(&mut img, &out.camera, &overlay, None);
        assert_eq!(img.pixel(50, 46), &[0, 255, 0]);
    }
}
