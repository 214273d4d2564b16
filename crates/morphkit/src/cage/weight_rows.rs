//! The row product of a cage deformation, Σₖ wₖ·bₖ for one point: the basis as three f32
//! rows (x, y, z) relative to the vertex centroid, padded to 8 lanes, times the point's
//! weights, f32 (dense bindings) or i8 residuals (compressed ones). Eight independent
//! accumulators per coordinate so the loop vectorises; compiled with AVX2 and FMA where the
//! CPU has them (chosen at run time), else portable. Shared by
//! [`binding`](super::binding) and [`compressed_weights`](super::compressed_weights).

pub(super) const LANES: usize = 8;

/// The basis as a product uses it: vertex columns relative to their centroid (the weights
/// of a point's vertex columns sum to 1, so the centre is added back once), as three f32
/// rows (x, y, z) padded to a multiple of the lane count.
pub(super) struct ShiftedBasis {
    pub(super) centre: [f64; 3],
    pub(super) rows: Vec<f32>,
    pub(super) padded: usize,
}

impl ShiftedBasis {
    pub(super) fn new(basis: &[[f64; 3]], vertex_columns: usize) -> ShiftedBasis {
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
