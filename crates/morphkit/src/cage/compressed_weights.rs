//! Cage weights compressed by spatial coherence: block-affine prediction plus 8-bit
//! residuals, so that a deformation reads about a third of the dense weights' bytes.
//!
//! Cage coordinates are smooth functions of the rest position inside the cage, so over a
//! small cluster of nearby points each weight column is nearly affine. The points are
//! ordered along a Morton (Z-order) curve of their rest positions over the bounding box
//! (21 bits per axis; the permutation is kept) and cut into blocks of B consecutive points
//! ([`DEFAULT_BLOCK`] = 128). Per block and column k, the least-squares affine fit
//! wₖ(x) ≈ aₖ + Gₖ·(x − c) over the block's points (c the block's centroid; the 3 × 3
//! normal matrix regularised by 10⁻⁹ of its mean eigenvalue, so that flat or degenerate
//! blocks still get a fit) is stored as f32. The residuals r = w − fit are quantised to
//! i8, q = round(r/sₖ) ∈ [−127, 127], with one scale per block and column,
//! sₖ = max over the block's points of |rₖ| / 127 (f32, rounded up). Per point: x − c
//! (3 f32) and its K residuals.
//!
//! One scale per *column* rather than per point: a point's largest residual is that of a
//! nearby cage vertex, whose weight curves fastest; a per-point scale gives all K columns
//! that coarse step. On the Stanford dragon the per-column scales make the bound 6–10×
//! smaller (Green: 6.7e-2 → 1.7e-4 of the diagonal at B = 64) for 4·K/B more bytes.
//!
//! A deformation with basis vectors bₖ is, per block, α = Σₖ aₖbₖ (a 3-vector),
//! Γ = Σₖ bₖGₖᵀ (3 × 3) and the scaled basis sₖbₖ, then per point
//! y = α + Γ(x − c) + Σₖ qₖ(sₖbₖ): 3·K multiply-adds on i8 residuals per point (AVX2:
//! i8 → i32 → f32 and FMA, 16 at a time) plus 15·K per block, in parallel over blocks;
//! the results are scattered through the permutation.
//!
//! - **Storage** per point: K bytes of residuals + 12 (x − c) + 4 (the permutation) +
//!   20·K/B (the block's fit and scales). With K = 290 (Green coordinates of a 98-vertex,
//!   192-face cage) and B = 128: 351 bytes instead of 1160 dense.
//! - **Build**: the weights are computed block by block in Morton order (a chunk of 16
//!   blocks per parallel task) and compressed at once: the N × K matrix is never held, the
//!   peak is the compressed size plus one chunk per thread. O(N·K) on top of the weights.
//! - **Bound**: each reconstructed weight ŵₖ = aₖ + Gₖ·(x − c) + sₖqₖ is within sₖ/2 of
//!   the f32 weight the dense storage holds (exactly, in real arithmetic; the fit is
//!   evaluated against its stored f32 values), so a moved point is within ½·Σₖ sₖ‖bₖ‖ of the
//!   dense product, bₖ the basis vectors as the product uses them (vertex positions
//!   relative to the deformed cage's centre); [`CompressedWeights::deform_into`] returns
//!   the largest over blocks. f32 rounding of either product (≈ 1e-7 of the cage's size)
//!   is not counted, as for the dense storage itself.
//! - **Failure mode**: where the weights vary fast on the scale of a block — points close
//!   to the cage's surface, or a block that the Morton curve makes straddle two distant
//!   parts of the model — the affine fit is poor, that block's scales grow and so does the
//!   bound (the largest over blocks); the result is never further than the bound says.
//!
//! ```
//! use morphkit::cage::compressed_weights::CompressedWeights;
//! let pts: Vec<[f64; 3]> = (0..1000).map(|i| [(i % 10) as f64, (i / 10 % 10) as f64, (i / 100) as f64]).collect();
//! // Two smooth "weights" of the position.
//! let f = |p: usize, w: &mut [f64]| {
//!     let x = pts[p];
//!     w[0] = 1.0 / (1.0 + x[0] + x[1]);
//!     w[1] = 1.0 - w[0];
//! };
//! let c = CompressedWeights::build(&pts, 2, 64, &f, &|_| {});
//! let mut w = [0.0; 2];
//! f(123, &mut w);
//! let (got, steps) = (c.row(123), c.scales(123));
//! assert!((got[0] - w[0] as f32).abs() <= steps[0] / 2.0 + 1e-7);
//! ```

use super::weight_rows::{dense_row, RowWeight};
use crate::geom::vec3::bounding_box;
use crate::safetensors::{self, Data};
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Points per block (B) by default. Measured on the Stanford dragon in its 98-vertex box
/// cage with Green coordinates (K = 290), bytes per point / deformation / bound (relative
/// to the diagonal): B = 32: 487 / 50 ms / 1.3e-4; 64: 397 / 42 ms / 1.7e-4; 128: 351 /
/// 34 ms / 2.0e-4; 256: 329 / (noisy) / 4.8e-4 (2 shared cores, load ≈ 2). 128 reads the
/// fewest bytes before the bound grows fast.
pub const DEFAULT_BLOCK: usize = 128;

/// Blocks per parallel task.
const BLOCKS_PER_TASK: usize = 16;

/// The weights of N points on K columns, compressed (see the module doc).
#[derive(Clone, Debug, PartialEq)]
pub struct CompressedWeights {
    columns: usize,
    block: usize,
    /// `order[i]`: the model point stored i-th (Morton order of the rest positions).
    order: Vec<u32>,
    /// `rank[p]`: where model point p is stored (the inverse of `order`).
    rank: Vec<u32>,
    /// Per block, 4 rows of K: the fit's constant a, then its gradient's x, y, z parts.
    fits: Vec<f32>,
    /// Per block, K: each column's residual scale s.
    scales: Vec<f32>,
    /// Per stored point: its rest position minus its block's centroid.
    offsets: Vec<[f32; 3]>,
    /// Per stored point, K: the residuals r/s, rounded.
    residuals: Vec<i8>,
}

/// The tensors of a compressed binding, borrowed for encoding.
pub type Tensors<'a> = Vec<(&'static str, Vec<usize>, Data<'a>)>;

impl CompressedWeights {
    /// Compresses the weights of the model points at rest positions `points` (K =
    /// `columns` per point), in blocks of `block` points; `weights(p, out)` writes the K
    /// weights of model point p. Calls `progress(points done)` as tasks finish.
    ///
    /// # Panics
    /// If `block` is 0.
    pub fn build(
        points: &[[f64; 3]],
        columns: usize,
        block: usize,
        weights: &(dyn Fn(usize, &mut [f64]) + Sync),
        progress: &(dyn Fn(usize) + Sync),
    ) -> CompressedWeights {
        assert!(block > 0, "a block holds at least one point");
        let n = points.len();
        let k = columns;
        let order = morton_order(points);
        let blocks = n.div_ceil(block);
        let mut fits = vec![0f32; blocks * 4 * k];
        let mut scales = vec![0f32; blocks * k];
        let mut offsets = vec![[0f32; 3]; n];
        let mut residuals = vec![0i8; n * k];
        let task = BLOCKS_PER_TASK * block;
        let done = AtomicUsize::new(0);
        residuals
            .par_chunks_mut((task * k).max(1))
            .zip(scales.par_chunks_mut((BLOCKS_PER_TASK * k).max(1)))
            .zip(offsets.par_chunks_mut(task))
            .zip(fits.par_chunks_mut((BLOCKS_PER_TASK * 4 * k).max(1)))
            .zip(order.par_chunks(task))
            .for_each(|((((res, sc), off), fit), ids)| {
                let mut w = vec![0f64; block * k];
                for (b, ids) in ids.chunks(block).enumerate() {
                    let m = ids.len();
                    for (row, &p) in w.chunks_exact_mut(k.max(1)).zip(ids) {
                        weights(p as usize, row);
                        // The dense storage's f32 weights: the bound is relative to them.
                        for v in row.iter_mut() {
                            *v = *v as f32 as f64;
                        }
                    }
                    let pts: Vec<[f64; 3]> = ids.iter().map(|&p| points[p as usize]).collect();
                    compress_block(
                        &pts,
                        &mut w[..m * k],
                        k,
                        &mut fit[b * 4 * k..(b + 1) * 4 * k],
                        &mut sc[b * k..(b + 1) * k],
                        &mut off[b * block..b * block + m],
                        &mut res[b * block * k..(b * block + m) * k],
                    );
                }
                progress(done.fetch_add(ids.len(), Ordering::Relaxed) + ids.len());
            });
        let parts = (fits, scales, offsets, residuals);
        CompressedWeights::from_parts(columns, block, order, parts).expect("sorted indices")
    }

    /// The weights from their parts, checking that `order` is a permutation (the scatter
    /// of [`CompressedWeights::deform_into`] relies on it); shapes are the caller's.
    fn from_parts(
        columns: usize,
        block: usize,
        order: Vec<u32>,
        (fits, scales, offsets, residuals): (Vec<f32>, Vec<f32>, Vec<[f32; 3]>, Vec<i8>),
    ) -> Result<CompressedWeights, String> {
        let n = order.len();
        let rank = inverse(&order);
        if let Some(p) = rank.iter().position(|&r| r == u32::MAX) {
            return Err(format!(
                "tensor order: point {p} is missing (expected a permutation of 0..{n})"
            ));
        }
        Ok(CompressedWeights {
            columns,
            block,
            order,
            rank,
            fits,
            scales,
            offsets,
            residuals,
        })
    }

    /// Points per block (B).
    pub fn block(&self) -> usize {
        self.block
    }

    /// The residual scales sₖ of the block model point `p` is in: each reconstructed weight
    /// ŵₖ of the point is within sₖ/2 of the f32 weight it stands for.
    pub fn scales(&self, p: usize) -> &[f32] {
        let b = self.rank[p] as usize / self.block;
        &self.scales[b * self.columns..(b + 1) * self.columns]
    }

    /// Bytes held: residuals, offsets, block fits and scales, and the permutation (not its
    /// inverse, which is derived).
    pub fn stored_bytes(&self) -> usize {
        self.residuals.len()
            + 12 * self.offsets.len()
            + 4 * (self.fits.len() + self.scales.len() + self.order.len())
    }

    /// The reconstructed weights of model point `p`.
    pub fn row(&self, p: usize) -> Vec<f32> {
        let k = self.columns;
        let i = self.rank[p] as usize;
        let fit = &self.fits[i / self.block * 4 * k..][..4 * k];
        let s = self.scales(p);
        let d = self.offsets[i];
        (0..k)
            .map(|j| {
                let f = fit[j] as f64
                    + (0..3)
                        .map(|c| fit[(c + 1) * k + j] as f64 * d[c] as f64)
                        .sum::<f64>();
                (f + s[j] as f64 * self.residuals[i * k + j] as f64) as f32
            })
            .collect()
    }

    /// The moved points, `out[p]` for model point p: `rows` holds the K basis vectors as
    /// x, y, z rows of `padded` f32 entries each, relative to `centre`, which is added back.
    /// Returns the bound on their distance from the dense product: the largest over blocks
    /// of ½·Σₖ sₖ‖bₖ‖.
    pub fn deform_into(
        &self,
        rows: &[f32],
        padded: usize,
        centre: [f64; 3],
        out: &mut [[f64; 3]],
    ) -> f64 {
        assert_eq!(out.len(), self.order.len());
        let k = self.columns;
        let norms: Vec<f32> = (0..k)
            .map(|j| {
                let v = [rows[j], rows[padded + j], rows[2 * padded + j]];
                (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
            })
            .collect();
        let out = Scatter(out.as_mut_ptr());
        let blocks = self.order.len().div_ceil(self.block);
        (0..blocks)
            .into_par_iter()
            .with_min_len(BLOCKS_PER_TASK)
            .map_init(
                || vec![0f32; 3 * padded],
                |scaled, b| {
                    let fit = &self.fits[b * 4 * k..(b + 1) * 4 * k];
                    let s = &self.scales[b * k..(b + 1) * k];
                    let alpha = dense_row(&fit[..k], rows, padded);
                    let g: [[f32; 3]; 3] = std::array::from_fn(|c| {
                        dense_row(&fit[(c + 1) * k..(c + 2) * k], rows, padded)
                    });
                    // The basis scaled by the block's residual scales: Σₖ qₖ(sₖbₖ).
                    for c in 0..3 {
                        for j in 0..k {
                            scaled[c * padded + j] = s[j] * rows[c * padded + j];
                        }
                    }
                    let range = b * self.block..((b + 1) * self.block).min(self.order.len());
                    for i in range {
                        let d = self.offsets[i];
                        let q = dense_row(&self.residuals[i * k..(i + 1) * k], scaled, padded);
                        let y: [f64; 3] = std::array::from_fn(|c| {
                            let v =
                                alpha[c] + g[0][c] * d[0] + g[1][c] * d[1] + g[2][c] * d[2] + q[c];
                            centre[c] + v as f64
                        });
                        // SAFETY: `order` is a permutation of 0..N (checked when built or
                        // parsed) and `out` has N entries, so each entry is written once,
                        // by one task.
                        unsafe { out.write(self.order[i] as usize, y) };
                    }
                    0.5 * s
                        .iter()
                        .zip(&norms)
                        .map(|(&s, &n)| s as f64 * n as f64)
                        .sum::<f64>()
                },
            )
            .reduce(|| 0.0, f64::max)
    }

    /// The tensors of the binding file (see the README's "Cage binding file").
    pub fn tensors(&self) -> Tensors<'_> {
        let n = self.order.len();
        let k = self.columns;
        vec![
            ("order", vec![n], Data::U32(&self.order)),
            (
                "block_fits",
                vec![self.fits.len() / (4 * k).max(1), 4, k],
                Data::F32(&self.fits),
            ),
            (
                "point_offsets",
                vec![n, 3],
                Data::F32(self.offsets.as_flattened()),
            ),
            (
                "block_scales",
                vec![self.scales.len() / k.max(1), k],
                Data::F32(&self.scales),
            ),
            ("residuals", vec![n, k], Data::I8(&self.residuals)),
        ]
    }

    /// Reads the tensors of [`CompressedWeights::tensors`] for `points` × `columns` weights in
    /// blocks of `block`; the message names the offending tensor.
    pub fn parse(
        f: &safetensors::File,
        points: usize,
        columns: usize,
        block: usize,
    ) -> Result<CompressedWeights, safetensors::SafetensorsError> {
        if block == 0 {
            return Err("__metadata__.block_size is 0, expected ≥ 1".into());
        }
        let n = points;
        let k = columns;
        let order = f.get("order").and_then(|t| t.u32s(&[Some(n)], n))?;
        let blocks = n.div_ceil(block);
        let fits = f
            .get("block_fits")
            .and_then(|t| t.f32s(&[Some(blocks), Some(4), Some(k)]))?;
        let offsets = f
            .get("point_offsets")
            .and_then(|t| t.f32s(&[Some(n), Some(3)]))?;
        let scales = f
            .get("block_scales")
            .and_then(|t| t.f32s(&[Some(blocks), Some(k)]))?;
        if let Some(i) = scales.iter().position(|&s| s < 0.0) {
            return Err(format!(
                "tensor block_scales: value {i} is {}, expected ≥ 0",
                scales[i]
            )
            .into());
        }
        let residuals = f
            .get("residuals")
            .and_then(|t| t.i8s(&[Some(n), Some(k)]))?;
        let offsets = offsets
            .chunks_exact(3)
            .map(|d| [d[0], d[1], d[2]])
            .collect();
        Ok(CompressedWeights::from_parts(
            columns,
            block,
            order,
            (fits, scales, offsets, residuals),
        )?)
    }
}

/// The output of [`CompressedWeights::deform_into`], written by index from several tasks.
struct Scatter(*mut [f64; 3]);

// SAFETY: the tasks write disjoint entries (see the one use).
unsafe impl Sync for Scatter {}

impl Scatter {
    /// # Safety
    /// `i` is in bounds and no other task writes entry `i`.
    unsafe fn write(&self, i: usize, v: [f64; 3]) {
        unsafe { *self.0.add(i) = v };
    }
}

/// The inverse of a permutation of 0..n; `u32::MAX` for an index `order` misses (repeats
/// then exist, since `order` has n entries, each below n).
fn inverse(order: &[u32]) -> Vec<u32> {
    let mut rank = vec![u32::MAX; order.len()];
    for (i, &p) in order.iter().enumerate() {
        rank[p as usize] = i as u32;
    }
    rank
}

/// The points' indices sorted by the Morton code of their positions over the bounding box
/// (21 bits per axis; ties by index).
pub fn morton_order(points: &[[f64; 3]]) -> Vec<u32> {
    let Some([lo, hi]) = bounding_box(points) else {
        return Vec::new();
    };
    let cells = ((1u64 << 21) - 1) as f64;
    let scale: [f64; 3] = std::array::from_fn(|c| {
        if hi[c] > lo[c] {
            cells / (hi[c] - lo[c])
        } else {
            0.0
        }
    });
    let mut keyed: Vec<(u64, u32)> = points
        .par_iter()
        .enumerate()
        .map(|(i, p)| {
            let cell = |c: usize| ((p[c] - lo[c]) * scale[c]).clamp(0.0, cells) as u64;
            (
                spread(cell(0)) | spread(cell(1)) << 1 | spread(cell(2)) << 2,
                i as u32,
            )
        })
        .collect();
    keyed.par_sort_unstable();
    keyed.into_iter().map(|(_, i)| i).collect()
}

/// The low 21 bits of `v` moved to every third bit.
fn spread(v: u64) -> u64 {
    let mut x = v & 0x1f_ffff;
    x = (x | x << 32) & 0x001f_0000_0000_ffff;
    x = (x | x << 16) & 0x001f_0000_ff00_00ff;
    x = (x | x << 8) & 0x100f_00f0_0f00_f00f;
    x = (x | x << 4) & 0x10c3_0c30_c30c_30c3;
    x = (x | x << 2) & 0x1249_2492_4924_9249;
    x
}

/// One block: `w` holds the m × k (f32-exact) weights of its m points `pts`, row-major
/// (overwritten with the residuals); writes the fit (4 rows of k), the columns' residual
/// scales, the points' offsets from the centroid and their quantised residuals. Every loop
/// runs over the columns innermost, contiguously, so that it vectorises.
fn compress_block(
    pts: &[[f64; 3]],
    w: &mut [f64],
    k: usize,
    fit: &mut [f32],
    scales: &mut [f32],
    offsets: &mut [[f32; 3]],
    residuals: &mut [i8],
) {
    let m = pts.len() as f64;
    let c: [f64; 3] = std::array::from_fn(|a| pts.iter().map(|p| p[a]).sum::<f64>() / m);
    for (o, p) in offsets.iter_mut().zip(pts) {
        *o = std::array::from_fn(|a| (p[a] - c[a]) as f32);
    }
    // Least squares over [1, d] with d the stored (f32) offsets, centred on their mean:
    // G = S⁻¹ Σᵢ (dᵢ − d̄)(wᵢ − w̄), a = w̄ − G·d̄.
    let d: Vec<[f64; 3]> = offsets.iter().map(|o| o.map(f64::from)).collect();
    let mean: [f64; 3] = std::array::from_fn(|a| d.iter().map(|v| v[a]).sum::<f64>() / m);
    let mut s = [[0.0; 3]; 3];
    for v in &d {
        for a in 0..3 {
            for b in 0..3 {
                s[a][b] += (v[a] - mean[a]) * (v[b] - mean[b]);
            }
        }
    }
    let inv = regularised_inverse(s);
    let mut avg = vec![0.0; k];
    for row in w.chunks_exact(k) {
        for (a, &x) in avg.iter_mut().zip(row) {
            *a += x;
        }
    }
    avg.iter_mut().for_each(|a| *a /= m);
    let mut t = vec![[0.0; 3]; k];
    for (row, v) in w.chunks_exact(k).zip(&d) {
        let e = [v[0] - mean[0], v[1] - mean[1], v[2] - mean[2]];
        for ((t, &x), &a) in t.iter_mut().zip(row).zip(&avg) {
            let y = x - a;
            t[0] += e[0] * y;
            t[1] += e[1] * y;
            t[2] += e[2] * y;
        }
    }
    // The stored (f32) fit; the residuals are taken against it.
    let (a0, g) = fit.split_at_mut(k);
    let (gx, rest) = g.split_at_mut(k);
    let (gy, gz) = rest.split_at_mut(k);
    for j in 0..k {
        let g: [f64; 3] = std::array::from_fn(|a| (0..3).map(|b| inv[a][b] * t[j][b]).sum());
        a0[j] = (avg[j] - (0..3).map(|a| g[a] * mean[a]).sum::<f64>()) as f32;
        [gx[j], gy[j], gz[j]] = g.map(|g| g as f32);
    }
    let mut big = vec![0.0f64; k];
    for (row, v) in w.chunks_exact_mut(k).zip(&d) {
        for j in 0..k {
            let f = a0[j] as f64 + gx[j] as f64 * v[0] + gy[j] as f64 * v[1] + gz[j] as f64 * v[2];
            row[j] -= f;
            let r = row[j].abs();
            big[j] = if r > big[j] { r } else { big[j] };
        }
    }
    for ((s, b), inv) in scales.iter_mut().zip(&big).zip(avg.iter_mut()) {
        *s = residual_scale(*b);
        // avg now holds 1/s (0 where s = 0: every residual there is 0).
        *inv = if *s > 0.0 { 1.0 / *s as f64 } else { 0.0 };
    }
    for (q, row) in residuals.chunks_exact_mut(k).zip(w.chunks_exact(k)) {
        for ((q, &r), &inv) in q.iter_mut().zip(row).zip(&avg) {
            // |r·inv| ≤ 127 by the scale's choice, up to rounding, hence the clamp; rounded
            // half away from zero (`as` truncates).
            let x = (r * inv).clamp(-127.0, 127.0);
            *q = (x + 0.5f64.copysign(x)) as i8;
        }
    }
}

impl RowWeight for i8 {
    #[cfg(target_arch = "x86_64")]
    unsafe fn row_avx2(q: &[i8], rows: &[f32], padded: usize) -> [f32; 3] {
        // SAFETY: the caller checked the CPU.
        unsafe { residual_row_avx2(q, rows, padded) }
    }
}

/// 16 residuals at a time: i8 → i32 → f32, three FMAs per 8 into two sets of accumulators.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn residual_row_avx2(q: &[i8], rows: &[f32], padded: usize) -> [f32; 3] {
    use std::arch::x86_64::*;
    assert!(rows.len() >= 3 * padded && padded >= q.len());
    let (bx, by, bz) = (
        rows.as_ptr(),
        rows[padded..].as_ptr(),
        rows[2 * padded..].as_ptr(),
    );
    let mut acc = [_mm256_setzero_ps(); 6];
    let full = q.len() / 16 * 16;
    let mut o = 0;
    // SAFETY: o + 16 ≤ q.len() ≤ padded, so every load is inside `q` and the rows.
    unsafe {
        while o < full {
            let v = _mm_loadu_si128(q.as_ptr().add(o) as *const __m128i);
            let lo = _mm256_cvtepi32_ps(_mm256_cvtepi8_epi32(v));
            let hi = _mm256_cvtepi32_ps(_mm256_cvtepi8_epi32(_mm_srli_si128::<8>(v)));
            acc[0] = _mm256_fmadd_ps(lo, _mm256_loadu_ps(bx.add(o)), acc[0]);
            acc[1] = _mm256_fmadd_ps(lo, _mm256_loadu_ps(by.add(o)), acc[1]);
            acc[2] = _mm256_fmadd_ps(lo, _mm256_loadu_ps(bz.add(o)), acc[2]);
            acc[3] = _mm256_fmadd_ps(hi, _mm256_loadu_ps(bx.add(o + 8)), acc[3]);
            acc[4] = _mm256_fmadd_ps(hi, _mm256_loadu_ps(by.add(o + 8)), acc[4]);
            acc[5] = _mm256_fmadd_ps(hi, _mm256_loadu_ps(bz.add(o + 8)), acc[5]);
            o += 16;
        }
    }
    let sum = |a: __m256, b: __m256| {
        let mut l = [0f32; 8];
        // SAFETY: `l` holds 8 f32.
        unsafe { _mm256_storeu_ps(l.as_mut_ptr(), _mm256_add_ps(a, b)) };
        l.iter().sum::<f32>()
    };
    let mut out = [
        sum(acc[0], acc[3]),
        sum(acc[1], acc[4]),
        sum(acc[2], acc[5]),
    ];
    for j in full..q.len() {
        let v = q[j] as f32;
        out[0] += v * rows[j];
        out[1] += v * rows[padded + j];
        out[2] += v * rows[2 * padded + j];
    }
    out
}

/// The smallest f32 s with 127·s ≥ `big`, so that every |r| ≤ `big` rounds to an i8 in
/// [−127, 127] with an error ≤ s/2.
fn residual_scale(big: f64) -> f32 {
    let mut s = (big / 127.0) as f32;
    while (s as f64) * 127.0 < big {
        // The next f32 up (s ≥ 0 and finite here).
        s = f32::from_bits(s.to_bits() + 1);
    }
    s
}

/// (S + λI)⁻¹ for a symmetric positive semi-definite 3 × 3 S, λ = 10⁻⁹ of its mean
/// eigenvalue (0 for S = 0: the fit is then constant).
fn regularised_inverse(mut s: [[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let trace = s[0][0] + s[1][1] + s[2][2];
    if trace.is_nan() || trace <= 0.0 {
        return [[0.0; 3]; 3];
    }
    for (a, row) in s.iter_mut().enumerate() {
        row[a] += 1e-9 * trace / 3.0;
    }
    let cof = |a: usize, b: usize| {
        let (r0, r1) = ((a + 1) % 3, (a + 2) % 3);
        let (c0, c1) = ((b + 1) % 3, (b + 2) % 3);
        s[r0][c0] * s[r1][c1] - s[r0][c1] * s[r1][c0]
    };
    let det = (0..3).map(|b| s[0][b] * cof(0, b)).sum::<f64>();
    std::array::from_fn(|a| std::array::from_fn(|b| cof(b, a) / det))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn morton_order_is_a_permutation_that_keeps_neighbours_together() {
        let pts: Vec<[f64; 3]> = (0..512)
            .map(|i| [(i % 8) as f64, (i / 8 % 8) as f64, (i / 64) as f64])
            .collect();
        let order = morton_order(&pts);
        let rank = inverse(&order);
        assert!(rank.iter().all(|&r| r != u32::MAX));
        // Each run of 8 in Morton order is a 2 × 2 × 2 cube of the grid.
        for run in order.chunks(8) {
            let span = |c: usize| {
                let x = run.iter().map(|&i| pts[i as usize][c]);
                x.clone().fold(f64::MIN, f64::max) - x.fold(f64::MAX, f64::min)
            };
            assert_eq!([span(0), span(1), span(2)], [1.0; 3], "{run:?}");
        }
    }

    #[test]
    fn affine_weights_compress_exactly_and_others_within_half_a_step() {
        let pts: Vec<[f64; 3]> = (0..1000)
            .map(|i| {
                let t = i as f64 * 0.618;
                [t.sin(), (1.3 * t).cos(), (0.7 * t).sin() * 0.5]
            })
            .collect();
        // Column 0 affine, column 1 smooth, column 2 rough.
        let f = |p: usize, w: &mut [f64]| {
            let x = pts[p];
            w[0] = 0.5 + 2.0 * x[0] - x[2];
            w[1] = (x[0] * x[1]).exp();
            w[2] = (40.0 * x[2]).sin();
        };
        let c = CompressedWeights::build(&pts, 3, 32, &f, &|_| {});
        assert_eq!(c.stored_bytes(), 1000 * (3 + 16) + 32 * 3 * 5 * 4);
        let mut w = [0.0; 3];
        for p in 0..pts.len() {
            f(p, &mut w);
            let got = c.row(p);
            let s = c.scales(p);
            for j in 0..3 {
                let want = w[j] as f32;
                let err = (got[j] - want).abs();
                assert!(err <= s[j] / 2.0 + 2e-7 * want.abs().max(1.0), "{p} {j}");
            }
        }
        // The rough column needs the coarsest steps; the affine one is near f32 rounding.
        let max = |j: usize| {
            c.scales
                .iter()
                .skip(j)
                .step_by(3)
                .fold(0f32, |a, &b| a.max(b))
        };
        assert!(
            max(2) > max(1) && max(1) > max(0),
            "{} {} {}",
            max(0),
            max(1),
            max(2)
        );
        assert!(max(0) * 127.0 < 1e-5, "{}", max(0));
    }

    #[test]
    fn residual_row_matches_the_portable_product() {
        let k = 37;
        let padded = 40;
        let q: Vec<i8> = (0..k).map(|j| ((j * 53) % 255) as i8).collect();
        let rows: Vec<f32> = (0..3 * padded).map(|i| (i as f32 * 0.37).sin()).collect();
        let fast = dense_row(&q, &rows, padded);
        let slow = super::super::weight_rows::dense_row_portable(&q, &rows, padded);
        for c in 0..3 {
            assert!((fast[c] - slow[c]).abs() < 1e-3, "{fast:?} {slow:?}");
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]
        /// Every reconstructed weight is within half its step of the f32 weight, for any
        /// block size (partial last blocks, single-point blocks) and any point cloud.
        #[test]
        fn reconstruction_is_within_half_a_step(seed in 0u64..1000, n in 1usize..400,
                                                block in 1usize..160, spread in 1e-3f64..1e3) {
            let mut rng = crate::random::Rng::new(seed);
            let pts: Vec<[f64; 3]> = (0..n)
                .map(|_| [rng.normal() * spread, rng.uniform() * spread, rng.normal() * spread])
                .collect();
            let f = |p: usize, w: &mut [f64]| {
                let x = pts[p].map(|c| c / spread);
                w[0] = (x[0] * x[1]).sin();
                w[1] = 1.0 / (2.0 + x[2] * x[2]);
                w[2] = 3.0 * x[0] - x[1] + 0.25;
                w[3] = 1e-9 * x[2];
            };
            let c = CompressedWeights::build(&pts, 4, block, &f, &|_| {});
            let mut w = [0.0; 4];
            for p in 0..n {
                f(p, &mut w);
                let (got, s) = (c.row(p), c.scales(p));
                for j in 0..4 {
                    let want = w[j] as f32;
                    // row() rounds the reconstruction to f32: half an ulp of the result.
                    let slack = 1e-7 * want.abs().max(got[j].abs()) + f32::MIN_POSITIVE;
                    prop_assert!((got[j] - want).abs() <= s[j] / 2.0 + slack,
                        "point {} column {}: {} vs {} (step {})", p, j, got[j], want, s[j]);
                }
            }
        }
    }

    #[test]
    fn residual_scale_covers_its_range() {
        for big in [0.0, 1e-30, 1e-7, 0.3, 1.0, 123.456] {
            let s = residual_scale(big);
            assert!(s as f64 * 127.0 >= big);
            assert!(s as f64 * 127.0 <= big * (1.0 + 1e-6) + 1e-40);
        }
    }
}
