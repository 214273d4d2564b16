//! `morphkit face import-bfm` on files in the Basel Face Model layout that the test writes
//! (with the library's HDF5 writer, pure Rust) and on the fixture h5py wrote
//! (`crates/morphkit/tests/data`), then `face info` and `face sample` on the imported
//! model, and bad input. Part of the default build: no feature or C library needed.

mod common;

use common::{assert_input_error, morphkit, scratch, stderr, stdout};
use morphkit::face::bfm::{bfm_layout, write_bfm_layout, write_h5, BfmGroup};
use morphkit::face::model_file::read_model;
use morphkit::face::Coefficients;
use morphkit::mesh::read_mesh;
use std::path::Path;

fn ok(o: &std::process::Output) -> String {
    assert!(o.status.success(), "stderr: {}", stderr(o));
    stdout(o)
}

/// 4 vertices (a square split in two triangles); every basis column a coordinate axis,
/// so the faces are easy to write down: column j of a group is the unit vector e_{first + j}.
fn group(first: usize, variance: &[f32], mean: [f32; 12], cells: bool) -> BfmGroup {
    let k = variance.len();
    let mut basis = vec![0.0; 12 * k];
    for j in 0..k {
        basis[(first + j) * k + j] = 1.0;
    }
    BfmGroup {
        mean: mean.to_vec(),
        basis,
        variance: variance.to_vec(),
        points: (0..12).map(|i| mean[3 * (i % 4) + i / 4]).collect(),
        cells: if cells {
            vec![0, 0, 1, 2, 2, 3] // rows: first, second, third corners of (0,1,2), (0,2,3)
        } else {
            Vec::new()
        },
    }
}

const SHAPE_MEAN: [f32; 12] = [0., 0., 0., 10., 0., 0., 10., 10., 0., 0., 10., 0.];

fn groups() -> [(&'static str, BfmGroup); 3] {
    [
        ("shape", group(0, &[4.0, 1.0], SHAPE_MEAN, true)),
        ("color", group(3, &[0.01], [0.5; 12], false)),
        (
            "expression",
            group(
                6,
                &[0.25],
                [0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                false,
            ),
        ),
    ]
}

fn write(path: &Path, groups: &[(&str, BfmGroup)]) {
    let refs: Vec<(&str, &BfmGroup)> = groups.iter().map(|(n, g)| (*n, g)).collect();
    write_bfm_layout(path, &refs).unwrap();
}

#[test]
fn import_then_info_and_sample() {
    let dir = scratch("bfm-import");
    write(&dir.join("bfm.h5"), &groups());
    let out = ok(&morphkit(
        &[
            "face",
            "import-bfm",
            "bfm.h5",
            "--units",
            "cm",
            "-o",
            "bfm.safetensors",
        ],
        &dir,
    ));
    assert!(
        out.contains("wrote bfm.safetensors") && out.contains("expression 1 components"),
        "{out}"
    );
    let info = ok(&morphkit(&["face", "info", "bfm.safetensors"], &dir));
    for want in [
        "vertices      4",
        "triangles     2",
        "units         cm",
        "shape      2 components, σ₁ = 0.2000",
        "Basel Face Model bfm.h5",
    ] {
        assert!(info.contains(want), "{want:?} not in {info}");
    }
    let m = read_model(&dir.join("bfm.safetensors")).unwrap();
    assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
    assert!(m.has_expression());

    ok(&morphkit(
        &[
            "face",
            "sample",
            "bfm.safetensors",
            "--seed",
            "5",
            "--save-coeffs",
            "c.json",
            "-o",
            "face.ply",
        ],
        &dir,
    ));
    let c = Coefficients::from_json(
        &std::fs::read_to_string(dir.join("c.json")).unwrap(),
        "c.json",
    )
    .unwrap();
    assert_eq!(
        (c.shape.len(), c.color.len(), c.expression.len()),
        (2, 1, 1)
    );
    assert!(c.expression[0] != 0.0);
    let face = read_mesh(&dir.join("face.ply")).unwrap();
    // In cm: vertex 0 = (0, 0, 0) + α₀·0.2·x̂ + α₁·0.1·ŷ + expression mean 0.1·ẑ + γ·0.05·ẑ
    // (expression column 0 is coordinate 6: vertex 2's x).
    let p0 = face.positions[0];
    assert!((p0[0] - 0.2 * c.shape[0]).abs() < 1e-5, "{p0:?} {c:?}");
    assert!((p0[1] - 0.1 * c.shape[1]).abs() < 1e-5);
    assert!((p0[2] - 0.1).abs() < 1e-5);
    assert!((face.positions[2][0] - (1.0 + 0.05 * c.expression[0])).abs() < 1e-5);
    // Colour column 0 is channel 3: vertex 1's red.
    let red = 0.5 + 0.1 * c.color[0];
    assert!((face.colors[1][0] as f64 - red.clamp(0.0, 1.0)).abs() < 2e-3);
}

/// The file h5py wrote (see `make_bfm_fixture.py` there): 5 vertices, 3 triangles, f32 and
/// f64 datasets, gzip-compressed chunks.
#[test]
fn import_the_h5py_fixture() {
    let dir = scratch("bfm-fixture");
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../morphkit/tests/data/bfm_fixture.h5")
        .canonicalize()
        .unwrap();
    let out = ok(&morphkit(
        &[
            "face",
            "import-bfm",
            fixture.to_str().unwrap(),
            "-o",
            "fixture.safetensors",
        ],
        &dir,
    ));
    assert!(out.contains("expression 2 components"), "{out}");
    let info = ok(&morphkit(&["face", "info", "fixture.safetensors"], &dir));
    for want in [
        "vertices      5",
        "triangles     3",
        "units         mm",
        "shape      3 components, σ₁ = 3.0000",
        "Basel Face Model bfm_fixture.h5",
    ] {
        assert!(info.contains(want), "{want:?} not in {info}");
    }
}

#[test]
fn bad_bfm_files_exit_2_with_the_dataset_named() {
    let dir = scratch("bfm-bad");
    std::fs::write(dir.join("text.h5"), "not hdf5\n").unwrap();
    let o = morphkit(
        &["face", "import-bfm", "text.h5", "-o", "m.safetensors"],
        &dir,
    );
    assert_input_error(&o, "text.h5: not an HDF5 file");

    let g = groups();
    let refs: Vec<(&str, &BfmGroup)> = g.iter().map(|(n, g)| (*n, g)).collect();
    let mut layout = bfm_layout(&refs);
    layout.retain(|d| d.path != "shape/model/mean");
    write_h5(&dir.join("no_mean.h5"), &layout).unwrap();
    let o = morphkit(
        &["face", "import-bfm", "no_mean.h5", "-o", "m.safetensors"],
        &dir,
    );
    assert_input_error(&o, "no_mean.h5: dataset shape/model/mean is missing");

    let mut g = groups();
    g[0].1.basis.truncate(11 * 2); // [11, 2] instead of [12, 2]
    write(&dir.join("short.h5"), &g);
    let o = morphkit(
        &["face", "import-bfm", "short.h5", "-o", "m.safetensors"],
        &dir,
    );
    assert_input_error(
        &o,
        "dataset shape/model/pcaBasis: shape [11, 2], expected [12, 2]",
    );

    let o = morphkit(&["face", "import-bfm", "short.h5", "-o", "short.h5"], &dir);
    assert_eq!(o.status.code(), Some(2));
    assert!(!dir.join("m.safetensors").exists());
}
