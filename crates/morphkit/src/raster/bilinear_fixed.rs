//! The 8-bit bilinear fast path of [`affine_span`](crate::raster::span::affine_span): images
//! without alpha sampled along an affine span of source positions in fixed point, and the
//! fused morph kernel that samples two images and blends them in one pass.
//!
//! Positions advance by integer steps with 24 fractional bits (drift below 1e-4 px over
//! 4096 px); weights have 8 bits (positions rounded to 1/256 px, horizontally to 1/128 px in
//! the AVX-512 kernel). The pixels whose 2 × 2 footprint lies inside the image form one
//! contiguous run ([`inside_range`], exact integer arithmetic); they run unclamped, most of
//! them in a vector kernel ([`bilinear_avx512`] where the CPU has AVX-512 VBMI, else
//! [`bilinear_avx2`]); only the others are clamped to the edge. Results may differ from the
//! f32 sampler ([`super::sample`]) by up to 1.5 levels; they are exact at pixel centres.

#[cfg(target_arch = "x86_64")]
use super::{bilinear_avx2, bilinear_avx512};
use std::ops::Range;

/// An 8-bit image, borrowed: all the kernels need.
type Plane<'a> = super::ImageView<'a, u8>;

/// Bilinear interpolation of an 8-bit image without alpha along an affine span, in fixed
/// point: positions advance by integer steps with 24 fractional bits (drift below 1e-4 px
/// over 4096 px), weights have 8 bits (positions rounded to 1/256 px; horizontal ones to
/// 1/128 px in the AVX-512 kernel). The pixels whose 2 × 2 footprint is inside the image (a
/// contiguous run, as positions move linearly) run without clamping, most of them in a vector
/// kernel (AVX-512 VBMI where the CPU has it, else AVX2); only the others are clamped.
pub(crate) fn bilinear_span_u8(
    img: Plane<'_>,
    out: &mut [u8],
    out_channels: usize,
    start: [f64; 2],
    step: [f64; 2],
) {
    match (img.channels, out_channels) {
        (1, 1) => bilinear_span::<1, 1>(img, out, start, step),
        (1, 2) => bilinear_span::<1, 2>(img, out, start, step),
        (3, 3) => bilinear_span::<3, 3>(img, out, start, step),
        (3, 4) => bilinear_span::<3, 4>(img, out, start, step),
        _ => unreachable!("images without alpha have 1 or 3 channels"),
    }
}

/// Fractional bits of the fixed-point positions.
pub(crate) const FRAC: u32 = 24;

/// A span's start and step in 40.24 fixed point, the start rounded to the nearest 1/256 px.
fn fixed_span(start: [f64; 2], step: [f64; 2]) -> [i64; 4] {
    let one = (1i64 << FRAC) as f64;
    // Round positions to the nearest 1/256 px by adding half of that once.
    let half = 1i64 << (FRAC - 9);
    let fixed = |v: f64| (v * one).clamp(-1.6e16, 1.6e16) as i64;
    [
        fixed(start[0]) + half,
        fixed(start[1]) + half,
        fixed(step[0]),
        fixed(step[1]),
    ]
}

/// The span from its pixel `k` on.
fn advance([sx, sy, dx, dy]: [i64; 4], k: usize) -> [i64; 4] {
    let k = k as i64;
    [
        sx.saturating_add(dx.saturating_mul(k)),
        sy.saturating_add(dy.saturating_mul(k)),
        dx,
        dy,
    ]
}

/// The pixels k of an n-pixel span whose position s + k·d has `lo` ≤ ⌊position⌋ ≤ `hi` on
/// both axes: a contiguous run, since positions move linearly. (Positions are below 2⁵⁴ in
/// magnitude, `fixed_span` clamps them, so nothing here overflows.)
fn inside_range(span: [i64; 4], n: usize, lo: [i64; 2], hi: [i64; 2]) -> Range<usize> {
    if n == 0 {
        return 0..0;
    }
    let last = advance(span, n - 1);
    let inside = |p: [i64; 4], axis: usize| (lo[axis]..=hi[axis]).contains(&(p[axis] >> FRAC));
    if (0..2).all(|axis| inside(span, axis) && inside(last, axis)) {
        return 0..n;
    }
    let mut range = (0i64, n as i64);
    for axis in 0..2 {
        let (s, d) = (span[axis], span[axis + 2]);
        // lo·ONE ≤ s + k·d ≤ (hi + 1)·ONE − 1
        let (a, b) = (lo[axis] << FRAC, ((hi[axis] + 1) << FRAC) - 1);
        let (first, last) = match d.signum() {
            0 if (a..=b).contains(&s) => (0, n as i64),
            0 => (0, -1),
            1 => (ceil_div(a - s, d), (b - s).div_euclid(d)),
            _ => (ceil_div(s - b, -d), (s - a).div_euclid(-d)),
        };
        range = (range.0.max(first), range.1.min(last.saturating_add(1)));
    }
    let (first, end) = (range.0.clamp(0, n as i64), range.1.clamp(0, n as i64));
    first as usize..end.max(first) as usize
}

/// ⌈a / b⌉ for b > 0.
fn ceil_div(a: i64, b: i64) -> i64 {
    -((-a).div_euclid(b))
}

/// The pixels of `inner` (whose footprints are inside the image) that the vector RGB kernels
/// take: positions whose lanes' 16.16 values (up to 16·2⁻¹⁶ px below the exact ones) are at
/// least 0, 4-byte reads within rows (x0 < w − 2; w − 3 for AVX-512, which rounds x up by up
/// to 1/256 px), positions that fit 16.16 in 32 bits (both
/// sides below 32,768 px) and 32-bit offsets; whole groups of 8 for the AVX2 kernel, any
/// run for the AVX-512 one. Empty (at the end of `inner`) when none.
fn vector_range(img: Plane<'_>, span: [i64; 4], inner: &Range<usize>) -> Range<usize> {
    let none = inner.end..inner.end;
    #[cfg(target_arch = "x86_64")]
    // The vector kernels read without bounds checks: only a view that holds every sample its
    // size promises (`ImageView`'s fields are public) may take them.
    if img.channels == 3
        && img.data.len() == img.width * img.height * 3
        && img.width < 32_768
        && img.height < 32_768
        && img.data.len() < (1 << 31) - 64
        && std::is_x86_feature_detected!("avx2")
    {
        let (w, h) = (img.width as i64, img.height as i64);
        let wide = bilinear_avx512::available();
        // The AVX-512 kernel rounds x up by up to 1/256 px first: one column less.
        let right = if wide { w - 4 } else { w - 3 };
        let r = inside_range(span, inner.end, [1, 1], [right, h - 2]);
        let r = r.start.max(inner.start)..r.end;
        let len = if wide { r.len() } else { r.len() / 8 * 8 };
        return if len == 0 {
            none
        } else {
            r.start..r.start + len
        };
    }
    let _ = (img, span);
    none
}

/// The fused morph kernel: `out` (8-bit RGB) = (1 − t)·A + t·B with A and B sampled
/// bilinearly along their own affine spans, t = `t8` / 256, for the run of pixels that the
/// vector kernels can take in both images; returns that run (empty when the CPU lacks
/// AVX2). The other pixels are the caller's.
pub(crate) fn bilinear_blend_span_u8(
    a: Plane<'_>,
    b: Plane<'_>,
    out: &mut [u8],
    spans: [([f64; 2], [f64; 2]); 2],
    t8: u32,
) -> Range<usize> {
    let n = out.len() / 3;
    if a.channels != 3 || b.channels != 3 || (a.width, a.height) != (b.width, b.height) {
        return 0..0;
    }
    let (fa, fb) = (
        fixed_span(spans[0].0, spans[0].1),
        fixed_span(spans[1].0, spans[1].1),
    );
    let (ra, rb) = (vector_range(a, fa, &(0..n)), vector_range(b, fb, &(0..n)));
    let start = ra.start.max(rb.start);
    let len = ra.end.min(rb.end).saturating_sub(start);
    #[cfg(target_arch = "x86_64")]
    if len > 0 {
        let wide = bilinear_avx512::available();
        let run = start..start + if wide { len } else { len / 8 * 8 };
        let (data, stride) = ([a.data, b.data], a.width * 3);
        let spans = [advance(fa, run.start), advance(fb, run.start)];
        let out = &mut out[run.start * 3..run.end * 3];
        // SAFETY: both vector ranges hold `run`, so the kernel's CPU features are there and
        // every position of both spans in it satisfies its footprint conditions; for AVX2
        // the run is whole groups of 8.
        unsafe {
            if wide {
                bilinear_avx512::rgb8_blend(data, stride, out, spans, t8.min(256))
            } else {
                bilinear_avx2::rgb8_blend_groups(data, stride, out, spans, t8.min(256))
            }
        };
        return run;
    }
    let _ = (t8, len);
    start..start
}

fn bilinear_span<const C: usize, const OC: usize>(
    img: Plane<'_>,
    out: &mut [u8],
    start: [f64; 2],
    step: [f64; 2],
) {
    let n = out.len() / OC;
    let span = fixed_span(start, step);
    let (w, h) = (img.width as i64, img.height as i64);
    let inner = inside_range(span, n, [0, 0], [w - 2, h - 2]);
    let vector = if C == 3 && OC == 3 {
        vector_range(img, span, &inner)
    } else {
        inner.end..inner.end
    };
    let px = |r: Range<usize>| r.start * OC..r.end * OC;
    clamped_span::<C, OC>(img, &mut out[px(0..inner.start)], span);
    unclamped_span::<C, OC>(
        img,
        &mut out[px(inner.start..vector.start)],
        advance(span, inner.start),
    );
    #[cfg(target_arch = "x86_64")]
    if !vector.is_empty() {
        // SAFETY: the kernel's CPU features are there, and every position of the run has its
        // 2 × 2 footprint inside the image with the kernels' conditions (`vector_range`); for
        // AVX2 the run is whole groups of 8.
        let (data, stride) = (img.data, img.width * C);
        let (out, span) = (&mut out[px(vector.clone())], advance(span, vector.start));
        unsafe {
            if bilinear_avx512::available() {
                bilinear_avx512::rgb8_bilinear(data, stride, out, span)
            } else {
                bilinear_avx2::rgb8_bilinear_groups(data, stride, out, span)
            }
        };
    }
    unclamped_span::<C, OC>(
        img,
        &mut out[px(vector.end..inner.end)],
        advance(span, vector.end),
    );
    clamped_span::<C, OC>(img, &mut out[px(inner.end..n)], advance(span, inner.end));
}

/// Bilinear weights (1/256) of a fixed-point position.
fn weights(x: i64, y: i64) -> (u32, u32) {
    (
        ((x >> (FRAC - 8)) & 255) as u32,
        ((y >> (FRAC - 8)) & 255) as u32,
    )
}

/// The fixed-point span kernel for pixels whose 2 × 2 footprints are all inside the image.
fn unclamped_span<const C: usize, const OC: usize>(
    img: Plane<'_>,
    out: &mut [u8],
    [mut sx, mut sy, dx, dy]: [i64; 4],
) {
    let stride = img.width * C;
    let data = img.data;
    for px in out.chunks_exact_mut(OC) {
        let i = (sy >> FRAC) as usize * stride + (sx >> FRAC) as usize * C;
        let (fx, fy) = weights(sx, sy);
        // The caller's range guarantees 0 ≤ x0 < w − 1 and 0 ≤ y0 < h − 1 here.
        let (top, bottom) = (&data[i..i + 2 * C], &data[i + stride..i + stride + 2 * C]);
        for (ch, o) in px[..C].iter_mut().enumerate() {
            let t = u32::from(top[ch]) * (256 - fx) + u32::from(top[C + ch]) * fx;
            let b = u32::from(bottom[ch]) * (256 - fx) + u32::from(bottom[C + ch]) * fx;
            *o = ((t * (256 - fy) + b * fy + 32768) >> 16) as u8;
        }
        if OC > C {
            px[C] = 255;
        }
        sx += dx;
        sy += dy;
    }
}

/// The fixed-point span kernel with clamp-to-edge, for any position.
fn clamped_span<const C: usize, const OC: usize>(
    img: Plane<'_>,
    out: &mut [u8],
    [mut sx, mut sy, dx, dy]: [i64; 4],
) {
    let (w, h) = (img.width as i64, img.height as i64);
    let stride = img.width * C;
    let data = img.data;
    for px in out.chunks_exact_mut(OC) {
        let (x0, y0) = (sx >> FRAC, sy >> FRAC);
        let (fx, fy) = weights(sx, sy);
        let (xa, xb) = (
            x0.clamp(0, w - 1) as usize * C,
            (x0 + 1).clamp(0, w - 1) as usize * C,
        );
        let (ya, yb) = (
            y0.clamp(0, h - 1) as usize * stride,
            (y0 + 1).clamp(0, h - 1) as usize * stride,
        );
        for ch in 0..C {
            let t = u32::from(data[ya + xa + ch]) * (256 - fx) + u32::from(data[ya + xb + ch]) * fx;
            let b = u32::from(data[yb + xa + ch]) * (256 - fx) + u32::from(data[yb + xb + ch]) * fx;
            px[ch] = ((t * (256 - fy) + b * fy + 32768) >> 16) as u8;
        }
        if OC > C {
            px[C] = 255;
        }
        sx = sx.saturating_add(dx);
        sy = sy.saturating_add(dy);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::raster::sample::{sample, Interpolation};
    use crate::raster::Image;

    #[test]
    fn fused_blend_kernel_matches_two_samples_and_a_blend() {
        let noise = |seed: u64| {
            let mut r = crate::random::Rng::new(seed);
            Image {
                width: 64,
                height: 48,
                channels: 3,
                data: (0..64 * 48 * 3).map(|_| r.next_u64() as u8).collect(),
            }
        };
        let (a, b) = (noise(1), noise(2));
        let t = 77.0 / 256.0;
        let check = |spans: [([f64; 2], [f64; 2]); 2], n: usize| {
            let mut out = vec![0u8; n * 3];
            let run = bilinear_blend_span_u8(a.view(), b.view(), &mut out, spans, 77);
            let (mut va, mut vb) = ([0.0f32; 4], [0.0f32; 4]);
            for k in run.clone() {
                let at = |(s, d): ([f64; 2], [f64; 2])| {
                    (
                        (s[0] + d[0] * k as f64) as f32,
                        (s[1] + d[1] * k as f64) as f32,
                    )
                };
                let ((xa, ya), (xb, yb)) = (at(spans[0]), at(spans[1]));
                sample(&a, xa, ya, Interpolation::Bilinear, &mut va);
                sample(&b, xb, yb, Interpolation::Bilinear, &mut vb);
                for ch in 0..3 {
                    let want = (1.0 - t) * va[ch] + t * vb[ch];
                    let got = f32::from(out[3 * k + ch]);
                    assert!(
                        (got - want).abs() <= 2.0,
                        "pixel {k} channel {ch}: {got} vs {want}"
                    );
                }
            }
            run
        };
        let first = [([2.3, 3.7], [0.61, 0.13]), ([40.9, 30.2], [-0.47, 0.21])];
        let run = check(first, 37);
        if !std::is_x86_feature_detected!("avx2") {
            assert!(run.is_empty());
            return;
        }
        assert!(run.start == 0 && run.end >= 32, "{run:?}");
        // A span leaving image B: the run stops where its reads leave the row (x0 < 62 up
        // to pixel 23; AVX2 rounds down to whole groups of 8).
        let run = check([first[0], ([50.0, 30.2], [0.5, 0.0])], 37);
        assert!(run.start == 0 && (16..=24).contains(&run.end), "{run:?}");
    }

    #[test]
    fn inside_range_is_exactly_the_pixels_inside() {
        let mut r = crate::random::Rng::new(11);
        for _ in 0..2000 {
            let mut v = |scale: f64| (r.uniform() * 2.0 - 1.0) * scale;
            let span = fixed_span([v(40.0) + 20.0, v(40.0) + 20.0], [v(3.0), v(3.0)]);
            let n = 1 + (r.next_u64() % 60) as usize;
            let (lo, hi) = ([1, 0], [33, 17]);
            let range = inside_range(span, n, lo, hi);
            for k in 0..n {
                let p = advance(span, k);
                let inside = (0..2).all(|a| (lo[a]..=hi[a]).contains(&(p[a] >> FRAC)));
                assert_eq!(range.contains(&k), inside, "{span:?} n {n} pixel {k}");
            }
        }
        // Steps of zero: all or nothing.
        let flat = fixed_span([5.0, 5.0], [0.0, 0.0]);
        assert_eq!(inside_range(flat, 9, [0, 0], [10, 10]), 0..9);
        assert!(inside_range(flat, 9, [6, 0], [10, 10]).is_empty());
    }
}
