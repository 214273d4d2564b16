//! Interpolating an image between pixel centres.
//!
//! - **Nearest**: the pixel whose square contains the point.
//! - **Bilinear**: the 2 × 2 pixel centres around the point, weights (1 − fx, fx) × (1 − fy, fy).
//! - **Bicubic**: the 4 × 4 neighbourhood with Keys' cubic convolution kernel, a = −0.5
//!   (Catmull–Rom; Keys 1981), which interpolates and reproduces quadratics. It can overshoot;
//!   results are clamped to the sample range.
//!
//! Positions are quantised to 1/4096 px (the 8-bit bilinear fast path of
//! [`affine_span`](crate::raster::span::affine_span) to 1/256 px, horizontally to 1/128 px in
//! its AVX-512 kernel).
//! Outside the image the nearest edge pixel is used (clamp-to-edge). Images with alpha are
//! interpolated premultiplied: colour = Σ wᵢ aᵢ cᵢ / Σ wᵢ aᵢ and alpha = Σ wᵢ aᵢ, so that
//! transparent pixels do not bleed their (meaningless) colour into the result. Where every
//! contributing pixel is fully transparent the colour is interpolated with the plain weights,
//! so that sampling exactly at a pixel centre always returns that pixel unchanged.

#[cfg(target_arch = "x86_64")]
use super::bilinear_avx512;
use super::image::{Image, Sample};
use std::ops::Range;

/// Interpolation method. Default value: bilinear.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Interpolation {
    Nearest,
    #[default]
    Bilinear,
    Bicubic,
}

/// Keys' cubic convolution kernel with a = −0.5.
#[inline(always)]
fn keys(t: f32) -> f32 {
    let t = t.abs();
    if t < 1.0 {
        (1.5 * t - 2.5) * t * t + 1.0
    } else if t < 2.0 {
        ((-0.5 * t + 2.5) * t - 4.0) * t + 2.0
    } else {
        0.0
    }
}

/// Samples `img` at (x, y) into `out` (one value per channel, in the sample's own range
/// 0 … `T::MAX`, not yet rounded).
#[inline]
pub fn sample<T: Sample>(
    img: &Image<T>,
    x: f32,
    y: f32,
    interpolation: Interpolation,
    out: &mut [f32],
) {
    let (w, h) = (img.width as isize, img.height as isize);
    let clamp_x = |i: isize| i.clamp(0, w - 1) as usize;
    let clamp_y = |j: isize| j.clamp(0, h - 1) as usize;
    let c = img.channels;
    match interpolation {
        Interpolation::Nearest => {
            let px = img.pixel(
                clamp_x((x + 0.5).floor() as isize),
                clamp_y((y + 0.5).floor() as isize),
            );
            for (o, v) in out.iter_mut().zip(px) {
                *o = v.to_f32();
            }
        }
        Interpolation::Bilinear | Interpolation::Bicubic => {
            // Positions are quantised to 1/4096 px, so that a position within rounding error
            // of a pixel centre samples exactly that pixel.
            let (x, y) = ((x * 4096.0).round() / 4096.0, (y * 4096.0).round() / 4096.0);
            let (x0, y0) = (x.floor(), y.floor());
            let (fx, fy) = (x - x0, y - y0);
            let (x0, y0) = (x0 as isize, y0 as isize);
            let (wx, wy, base): ([f32; 4], [f32; 4], isize) =
                if interpolation == Interpolation::Bilinear {
                    ([1.0 - fx, fx, 0.0, 0.0], [1.0 - fy, fy, 0.0, 0.0], 0)
                } else {
                    (
                        [keys(1.0 + fx), keys(fx), keys(1.0 - fx), keys(2.0 - fx)],
                        [keys(1.0 + fy), keys(fy), keys(1.0 - fy), keys(2.0 - fy)],
                        -1,
                    )
                };
            let taps = if interpolation == Interpolation::Bilinear {
                2
            } else {
                4
            };
            out[..c].iter_mut().for_each(|o| *o = 0.0);
            let alpha = img.has_alpha();
            let mut weight_alpha = 0.0f32;
            let mut plain = [0.0f32; 4];
            for (j, &wyj) in wy.iter().enumerate().take(taps) {
                if wyj == 0.0 {
                    continue;
                }
                let row = img.row(clamp_y(y0 + base + j as isize));
                for (i, &wxi) in wx.iter().enumerate().take(taps) {
                    let wgt = wxi * wyj;
                    if wgt == 0.0 {
                        continue;
                    }
                    let xi = clamp_x(x0 + base + i as isize) * c;
                    let px = &row[xi..xi + c];
                    if alpha {
                        let a = px[c - 1].to_f32() * wgt;
                        weight_alpha += a;
                        for k in 0..c - 1 {
                            out[k] += a * px[k].to_f32();
                            plain[k] += wgt * px[k].to_f32();
                        }
                    } else {
                        for k in 0..c {
                            out[k] += wgt * px[k].to_f32();
                        }
                    }
                }
            }
            if alpha {
                for (o, p) in out[..c - 1].iter_mut().zip(plain) {
                    *o = if weight_alpha > 0.0 {
                        *o / weight_alpha
                    } else {
                        p
                    };
                }
                out[c - 1] = weight_alpha;
            }
        }
    }
}

/// Bilinear interpolation of an 8-bit image without alpha along an affine span, in fixed
/// point: positions advance by integer steps with 24 fractional bits (drift below 1e-4 px
/// over 4096 px), weights have 8 bits (positions rounded to 1/256 px; horizontal ones to
/// 1/128 px in the AVX-512 kernel). The pixels whose 2 × 2 footprint is inside the image (a
/// contiguous run, as positions move linearly) run without clamping, most of them in a vector
/// kernel (AVX-512 VBMI where the CPU has it, else AVX2); only the others are clamped.
pub(crate) fn bilinear_span_u8(
    img: &Image<u8>,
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

const FRAC: u32 = 24;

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
fn vector_range(img: &Image<u8>, span: [i64; 4], inner: &Range<usize>) -> Range<usize> {
    let none = inner.end..inner.end;
    #[cfg(target_arch = "x86_64")]
    if img.channels == 3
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
    a: &Image<u8>,
    b: &Image<u8>,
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
        let (data, stride) = ([&a.data[..], &b.data[..]], a.width * 3);
        let spans = [advance(fa, run.start), advance(fb, run.start)];
        let out = &mut out[run.start * 3..run.end * 3];
        // SAFETY: both vector ranges hold `run`, so the kernel's CPU features are there and
        // every position of both spans in it satisfies its footprint conditions; for AVX2
        // the run is whole groups of 8.
        unsafe {
            if wide {
                bilinear_avx512::rgb8_blend(data, stride, out, spans, t8.min(256))
            } else {
                avx2::rgb8_blend_groups(data, stride, out, spans, t8.min(256))
            }
        };
        return run;
    }
    let _ = (t8, len);
    start..start
}

fn bilinear_span<const C: usize, const OC: usize>(
    img: &Image<u8>,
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
        let (data, stride) = (&img.data[..], img.width * C);
        let (out, span) = (&mut out[px(vector.clone())], advance(span, vector.start));
        unsafe {
            if bilinear_avx512::available() {
                bilinear_avx512::rgb8_bilinear(data, stride, out, span)
            } else {
                avx2::rgb8_bilinear_groups(data, stride, out, span)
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
    img: &Image<u8>,
    out: &mut [u8],
    [mut sx, mut sy, dx, dy]: [i64; 4],
) {
    let stride = img.width * C;
    let data = &img.data[..];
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
    img: &Image<u8>,
    out: &mut [u8],
    [mut sx, mut sy, dx, dy]: [i64; 4],
) {
    let (w, h) = (img.width as i64, img.height as i64);
    let stride = img.width * C;
    let data = &img.data[..];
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

/// The 8-bit RGB bilinear kernel with AVX2: eight pixels at a time, corners fetched with
/// gathers, two channels per 16-bit multiply (each lerp rounds to nearest, so results may
/// differ from the scalar kernel by one level).
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::FRAC;
    use crate::raster::bilinear_avx512::prefetch;
    use std::arch::x86_64::*;

    /// From 40.24 positions to 16.16.
    const SHIFT: u32 = FRAC - 16;

    #[inline]
    #[target_feature(enable = "avx2")]
    fn lerp(a: __m256i, b: __m256i, wa: __m256i, wb: __m256i) -> __m256i {
        let round = _mm256_set1_epi32(0x0080_0080);
        let sum = _mm256_add_epi16(
            _mm256_add_epi16(_mm256_mullo_epi16(a, wa), _mm256_mullo_epi16(b, wb)),
            round,
        );
        _mm256_srli_epi16::<8>(sum)
    }

    /// Weights (256 − f, f), each in both 16-bit halves of every lane.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn weights(f: __m256i) -> (__m256i, __m256i) {
        let g = _mm256_sub_epi32(_mm256_set1_epi32(256), f);
        (
            _mm256_or_si256(g, _mm256_slli_epi32::<16>(g)),
            _mm256_or_si256(f, _mm256_slli_epi32::<16>(f)),
        )
    }

    /// Fills `out` (a multiple of 24 bytes: groups of 8 RGB pixels) from positions
    /// (sx, sy) + k·(dx, dy) in 40.24 fixed point.
    ///
    /// # Safety
    /// AVX2 must be available, every position's 2 × 2 footprint must lie inside the image
    /// with 1 ≤ x0 < width − 2 and y0 ≥ 1 (the lanes' 16.16 positions may be slightly
    /// lower), and `data` must be shorter than 2³¹ bytes.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn rgb8_bilinear_groups(
        data: &[u8],
        stride: usize,
        out: &mut [u8],
        span: [i64; 4],
    ) {
        let mut k = Kernel::new(stride, span);
        for group in out.chunks_exact_mut(24) {
            // SAFETY: the caller's footprint guarantee, passed on.
            let (rb, g) = unsafe { k.next(data) };
            store(group, rb, g);
        }
    }

    /// `out` = (1 − t)·A + t·B, t = `t8` / 256, each image sampled along its own span
    /// (40.24 fixed point) as [`rgb8_bilinear_groups`] does.
    ///
    /// # Safety
    /// As [`rgb8_bilinear_groups`], for both images (same row stride).
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn rgb8_blend_groups(
        data: [&[u8]; 2],
        stride: usize,
        out: &mut [u8],
        spans: [[i64; 4]; 2],
        t8: u32,
    ) {
        let mut ka = Kernel::new(stride, spans[0]);
        let mut kb = Kernel::new(stride, spans[1]);
        let (wa, wb) = (
            _mm256_set1_epi16((256 - t8) as i16),
            _mm256_set1_epi16(t8 as i16),
        );
        for group in out.chunks_exact_mut(24) {
            // SAFETY: the caller's footprint guarantee, passed on.
            let ((rb_a, g_a), (rb_b, g_b)) = unsafe { (ka.next(data[0]), kb.next(data[1])) };
            store(group, lerp(rb_a, rb_b, wa, wb), lerp(g_a, g_b, wa, wb));
        }
    }

    /// Eight bilinear RGB samples per step along a fixed-point span.
    struct Kernel {
        x: i64,
        y: i64,
        step: (i64, i64),
        offset: (__m256i, __m256i),
        stride: usize,
    }

    impl Kernel {
        #[inline]
        #[target_feature(enable = "avx2")]
        fn new(stride: usize, [sx, sy, dx, dy]: [i64; 4]) -> Kernel {
            let lanes = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
            Kernel {
                x: sx,
                y: sy,
                step: (dx, dy),
                offset: (
                    _mm256_mullo_epi32(lanes, _mm256_set1_epi32((dx >> SHIFT) as i32)),
                    _mm256_mullo_epi32(lanes, _mm256_set1_epi32((dy >> SHIFT) as i32)),
                ),
                stride,
            }
        }

        /// The next 8 pixels as (red|blue, green) in 16-bit halves of each 32-bit lane.
        ///
        /// # Safety
        /// AVX2; every corner of the 8 positions plus one byte inside `data`.
        #[inline]
        #[target_feature(enable = "avx2")]
        unsafe fn next(&mut self, data: &[u8]) -> (__m256i, __m256i) {
            let mask = _mm256_set1_epi32(0x00ff_00ff);
            let byte = _mm256_set1_epi32(255);
            let x = _mm256_add_epi32(_mm256_set1_epi32((self.x >> SHIFT) as i32), self.offset.0);
            let y = _mm256_add_epi32(_mm256_set1_epi32((self.y >> SHIFT) as i32), self.offset.1);
            let (x0, y0) = (_mm256_srai_epi32::<16>(x), _mm256_srai_epi32::<16>(y));
            let (fx, fy) = (
                _mm256_and_si256(_mm256_srai_epi32::<8>(x), byte),
                _mm256_and_si256(_mm256_srai_epi32::<8>(y), byte),
            );
            let index = _mm256_add_epi32(
                _mm256_mullo_epi32(y0, _mm256_set1_epi32(self.stride as i32)),
                _mm256_add_epi32(x0, _mm256_add_epi32(x0, x0)),
            );
            let stride = self.stride;
            let (x0s, y0s) = ((self.x >> FRAC) as usize, (self.y >> FRAC) as usize);
            let rows = crate::raster::bilinear_avx512::PREFETCH_ROWS;
            prefetch(data, (y0s + rows) * stride + x0s * 3, 27);
            let base = data.as_ptr() as *const i32;
            // SAFETY (all four): the caller guarantees every corner plus one byte is inside `data`.
            let p00 = unsafe { _mm256_i32gather_epi32::<1>(base, index) };
            let p01 = unsafe { _mm256_i32gather_epi32::<1>(base.byte_add(3), index) };
            let p10 = unsafe { _mm256_i32gather_epi32::<1>(base.byte_add(stride), index) };
            let p11 = unsafe { _mm256_i32gather_epi32::<1>(base.byte_add(stride + 3), index) };
            let (wx0, wx1) = weights(fx);
            let (wy0, wy1) = weights(fy);
            let rb = |p: __m256i| _mm256_and_si256(p, mask);
            let g = |p: __m256i| _mm256_and_si256(_mm256_srli_epi32::<8>(p), mask);
            self.x += 8 * self.step.0;
            self.y += 8 * self.step.1;
            (
                lerp(
                    lerp(rb(p00), rb(p01), wx0, wx1),
                    lerp(rb(p10), rb(p11), wx0, wx1),
                    wy0,
                    wy1,
                ),
                lerp(
                    lerp(g(p00), g(p01), wx0, wx1),
                    lerp(g(p10), g(p11), wx0, wx1),
                    wy0,
                    wy1,
                ),
            )
        }
    }

    /// Packs (red|blue, green) lanes into 8 RGB pixels (24 bytes).
    #[inline]
    #[target_feature(enable = "avx2")]
    fn store(group: &mut [u8], rb: __m256i, g: __m256i) {
        let pack = _mm256_setr_epi8(
            0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -1, -1, -1, -1, 0, 1, 2, 4, 5, 6, 8, 9, 10, 12,
            13, 14, -1, -1, -1, -1,
        );
        let pixels = _mm256_shuffle_epi8(_mm256_or_si256(rb, _mm256_slli_epi32::<8>(g)), pack);
        let mut bytes = [0u8; 32];
        // SAFETY: `bytes` is 32 bytes, the size of one __m256i.
        unsafe { _mm256_storeu_si256(bytes.as_mut_ptr() as *mut __m256i, pixels) };
        group[..12].copy_from_slice(&bytes[..12]);
        group[12..].copy_from_slice(&bytes[16..28]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp() -> Image<u8> {
        // value = 10·x + 50·y, grey.
        let (w, h) = (5, 4);
        let data = (0..h)
            .flat_map(|y| (0..w).map(move |x| (10 * x + 50 * y) as u8))
            .collect();
        Image {
            width: w,
            height: h,
            channels: 1,
            data,
        }
    }

    #[test]
    fn interpolates_at_and_between_centres() {
        let img = ramp();
        let mut out = [0.0f32];
        for m in [
            Interpolation::Nearest,
            Interpolation::Bilinear,
            Interpolation::Bicubic,
        ] {
            sample(&img, 2.0, 1.0, m, &mut out);
            assert_eq!(out[0], 70.0, "{m:?} exact at a centre");
        }
        sample(&img, 2.25, 1.5, Interpolation::Bilinear, &mut out);
        assert!((out[0] - 97.5).abs() < 1e-4);
        // Cubic convolution reproduces linear functions away from the border.
        sample(&img, 2.25, 1.5, Interpolation::Bicubic, &mut out);
        assert!((out[0] - 97.5).abs() < 1e-3, "{}", out[0]);
        sample(&img, 2.4, 1.0, Interpolation::Nearest, &mut out);
        assert_eq!(out[0], 70.0);
        // Clamp to edge outside.
        sample(&img, -3.0, -3.0, Interpolation::Bilinear, &mut out);
        assert_eq!(out[0], 0.0);
    }

    #[test]
    fn fused_blend_kernel_matches_two_samples_and_a_blend() {
        let noise = |seed: u64| {
            let mut r = crate::sample::Rng::new(seed);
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
            let run = bilinear_blend_span_u8(&a, &b, &mut out, spans, 77);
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
        let mut r = crate::sample::Rng::new(11);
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

    #[test]
    fn transparent_pixels_do_not_bleed_colour() {
        // Left pixel opaque red, right pixel transparent green.
        let img = Image::<u8> {
            width: 2,
            height: 1,
            channels: 4,
            data: vec![255, 0, 0, 255, 0, 255, 0, 0],
        };
        let mut out = [0.0f32; 4];
        sample(&img, 0.5, 0.0, Interpolation::Bilinear, &mut out);
        assert_eq!(out, [255.0, 0.0, 0.0, 127.5]);
    }
}
