//! Bind once, deform many times: the weights of every model point with respect to the rest
//! cage, stored as an N × K matrix W (K = cage vertices for mean value coordinates,
//! vertices + faces for Green coordinates); a deformation is then the product
//! X' = W · B(deformed cage), with B the K basis vectors of [`Coordinates3::basis`].
//!
//! - **Bind**: one [`Coordinates3::weights`] evaluation per point, in parallel over chunks of
//!   points; O(N·F) for a cage of F faces.
//! - **Deform**: N·K·3 multiply-adds over f32 weights (dense, row-major; 8 lanes at a time,
//!   AVX2 when the CPU has it), accumulated in f32 relative to the deformed cage's centre so
//!   the result's error is about 1e-7 of the cage's size, then stored as f64. The product
//!   reads the weights once: it is bound by memory bandwidth (4·N·K bytes per deformation).
//! - **Sparsify** ([`Binding::sparsify`]): per point, the smallest weights are dropped while
//!   their absolute sum stays ≤ `tol`; the dropped vertex weights are added to the point's
//!   largest vertex weight, so Σᵢwᵢ = 1 still holds. The moved point then differs from the
//!   dense result by at most d_w·D + d_ψ·S, where d_w and d_ψ are the largest dropped sums
//!   of vertex and face weights over all points (both ≤ `tol`), D is the deformed cage's
//!   diameter and S the largest face-normal scale sⱼ; [`Deformed::error_bound`] reports
//!   that bound for each deformation.
//!
//! - **Compress** ([`Binding::bind_compressed`], [`Binding::compress`]): block-affine
//!   prediction of the weights over Morton-ordered blocks of points plus 8-bit residuals
//!   ([`compressed_weights`](super::compressed_weights)): K + 16 + 20·K/128 bytes per
//!   point instead of 4·K, bound without holding the dense matrix. A moved point is within
//!   ½·Σₖ sₖ‖bₖ‖ of the dense product (sₖ the residual scales of its block, bₖ the basis
//!   vectors relative to the deformed cage's centre); [`Deformed::error_bound`] reports the
//!   largest over blocks (plus the sparsification bound, if a sparse binding was
//!   compressed).
//!
//! The binding file ([`Binding::encode`], [`Binding::parse`]) is a [safetensors](crate::safetensors)
//! file; see the README's "Cage binding file" section for its tensors.
//!
//! ```
//! use morphkit::cage::{binding::Binding, Cage3, Coordinates3};
//! // Barycentric coordinates of a tetrahedron: the smallest "cage coordinates".
//! struct Tet(Cage3);
//! impl Coordinates3 for Tet {
//!     fn len(&self) -> usize { 4 }
//!     fn weights(&self, x: [f64; 3], w: &mut [f64]) {
//!         w[1] = x[0]; w[2] = x[1]; w[3] = x[2]; w[0] = 1.0 - x[0] - x[1] - x[2];
//!     }
//!     fn basis(&self, deformed: &[[f64; 3]]) -> Vec<[f64; 3]> { deformed.to_vec() }
//! }
//! let cage = Cage3 {
//!     vertices: vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
//!     triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
//! };
//! let coords = Tet(cage.clone());
//! let b = Binding::bind(&coords, "test", &cage, &[[0.25, 0.25, 0.25]], &|_| {});
//! let moved: Vec<[f64; 3]> = cage.vertices.iter().map(|v| [2.0 * v[0], v[1], v[2]]).collect();
//! let out = b.deform(&coords.basis(&moved), cage.vertices.len());
//! assert!((out.positions[0][0] - 0.5).abs() < 1e-6);
//! ```

use super::compressed_weights::{CompressedWeights, DEFAULT_BLOCK};
use super::{Cage3, CageError, Coordinates3, Green3, MeanValue3};
use crate::geom::vec3::norm;
use crate::safetensors::{self, Data};
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Which coordinates a binding carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Coords {
    /// Mean value coordinates ([`MeanValue3`]): defined everywhere, affine-invariant.
    MeanValue,
    /// Green coordinates ([`Green3`]): conformal, detail-preserving; inside the cage only.
    Green,
}

impl Coords {
    /// The name in files and on the command line: `mvc` or `green`.
    pub fn name(self) -> &'static str {
        match self {
            Coords::MeanValue => "mvc",
            Coords::Green => "green",
        }
    }

    /// The coordinates of a name (see [`Coords::name`]).
    pub fn from_name(name: &str) -> Option<Coords> {
        match name {
            "mvc" => Some(Coords::MeanValue),
            "green" => Some(Coords::Green),
            _ => None,
        }
    }

    /// These coordinates of the rest `cage`.
    pub fn of(self, cage: &Cage3) -> Result<Box<dyn Coordinates3>, CageError> {
        Ok(match self {
            Coords::MeanValue => Box::new(MeanValue3::new(cage)?),
            Coords::Green => Box::new(Green3::new(cage)?),
        })
    }
}

/// Points per parallel task when binding and deforming.
const CHUNK: usize = 1024;

/// The weights of a set of model points with respect to a rest cage.
#[derive(Clone, Debug, PartialEq)]
pub struct Binding {
    /// Which coordinates the weights are (`"mvc"`, `"green"`, …), as the file names them.
    pub coordinates: String,
    /// The rest cage the weights refer to.
    pub cage: Cage3,
    /// Model points bound.
    pub points: usize,
    /// Weights per point (K).
    pub columns: usize,
    weights: Weights,
    /// The largest dropped sums of vertex and of face weights over all points (0 if dense).
    dropped: [f64; 2],
}

#[derive(Clone, Debug, PartialEq)]
enum Weights {
    /// Row-major N × K.
    Dense(Vec<f32>),
    /// Compressed rows: the weights of point p are `values[offsets[p]..offsets[p + 1]]` at
    /// columns `columns[…]`.
    Sparse {
        offsets: Vec<u64>,
        columns: Vec<u32>,
        values: Vec<f32>,
    },
    /// Block-affine fits and 8-bit residuals in Morton order.
    Compressed(CompressedWeights),
}

/// How a binding stores its weights.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Storage {
    /// Every weight, f32, N × K.
    Dense,
    /// The weights [`Binding::sparsify`] kept.
    Sparse,
    /// Block-affine fits plus 8-bit residuals ([`Binding::bind_compressed`]).
    Compressed,
}

impl Storage {
    /// The name in files: `dense`, `sparse` or `compressed`.
    pub fn name(self) -> &'static str {
        match self {
            Storage::Dense => "dense",
            Storage::Sparse => "sparse",
            Storage::Compressed => "compressed",
        }
    }
}

/// A deformed point set and how far it may be from the dense product.
#[derive(Clone, Debug, PartialEq)]
pub struct Deformed {
    pub positions: Vec<[f64; 3]>,
    /// An upper bound on the distance of each position from the dense product (0 for a
    /// dense binding; the sparsification and/or compression bound otherwise; f32 rounding,
    /// about 1e-7 of the cage's size, is not counted).
    pub error_bound: f64,
}

impl Binding {
    /// Binds `points` to the rest `cage` through `coords` (built from that cage), calling
    /// `progress(points done)` as chunks finish. `name` is stored as [`Binding::coordinates`].
    pub fn bind(
        coords: &dyn Coordinates3,
        name: &str,
        cage: &Cage3,
        points: &[[f64; 3]],
        progress: &(dyn Fn(usize) + Sync),
    ) -> Binding {
        let k = coords.len();
        let mut weights = vec![0f32; points.len() * k];
        let done = AtomicUsize::new(0);
        weights
            .par_chunks_mut(CHUNK * k.max(1))
            .zip(points.par_chunks(CHUNK))
            .for_each(|(rows, pts)| {
                let mut w = vec![0f64; k];
                for (row, &x) in rows.chunks_exact_mut(k).zip(pts) {
                    coords.weights(x, &mut w);
                    for (r, &v) in row.iter_mut().zip(&w) {
                        *r = v as f32;
                    }
                }
                progress(done.fetch_add(pts.len(), Ordering::Relaxed) + pts.len());
            });
        Binding::new(name, cage, points.len(), k, Weights::Dense(weights))
    }

    fn new(name: &str, cage: &Cage3, points: usize, columns: usize, weights: Weights) -> Binding {
        Binding {
            coordinates: name.to_string(),
            cage: cage.clone(),
            points,
            columns,
            weights,
            dropped: [0.0; 2],
        }
    }

    /// Binds `points` to the rest `cage` with the given coordinates (see [`Binding::bind`]).
    /// The cage is not validated here beyond what the coordinates check; call
    /// [`validate`](super::validate::validate) first, and for Green coordinates check that
    /// the points are inside ([`inside`](super::inside)).
    pub fn with_coords(
        coords: Coords,
        cage: &Cage3,
        points: &[[f64; 3]],
        progress: &(dyn Fn(usize) + Sync),
    ) -> Result<Binding, CageError> {
        let c = coords.of(cage)?;
        Ok(Binding::bind(
            c.as_ref(),
            coords.name(),
            cage,
            points,
            progress,
        ))
    }

    /// [`Binding::bind`], compressed as the weights are computed (see
    /// [`compressed_weights`](super::compressed_weights)): points in Morton order, blocks of
    /// [`DEFAULT_BLOCK`]; the dense N × K matrix is never held, so the peak memory is about
    /// the compressed size.
    pub fn bind_compressed(
        coords: &dyn Coordinates3,
        name: &str,
        cage: &Cage3,
        points: &[[f64; 3]],
        progress: &(dyn Fn(usize) + Sync),
    ) -> Binding {
        let k = coords.len();
        let compressed = CompressedWeights::build(
            points,
            k,
            DEFAULT_BLOCK,
            &|p, w| coords.weights(points[p], w),
            progress,
        );
        Binding::new(name, cage, points.len(), k, Weights::Compressed(compressed))
    }

    /// [`Binding::with_coords`], compressed ([`Binding::bind_compressed`]).
    pub fn with_coords_compressed(
        coords: Coords,
        cage: &Cage3,
        points: &[[f64; 3]],
        progress: &(dyn Fn(usize) + Sync),
    ) -> Result<Binding, CageError> {
        let c = coords.of(cage)?;
        let name = coords.name();
        Ok(Binding::bind_compressed(
            c.as_ref(),
            name,
            cage,
            points,
            progress,
        ))
    }

    /// Compresses the stored weights (dense or sparse; a no-op if already compressed);
    /// `points` are the rest positions the binding was made for, in order. A sparse
    /// binding's bound carries over: the two add.
    ///
    /// # Panics
    /// If `points.len() != self.points`.
    pub fn compress(&mut self, points: &[[f64; 3]]) {
        assert_eq!(
            points.len(),
            self.points,
            "the points the binding was made for"
        );
        if self.is_compressed() {
            return;
        }
        let compressed = CompressedWeights::build(
            points,
            self.columns,
            DEFAULT_BLOCK,
            &|p, w| {
                w.fill(0.0);
                for (c, v) in self.row(p) {
                    w[c] = v as f64;
                }
            },
            &|_| {},
        );
        self.weights = Weights::Compressed(compressed);
    }

    /// The coordinates the binding carries, if they are ones this library knows.
    pub fn coords(&self) -> Option<Coords> {
        Coords::from_name(&self.coordinates)
    }

    /// The model points moved by the deformed cage's vertex positions (same count and order
    /// as the rest cage's; same triangles): builds the coordinates' basis and multiplies.
    pub fn deform_cage(&self, deformed: &[[f64; 3]]) -> Result<Deformed, CageError> {
        let coords = self.coords().ok_or_else(|| {
            CageError::Invalid(format!(
                "the binding's coordinates are {:?}; this version knows \"mvc\" and \"green\"",
                self.coordinates
            ))
        })?;
        let nv = self.cage.vertices.len();
        if deformed.len() != nv {
            return Err(CageError::VertexCountMismatch {
                expected: nv,
                got: deformed.len(),
            });
        }
        if let Some(index) = deformed
            .iter()
            .position(|p| p.iter().any(|c| !c.is_finite()))
        {
            return Err(CageError::NonFinite { index });
        }
        let basis = coords.of(&self.cage)?.basis(deformed);
        if basis.len() != self.columns {
            return Err(CageError::Invalid(format!(
                "the binding has {} weights per point but its cage gives {}",
                self.columns,
                basis.len()
            )));
        }
        Ok(self.deform(&basis, nv))
    }

    /// How the weights are stored.
    pub fn storage(&self) -> Storage {
        match self.weights {
            Weights::Dense(_) => Storage::Dense,
            Weights::Sparse { .. } => Storage::Sparse,
            Weights::Compressed(_) => Storage::Compressed,
        }
    }

    /// Whether the weights are stored sparsely.
    pub fn is_sparse(&self) -> bool {
        self.storage() == Storage::Sparse
    }

    /// Whether the weights are stored compressed.
    pub fn is_compressed(&self) -> bool {
        self.storage() == Storage::Compressed
    }

    /// Stored weights (N·K when dense or compressed: one residual per weight).
    pub fn stored_weights(&self) -> usize {
        match &self.weights {
            Weights::Dense(w) => w.len(),
            Weights::Sparse { values, .. } => values.len(),
            Weights::Compressed(_) => self.points * self.columns,
        }
    }

    /// Bytes the weights take in memory (about what a deformation reads).
    pub fn stored_bytes(&self) -> usize {
        match &self.weights {
            Weights::Dense(w) => 4 * w.len(),
            Weights::Sparse {
                offsets, values, ..
            } => 8 * offsets.len() + 8 * values.len(),
            Weights::Compressed(c) => c.stored_bytes(),
        }
    }

    /// The weights of point `p`, as (column, weight) pairs (reconstructed when compressed).
    pub fn row(&self, p: usize) -> Vec<(usize, f32)> {
        match &self.weights {
            Weights::Compressed(c) => c.row(p).into_iter().enumerate().collect(),
            Weights::Dense(w) => w[p * self.columns..(p + 1) * self.columns]
                .iter()
                .copied()
                .enumerate()
                .collect(),
            Weights::Sparse {
                offsets,
                columns,
                values,
            } => {
                let r = offsets[p] as usize..offsets[p + 1] as usize;
                columns[r.clone()]
                    .iter()
                    .map(|&c| c as usize)
                    .zip(values[r].iter().copied())
                    .collect()
            }
        }
    }

    /// Drops, per point, the smallest weights whose absolute sum stays ≤ `tol`, keeping
    /// Σ vertex weights (see the module doc for the error bound). Columns from
    /// `vertex_columns` on are face terms (Green coordinates); pass `self.columns` when every
    /// column is a vertex weight.
    ///
    /// # Panics
    /// If the binding is compressed (its bound would be lost; sparsify first, then
    /// [`Binding::compress`]).
    pub fn sparsify(&mut self, tol: f64, vertex_columns: usize) {
        assert!(
            !self.is_compressed(),
            "sparsify a dense binding, not a compressed one"
        );
        // Packed chunk by chunk (not a Vec per point), so the peak is the dense weights plus
        // about twice the sparse ones.
        struct Packed {
            counts: Vec<u32>,
            columns: Vec<u32>,
            values: Vec<f32>,
            dropped: [f64; 2],
        }
        let chunks: Vec<Packed> = (0..self.points.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let rows = c * CHUNK..((c + 1) * CHUNK).min(self.points);
                let mut out = Packed {
                    counts: Vec::with_capacity(rows.len()),
                    columns: Vec::new(),
                    values: Vec::new(),
                    dropped: [0.0; 2],
                };
                for p in rows {
                    let (kept, d) = sparse_row(&self.row(p), tol, vertex_columns);
                    out.counts.push(kept.len() as u32);
                    out.columns.extend(kept.iter().map(|k| k.0));
                    out.values.extend(kept.iter().map(|k| k.1));
                    out.dropped = [out.dropped[0].max(d[0]), out.dropped[1].max(d[1])];
                }
                out
            })
            .collect();
        let stored: usize = chunks.iter().map(|c| c.values.len()).sum();
        let mut offsets = Vec::with_capacity(self.points + 1);
        let mut columns = Vec::with_capacity(stored);
        let mut values = Vec::with_capacity(stored);
        let mut dropped = self.dropped;
        offsets.push(0u64);
        for chunk in chunks {
            for &n in &chunk.counts {
                offsets.push(offsets.last().expect("starts with 0") + u64::from(n));
            }
            columns.extend_from_slice(&chunk.columns);
            values.extend_from_slice(&chunk.values);
            dropped = [
                dropped[0].max(chunk.dropped[0]),
                dropped[1].max(chunk.dropped[1]),
            ];
        }
        self.weights = Weights::Sparse {
            offsets,
            columns,
            values,
        };
        self.dropped = dropped;
    }

    /// The model points moved by a deformed cage, given its basis vectors
    /// ([`Coordinates3::basis`] of the deformed cage: `self.columns` of them, the first
    /// `vertex_columns` being vertex positions).
    pub fn deform(&self, basis: &[[f64; 3]], vertex_columns: usize) -> Deformed {
        assert_eq!(basis.len(), self.columns, "one basis vector per column");
        let mut positions = vec![[0.0; 3]; self.points];
        let quantisation = self.product(basis, vertex_columns, &mut positions);
        let verts = &basis[..vertex_columns.min(basis.len())];
        let diameter = diameter(verts);
        let scale = basis[vertex_columns.min(basis.len())..]
            .iter()
            .map(|n| norm(*n))
            .fold(0.0, f64::max);
        Deformed {
            positions,
            error_bound: self.dropped[0] * diameter + self.dropped[1] * scale + quantisation,
        }
    }

    /// [`Binding::deform`] into a given buffer of `self.points` positions.
    pub fn deform_into(&self, basis: &[[f64; 3]], vertex_columns: usize, out: &mut [[f64; 3]]) {
        self.product(basis, vertex_columns, out);
    }

    /// The product into `out`; returns the compression's error bound (0 unless compressed).
    fn product(&self, basis: &[[f64; 3]], vertex_columns: usize, out: &mut [[f64; 3]]) -> f64 {
        assert_eq!(out.len(), self.points);
        let k = self.columns;
        let ShiftedBasis {
            centre,
            rows,
            padded,
        } = ShiftedBasis::new(basis, vertex_columns);
        let apply = |x: [f32; 3]| {
            [
                centre[0] + x[0] as f64,
                centre[1] + x[1] as f64,
                centre[2] + x[2] as f64,
            ]
        };
        match &self.weights {
            Weights::Dense(w) => {
                out.par_chunks_mut(CHUNK)
                    .zip(w.par_chunks(CHUNK * k.max(1)))
                    .for_each(|(pts, ws)| {
                        for (p, row) in pts.iter_mut().zip(ws.chunks_exact(k)) {
                            *p = apply(dense_row(row, &rows, padded));
                        }
                    });
            }
            Weights::Sparse {
                offsets,
                columns,
                values,
            } => {
                out.par_chunks_mut(CHUNK)
                    .enumerate()
                    .for_each(|(chunk, pts)| {
                        for (i, p) in pts.iter_mut().enumerate() {
                            let r = chunk * CHUNK + i;
                            let range = offsets[r] as usize..offsets[r + 1] as usize;
                            let mut acc = [0f32; 3];
                            for (&c, &v) in columns[range.clone()].iter().zip(&values[range]) {
                                for d in 0..3 {
                                    acc[d] += v * rows[d * padded + c as usize];
                                }
                            }
                            *p = apply(acc);
                        }
                    });
            }
            Weights::Compressed(c) => return c.deform_into(&rows, padded, centre, out),
        }
        0.0
    }

    /// The binding as a safetensors file (see the README's "Cage binding file").
    pub fn encode(&self) -> Vec<u8> {
        let verts: Vec<f64> = self.cage.vertices.iter().flatten().copied().collect();
        let tris: Vec<u32> = self.cage.triangles.iter().flatten().copied().collect();
        let nv = self.cage.vertices.len();
        let nt = self.cage.triangles.len();
        let mut tensors = vec![
            ("cage_vertices", vec![nv, 3], Data::F64(&verts)),
            ("cage_triangles", vec![nt, 3], Data::U32(&tris)),
        ];
        let dropped = [self.dropped[0].to_string(), self.dropped[1].to_string()];
        let counts: Vec<u32>;
        match &self.weights {
            Weights::Dense(w) => {
                tensors.push(("weights", vec![self.points, self.columns], Data::F32(w)))
            }
            Weights::Sparse {
                offsets,
                columns,
                values,
            } => {
                // Per-point counts (each ≤ K) rather than offsets, so U32 always suffices.
                counts = offsets.windows(2).map(|w| (w[1] - w[0]) as u32).collect();
                tensors.push(("weights_counts", vec![counts.len()], Data::U32(&counts)));
                tensors.push(("weights_columns", vec![columns.len()], Data::U32(columns)));
                tensors.push(("weights_values", vec![values.len()], Data::F32(values)));
            }
            Weights::Compressed(c) => tensors.extend(c.tensors()),
        }
        let points = self.points.to_string();
        let columns = self.columns.to_string();
        let block;
        let mut metadata = vec![
            ("format", FORMAT),
            ("format_version", FORMAT_VERSION),
            ("coordinates", &self.coordinates),
            ("points", &points),
            ("columns", &columns),
            ("storage", self.storage().name()),
            ("dropped_vertex_weight", &dropped[0]),
            ("dropped_face_weight", &dropped[1]),
        ];
        if let Weights::Compressed(c) = &self.weights {
            // Version 1 readers do not know this storage; dense and sparse files stay "1".
            metadata[1].1 = FORMAT_VERSION_COMPRESSED;
            block = c.block().to_string();
            metadata.push(("block_size", &block));
        }
        safetensors::encode(&tensors, &metadata)
    }

    /// Parses a binding file's bytes; `file` names it in errors.
    pub fn parse(bytes: &[u8], file: &str) -> Result<Binding, CageError> {
        let err = |m: String| CageError::File {
            file: file.to_string(),
            message: m,
        };
        let f = safetensors::parse(bytes).map_err(err)?;
        if f.meta("format") != Some(FORMAT) {
            return Err(err(format!(
                "not a morphkit cage binding (__metadata__.format is not \"{FORMAT}\")"
            )));
        }
        let version = f.meta("format_version");
        if version != Some(FORMAT_VERSION) && version != Some(FORMAT_VERSION_COMPRESSED) {
            return Err(err(format!(
                "format_version {version:?} is not supported (expected {FORMAT_VERSION} or {FORMAT_VERSION_COMPRESSED})",
            )));
        }
        let number = |key: &str| -> Result<f64, CageError> {
            f.meta(key)
                .and_then(|t| t.parse::<f64>().ok())
                .filter(|v| v.is_finite() && *v >= 0.0)
                .ok_or_else(|| err(format!("__metadata__.{key} is missing or not a number ≥ 0")))
        };
        let points = number("points")? as usize;
        let columns = number("columns")? as usize;
        let dropped = [
            number("dropped_vertex_weight")?,
            number("dropped_face_weight")?,
        ];
        let verts = f
            .get("cage_vertices")
            .and_then(|t| t.f64s(&[None, Some(3)]))
            .map_err(err)?;
        let nv = verts.len() / 3;
        let tris = f
            .get("cage_triangles")
            .and_then(|t| t.u32s(&[None, Some(3)], nv))
            .map_err(err)?;
        let weights = match f.meta("storage") {
            Some("dense") => Weights::Dense(
                f.get("weights")
                    .and_then(|t| t.f32s(&[Some(points), Some(columns)]))
                    .map_err(err)?,
            ),
            Some("sparse") => {
                let counts = f
                    .get("weights_counts")
                    .and_then(|t| t.u32s(&[Some(points)], columns + 1))
                    .map_err(err)?;
                let columns_t = f
                    .get("weights_columns")
                    .and_then(|t| t.u32s(&[None], columns))
                    .map_err(err)?;
                let values = f
                    .get("weights_values")
                    .and_then(|t| t.f32s(&[Some(columns_t.len())]))
                    .map_err(err)?;
                let mut offsets = Vec::with_capacity(points + 1);
                offsets.push(0u64);
                for &c in &counts {
                    offsets.push(offsets.last().unwrap() + c as u64);
                }
                if offsets.last().map(|&o| o as usize) != Some(values.len()) {
                    return Err(err(format!(
                        "tensor weights_counts: the counts add up to {}, but there are {} weights",
                        offsets.last().unwrap(),
                        values.len()
                    )));
                }
                Weights::Sparse {
                    offsets,
                    columns: columns_t,
                    values,
                }
            }
            Some("compressed") => {
                if version != Some(FORMAT_VERSION_COMPRESSED) {
                    return Err(err(format!(
                        "__metadata__.storage is \"compressed\", which needs format_version {FORMAT_VERSION_COMPRESSED}, not {version:?}"
                    )));
                }
                let block = number("block_size")? as usize;
                Weights::Compressed(
                    CompressedWeights::parse(&f, points, columns, block).map_err(err)?,
                )
            }
            other => {
                return Err(err(format!(
                    "__metadata__.storage is {other:?}, expected \"dense\", \"sparse\" or \"compressed\""
                )))
            }
        };
        let coordinates = f
            .meta("coordinates")
            .ok_or_else(|| err("__metadata__.coordinates is missing".into()))?
            .to_string();
        Ok(Binding {
            coordinates,
            cage: Cage3 {
                vertices: verts.chunks_exact(3).map(|v| [v[0], v[1], v[2]]).collect(),
                triangles: tris.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect(),
            },
            points,
            columns,
            weights,
            dropped,
        })
    }
}

/// The `format` metadata of a binding file.
pub const FORMAT: &str = "morphkit-cage-binding";
/// The `format_version` of dense and sparse binding files.
pub const FORMAT_VERSION: &str = "1";
/// The `format_version` of compressed binding files (this code reads both).
pub const FORMAT_VERSION_COMPRESSED: &str = "2";

const LANES: usize = 8;

/// The basis as a product uses it: vertex columns relative to their centroid (the weights
/// of a point's vertex columns sum to 1, so the centre is added back once), as three f32
/// rows (x, y, z) padded to a multiple of the lane count.
struct ShiftedBasis {
    centre: [f64; 3],
    rows: Vec<f32>,
    padded: usize,
}

impl ShiftedBasis {
    fn new(basis: &[[f64; 3]], vertex_columns: usize) -> ShiftedBasis {
        let k = basis.len();
        let verts = vertex_columns.min(k);
        let mut centre = [0.0; 3];
        for b in &basis[..verts] {
            for c in 0..3 {
                centre[c] += b[c] / verts.max(1) as f64;
            }
        }
        let padded = k.div_ceil(LANES) * LANES;
        let mut rows = vec![0f32; 3 * padded];
        for (j, b) in basis.iter().enumerate() {
            let shift = if j < verts { centre } else { [0.0; 3] };
            for c in 0..3 {
                rows[c * padded + j] = (b[c] - shift[c]) as f32;
            }
        }
        ShiftedBasis {
            centre,
            rows,
            padded,
        }
    }
}

/// A weight the product reads: f32 (dense) or i8 (compressed residuals), each with its
/// AVX2 kernel.
pub(super) trait RowWeight: Copy + Into<f32> {
    /// Σₖ wₖ·bₖ with AVX2 and FMA (see [`dense_row`]).
    ///
    /// # Safety
    /// The CPU has AVX2 and FMA.
    #[cfg(target_arch = "x86_64")]
    unsafe fn row_avx2(w: &[Self], rows: &[f32], padded: usize) -> [f32; 3];
}

impl RowWeight for f32 {
    #[cfg(target_arch = "x86_64")]
    unsafe fn row_avx2(w: &[f32], rows: &[f32], padded: usize) -> [f32; 3] {
        // SAFETY: the caller checked the CPU.
        unsafe { dense_row_avx2(w, rows, padded) }
    }
}

/// Σₖ wₖ·bₖ for one point: `rows` holds the basis as x, y, z rows of `padded` entries;
/// the weights are f32, or i8 residuals ([`compressed_weights`](super::compressed_weights)).
pub(super) fn dense_row<T: RowWeight>(w: &[T], rows: &[f32], padded: usize) -> [f32; 3] {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
        // SAFETY: the CPU has AVX2 and FMA (checked just above).
        return unsafe { T::row_avx2(w, rows, padded) };
    }
    dense_row_portable(w, rows, padded)
}

/// The portable loop, compiled with AVX2 and FMA so that it vectorises 8 lanes wide.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn dense_row_avx2(w: &[f32], rows: &[f32], padded: usize) -> [f32; 3] {
    dense_row_portable(w, rows, padded)
}

/// Eight independent accumulators per coordinate, so the compiler vectorises the sum.
#[inline(always)]
pub(super) fn dense_row_portable<T: Copy + Into<f32>>(
    w: &[T],
    rows: &[f32],
    padded: usize,
) -> [f32; 3] {
    let (bx, rest) = rows.split_at(padded);
    let (by, bz) = rest.split_at(padded);
    let mut acc = [[0f32; LANES]; 3];
    let full = w.len() / LANES * LANES;
    for (i, ws) in w[..full].chunks_exact(LANES).enumerate() {
        let o = i * LANES;
        for l in 0..LANES {
            let v: f32 = ws[l].into();
            acc[0][l] += v * bx[o + l];
            acc[1][l] += v * by[o + l];
            acc[2][l] += v * bz[o + l];
        }
    }
    let mut out = acc.map(|a| a.iter().sum::<f32>());
    for j in full..w.len() {
        let v: f32 = w[j].into();
        out[0] += v * bx[j];
        out[1] += v * by[j];
        out[2] += v * bz[j];
    }
    out
}

/// A point's kept (column, weight) pairs and its dropped vertex and face weight sums.
type SparseRow = (Vec<(u32, f32)>, [f64; 2]);

/// One point's sparse weights: drop the smallest while their absolute sum stays ≤ `tol`,
/// and give the dropped vertex weight to the largest kept vertex weight.
fn sparse_row(row: &[(usize, f32)], tol: f64, vertex_columns: usize) -> SparseRow {
    let mut order: Vec<usize> = (0..row.len()).collect();
    order.sort_by(|&a, &b| row[a].1.abs().total_cmp(&row[b].1.abs()));
    let mut keep = vec![true; row.len()];
    let mut dropped_sum = 0.0;
    let mut dropped = [0.0; 2];
    let mut dropped_vertex_signed = 0.0f64;
    for &i in &order {
        let a = row[i].1.abs() as f64;
        if dropped_sum + a > tol {
            break;
        }
        dropped_sum += a;
        keep[i] = false;
        if row[i].0 < vertex_columns {
            dropped[0] += a;
            dropped_vertex_signed += row[i].1 as f64;
        } else {
            dropped[1] += a;
        }
    }
    let mut kept: Vec<(u32, f32)> = row
        .iter()
        .zip(&keep)
        .filter(|(_, &k)| k)
        .map(|(&(c, v), _)| (c as u32, v))
        .collect();
    if let Some(big) = kept
        .iter_mut()
        .filter(|(c, _)| (*c as usize) < vertex_columns)
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
    {
        big.1 += dropped_vertex_signed as f32;
    }
    (kept, dropped)
}

/// The largest distance between two points (the bounding-box diagonal bounds it; exact is
/// O(n²) and cages are small, but the diagonal is enough for an error bound).
fn diameter(points: &[[f64; 3]]) -> f64 {
    bounding_box(points).map_or(0.0, |[lo, hi]| {
        norm([hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]])
    })
}

/// The smallest box holding the points, `[min, max]`; `None` without points.
pub(super) fn bounding_box(points: &[[f64; 3]]) -> Option<[[f64; 3]; 2]> {
    let first = *points.first()?;
    Some(points.iter().fold([first, first], |[lo, hi], p| {
        [
            std::array::from_fn(|k| lo[k].min(p[k])),
            std::array::from_fn(|k| hi[k].max(p[k])),
        ]
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Barycentric coordinates of the unit tetrahedron, with an extra "face" column that
    /// carries a constant weight, to exercise the face part of the basis.
    struct Tet {
        face_weight: f64,
    }

    impl Coordinates3 for Tet {
        fn len(&self) -> usize {
            5
        }
        fn weights(&self, x: [f64; 3], w: &mut [f64]) {
            w[0] = 1.0 - x[0] - x[1] - x[2];
            w[1..4].copy_from_slice(&x);
            w[4] = self.face_weight;
        }
        fn basis(&self, deformed: &[[f64; 3]]) -> Vec<[f64; 3]> {
            let mut b = deformed.to_vec();
            b.push([0.0, 0.0, 1.0]);
            b
        }
    }

    fn cage() -> Cage3 {
        crate::cage::triangle_cage::tests::tetrahedron()
    }

    fn points(n: usize) -> Vec<[f64; 3]> {
        (0..n)
            .map(|i| {
                let t = i as f64 / n as f64;
                [0.3 * t, 0.2 + 0.1 * t, 0.5 - 0.4 * t]
            })
            .collect()
    }

    #[test]
    fn deform_is_the_weighted_sum() {
        let coords = Tet { face_weight: 0.25 };
        let pts = points(3000);
        let b = Binding::bind(&coords, "tet", &cage(), &pts, &|_| {});
        let moved: Vec<[f64; 3]> = cage()
            .vertices
            .iter()
            .map(|v| {
                [
                    10.0 + 2.0 * v[0] - v[1],
                    5.0 + v[1] + v[2],
                    -3.0 + 3.0 * v[2],
                ]
            })
            .collect();
        let basis = coords.basis(&moved);
        let out = b.deform(&basis, 4);
        assert_eq!(out.error_bound, 0.0);
        for (p, q) in pts.iter().zip(&out.positions) {
            let mut w = [0.0; 5];
            coords.weights(*p, &mut w);
            for c in 0..3 {
                let want: f64 = (0..5).map(|k| w[k] * basis[k][c]).sum();
                assert!((q[c] - want).abs() < 1e-5, "{q:?}");
            }
        }
    }

    #[test]
    fn sparse_stays_within_its_bound_and_keeps_the_partition() {
        let coords = Tet { face_weight: 0.01 };
        let pts = points(500);
        let dense = Binding::bind(&coords, "tet", &cage(), &pts, &|_| {});
        let mut sparse = dense.clone();
        sparse.sparsify(0.05, 4);
        assert!(sparse.stored_weights() < dense.stored_weights());
        for p in 0..pts.len() {
            let s: f32 = sparse
                .row(p)
                .iter()
                .filter(|(c, _)| *c < 4)
                .map(|r| r.1)
                .sum();
            assert!((s - 1.0).abs() < 1e-5);
        }
        let moved: Vec<[f64; 3]> = cage()
            .vertices
            .iter()
            .map(|v| [v[0] * 3.0, v[1], -v[2]])
            .collect();
        let basis = coords.basis(&moved);
        let a = dense.deform(&basis, 4);
        let b = sparse.deform(&basis, 4);
        assert!(b.error_bound > 0.0 && b.error_bound <= 0.05 * (10f64.sqrt() + 1.0) + 1e-9);
        let worst = max_distance(&a.positions, &b.positions);
        assert!(
            worst > 0.0 && worst <= b.error_bound + 1e-6,
            "{worst} > {}",
            b.error_bound
        );
    }

    #[test]
    fn file_round_trip_dense_and_sparse() {
        let coords = Tet { face_weight: 0.01 };
        let mut b = Binding::bind(&coords, "tet", &cage(), &points(100), &|_| {});
        let back = Binding::parse(&b.encode(), "b.safetensors").unwrap();
        assert_eq!(back, b);
        b.sparsify(0.02, 4);
        let back = Binding::parse(&b.encode(), "b.safetensors").unwrap();
        assert_eq!(back, b);
        let mut bytes = b.encode();
        let e = Binding::parse(&bytes[..20], "b.safetensors").unwrap_err();
        assert!(e.to_string().starts_with("b.safetensors: "), "{e}");
        let at = bytes.windows(6).position(|w| w == b"sparse").unwrap();
        bytes[at..at + 6].copy_from_slice(b"spurse");
        let e = Binding::parse(&bytes, "b.safetensors").unwrap_err();
        assert!(e.to_string().contains("storage"), "{e}");
    }

    /// A similarity (rotation about an oblique axis, scale 1.7, translation).
    fn similarity(p: [f64; 3]) -> [f64; 3] {
        let (s, c) = 0.7f64.sin_cos();
        let k = 1.7;
        [
            k * (c * p[0] - s * p[1]) + 0.3,
            k * (s * p[0] + c * p[1]) - 1.2,
            k * p[2] + 2.0,
        ]
    }

    #[test]
    fn real_coordinates_follow_a_similarity_of_the_cage() {
        let cage = crate::cage::triangle_cage::tests::sphere();
        let pts: Vec<[f64; 3]> = (0..200)
            .map(|i| {
                let t = i as f64 * 0.37;
                let r = 0.8 * (i as f64 / 200.0).cbrt();
                [
                    r * t.cos() * 0.9,
                    r * t.sin() * 0.9,
                    r * (0.3 * t).cos() * 0.4,
                ]
            })
            .collect();
        let moved: Vec<[f64; 3]> = cage.vertices.iter().map(|&v| similarity(v)).collect();
        for coords in [Coords::MeanValue, Coords::Green] {
            let b = Binding::with_coords(coords, &cage, &pts, &|_| {}).unwrap();
            assert_eq!(b.coords(), Some(coords));
            let back = Binding::parse(&b.encode(), "b").unwrap();
            let out = back.deform_cage(&moved).unwrap();
            for (p, q) in pts.iter().zip(&out.positions) {
                let want = similarity(*p);
                let d = norm([q[0] - want[0], q[1] - want[1], q[2] - want[2]]);
                assert!(d < 1e-5, "{coords:?}: {q:?} vs {want:?}");
            }
        }
        let b = Binding::with_coords(Coords::MeanValue, &cage, &pts, &|_| {}).unwrap();
        assert!(matches!(
            b.deform_cage(&moved[1..]),
            Err(CageError::VertexCountMismatch { .. })
        ));
    }

    /// The largest distance between corresponding points.
    fn max_distance(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
        a.iter()
            .zip(b)
            .map(|(p, q)| norm([p[0] - q[0], p[1] - q[1], p[2] - q[2]]))
            .fold(0.0, f64::max)
    }

    /// A smooth model: 16000 points on an ellipsoid, in a 2 × 2 box cage
    /// of [0, 1]³ enlarged by 0.1 (26 vertices, 48 faces).
    fn model_in_box() -> (Cage3, Vec<[f64; 3]>) {
        let cage = crate::cage::make::box_cage([[0.0; 3], [1.0; 3]], 2, 0.1).unwrap();
        let mut rng = crate::random::Rng::new(7);
        let pts = (0..16000)
            .map(|_| {
                let v = [rng.normal(), rng.normal(), rng.normal()];
                let r = 1.0 / norm(v);
                [
                    0.5 + 0.45 * r * v[0],
                    0.5 + 0.3 * r * v[1],
                    0.5 + 0.4 * r * v[2],
                ]
            })
            .collect();
        (cage, pts)
    }

    #[test]
    fn compressed_stays_within_its_bound_of_dense_for_random_cage_motions() {
        let (cage, pts) = model_in_box();
        let mut rng = crate::random::Rng::new(11);
        for coords in [Coords::MeanValue, Coords::Green] {
            let dense = Binding::with_coords(coords, &cage, &pts, &|_| {}).unwrap();
            let packed = Binding::with_coords_compressed(coords, &cage, &pts, &|_| {}).unwrap();
            assert!(packed.is_compressed());
            // K + 16 bytes per point and 20·K per block of 128.
            let k = packed.columns;
            assert_eq!(
                packed.stored_bytes(),
                16000 * (k + 16) + 16000usize.div_ceil(128) * 20 * k
            );
            let mut from_dense = dense.clone();
            from_dense.compress(&pts);
            assert_eq!(from_dense, packed);
            for _ in 0..3 {
                let moved: Vec<[f64; 3]> = cage
                    .vertices
                    .iter()
                    .map(|v| v.map(|c| c + 0.15 * rng.normal()))
                    .collect();
                let a = dense.deform_cage(&moved).unwrap();
                let b = packed.deform_cage(&moved).unwrap();
                let d = diameter(&moved);
                // Measured: about 2e-4 of the cage's size with 128-point blocks over 16000
                // points (the dragon's 437,645 give far smaller blocks).
                assert!(
                    b.error_bound > 0.0 && b.error_bound < 1e-3 * d,
                    "{coords:?}: {}",
                    b.error_bound / d
                );
                let worst = max_distance(&a.positions, &b.positions);
                // Slack for f32 rounding: both products accumulate K terms of size about
                // |wₖ|·‖bₖ‖ ≤ d in f32 (2^-24 ≈ 6e-8 relative each), observed ≈ 1e-7·d;
                // 1e-6·d is well below the bound (≈ 1e-3·d) it is added to.
                assert!(
                    worst > 0.0 && worst <= b.error_bound + 1e-6 * d,
                    "{coords:?}: {worst} > {}",
                    b.error_bound
                );
            }
        }
    }

    #[test]
    fn compressed_file_round_trip_and_errors() {
        let (cage, pts) = model_in_box();
        let dense = Binding::with_coords(Coords::MeanValue, &cage, &pts[..500], &|_| {}).unwrap();
        let mut b = dense.clone();
        b.compress(&pts[..500]);
        let bytes = b.encode();
        assert_eq!(Binding::parse(&bytes, "b.safetensors").unwrap(), b);
        // Dense files stay format_version 1; compressed ones are 2.
        let text = String::from_utf8_lossy(&bytes[..400]).into_owned();
        assert!(text.contains("\"format_version\":\"2\""), "{text}");
        assert!(String::from_utf8_lossy(&dense.encode()).contains("\"format_version\":\"1\""));
        let mut bad = bytes.clone();
        let key = b"\"format_version\":\"2\"";
        let at = bad.windows(key.len()).position(|w| w == key).unwrap();
        bad[at + key.len() - 2] = b'1';
        let e = Binding::parse(&bad, "b.safetensors")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("b.safetensors: ") && e.contains("format_version 2"),
            "{e}"
        );
        // A repeated point in the permutation.
        let f = safetensors::parse(&bytes).unwrap();
        let order = f.get("order").unwrap();
        let start = order.bytes.as_ptr() as usize - bytes.as_ptr() as usize;
        let mut bad = bytes.clone();
        let first: [u8; 4] = bad[start..start + 4].try_into().unwrap();
        bad[start + 4..start + 8].copy_from_slice(&first);
        let e = Binding::parse(&bad, "b.safetensors")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("b.safetensors: tensor order: point"), "{e}");
    }

    #[test]
    fn progress_counts_every_point() {
        let done = AtomicUsize::new(0);
        Binding::bind(
            &Tet { face_weight: 0.0 },
            "tet",
            &cage(),
            &points(5000),
            &|d| {
                done.fetch_max(d, Ordering::Relaxed);
            },
        );
        assert_eq!(done.into_inner(), 5000);
    }
}
