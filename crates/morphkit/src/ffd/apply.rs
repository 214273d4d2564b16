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

use super::deformation::Ffd;
use super::lattice::Basis;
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
    /// The points as f32, when they are (for the hand-written AVX2 kernels).
    fn as_f32(points: &mut [[Self; 3]]) -> Option<&mut [[f32; 3]]>;
    /// The points as f64, when they are.
    fn as_f64(points: &mut [[Self; 3]]) -> Option<&mut [[f64; 3]]>;
}

macro_rules! coord {
    ($t:ty, $as_f32:expr, $as_f64:expr) => {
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
            #[inline(always)]
            fn as_f64(points: &mut [[Self; 3]]) -> Option<&mut [[f64; 3]]> {
                $as_f64(points)
            }
        }
    };
}
coord!(f32, Some, |_| None);
coord!(f64, |_| None, Some);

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

    /// The deformed copy of `points` in a new Vec, in one parallel pass: each chunk is copied
    /// into the output and deformed there while it is in cache, and the output's pages are
    /// first touched by the threads that fill them (a copy followed by
    /// [`deform_points`](Self::deform_points) reads and writes the points twice, and faults
    /// every page from one thread). Equals that copy-then-deform exactly.
    pub fn deformed_points<T: Coord>(&self, points: &[[T; 3]]) -> Vec<[T; 3]> {
        let mut out = crate::buffer::zeroed([T::ZERO; 3], points.len());
        let kernel = matches!(self.basis, Basis::Bernstein).then(|| self.kernel::<T>());
        out.par_chunks_mut(CHUNK)
            .zip(points.par_chunks(CHUNK))
            .for_each(|(o, i)| {
                o.copy_from_slice(i);
                match &kernel {
                    Some(k) => k.run(o),
                    None => {
                        for p in o.iter_mut() {
                            *p = self.deform(p.map(T::to_f64)).map(T::from_f64);
                        }
                    }
                }
            });
        out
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
            let any = self as &dyn std::any::Any;
            // SAFETY (all three): the CPU has AVX2 and FMA (checked just above).
            if let (Some(k), Some(p)) = (any.downcast_ref(), T::as_f32(points)) {
                return unsafe { avx2::run::<avx2::F32x8>(k, p) };
            }
            if let (Some(k), Some(p)) = (any.downcast_ref(), T::as_f64(points)) {
                return unsafe { avx2::run::<avx2::F64x4>(k, p) };
            }
            return unsafe { self.run_avx2(points) };
        }
        self.run_portable::<false>(points);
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

/// The Bernstein kernel in AVX2 intrinsics, written once over a lane type (8 × f32 or
/// 4 × f64 per register): the displacements broadcast once, accumulators in registers.
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::{Coord, Kernel};
    use std::arch::x86_64::*;

    /// One AVX register of coordinates. Every method needs AVX2 and FMA.
    pub(super) trait Lanes: Copy {
        type Scalar: Coord;
        const N: usize;
        unsafe fn splat(v: Self::Scalar) -> Self;
        unsafe fn load(p: &[Self::Scalar]) -> Self;
        unsafe fn store(self, p: &mut [Self::Scalar]);
        unsafe fn add(self, o: Self) -> Self;
        unsafe fn sub(self, o: Self) -> Self;
        unsafe fn mul(self, o: Self) -> Self;
        /// self · b + c.
        unsafe fn fmadd(self, b: Self, c: Self) -> Self;
        unsafe fn min(self, o: Self) -> Self;
        unsafe fn max(self, o: Self) -> Self;
        unsafe fn and(self, o: Self) -> Self;
        /// All-ones lanes where lo ≤ self ≤ hi.
        unsafe fn within(self, lo: Self, hi: Self) -> Self;
        /// One bit per lane of a mask.
        unsafe fn bits(self) -> i32;
    }

    macro_rules! lanes {
        ($name:ident, $reg:ty, $t:ty, $n:expr, $set1:ident, $loadu:ident, $storeu:ident,
         $add:ident, $sub:ident, $mul:ident, $fmadd:ident, $min:ident, $max:ident, $and:ident,
         $cmp:ident, $movemask:ident) => {
            #[derive(Clone, Copy)]
            pub(super) struct $name($reg);
            impl Lanes for $name {
                type Scalar = $t;
                const N: usize = $n;
                #[inline(always)]
                unsafe fn splat(v: $t) -> Self {
                    Self($set1(v))
                }
                #[inline(always)]
                unsafe fn load(p: &[$t]) -> Self {
                    assert!(p.len() >= $n);
                    Self($loadu(p.as_ptr()))
                }
                #[inline(always)]
                unsafe fn store(self, p: &mut [$t]) {
                    assert!(p.len() >= $n);
                    $storeu(p.as_mut_ptr(), self.0)
                }
                #[inline(always)]
                unsafe fn add(self, o: Self) -> Self {
                    Self($add(self.0, o.0))
                }
                #[inline(always)]
                unsafe fn sub(self, o: Self) -> Self {
                    Self($sub(self.0, o.0))
                }
                #[inline(always)]
                unsafe fn mul(self, o: Self) -> Self {
                    Self($mul(self.0, o.0))
                }
                #[inline(always)]
                unsafe fn fmadd(self, b: Self, c: Self) -> Self {
                    Self($fmadd(self.0, b.0, c.0))
                }
                #[inline(always)]
                unsafe fn min(self, o: Self) -> Self {
                    Self($min(self.0, o.0))
                }
                #[inline(always)]
                unsafe fn max(self, o: Self) -> Self {
                    Self($max(self.0, o.0))
                }
                #[inline(always)]
                unsafe fn and(self, o: Self) -> Self {
                    Self($and(self.0, o.0))
                }
                #[inline(always)]
                unsafe fn within(self, lo: Self, hi: Self) -> Self {
                    Self($and(
                        $cmp::<_CMP_GE_OQ>(self.0, lo.0),
                        $cmp::<_CMP_LE_OQ>(self.0, hi.0),
                    ))
                }
                #[inline(always)]
                unsafe fn bits(self) -> i32 {
                    $movemask(self.0)
                }
            }
        };
    }
    lanes!(
        F32x8,
        __m256,
        f32,
        8,
        _mm256_set1_ps,
        _mm256_loadu_ps,
        _mm256_storeu_ps,
        _mm256_add_ps,
        _mm256_sub_ps,
        _mm256_mul_ps,
        _mm256_fmadd_ps,
        _mm256_min_ps,
        _mm256_max_ps,
        _mm256_and_ps,
        _mm256_cmp_ps,
        _mm256_movemask_ps
    );
    lanes!(
        F64x4,
        __m256d,
        f64,
        4,
        _mm256_set1_pd,
        _mm256_loadu_pd,
        _mm256_storeu_pd,
        _mm256_add_pd,
        _mm256_sub_pd,
        _mm256_mul_pd,
        _mm256_fmadd_pd,
        _mm256_min_pd,
        _mm256_max_pd,
        _mm256_and_pd,
        _mm256_cmp_pd,
        _mm256_movemask_pd
    );

    /// # Safety
    /// The CPU must have AVX2 and FMA.
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn run<V: Lanes>(k: &Kernel<V::Scalar>, points: &mut [[V::Scalar; 3]]) {
        type S<V> = <V as Lanes>::Scalar;
        let [l, m, n] = k.degree;
        let zero = V::splat(S::<V>::ZERO);
        let one = V::splat(S::<V>::ONE);
        // Two registers of points at a time, so that each step of the contraction has six
        // independent FMA chains (one per coordinate and register) to hide FMA latency.
        const G: usize = 2;
        let mut basis = vec![[zero; G]; l + m + n + 3];
        let origin = k.origin.map(|v| V::splat(v));
        let rows = k.rows.map(|r| r.map(|v| V::splat(v)));
        let all = V::splat(S::<V>::ZERO).within(zero, one); // all lanes set
                                                            // The displacements broadcast once, so the inner loop is one FMA with a memory operand.
        let displacement: Vec<[V; 3]> = k
            .displacement
            .iter()
            .map(|d| d.map(|v| V::splat(v)))
            .collect();
        let mut xs = [[[S::<V>::ZERO; 8]; 3]; G];
        for block in points.chunks_mut(V::N * G) {
            let mut p = [[zero; 3]; G];
            let mut mask = [all; G];
            let mut stu = [[zero; 3]; G];
            let mut any = false;
            for g in 0..G {
                let part = block.chunks(V::N).nth(g).unwrap_or(&[]);
                for c in 0..3 {
                    xs[g][c] = [k.origin[c]; 8];
                }
                for (lane, q) in part.iter().enumerate() {
                    for c in 0..3 {
                        xs[g][c][lane] = q[c];
                    }
                }
                p[g] = [V::load(&xs[g][0]), V::load(&xs[g][1]), V::load(&xs[g][2])];
                let d: [V; 3] = std::array::from_fn(|c| p[g][c].sub(origin[c]));
                for a in 0..3 {
                    let r = rows[a];
                    let t = r[0].fmadd(d[0], r[1].fmadd(d[1], r[2].mul(d[2])));
                    mask[g] = mask[g].and(t.within(zero, one));
                    stu[g][a] = t.max(zero).min(one);
                }
                any |= mask[g].bits() & ((1i32 << part.len()) - 1) != 0;
            }
            if !any {
                continue;
            }
            // Bernstein values bᵢ = C(d, i) tⁱ (1 − t)^(d − i), axis by axis.
            let mut offset = 0;
            for axis in 0..3 {
                let b = &mut basis[offset..offset + k.degree[axis] + 1];
                offset += b.len();
                for g in 0..G {
                    let t = stu[g][axis];
                    let mut power = one;
                    for (bi, &binom) in b.iter_mut().zip(&k.binomial[axis]) {
                        bi[g] = V::splat(binom).mul(power);
                        power = power.mul(t);
                    }
                    let (mut q, s) = (one, one.sub(t));
                    for bi in b.iter_mut().rev() {
                        bi[g] = bi[g].mul(q);
                        q = q.mul(s);
                    }
                }
            }
            let (bs, rest) = basis.split_at(l + 1);
            let (bt, bu) = rest.split_at(m + 1);
            let bu = &bu[..n + 1];
            let mut acc = [[zero; 3]; G];
            for (i, bsi) in bs.iter().enumerate() {
                let mut ai = [[zero; 3]; G];
                for (j, btj) in bt.iter().enumerate() {
                    let base = (i * (m + 1) + j) * (n + 1);
                    let mut aj = [[zero; 3]; G];
                    for (dk, buk) in displacement[base..base + n + 1].iter().zip(bu) {
                        for g in 0..G {
                            for c in 0..3 {
                                aj[g][c] = buk[g].fmadd(dk[c], aj[g][c]);
                            }
                        }
                    }
                    for g in 0..G {
                        for c in 0..3 {
                            ai[g][c] = btj[g].fmadd(aj[g][c], ai[g][c]);
                        }
                    }
                }
                for g in 0..G {
                    for c in 0..3 {
                        acc[g][c] = bsi[g].fmadd(ai[g][c], acc[g][c]);
                    }
                }
            }
            for (g, part) in block.chunks_mut(V::N).enumerate() {
                for c in 0..3 {
                    p[g][c].add(acc[g][c].and(mask[g])).store(&mut xs[g][c]);
                }
                for (lane, q) in part.iter_mut().enumerate() {
                    for c in 0..3 {
                        q[c] = xs[g][c][lane];
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::ffd::{Basis, Ffd, Lattice};
    use crate::random::Rng;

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
    fn a_deformed_copy_equals_copying_then_deforming() {
        for basis in [Basis::Bernstein, Basis::BSpline] {
            let ffd = Ffd::new(&moved(basis, [3, 2, 4], 9)).unwrap();
            let pts = random_points(40_001, 4);
            let mut copied = pts.clone();
            ffd.deform_points(&mut copied);
            assert_eq!(ffd.deformed_points(&pts), copied, "{basis:?}");
            let pts32: Vec<[f32; 3]> = pts.iter().map(|p| p.map(|v| v as f32)).collect();
            let mut copied32 = pts32.clone();
            ffd.deform_points_f32(&mut copied32);
            assert_eq!(ffd.deformed_points(&pts32), copied32, "{basis:?} f32");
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
