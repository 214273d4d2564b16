//! Tests of the Basel Face Model import.

use super::*;
use crate::face::model_file::{encode_model, parse_model};
use crate::face::Coefficients;
use crate::random::Rng;
use std::path::PathBuf;

const N: usize = 5; // vertices
const D: usize = 3 * N;

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("morphkit-bfm-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// k orthonormal vectors of dimension D (Gram–Schmidt of normal random vectors).
fn orthonormal(k: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = Rng::new(seed);
    let mut out: Vec<Vec<f64>> = Vec::new();
    while out.len() < k {
        let mut v: Vec<f64> = (0..D).map(|_| rng.normal()).collect();
        for u in &out {
            let dot: f64 = v.iter().zip(u).map(|(a, b)| a * b).sum();
            v.iter_mut().zip(u).for_each(|(a, b)| *a -= dot * b);
        }
        let norm = v.iter().map(|a| a * a).sum::<f64>().sqrt();
        out.push(v.into_iter().map(|a| a / norm).collect());
    }
    out
}

/// A model in the file's terms: mean, unit eigenvectors, eigenvalues.
struct Known {
    mean: Vec<f64>,
    u: Vec<Vec<f64>>,
    variance: Vec<f64>,
}

impl Known {
    fn new(seed: u64, variance: &[f64], offset: f64) -> Known {
        let mut rng = Rng::new(seed + 100);
        Known {
            mean: (0..D).map(|_| offset + rng.normal()).collect(),
            u: orthonormal(variance.len(), seed),
            variance: variance.to_vec(),
        }
    }

    /// mean + Σ cⱼ √λⱼ uⱼ, the BFM convention written out.
    fn face(&self, c: &[f64]) -> Vec<f64> {
        let mut s = self.mean.clone();
        for ((u, l), c) in self.u.iter().zip(&self.variance).zip(c) {
            s.iter_mut()
                .zip(u)
                .for_each(|(s, u)| *s += c * l.sqrt() * u);
        }
        s
    }

    /// The group as stored: basis [D, k] row-major, points [3, n].
    fn group(&self, cells: &[[u32; 3]]) -> BfmGroup {
        let k = self.u.len();
        BfmGroup {
            mean: self.mean.iter().map(|&v| v as f32).collect(),
            basis: (0..D * k).map(|i| self.u[i % k][i / k] as f32).collect(),
            variance: self.variance.iter().map(|&v| v as f32).collect(),
            points: (0..D)
                .map(|i| self.mean[3 * (i % N) + i / N] as f32)
                .collect(),
            cells: (0..3 * cells.len())
                .map(|i| cells[i % cells.len()][i / cells.len()])
                .collect(),
        }
    }
}

const TRIANGLES: [[u32; 3]; 3] = [[0, 1, 2], [0, 2, 3], [3, 2, 4]];

fn known() -> (Known, Known, Known) {
    (
        Known::new(1, &[9.0, 4.0, 1.0], 50.0),
        Known::new(2, &[0.04, 0.0025], 0.5),
        Known::new(3, &[0.25, 0.04], 0.0),
    )
}

fn write(name: &str, shape: &BfmGroup, color: &BfmGroup, expr: Option<&BfmGroup>) -> PathBuf {
    let path = dir().join(name);
    let mut groups = vec![("shape", shape), ("color", color)];
    groups.extend(expr.map(|e| ("expression", e)));
    write_bfm_layout(&path, &groups).unwrap();
    path
}

/// The datasets of the standard file (shape, color and expression of [`known`]).
fn standard_layout() -> Vec<H5Dataset> {
    let (s, c, e) = known();
    let (s, c, e) = (s.group(&TRIANGLES), c.group(&[]), e.group(&[]));
    bfm_layout(&[("shape", &s), ("color", &c), ("expression", &e)])
}

fn standard(name: &str) -> PathBuf {
    write_datasets(name, &standard_layout())
}

fn write_datasets(name: &str, datasets: &[H5Dataset]) -> PathBuf {
    let path = dir().join(name);
    write_h5(&path, datasets).unwrap();
    path
}

fn find<'a>(datasets: &'a mut [H5Dataset], path: &str) -> &'a mut H5Dataset {
    datasets.iter_mut().find(|d| d.path == path).unwrap()
}

fn without(datasets: &[H5Dataset], prefix: &str) -> Vec<H5Dataset> {
    datasets
        .iter()
        .filter(|d| !d.path.starts_with(prefix))
        .cloned()
        .collect()
}

fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(a, b)| (a - b).abs() <= tol)
}

#[test]
fn the_imported_model_reproduces_the_known_faces() {
    let (s, c, e) = known();
    let path = standard("known.h5");
    let (alpha, beta, gamma) = (vec![1.0, -0.5, 2.0], vec![0.3, 1.0], vec![0.7, -1.0]);
    // S = μ_shape + μ_expression + Σ αᵢ√λᵢuᵢ + Σ γⱼ√λⱼeⱼ, in mm.
    let want: Vec<f64> = s
        .face(&alpha)
        .iter()
        .zip(e.face(&gamma))
        .map(|(a, b)| a + b)
        .collect();
    let want_color = c.face(&beta);
    for (units, scale) in [("mm", 1.0), ("cm", 0.1)] {
        let m = import_bfm(&path, units).unwrap();
        assert_eq!(m.units, units);
        assert_eq!(m.num_vertices(), N);
        assert_eq!(m.triangles, TRIANGLES.to_vec());
        assert_eq!(m.shape.num_components(), 3);
        assert_eq!(m.expression.num_components(), 2);
        assert!(close(
            &m.shape.sigma,
            &[3.0 * scale, 2.0 * scale, scale],
            1e-6
        ));
        assert!(close(
            &m.expression.sigma,
            &[0.5 * scale, 0.2 * scale],
            1e-6
        ));
        assert!(close(&m.color.sigma, &[0.2, 0.05], 1e-6));
        let coeffs = Coefficients {
            shape: alpha.clone(),
            color: beta.clone(),
            expression: gamma.clone(),
        };
        let face = m.instance(&coeffs).unwrap();
        let got: Vec<f64> = face.positions.iter().flatten().map(|v| v / scale).collect();
        assert!(close(&got, &want, 1e-4), "{units}: {got:?} vs {want:?}");
        let colors: Vec<f64> = face.colors.iter().flatten().map(|&v| v as f64).collect();
        let clamped: Vec<f64> = want_color.iter().map(|v| v.clamp(0.0, 1.0)).collect();
        assert!(close(&colors, &clamped, 1e-5));
        // The mean face includes the expression mean.
        let mean: Vec<f64> = m
            .instance(&Coefficients::default())
            .unwrap()
            .positions
            .iter()
            .flatten()
            .map(|v| v / scale)
            .collect();
        let mean_want: Vec<f64> = s.mean.iter().zip(&e.mean).map(|(a, b)| a + b).collect();
        assert!(close(&mean, &mean_want, 1e-4));
        // Joint projection recovers identity and expression coefficients.
        let p = m.project(&face, 0.0).unwrap();
        assert!(
            close(&p.coefficients.shape, &alpha, 1e-3),
            "{:?}",
            p.coefficients
        );
        assert!(
            close(&p.coefficients.expression, &gamma, 1e-3),
            "{:?}",
            p.coefficients
        );
        // The model file keeps the expression basis (format version 2).
        let back = parse_model(&encode_model(&m), "m.safetensors").unwrap();
        assert_eq!(back, m);
        assert_eq!(back.instance(&coeffs).unwrap().positions, face.positions);
    }
}

#[test]
fn statismo_0_8_scaled_bases_and_unsorted_variances_are_converted() {
    let (s, c, _) = known();
    let reference = import_bfm(
        &write("plain.h5", &s.group(&TRIANGLES), &c.group(&[]), None),
        "mm",
    )
    .unwrap();
    assert!(!reference.has_expression());
    // Version 0.8: pcaBasis holds U·diag(√λ).
    let scale = |mut g: BfmGroup| {
        let k = g.variance.len();
        for (i, b) in g.basis.iter_mut().enumerate() {
            *b *= g.variance[i % k].sqrt();
        }
        g
    };
    let k = s.variance.len();
    // Version 0.9 and no version at all read as 0.9: the same basis is then not unit.
    let msg = error_of(&write(
        "v09.h5",
        &scale(s.group(&TRIANGLES)),
        &c.group(&[]),
        None,
    ));
    assert!(
        msg.contains("shape/model/pcaBasis: column 0 has norm 3.0"),
        "{msg}"
    );
    let mut v08 = bfm_layout(&[
        ("shape", &scale(s.group(&TRIANGLES))),
        ("color", &scale(c.group(&[]))),
    ]);
    find(&mut v08, "version/minorVersion").values = H5Values::I32(vec![8]);
    let m = import_bfm(&write_datasets("v08.h5", &v08), "mm").unwrap();
    assert!(close(&m.shape.sigma, &reference.shape.sigma, 1e-6));
    let diff = m
        .shape
        .basis
        .iter()
        .zip(&reference.shape.basis)
        .map(|(a, b)| (a - b).abs());
    assert!(diff.fold(0.0f32, f32::max) < 1e-5);
    // Components in increasing variance come out decreasing, with their vectors.
    let mut rev = s.group(&TRIANGLES);
    rev.variance.reverse();
    for row in rev.basis.chunks_exact_mut(k) {
        row.reverse();
    }
    let m = import_bfm(&write("rev.h5", &rev, &c.group(&[]), None), "mm").unwrap();
    assert_eq!(m.shape, reference.shape);
}

#[test]
fn chunked_gzip_compressed_datasets_are_read() {
    let reference = import_bfm(&standard("plain_expr.h5"), "mm").unwrap();
    let mut layout = standard_layout();
    let names = ["shape/model/pcaBasis", "expression/model/mean"];
    for name in names {
        let d = find(&mut layout, name);
        // Chunks that do not divide the shape: partial edge chunks too.
        d.gzip_chunks = Some(d.shape.iter().map(|&s| s.div_ceil(2)).collect());
    }
    let path = write_datasets("gzip.h5", &layout);
    let h5 = hdf5_pure::File::open(&path).unwrap();
    for name in names {
        let ds = h5.dataset(name).unwrap();
        assert!(ds.is_chunked() && ds.filters() == [1], "{name}: deflate"); // 1: deflate
    }
    let m = import_bfm(&path, "mm").unwrap();
    assert_eq!(
        (m.shape, m.expression),
        (reference.shape, reference.expression)
    );
}

#[test]
fn f64_and_integer_datasets_of_any_width_are_read() {
    let reference = import_bfm(&standard("plain_f32.h5"), "mm").unwrap();
    let mut layout = standard_layout();
    for d in &mut layout {
        d.values = match &d.values {
            H5Values::F32(v) => H5Values::F64(v.iter().map(|&x| x as f64).collect()),
            H5Values::U32(v) => H5Values::I32(v.iter().map(|&x| x as i32).collect()),
            other => other.clone(),
        };
    }
    let m = import_bfm(&write_datasets("f64.h5", &layout), "mm").unwrap();
    assert_eq!(
        (m.shape, m.color, m.expression, m.triangles),
        (
            reference.shape,
            reference.color,
            reference.expression,
            reference.triangles
        )
    );
}

/// `tests/data/bfm_fixture.h5` was written by h5py (the HDF5 C library) and
/// `bfm_fixture.json` holds what the import must make of it, both by
/// `tests/data/make_bfm_fixture.py`: a check that does not share this module's writer.
#[test]
fn the_h5py_fixture_imports_to_the_values_its_script_wrote() {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let json = std::fs::read_to_string(data.join("bfm_fixture.json")).unwrap();
    let want: serde_json::Value = serde_json::from_str(&json).unwrap();
    let floats = |v: &serde_json::Value| -> Vec<f64> {
        let flat = |v: &serde_json::Value| match v.as_array() {
            Some(a) => a.clone(),
            None => vec![v.clone()],
        };
        flat(v)
            .iter()
            .flat_map(flat)
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    // Stored as f32 or f64, read as f32: relative 1e-6 (f32 rounding) and a little.
    let near = |got: &[f64], want: &[f64], what: &str| {
        assert_eq!(got.len(), want.len(), "{what}");
        for (i, (g, w)) in got.iter().zip(want).enumerate() {
            assert!(
                (g - w).abs() <= 2e-6 * (1.0 + w.abs()),
                "{what}[{i}]: {g} vs {w}"
            );
        }
    };
    for (units, scale) in [("mm", 1.0), ("cm", 0.1)] {
        let m = import_bfm(&data.join("bfm_fixture.h5"), units).unwrap();
        assert_eq!(m.num_vertices() as u64, want["vertices"].as_u64().unwrap());
        let triangles: Vec<[u32; 3]> = serde_json::from_value(want["triangles"].clone())
            .unwrap_or_else(|_| panic!("triangles"));
        assert_eq!(m.triangles, triangles);
        for (name, pca, length) in [
            ("shape", &m.shape, scale),
            ("color", &m.color, 1.0),
            ("expression", &m.expression, scale),
        ] {
            let w = &want[name];
            let f32s = |v: &[f32], s: f64| v.iter().map(|&x| x as f64 / s).collect::<Vec<_>>();
            near(&f32s(&pca.mean, length), &floats(&w["mean"]), name);
            near(&f32s(&pca.basis, 1.0), &floats(&w["basis"]), name);
            let sigma: Vec<f64> = pca.sigma.iter().map(|s| s / length).collect();
            near(&sigma, &floats(&w["sigma"]), name);
        }
        let c = &want["coefficients"];
        let coeffs = Coefficients {
            shape: floats(&c["shape"]),
            color: floats(&c["color"]),
            expression: floats(&c["expression"]),
        };
        let face = m.instance(&coeffs).unwrap();
        let positions: Vec<f64> = face.positions.iter().flatten().map(|v| v / scale).collect();
        near(&positions, &floats(&want["face"]["positions"]), "positions");
        let colors: Vec<f64> = face.colors.iter().flatten().map(|&v| v as f64).collect();
        near(&colors, &floats(&want["face"]["colors"]), "colors");
    }
}

fn error_of(path: &Path) -> String {
    import_bfm(path, "mm").unwrap_err().to_string()
}

#[test]
fn bad_files_name_the_file_the_dataset_and_what_was_expected() {
    let (s, c, e) = known();
    let text = dir().join("not.h5");
    std::fs::write(&text, "ply\nformat ascii 1.0\n").unwrap();
    let msg = error_of(&text);
    assert!(
        msg.contains("not.h5") && msg.contains("not an HDF5 file"),
        "{msg}"
    );
    assert!(error_of(&dir().join("absent.h5")).contains("cannot read"));

    let path = write_datasets(
        "no_mean.h5",
        &without(&standard_layout(), "shape/model/mean"),
    );
    let msg = error_of(&path);
    assert!(
        msg.contains("no_mean.h5") && msg.contains("dataset shape/model/mean is missing"),
        "{msg}"
    );

    let path = write_datasets("no_color.h5", &without(&standard_layout(), "color/"));
    assert!(error_of(&path).contains("group color is missing"));
    let path = write_datasets(
        "no_basis.h5",
        &without(&standard_layout(), "expression/model/pcaBasis"),
    );
    let msg = error_of(&path);
    assert!(
        msg.contains("dataset expression/model/pcaBasis is missing; expected a dataset expression/model/pcaBasis"),
        "{msg}"
    );

    let mut wide = s.group(&TRIANGLES);
    wide.basis.extend([0.0; 3]); // one row too many: [16, 3]
    let msg = error_of(&write("wide.h5", &wide, &c.group(&[]), None));
    assert!(
        msg.contains("dataset shape/model/pcaBasis: shape [16, 3], expected [15, 3]"),
        "{msg}"
    );

    let mut doubled = e.group(&[]);
    doubled.basis.iter_mut().for_each(|b| *b *= 2.0);
    let msg = error_of(&write(
        "doubled.h5",
        &s.group(&TRIANGLES),
        &c.group(&[]),
        Some(&doubled),
    ));
    assert!(
        msg.contains("expression/model/pcaBasis: column 0 has norm 2.0"),
        "{msg}"
    );

    let mut far = s.group(&TRIANGLES);
    far.cells[4] = 9;
    let msg = error_of(&write("far.h5", &far, &c.group(&[]), None));
    assert!(
        msg.contains("shape/representer/cells: triangle 1, corner 1: vertex 9, expected 0..5"),
        "{msg}"
    );

    let mut layout = standard_layout();
    find(&mut layout, "shape/representer/cells").values = H5Values::F32(vec![0.0; 9]);
    let msg = error_of(&write_datasets("float_cells.h5", &layout));
    assert!(
        msg.contains("dataset shape/representer/cells: dtype f32, expected integers"),
        "{msg}"
    );
    let mut layout = standard_layout();
    find(&mut layout, "color/model/mean").values = H5Values::I32(vec![0; D]);
    let msg = error_of(&write_datasets("int_mean.h5", &layout));
    assert!(
        msg.contains("dataset color/model/mean: dtype i32, expected floating point"),
        "{msg}"
    );
    let mut layout = standard_layout();
    find(&mut layout, "shape/model/pcaVariance").values = H5Values::F64(vec![1e39, 1.0, 0.5]);
    let msg = error_of(&write_datasets("huge.h5", &layout));
    assert!(
        msg.contains("dataset shape/model/pcaVariance: value 0 is not finite (as f32)"),
        "{msg}"
    );
    // A dataset where a group should be.
    let mut layout = without(&standard_layout(), "expression/");
    layout.push(H5Dataset::new(
        "expression",
        vec![1],
        H5Values::F32(vec![0.0]),
    ));
    let msg = error_of(&write_datasets("flat_expr.h5", &layout));
    assert!(
        msg.contains("flat_expr.h5") && msg.contains("expression/model/mean"),
        "{msg}"
    );

    let mut fewer = c.group(&[]);
    fewer.mean.truncate(12);
    fewer.basis.truncate(12 * 2);
    fewer.points.clear();
    let msg = error_of(&write("fewer.h5", &s.group(&TRIANGLES), &fewer, None));
    assert!(
        msg.contains("color/model/mean: 12 values, but shape/model/mean has 15"),
        "{msg}"
    );
    assert!(import_bfm(&standard("units.h5"), "inch")
        .unwrap_err()
        .to_string()
        .contains("mm, cm or m"));
}
