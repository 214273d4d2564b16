//! Free-form deformation: morphkit's batch kernel on random points (peers to be added).
//! Run: `cargo bench -p morphkit-benchmarks --bench ffd_peers`.

use morphkit::ffd::{Basis, Ffd, Lattice};
use morphkit::sample::Rng;
use morphkit_benchmarks::best_of;

fn main() {
    let mut lat = Lattice::rest(
        Basis::Bernstein,
        [0.0; 3],
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        [3, 3, 3],
    )
    .unwrap();
    let mut rng = Rng::new(1);
    for p in lat.control_points.iter_mut() {
        for c in p.iter_mut() {
            *c += 0.1 * (rng.uniform() - 0.5);
        }
    }
    let ffd = Ffd::new(&lat).unwrap();
    for n in [1_000_000usize, 5_000_000, 10_000_000] {
        let pts: Vec<[f32; 3]> = (0..n)
            .map(|_| std::array::from_fn(|_| rng.uniform() as f32))
            .collect();
        // Deforming the same buffer again and again (the lattice moves points only a little,
        // so they stay inside): the timing is the kernel's alone, no copy.
        let mut work = pts.clone();
        let (t, _) = best_of(5, || ffd.deform_points_f32(&mut work));
        let mut work64: Vec<[f64; 3]> = pts.iter().map(|p| p.map(f64::from)).collect();
        let (t64, _) = best_of(3, || ffd.deform_points(&mut work64));
        println!(
            "n={n}: f32 {:.2} ms ({:.0} Mvert/s), f64 {:.2} ms",
            t.as_secs_f64() * 1e3,
            n as f64 / t.as_secs_f64() / 1e6,
            t64.as_secs_f64() * 1e3
        );
    }
}
