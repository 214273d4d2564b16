//! Cast shadows of directed lights by shadow maps (Williams, "Casting curved shadows on
//! curved surfaces", SIGGRAPH 1978).
//!
//! # Algorithm
//! For a light from unit direction l (towards the light), an orthonormal frame (u, w, l) is
//! built and the mesh is rendered orthographically along −l into a square z-buffer of
//! `size` × `size` texels that just holds the mesh's extent in (u, w) (one texel of margin):
//! texel (i, j) stores the smallest distance from the light, δ = −⟨P, l⟩, of any triangle
//! (both sides, no culling) over its centre. A surface point P with shading normal n is lit
//! when
//!
//! ```text
//! δ(P) ≤ δ_map(nearest texel) + b · τ · (1 + min(tan θ, 10)),     cos θ = ⟨n, l⟩,
//! ```
//!
//! with the texel width τ and the bias b in texels: a constant part for the rounding of the
//! map plus a slope-scaled part, because the receiving point lies up to √2/2 texels away from
//! the texel centre where the map's depth was taken. Points outside the map are lit.
//!
//! # Failure modes
//! Like every shadow map: too small a bias gives "shadow acne" (speckled self-shadowing on
//! lit surfaces), too large a bias "peter-panning" (shadows detached from thin occluders
//! closer than the bias). Shadow edges are stair-stepped at the texel size (no filtering);
//! occluders thinner than a texel may be missed. Cost: one more visibility pass per light at
//! `size`², with both faces of every triangle.

use super::zbuffer::{depth_keys, Culling, DepthInterpolation, ScreenVertex};
use crate::geom::vec3::{cross, dot, normalize};
use rayon::prelude::*;

/// The depth map of a mesh as seen from one directed light.
#[derive(Clone, Debug)]
pub struct ShadowMap {
    /// The frame: u and w span the map, l points to the light.
    u: [f64; 3],
    w: [f64; 3],
    l: [f64; 3],
    /// (⟨P, u⟩, ⟨P, w⟩) at the map's corner (−½, −½).
    origin: [f64; 2],
    /// Texel width τ, in the mesh's units.
    texel: f64,
    size: usize,
    /// δ per texel, row-major; +∞ where no triangle is.
    depth: Vec<f32>,
    bias: f64,
}

impl ShadowMap {
    /// Renders the map of `triangles` over `positions` for the light towards `direction`
    /// (non-zero), `size` ≥ 2 texels square, with depth bias `bias_texels` (see the module
    /// docs). Positions and direction are in the same frame (the renderer uses camera
    /// coordinates); non-finite positions are ignored for the extent.
    ///
    /// # Panics
    /// When an index is out of range, `direction` is zero or `size` < 2.
    pub fn build(
        positions: &[[f64; 3]],
        triangles: &[[u32; 3]],
        direction: [f64; 3],
        size: usize,
        bias_texels: f64,
    ) -> ShadowMap {
        assert!(size >= 2, "shadow map size ≥ 2");
        let l = normalize(direction);
        assert!(l.iter().all(|c| c.is_finite()), "non-zero light direction");
        // Any vector not parallel to l gives the frame.
        let helper = if l[0].abs() < 0.9 {
            [1.0, 0.0, 0.0]
        } else {
            [0.0, 1.0, 0.0]
        };
        let u = normalize(cross(helper, l));
        let w = cross(l, u);
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in positions.iter().filter(|p| p.iter().all(|c| c.is_finite())) {
            let q = [dot(*p, u), dot(*p, w)];
            for c in 0..2 {
                lo[c] = lo[c].min(q[c]);
                hi[c] = hi[c].max(q[c]);
            }
        }
        if lo[0] > hi[0] {
            lo = [0.0; 2];
            hi = [0.0; 2];
        }
        let extent = (hi[0] - lo[0]).max(hi[1] - lo[1]);
        // One texel of margin on each side.
        let texel = if extent > 0.0 {
            extent / (size - 2).max(1) as f64
        } else {
            1.0
        };
        let origin = [lo[0] - texel, lo[1] - texel];
        let mut map = ShadowMap {
            u,
            w,
            l,
            origin,
            texel,
            size,
            depth: Vec::new(),
            bias: bias_texels,
        };
        let screen: Vec<ScreenVertex> = positions
            .par_iter()
            .with_min_len(4096)
            .map(|&p| map.to_map(p))
            .collect();
        map.depth = depth_keys(
            &screen,
            triangles,
            size,
            size,
            DepthInterpolation::Linear,
            Culling::None,
        );
        map
    }

    /// Map coordinates (texel centres at integers) and distance from the light.
    #[inline]
    fn to_map(&self, p: [f64; 3]) -> ScreenVertex {
        ScreenVertex {
            x: (dot(p, self.u) - self.origin[0]) / self.texel - 0.5,
            y: (dot(p, self.w) - self.origin[1]) / self.texel - 0.5,
            depth: -dot(p, self.l),
        }
    }

    /// The texel width τ, in the mesh's units.
    pub fn texel_size(&self) -> f64 {
        self.texel
    }

    /// True when point `p` with unit shading normal `n` receives this light (see the module
    /// docs for the test and its bias).
    #[inline]
    pub fn is_lit(&self, p: [f64; 3], n: [f32; 3]) -> bool {
        let m = self.to_map(p);
        let (i, j) = ((m.x + 0.5).floor(), (m.y + 0.5).floor());
        let s = self.size as f64;
        if !(i >= 0.0 && j >= 0.0 && i < s && j < s) {
            return true;
        }
        let stored = self.depth[j as usize * self.size + i as usize];
        if stored == f32::INFINITY {
            return true;
        }
        let c = (f64::from(n[0]) * self.l[0]
            + f64::from(n[1]) * self.l[1]
            + f64::from(n[2]) * self.l[2])
            .abs()
            .clamp(1e-3, 1.0);
        let tan = ((1.0 - c * c).sqrt() / c).min(10.0);
        m.depth <= f64::from(stored) + self.bias * self.texel * (1.0 + tan)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_square_shadows_the_plane_below_it() {
        // Ground: the square [−2, 2]² at z = 0; occluder: [−0.5, 0.5]² at z = 1; light from +z.
        let mut pos = vec![
            [-2.0, -2.0, 0.0],
            [2.0, -2.0, 0.0],
            [2.0, 2.0, 0.0],
            [-2.0, 2.0, 0.0],
        ];
        pos.extend([
            [-0.5, -0.5, 1.0],
            [0.5, -0.5, 1.0],
            [0.5, 0.5, 1.0],
            [-0.5, 0.5, 1.0],
        ]);
        let tris = [[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]];
        let map = ShadowMap::build(&pos, &tris, [0.0, 0.0, 1.0], 64, 1.0);
        let up = [0.0, 0.0, 1.0];
        assert!(!map.is_lit([0.0, 0.0, 0.0], up));
        assert!(!map.is_lit([0.4, -0.4, 0.0], up));
        assert!(map.is_lit([0.7, 0.0, 0.0], up));
        assert!(map.is_lit([-1.5, 1.5, 0.0], up));
        // The occluder itself is lit (no acne), and points above it too.
        assert!(map.is_lit([0.1, 0.2, 1.0], up));
        assert!(map.is_lit([0.0, 0.0, 2.0], up));
        // Outside the map: lit.
        assert!(map.is_lit([10.0, 0.0, -5.0], up));
    }

    #[test]
    fn oblique_light_moves_the_shadow() {
        // Light from 45° towards +x: the shadow of a point at height 1 falls 1 unit to −x.
        let pos = [
            [-3.0, -2.0, 0.0],
            [2.0, -2.0, 0.0],
            [2.0, 2.0, 0.0],
            [-3.0, 2.0, 0.0],
            [-0.25, -0.25, 1.0],
            [0.25, -0.25, 1.0],
            [0.25, 0.25, 1.0],
            [-0.25, 0.25, 1.0],
        ];
        let tris = [[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]];
        let map = ShadowMap::build(&pos, &tris, [1.0, 0.0, 1.0], 256, 1.0);
        let up = [0.0, 0.0, 1.0];
        assert!(!map.is_lit([-1.0, 0.0, 0.0], up));
        assert!(map.is_lit([0.0, 0.0, 0.0], up));
    }
}
