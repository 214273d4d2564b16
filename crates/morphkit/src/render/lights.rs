//! The illumination model of Blanz & Vetter, "A Morphable Model for the Synthesis of 3D
//! Faces" (SIGGRAPH 1999), §5: ambient light, directed lights with Lambert and Phong terms,
//! then a colour transformation (contrast, gains, offsets).
//!
//! # The model
//! At a surface point with albedo A = (A_r, A_g, A_b), unit normal n and unit direction v
//! towards the viewer, each channel c ∈ {r, g, b} is lit as
//!
//! ```text
//! I_lit,c = a_c · A_c + Σ_l  s_l · L_l,c · ( A_c · max(0, ⟨n, l⟩) + k_s · max(0, ⟨r_l, v⟩)^ν )
//! ```
//!
//! with the ambient intensity a, the directed lights' unit directions l (pointing from the
//! surface **towards** the light) and intensities L_l, the reflected direction
//! r_l = 2⟨n, l⟩ n − l, the specular strength k_s and shininess ν. The specular term is only
//! added where ⟨n, l⟩ > 0. s_l = 0 where the point is in light l's cast shadow, else 1.
//! Then the colour transformation mixes in the luminance Λ = 0.3 I_lit,r + 0.59 I_lit,g +
//! 0.11 I_lit,b with the colour contrast c, and applies per-channel gains g and offsets o:
//!
//! ```text
//! I_c = g_c · ( c · I_lit,c + (1 − c) · Λ ) + o_c
//! ```
//!
//! Intensities and colours are linear, nominally in [0, 1] (no gamma); the image clamps.
//! Light directions are in **camera coordinates** (x right, y up, z towards the viewer), so
//! (0, 0, 1) lights the model from the camera. To attach a light to the model, rotate its
//! direction with the pose ([`Pose::rotate`](super::Pose::rotate)).

use super::RenderError;

/// A light at infinity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DirectedLight {
    /// From the surface towards the light, camera coordinates; any non-zero length.
    pub direction: [f64; 3],
    /// RGB intensity L_l, linear (1 = full).
    pub intensity: [f32; 3],
}

/// Blanz & Vetter's rendering parameters for light and colour (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Illumination {
    /// a: ambient RGB intensity. Default: (0.3, 0.3, 0.3).
    pub ambient: [f32; 3],
    /// The directed lights (any number, also none). Default: one light from the camera,
    /// direction (0, 0, 1), intensity (0.7, 0.7, 0.7).
    pub lights: Vec<DirectedLight>,
    /// k_s: Phong specular strength (≥ 0). Default: 0 (matte).
    pub specular: f32,
    /// ν: Phong shininess exponent (≥ 0). Default: 20.
    pub shininess: f32,
    /// c: colour contrast; 1 keeps colours, 0 gives grey levels, > 1 saturates. Default: 1.
    pub contrast: f32,
    /// g: per-channel gains. Default: (1, 1, 1).
    pub gains: [f32; 3],
    /// o: per-channel offsets. Default: (0, 0, 0).
    pub offsets: [f32; 3],
}

impl Default for Illumination {
    fn default() -> Self {
        Illumination {
            ambient: [0.3; 3],
            lights: vec![DirectedLight {
                direction: [0.0, 0.0, 1.0],
                intensity: [0.7; 3],
            }],
            specular: 0.0,
            shininess: 20.0,
            contrast: 1.0,
            gains: [1.0; 3],
            offsets: [0.0; 3],
        }
    }
}

/// The illumination with normalised light directions, ready for many evaluations.
#[derive(Clone, Debug)]
pub(crate) struct PreparedLights {
    pub ambient: [f32; 3],
    /// (unit direction, intensity).
    pub lights: Vec<([f32; 3], [f32; 3])>,
    specular: f32,
    shininess: f32,
    /// ν when it is a whole number up to 1024: x^ν by repeated squaring, not `powf`.
    shininess_int: Option<i32>,
    contrast: f32,
    gains: [f32; 3],
    offsets: [f32; 3],
}

#[inline]
fn dot(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl Illumination {
    /// Checks that every value is finite, light directions non-zero, k_s and ν ≥ 0.
    pub fn validate(&self) -> Result<(), RenderError> {
        self.prepare().map(|_| ())
    }

    pub(crate) fn prepare(&self) -> Result<PreparedLights, RenderError> {
        let bad = |m: String| Err(RenderError::Illumination(m));
        let finite3 = |v: &[f32; 3]| v.iter().all(|c| c.is_finite());
        for (name, v) in [
            ("ambient", &self.ambient),
            ("gains", &self.gains),
            ("offsets", &self.offsets),
        ] {
            if !finite3(v) {
                return bad(format!("{name} {v:?} is not finite"));
            }
        }
        for (name, v) in [
            ("specular strength", self.specular),
            ("shininess", self.shininess),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(format!("{name} {v} must be finite and ≥ 0"));
            }
        }
        if !self.contrast.is_finite() {
            return bad(format!("contrast {} is not finite", self.contrast));
        }
        let mut lights = Vec::with_capacity(self.lights.len());
        for (i, l) in self.lights.iter().enumerate() {
            let len = l.direction.iter().map(|c| c * c).sum::<f64>().sqrt();
            if !(len.is_finite() && len > 0.0) {
                return bad(format!(
                    "light {i}: direction {:?} must be finite and non-zero",
                    l.direction
                ));
            }
            if !finite3(&l.intensity) {
                return bad(format!(
                    "light {i}: intensity {:?} is not finite",
                    l.intensity
                ));
            }
            lights.push((l.direction.map(|c| (c / len) as f32), l.intensity));
        }
        Ok(PreparedLights {
            ambient: self.ambient,
            lights,
            specular: self.specular,
            shininess: self.shininess,
            shininess_int: (self.shininess.fract() == 0.0 && self.shininess <= 1024.0)
                .then_some(self.shininess as i32),
            contrast: self.contrast,
            gains: self.gains,
            offsets: self.offsets,
        })
    }

    /// The final colour I (after the colour transformation) at one surface point: `albedo`
    /// A, unit `normal` n, unit `view` direction v (towards the viewer), both in camera
    /// coordinates; `in_shadow[l]` is true when light l is occluded (missing entries: lit).
    ///
    /// # Panics
    /// When the illumination is invalid (see [`Illumination::validate`]).
    ///
    /// ```
    /// use morphkit::render::Illumination;
    /// // Default: ambient 0.3 + light 0.7 from the camera; a surface tilted 60° gets
    /// // 0.3 + 0.7 · cos 60° = 0.65 of its albedo.
    /// let n = [60f32.to_radians().sin(), 0.0, 60f32.to_radians().cos()];
    /// let c = Illumination::default().shade_point([1.0, 0.5, 0.0], n, [0.0, 0.0, 1.0], &[]);
    /// assert!((c[0] - 0.65).abs() < 1e-6 && (c[1] - 0.325).abs() < 1e-6 && c[2] == 0.0);
    /// ```
    pub fn shade_point(
        &self,
        albedo: [f32; 3],
        normal: [f32; 3],
        view: [f32; 3],
        in_shadow: &[bool],
    ) -> [f32; 3] {
        let p = self.prepare().expect("a valid illumination");
        p.transform(p.lit(albedo, normal, view, |l| {
            !in_shadow.get(l).copied().unwrap_or(false)
        }))
    }
}

impl PreparedLights {
    /// I_lit (before the colour transformation); `lit(l)` is s_l.
    #[inline]
    pub fn lit(
        &self,
        albedo: [f32; 3],
        n: [f32; 3],
        v: [f32; 3],
        lit: impl Fn(usize) -> bool,
    ) -> [f32; 3] {
        let mut out = [0.0f32; 3];
        for c in 0..3 {
            out[c] = self.ambient[c] * albedo[c];
        }
        for (i, &(l, intensity)) in self.lights.iter().enumerate() {
            let nl = dot(n, l);
            if nl <= 0.0 || !lit(i) {
                continue;
            }
            let mut spec = 0.0;
            if self.specular > 0.0 {
                let r = [
                    2.0 * nl * n[0] - l[0],
                    2.0 * nl * n[1] - l[1],
                    2.0 * nl * n[2] - l[2],
                ];
                let rv = dot(r, v);
                if rv > 0.0 {
                    spec = self.specular
                        * match self.shininess_int {
                            Some(k) => rv.powi(k),
                            None => rv.powf(self.shininess),
                        };
                }
            }
            for c in 0..3 {
                out[c] += intensity[c] * (albedo[c] * nl + spec);
            }
        }
        out
    }

    /// The colour transformation I = g · (c · I_lit + (1 − c) · Λ) + o.
    #[inline]
    pub fn transform(&self, lit: [f32; 3]) -> [f32; 3] {
        let lum = 0.3 * lit[0] + 0.59 * lit[1] + 0.11 * lit[2];
        let k = self.contrast;
        let mut out = [0.0; 3];
        for c in 0..3 {
            out[c] = self.gains[c] * (k * lit[c] + (1.0 - k) * lum) + self.offsets[c];
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lambert_and_ambient() {
        let ill = Illumination {
            ambient: [0.1, 0.2, 0.3],
            lights: vec![DirectedLight {
                direction: [0.0, 3.0, 0.0], // any length
                intensity: [1.0, 0.5, 0.25],
            }],
            ..Illumination::default()
        };
        let n = [0.0, 0.6, 0.8];
        let c = ill.shade_point([1.0; 3], n, [0.0, 0.0, 1.0], &[]);
        for (k, want) in [0.1 + 0.6, 0.2 + 0.3, 0.3 + 0.15].into_iter().enumerate() {
            assert!((c[k] - want).abs() < 1e-6, "{c:?}");
        }
        // In shadow, or facing away: ambient only.
        let shadowed = ill.shade_point([1.0; 3], n, [0.0, 0.0, 1.0], &[true]);
        let away = ill.shade_point([1.0; 3], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0], &[]);
        assert_eq!(shadowed, [0.1, 0.2, 0.3]);
        assert_eq!(away, [0.1, 0.2, 0.3]);
    }

    #[test]
    fn phong_highlight_peaks_at_the_mirror_direction() {
        let ill = Illumination {
            ambient: [0.0; 3],
            lights: vec![DirectedLight {
                direction: [0.0, 0.0, 1.0],
                intensity: [1.0; 3],
            }],
            specular: 0.5,
            shininess: 10.0,
            ..Illumination::default()
        };
        // Normal towards light and viewer: Lambert 1 + k_s · 1 on a black surface.
        let c = ill.shade_point([0.0; 3], [0.0, 0.0, 1.0], [0.0, 0.0, 1.0], &[]);
        assert!((c[0] - 0.5).abs() < 1e-6);
        // Tilted by 30°: r is at 60° from v, ⟨r, v⟩ = cos 60°.
        let (s, co) = 30f32.to_radians().sin_cos();
        let c = ill.shade_point([0.0; 3], [s, 0.0, co], [0.0, 0.0, 1.0], &[]);
        assert!((c[0] - 0.5 * 0.5f32.powi(10)).abs() < 1e-6);
        // A fractional shininess takes powf.
        let ill = Illumination {
            shininess: 2.5,
            ..ill
        };
        let c = ill.shade_point([0.0; 3], [s, 0.0, co], [0.0, 0.0, 1.0], &[]);
        assert!((c[0] - 0.5 * 0.5f32.powf(2.5)).abs() < 1e-6);
    }

    #[test]
    fn colour_transformation() {
        let ill = Illumination {
            ambient: [1.0; 3],
            lights: vec![],
            contrast: 0.0,
            gains: [2.0, 1.0, 1.0],
            offsets: [0.0, 0.0, 0.1],
            ..Illumination::default()
        };
        // Contrast 0: luminance in every channel, then gains and offsets.
        let c = ill.shade_point([1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, 1.0], &[]);
        assert!((c[0] - 0.6).abs() < 1e-6 && (c[1] - 0.3).abs() < 1e-6);
        assert!((c[2] - 0.4).abs() < 1e-6);
    }

    #[test]
    fn invalid_parameters_are_errors() {
        let mut ill = Illumination::default();
        ill.lights[0].direction = [0.0; 3];
        assert!(
            matches!(ill.validate(), Err(RenderError::Illumination(m)) if m.contains("light 0"))
        );
        let ill = Illumination {
            shininess: -1.0,
            ..Illumination::default()
        };
        assert!(ill.validate().is_err());
    }
}
