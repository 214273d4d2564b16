//! The inner loop of every image warp: sample the input at the source positions of a run of
//! output pixels and write them.
//!
//! [`affine_span`] handles a span whose source positions advance by a constant step (the
//! piecewise affine warp, and any warp evaluated on a coarse grid and interpolated). 8-bit
//! images without alpha under bilinear interpolation take a fixed-point fast path (weights in
//! 1/256 px, 1/128 px horizontally in the AVX-512 kernel; within ±1.5 levels of the f32
//! result, tested); everything else goes through
//! [`sample`](crate::raster::sample::sample).

use crate::raster::sample::{sample, Interpolation};
use crate::raster::{ImageView, Sample};

/// Where an output row's samples come from and go to.
pub struct Span<'a, T> {
    /// The output row's samples for pixels `x0..x0 + len`, `out_channels` per pixel.
    pub out: &'a mut [T],
    /// Samples per output pixel: the input's channels, or one more when an opaque alpha
    /// channel is added.
    pub out_channels: usize,
    /// Source position of the first pixel.
    pub start: [f64; 2],
    /// Change of the source position from one pixel to the next.
    pub step: [f64; 2],
}

/// Fills `span.out` from `img` along the source positions `start + k·step`.
pub fn affine_span<T: Sample>(
    img: ImageView<'_, T>,
    span: Span<'_, T>,
    interpolation: Interpolation,
) {
    let Span {
        out,
        out_channels,
        start,
        step,
    } = span;
    let c = img.channels;
    if interpolation == Interpolation::Bilinear
        && !img.has_alpha()
        && T::bilinear_span(img, out, out_channels, start, step)
    {
        return;
    }
    let mut value = [0.0f32; 4];
    let opaque = T::from_f32(T::MAX);
    for (k, px) in out.chunks_exact_mut(out_channels).enumerate() {
        let (sx, sy) = (start[0] + step[0] * k as f64, start[1] + step[1] * k as f64);
        sample(img, sx as f32, sy as f32, interpolation, &mut value);
        for (o, v) in px.iter_mut().zip(&value[..c]) {
            *o = T::from_f32(*v);
        }
        if out_channels > c {
            px[c] = opaque;
        }
    }
}

/// Like [`affine_span`], but each output pixel is the mean of k × k samples at the centres of
/// a k × k subdivision of the pixel, mapped through the linear part `jacobian` (output →
/// source): a box filter over the pixel's footprint, for anti-aliasing where the warp shrinks.
pub fn supersampled_span<T: Sample>(
    img: ImageView<'_, T>,
    span: Span<'_, T>,
    jacobian: [[f64; 2]; 2],
    k: usize,
    interpolation: Interpolation,
) {
    let Span {
        out,
        out_channels,
        start,
        step,
    } = span;
    let c = img.channels;
    let mut value = [0.0f32; 4];
    let mut sum = [0.0f32; 4];
    let opaque = T::from_f32(T::MAX);
    let offsets: Vec<(f64, f64)> = (0..k * k)
        .map(|s| {
            let (u, v) = (
                ((s % k) as f64 + 0.5) / k as f64 - 0.5,
                ((s / k) as f64 + 0.5) / k as f64 - 0.5,
            );
            (
                jacobian[0][0] * u + jacobian[0][1] * v,
                jacobian[1][0] * u + jacobian[1][1] * v,
            )
        })
        .collect();
    let n = (k * k) as f32;
    for (i, px) in out.chunks_exact_mut(out_channels).enumerate() {
        let (sx, sy) = (start[0] + step[0] * i as f64, start[1] + step[1] * i as f64);
        sum[..c].iter_mut().for_each(|s| *s = 0.0);
        for &(ox, oy) in &offsets {
            sample(
                img,
                (sx + ox) as f32,
                (sy + oy) as f32,
                interpolation,
                &mut value,
            );
            for (s, v) in sum.iter_mut().zip(&value[..c]) {
                *s += v;
            }
        }
        for (o, s) in px.iter_mut().zip(&sum[..c]) {
            *o = T::from_f32(s / n);
        }
        if out_channels > c {
            px[c] = opaque;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::raster::Image;

    fn noise(w: usize, h: usize, seed: u64) -> Image<u8> {
        let mut r = crate::random::Rng::new(seed);
        Image {
            width: w,
            height: h,
            channels: 3,
            data: (0..w * h * 3).map(|_| r.next_u64() as u8).collect(),
        }
    }

    /// The fixed-point (and, where available, AVX2) span kernel against the f32 sampler.
    fn assert_span_matches_sampler(img: &Image<u8>, start: [f64; 2], step: [f64; 2], n: usize) {
        let mut fast = vec![0u8; n * 3];
        affine_span(
            img.view(),
            Span {
                out: &mut fast,
                out_channels: 3,
                start,
                step,
            },
            Interpolation::Bilinear,
        );
        let mut value = [0.0f32; 4];
        for k in 0..n {
            let (sx, sy) = (start[0] + step[0] * k as f64, start[1] + step[1] * k as f64);
            sample(
                img,
                sx as f32,
                sy as f32,
                Interpolation::Bilinear,
                &mut value,
            );
            for (ch, v) in value[..3].iter().enumerate() {
                let got = f32::from(fast[3 * k + ch]);
                assert!(
                    (got - v).abs() <= 1.5,
                    "start {start:?}, step {step:?}, {n} pixels: pixel {k} channel {ch}: {got} vs {v}"
                );
            }
        }
    }

    #[test]
    fn vector_path_matches_the_general_sampler() {
        // Long spans well inside the image take the AVX2 path where the CPU has it.
        let img = noise(64, 48, 8);
        for (start, step) in [
            ([2.3, 3.7], [0.61, 0.13]),
            ([40.9, 30.2], [-0.47, 0.21]),
            ([5.0, 5.0], [1.0, 0.0]),
        ] {
            assert_span_matches_sampler(&img, start, step, 61);
        }
    }

    #[test]
    fn every_kind_of_span_matches_the_general_sampler() {
        // Spans of every length (the vector kernels' masked tails), steps that keep 16 pixels
        // within two source rows (byte permutes) or spread them wider (gathers), backwards
        // and steep, and spans that start or end outside the image (clamped ends).
        let img = noise(97, 61, 4);
        let spans = |seed: u64| {
            let mut r = crate::random::Rng::new(seed);
            for n in 1..70 {
                for _ in 0..6 {
                    let mut v = |lo: f64, hi: f64| lo + (hi - lo) * r.uniform();
                    let step = [v(-2.5, 2.5), v(-0.4, 0.4)];
                    let start = [v(-3.0, 100.0), v(-3.0, 64.0)];
                    assert_span_matches_sampler(&img, start, step, n);
                }
            }
        };
        spans(21);
        // The AVX2 kernel too, where the CPU would take AVX-512.
        #[cfg(target_arch = "x86_64")]
        crate::raster::bilinear_avx512::without(|| spans(22));
    }

    #[test]
    fn tall_images_keep_their_rows() {
        // Rows beyond 32,767 do not fit the vector kernel's 16.16 positions in 32 bits: the
        // span must still sample the right rows.
        let img = noise(24, 33_000, 5);
        assert_span_matches_sampler(&img, [2.2, 32_990.4], [0.9, 0.05], 16);
        assert_span_matches_sampler(&img, [1.5, 20.7], [0.8, 0.0], 16);
    }

    #[test]
    fn clamped_path_matches_the_general_sampler() {
        // A span that leaves the image: the clamping scalar loop.
        assert_span_matches_sampler(&noise(17, 11, 3), [-1.3, 2.7], [0.437, 0.211], 40);
    }
}
