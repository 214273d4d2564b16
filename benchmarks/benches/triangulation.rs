//! Criterion benchmarks of morphkit's triangulation code alone (for tracking regressions);
//! the side-by-side comparison with peers is `delaunay_peers`.
//!
//! `cargo bench -p morphkit-benchmarks --bench triangulation`

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use morphkit::geom::Point2;
use morphkit::random;
use morphkit::triangulation::{delaunay, flip_to_delaunay, locate, naive, EdgeOrder};
use std::hint::black_box;

fn bench_delaunay(c: &mut Criterion) {
    let mut g = c.benchmark_group("delaunay");
    for n in [1_000usize, 10_000, 100_000] {
        let pts = random::uniform(n, 1, 1000.0);
        g.bench_with_input(BenchmarkId::new("uniform", n), &pts, |b, p| {
            b.iter(|| delaunay(black_box(p)).unwrap())
        });
    }
    let grid = random::grid(10_000, 0.0, 0);
    g.bench_function("exact grid 10000", |b| {
        b.iter(|| delaunay(black_box(&grid)).unwrap())
    });
    g.finish();
}

fn bench_naive_and_flip(c: &mut Criterion) {
    let mut g = c.benchmark_group("naive");
    g.sample_size(10);
    let pts = random::uniform(300, 2, 1000.0);
    g.bench_function("input order 300", |b| {
        b.iter(|| naive(black_box(&pts), EdgeOrder::Input).unwrap())
    });
    g.bench_function("shortest first 300", |b| {
        b.iter(|| naive(black_box(&pts), EdgeOrder::Shortest).unwrap())
    });
    let start = naive(&pts, EdgeOrder::Input).unwrap();
    g.bench_function("lawson flips 300", |b| {
        b.iter(|| {
            let mut t = start.clone();
            flip_to_delaunay(&pts, &mut t, None)
        })
    });
    g.finish();
}

fn bench_locate(c: &mut Criterion) {
    let pts = random::uniform(100_000, 3, 1000.0);
    let t = delaunay(&pts).unwrap();
    let queries: Vec<Point2> = random::uniform(1_000, 4, 1000.0);
    c.bench_function(
        "locate 1000 queries in 100k, walking from the previous hit",
        |b| {
            b.iter(|| {
                let mut hint = None;
                for &q in &queries {
                    hint = locate(&pts, &t, q, hint).map(|l| l.triangle).or(hint);
                }
                hint
            })
        },
    );
}

criterion_group!(benches, bench_delaunay, bench_naive_and_flip, bench_locate);
criterion_main!(benches);
