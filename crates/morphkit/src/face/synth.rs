//! A **synthetic** population of registered faces with per-vertex colour and labelled
//! attributes — no registry ships face scans, so tests, examples and benchmarks make their
//! own. These are not real people: the shapes are one real face topology deformed by smooth
//! random bumps, and the colours are painted from landmark regions.
//!
//! The base is MediaPipe's canonical face mesh (468 vertices, 898 triangles, cm, Apache-2.0,
//! Copyright Google LLC; embedded from `data/canonical_face.obj` with its notice), refined by
//! Loop subdivision ([`subdivide_smooth`](super::subdivide::subdivide_smooth), `levels`
//! times; 3 levels give 28 881 vertices and 57 472 triangles) into a smooth surface. The 468
//! canonical vertices stay vertices 0–467 (moved onto that surface), so MediaPipe's landmark
//! ids are vertex ids of every synthetic face.
//!
//! A face is S = S₀ + Σⱼ aⱼ dⱼ + Σₐ ℓₐ Dₐ and T = T(skin, lips, brows, eyes) + Σₐ ℓₐ Eₐ:
//! - identity: [`IDENTITY_MODES`] displacement fields dⱼ (global width/height/depth and
//!   Gaussian radial-basis bumps exp(−‖p − c‖²/2r²) anchored at named landmarks — jaw, chin,
//!   nose, cheeks, cheekbones, brows, lips, eye sockets, forehead, temples — mirrored for
//!   symmetry, plus two small one-sided bumps for asymmetry), aⱼ ~ N(0, σⱼ²) in cm, and
//!   [`DETAIL_BUMPS`] small bumps per face at random vertices along the normal (radius
//!   0.8–1.5 cm, amplitude N(0, 0.08²) cm), so that m faces span m − 1 dimensions as real
//!   scans would;
//! - attributes: the labels ℓ = (weight, masculinity, smile) of [`ATTRIBUTES`] times known
//!   shape directions Dₐ ([`Generator::shape_direction`], cm per unit label) and colour
//!   directions Eₐ ([`Generator::color_direction`]); weight and masculinity ~ N(0, 1),
//!   smile ~ U(0, 1), independent of each other and of the identity;
//! - colour: a skin tone between light and dark, blush, lip colour inside the outer lip
//!   contour, eyebrow hair colour inside the brow contours, sclera, iris and pupil inside the
//!   eye contours (soft edges of 0.1 cm).
//!
//! Deterministic: face i of seed s depends only on (s, i) (SplitMix64), on every platform.
//! Cost: O(modes · n) per face after an O(modes · n) precompute.
//!
//! ```
//! use morphkit::face::synth::Generator;
//! let g = Generator::new(1); // one level: 1 806 vertices; 3 levels for the real thing
//! let f = g.face(7, 0);        // seed 7, face 0
//! assert_eq!(f.mesh.positions.len(), g.num_vertices());
//! assert_eq!(f.mesh.colors.len(), g.num_vertices());
//! let [weight, masculinity, smile] = f.labels;
//! assert!((0.0..1.0).contains(&smile));
//! ```

use super::subdivide::{subdivide, subdivide_smooth};
use crate::mesh::{parse_mesh, Mesh, MeshFormat};
use crate::random::Rng;
use rayon::prelude::*;

/// MediaPipe's canonical face mesh as an OBJ file (with its Apache-2.0 notice).
pub const CANONICAL_FACE_OBJ: &str = include_str!("../../data/canonical_face.obj");

/// The attribute labels the generator controls, in `labels.csv` column order.
pub const ATTRIBUTES: [&str; 3] = ["weight", "masculinity", "smile"];

/// The number of identity displacement fields.
pub const IDENTITY_MODES: usize = 24;

/// The number of small random bumps of individual detail per face.
pub const DETAIL_BUMPS: usize = 8;

/// The canonical face: 468 vertices, 898 triangles, cm; y up, x to the face's left, z out of
/// the face.
pub fn canonical_face() -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let mesh = parse_mesh(
        CANONICAL_FACE_OBJ.as_bytes(),
        MeshFormat::Obj,
        "canonical_face.obj",
    )
    .expect("the embedded canonical face parses");
    let triangles = mesh.triangles().collect();
    (mesh.positions, triangles)
}

/// The canonical face refined by Loop subdivision `levels` times
/// ([`subdivide_smooth`]): a smooth surface, with vertices 0–467 the canonical ones moved
/// onto it (for 3 levels by 1 mm on average, 3 mm at most).
pub fn refined_face(levels: u32) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let (mut p, mut t) = canonical_face();
    for _ in 0..levels {
        (p, t) = subdivide_smooth(&p, &t);
    }
    (p, t)
}

/// The canonical face's texture coordinates, one per vertex: u right, v up (OBJ's
/// convention) in [0, 1] — the file's `vt` lines, whose v runs down, flipped.
pub fn canonical_uvs() -> Vec<[f64; 2]> {
    CANONICAL_FACE_OBJ
        .lines()
        .filter_map(|l| l.strip_prefix("vt "))
        .map(|l| {
            let mut w = l
                .split_whitespace()
                .map(|x| x.parse::<f64>().unwrap_or(0.0));
            [w.next().unwrap_or(0.0), 1.0 - w.next().unwrap_or(0.0)]
        })
        .collect()
}

/// Texture coordinates for a mesh of `num_vertices` vertices and `triangles`: if they are
/// the canonical face refined k ≤ 4 times ([`refined_face`]), the canonical coordinates
/// refined k times by the interpolating [`subdivide`] (the same triangles; the coarse
/// layout kept); otherwise `None`.
pub fn canonical_uvs_for(num_vertices: usize, triangles: &[[u32; 3]]) -> Option<Vec<[f32; 2]>> {
    let (_, mut t) = canonical_face();
    let mut uv: Vec<[f64; 3]> = canonical_uvs().iter().map(|u| [u[0], u[1], 0.0]).collect();
    for _ in 0..=4 {
        if uv.len() == num_vertices && t == triangles {
            return Some(uv.iter().map(|p| [p[0] as f32, p[1] as f32]).collect());
        }
        if uv.len() >= num_vertices {
            return None;
        }
        (uv, t) = subdivide(&uv, &t);
    }
    None
}

/// Landmark contours (MediaPipe ids) that the colours are painted from.
pub mod contours {
    /// The outer lip contour.
    pub const LIPS: [u32; 20] = [
        61, 185, 40, 39, 37, 0, 267, 269, 270, 409, 291, 375, 321, 405, 314, 17, 84, 181, 91, 146,
    ];
    /// The subject's right eye (negative x).
    pub const RIGHT_EYE: [u32; 16] = [
        33, 246, 161, 160, 159, 158, 157, 173, 133, 155, 154, 153, 145, 144, 163, 7,
    ];
    /// The subject's left eye.
    pub const LEFT_EYE: [u32; 16] = [
        263, 466, 388, 387, 386, 385, 384, 398, 362, 382, 381, 380, 374, 373, 390, 249,
    ];
    /// The subject's right eyebrow.
    pub const RIGHT_BROW: [u32; 10] = [70, 63, 105, 66, 107, 55, 65, 52, 53, 46];
    /// The subject's left eyebrow.
    pub const LEFT_BROW: [u32; 10] = [300, 293, 334, 296, 336, 285, 295, 282, 283, 276];
}

/// One synthetic face.
#[derive(Clone, Debug)]
pub struct SynthFace {
    /// The mesh, with per-vertex colours.
    pub mesh: Mesh,
    /// The labels, in [`ATTRIBUTES`] order.
    pub labels: [f64; 3],
}

/// The precomputed generator: base mesh, displacement fields, colour masks.
#[derive(Clone, Debug)]
pub struct Generator {
    base: Vec<[f64; 3]>,
    triangles: Vec<[u32; 3]>,
    identity: Vec<(f64, Vec<[f64; 3]>)>,
    attribute_shape: [Vec<[f64; 3]>; 3],
    attribute_color: [Vec<[f32; 3]>; 3],
    masks: Masks,
    normals: Vec<[f64; 3]>,
}

#[derive(Clone, Debug)]
struct Masks {
    lips: Vec<f32>,
    brows: Vec<f32>,
    /// Per vertex: (inside an eye, distance to that eye's centre in the xy plane, cm).
    eyes: Vec<(f32, f32)>,
    cheeks: Vec<f32>,
}

/// What a displacement bump points along.
#[derive(Clone, Copy)]
enum Along {
    /// The base mesh's outward vertex normal.
    Normal,
    /// A fixed direction; mirrored bumps negate its x.
    Axis([f64; 3]),
}

impl Generator {
    /// The generator on the canonical face subdivided `levels` times (3 for ≥ 10k vertices).
    pub fn new(levels: u32) -> Self {
        let (base, triangles) = refined_face(levels);
        let normals = outward_normals(&base, &triangles);
        let lm = |i: u32| base[i as usize];
        // A pair of mirrored Gaussian bumps (or one, if `mirror` is false).
        let bump = |id: u32, radius: f64, along: Along, mirror: bool| -> Vec<[f64; 3]> {
            let c = lm(id);
            let centres: Vec<([f64; 3], f64)> = if mirror {
                vec![(c, 1.0), ([-c[0], c[1], c[2]], -1.0)]
            } else {
                vec![(c, 1.0)]
            };
            base.par_iter()
                .zip(&normals)
                .map(|(p, n)| {
                    let mut d = [0.0; 3];
                    for &(c, flip) in &centres {
                        let r2: f64 = (0..3).map(|k| (p[k] - c[k]).powi(2)).sum();
                        let w = (-r2 / (2.0 * radius * radius)).exp();
                        let dir = match along {
                            Along::Normal => *n,
                            Along::Axis(a) => [a[0] * flip, a[1], a[2]],
                        };
                        for k in 0..3 {
                            d[k] += w * dir[k];
                        }
                    }
                    d
                })
                .collect()
        };
        let zmean = base.iter().map(|p| p[2]).sum::<f64>() / base.len() as f64;
        let global = |f: &dyn Fn(&[f64; 3]) -> [f64; 3]| base.iter().map(f).collect::<Vec<_>>();
        let out_x = |s: f64| Along::Axis([-s, 0.0, 0.0]); // landmark ids below are on the right (x < 0)
        let identity: Vec<(f64, Vec<[f64; 3]>)> = vec![
            (0.06, global(&|p| [p[0], 0.0, 0.0])), // face width (relative)
            (0.05, global(&|p| [0.0, p[1], 0.0])), // face height
            (0.05, global(&|p| [0.0, 0.0, p[2] - zmean])), // face depth
            (0.5, bump(172, 2.5, out_x(1.0), true)), // jaw width
            (0.4, bump(152, 3.0, Along::Axis([0.0, -1.0, 0.3]), false)), // chin length (wide, so the chin's outline stays round)
            (0.3, bump(152, 1.5, Along::Axis([0.0, 0.0, 1.0]), false)),  // chin forward
            (0.35, bump(1, 1.2, Along::Axis([0.0, 0.0, 1.0]), false)),   // nose length
            (0.25, bump(6, 1.2, Along::Axis([0.0, 0.0, 1.0]), false)),   // nose bridge
            (0.2, bump(129, 0.9, out_x(1.0), true)),                     // nose width
            (0.25, bump(1, 1.5, Along::Axis([0.0, 1.0, 0.0]), false)),   // nose tip height
            (0.3, bump(50, 2.0, Along::Normal, true)),                   // cheeks
            (0.25, bump(117, 1.8, Along::Normal, true)),                 // cheekbones
            (0.25, bump(105, 1.5, Along::Axis([0.0, 0.0, 1.0]), true)),  // brow ridge
            (0.2, bump(105, 1.5, Along::Axis([0.0, 1.0, 0.0]), true)),   // brow height
            (0.15, bump(0, 1.0, Along::Axis([0.0, 0.0, 1.0]), false)),   // upper lip
            (0.15, bump(17, 1.0, Along::Axis([0.0, 0.0, 1.0]), false)),  // lower lip
            (0.2, bump(61, 0.8, out_x(1.0), true)),                      // mouth width
            (0.2, bump(159, 1.2, Along::Axis([0.0, 0.0, -1.0]), true)),  // eye sockets
            (0.2, bump(133, 1.5, out_x(1.0), true)),                     // eye spacing
            (0.3, bump(151, 3.0, Along::Axis([0.0, 0.0, 1.0]), false)),  // forehead
            (0.4, bump(234, 2.5, out_x(1.0), true)),                     // temples / face contour
            (0.3, bump(10, 2.5, Along::Axis([0.0, 1.0, 0.0]), false)),   // forehead height
            (0.1, bump(50, 2.0, Along::Normal, false)), // one-sided cheek (asymmetry)
            (0.1, bump(172, 2.0, out_x(1.0), false)),   // one-sided jaw (asymmetry)
        ];
        debug_assert_eq!(identity.len(), IDENTITY_MODES);
        let sum = |fields: &[(f64, Vec<[f64; 3]>)]| -> Vec<[f64; 3]> {
            let mut out = vec![[0.0; 3]; base.len()];
            for (s, f) in fields {
                for (o, d) in out.iter_mut().zip(f) {
                    for k in 0..3 {
                        o[k] += s * d[k];
                    }
                }
            }
            out
        };
        let weight = sum(&[
            (0.45, bump(50, 2.0, Along::Normal, true)),
            (0.4, bump(172, 2.5, out_x(1.0), true)),
            (0.3, bump(152, 3.0, Along::Axis([0.0, -1.0, 0.2]), false)),
            (0.3, bump(234, 2.5, out_x(1.0), true)),
        ]);
        let masculinity = sum(&[
            (0.45, bump(172, 2.5, out_x(1.0), true)),
            (0.5, bump(152, 3.0, Along::Axis([0.0, -1.0, 0.4]), false)),
            (0.45, bump(105, 1.5, Along::Axis([0.0, 0.0, 1.0]), true)),
            (0.3, bump(1, 1.2, Along::Axis([0.0, 0.0, 1.0]), false)),
            (0.2, bump(129, 0.9, out_x(1.0), true)),
            (-0.15, bump(0, 1.0, Along::Axis([0.0, 0.0, 1.0]), false)),
            (-0.15, bump(17, 1.0, Along::Axis([0.0, 0.0, 1.0]), false)),
        ]);
        let smile = sum(&[
            (0.9, bump(61, 0.9, Along::Axis([-0.55, 0.6, -0.4]), true)),
            (0.5, bump(50, 1.6, Along::Axis([0.0, 0.9, 0.4]), true)),
            (0.15, bump(17, 1.0, Along::Axis([0.0, -1.0, 0.0]), false)),
        ]);
        let masks = Masks::new(&base);
        let n = base.len();
        let weight_c: Vec<[f32; 3]> = masks
            .cheeks
            .iter()
            .map(|&c| [0.03 * c, -0.01 * c, -0.01 * c])
            .collect();
        let masc_c: Vec<[f32; 3]> = (0..n)
            .map(|i| {
                let (l, b) = (masks.lips[i], masks.brows[i]);
                let skin = -0.04 * (1.0 - l - b).max(0.0);
                [
                    skin - 0.06 * l - 0.08 * b,
                    skin + 0.02 * l - 0.07 * b,
                    skin + 0.02 * l - 0.06 * b,
                ]
            })
            .collect();
        let smile_c = masks
            .cheeks
            .iter()
            .map(|&c| [0.015 * c, 0.0, 0.0])
            .collect();
        Generator {
            base,
            triangles,
            identity,
            attribute_shape: [weight, masculinity, smile],
            attribute_color: [weight_c, masc_c, smile_c],
            masks,
            normals,
        }
    }

    /// The number of vertices of every face.
    pub fn num_vertices(&self) -> usize {
        self.base.len()
    }

    /// The refined canonical face (before any variation).
    pub fn base_positions(&self) -> &[[f64; 3]] {
        &self.base
    }

    /// The triangles shared by every face.
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// The shape change per unit of attribute `a` ([`ATTRIBUTES`] index), cm per vertex.
    ///
    /// # Panics
    /// If `a >= 3`.
    pub fn shape_direction(&self, a: usize) -> &[[f64; 3]] {
        &self.attribute_shape[a]
    }

    /// The colour change per unit of attribute `a`, RGB per vertex (before clamping).
    ///
    /// # Panics
    /// If `a >= 3`.
    pub fn color_direction(&self, a: usize) -> &[[f32; 3]] {
        &self.attribute_color[a]
    }

    /// Face `index` of the population with `seed`.
    pub fn face(&self, seed: u64, index: u64) -> SynthFace {
        let mut rng = Rng::new(seed ^ index.wrapping_mul(0x9e37_79b9_7f4a_7c15).rotate_left(17));
        for _ in 0..3 {
            rng.next_u64();
        }
        let amps: Vec<f64> = self
            .identity
            .iter()
            .map(|(s, _)| s * rng.normal())
            .collect();
        let labels = [rng.normal(), rng.normal(), rng.uniform()];
        let mut positions = self.base.clone();
        for (a, (_, f)) in amps.iter().zip(&self.identity) {
            for (p, d) in positions.iter_mut().zip(f) {
                for k in 0..3 {
                    p[k] += a * d[k];
                }
            }
        }
        for (l, f) in labels.iter().zip(&self.attribute_shape) {
            for (p, d) in positions.iter_mut().zip(f) {
                for k in 0..3 {
                    p[k] += l * d[k];
                }
            }
        }
        // Individual detail: a few small bumps at random places, along the normal.
        for _ in 0..DETAIL_BUMPS {
            let c = self.base[(rng.next_u64() % self.base.len() as u64) as usize];
            let r = 0.8 + 0.7 * rng.uniform();
            let a = 0.08 * rng.normal();
            for (p, (b, n)) in positions
                .iter_mut()
                .zip(self.base.iter().zip(&self.normals))
            {
                let d2: f64 = (0..3).map(|k| (b[k] - c[k]).powi(2)).sum();
                if d2 < 9.0 * r * r {
                    let w = a * (-d2 / (2.0 * r * r)).exp();
                    for k in 0..3 {
                        p[k] += w * n[k];
                    }
                }
            }
        }
        let colors = self.paint(&mut rng, &labels);
        let mut mesh = Mesh::from_triangles(positions, &self.triangles);
        mesh.colors = colors;
        SynthFace { mesh, labels }
    }

    /// Faces `0..count` of the population with `seed`, in parallel.
    pub fn population(&self, seed: u64, count: usize) -> Vec<SynthFace> {
        (0..count as u64)
            .into_par_iter()
            .map(|i| self.face(seed, i))
            .collect()
    }

    fn paint(&self, rng: &mut Rng, labels: &[f64; 3]) -> Vec<[f32; 3]> {
        let lerp = |a: [f64; 3], b: [f64; 3], t: f64| -> [f64; 3] {
            std::array::from_fn(|k| a[k] + (b[k] - a[k]) * t)
        };
        let tone = rng.uniform().powf(1.3);
        let mut skin = lerp([0.96, 0.80, 0.69], [0.42, 0.28, 0.20], tone);
        skin[0] += 0.03 * rng.normal();
        let blush = 0.08 * rng.uniform();
        let lip = [
            skin[0] * (0.86 + 0.05 * rng.normal()),
            skin[1] * (0.56 + 0.04 * rng.normal()),
            skin[2] * (0.58 + 0.04 * rng.normal()),
        ];
        let hair = lerp(
            [0.16, 0.11, 0.07],
            [0.62, 0.48, 0.30],
            rng.uniform().powi(2),
        );
        let brow_density = 0.6 + 0.35 * rng.uniform();
        let iris = match rng.next_u64() % 3 {
            0 => [0.36, 0.22, 0.10],
            1 => [0.30, 0.45, 0.62],
            _ => [0.35, 0.45, 0.25],
        };
        let m = &self.masks;
        (0..self.base.len())
            .map(|i| {
                let mut c = skin;
                let ch = m.cheeks[i] as f64 * blush;
                c = [c[0] + ch, c[1] - 0.4 * ch, c[2] - 0.4 * ch];
                c = lerp(c, lip, m.lips[i] as f64);
                c = lerp(c, hair, m.brows[i] as f64 * brow_density);
                let (inside, r) = m.eyes[i];
                if inside > 0.0 {
                    let eye = if r < 0.2 {
                        [0.03, 0.03, 0.03]
                    } else if r < 0.5 {
                        iris
                    } else {
                        [0.92, 0.90, 0.87]
                    };
                    c = lerp(c, eye, inside as f64);
                }
                let mut out = [0.0f32; 3];
                for k in 0..3 {
                    let v = c[k]
                        + labels
                            .iter()
                            .zip(&self.attribute_color)
                            .map(|(l, d)| l * d[i][k] as f64)
                            .sum::<f64>();
                    out[k] = v.clamp(0.0, 1.0) as f32;
                }
                out
            })
            .collect()
    }
}

impl Masks {
    fn new(base: &[[f64; 3]]) -> Self {
        let poly = |ids: &[u32]| -> Vec<[f64; 2]> {
            ids.iter()
                .map(|&i| [base[i as usize][0], base[i as usize][1]])
                .collect()
        };
        let lips = poly(&contours::LIPS);
        let brows = [poly(&contours::RIGHT_BROW), poly(&contours::LEFT_BROW)];
        let eyes = [poly(&contours::RIGHT_EYE), poly(&contours::LEFT_EYE)];
        let centre = |p: &[[f64; 2]]| -> [f64; 2] {
            let n = p.len() as f64;
            [
                p.iter().map(|q| q[0]).sum::<f64>() / n,
                p.iter().map(|q| q[1]).sum::<f64>() / n,
            ]
        };
        let eye_centres = [centre(&eyes[0]), centre(&eyes[1])];
        let cheek = [base[50], base[280]];
        // Only the front of the face (z above the eye corners' depth minus a margin) is painted.
        let zmin = base[33][2] - 1.5;
        let soft = |d: f64| -> f32 { smoothstep(-0.05, 0.05, d) as f32 };
        let mut m = Masks {
            lips: vec![],
            brows: vec![],
            eyes: vec![],
            cheeks: vec![],
        };
        for p in base {
            let q = [p[0], p[1]];
            let front = p[2] > zmin;
            m.lips.push(if front {
                soft(signed_inside(&lips, q))
            } else {
                0.0
            });
            m.brows.push(if front {
                brows
                    .iter()
                    .map(|b| soft(signed_inside(b, q)))
                    .fold(0.0, f32::max)
            } else {
                0.0
            });
            let mut eye = (0.0f32, 0.0f32);
            for (e, c) in eyes.iter().zip(&eye_centres) {
                let w = if front {
                    soft(signed_inside(e, q))
                } else {
                    0.0
                };
                if w > eye.0 {
                    eye = (
                        w,
                        ((q[0] - c[0]).powi(2) + (q[1] - c[1]).powi(2)).sqrt() as f32,
                    );
                }
            }
            m.eyes.push(eye);
            let ch = cheek
                .iter()
                .map(|c| {
                    (-(0..3).map(|k| (p[k] - c[k]).powi(2)).sum::<f64>() / (2.0 * 1.6 * 1.6)).exp()
                })
                .sum::<f64>();
            m.cheeks.push(ch as f32);
        }
        m
    }
}

fn smoothstep(a: f64, b: f64, x: f64) -> f64 {
    let t = ((x - a) / (b - a)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// The distance from `q` to the polygon's boundary, positive inside (even-odd rule).
fn signed_inside(poly: &[[f64; 2]], q: [f64; 2]) -> f64 {
    let mut inside = false;
    let mut d2 = f64::INFINITY;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        if (a[1] > q[1]) != (b[1] > q[1])
            && q[0] < a[0] + (q[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0])
        {
            inside = !inside;
        }
        let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
        let t = (((q[0] - a[0]) * ex + (q[1] - a[1]) * ey) / (ex * ex + ey * ey)).clamp(0.0, 1.0);
        d2 = d2.min((q[0] - a[0] - t * ex).powi(2) + (q[1] - a[1] - t * ey).powi(2));
    }
    if inside {
        d2.sqrt()
    } else {
        -d2.sqrt()
    }
}

/// Area-weighted vertex normals, flipped if needed so that they point out of the face (+z on
/// average).
fn outward_normals(p: &[[f64; 3]], t: &[[u32; 3]]) -> Vec<[f64; 3]> {
    let mut n = vec![[0.0; 3]; p.len()];
    for tri in t {
        let [a, b, c] = tri.map(|i| p[i as usize]);
        let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        let x = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        for &i in tri {
            for k in 0..3 {
                n[i as usize][k] += x[k];
            }
        }
    }
    let sign = if n.iter().map(|v| v[2]).sum::<f64>() < 0.0 {
        -1.0
    } else {
        1.0
    };
    for v in &mut n {
        let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt().max(1e-300);
        for k in 0..3 {
            v[k] *= sign / l;
        }
    }
    n
}

/// `labels.csv`: a header `file,weight,masculinity,smile`, then one line per face.
pub fn labels_csv(files: &[String], labels: &[[f64; 3]]) -> String {
    let mut s = format!("file,{}\n", ATTRIBUTES.join(","));
    for (f, l) in files.iter().zip(labels) {
        s.push_str(&format!("{f},{},{},{}\n", l[0], l[1], l[2]));
    }
    s
}

/// The file name of face `i`: `face_0007.ply`.
pub fn face_file_name(i: usize) -> String {
    format!("face_{i:04}.ply")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refined_faces_get_the_canonical_texture_coordinates() {
        let canonical = canonical_uvs();
        assert_eq!(canonical.len(), 468);
        assert!(canonical
            .iter()
            .all(|uv| (0.0..=1.0).contains(&uv[0]) && (0.0..=1.0).contains(&uv[1])));
        // The map is upright: the forehead (vertex 10) above the chin (vertex 152).
        assert!(canonical[10][1] > canonical[152][1]);
        for levels in 0..3 {
            let (p, t) = refined_face(levels);
            let uv = canonical_uvs_for(p.len(), &t).expect("the canonical topology");
            assert_eq!(uv.len(), p.len());
            for (a, b) in uv.iter().zip(&canonical) {
                assert_eq!([a[0] as f64, a[1] as f64], b.map(|x| x as f32 as f64));
            }
        }
        let (p, mut t) = refined_face(1);
        t.swap(0, 1);
        assert!(canonical_uvs_for(p.len(), &t).is_none());
        assert!(canonical_uvs_for(5, &[[0, 1, 2]]).is_none());
    }

    #[test]
    fn refined_face_keeps_the_landmarks_and_has_10k_vertices() {
        let (p0, t0) = canonical_face();
        assert_eq!((p0.len(), t0.len()), (468, 898));
        let g = Generator::new(3);
        assert!(g.num_vertices() >= 10_000, "{}", g.num_vertices());
        assert_eq!(g.triangles().len(), 898 * 64);
        // Vertices 0–467 are the canonical ones, moved onto the smooth surface.
        let moved: Vec<f64> = (g.base_positions()[..468].iter().zip(&p0))
            .map(|(a, b)| crate::geom::vec3::norm(crate::geom::vec3::sub(*a, *b)))
            .collect();
        let mean = moved.iter().sum::<f64>() / 468.0;
        let most = moved.iter().cloned().fold(0.0, f64::max);
        eprintln!("canonical vertices moved {mean:.3} cm on average, {most:.3} cm at most");
        assert!(
            mean < 0.15 && most < 0.5,
            "moved {mean} cm on average, {most} at most"
        );
        assert!(
            mean > 0.001,
            "the canonical vertices moved (an approximating scheme)"
        );
    }

    #[test]
    fn deterministic_and_varied() {
        let g = Generator::new(1);
        let a = g.face(3, 5);
        let b = g.face(3, 5);
        let c = g.face(3, 6);
        assert_eq!(a.mesh, b.mesh);
        assert_eq!(a.labels, b.labels);
        assert_ne!(a.mesh.positions, c.mesh.positions);
        a.mesh.validate().unwrap();
        assert!(a
            .mesh
            .colors
            .iter()
            .flatten()
            .all(|v| (0.0..=1.0).contains(v)));
    }
}
