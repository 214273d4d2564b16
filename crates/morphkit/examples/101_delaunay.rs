//! Triangulate random points and print the size, quality and time.
//!
//! `cargo run --release -p morphkit --example 101_delaunay -- 1000000 [uniform|clustered|grid]`

use morphkit::triangulation::{delaunay, QualityReport};
use std::time::Instant;

fn main() {
    let n = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(100_000);
    let kind = std::env::args().nth(2).unwrap_or_else(|| "uniform".into());
    let points = match kind.as_str() {
        "grid" => morphkit::random::grid(n, 0.5, 5),
        "clustered" => morphkit::random::clustered(n, 20, 4, 1000.0),
        _ => morphkit::random::uniform(n, 3, 1000.0),
    };
    let start = Instant::now();
    let t = delaunay(&points).expect("random points triangulate");
    let elapsed = start.elapsed();
    let q = QualityReport::new(&points, &t);
    println!(
        "{n} {kind} points: {} triangles, {} hull vertices, min angle {:.3}°, {:.1} ms",
        t.len(),
        t.hull.len(),
        q.min_angle_deg,
        elapsed.as_secs_f64() * 1e3
    );
}
