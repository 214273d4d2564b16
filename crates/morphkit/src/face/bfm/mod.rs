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
use hdf5_pure::DType;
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
        uvs: Vec::new(),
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

mod write;
pub use write::{bfm_layout, write_bfm_layout, write_h5, BfmGroup, H5Dataset, H5Values};

#[cfg(test)]
mod tests;
