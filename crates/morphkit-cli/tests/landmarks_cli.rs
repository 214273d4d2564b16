//! `morphkit landmarks` on the public-domain test portraits of the library
//! (`crates/morphkit/tests/data/landmarks/`): JSON, .pts and .csv outputs, several faces,
//! the overlay, and bad input (no face, corrupt and too-small images).

mod common;

use common::{assert_input_error, morphkit, scratch, stderr};
use std::path::{Path, PathBuf};

fn photo(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../morphkit/tests/data/landmarks")
        .join(name)
}

fn ok(o: &std::process::Output) {
    assert!(o.status.success(), "stderr: {}", stderr(o));
}

fn read_json(p: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

#[test]
fn json_of_one_face_with_overlay() {
    let dir = scratch("landmarks-json");
    let img = photo("astronaut.png");
    let o = morphkit(
        &[
            "landmarks",
            img.to_str().unwrap(),
            "-o",
            "a.json",
            "--overlay",
            "a.png",
        ],
        &dir,
    );
    ok(&o);
    let v = read_json(&dir.join("a.json"));
    assert_eq!(v["width"], 512);
    assert_eq!(v["height"], 512);
    assert_eq!(v["scheme"], "mediapipe468");
    assert_eq!(v["image"], img.to_str().unwrap());
    let faces = v["faces"].as_array().unwrap();
    assert_eq!(faces.len(), 1);
    assert_eq!(faces[0]["points"].as_array().unwrap().len(), 468);
    let score = faces[0]["score"].as_f64().unwrap();
    assert!(score > 0.5 && score <= 1.0);
    let b: Vec<f64> = faces[0]["box"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert!(b[0] < b[2] && b[1] < b[3] && b[0] > 100.0 && b[2] < 400.0);
    assert!(std::fs::metadata(dir.join("a.png")).unwrap().len() > 1000);
}

#[test]
fn all_faces_largest_first_and_ibug68() {
    let dir = scratch("landmarks-all");
    let img = photo("two_faces.png");
    let o = morphkit(
        &[
            "landmarks",
            img.to_str().unwrap(),
            "--all-faces",
            "--scheme",
            "ibug68",
            "-o",
            "two.json",
        ],
        &dir,
    );
    ok(&o);
    let v = read_json(&dir.join("two.json"));
    assert_eq!(v["scheme"], "ibug68");
    let faces = v["faces"].as_array().unwrap();
    assert_eq!(faces.len(), 2);
    let area = |f: &serde_json::Value| {
        let b: Vec<f64> = f["box"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        (b[2] - b[0]) * (b[3] - b[1])
    };
    assert!(area(&faces[0]) >= area(&faces[1]));
    assert_eq!(faces[1]["points"].as_array().unwrap().len(), 68);
    // Without --all-faces: the largest only.
    let o = morphkit(
        &["landmarks", img.to_str().unwrap(), "-o", "one.json"],
        &dir,
    );
    ok(&o);
    let one = read_json(&dir.join("one.json"));
    assert_eq!(one["faces"].as_array().unwrap().len(), 1);
    assert_eq!(one["faces"][0]["box"], faces[0]["box"]);
}

#[test]
fn pts_and_csv_hold_the_largest_face() {
    let dir = scratch("landmarks-pts");
    let img = photo("grace_hopper.jpg");
    let i = img.to_str().unwrap();
    ok(&morphkit(
        &["landmarks", i, "--scheme", "ibug68", "-o", "g.pts"],
        &dir,
    ));
    let pts = morphkit::points::read_points(&dir.join("g.pts")).unwrap();
    assert_eq!(pts.len(), 68);
    ok(&morphkit(&["landmarks", i, "-o", "g.csv"], &dir));
    let csv = morphkit::points::read_points(&dir.join("g.csv")).unwrap();
    assert_eq!(csv.len(), 468);
    // The same mesh: iBUG point 36 is mesh point 33.
    assert!((pts[36].x - csv[33].x).abs() < 1e-6 && (pts[36].y - csv[33].y).abs() < 1e-6);
}

#[test]
fn bad_input_exits_2_and_writes_nothing() {
    let dir = scratch("landmarks-bad");
    // A flat grey image: no face.
    let grey = morphkit::raster::image::Image::<u8> {
        width: 200,
        height: 160,
        channels: 3,
        data: vec![128; 200 * 160 * 3],
    };
    let flat = morphkit::raster::image::AnyImage::U8(grey);
    let bytes = morphkit::raster::io::encode_image(&flat, Path::new("flat.png")).unwrap();
    std::fs::write(dir.join("flat.png"), bytes).unwrap();
    let o = morphkit(&["landmarks", "flat.png", "-o", "f.json"], &dir);
    assert_input_error(&o, "no face found in flat.png");
    assert!(!dir.join("f.json").exists());

    std::fs::write(
        dir.join("corrupt.jpg"),
        b"\xff\xd8\xff\xe0 not really a jpeg",
    )
    .unwrap();
    let o = morphkit(&["landmarks", "corrupt.jpg", "-o", "c.json"], &dir);
    assert_input_error(&o, "corrupt.jpg");
    assert!(!dir.join("c.json").exists());

    let tiny =
        morphkit::raster::image::AnyImage::U8(morphkit::raster::image::Image::new(16, 16, 3));
    let bytes = morphkit::raster::io::encode_image(&tiny, Path::new("tiny.png")).unwrap();
    std::fs::write(dir.join("tiny.png"), bytes).unwrap();
    let o = morphkit(&["landmarks", "tiny.png", "-o", "t.json"], &dir);
    assert_input_error(&o, "at least 32×32");

    let img = photo("astronaut.png");
    let o = morphkit(&["landmarks", img.to_str().unwrap(), "-o", "x.svg"], &dir);
    assert_input_error(&o, "expected .json, .pts, .csv or .txt");
    let o = morphkit(
        &[
            "landmarks",
            img.to_str().unwrap(),
            "--all-faces",
            "-o",
            "x.pts",
        ],
        &dir,
    );
    assert_input_error(&o, "--all-faces needs a .json output");
    let o = morphkit(
        &[
            "landmarks",
            img.to_str().unwrap(),
            "-o",
            "x.json",
            "--overlay",
            img.to_str().unwrap(),
        ],
        &dir,
    );
    assert_input_error(&o, "is the input file");
    assert!(!dir.join("x.json").exists());
}
