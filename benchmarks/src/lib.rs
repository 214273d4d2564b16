//! Shared pieces of morphkit's benchmarks: the named input sets and a best-of-k timer.

use morphkit::geom::Point2;
use morphkit::random;
use std::time::{Duration, Instant};

/// A named benchmark input.
pub struct Dataset {
    pub name: String,
    pub points: Vec<Point2>,
}

/// The Delaunay benchmark sets: uniform 10k/100k/1M, clustered 1M, jittered grid 1M.
/// `scale` divides the sizes (1 = full, 10 = a quick run).
pub fn delaunay_datasets(scale: usize) -> Vec<Dataset> {
    let s = scale.max(1);
    let d = |name: &str, points: Vec<Point2>| Dataset {
        name: name.to_string(),
        points,
    };
    vec![
        d(
            &format!("uniform {}k", 10 / s.min(10)),
            random::uniform(10_000 / s, 1, 1000.0),
        ),
        d(
            &format!("uniform {}k", 100 / s),
            random::uniform(100_000 / s, 2, 1000.0),
        ),
        d(
            &format!("uniform {}k", 1000 / s),
            random::uniform(1_000_000 / s, 3, 1000.0),
        ),
        d(
            &format!("clustered {}k", 1000 / s),
            random::clustered(1_000_000 / s, 20, 4, 1000.0),
        ),
        d(
            &format!("jittered grid {}k", 1000 / s),
            random::grid(1_000_000 / s, 0.5, 5),
        ),
    ]
}

/// The smallest of `runs` timings of `f` (after one warm-up run), and its last result.
pub fn best_of<T>(runs: usize, mut f: impl FnMut() -> T) -> (Duration, T) {
    let mut out = f();
    let mut best = Duration::MAX;
    for _ in 0..runs.max(1) {
        let start = Instant::now();
        out = f();
        best = best.min(start.elapsed());
    }
    (best, out)
}
