//! What the demo's 3D pictures share: a view of a z-up model (the library's [`Up::Z`]
//! view), with the library's ground plane and overlays.

use morphkit::render::{Pose, Up, View};

/// The view of a z-up model from `elevation` degrees above its horizon, turned `spin` degrees
/// about its vertical axis first: yaw `spin` and pitch −`elevation` of an [`Up::Z`] view.
pub fn z_up_view(elevation: f64, spin: f64) -> Pose {
    View {
        up: Up::Z,
        rotation: Pose::from_euler_deg(spin, -elevation, 0.0),
        ..View::default()
    }
    .model_rotation()
}
