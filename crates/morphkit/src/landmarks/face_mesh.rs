//! The face mesh: 468 landmarks of a detected face (Kartynnik et al. 2019), as MediaPipe's
//! `face_landmark_front_cpu` graph finds them.
//!
//! 1. **ROI from the detection** (`FaceDetectionFrontDetectionToRoi`): centred on the
//!    detection box, rotated by the angle of the line from the subject's right eye keypoint
//!    to the left one (`DetectionsToRectsCalculator`, keypoints 0 → 1, target angle 0), made
//!    square on the longer box side and scaled by 1.5 (`RectTransformationCalculator`,
//!    `square_long`).
//! 2. **Crop** of that rotated square to 192 × 192 RGB in [0, 1], edge pixels replicated
//!    (see [`crop`](super::crop)).
//! 3. **Network**: 468 × (x, y, z) in crop pixels and a face-presence logit; a face whose
//!    sigmoid(presence) is below 0.5 (MediaPipe's `min_tracking_confidence`) is dropped.
//! 4. **Back to the image**: crop coordinates / 192 through the ROI's map
//!    ([`Roi::to_image`]), giving pixels with x right, y down and pixel centres at integers
//!    (MediaPipe's normalised x · width, y · height). z is relative depth in the same pixel
//!    scale (ROI side · z / 192), smaller towards the camera.
//! 5. **Optional re-crop** (`FaceLandmarkLandmarksToRoi`): MediaPipe's video pipeline takes
//!    the next frame's ROI from these landmarks — their bounding box, rotated by the line from
//!    point 33 (the subject's right eye's outer corner) to 263, square, scaled 1.5 — and runs
//!    the mesh again. `FaceMesh(static_image_mode=True)` does not, and that is our default;
//!    [`LandmarkOptions::recrop`](super::LandmarkOptions::recrop) runs that second pass on
//!    the same image.
//!
//! Cost: one 192² network run per face and pass, O(468) around it. Failure modes:
//! points on an occluded or strongly profile face are guessed from the mesh prior; a bad
//! detection (e.g. a box on a face-like texture) gives a mesh whose presence score is low
//! and is dropped.

use super::crop::{crop_tensor, Border, Roi};
use super::detector::Detection;
use super::models::Network;
use super::{LandmarkError, Rgb8};
use crate::geom::Point2;

/// Number of face-mesh landmarks.
pub const MESH_POINTS: usize = 468;

/// The landmarks of one crop.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshResult {
    /// Sigmoid of the network's face-presence output, 0–1.
    pub presence: f32,
    /// 468 points in image pixels.
    pub points: Vec<Point2>,
    /// Relative depth of each point, pixels (smaller is nearer).
    pub z: Vec<f64>,
    /// The ROI the crop was taken from.
    pub roi: Roi,
}

/// The angle of the vector a → b, normalised to [−π, π) (MediaPipe's
/// `DetectionsToRectsCalculator` with a target angle of 0).
fn rotation(a: Point2, b: Point2) -> f64 {
    let r = (b.y - a.y).atan2(b.x - a.x);
    let tau = std::f64::consts::TAU;
    r - tau * ((r + std::f64::consts::PI) / tau).floor()
}

/// A square ROI on the box, rotated by a → b, side 1.5 × the longer box side.
fn square_roi(bbox: [f64; 4], a: Point2, b: Point2) -> Roi {
    let side = 1.5 * (bbox[2] - bbox[0]).max(bbox[3] - bbox[1]);
    Roi {
        center: Point2 {
            x: (bbox[0] + bbox[2]) / 2.0,
            y: (bbox[1] + bbox[3]) / 2.0,
        },
        width: side,
        height: side,
        rotation: rotation(a, b),
    }
}

/// The face-mesh ROI of a detection (step 1).
pub fn roi_from_detection(d: &Detection) -> Roi {
    square_roi(d.bbox, d.keypoints[0], d.keypoints[1])
}

/// The ROI MediaPipe's tracking takes from a face's landmarks (step 5).
pub fn roi_from_landmarks(points: &[Point2]) -> Roi {
    let mut bbox = [
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    ];
    for p in points {
        bbox = [
            bbox[0].min(p.x),
            bbox[1].min(p.y),
            bbox[2].max(p.x),
            bbox[3].max(p.y),
        ];
    }
    square_roi(bbox, points[33], points[263])
}

/// Runs the mesh network on one ROI (steps 2–4).
pub fn landmarks_in_roi(net: &Network, img: &Rgb8, roi: &Roi) -> Result<MeshResult, LandmarkError> {
    let n = net.input_size;
    let input = crop_tensor(img, roi, n, n, Border::Replicate, 1.0 / 255.0, 0.0);
    let outputs = net.run(input)?;
    let (raw, presence) = match outputs.as_slice() {
        [l, p, ..] if l.len() == 3 * MESH_POINTS && p.len() == 1 => (l, p[0]),
        _ => {
            return Err(LandmarkError::Model {
                model: net.name.to_string(),
                message: format!(
                    "unexpected output sizes {:?}, expected [{}, 1]",
                    outputs.iter().map(Vec::len).collect::<Vec<_>>(),
                    3 * MESH_POINTS
                ),
            })
        }
    };
    let size = n as f64;
    let mut points = Vec::with_capacity(MESH_POINTS);
    let mut z = Vec::with_capacity(MESH_POINTS);
    for p in raw.chunks_exact(3) {
        let (u, v) = (f64::from(p[0]) / size, f64::from(p[1]) / size);
        points.push(roi.to_image(u, v));
        z.push(f64::from(p[2]) / size * roi.width);
    }
    Ok(MeshResult {
        presence: 1.0 / (1.0 + (-presence.clamp(-100.0, 100.0)).exp()),
        points,
        z,
        roi: *roi,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roi_of_a_tilted_detection() {
        let mut kp = [Point2 { x: 0.0, y: 0.0 }; 6];
        kp[0] = Point2 { x: 40.0, y: 50.0 };
        kp[1] = Point2 { x: 60.0, y: 70.0 };
        let d = Detection {
            score: 0.9,
            bbox: [20.0, 30.0, 80.0, 110.0],
            keypoints: kp,
        };
        let roi = roi_from_detection(&d);
        assert_eq!(roi.center, Point2 { x: 50.0, y: 70.0 });
        assert_eq!(roi.width, 120.0);
        assert!((roi.rotation - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
        // An upside-down eye line is ±π, normalised into [−π, π).
        let r = rotation(Point2 { x: 1.0, y: 0.0 }, Point2 { x: 0.0, y: 0.0 });
        assert!((r + std::f64::consts::PI).abs() < 1e-12);
    }
}
