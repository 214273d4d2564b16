//! Import of the Basel Face Model (BFM 2017, Gerig et al., "Morphable Face Models — An Open
//! Framework", FG 2018; BFM 2019) from its HDF5 file into a [`FaceModel`]. The file is read
//! by the pure-Rust `hdf5-pure` crate: no HDF5 C library is needed, and the module is part
//! of the default build (the cargo feature `bfm` is kept, as a no-op, for old command lines).
//!
//! **Layout** (statismo's file format, one statistical model per group): groups `shape`,
//! `color` and, optionally, `expression`, each with
//!
//! | dataset | shape | meaning |
//! |---|---|---|
//! | `model/mean` | [3n] float | μ = (x₁, y₁, z₁, x₂, …), shape in mm, colour RGB in [0, 1] |
//! | `model/pcaBasis` | [3n, k] float | column j: the unit eigenvector uⱼ |
//! | `model/pcaVariance` | [k] float | the eigenvalues λⱼ = σⱼ² (mm² for shape) |
//! | `representer/points` | [3, n] float | the reference mesh's vertices (checked against n) |
//! | `representer/cells` | [3, t] integer | the triangles (required in `shape`) |
//!
//! Floats may be stored as f32 or f64 (read as f32), integers with any width and sign;
//! datasets may be contiguous or chunked, gzip (deflate) compressed, with or without the
//! shuffle filter (all tested, on files of this module's writer and on one h5py wrote,
//! `tests/data/bfm_fixture.h5`). Anything else (`model/noiseVariance`, `catalog`,
//! `metadata`, attributes, …) is ignored.
//!
//! **Convention.** A face is μ + Σⱼ cⱼ √λⱼ uⱼ with cⱼ ~ N(0, 1): statismo's file format
//! version 0.9 (which the BFM 2017 and 2019 files use) stores the *orthonormal* basis U in
//! `pcaBasis` and the eigenvalues in `pcaVariance`; version 0.8 stored U·diag(√λ)
//! (statismo's `StatisticalModel` loader reads `version/majorVersion`, `minorVersion` and
//! rescales the 0.8 basis; so does this one, looking for `version` in the group and at the
//! root, and taking 0.9 when there is none). That is exactly our convention with
//! sᵢ = uᵢ, σᵢ = √λᵢ, so BFM coefficients *are* our coefficients, in standard deviations.
//! The columns are checked to be unit vectors (|‖uⱼ‖ − 1| ≤ 10⁻³), which catches a basis
//! stored the other way. Components are sorted by decreasing variance if they are not.
//!
//! **Expression** (BFM 2017/2019 `expression`): a third PCA of expression offsets added to
//! the shape, S = μ_shape + μ_expression + Σ αᵢσᵢsᵢ + Σ γⱼτⱼeⱼ. The expression mean is folded
//! into the model's shape mean (so the mean face is μ_shape + μ_expression), and the
//! expression basis becomes [`FaceModel::expression`].
//!
//! **Units**: BFM shapes are in millimetres. `units` chooses the model's unit: `"mm"` (kept
//! as is), `"cm"` (÷ 10, like the synthetic faces) or `"m"` (÷ 1000); means and standard
//! deviations are scaled, the unit bases are not. Colours are unchanged.
//! The total variance recorded is Σ λⱼ of the stored components (the file has no more).
//! The model has no landmarks and is not aligned.
//!
//! Errors name the file, the dataset path and what was expected (a missing group or dataset,
//! a wrong shape, a wrong dtype, a non-unit basis column, a vertex id out of range).
//! Reading is O(n k) (a transpose of each basis); the file is read on demand, not loaded
//! whole, so memory is about twice the file's bases (decompressed).
//!
//! ```no_run
//! let model = morphkit::face::bfm::import_bfm("model2019_bfm.h5".as_ref(), "mm").unwrap();
//! println!("{} vertices, {} expression components", model.num_vertices(),
//!          model.expression.num_components());
//! ```

use super::pca::Pca;
use super::{FaceError, FaceModel};
use hdf5_pure::{DType, DatasetBuilder, FileBuilder, GroupBuilder};
use std::path::Path;

/// The HDF5 library this module reads and writes with (pure Rust), so that callers (and
/// tests) can inspect files with the same library.
pub use hdf5_pure;

/// The units a model can be imported in, with their factor from millimetres.
pub const UNITS: [(&str, f64); 3] = [("mm", 1.0), ("cm", 0.1), ("m", 0.001)];

/// Reads a Basel Face Model `.h5` file into a model whose lengths are in `units` (one of
/// [`UNITS`]). See the module docs.
pub fn import_bfm(path: &Path, units: &str) -> Result<FaceModel, FaceError> {
    let scale = UNITS
        .iter()
        .find(|(u, _)| *u == units)
        .map(|(_, s)| *s)
        .ok_or_else(|| {
            FaceError::Invalid(format!(
                "unknown length unit {units:?}; expected mm, cm or m"
            ))
        })?;
    let file = path.display().to_string();
    let err = |m: String| FaceError::file(&file, m);
    std::fs::metadata(path).map_err(|e| err(format!("cannot read: {e}")))?;
    // Streaming: metadata and chunks are read when needed, the file is not loaded whole.
    let h5 = hdf5_pure::File::open_streaming(path).map_err(|e| {
        err(format!(
            "not an HDF5 file, or it cannot be opened as one ({e}); expected a Basel Face Model .h5"
        ))
    })?;
    let reader = Reader {
        h5: &h5,
        file: &file,
    };
    let shape = reader.group("shape", scale, None)?;
    let n3 = Some(shape.pca.dim());
    let color = reader.group("color", 1.0, n3)?;
    let mut shape_pca = shape.pca;
    let expression = match reader.exists("expression")? {
        true => {
            let mut p = reader.group("expression", scale, n3)?.pca;
            for (m, e) in shape_pca.mean.iter_mut().zip(&mut p.mean) {
                *m += *e;
                *e = 0.0;
            }
            p
        }
        false => Pca::empty(),
    };
    let name = path
        .file_name()
        .map_or(file.clone(), |f| f.to_string_lossy().into_owned());
    let model = FaceModel {
        shape: shape_pca,
        expression,
        color: color.pca,
        triangles: shape.triangles,
        landmarks: Vec::new(),
        alignment_reference: Vec::new(),
        units: units.to_string(),
        training_files: Vec::new(),
        source: format!("Basel Face Model {name} (mm, imported in {units})"),
    };
    model.validate().map_err(|e| err(e.to_string()))?;
    Ok(model)
}

struct Group {
    pca: Pca,
    triangles: Vec<[u32; 3]>,
}

struct Reader<'a> {
    /// The open file.
    h5: &'a hdf5_pure::File,
    file: &'a str,
}

impl Reader<'_> {
    fn err(&self, m: String) -> FaceError {
        FaceError::file(self.file, m)
    }

    /// Whether something (a group, a dataset, …) is at `path`; an error if the file cannot
    /// be read there.
    fn exists(&self, path: &str) -> Result<bool, FaceError> {
        match self.h5.group(path) {
            Ok(_) => Ok(true),
            // Something that is not a group: `path` itself, or a part along it (then
            // nothing can be at `path`).
            Err(hdf5_pure::Error::NotAGroup(p)) => Ok(p.trim_matches('/') == path),
            Err(hdf5_pure::Error::Format(hdf5_pure::FormatError::PathNotFound(_))) => Ok(false),
            Err(e) => Err(self.err(format!("cannot read {path}: {e}"))),
        }
    }

    /// The dataset at `path`, or an error naming the first missing part of the path.
    fn dataset(&self, path: &str) -> Result<hdf5_pure::Dataset, FaceError> {
        let mut at = String::new();
        for part in path.split('/') {
            if !at.is_empty() {
                at.push('/');
            }
            at.push_str(part);
            if !self.exists(&at)? {
                let what = if at == path { "dataset" } else { "group" };
                return Err(self.err(format!(
                    "{what} {at} is missing; expected a dataset {path} (Basel Face Model layout)"
                )));
            }
        }
        self.h5
            .dataset(path)
            .map_err(|e| self.err(format!("{path} is not a dataset: {e}")))
    }

    /// Checks the dtype class: floating point or (`integer`) integers.
    fn check_dtype(
        &self,
        ds: &hdf5_pure::Dataset,
        path: &str,
        integer: bool,
    ) -> Result<(), FaceError> {
        let t = ds
            .dtype()
            .map_err(|e| self.err(format!("dataset {path}: unreadable dtype: {e}")))?;
        let ok = match t {
            DType::F32 | DType::F64 => !integer,
            DType::I8
            | DType::I16
            | DType::I32
            | DType::I64
            | DType::U8
            | DType::U16
            | DType::U32
            | DType::U64 => integer,
            _ => false,
        };
        if ok {
            Ok(())
        } else {
            Err(self.err(format!(
                "dataset {path}: dtype {t}, expected {}",
                if integer {
                    "integers"
                } else {
                    "floating point"
                }
            )))
        }
    }

    /// The shape of `ds`, checked against `want` (None: any size).
    fn check_shape(
        &self,
        ds: &hdf5_pure::Dataset,
        path: &str,
        want: &[Option<usize>],
        meaning: &str,
    ) -> Result<Vec<usize>, FaceError> {
        let shape: Vec<usize> = ds
            .shape()
            .map_err(|e| self.err(format!("dataset {path}: unreadable shape: {e}")))?
            .into_iter()
            .map(|s| s as usize)
            .collect();
        let ok = shape.len() == want.len()
            && shape
                .iter()
                .zip(want)
                .all(|(s, w)| w.is_none_or(|w| *s == w));
        if ok {
            return Ok(shape);
        }
        let want: Vec<String> = want
            .iter()
            .map(|w| w.map_or("*".into(), |w| w.to_string()))
            .collect();
        Err(self.err(format!(
            "dataset {path}: shape {shape:?}, expected [{}] ({meaning})",
            want.join(", ")
        )))
    }

    fn floats(
        &self,
        path: &str,
        want: &[Option<usize>],
        meaning: &str,
    ) -> Result<(Vec<f32>, Vec<usize>), FaceError> {
        let ds = self.dataset(path)?;
        self.check_dtype(&ds, path, false)?;
        let shape = self.check_shape(&ds, path, want, meaning)?;
        // f64 values are rounded to f32.
        let v: Vec<f32> = ds
            .read_f32()
            .map_err(|e| self.err(format!("dataset {path}: cannot read: {e}")))?;
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(self.err(format!("dataset {path}: value {i} is not finite (as f32)")));
        }
        Ok((v, shape))
    }

    /// The statismo file format version (major, minor) of a group: `GROUP/version` or the
    /// root's `version`; (0, 9) if neither has one.
    fn version(&self, group: &str) -> Result<(i64, i64), FaceError> {
        for prefix in [format!("{group}/version"), "version".to_string()] {
            let (ma, mi) = (
                format!("{prefix}/majorVersion"),
                format!("{prefix}/minorVersion"),
            );
            if self.exists(&prefix)? && self.exists(&ma)? && self.exists(&mi)? {
                let read = |p: &str| -> Result<i64, FaceError> {
                    let ds = self.dataset(p)?;
                    self.check_dtype(&ds, p, true)?;
                    ds.read_i64()
                        .ok()
                        .filter(|v| v.len() == 1)
                        .map(|v| v[0])
                        .ok_or_else(|| self.err(format!("dataset {p}: expected one integer")))
                };
                return Ok((read(&ma)?, read(&mi)?));
            }
        }
        Ok((0, 9))
    }

    /// One statistical model: mean and basis scaled by `scale`. The first (`shape`, `dim`
    /// None) also gives the triangles; the others must have `dim` values like it.
    fn group(&self, group: &str, scale: f64, dim: Option<usize>) -> Result<Group, FaceError> {
        let p = |rest: &str| format!("{group}/{rest}");
        let with_cells = dim.is_none();
        let (mut mean, _) = self.floats(&p("model/mean"), &[None], "3 values per vertex")?;
        let d = mean.len();
        if let Some(want) = dim.filter(|&w| w != d) {
            return Err(self.err(format!(
                "dataset {}: {d} values, but shape/model/mean has {want}; expected the same vertices",
                p("model/mean")
            )));
        }
        if d % 3 != 0 || d == 0 {
            return Err(self.err(format!(
                "dataset {}: {d} values, expected 3 per vertex",
                p("model/mean")
            )));
        }
        let n = d / 3;
        let (variance, vs) = self.floats(
            &p("model/pcaVariance"),
            &[None],
            "one eigenvalue per component",
        )?;
        let k = vs[0];
        let (basis, _) = self.floats(
            &p("model/pcaBasis"),
            &[Some(d), Some(k)],
            "3n rows like model/mean, one column per pcaVariance entry",
        )?;
        if let Some(j) = variance.iter().position(|&v| v < 0.0) {
            return Err(self.err(format!(
                "dataset {}: eigenvalue {j} is {}, expected ≥ 0",
                p("model/pcaVariance"),
                variance[j]
            )));
        }
        // Required in `shape`; checked against n where present.
        if with_cells || self.exists(&p("representer"))? && self.exists(&p("representer/points"))? {
            self.floats(
                &p("representer/points"),
                &[Some(3), Some(n)],
                "x, y, z rows of the n vertices",
            )?;
        }
        let (major, minor) = self.version(group)?;
        let scaled = (major, minor) == (0, 8); // U·diag(√λ)
                                               // Components in decreasing variance.
        let mut order: Vec<usize> = (0..k).collect();
        order.sort_by(|&a, &b| variance[b].total_cmp(&variance[a]));
        let mut rows = vec![0.0f32; k * d];
        for (r, &j) in order.iter().enumerate() {
            let s = variance[j].sqrt();
            let f = if scaled && s > 0.0 { 1.0 / s } else { 1.0 };
            let row = &mut rows[r * d..(r + 1) * d];
            for (i, v) in row.iter_mut().enumerate() {
                *v = basis[i * k + j] * f;
            }
            let norm = row.iter().map(|&v| (v as f64).powi(2)).sum::<f64>().sqrt();
            if (norm - 1.0).abs() > 1e-3 {
                return Err(self.err(format!(
                    "dataset {}: column {j} has norm {norm:.6}, expected a unit eigenvector (statismo {major}.{minor} convention: {})",
                    p("model/pcaBasis"),
                    if scaled { "U·diag(√λ)" } else { "orthonormal U, eigenvalues in pcaVariance" }
                )));
            }
        }
        let sigma: Vec<f64> = order
            .iter()
            .map(|&j| (variance[j] as f64).sqrt() * scale)
            .collect();
        mean.iter_mut()
            .for_each(|m| *m = (*m as f64 * scale) as f32);
        let total_variance = sigma.iter().map(|s| s * s).sum();
        let triangles = if with_cells {
            self.cells(&p("representer/cells"), n)?
        } else {
            Vec::new()
        };
        Ok(Group {
            pca: Pca {
                mean,
                basis: rows,
                sigma,
                total_variance,
            },
            triangles,
        })
    }

    /// The triangles of a [3, t] integer dataset, checked against n vertices.
    fn cells(&self, path: &str, n: usize) -> Result<Vec<[u32; 3]>, FaceError> {
        let ds = self.dataset(path)?;
        self.check_dtype(&ds, path, true)?;
        let shape = self.check_shape(
            &ds,
            path,
            &[Some(3), None],
            "3 rows of vertex ids, one column per triangle",
        )?;
        let t = shape[1];
        let v = ds
            .read_i64()
            .map_err(|e| self.err(format!("dataset {path}: cannot read: {e}")))?;
        if let Some(i) = v.iter().position(|&x| x < 0 || x as usize >= n) {
            return Err(self.err(format!(
                "dataset {path}: triangle {}, corner {}: vertex {}, expected 0..{n}",
                i % t,
                i / t,
                v[i]
            )));
        }
        Ok((0..t)
            .map(|i| std::array::from_fn(|c| v[c * t + i] as u32))
            .collect())
    }
}

/// The arrays of one group of a BFM-layout file, as they are stored (see the module docs).
#[derive(Clone, Debug, Default)]
pub struct BfmGroup {
    /// `model/mean`, 3n values.
    pub mean: Vec<f32>,
    /// `model/pcaBasis`, row-major [3n, k]: entry (i, j) is `basis[i * k + j]`.
    pub basis: Vec<f32>,
    /// `model/pcaVariance`, k eigenvalues; also gives k.
    pub variance: Vec<f32>,
    /// `representer/points`, row-major [3, n] (all x, then all y, then all z); empty: not
    /// written.
    pub points: Vec<f32>,
    /// `representer/cells`, row-major [3, t]; empty: not written.
    pub cells: Vec<u32>,
}

/// The values of one dataset written by [`write_h5`].
#[derive(Clone, Debug, PartialEq)]
pub enum H5Values {
    F32(Vec<f32>),
    F64(Vec<f64>),
    I32(Vec<i32>),
    U32(Vec<u32>),
}

impl H5Values {
    fn len(&self) -> usize {
        match self {
            H5Values::F32(v) => v.len(),
            H5Values::F64(v) => v.len(),
            H5Values::I32(v) => v.len(),
            H5Values::U32(v) => v.len(),
        }
    }
}

/// One dataset for [`write_h5`].
#[derive(Clone, Debug, PartialEq)]
pub struct H5Dataset {
    /// From the root, e.g. `shape/model/mean`; the groups along it are created.
    pub path: String,
    /// Row-major; `[]` for a scalar (one value).
    pub shape: Vec<usize>,
    pub values: H5Values,
    /// `Some(chunk shape)`: chunked storage, each chunk deflate (gzip) compressed; `None`:
    /// contiguous.
    pub gzip_chunks: Option<Vec<usize>>,
}

impl H5Dataset {
    pub fn new(path: &str, shape: Vec<usize>, values: H5Values) -> H5Dataset {
        H5Dataset {
            path: path.to_string(),
            shape,
            values,
            gzip_chunks: None,
        }
    }
}

/// The datasets of groups (`shape`, `color`, `expression`, …) in the Basel Face Model
/// layout, with statismo's version 0.9 at the root (`version/majorVersion`,
/// `version/minorVersion`, scalar i32) — the convention [`import_bfm`] reads. The shapes come
/// from the slice lengths (basis: [len / k, k]); nothing is checked, so that tests can write
/// broken files too (and edit the list before [`write_h5`]).
pub fn bfm_layout(groups: &[(&str, &BfmGroup)]) -> Vec<H5Dataset> {
    let mut out = vec![
        H5Dataset::new("version/majorVersion", vec![], H5Values::I32(vec![0])),
        H5Dataset::new("version/minorVersion", vec![], H5Values::I32(vec![9])),
    ];
    for (name, g) in groups {
        let k = g.variance.len().max(1);
        let f = |sub: &str, v: &[f32], shape: Vec<usize>| {
            H5Dataset::new(&format!("{name}/{sub}"), shape, H5Values::F32(v.to_vec()))
        };
        out.push(f("model/mean", &g.mean, vec![g.mean.len()]));
        out.push(f(
            "model/pcaBasis",
            &g.basis,
            vec![g.basis.len() / k, g.variance.len()],
        ));
        out.push(f("model/pcaVariance", &g.variance, vec![g.variance.len()]));
        if !g.points.is_empty() {
            out.push(f(
                "representer/points",
                &g.points,
                vec![3, g.points.len() / 3],
            ));
        }
        if !g.cells.is_empty() {
            out.push(H5Dataset::new(
                &format!("{name}/representer/cells"),
                vec![3, g.cells.len() / 3],
                H5Values::U32(g.cells.clone()),
            ));
        }
    }
    out
}

/// Writes groups in the Basel Face Model layout to a new HDF5 file: [`write_h5`] of
/// [`bfm_layout`].
pub fn write_bfm_layout(path: &Path, groups: &[(&str, &BfmGroup)]) -> Result<(), FaceError> {
    write_h5(path, &bfm_layout(groups))
}

/// Writes datasets to a new HDF5 file (replacing `path`), with the groups their paths
/// need, in order of first appearance. Errors name the file (a shape that does not match
/// the number of values, for instance).
pub fn write_h5(path: &Path, datasets: &[H5Dataset]) -> Result<(), FaceError> {
    let file = path.display().to_string();
    let err = |m: String| FaceError::file(&file, format!("cannot write HDF5: {m}"));
    for d in datasets {
        let n = d.shape.iter().product::<usize>();
        if n != d.values.len() {
            return Err(err(format!(
                "dataset {}: shape {:?} holds {n} values, given {}",
                d.path,
                d.shape,
                d.values.len()
            )));
        }
    }
    let mut root = FileBuilder::new();
    let (here, groups) = children("", datasets);
    for d in here {
        fill(root.create_dataset(leaf(&d.path)), d);
    }
    for g in groups {
        let built = group(root.create_group(&g), &format!("{g}/"), datasets);
        root.add_group(built);
    }
    root.write(path).map_err(|e| err(e.to_string()))
}

/// The datasets directly in the group `prefix` (`""`: the root, else ending in `/`), and
/// the names of its subgroups.
fn children<'a>(prefix: &str, datasets: &'a [H5Dataset]) -> (Vec<&'a H5Dataset>, Vec<String>) {
    let (mut here, mut groups) = (Vec::new(), Vec::<String>::new());
    for d in datasets {
        let Some(rest) = d.path.strip_prefix(prefix) else {
            continue;
        };
        match rest.split_once('/') {
            None => here.push(d),
            Some((g, _)) => {
                if !groups.iter().any(|x| x == g) {
                    groups.push(g.to_string());
                }
            }
        }
    }
    (here, groups)
}

fn leaf(path: &str) -> &str {
    path.rsplit('/').next().unwrap_or(path)
}

fn group(mut b: GroupBuilder, prefix: &str, datasets: &[H5Dataset]) -> hdf5_pure::FinishedGroup {
    let (here, groups) = children(prefix, datasets);
    for d in here {
        fill(b.create_dataset(leaf(&d.path)), d);
    }
    for g in groups {
        let built = group(b.create_group(&g), &format!("{prefix}{g}/"), datasets);
        b.add_group(built);
    }
    b.finish()
}

fn fill(b: &mut DatasetBuilder, d: &H5Dataset) {
    match &d.values {
        H5Values::F32(v) => b.with_f32_data(v),
        H5Values::F64(v) => b.with_f64_data(v),
        H5Values::I32(v) => b.with_i32_data(v),
        H5Values::U32(v) => b.with_u32_data(v),
    };
    let dims = |s: &[usize]| s.iter().map(|&x| x as u64).collect::<Vec<u64>>();
    b.with_shape(&dims(&d.shape));
    if let Some(c) = &d.gzip_chunks {
        b.with_chunks(&dims(c)).with_deflate(6);
    }
}

#[cfg(test)]
mod tests {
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
}
