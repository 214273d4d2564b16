//! Deferred per-pixel shading: from the z-buffer's triangle id to a colour, then the box
//! filter that turns supersamples into pixels.
//!
//! # Algorithm
//! For every sample whose z-buffer holds a triangle, the perspective-correct barycentric
//! coordinates λ at the sample centre are recovered ([`barycentric`]) and interpolate, on the
//! 3D triangle, the camera-space position P = Σ λᵢ Pᵢ, the normal n = normalise(Σ λᵢ nᵢ) and
//! the albedo A = Σ λᵢ Aᵢ. The view direction is v = −P/|P| for perspective cameras and
//! (0, 0, 1) for orthographic ones. The colour is Blanz & Vetter's model (see
//! [`lights`](super::lights)), each directed light's term switched off where its
//! [`ShadowMap`] says the point is shadowed. Where both faces are drawn, a back-facing
//! triangle is shaded with its normal reversed (two-sided lighting). Samples without a
//! triangle get the background. Work is per sample, not per triangle, rows in parallel.
//!
//! The box filter averages the n × n samples of each pixel with alpha weighting
//! (premultiplied): colour = Σ αₖ Cₖ / Σ αₖ, alpha = Σ αₖ / n², so a transparent background
//! does not darken edges.

use super::lights::PreparedLights;
use super::shadow::ShadowMap;
use super::zbuffer::NO_TRIANGLE;
use super::zbuffer::{barycentric, is_front_facing, DepthInterpolation, ScreenVertex, Visibility};
use rayon::prelude::*;

/// Per-vertex albedo, or one for all vertices.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Albedo<'a> {
    PerVertex(&'a [[f32; 3]]),
    Uniform([f32; 3]),
}

/// Everything the shading of one sample needs.
pub(crate) struct ShadeInput<'a> {
    pub vis: &'a Visibility,
    pub screen: &'a [ScreenVertex],
    pub triangles: &'a [[u32; 3]],
    /// Camera coordinates.
    pub positions: &'a [[f64; 3]],
    /// Camera coordinates, unit length (or zero where unknown).
    pub normals: &'a [[f32; 3]],
    pub albedo: Albedo<'a>,
    pub mode: DepthInterpolation,
    pub lights: &'a PreparedLights,
    /// Per light: its shadow map, if shadows are cast.
    pub shadows: &'a [Option<ShadowMap>],
    /// Straight RGBA of empty samples.
    pub background: [f32; 4],
    /// Shade back faces with reversed normals (when they are drawn).
    pub two_sided: bool,
}

#[inline]
fn normalized(v: [f64; 3]) -> Option<[f32; 3]> {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    (n > 0.0 && n.is_finite()).then(|| v.map(|c| (c / n) as f32))
}

impl ShadeInput<'_> {
    /// The straight RGBA of sample (x, y), its barycentrics and view depth.
    #[inline]
    fn sample(&self, x: usize, y: usize) -> ([f32; 4], [f64; 3], f64) {
        let t = self.vis.triangle[y * self.vis.width + x];
        if t == NO_TRIANGLE {
            return (self.background, [0.0; 3], f64::INFINITY);
        }
        let tri = self.triangles[t as usize];
        let sv = tri.map(|i| self.screen[i as usize]);
        let l = barycentric(sv, self.mode, x as f64, y as f64);
        let [a, b, c] = tri.map(|i| i as usize);
        let lerp3 = |va: [f64; 3], vb: [f64; 3], vc: [f64; 3]| {
            [0, 1, 2].map(|k| l[0] * va[k] + l[1] * vb[k] + l[2] * vc[k])
        };
        let p = lerp3(self.positions[a], self.positions[b], self.positions[c]);
        let f = |v: [f32; 3]| v.map(f64::from);
        let geometric = || {
            let (pa, pb, pc) = (self.positions[a], self.positions[b], self.positions[c]);
            let (e1, e2) = (
                [0, 1, 2].map(|k| pb[k] - pa[k]),
                [0, 1, 2].map(|k| pc[k] - pa[k]),
            );
            normalized([
                e1[1] * e2[2] - e1[2] * e2[1],
                e1[2] * e2[0] - e1[0] * e2[2],
                e1[0] * e2[1] - e1[1] * e2[0],
            ])
            .unwrap_or([0.0, 0.0, 1.0])
        };
        let mut n = normalized(lerp3(
            f(self.normals[a]),
            f(self.normals[b]),
            f(self.normals[c]),
        ))
        .unwrap_or_else(geometric);
        if self.two_sided && !is_front_facing(sv) {
            n = n.map(|v| -v);
        }
        let v = match self.mode {
            DepthInterpolation::Linear => [0.0, 0.0, 1.0],
            DepthInterpolation::Perspective => normalized(p.map(|c| -c)).unwrap_or([0.0, 0.0, 1.0]),
        };
        let albedo = match self.albedo {
            Albedo::Uniform(c) => c,
            Albedo::PerVertex(cs) => {
                let (ca, cb, cc) = (cs[a], cs[b], cs[c]);
                let l = l.map(|w| w as f32);
                [0, 1, 2].map(|k| l[0] * ca[k] + l[1] * cb[k] + l[2] * cc[k])
            }
        };
        let lit = self.lights.lit(albedo, n, v, |i| {
            self.shadows[i].as_ref().is_none_or(|m| m.is_lit(p, n))
        });
        let [r, g, b] = self.lights.transform(lit);
        let depth = l[0] * sv[0].depth + l[1] * sv[1].depth + l[2] * sv[2].depth;
        ([r, g, b, 1.0], l, depth)
    }
}

/// View depth and barycentrics per sample.
pub(crate) type SampleBuffers = (Vec<f32>, Vec<[f32; 3]>);

/// Shades every sample of the z-buffer: straight RGBA, row-major; with `buffers`, also the
/// view depth and barycentrics of every sample (+∞ and 0 where empty).
pub(crate) fn shade(input: &ShadeInput, buffers: bool) -> (Vec<[f32; 4]>, Option<SampleBuffers>) {
    let w = input.vis.width;
    let n = w * input.vis.height;
    let mut out = vec![[0.0f32; 4]; n];
    let (mut depth, mut bary) = if buffers {
        (vec![0.0f32; n], vec![[0.0f32; 3]; n])
    } else {
        (vec![], vec![])
    };
    if w == 0 {
        return (out, buffers.then_some((depth, bary)));
    }
    if buffers {
        out.par_chunks_mut(w)
            .zip(depth.par_chunks_mut(w))
            .zip(bary.par_chunks_mut(w))
            .enumerate()
            .with_min_len(4)
            .for_each(|(y, ((row, drow), brow))| {
                for x in 0..w {
                    let (c, l, d) = input.sample(x, y);
                    row[x] = c;
                    drow[x] = d as f32;
                    brow[x] = l.map(|v| v as f32);
                }
            });
    } else {
        out.par_chunks_mut(w)
            .enumerate()
            .with_min_len(4)
            .for_each(|(y, row)| {
                for (x, px) in row.iter_mut().enumerate() {
                    *px = input.sample(x, y).0;
                }
            });
    }
    (out, buffers.then_some((depth, bary)))
}

/// The box filter: `samples` of `n·width` × `n·height` down to `width` × `height`, alpha
/// weighted (see the module docs).
pub(crate) fn downsample(
    samples: Vec<[f32; 4]>,
    n: usize,
    width: usize,
    height: usize,
) -> Vec<[f32; 4]> {
    if n == 1 {
        return samples;
    }
    let wide = n * width;
    let mut out = vec![[0.0f32; 4]; width * height];
    if width == 0 {
        return out;
    }
    let inv = 1.0 / (n * n) as f32;
    out.par_chunks_mut(width).enumerate().for_each(|(y, row)| {
        for (x, px) in row.iter_mut().enumerate() {
            let mut acc = [0.0f32; 4];
            for sy in 0..n {
                let base = (y * n + sy) * wide + x * n;
                for s in &samples[base..base + n] {
                    for k in 0..3 {
                        acc[k] += s[3] * s[k];
                    }
                    acc[3] += s[3];
                }
            }
            *px = if acc[3] > 0.0 {
                [
                    acc[0] / acc[3],
                    acc[1] / acc[3],
                    acc[2] / acc[3],
                    acc[3] * inv,
                ]
            } else {
                [0.0; 4]
            };
        }
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_filter_weights_by_alpha() {
        // 2 × 2 samples: two red opaque, two transparent → red at half alpha.
        let s = [
            [1.0, 0.0, 0.0, 1.0],
            [0.0, 0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0, 1.0],
            [0.0, 0.0, 0.0, 0.0],
        ];
        assert_eq!(downsample(s.to_vec(), 2, 1, 1), vec![[1.0, 0.0, 0.0, 0.5]]);
        // Opaque samples: the plain mean.
        let s = [
            [1.0, 0.0, 0.0, 1.0],
            [0.0, 1.0, 0.0, 1.0],
            [0.0; 4],
            [0.0; 4],
        ];
        let s: Vec<[f32; 4]> = s.iter().map(|c| [c[0], c[1], c[2], 1.0]).collect();
        assert_eq!(
            downsample(s.to_vec(), 2, 1, 1),
            vec![[0.25, 0.25, 0.0, 1.0]]
        );
    }
}
