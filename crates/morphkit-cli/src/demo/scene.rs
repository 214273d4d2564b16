//! What the demo's 3D pictures share: a view of a z-up model, a floor to catch the shadow,
//! and a wireframe (a lattice's control net, a cage's edges) drawn over the rendering.

use morphkit::geom::Point2;
use morphkit::raster::draw::draw_line;
use morphkit::raster::Image;
use morphkit::render::{Camera, Pose};

/// A line segment in space.
pub type Segment = ([f64; 3], [f64; 3]);

/// The colour of wireframes drawn over renderings.
pub const WIRE: [f32; 3] = [200.0, 30.0, 160.0];

/// The view of a z-up model from `elevation` degrees above its horizon, turned `spin` degrees
/// about its vertical axis first (the camera looks down −z with y up).
pub fn z_up_view(elevation: f64, spin: f64) -> Pose {
    let (ss, cs) = spin.to_radians().sin_cos();
    // Model z to camera y (up), then tilted towards the viewer by the elevation.
    let (se, ce) = elevation.to_radians().sin_cos();
    let spin = [[cs, -ss, 0.0], [ss, cs, 0.0], [0.0, 0.0, 1.0]];
    let tilt = [[1.0, 0.0, 0.0], [0.0, se, ce], [0.0, -ce, se]];
    let rotation = std::array::from_fn(|r| {
        std::array::from_fn(|c| (0..3).map(|k| tilt[r][k] * spin[k][c]).sum())
    });
    Pose {
        rotation,
        ..Pose::default()
    }
}

/// A square floor (two triangles' corners, counter-clockwise from above) of half-width `r`
/// centred under the box `[min, max]`, `drop` below it.
pub fn floor_under(min: [f64; 3], max: [f64; 3], r: f64, drop: f64) -> [[f64; 3]; 4] {
    let (cx, cy, z) = (
        0.5 * (min[0] + max[0]),
        0.5 * (min[1] + max[1]),
        min[2] - drop,
    );
    [
        [cx - r, cy - r, z],
        [cx + r, cy - r, z],
        [cx + r, cy + r, z],
        [cx - r, cy + r, z],
    ]
}

/// The floor's colour.
pub const FLOOR: [f32; 3] = [0.93, 0.92, 0.88];

/// Draws `lines` and a small square at each of `points` over `img`, seen by `camera`.
pub fn draw_wireframe(
    img: &mut Image<u8>,
    camera: &Camera,
    lines: &[Segment],
    points: &[[f64; 3]],
) {
    let (w, h) = (img.width, img.height);
    let at = |p: [f64; 3]| camera.project(p, w, h).map(|q| Point2::new(q[0], q[1]));
    for &(a, b) in lines {
        if let (Some(a), Some(b)) = (at(a), at(b)) {
            draw_line(img, a, b, &WIRE);
        }
    }
    for c in points.iter().filter_map(|&p| at(p)) {
        for d in -2..=2 {
            let d = d as f64;
            draw_line(
                img,
                Point2::new(c.x - 2.0, c.y + d),
                Point2::new(c.x + 2.0, c.y + d),
                &WIRE,
            );
        }
    }
}
