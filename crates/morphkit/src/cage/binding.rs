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
//! The binding file ([`Binding::encode`], [`Binding::parse`]; [`binding_file`](super::binding_file))
//! is a [safetensors](crate::safetensors) file; see the README's "Cage binding file" section
//! for its tensors. Sparsification is in [`sparsify`](super::sparsify), the row products'
//! kernels in [`weight_rows`](super::weight_rows).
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
use super::weight_rows::{dense_row, ShiftedBasis};
use super::{Cage3, CageError, Coordinates3, Green3, MeanValue3};
use crate::geom::vec3::bounding_box;
use crate::geom::vec3::norm;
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
pub(super) const CHUNK: usize = 1024;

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
    pub(super) weights: Weights,
    /// The largest dropped sums of vertex and of face weights over all points (0 if dense).
    pub(super) dropped: [f64; 2],
    /// The SHA-256 (hex) of the bound points' coordinates ([`points_checksum`]), so that the
    /// binding refuses another mesh with the same vertex count; `None` in files written
    /// before it was recorded.
    pub points_sha256: Option<String>,
}

/// The SHA-256 (64 hex digits) of points' coordinates, as little-endian f64 in order: what a
/// binding records of the mesh it was made for.
pub fn points_checksum(points: &[[f64; 3]]) -> String {
    use sha2::{Digest, Sha256};
    let mut hash = Sha256::new();
    for p in points {
        for c in p {
            hash.update(c.to_le_bytes());
        }
    }
    hash.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

#[derive(Clone, Debug, PartialEq)]
pub(super) enum Weights {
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
        Binding::new(name, cage, points, k, Weights::Dense(weights))
    }

    fn new(
        name: &str,
        cage: &Cage3,
        points: &[[f64; 3]],
        columns: usize,
        weights: Weights,
    ) -> Binding {
        Binding {
            coordinates: name.to_string(),
            cage: cage.clone(),
            points: points.len(),
            columns,
            weights,
            dropped: [0.0; 2],
            points_sha256: Some(points_checksum(points)),
        }
    }

    /// Fails when `points` are not the points the binding was made for: another count, or
    /// (when the binding records it) another checksum.
    pub fn check_points(&self, points: &[[f64; 3]]) -> Result<(), CageError> {
        if points.len() != self.points {
            return Err(CageError::OtherVertexCount {
                expected: self.points,
                got: points.len(),
            });
        }
        match &self.points_sha256 {
            Some(sum) if *sum != points_checksum(points) => Err(CageError::OtherMesh {
                points: self.points,
            }),
            _ => Ok(()),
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
        Binding::new(name, cage, points, k, Weights::Compressed(compressed))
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
                "the binding's coordinates are \"{}\"; this version knows \"mvc\" and \"green\"",
                crate::number_text::shorten(&self.coordinates)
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
}

/// The largest distance between two points (the bounding-box diagonal bounds it; exact is
/// O(n²) and cages are small, but the diagonal is enough for an error bound).
fn diameter(points: &[[f64; 3]]) -> f64 {
    bounding_box(points).map_or(0.0, |[lo, hi]| {
        norm([hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]])
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::safetensors;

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
    fn sparsifying_many_chunks_equals_sparsifying_each_point_alone() {
        // Three chunks of points, the last one partial: each point's sparse row and the
        // dropped sums must be those of the point bound and sparsified alone.
        let coords = Tet { face_weight: 0.01 };
        let pts = points(2 * CHUNK + 300);
        let mut all = Binding::bind(&coords, "tet", &cage(), &pts, &|_| {});
        all.sparsify(0.05, 4);
        let mut dropped = [0.0f64; 2];
        for p in 0..pts.len() {
            let mut one = Binding::bind(&coords, "tet", &cage(), &pts[p..=p], &|_| {});
            one.sparsify(0.05, 4);
            assert_eq!(all.row(p), one.row(0), "point {p}");
            dropped = [
                dropped[0].max(one.dropped[0]),
                dropped[1].max(one.dropped[1]),
            ];
        }
        assert_eq!(all.dropped, dropped);
        assert!(dropped[0] > 0.0 && dropped[1] > 0.0);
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

    #[test]
    fn a_binding_knows_the_points_it_was_made_for() {
        let coords = Tet { face_weight: 0.01 };
        let pts = points(50);
        let b = Binding::bind(&coords, "tet", &cage(), &pts, &|_| {});
        assert_eq!(b.points_sha256.as_deref(), Some(&*points_checksum(&pts)));
        assert!(b.check_points(&pts).is_ok());
        let mut moved = pts.clone();
        moved[7][1] += 1e-9;
        assert_eq!(
            b.check_points(&moved).unwrap_err(),
            CageError::OtherMesh { points: 50 }
        );
        assert_eq!(
            b.check_points(&pts[..49]).unwrap_err(),
            CageError::OtherVertexCount {
                expected: 50,
                got: 49
            }
        );
        // A file written before the checksum was recorded is read, and checked by the count.
        let old = Binding {
            points_sha256: None,
            ..b.clone()
        };
        let bytes = old.encode();
        assert!(!bytes.windows(13).any(|w| w == b"points_sha256"));
        let back = Binding::parse(&bytes, "old.binding").unwrap();
        assert_eq!(back.points_sha256, None);
        assert!(back.check_points(&moved).is_ok());
        assert!(back.check_points(&pts[..49]).is_err());
        // A malformed checksum is an error naming the key.
        let mut bad = b.encode();
        let at = bad
            .windows(64)
            .position(|w| w == b.points_sha256.as_ref().unwrap().as_bytes());
        bad[at.unwrap()] = b'z';
        let e = Binding::parse(&bad, "bad.binding").unwrap_err();
        assert!(e.to_string().contains("points_sha256"), "{e}");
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
