//! The camera file: a [`Camera`] and the image size it was made for, as JSON — what
//! `morphkit render --save-camera` writes and `--camera-from` reads, so that renders of a
//! mesh before and after an edit share one camera exactly.
//!
//! ```json
//! {"width": 512, "height": 512,
//!  "projection": {"perspective_fov_deg": 30} | {"perspective_focal_px": f} | {"orthographic_px_per_unit": k},
//!  "rotation": [[r00, r01, r02], [r10, r11, r12], [r20, r21, r22]], "translation": [tx, ty, tz],
//!  "scale": s, "principal_point": [cx, cy] | null, "near": d}
//! ```
//!
//! The pose is x_c = s·R·x + t (see [`camera`](super::camera)); every number is written with
//! the shortest digits that read back to the same f64, so a saved camera is the camera.
//! Errors name the file and the key.
//!
//! ```
//! use morphkit::render::camera_file::{camera_from_json, camera_to_json};
//! use morphkit::render::{Camera, Pose, Projection};
//! let cam = Camera::new(Projection::PerspectiveFov { fov_y_deg: 30.0 },
//!     Pose::from_euler_deg(10.0, -20.0, 0.0).with_translation([0.1, 0.0, -5.0]));
//! let text = camera_to_json(&cam, 640, 480);
//! assert_eq!(camera_from_json(&text, "cam.json").unwrap(), (cam, 640, 480));
//! ```

use super::camera::{Camera, Pose, Projection};
use super::RenderError;
use crate::number_text::json_number;
use serde_json::Value;
use std::path::Path;

/// The camera file's text for `camera`, made for `width` × `height` images.
pub fn camera_to_json(camera: &Camera, width: usize, height: usize) -> String {
    let v3 = |v: [f64; 3]| {
        format!(
            "[{}, {}, {}]",
            json_number(v[0]),
            json_number(v[1]),
            json_number(v[2])
        )
    };
    let projection = match camera.projection {
        Projection::PerspectiveFov { fov_y_deg } => {
            format!("{{\"perspective_fov_deg\": {}}}", json_number(fov_y_deg))
        }
        Projection::Perspective { focal_px } => {
            format!("{{\"perspective_focal_px\": {}}}", json_number(focal_px))
        }
        Projection::Orthographic { pixels_per_unit } => format!(
            "{{\"orthographic_px_per_unit\": {}}}",
            json_number(pixels_per_unit)
        ),
    };
    let r = camera.pose.rotation;
    let principal = match camera.principal_point {
        Some([x, y]) => format!("[{}, {}]", json_number(x), json_number(y)),
        None => "null".to_string(),
    };
    format!(
        "{{\"width\": {width}, \"height\": {height},\n \"projection\": {projection},\n \"rotation\": [{}, {}, {}],\n \"translation\": {},\n \"scale\": {}, \"principal_point\": {principal}, \"near\": {}}}\n",
        v3(r[0]),
        v3(r[1]),
        v3(r[2]),
        v3(camera.pose.translation),
        json_number(camera.pose.scale),
        json_number(camera.near)
    )
}

/// Reads a camera file: the camera and the image width and height it was made for.
pub fn read_camera(path: &Path) -> Result<(Camera, usize, usize), RenderError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| RenderError::CameraFile {
        file: file.clone(),
        message: format!("cannot read: {e}"),
    })?;
    camera_from_json(&text, &file)
}

/// Parses a camera file's text (`file` names it in errors); the camera is checked as the
/// renderer checks it (a rotation matrix, positive scale and focal length, finite values).
pub fn camera_from_json(text: &str, file: &str) -> Result<(Camera, usize, usize), RenderError> {
    let err = |message: String| RenderError::CameraFile {
        file: file.to_string(),
        message,
    };
    let value: Value = serde_json::from_str(text.trim_start_matches('\u{feff}')).map_err(|e| {
        err(format!(
            "line {}, column {}: not valid JSON",
            e.line(),
            e.column()
        ))
    })?;
    let obj = value.as_object().ok_or_else(|| {
        err("expected a JSON object with \"width\", \"projection\", \"rotation\", …".into())
    })?;
    let get = |key: &str| {
        obj.get(key)
            .ok_or_else(|| err(format!("\"{key}\" is missing")))
    };
    let number = |v: &Value, what: &str| {
        v.as_f64()
            .filter(|x| x.is_finite())
            .ok_or_else(|| err(format!("{what}: expected a finite number")))
    };
    let size = |key: &str| {
        get(key)?
            .as_u64()
            .filter(|v| (1..=1 << 20).contains(v))
            .map(|v| v as usize)
            .ok_or_else(|| err(format!("\"{key}\": expected a whole number of pixels ≥ 1")))
    };
    let vector = |v: &Value, what: &str| -> Result<[f64; 3], RenderError> {
        let a = v
            .as_array()
            .filter(|a| a.len() == 3)
            .ok_or_else(|| err(format!("{what}: expected 3 numbers")))?;
        Ok([
            number(&a[0], what)?,
            number(&a[1], what)?,
            number(&a[2], what)?,
        ])
    };
    let (width, height) = (size("width")?, size("height")?);
    let p = get("projection")?
        .as_object()
        .filter(|p| p.len() == 1)
        .ok_or_else(|| {
            err("\"projection\": expected one of {\"perspective_fov_deg\": φ}, {\"perspective_focal_px\": f}, {\"orthographic_px_per_unit\": k}".into())
        })?;
    let (kind, v) = p.iter().next().expect("one entry");
    let v = number(v, "\"projection\"")?;
    let projection = match kind.as_str() {
        "perspective_fov_deg" => Projection::PerspectiveFov { fov_y_deg: v },
        "perspective_focal_px" => Projection::Perspective { focal_px: v },
        "orthographic_px_per_unit" => Projection::Orthographic { pixels_per_unit: v },
        other => return Err(err(format!("\"projection\": unknown kind \"{other}\""))),
    };
    let rows = get("rotation")?
        .as_array()
        .filter(|a| a.len() == 3)
        .ok_or_else(|| err("\"rotation\": expected 3 rows of 3 numbers".into()))?;
    let rotation = [
        vector(&rows[0], "\"rotation\" row 0")?,
        vector(&rows[1], "\"rotation\" row 1")?,
        vector(&rows[2], "\"rotation\" row 2")?,
    ];
    let translation = vector(get("translation")?, "\"translation\"")?;
    let scale = number(get("scale")?, "\"scale\"")?;
    let principal_point = match obj.get("principal_point") {
        None | Some(Value::Null) => None,
        Some(v) => {
            let a = v
                .as_array()
                .filter(|a| a.len() == 2)
                .ok_or_else(|| err("\"principal_point\": expected [cx, cy] or null".into()))?;
            Some([
                number(&a[0], "\"principal_point\"")?,
                number(&a[1], "\"principal_point\"")?,
            ])
        }
    };
    let near = match obj.get("near") {
        None => 1e-6,
        Some(v) => number(v, "\"near\"")?,
    };
    let camera = Camera {
        projection,
        pose: Pose {
            rotation,
            translation,
            scale,
        },
        principal_point,
        near,
    };
    camera
        .projector(width, height, 1)
        .map_err(|e| err(e.to_string()))?;
    Ok((camera, width, height))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_files_name_the_key() {
        let good = camera_to_json(
            &Camera::new(
                Projection::Orthographic {
                    pixels_per_unit: 3.5,
                },
                Pose::from_euler_deg(1.0, 2.0, 3.0),
            ),
            10,
            20,
        );
        assert!(camera_from_json(&good, "c.json").is_ok());
        for (text, expected) in [
            ("[]".to_string(), "c.json: expected a JSON object"),
            ("{".to_string(), "c.json: line 1, column 1: not valid JSON"),
            (
                good.replace("\"width\": 10", "\"width\": 0"),
                "\"width\": expected a whole number",
            ),
            (
                good.replace("\"scale\": 1", "\"scale\": -1"),
                "pose scale -1 must be finite and > 0",
            ),
            (
                good.replace("orthographic_px_per_unit", "fisheye"),
                "unknown kind \"fisheye\"",
            ),
            (
                good.replace("\"translation\"", "\"t\""),
                "\"translation\" is missing",
            ),
            (
                good.replace("\"rotation\": [[", "\"rotation\": [[\"a\", "),
                "\"rotation\" row 0: expected 3 numbers",
            ),
            (
                good.replace("\"near\": ", "\"near\": \"x\", \"unused\": "),
                "\"near\": expected a finite number",
            ),
        ] {
            let e = camera_from_json(&text, "c.json").unwrap_err().to_string();
            assert!(e.contains(expected), "{e} (expected {expected})");
        }
    }
}
