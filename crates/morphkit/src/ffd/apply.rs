//! Applying a lattice to many points at once: the fast path for meshes with millions of
//! vertices.
//!
//! # Algorithm
//! Points are taken eight at a time (one SIMD register of f32 lanes, two of f64) in
//! structure-of-arrays form. For the Bernstein basis every point of a block uses every control
//! point, so the displacements are *broadcast* and the sum is contracted one axis at a time,
//! Σᵢ Bᵢ(s) Σⱼ Bⱼ(t) Σₖ Bₖ(u) Dᵢⱼₖ: for degree (3, 3, 3) that is 3·(64 + 16 + 4) = 252 fused
//! multiply-adds per point, all vector instructions. Points outside the lattice are evaluated
//! at clamped coordinates and blended back to themselves, so there is no branch per point; a
//! block wholly outside is skipped. Blocks run in parallel (rayon, chunks of 16,384 points).
//! The AVX2+FMA build of the kernel is chosen at run time; elsewhere the same code compiles
//! to the target's baseline SIMD.
//!
//! B-spline lattices gather their 4 × 4 × 4 active control points per point (local control
//! means different points use different control points), with the scalar evaluation of
//! [`Ffd::deform`], in parallel.
//!
//! The results equal [`Ffd::deform`] up to rounding in the point type (tested).

use super::lattice::Basis;
use super::map::Ffd;
use rayon::prelude::*;
use std::ops::{Add, Mul, Sub};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Points per rayon task.
const CHUNK: usize = 16_384;
/// Points per SIMD block.
const LANES: usize = 8;

/// The coordinate types the batch kernels take: f32 and f64.
pub trait Coord:
    Copy
    + Send
    + Sync
    + PartialOrd
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + 'static
{
    const ZERO: Self;
    const ONE: Self;
    fn from_f64(v: f64) -> Self;
    fn to_f64(self) -> f64;
    /// a · b + c, fused when `FMA` (the caller is compiled with FMA) else separate.
    fn madd<const FMA: bool>(a: Self, b: Self, c: Self) -> Self;
    /// The points as f32, when they are (the hand-written AVX2 kernel takes f32).
    fn as_f32(points: &mut [[Self; 3]]) -> Option<&mut [[f32; 3]]>;
}

macro_rules! coord {
    ($t:ty, $as_f32:expr) => {
        impl Coord for $t {
            const ZERO: Self = 0.0;
            const ONE: Self = 1.0;
            #[inline(always)]
            fn from_f64(v: f64) -> Self {
                v as $t
            }
            #[inline(always)]
            fn to_f64(self) -> f64 {
                self as f64
            }
            #[inline(always)]
            fn madd<const FMA: bool>(a: Self, b: Self, c: Self) -> Self {
                if FMA {
                    a.mul_add(b, c)
                } else {
                    a * b + c
                }
            }
            #[inline(always)]
            fn as_f32(points: &mut [[Self; 3]]) -> Option<&mut [[f32; 3]]> {
                $as_f32(points)
            }
        }
    };
}
coord!(f32, Some);
coord!(f64, |_| None);

/// A Bernstein lattice converted to the point type.
struct Kernel<T> {
    origin: [T; 3],
    rows: [[T; 3]; 3],
    degree: [usize; 3],
    binomial: [Vec<T>; 3],
    displacement: Vec<[T; 3]>,
}

impl Ffd {
    /// Deforms `points` in place (f64), in parallel; equals [`deform`](Self::deform) on each.
    pub fn deform_points(&self, points: &mut [[f64; 3]]) {
        self.deform_points_with_progress(points, &|_| {});
    }

    /// Deforms f32 `points` in place, in parallel: the fastest path (see the module docs).
    pub fn deform_points_f32(&self, points: &mut [[f32; 3]]) {
        self.deform_points_with_progress(points, &|_| {});
    }

    /// Deforms `points` in place, calling `progress(points done so far)` after each chunk
    /// (from worker threads, in no particular order).
    pub fn deform_points_with_progress<T: Coord>(
        &self,
        points: &mut [[T; 3]],
        progress: &(dyn Fn(usize) + Sync),
    ) {
        let done = AtomicUsize::new(0);
        let report = |n: usize| progress(done.fetch_add(n, Ordering::Relaxed) + n);
        match self.basis {
            Basis::Bernstein => {
                let kernel = self.kernel::<T>();
                points.par_chunks_mut(CHUNK).for_each(|chunk| {
                    kernel.run(chunk);
                    report(chunk.len());
                });
            }
            Basis::BSpline => points.par_chunks_mut(CHUNK).for_each(|chunk| {
                for p in chunk.iter_mut() {
                    let q = self.deform(p.map(T::to_f64));
                    *p = q.map(T::from_f64);
                }
                report(chunk.len());
            }),
        }
    }

    fn kernel<T: Coord>(&self) -> Kernel<T> {
        let c = |v: [f64; 3]| v.map(T::from_f64);
        Kernel {
            origin: c(self.origin),
            rows: self.rows.map(c),
            degree: self.divisions,
            binomial: self.divisions.map(|d| {
                (0..=d)
                    .map(|i| T::from_f64(super::bernstein::binomial(d, i)))
                    .collect()
            }),
            displacement: self.displacement.iter().map(|&d| c(d)).collect(),
        }
    }
}

impl<T: Coord> Kernel<T> {
    fn run(&self, points: &mut [[T; 3]]) {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
            if let (Some(points), Some(kernel)) = (T::as_f32(points), self.as_f32()) {
                // SAFETY: the CPU has AVX2 and FMA (checked just above).
                return unsafe { avx2::run(kernel, points) };
            }
            // SAFETY: as above.
            return unsafe { self.run_avx2(points) };
        }
        self.run_portable::<false>(points);
    }

    /// This kernel, when its type is f32.
    fn as_f32(&self) -> Option<&Kernel<f32>> {
        (self as &dyn std::any::Any).downcast_ref()
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn run_avx2(&self, points: &mut [[T; 3]]) {
        self.run_portable::<true>(points);
    }

    #[inline(always)]
    fn run_portable<const FMA: bool>(&self, points: &mut [[T; 3]]) {
        let [l, m, n] = self.degree;
        // Basis values of the three axes for one block, reused.
        let mut basis = vec![[T::ZERO; LANES]; l + m + n + 3];
        for block in points.chunks_mut(LANES) {
            self.block::<FMA>(block, &mut basis);
        }
    }

    #[inline(always)]
    fn block<const FMA: bool>(&self, block: &mut [[T; 3]], basis: &mut [[T; LANES]]) {
        let [l, m, n] = self.degree;
        let mut p = [[T::ZERO; LANES]; 3];
        for (lane, q) in block.iter().enumerate() {
            for c in 0..3 {
                p[c][lane] = q[c];
            }
        }
        for lane in block.len()..LANES {
            for c in 0..3 {
                p[c][lane] = self.origin[c];
            }
        }
        // Local coordinates, the inside mask, and clamping.
        let mut stu = [[T::ZERO; LANES]; 3];
        for (a, row) in self.rows.iter().enumerate() {
            for lane in 0..LANES {
                let d0 = p[0][lane] - self.origin[0];
                let d1 = p[1][lane] - self.origin[1];
                let d2 = p[2][lane] - self.origin[2];
                stu[a][lane] = T::madd::<FMA>(row[0], d0, T::madd::<FMA>(row[1], d1, row[2] * d2));
            }
        }
        let mut inside = [false; LANES];
        for lane in 0..LANES {
            inside[lane] = lane < block.len()
                && (0..3).all(|a| stu[a][lane] >= T::ZERO && stu[a][lane] <= T::ONE);
        }
        if !inside.iter().any(|&b| b) {
            return;
        }
        for axis in stu.iter_mut() {
            for v in axis.iter_mut() {
                *v = if *v < T::ZERO {
                    T::ZERO
                } else if *v > T::ONE {
                    T::ONE
                } else {
                    *v
                };
            }
        }
        // Bernstein values: bᵢ = C(d, i) tⁱ (1 − t)^(d − i).
        let (bs, rest) = basis.split_at_mut(l + 1);
        let (bt, bu) = rest.split_at_mut(m + 1);
        for (axis, b) in [&mut *bs, &mut *bt, &mut bu[..n + 1]]
            .into_iter()
            .enumerate()
        {
            let t = &stu[axis];
            let mut power = [T::ONE; LANES];
            for (bi, binom) in b.iter_mut().zip(&self.binomial[axis]) {
                for lane in 0..LANES {
                    bi[lane] = *binom * power[lane];
                    power[lane] = power[lane] * t[lane];
                }
            }
            let mut q = [T::ONE; LANES];
            for bi in b.iter_mut().rev() {
                for lane in 0..LANES {
                    bi[lane] = bi[lane] * q[lane];
                    q[lane] = q[lane] * (T::ONE - t[lane]);
                }
            }
        }
        // Σᵢ Bᵢ Σⱼ Bⱼ Σₖ Bₖ Dᵢⱼₖ, one axis at a time.
        let mut acc = [[T::ZERO; LANES]; 3];
        for (i, bsi) in bs.iter().enumerate() {
            let mut ai = [[T::ZERO; LANES]; 3];
            for (j, btj) in bt.iter().enumerate() {
                let mut aj = [[T::ZERO; LANES]; 3];
                let base = (i * (m + 1) + j) * (n + 1);
                for (d, buk) in self.displacement[base..base + n + 1].iter().zip(&*bu) {
                    for c in 0..3 {
                        for lane in 0..LANES {
                            aj[c][lane] = T::madd::<FMA>(buk[lane], d[c], aj[c][lane]);
                        }
                    }
                }
                for c in 0..3 {
                    for lane in 0..LANES {
                        ai[c][lane] = T::madd::<FMA>(btj[lane], aj[c][lane], ai[c][lane]);
                    }
                }
            }
            for c in 0..3 {
                for lane in 0..LANES {
                    acc[c][lane] = T::madd::<FMA>(bsi[lane], ai[c][lane], acc[c][lane]);
                }
            }
        }
        for (lane, q) in block.iter_mut().enumerate() {
            if inside[lane] {
                for c in 0..3 {
                    q[c] = p[c][lane] + acc[c][lane];
                }
            }
        }
    }
}

/// The f32 Bernstein kernel in AVX2 intrinsics: eight points per register, the displacements
/// broadcast from memory, accumulators kept in registers.
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::Kernel;
    use std::arch::x86_64::*;

    /// # Safety
    /// The CPU must have AVX2 and FMA.
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn run(k: &Kernel<f32>, points: &mut [[f32; 3]]) {
        let [l, m, n] = k.degree;
        let mut basis = vec![_mm256_setzero_ps(); l + m + n + 3];
        let (zero, one) = (_mm256_setzero_ps(), _mm256_set1_ps(1.0));
        let origin = k.origin.map(|v| _mm256_set1_ps(v));
        let rows = k.rows.map(|r| r.map(|v| _mm256_set1_ps(v)));
        // The displacements broadcast once, so the inner loop is one FMA with a memory operand.
        let displacement: Vec<[__m256; 3]> = k
            .displacement
            .iter()
            .map(|d| d.map(|v| _mm256_set1_ps(v)))
            .collect();
        for block in points.chunks_mut(8) {
            let mut xs = k.origin.map(|o| [o; 8]);
            for (lane, q) in block.iter().enumerate() {
                for c in 0..3 {
                    xs[c][lane] = q[c];
                }
            }
            let p = xs.map(|v| _mm256_loadu_ps(v.as_ptr()));
            let d: [__m256; 3] = std::array::from_fn(|c| _mm256_sub_ps(p[c], origin[c]));
            let mut mask = _mm256_castsi256_ps(_mm256_set1_epi32(-1));
            let mut stu = [zero; 3];
            for a in 0..3 {
                let r = rows[a];
                let t = _mm256_fmadd_ps(
                    r[0],
                    d[0],
                    _mm256_fmadd_ps(r[1], d[1], _mm256_mul_ps(r[2], d[2])),
                );
                mask = _mm256_and_ps(mask, _mm256_cmp_ps::<_CMP_GE_OQ>(t, zero));
                mask = _mm256_and_ps(mask, _mm256_cmp_ps::<_CMP_LE_OQ>(t, one));
                stu[a] = _mm256_min_ps(_mm256_max_ps(t, zero), one);
            }
            let valid = (1i32 << block.len()) - 1;
            if _mm256_movemask_ps(mask) & valid == 0 {
                continue;
            }
            // Bernstein values bᵢ = C(d, i) tⁱ (1 − t)^(d − i), axis by axis.
            let mut offset = 0;
            for (axis, &t) in stu.iter().enumerate() {
                let b = &mut basis[offset..offset + k.degree[axis] + 1];
                offset += b.len();
                let mut power = one;
                for (bi, &binom) in b.iter_mut().zip(&k.binomial[axis]) {
                    *bi = _mm256_mul_ps(_mm256_set1_ps(binom), power);
                    power = _mm256_mul_ps(power, t);
                }
                let (mut q, s) = (one, _mm256_sub_ps(one, t));
                for bi in b.iter_mut().rev() {
                    *bi = _mm256_mul_ps(*bi, q);
                    q = _mm256_mul_ps(q, s);
                }
            }
            let (bs, rest) = basis.split_at(l + 1);
            let (bt, bu) = rest.split_at(m + 1);
            let bu = &bu[..n + 1];
            let mut acc = [zero; 3];
            for (i, &bsi) in bs.iter().enumerate() {
                let mut ai = [zero; 3];
                for (j, &btj) in bt.iter().enumerate() {
                    let base = (i * (m + 1) + j) * (n + 1);
                    let mut aj = [zero; 3];
                    for (dk, &buk) in displacement[base..base + n + 1].iter().zip(bu) {
                        for c in 0..3 {
                            aj[c] = _mm256_fmadd_ps(buk, dk[c], aj[c]);
                        }
                    }
                    for c in 0..3 {
                        ai[c] = _mm256_fmadd_ps(btj, aj[c], ai[c]);
                    }
                }
                for c in 0..3 {
                    acc[c] = _mm256_fmadd_ps(bsi, ai[c], acc[c]);
                }
            }
            for c in 0..3 {
                let out = _mm256_add_ps(p[c], _mm256_and_ps(acc[c], mask));
                _mm256_storeu_ps(xs[c].as_mut_ptr(), out);
            }
            for (lane, q) in block.iter_mut().enumerate() {
                for c in 0..3 {
                    q[c] = xs[c][lane];
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::ffd::{Basis, Ffd, Lattice};
    use crate::sample::Rng;

    fn moved(basis: Basis, divisions: [usize; 3], seed: u64) -> Lattice {
        let mut lat = Lattice::rest(
            basis,
            [0.0, 0.0, 0.0],
            [[1.0, 0.0, 0.0], [0.1, 1.0, 0.0], [0.0, 0.2, 1.0]],
            divisions,
        )
        .unwrap();
        let mut rng = Rng::new(seed);
        for p in lat.control_points.iter_mut() {
            for c in p.iter_mut() {
                *c += 0.2 * (rng.uniform() - 0.5);
            }
        }
        lat
    }

    fn random_points(n: usize, seed: u64) -> Vec<[f64; 3]> {
        let mut rng = Rng::new(seed);
        (0..n)
            .map(|_| std::array::from_fn(|_| 1.4 * rng.uniform() - 0.2))
            .collect()
    }

    #[test]
    fn batch_equals_pointwise() {
        for (basis, divisions) in [
            (Basis::Bernstein, [3, 3, 3]),
            (Basis::Bernstein, [1, 4, 2]),
            (Basis::BSpline, [5, 3, 4]),
        ] {
            let ffd = Ffd::new(&moved(basis, divisions, 7)).unwrap();
            let pts = random_points(20_003, 3);
            let mut batch = pts.clone();
            ffd.deform_points(&mut batch);
            let mut batch32: Vec<[f32; 3]> = pts.iter().map(|p| p.map(|v| v as f32)).collect();
            ffd.deform_points_f32(&mut batch32);
            let mut inside = 0;
            for ((p, b), b32) in pts.iter().zip(&batch).zip(&batch32) {
                let exact = ffd.deform(*p);
                inside += usize::from(exact != *p);
                // Near a (moved) face, f32 rounding may put the point on the other side.
                let stu = ffd.local_coords(*p);
                let near_face = stu
                    .iter()
                    .any(|&c| c.abs() < 1e-5 || (c - 1.0).abs() < 1e-5);
                for c in 0..3 {
                    assert!((exact[c] - b[c]).abs() < 1e-13, "{basis:?} {p:?}");
                    let e32 = (exact[c] - b32[c] as f64).abs();
                    assert!(near_face || e32 < 2e-6, "{basis:?} f32 {p:?}");
                }
            }
            assert!(
                inside > 5_000,
                "the test must exercise the inside: {inside}"
            );
        }
    }

    #[test]
    fn progress_counts_every_point() {
        let ffd = Ffd::new(&moved(Basis::Bernstein, [2, 2, 2], 1)).unwrap();
        let mut pts = random_points(50_000, 5);
        let last = std::sync::atomic::AtomicUsize::new(0);
        ffd.deform_points_with_progress(&mut pts, &|done| {
            last.fetch_max(done, std::sync::atomic::Ordering::Relaxed);
        });
        assert_eq!(last.into_inner(), 50_000);
    }
}
