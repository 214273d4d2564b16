//! `morphkit face` on real files: a small synthetic population through synth, build, info,
//! sample, project, attribute and edit, and bad input.

mod common;

use common::{assert_input_error, morphkit, scratch, stderr, stdout};
use morphkit::face::model_file::read_model;
use morphkit::face::Coefficients;
use morphkit::mesh::read_mesh;
use morphkit::raster::io::read_image;
use morphkit::raster::AnyImage;
use std::path::Path;

fn ok(o: &std::process::Output) -> String {
    assert!(o.status.success(), "stderr: {}", stderr(o));
    stdout(o)
}

/// 20 faces at 2 subdivision levels (7k vertices) and a model of them.
fn population(dir: &Path) {
    ok(&morphkit(
        &[
            "face",
            "synth",
            "--count",
            "20",
            "--seed",
            "1",
            "--subdivisions",
            "2",
            "-o",
            "faces",
        ],
        dir,
    ));
    ok(&morphkit(
        &["face", "build", "faces", "-o", "model.safetensors"],
        dir,
    ));
}

#[test]
fn synth_build_info_sample_project() {
    let dir = scratch("face-flow");
    population(&dir);
    let labels = std::fs::read_to_string(dir.join("faces/labels.csv")).unwrap();
    assert!(labels.starts_with("file,weight,masculinity,smile\nface_0000.ply,"));
    assert_eq!(labels.lines().count(), 21);
    let f0 = read_mesh(&dir.join("faces/face_0000.ply")).unwrap();
    assert_eq!(f0.colors.len(), f0.positions.len());
    // Deterministic: the same seed writes the same bytes.
    ok(&morphkit(
        &[
            "face",
            "synth",
            "--count",
            "2",
            "--seed",
            "1",
            "--subdivisions",
            "2",
            "-o",
            "again",
        ],
        &dir,
    ));
    assert_eq!(
        std::fs::read(dir.join("again/face_0001.ply")).unwrap(),
        std::fs::read(dir.join("faces/face_0001.ply")).unwrap()
    );

    let model = read_model(&dir.join("model.safetensors")).unwrap();
    assert_eq!(model.shape.num_components(), 19);
    assert_eq!(model.landmarks.len(), 468);
    let info = ok(&morphkit(
        &["face", "info", "model.safetensors", "--plot", "v.svg"],
        &dir,
    ));
    assert!(
        info.contains("vertices") && info.contains("19 components"),
        "{info}"
    );
    assert!(std::fs::read_to_string(dir.join("v.svg"))
        .unwrap()
        .contains("<polyline"));

    ok(&morphkit(
        &[
            "face",
            "sample",
            "model.safetensors",
            "--seed",
            "4",
            "--save-coeffs",
            "c.json",
            "-o",
            "s.ply",
        ],
        &dir,
    ));
    let c = Coefficients::from_json(
        &std::fs::read_to_string(dir.join("c.json")).unwrap(),
        "c.json",
    )
    .unwrap();
    assert_eq!(c.shape.len(), 19);
    // The saved coefficients give the same face again.
    ok(&morphkit(
        &[
            "face",
            "sample",
            "model.safetensors",
            "--coeffs",
            "c.json",
            "-o",
            "s2.ply",
        ],
        &dir,
    ));
    assert_eq!(
        std::fs::read(dir.join("s.ply")).unwrap(),
        std::fs::read(dir.join("s2.ply")).unwrap()
    );

    let out = ok(&morphkit(
        &[
            "face",
            "project",
            "model.safetensors",
            "faces/face_0003.ply",
            "--save-coeffs",
            "c3.json",
            "-o",
            "r3.ply",
        ],
        &dir,
    ));
    assert!(out.contains("rms vertex distance"), "{out}");
    let orig = read_mesh(&dir.join("faces/face_0003.ply")).unwrap();
    let rec = read_mesh(&dir.join("r3.ply")).unwrap();
    let err = orig
        .positions
        .iter()
        .zip(&rec.positions)
        .map(|(a, b)| (0..3).map(|k| (a[k] - b[k]).abs()).fold(0.0, f64::max))
        .fold(0.0, f64::max);
    assert!(err < 1e-3, "{err}");
    // Without alignment, projecting a sampled face finds its shape coefficients exactly. (With it,
    // the face is first fitted to the alignment reference by a similarity, which absorbs a
    // little of it.)
    ok(&morphkit(
        &[
            "face",
            "build",
            "faces",
            "--no-align",
            "-o",
            "plain.safetensors",
        ],
        &dir,
    ));
    ok(&morphkit(
        &[
            "face",
            "sample",
            "plain.safetensors",
            "--seed",
            "4",
            "--sigma",
            "0.2",
            "--save-coeffs",
            "cp.json",
            "-o",
            "sp.ply",
        ],
        &dir,
    ));
    ok(&morphkit(
        &[
            "face",
            "project",
            "plain.safetensors",
            "sp.ply",
            "--save-coeffs",
            "cs.json",
        ],
        &dir,
    ));
    let read = |f: &str| {
        Coefficients::from_json(&std::fs::read_to_string(dir.join(f)).unwrap(), f).unwrap()
    };
    let (c, back) = (read("cp.json"), read("cs.json"));
    for (a, b) in back.shape.iter().zip(&c.shape) {
        assert!((a - b).abs() < 1e-4, "{a} {b}");
    }
    // Colours are clamped to [0, 1] in the face (the eyes' whites and pupils are near the
    // limits), so theirs come back only roughly.
    let miss: f64 = back
        .color
        .iter()
        .zip(&c.color)
        .map(|(a, b)| (a - b).abs())
        .sum::<f64>()
        / c.color.len() as f64;
    assert!(miss < 0.05, "{miss}");
}

#[test]
fn render_a_face_of_the_model() {
    let dir = scratch("face-render");
    population(&dir);
    let out = ok(&morphkit(
        &[
            "face",
            "render",
            "model.safetensors",
            "--size",
            "96x128",
            "--yaw",
            "20",
            "--shadows",
            "--background",
            "transparent",
            "-o",
            "mean.png",
        ],
        &dir,
    ));
    assert!(out.contains("rendered"), "{out}");
    let AnyImage::U8(img) = read_image(&dir.join("mean.png")).unwrap() else {
        panic!("8-bit")
    };
    assert_eq!((img.width, img.height, img.channels), (96, 128, 4));
    // The face covers the middle and not the corner; its skin is not grey.
    let centre = img.pixel(48, 64);
    assert_eq!(centre[3], 255);
    assert!(
        centre[0] > centre[2],
        "skin is warmer than blue: {centre:?}"
    );
    assert_eq!(img.pixel(0, 0)[3], 0);
    assert_input_error(
        &morphkit(
            &[
                "face",
                "render",
                "model.safetensors",
                "--size",
                "0x5",
                "-o",
                "x.png",
            ],
            &dir,
        ),
        "--size 0x5",
    );
    assert!(!dir.join("x.png").exists());
}

#[test]
fn attribute_and_edit() {
    let dir = scratch("face-attr");
    population(&dir);
    ok(&morphkit(
        &[
            "face",
            "attribute",
            "model.safetensors",
            "--faces",
            "faces",
            "--labels",
            "faces/labels.csv",
            "--column",
            "smile",
            "-o",
            "smile.json",
        ],
        &dir,
    ));
    ok(&morphkit(
        &[
            "face",
            "edit",
            "model.safetensors",
            "--attribute",
            "smile.json",
            "--amount",
            "1.5",
            "--save-coeffs",
            "e.json",
            "-o",
            "smile.ply",
        ],
        &dir,
    ));
    ok(&morphkit(
        &[
            "face",
            "edit",
            "model.safetensors",
            "--attribute",
            "smile.json",
            "--amount",
            "-1.5",
            "-o",
            "frown.ply",
        ],
        &dir,
    ));
    let up = read_mesh(&dir.join("smile.ply")).unwrap();
    let down = read_mesh(&dir.join("frown.ply")).unwrap();
    // Landmark 61 is a mouth corner: a smile lifts it (y up).
    assert!(
        up.positions[61][1] > down.positions[61][1],
        "{:?} {:?}",
        up.positions[61],
        down.positions[61]
    );
    let e = morphkit(
        &[
            "face",
            "attribute",
            "model.safetensors",
            "--faces",
            "faces",
            "--labels",
            "faces/labels.csv",
            "--column",
            "age",
            "-o",
            "a.json",
        ],
        &dir,
    );
    assert_input_error(&e, "no column \"age\"");
    assert_input_error(&e, "weight, masculinity, smile");
    // Without --faces the labels file's folder holds the faces: the same direction.
    ok(&morphkit(
        &[
            "face",
            "attribute",
            "model.safetensors",
            "--labels",
            "faces/labels.csv",
            "--column",
            "smile",
            "-o",
            "smile2.json",
        ],
        &dir,
    ));
    assert_eq!(
        std::fs::read(dir.join("smile.json")).unwrap(),
        std::fs::read(dir.join("smile2.json")).unwrap()
    );
    // A labels file elsewhere, without --faces, names faces that are not beside it.
    std::fs::copy(dir.join("faces/labels.csv"), dir.join("labels.csv")).unwrap();
    let e = morphkit(
        &[
            "face",
            "attribute",
            "model.safetensors",
            "--labels",
            "labels.csv",
            "--column",
            "smile",
            "-o",
            "smile3.json",
        ],
        &dir,
    );
    assert_input_error(&e, "labels.csv: face");
    assert_input_error(&e, "is listed but");
}

#[test]
fn bad_input() {
    let dir = scratch("face-bad");
    ok(&morphkit(
        &[
            "face",
            "synth",
            "--count",
            "3",
            "--subdivisions",
            "1",
            "-o",
            "a",
        ],
        &dir,
    ));
    ok(&morphkit(
        &[
            "face",
            "synth",
            "--count",
            "1",
            "--subdivisions",
            "2",
            "-o",
            "b",
        ],
        &dir,
    ));
    // A mesh of another resolution among the inputs.
    let o = morphkit(
        &[
            "face",
            "build",
            "a/face_0000.ply",
            "a/face_0001.ply",
            "b/face_0000.ply",
            "-o",
            "m.safetensors",
        ],
        &dir,
    );
    assert_input_error(&o, "b/face_0000.ply: 7");
    assert_input_error(&o, "vertices, but a/face_0000.ply has");
    ok(&morphkit(
        &[
            "face",
            "build",
            "a",
            "--no-align",
            "--components",
            "1",
            "-o",
            "m.safetensors",
        ],
        &dir,
    ));
    assert_input_error(
        &morphkit(
            &[
                "face",
                "build",
                "a",
                "--components",
                "5",
                "-o",
                "m2.safetensors",
            ],
            &dir,
        ),
        "5 components requested",
    );
    // Truncated and corrupt model files.
    let bytes = std::fs::read(dir.join("m.safetensors")).unwrap();
    std::fs::write(dir.join("cut.safetensors"), &bytes[..bytes.len() / 2]).unwrap();
    assert_input_error(
        &morphkit(&["face", "info", "cut.safetensors"], &dir),
        "cut.safetensors: tensor",
    );
    std::fs::write(dir.join("junk.safetensors"), b"not a model at all").unwrap();
    assert_input_error(
        &morphkit(&["face", "info", "junk.safetensors"], &dir),
        "junk.safetensors: header length",
    );
    // A face of the wrong resolution, bad coefficients, an output over an input.
    assert_input_error(
        &morphkit(
            &[
                "face",
                "project",
                "m.safetensors",
                "b/face_0000.ply",
                "--save-coeffs",
                "c.json",
            ],
            &dir,
        ),
        "b/face_0000.ply: 7",
    );
    std::fs::write(dir.join("c.json"), "{\"shape\": [1, 2, 3]}").unwrap();
    assert_input_error(
        &morphkit(
            &[
                "face",
                "sample",
                "m.safetensors",
                "--coeffs",
                "c.json",
                "-o",
                "s.ply",
            ],
            &dir,
        ),
        "3 shape coefficients, but the model has 1",
    );
    std::fs::write(dir.join("c.json"), "{\"shape\": [1, \"x\"]}").unwrap();
    assert_input_error(
        &morphkit(
            &[
                "face",
                "sample",
                "m.safetensors",
                "--coeffs",
                "c.json",
                "-o",
                "s.ply",
            ],
            &dir,
        ),
        "c.json: \"shape\"[1]",
    );
    assert_input_error(
        &morphkit(
            &["face", "sample", "m.safetensors", "-o", "m.safetensors"],
            &dir,
        ),
        "is the input file",
    );
}

/// Without any feature: the import is part of the default build (pure-Rust HDF5); the
/// Basel Face Model files themselves are tested in bfm_cli.rs.
#[test]
fn import_bfm_is_in_the_default_build() {
    let dir = scratch("face-bfm-default");
    std::fs::write(dir.join("m.h5"), "x").unwrap();
    let o = morphkit(&["face", "import-bfm", "m.h5", "-o", "m.safetensors"], &dir);
    assert_input_error(&o, "m.h5: not an HDF5 file");
    assert!(!stderr(&o).contains("--features bfm"), "{}", stderr(&o));
}

#[test]
fn face_outputs_are_checked_first_and_stale_faces_go() {
    let dir = scratch("face_outputs");
    // A bigger population, then a smaller one in the same folder: no face of the first stays.
    ok(&morphkit(
        &[
            "face",
            "synth",
            "--count",
            "4",
            "--subdivisions",
            "0",
            "-o",
            "pop/",
        ],
        &dir,
    ));
    let out = ok(&morphkit(
        &[
            "face",
            "synth",
            "--count",
            "2",
            "--subdivisions",
            "0",
            "-o",
            "pop/",
        ],
        &dir,
    ));
    assert!(out.contains("removed 2 faces"), "{out}");
    let mut names: Vec<String> = std::fs::read_dir(dir.join("pop"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["face_0000.ply", "face_0001.ply", "labels.csv"]);
    // A file where the folder should be, and outputs in a folder that does not exist: exit 2
    // before any work.
    std::fs::write(dir.join("file"), "x").unwrap();
    assert_input_error(
        &morphkit(&["face", "synth", "--count", "1", "-o", "file/"], &dir),
        "file",
    );
    ok(&morphkit(
        &["face", "build", "pop/", "-o", "m.safetensors"],
        &dir,
    ));
    for args in [
        vec!["face", "build", "pop/", "-o", "missing/m.safetensors"],
        vec!["face", "sample", "m.safetensors", "-o", "missing/f.ply"],
        vec!["face", "render", "m.safetensors", "-o", "missing/f.png"],
    ] {
        let o = morphkit(&args, &dir);
        assert_input_error(&o, "does not exist");
        assert!(!dir.join("missing").exists());
    }
}
