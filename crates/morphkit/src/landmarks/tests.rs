//! Landmarks of real portraits against the Python `mediapipe` package's
//! (`tests/data/landmarks/reference.json`, made by `scripts/landmark_reference.py`).

use super::*;
use crate::raster::image::Image;
use crate::raster::io::read_image;
use std::path::PathBuf;

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/landmarks")
        .join(name)
}

fn reference() -> serde_json::Value {
    let text = std::fs::read_to_string(data("reference.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn points(v: &serde_json::Value) -> Vec<Point2> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|p| Point2 {
            x: p[0].as_f64().unwrap(),
            y: p[1].as_f64().unwrap(),
        })
        .collect()
}

/// Reference meshes of an image entry.
fn reference_meshes(key: &str) -> Vec<Vec<Point2>> {
    reference()[key]["mesh"]
        .as_array()
        .unwrap()
        .iter()
        .map(points)
        .collect()
}

/// Mean point distance over the outer-eye-corner distance (points 33 and 263) of `truth`.
pub(crate) fn nme(found: &[Point2], truth: &[Point2]) -> f64 {
    assert_eq!(found.len(), truth.len());
    let d = |a: Point2, b: Point2| ((a.x - b.x).powi(2) + (a.y - b.y).powi(2)).sqrt();
    let mean = found.iter().zip(truth).map(|(&a, &b)| d(a, b)).sum::<f64>() / found.len() as f64;
    mean / d(truth[33], truth[263])
}

fn centre(p: &[Point2]) -> Point2 {
    let n = p.len() as f64;
    Point2 {
        x: p.iter().map(|q| q.x).sum::<f64>() / n,
        y: p.iter().map(|q| q.y).sum::<f64>() / n,
    }
}

/// Each reference face matched to the found face nearest its centre, NMEs.
fn nmes(faces: &[Face], key: &str) -> Vec<f64> {
    let refs = reference_meshes(key);
    assert_eq!(faces.len(), refs.len(), "{key}: faces found");
    refs.iter()
        .map(|r| {
            let c = centre(r);
            let f = faces
                .iter()
                .min_by(|a, b| {
                    let da = centre(&a.points);
                    let db = centre(&b.points);
                    let dist = |p: Point2| (p.x - c.x).hypot(p.y - c.y);
                    dist(da).total_cmp(&dist(db))
                })
                .unwrap();
            nme(&f.points, r)
        })
        .collect()
}

/// NME ≤ 0.01 to the reference (the bound); PNG inputs, decoded identically by
/// both sides, agree far closer (about 1e-5), so `bound` can be tighter.
fn check_within(img: &AnyImage, key: &str, bound: f64) {
    let faces = shared().unwrap().detect(img).unwrap();
    for (i, e) in nmes(&faces, key).into_iter().enumerate() {
        eprintln!("{key} face {i}: NME {e:.5}");
        assert!(e <= bound, "{key} face {i}: NME {e}");
    }
}

fn check(img: &AnyImage, key: &str) {
    check_within(img, key, 0.01);
}

fn rgb_u8(img: AnyImage) -> Image<u8> {
    match img {
        AnyImage::U8(i) if i.channels == 3 => i,
        _ => panic!("expected 8-bit RGB"),
    }
}

#[test]
fn landmarks_astronaut_match_mediapipe() {
    check_within(
        &read_image(&data("astronaut.png")).unwrap(),
        "astronaut.png",
        1e-3,
    );
}

#[test]
fn landmarks_grace_hopper_match_mediapipe() {
    check(
        &read_image(&data("grace_hopper.jpg")).unwrap(),
        "grace_hopper.jpg",
    );
}

#[test]
fn landmarks_grey_photo() {
    let rgb = rgb_u8(read_image(&data("grace_hopper.jpg")).unwrap());
    let mut grey = Image::<u8>::new(rgb.width, rgb.height, 1);
    for (g, p) in grey.data.iter_mut().zip(rgb.data.chunks_exact(3)) {
        let [r, gr, b] = [p[0], p[1], p[2]].map(u32::from);
        *g = ((299 * r + 587 * gr + 114 * b + 500) / 1000) as u8;
    }
    check(&AnyImage::U8(grey), "grace_hopper.jpg:grey");
}

#[test]
fn landmarks_rgba_and_16_bit() {
    let rgb = rgb_u8(read_image(&data("astronaut.png")).unwrap());
    check(&AnyImage::U8(rgb.with_alpha()), "astronaut.png");
    let wide = Image {
        width: rgb.width,
        height: rgb.height,
        channels: 3,
        data: rgb.data.iter().map(|&v| u16::from(v) * 257).collect(),
    };
    check(&AnyImage::U16(wide), "astronaut.png");
}

#[test]
fn landmarks_two_faces_largest_first() {
    let img = read_image(&data("two_faces.png")).unwrap();
    let faces = shared().unwrap().detect(&img).unwrap();
    assert_eq!(faces.len(), 2);
    assert!(faces[0].area() >= faces[1].area());
    // One face in each half.
    let mut halves: Vec<bool> = faces.iter().map(|f| centre(&f.points).x < 240.0).collect();
    halves.sort();
    assert_eq!(halves, [false, true]);
    for (i, e) in nmes(&faces, "two_faces.png").into_iter().enumerate() {
        eprintln!("two_faces.png face {i}: NME {e:.5}");
        assert!(e <= 0.01, "face {i}: NME {e}");
    }
}

#[test]
fn landmarks_detections_match_mediapipe() {
    let refs = reference();
    for key in ["astronaut.png", "grace_hopper.jpg", "two_faces.png"] {
        let img = read_image(&data(key)).unwrap();
        let dets = shared().unwrap().detect_faces(&img).unwrap();
        let want = refs[key]["short_range"].as_array().unwrap();
        assert_eq!(dets.len(), want.len(), "{key}");
        for w in want {
            let b: Vec<f64> = w["box"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect();
            let d = dets
                .iter()
                .min_by(|p, q| {
                    (p.bbox[0] - b[0])
                        .abs()
                        .total_cmp(&(q.bbox[0] - b[0]).abs())
                })
                .unwrap();
            let side = b[2] - b[0];
            for i in 0..4 {
                assert!(
                    (d.bbox[i] - b[i]).abs() < 0.01 * side,
                    "{key}: box {:?} vs {b:?}",
                    d.bbox
                );
            }
            assert!(
                (f64::from(d.score) - w["score"].as_f64().unwrap()).abs() < 0.01,
                "{key}: score"
            );
        }
    }
}

#[test]
fn landmarks_full_range_detector_finds_both_faces() {
    let lm = FaceLandmarker::with_options(LandmarkOptions {
        detector: DetectorModel::FullRange,
        ..LandmarkOptions::default()
    })
    .unwrap();
    let img = read_image(&data("two_faces.png")).unwrap();
    let dets = lm.detect_faces(&img).unwrap();
    let want = reference()["two_faces.png"]["full_range"]
        .as_array()
        .unwrap()
        .len();
    assert_eq!(dets.len(), want);
    assert_eq!(lm.detect(&img).unwrap().len(), 2);
}

#[test]
fn landmarks_recrop_stays_close() {
    let lm = FaceLandmarker::with_options(LandmarkOptions {
        recrop: true,
        ..LandmarkOptions::default()
    })
    .unwrap();
    let img = read_image(&data("astronaut.png")).unwrap();
    let faces = lm.detect(&img).unwrap();
    let e = nmes(&faces, "astronaut.png")[0];
    eprintln!("astronaut.png with recrop: NME {e:.5}");
    assert!(e < 0.03, "NME {e}");
}

#[test]
fn landmarks_none_in_a_flat_image_and_too_small() {
    let mut flat = Image::<u8>::new(256, 200, 3);
    flat.data.fill(128);
    let flat = AnyImage::U8(flat);
    assert!(face_landmarks(&flat).unwrap().is_empty());
    assert_eq!(
        shared().unwrap().largest_face(&flat).unwrap_err(),
        LandmarkError::NoFace
    );
    let tiny = AnyImage::U8(Image::<u8>::new(20, 100, 3));
    assert!(matches!(
        detect_faces(&tiny).unwrap_err(),
        LandmarkError::TooSmall { width: 20, .. }
    ));
}

#[test]
fn landmarks_ibug68_scheme() {
    let img = read_image(&data("astronaut.png")).unwrap();
    let face = shared().unwrap().largest_face(&img).unwrap();
    let p = face.points_in(Scheme::Ibug68);
    assert_eq!(p.len(), 68);
    assert_eq!(p[36], face.points[33]);
    // Jaw runs from the image's left to its right; the chin is lowest.
    assert!(p[0].x < p[8].x && p[8].x < p[16].x);
    assert!(p[8].y > p[30].y && p[30].y > p[27].y);
    let [r, l] = face.eye_centres();
    assert!(r.x < l.x);
}

#[test]
fn rgb8_conversions() {
    let img = AnyImage::U16(Image {
        width: 2,
        height: 1,
        channels: 2,
        data: vec![65535, 0, 257 * 3 + 128, 65535],
    });
    let rgb = Rgb8::from_image(&img);
    assert_eq!(rgb.data, [255, 255, 255, 3, 3, 3]);
}
