//! Free-form deformation against its definition, over random lattices (skewed axes, both
//! bases, degrees 1–5): identity at rest, reproduction of affine maps, degree elevation,
//! Jacobian against finite differences, continuity across the lattice boundary, direct
//! manipulation, and the batch kernels against the pointwise map.

use morphkit::ffd::direct_manipulation::drag;
use morphkit::ffd::{Basis, Ffd, Lattice};
use morphkit::random::Rng;
use proptest::prelude::*;

/// A lattice with random origin, skewed axes and divisions.
fn random_lattice(basis: Basis, seed: u64, max_div: usize) -> Lattice {
    let mut r = Rng::new(seed);
    let mut u = |a: f64, b: f64| a + (b - a) * r.uniform();
    let origin = [u(-10.0, 10.0), u(-10.0, 10.0), u(-10.0, 10.0)];
    let axes = [
        [u(1.0, 5.0), u(-0.5, 0.5), u(-0.5, 0.5)],
        [u(-0.5, 0.5), u(1.0, 5.0), u(-0.5, 0.5)],
        [u(-0.5, 0.5), u(-0.5, 0.5), u(1.0, 5.0)],
    ];
    let divisions = [0, 1, 2].map(|_| 1 + (u(0.0, max_div as f64) as usize).min(max_div - 1));
    Lattice::rest(basis, origin, axes, divisions).unwrap()
}

/// A point at local coordinates (s, t, u) of the lattice at rest.
fn at(lat: &Lattice, stu: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|c| lat.origin[c] + (0..3).map(|a| stu[a] * lat.axes[a][c]).sum::<f64>())
}

fn perturb(lat: &mut Lattice, seed: u64, amount: f64, interior_only: bool) {
    let mut r = Rng::new(seed);
    for p in 0..lat.control_points.len() {
        let ijk = lat.ijk(p);
        let boundary = (0..3).any(|a| ijk[a] == 0 || ijk[a] == lat.divisions[a]);
        for c in 0..3 {
            let d = amount * (r.uniform() - 0.5);
            if !(interior_only && boundary) {
                lat.control_points[p][c] += d;
            }
        }
    }
}

fn basis_of(b: bool) -> Basis {
    if b {
        Basis::Bernstein
    } else {
        Basis::BSpline
    }
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// At rest the map is the identity, and so is the paper's form Σ w P (linear precision).
    #[test]
    fn rest_lattice_is_the_identity(seed in any::<u64>(), b in any::<bool>(), s in 0.0..=1.0f64, t in 0.0..=1.0f64, u in 0.0..=1.0f64) {
        let lat = random_lattice(basis_of(b), seed, 5);
        let ffd = Ffd::new(&lat).unwrap();
        let x = at(&lat, [s, t, u]);
        prop_assert_eq!(ffd.deform(x), x);
        let paper: [f64; 3] = std::array::from_fn(|c| {
            ffd.weights_at(x).iter().map(|&(p, w)| w * lat.control_points[p][c]).sum()
        });
        prop_assert!(dist(paper, x) < 1e-12 * (1.0 + x.iter().map(|v| v.abs()).fold(0.0, f64::max)));
    }

    /// Control points moved by an affine map A P + b move every inside point by it.
    #[test]
    fn affine_maps_are_reproduced(seed in any::<u64>(), b in any::<bool>(), s in 0.0..=1.0f64, t in 0.0..=1.0f64, u in 0.0..=1.0f64) {
        let mut lat = random_lattice(basis_of(b), seed, 5);
        let mut r = Rng::new(seed ^ 1);
        let a: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| f64::from(u8::from(i == j)) + 0.3 * (r.uniform() - 0.5)));
        let off = [r.uniform(), r.uniform(), r.uniform()];
        let affine = |p: [f64; 3]| -> [f64; 3] { std::array::from_fn(|i| (0..3).map(|j| a[i][j] * p[j]).sum::<f64>() + off[i]) };
        for p in lat.control_points.iter_mut() {
            *p = affine(*p);
        }
        let ffd = Ffd::new(&lat).unwrap();
        let x = at(&lat_rest(&lat), [s, t, u]);
        prop_assert!(dist(ffd.deform(x), affine(x)) < 1e-10);
        let j = ffd.jacobian(x);
        for i in 0..3 { for k in 0..3 { prop_assert!((j[i][k] - a[i][k]).abs() < 1e-9); } }
    }

    /// Raising a Bernstein degree leaves the deformation unchanged.
    #[test]
    fn degree_elevation_keeps_the_map(seed in any::<u64>(), axis in 0usize..3, s in 0.0..=1.0f64, t in 0.0..=1.0f64, u in 0.0..=1.0f64) {
        let mut lat = random_lattice(Basis::Bernstein, seed, 4);
        perturb(&mut lat, seed, 0.5, false);
        let high = lat.elevate(axis).unwrap();
        prop_assert_eq!(high.divisions[axis], lat.divisions[axis] + 1);
        let x = at(&lat, [s, t, u]);
        let (a, b) = (Ffd::new(&lat).unwrap().deform(x), Ffd::new(&high).unwrap().deform(x));
        prop_assert!(dist(a, b) < 1e-11, "{:?} {:?}", a, b);
    }

    /// J against central differences of the map.
    #[test]
    fn jacobian_matches_finite_differences(seed in any::<u64>(), b in any::<bool>(), s in 0.05..=0.95f64, t in 0.05..=0.95f64, u in 0.05..=0.95f64) {
        let mut lat = random_lattice(basis_of(b), seed, 5);
        perturb(&mut lat, seed, 0.4, false);
        let ffd = Ffd::new(&lat).unwrap();
        let x = at(&lat_rest(&lat), [s, t, u]);
        let j = ffd.jacobian(x);
        let h = 1e-5;
        for c in 0..3 {
            let (mut xp, mut xm) = (x, x);
            xp[c] += h;
            xm[c] -= h;
            let (p, m) = (ffd.deform(xp), ffd.deform(xm));
            for r in 0..3 {
                prop_assert!(((p[r] - m[r]) / (2.0 * h) - j[r][c]).abs() < 1e-6);
            }
        }
    }

    /// With the boundary control points unmoved, points just inside and just outside a face
    /// move (almost) alike: the map is continuous with the identity outside.
    #[test]
    fn continuous_across_the_boundary(seed in any::<u64>(), b in any::<bool>(), face in 0usize..6, v in 0.0..=1.0f64, w in 0.0..=1.0f64) {
        let mut lat = random_lattice(basis_of(b), seed, 5);
        perturb(&mut lat, seed, 1.0, true);
        let ffd = Ffd::new(&lat).unwrap();
        let axis = face / 2;
        let side = (face % 2) as f64;
        let eps = 1e-9;
        let mut inside = [v, w, v];
        inside[axis] = if side == 0.0 { eps } else { 1.0 - eps };
        let mut outside = inside;
        outside[axis] = if side == 0.0 { -eps } else { 1.0 + eps };
        let (xi, xo) = (at(&lat_rest(&lat), inside), at(&lat_rest(&lat), outside));
        prop_assert_eq!(ffd.deform(xo), xo);
        prop_assert!(dist(ffd.deform(xi), xo) < 1e-6);
    }

    /// Direct manipulation moves each dragged point onto its target.
    #[test]
    fn drags_hit_their_targets(seed in any::<u64>(), b in any::<bool>(), keep in any::<bool>()) {
        let mut lat = random_lattice(basis_of(b), seed, 4);
        // Enough interior control points for three independent drags.
        lat = Lattice::rest(lat.basis, lat.origin, lat.axes, lat.divisions.map(|d| d.max(4))).unwrap();
        let mut r = Rng::new(seed);
        let pairs: Vec<([f64; 3], [f64; 3])> = [[0.3, 0.3, 0.3], [0.7, 0.5, 0.4], [0.5, 0.7, 0.7]]
            .iter()
            .map(|&stu| {
                let x = at(&lat, stu);
                (x, std::array::from_fn(|c| x[c] + 0.2 * (r.uniform() - 0.5)))
            })
            .collect();
        let d = drag(&lat, &pairs, keep).unwrap();
        prop_assert!(d.max_miss < 1e-9, "{}", d.max_miss);
    }

    /// The batch kernels (f64 and f32) equal the pointwise map.
    #[test]
    fn batch_equals_pointwise(seed in any::<u64>(), b in any::<bool>()) {
        let mut lat = random_lattice(basis_of(b), seed, 5);
        perturb(&mut lat, seed, 0.5, false);
        let ffd = Ffd::new(&lat).unwrap();
        let mut r = Rng::new(seed);
        let pts: Vec<[f64; 3]> = (0..300).map(|_| at(&lat, [1.2 * r.uniform() - 0.1, 1.2 * r.uniform() - 0.1, 1.2 * r.uniform() - 0.1])).collect();
        let mut batch = pts.clone();
        ffd.deform_points(&mut batch);
        let mut b32: Vec<[f32; 3]> = pts.iter().map(|p| p.map(|v| v as f32)).collect();
        ffd.deform_points_f32(&mut b32);
        for ((p, q), q32) in pts.iter().zip(&batch).zip(&b32) {
            let e = ffd.deform(*p);
            prop_assert!(dist(e, *q) < 1e-11);
            // f32 inputs are rounded: compare with the map at the rounded point, away from
            // the faces (where rounding may put a point on the other side of a moved face).
            let stu = ffd.local_coords(*p);
            if stu.iter().any(|&c| c.abs() < 1e-4 || (c - 1.0).abs() < 1e-4) {
                continue;
            }
            let p32 = p.map(|v| f64::from(v as f32));
            let e32 = ffd.deform(p32);
            let scale = 1.0 + p.iter().map(|v| v.abs()).fold(0.0, f64::max);
            prop_assert!(dist(e32, q32.map(f64::from)) < 1e-5 * scale, "{:?} {:?}", e32, q32);
        }
    }
}

/// The lattice at rest with the same geometry.
fn lat_rest(lat: &Lattice) -> Lattice {
    Lattice::rest(lat.basis, lat.origin, lat.axes, lat.divisions).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// The lattice-file parser returns an error, never panics, on any text and on valid files
    /// with a byte changed or cut short.
    #[test]
    fn lattice_parser_never_panics(text in ".{0,200}", seed in any::<u64>(), cut in 0usize..400, byte in any::<u8>()) {
        let _ = morphkit::ffd::lattice_file::parse_lattice(&text, "fuzz.json");
        let lat = random_lattice(basis_of(seed % 2 == 0), seed, 3);
        let mut valid = morphkit::ffd::lattice_file::to_json(&lat).into_bytes();
        let at = cut % valid.len();
        valid[at] = byte;
        valid.truncate(at + 1 + (seed % 50) as usize);
        if let Ok(s) = std::str::from_utf8(&valid) {
            let _ = morphkit::ffd::lattice_file::parse_lattice(s, "fuzz.json");
        }
    }
}
