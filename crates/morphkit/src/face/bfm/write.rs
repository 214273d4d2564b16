//! Writing files in the Basel Face Model layout (HDF5, through hdf5-pure): what the import's
//! tests and fixtures use to make models, good and broken, of any size.

use super::FaceError;
use hdf5_pure::{DatasetBuilder, FileBuilder, GroupBuilder};
use std::path::Path;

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
