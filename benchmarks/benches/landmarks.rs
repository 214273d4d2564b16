//! Face landmarks (issue 13): detection + 468 landmarks per face, morphkit (tract) beside
//! MediaPipe's own runtime and dlib. Run all of it with `benchmarks/landmarks.sh`, which
//! times the Python peers first and passes their results in `LANDMARK_PEERS`; alone,
//! `cargo bench -p morphkit-benchmarks --bench landmarks` times morphkit only (on the
//! photos in target/bench-landmarks/, or the test portraits when those are missing).
//!
//! Target: ≤ 6 ms per face on a ~1 MP photo (release, 2 cores).

use criterion::Criterion;
use morphkit::geom::Point2;
use morphkit::landmarks::{crop, models, FaceLandmarker, Rgb8, Scheme};
use morphkit::raster::io::read_image;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// (name, path) of the benchmark photos.
fn photos() -> Vec<(String, PathBuf)> {
    let dir = root().join("target/bench-landmarks");
    let names = ["astronaut_512", "grace_hopper_1mp", "two_faces"];
    if names.iter().all(|n| dir.join(format!("{n}.png")).exists()) {
        return names
            .iter()
            .map(|n| (n.to_string(), dir.join(format!("{n}.png"))))
            .collect();
    }
    let data = root().join("crates/morphkit/tests/data/landmarks");
    ["astronaut.png", "grace_hopper.jpg", "two_faces.png"]
        .iter()
        .map(|n| (n.to_string(), data.join(n)))
        .collect()
}

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

fn time_ms<T>(runs: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut out = f();
    let mut times = Vec::with_capacity(runs);
    for _ in 0..runs {
        let t = Instant::now();
        out = f();
        times.push(t.elapsed());
    }
    (median(times).as_secs_f64() * 1e3, out)
}

fn nme(found: &[Point2], truth: &[Point2], eyes: (usize, usize)) -> f64 {
    let d = |a: Point2, b: Point2| (a.x - b.x).hypot(a.y - b.y);
    let mean = found.iter().zip(truth).map(|(&a, &b)| d(a, b)).sum::<f64>() / truth.len() as f64;
    mean / d(truth[eyes.0], truth[eyes.1])
}

fn points(v: &serde_json::Value) -> Vec<Point2> {
    v.as_array()
        .map(|a| {
            a.iter()
                .map(|p| Point2 {
                    x: p[0].as_f64().unwrap_or(f64::NAN),
                    y: p[1].as_f64().unwrap_or(f64::NAN),
                })
                .collect()
        })
        .unwrap_or_default()
}

fn main() {
    let lm = FaceLandmarker::new().expect("models");
    let peers: Option<serde_json::Value> = std::env::var("LANDMARK_PEERS")
        .ok()
        .and_then(|p| std::fs::read_to_string(p).ok())
        .and_then(|t| serde_json::from_str(&t).ok());
    let mut c = Criterion::default()
        .configure_from_args()
        .sample_size(30)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    println!(
        "{:<18} {:>11} {:>6} {:>10} {:>12} {:>12} {:>9} {:>9} {:>11} {:>11} {:>11}",
        "photo",
        "size",
        "faces",
        "ms/face",
        "mediapipe",
        "dlib",
        "mp/ours",
        "dlib/ours",
        "NME vs mp",
        "NME vs dlib",
        "mp vs dlib"
    );
    let mut rows = Vec::new();
    for (name, path) in photos() {
        let img = read_image(&path).expect("photo");
        let (w, h) = img.size();
        let (ms, faces) = time_ms(20, || lm.detect(&img).expect("landmarks"));
        let per_face = ms / faces.len().max(1) as f64;
        let peer = peers.as_ref().map(|p| &p[name.as_str()]);
        let get = |peer: Option<&serde_json::Value>, who: &str, key: &str| {
            peer.and_then(|p| p[who][key].as_f64())
        };
        let mp_ms = get(peer, "mediapipe", "ms_per_face");
        let dlib_ms = get(peer, "dlib", "ms_per_face");
        let fmt =
            |v: Option<f64>, digits: usize| v.map_or("-".to_string(), |v| format!("{v:.digits$}"));
        let (mut e_mp, mut e_dlib, mut e_peers) = (None, None, None);
        if let (Some(p), Some(face)) = (peer, faces.first()) {
            let mp = points(&p["mediapipe"]["points"]);
            let dl = points(&p["dlib"]["points"]);
            if mp.len() == 468 {
                e_mp = Some(nme(&face.points, &mp, (33, 263)));
            }
            if dl.len() == 68 {
                e_dlib = Some(nme(&face.points_in(Scheme::Ibug68), &dl, (36, 45)));
                if mp.len() == 468 {
                    e_peers = Some(nme(&morphkit::landmarks::ibug68(&mp), &dl, (36, 45)));
                }
            }
        }
        let faces_col = match peer {
            Some(p) => format!(
                "{}/{}/{}",
                faces.len(),
                p["mediapipe"]["faces"].as_u64().unwrap_or(0),
                p["dlib"]["faces"].as_u64().unwrap_or(0)
            ),
            None => faces.len().to_string(),
        };
        rows.push(format!(
            "{:<18} {:>11} {:>6} {:>10.2} {:>12} {:>12} {:>9} {:>9} {:>11} {:>11} {:>11}",
            name,
            format!("{w}×{h}"),
            faces_col,
            per_face,
            fmt(mp_ms, 2),
            fmt(dlib_ms, 2),
            fmt(mp_ms.map(|m| m / per_face), 2),
            fmt(dlib_ms.map(|d| d / per_face), 2),
            fmt(e_mp, 4),
            fmt(e_dlib, 4),
            fmt(e_peers, 4)
        ));
        println!("{}", rows.last().unwrap());

        // Criterion: the stages, on this photo.
        let rgb = Rgb8::from_image(&img);
        let mut g = c.benchmark_group(format!("landmarks/{name}"));
        g.bench_function("convert to RGB8", |b| b.iter(|| Rgb8::from_image(&img)));
        g.bench_function("detect faces", |b| {
            b.iter(|| lm.detect_faces_rgb(&rgb).unwrap())
        });
        if let Some(face) = faces.first() {
            let roi = face.roi;
            g.bench_function("crop 192²", |b| {
                b.iter(|| {
                    crop::crop_tensor(
                        &rgb,
                        &roi,
                        192,
                        192,
                        crop::Border::Replicate,
                        1.0 / 255.0,
                        0.0,
                    )
                })
            });
        }
        g.bench_function("detect + landmarks (all faces)", |b| {
            b.iter(|| lm.detect_rgb(&rgb).unwrap())
        });
        g.finish();
    }
    // The two networks alone, on zeros.
    let det = models::Network::load(&models::FACE_DETECTION_SHORT_RANGE).unwrap();
    let mesh = models::Network::load(&models::FACE_LANDMARK).unwrap();
    let mut g = c.benchmark_group("landmarks/networks");
    g.bench_function("BlazeFace short range 128²", |b| {
        b.iter(|| det.run(vec![0.0; 128 * 128 * 3]).unwrap())
    });
    g.bench_function("face mesh 192²", |b| {
        b.iter(|| mesh.run(vec![0.0; 192 * 192 * 3]).unwrap())
    });
    g.finish();
    c.final_summary();
    // Where the networks' time goes: per kind of tract operation, 50 runs.
    for net in [&det, &mesh] {
        let ops = net.profile_ops(50).unwrap();
        let total: f64 = ops.iter().map(|o| o.1).sum();
        println!("\n{}: {total:.2} ms a run, by operation:", net.name);
        for (op, ms) in ops.iter().take(8) {
            println!("  {op:<28} {ms:>7.3} ms {:>5.1} %", 100.0 * ms / total);
        }
    }
    println!("\nsummary (ms/face: median of 20 of detection + 468 landmarks, all faces of the photo / faces; faces: ours/mediapipe/dlib):");
    for r in rows {
        println!("{r}");
    }
}
