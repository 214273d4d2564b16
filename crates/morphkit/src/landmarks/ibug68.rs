//! The iBUG 300-W 68-point scheme (the one dlib's `shape_predictor_68_face_landmarks` and
//! most `.pts` tools use) from the 468-point face mesh.
//!
//! Each iBUG point is one mesh vertex, [`IBUG68_FROM_MESH`]`[i]`. The vertices were chosen on
//! MediaPipe's canonical face mesh (`canonical_face_model_uv_visualization.png` in MediaPipe's
//! repository) as the nearest to each iBUG definition; it is the correspondence in common
//! use for converting MediaPipe landmarks to dlib's. iBUG numbers points from the subject's
//! right (the image's left), 0-based here:
//!
//! | iBUG | part | mesh vertices |
//! | --- | --- | --- |
//! | 0–16 | jaw line, right ear to left ear through the chin (8) | 127 234 93 132 58 136 150 176 152 400 379 365 288 361 323 454 356 |
//! | 17–21 | right eyebrow, outer to inner | 70 63 105 66 107 |
//! | 22–26 | left eyebrow, inner to outer | 336 296 334 293 300 |
//! | 27–30 | nose bridge, top to tip | 168 197 5 4 |
//! | 31–35 | nostrils' base, right to left | 98 97 2 326 327 |
//! | 36–41 | right eye: outer corner, upper lid ×2, inner corner, lower lid ×2 | 33 160 158 133 153 144 |
//! | 42–47 | left eye: inner corner, upper lid ×2, outer corner, lower lid ×2 | 362 385 387 263 373 380 |
//! | 48–59 | outer lip, right corner clockwise on screen | 61 39 37 0 267 269 291 405 314 17 84 181 |
//! | 60–67 | inner lip, right corner clockwise on screen | 78 82 13 312 308 317 14 87 |
//!
//! The jaw points are the least exact: iBUG's jaw follows the visible face outline, the mesh's
//! vertices are fixed on the face surface, so on a turned face the outline points differ.

use crate::geom::Point2;

/// Mesh vertex of each iBUG 68 point.
pub const IBUG68_FROM_MESH: [usize; 68] = [
    // jaw
    127, 234, 93, 132, 58, 136, 150, 176, 152, 400, 379, 365, 288, 361, 323, 454, 356,
    // eyebrows
    70, 63, 105, 66, 107, 336, 296, 334, 293, 300, // nose
    168, 197, 5, 4, 98, 97, 2, 326, 327, // eyes
    33, 160, 158, 133, 153, 144, 362, 385, 387, 263, 373, 380, // lips
    61, 39, 37, 0, 267, 269, 291, 405, 314, 17, 84, 181, 78, 82, 13, 312, 308, 317, 14, 87,
];

/// The 68 iBUG points of a 468-point mesh.
///
/// # Panics
/// When `mesh` has fewer than 468 points.
pub fn ibug68(mesh: &[Point2]) -> Vec<Point2> {
    assert!(mesh.len() >= super::MESH_POINTS, "468 mesh points");
    IBUG68_FROM_MESH.iter().map(|&i| mesh[i]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn correspondence_is_injective_and_in_range() {
        let mut seen = std::collections::HashSet::new();
        for &i in &IBUG68_FROM_MESH {
            assert!(i < 468);
            assert!(seen.insert(i), "vertex {i} used twice");
        }
        // The eye corners used for NME: iBUG 36 and 45 are mesh 33 and 263.
        assert_eq!((IBUG68_FROM_MESH[36], IBUG68_FROM_MESH[45]), (33, 263));
    }
}
