//! morphkit's Delaunay triangulation against delaunator and spade's bulk load, on the same
//! inputs in one run; prints times and ratios (peer time / morphkit time: > 1 means morphkit
//! is faster).
//!
//! `cargo bench -p morphkit-benchmarks --bench delaunay_peers` (full sizes), or with
//! `MORPHKIT_BENCH_SCALE=10` for a quick run at a tenth of the sizes. With
//! `MORPHKIT_BENCH_EXPORT=DIR` it also writes each input as raw little-endian f64 pairs
//! (`DIR/<name>.f64`) and the timings (`DIR/times.csv`), so that `benchmarks/delaunay.sh`
//! can time Python peers on the very same points in the same run.

use morphkit_benchmarks::{best_of, delaunay_datasets};
use spade::Triangulation as _;

fn main() {
    let scale = std::env::var("MORPHKIT_BENCH_SCALE")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    let threads = rayon_threads();
    println!("Delaunay triangulation, best of k runs ({threads} threads available)");
    println!(
        "{:<20} {:>12} {:>12} {:>12} {:>10} {:>10}",
        "input", "morphkit", "delaunator", "spade bulk", "×delaun.", "×spade"
    );
    let export = std::env::var_os("MORPHKIT_BENCH_EXPORT").map(std::path::PathBuf::from);
    let mut csv = String::from("name,file,n,morphkit_ms,delaunator_ms,spade_ms\n");
    for set in delaunay_datasets(scale) {
        let n = set.points.len();
        let runs = if n >= 500_000 { 5 } else { 10 };
        let (t_ours, ours) = best_of(runs, || {
            morphkit::triangulation::delaunay(&set.points).unwrap()
        });
        let dpts: Vec<delaunator::Point> = set
            .points
            .iter()
            .map(|p| delaunator::Point { x: p.x, y: p.y })
            .collect();
        let (t_del, del) = best_of(runs, || delaunator::triangulate(&dpts));
        let spts: Vec<spade::Point2<f64>> = set
            .points
            .iter()
            .map(|p| spade::Point2::new(p.x, p.y))
            .collect();
        let (t_spade, spade_t) = best_of(runs, || {
            spade::DelaunayTriangulation::<spade::Point2<f64>>::bulk_load(spts.clone()).unwrap()
        });
        // Same point set, so the same number of triangles (co-circular ties aside, the count
        // is fixed by the hull size: 2n − h − 2).
        let counts = (
            ours.len(),
            del.triangles.len() / 3,
            spade_t.num_inner_faces(),
        );
        assert!(
            counts.0 == counts.1 && counts.1 == counts.2,
            "triangle counts differ: {counts:?}"
        );
        let ms = |d: std::time::Duration| format!("{:.1} ms", d.as_secs_f64() * 1e3);
        if let Some(dir) = &export {
            let file = format!("{}.f64", set.name.replace(' ', "_"));
            let bytes: Vec<u8> = set
                .points
                .iter()
                .flat_map(|p| [p.x, p.y])
                .flat_map(f64::to_le_bytes)
                .collect();
            std::fs::create_dir_all(dir)
                .and_then(|_| std::fs::write(dir.join(&file), bytes))
                .expect("export");
            let f = |d: std::time::Duration| d.as_secs_f64() * 1e3;
            csv.push_str(&format!(
                "{},{file},{n},{:.3},{:.3},{:.3}\n",
                set.name,
                f(t_ours),
                f(t_del),
                f(t_spade)
            ));
        }
        println!(
            "{:<20} {:>12} {:>12} {:>12} {:>9.2}× {:>9.2}×",
            set.name,
            ms(t_ours),
            ms(t_del),
            ms(t_spade),
            t_del.as_secs_f64() / t_ours.as_secs_f64(),
            t_spade.as_secs_f64() / t_ours.as_secs_f64()
        );
    }
    if let Some(dir) = &export {
        std::fs::write(dir.join("times.csv"), csv).expect("export times");
    }
}

fn rayon_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}
