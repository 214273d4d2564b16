//! Criterion benchmarks of the 3D cage coordinates, one point at a time (the binding runs
//! them in parallel over points). Run: `cargo bench -p morphkit-benchmarks --bench cage_coords`.
//!
//! The cage is the issue-6 case: a box subdivided 4 × 4 per side, 98 vertices and 192
//! triangles; 1000 points uniform in the inner 90 % of the box. Target (issue 6): binding the
//! Stanford dragon's 437 645 points in under 3 s on 2 cores, about 12 µs per point per core.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use morphkit::cage::green_3d::Green3;
use morphkit::cage::mean_value_3d::MeanValue3;
use morphkit::cage::{Cage3, Coordinates3};
use morphkit::random::Rng;
use std::hint::black_box;

/// The unit cube, each side an n × n grid of squares split into two triangles, outward.
fn box_cage(n: usize) -> Cage3 {
    let mut index = std::collections::HashMap::new();
    let mut cage = Cage3 {
        vertices: Vec::new(),
        triangles: Vec::new(),
    };
    // Each side: a fixed axis and value, and two in-plane axes ordered so that a × b points out.
    let sides = [
        (0, 0, 2, 1),
        (0, 1, 1, 2),
        (1, 0, 0, 2),
        (1, 1, 2, 0),
        (2, 0, 1, 0),
        (2, 1, 0, 1),
    ];
    for (axis, value, a, b) in sides {
        let mut id = |i: usize, j: usize| -> u32 {
            let mut key = [0usize; 3];
            key[axis] = value * n;
            key[a] = i;
            key[b] = j;
            *index.entry(key).or_insert_with(|| {
                cage.vertices.push(key.map(|k| k as f64 / n as f64));
                cage.vertices.len() as u32 - 1
            })
        };
        let mut quads = Vec::new();
        for i in 0..n {
            for j in 0..n {
                quads.push([id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        for [p, q, r, s] in quads {
            cage.triangles.push([p, q, r]);
            cage.triangles.push([p, r, s]);
        }
    }
    cage
}

/// This thread's time on a CPU so far, in ns (Linux `/proc/thread-self/schedstat`), which a
/// loaded machine inflates less than wall time; `None` elsewhere.
fn thread_cpu_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}

fn bench_coordinates(c: &mut Criterion) {
    let cage = box_cage(4);
    assert_eq!((cage.vertices.len(), cage.triangles.len()), (98, 192));
    let mut rng = Rng::new(6);
    let points: Vec<[f64; 3]> = (0..1000)
        .map(|_| [0, 1, 2].map(|_| 0.05 + 0.9 * rng.uniform()))
        .collect();
    let mvc = MeanValue3::new(&cage).unwrap();
    let green = Green3::new(&cage).unwrap();
    let mut g = c.benchmark_group("cage coordinates, 98-vertex box, per 1000 points");
    g.throughput(Throughput::Elements(points.len() as u64));
    for (name, coords) in [
        ("mean value", &mvc as &dyn Coordinates3),
        ("green", &green as &dyn Coordinates3),
    ] {
        let mut out = vec![0.0; coords.len()];
        let passes = 20;
        let (cpu0, wall0) = (thread_cpu_ns(), std::time::Instant::now());
        for _ in 0..passes {
            for &x in &points {
                coords.weights(black_box(x), &mut out);
            }
        }
        let evaluations = (passes * points.len()) as f64;
        let wall = wall0.elapsed().as_nanos() as f64 / evaluations;
        if let (Some(a), Some(b)) = (cpu0, thread_cpu_ns()) {
            let cpu = (b - a) as f64 / evaluations;
            println!("{name}: {cpu:.0} ns/point on CPU, {wall:.0} ns/point wall");
        }
        g.bench_function(name, |b| {
            b.iter(|| {
                for &x in &points {
                    coords.weights(black_box(x), &mut out);
                    black_box(&out);
                }
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench_coordinates);
criterion_main!(benches);
