//! 3D cage coordinates against their defining properties, on four cages (a subdivided cube,
//! an octahedron, a random star-shaped closed mesh, a non-convex L-shaped prism): partition
//! of unity and linear reproduction of mean value coordinates inside, identity at rest for
//! both, affine (mean value) and similarity (Green) invariance, Green's linear reproduction,
//! and finite weights continuous with their neighbours on and near vertices, edges and faces.

use morphkit::cage::green_3d::Green3;
use morphkit::cage::mean_value_3d::{MeanValue3, SNAP_TOLERANCE};
use morphkit::cage::{Cage3, Coordinates3};
use morphkit::mesh::primitives::icosphere;
use morphkit::random::Rng;
use proptest::prelude::*;

/// [0, 1]³, each side an n × n grid of squares cut into two triangles, normals out.
fn cube(n: u32) -> Cage3 {
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    let at = |v: &mut Vec<[f64; 3]>, p: [u32; 3]| -> u32 {
        let q = p.map(|c| c as f64 / n as f64);
        match v.iter().position(|x| *x == q) {
            Some(i) => i as u32,
            None => {
                v.push(q);
                v.len() as u32 - 1
            }
        }
    };
    // (normal axis, on the far side?, first and second in-plane axes with first × second out)
    for (k, far, a, b) in [
        (0, false, 2, 1),
        (0, true, 1, 2),
        (1, false, 0, 2),
        (1, true, 2, 0),
        (2, false, 1, 0),
        (2, true, 0, 1),
    ] {
        for i in 0..n {
            for j in 0..n {
                let corner = |di: u32, dj: u32| {
                    let mut p = [0; 3];
                    p[k] = if far { n } else { 0 };
                    p[a] = i + di;
                    p[b] = j + dj;
                    p
                };
                let q = [corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1)]
                    .map(|p| at(&mut vertices, p));
                triangles.push([q[0], q[1], q[2]]);
                triangles.push([q[0], q[2], q[3]]);
            }
        }
    }
    Cage3 {
        vertices,
        triangles,
    }
}

fn octahedron() -> Cage3 {
    let m = morphkit::mesh::primitives::octahedron([0.0; 3], 1.0).unwrap();
    Cage3 {
        triangles: m.triangles().collect(),
        vertices: m.positions,
    }
}

/// An icosphere whose vertices are pushed to random radii in [0.5, 1.3]: closed, outward and
/// star-shaped about the origin.
fn star(seed: u64) -> Cage3 {
    let sphere = icosphere(1, 1.0).unwrap();
    let mut rng = Rng::new(seed);
    Cage3 {
        triangles: sphere.triangles().collect(),
        vertices: sphere
            .positions
            .iter()
            .map(|p| {
                let r = 0.5 + 0.8 * rng.uniform();
                p.map(|c| c * r)
            })
            .collect(),
    }
}

/// The L = [0, 2] × [0, 1] ∪ [0, 1] × [0, 2] extruded over z ∈ [0, 1].
fn l_prism() -> Cage3 {
    let outline = [
        [0.0, 0.0],
        [2.0, 0.0],
        [2.0, 1.0],
        [1.0, 1.0],
        [1.0, 2.0],
        [0.0, 2.0],
    ];
    let mut vertices = Vec::new();
    for z in [0.0, 1.0] {
        vertices.extend(outline.iter().map(|p| [p[0], p[1], z]));
    }
    let mut triangles = Vec::new();
    for i in 0..6u32 {
        let j = (i + 1) % 6;
        triangles.push([i, j, j + 6]);
        triangles.push([i, j + 6, i + 6]);
    }
    for k in 1..5u32 {
        triangles.push([0, k + 1, k]); // bottom, seen from below
        triangles.push([6, k + 6, k + 7]); // top
    }
    Cage3 {
        vertices,
        triangles,
    }
}

/// The cage `which` (0 … 3) and a point strictly inside it from the unit numbers `r`.
fn cage_and_inside_point(which: usize, seed: u64, r: [f64; 3]) -> (Cage3, [f64; 3]) {
    let m = |t: f64| 0.02 + 0.96 * t;
    match which {
        0 => (cube(3), r.map(m)),
        1 => {
            // |x| + |y| + |z| < 1: scale a point of the positive simplex, random signs.
            let s = r[0] + r[1] + r[2] + 1e-3;
            let k = m(r[0] * r[1]) / s;
            let sign = |b: u64| if (seed >> b) & 1 == 0 { 1.0 } else { -1.0 };
            (
                octahedron(),
                [sign(0) * k * r[0], sign(1) * k * r[1], sign(2) * k * r[2]],
            )
        }
        2 => {
            // On the segment from the origin to a point of a random triangle.
            let cage = star(seed);
            let t = cage.triangles[(seed % cage.triangles.len() as u64) as usize];
            let (a, b) = (r[0], r[1] * (1.0 - r[0]));
            let w = [a, b, 1.0 - a - b];
            let s = m(r[2]);
            let x = std::array::from_fn(|c| {
                s * (0..3)
                    .map(|l| w[l] * cage.vertices[t[l] as usize][c])
                    .sum::<f64>()
            });
            (cage, x)
        }
        _ => {
            // In the L: the notch x > 1, y > 1 folded back onto the arm.
            let (mut x, y) = (2.0 * m(r[0]), 2.0 * m(r[1]));
            if x > 1.0 && y > 1.0 {
                x -= 1.0;
            }
            (l_prism(), [x, y, m(r[2])])
        }
    }
}

fn weights(c: &dyn Coordinates3, x: [f64; 3]) -> Vec<f64> {
    let mut w = vec![0.0; c.len()];
    c.weights(x, &mut w);
    w
}

/// Σ wₖ bₖ.
fn combine(w: &[f64], basis: &[[f64; 3]]) -> [f64; 3] {
    let mut y = [0.0; 3];
    for (w, b) in w.iter().zip(basis) {
        for c in 0..3 {
            y[c] += w * b[c];
        }
    }
    y
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|c| (a[c] - b[c]).powi(2)).sum::<f64>().sqrt()
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
}

/// A rotation (unit quaternion from four normals), a scale and a translation.
fn similarity(seed: u64) -> impl Fn([f64; 3]) -> [f64; 3] {
    let mut rng = Rng::new(seed);
    let q = [rng.normal(), rng.normal(), rng.normal(), rng.normal()];
    let l = q.iter().map(|x| x * x).sum::<f64>().sqrt();
    let [w, x, y, z] = q.map(|c| c / l);
    let rot = [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ];
    let scale = 0.3 + 3.0 * rng.uniform();
    let shift = [rng.normal(), rng.normal(), rng.normal()];
    move |p| {
        std::array::from_fn(|r| scale * (0..3).map(|c| rot[r][c] * p[c]).sum::<f64>() + shift[r])
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Mean value coordinates: Σwᵢ = 1 and Σwᵢvᵢ = x inside; Green: Σφᵢvᵢ + Σψⱼnⱼ = x and
    /// Σφᵢ = 1; both the identity for the unmoved cage.
    #[test]
    fn identity_and_linear_reproduction_inside(which in 0usize..4, seed in 0u64..1000, r in prop::array::uniform3(0.0f64..1.0)) {
        let (cage, x) = cage_and_inside_point(which, seed, r);
        let mvc = MeanValue3::new(&cage).unwrap();
        let w = weights(&mvc, x);
        prop_assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        prop_assert!(dist(combine(&w, &mvc.basis(&cage.vertices)), x) < 1e-9, "{x:?}");
        let green = Green3::new(&cage).unwrap();
        let g = weights(&green, x);
        prop_assert!((g[..cage.vertices.len()].iter().sum::<f64>() - 1.0).abs() < 1e-9);
        prop_assert!(dist(combine(&g, &green.basis(&cage.vertices)), x) < 1e-9, "{x:?}");
    }

    /// An affine motion of the cage moves mean-value-bound points by the same motion; a
    /// similarity does the same for Green-bound points.
    #[test]
    fn affine_and_similarity_invariance(which in 0usize..4, seed in 0u64..1000, r in prop::array::uniform3(0.0f64..1.0), m in prop::array::uniform12(-1.0f64..1.0)) {
        let (cage, x) = cage_and_inside_point(which, seed, r);
        let affine = |p: [f64; 3]| -> [f64; 3] {
            std::array::from_fn(|i| {
                p[i] + (0..3).map(|j| 0.5 * m[3 * i + j] * p[j]).sum::<f64>() + m[9 + i]
            })
        };
        let mvc = MeanValue3::new(&cage).unwrap();
        let moved: Vec<[f64; 3]> = cage.vertices.iter().map(|&p| affine(p)).collect();
        let y = combine(&weights(&mvc, x), &mvc.basis(&moved));
        prop_assert!(dist(y, affine(x)) < 1e-9, "{y:?} vs {:?}", affine(x));

        let sim = similarity(seed);
        let green = Green3::new(&cage).unwrap();
        let moved: Vec<[f64; 3]> = cage.vertices.iter().map(|&p| sim(p)).collect();
        let y = combine(&weights(&green, x), &green.basis(&moved));
        prop_assert!(dist(y, sim(x)) < 1e-9, "{y:?} vs {:?}", sim(x));
    }

    /// On a vertex, an edge or a face, and within 10⁻¹⁰ … 10⁻⁶ of it (inside), mean value
    /// weights are finite, sum to 1, reproduce the point (or, within the snap tolerance, its
    /// projection) and stay within a few times the distance of the element's linear weights. Green weights there are finite.
    #[test]
    fn on_and_near_the_cage(which in 0usize..4, seed in 0u64..1000, r in prop::array::uniform3(0.0f64..1.0), element in 0usize..3) {
        let (cage, _) = cage_and_inside_point(which, seed, r);
        let t = cage.triangles[(seed as usize * 7919) % cage.triangles.len()];
        let p = t.map(|i| cage.vertices[i as usize]);
        // Barycentric weights of the element: a vertex, an edge point or a face point.
        let b = match element {
            0 => [1.0, 0.0, 0.0],
            1 => [r[0], 1.0 - r[0], 0.0],
            _ => {
                // Fold the unit square onto the triangle, then keep 0.05 from its edges.
                let (a, c) = if r[0] + r[1] > 1.0 { (1.0 - r[0], 1.0 - r[1]) } else { (r[0], r[1]) };
                let (a, c) = (0.05 + 0.85 * a, 0.05 + 0.85 * c);
                [a, c, 1.0 - a - c]
            }
        };
        let on: [f64; 3] = std::array::from_fn(|c| (0..3).map(|l| b[l] * p[l][c]).sum());
        // Towards the inside: to a point every boundary point sees (the cages are star-shaped
        // about it).
        let centre = match which {
            0 | 3 => [0.5, 0.5, 0.5],
            _ => [0.0, 0.0, 0.0],
        };
        let n = [0, 1, 2].map(|c| on[c] - centre[c]);
        let ln = n.iter().map(|c| c * c).sum::<f64>().sqrt();
        let mut linear = vec![0.0; cage.vertices.len()];
        for l in 0..3 {
            linear[t[l] as usize] += b[l];
        }
        let mvc = MeanValue3::new(&cage).unwrap();
        let green = Green3::new(&cage).unwrap();
        let (mut lo, mut hi) = (cage.vertices[0], cage.vertices[0]);
        for v in &cage.vertices {
            for c in 0..3 {
                lo[c] = lo[c].min(v[c]);
                hi[c] = hi[c].max(v[c]);
            }
        }
        let snap = SNAP_TOLERANCE * dist(lo, hi);
        for delta in [0.0, 1e-10, 5e-10, 2e-9, 1e-8, 1e-7, 1e-6] {
            let x: [f64; 3] = std::array::from_fn(|c| on[c] - delta * n[c] / ln);
            let w = weights(&mvc, x);
            prop_assert!(w.iter().all(|w| w.is_finite()), "{delta}");
            prop_assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-12);
            // Within the snap tolerance of an element x takes the weights of its projection.
            prop_assert!(dist(combine(&w, &cage.vertices), x) < 1e-9 + snap, "{delta}");
            let off = max_diff(&w, &linear);
            prop_assert!(off < 1e-7 + 50.0 * delta, "δ = {delta}: {off}");
            prop_assert!(weights(&green, x).iter().all(|w| w.is_finite()), "{delta}");
        }
    }

    /// Points near the planes of the L's inner walls (extending into the inside, outside
    /// their triangles): weights change by about the step across the plane.
    #[test]
    fn continuous_across_the_plane_of_a_reflex_wall(r in prop::array::uniform2(0.05f64..0.95), s in prop::sample::select(vec![1e-12, 1e-10, 1e-8, 1e-6, 1e-4])) {
        let cage = l_prism();
        let mvc = MeanValue3::new(&cage).unwrap();
        // The wall y = 1 (x ∈ [1, 2]) extends over x ∈ [0, 1].
        let base = [r[0], 1.0, r[1]];
        let w0 = weights(&mvc, base);
        for side in [-1.0, 1.0] {
            let x = [base[0], 1.0 + side * s, base[2]];
            let w = weights(&mvc, x);
            prop_assert!(dist(combine(&w, &cage.vertices), x) < 1e-9);
            prop_assert!(max_diff(&w, &w0) < 10.0 * s + 1e-12, "{s}: {}", max_diff(&w, &w0));
        }
    }
}
