//! Reproducible point sets for tests, benchmarks and the demo.
//!
//! Every generator takes a seed and is deterministic across platforms (SplitMix64, then
//! Box–Muller for normal deviates).

use crate::geom::Point2;

/// SplitMix64 (Steele, Lea & Flood 2014): a tiny, fast, well-mixed 64-bit generator.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        Rng(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1), 53 bits.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Standard normal deviate (Box–Muller).
    pub fn normal(&mut self) -> f64 {
        let u = 1.0 - self.uniform(); // (0, 1]
        let v = self.uniform();
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// `n` points uniform in the square [0, size)².
pub fn uniform(n: usize, seed: u64, size: f64) -> Vec<Point2> {
    let mut r = Rng::new(seed);
    (0..n)
        .map(|_| Point2::new(r.uniform() * size, r.uniform() * size))
        .collect()
}

/// `n` points in `clusters` Gaussian blobs (σ = size / 50) with uniform centres in
/// [0, size)².
pub fn clustered(n: usize, clusters: usize, seed: u64, size: f64) -> Vec<Point2> {
    let mut r = Rng::new(seed);
    let centres: Vec<Point2> = (0..clusters.max(1))
        .map(|_| Point2::new(r.uniform() * size, r.uniform() * size))
        .collect();
    let sigma = size / 50.0;
    (0..n)
        .map(|i| {
            let c = centres[i % centres.len()];
            Point2::new(c.x + sigma * r.normal(), c.y + sigma * r.normal())
        })
        .collect()
}

/// A ⌈√n⌉ × ⌈√n⌉ grid of unit spacing, truncated to `n` points, each moved by up to
/// `jitter` (in units of the spacing) in x and y. `jitter = 0` gives an exact grid, the
/// classic co-circular worst case.
pub fn grid(n: usize, jitter: f64, seed: u64) -> Vec<Point2> {
    let side = (n as f64).sqrt().ceil() as usize;
    let mut r = Rng::new(seed);
    (0..n)
        .map(|i| {
            let (x, y) = ((i % side) as f64, (i / side) as f64);
            if jitter == 0.0 {
                Point2::new(x, y)
            } else {
                Point2::new(
                    x + jitter * (r.uniform() - 0.5),
                    y + jitter * (r.uniform() - 0.5),
                )
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deterministic_and_in_range() {
        assert_eq!(uniform(10, 1, 5.0), uniform(10, 1, 5.0));
        assert_ne!(uniform(10, 1, 5.0), uniform(10, 2, 5.0));
        assert!(uniform(1000, 3, 5.0)
            .iter()
            .all(|p| (0.0..5.0).contains(&p.x) && (0.0..5.0).contains(&p.y)));
        let mut r = Rng::new(9);
        let mean: f64 = (0..10_000).map(|_| r.normal()).sum::<f64>() / 10_000.0;
        assert!(mean.abs() < 0.05);
        assert_eq!(grid(9, 0.0, 0)[4], Point2::new(1.0, 1.0));
    }
}
