//! Free-form deformation side by side: morphkit's Bernstein batch kernel (f32 and f64),
//! `gmac_rs` (a Rust port of PyGeM's Bernstein FFD, in-process) and Blender's Lattice modifier
//! (driven headless by `benchmarks/ffd_blender.py`, when `blender` is on PATH), on the same
//! random points and the same lattice, in one run.
//!
//! `cargo bench -p morphkit-benchmarks --bench ffd_peers` (or `benchmarks/ffd.sh`).
//! `BLENDER=/path/to/blender` picks the Blender binary; `BLENDER=none` skips Blender.
//!
//! Inputs: 10M points uniform in [0, 1)³ (`morphkit::random::Rng`, seed 2), of which the 1M
//! and 5M sets are the first 1M and 5M; a degree-(3, 3, 3) Bernstein lattice over the unit
//! cube, every control point moved by a uniform random offset in [−0.05, 0.05)³ (seed 1).
//!
//! Each peer's output is checked against morphkit's scalar `Ffd::deform` (f64) on a sample
//! of the points. gmac_rs takes the lattice as a box (`DesignBlock`: length, centre,
//! resolution = degree) plus the moved control-point positions, in the same order as
//! morphkit's (i along x, k fastest), so our lattice maps onto it directly. Blender's lattice
//! has no Bernstein basis; it is timed with its default B-spline interpolation — a different
//! map, so its difference from morphkit is printed for information only.

use gmac::morph::{design_block::DesignBlock, ffd::FreeFormDeformer};
use morphkit::ffd::{Basis, Ffd, Lattice};
use morphkit::random::Rng;
use morphkit_benchmarks::best_of;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

const SIZES: [usize; 3] = [1_000_000, 5_000_000, 10_000_000];
const DEGREE: [usize; 3] = [3, 3, 3];
/// Points compared against the scalar evaluation, per size.
const CHECKED: usize = 20_000;
/// Every timing, morphkit's and each peer's (Blender's too, passed to its script): best of
/// this many runs after one warm-up run.
const RUNS: usize = 5;

fn lattice() -> Lattice {
    let mut lat = Lattice::rest(
        Basis::Bernstein,
        [0.0; 3],
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        DEGREE,
    )
    .unwrap();
    let mut rng = Rng::new(1);
    for p in lat.control_points.iter_mut() {
        for c in p.iter_mut() {
            *c += 0.1 * (rng.uniform() - 0.5);
        }
    }
    lat
}

fn points(n: usize) -> Vec<[f32; 3]> {
    let mut rng = Rng::new(2);
    (0..n)
        .map(|_| std::array::from_fn(|_| rng.uniform() as f32))
        .collect()
}

/// The largest coordinate difference between `out[i]` and `exact(input[i])` over a sample.
fn max_diff<T: Copy + Into<f64>>(
    input: &[[f32; 3]],
    out: &[[T; 3]],
    exact: impl Fn([f64; 3]) -> [f64; 3],
) -> f64 {
    let step = (input.len() / CHECKED).max(1);
    (0..input.len())
        .step_by(step)
        .map(|i| {
            let e = exact(input[i].map(f64::from));
            (0..3)
                .map(|c| (out[i][c].into() - e[c]).abs())
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max)
}

/// Blender's timing of one size, and its deformed points.
struct BlenderRun {
    best: f64,
    eval: f64,
    get: f64,
    runs: String,
    out: Vec<[f32; 3]>,
}

/// The Blender binary, or why Blender is skipped.
fn blender_binary() -> Result<String, String> {
    let bin = std::env::var("BLENDER").unwrap_or_else(|_| "blender".into());
    if bin == "none" {
        return Err("BLENDER=none".into());
    }
    match Command::new(&bin).arg("--version").output() {
        Ok(o) if o.status.success() => Ok(bin),
        Ok(o) => Err(format!("`{bin} --version` failed: {}", o.status)),
        Err(e) => Err(format!(
            "`{bin}` not found ({e}); `apt-get install blender` or set BLENDER=/path/to/blender"
        )),
    }
}

/// Writes the points file that `ffd_blender.py` reads (see its docstring).
fn write_points_file(path: &Path, lat: &Lattice, pts: &[[f32; 3]]) -> std::io::Result<()> {
    let mut bytes = Vec::with_capacity(24 + lat.control_points.len() * 24 + pts.len() * 12);
    bytes.extend_from_slice(b"MKFFD001");
    bytes.extend_from_slice(&(pts.len() as u32).to_le_bytes());
    for c in lat.counts() {
        bytes.extend_from_slice(&(c as u32).to_le_bytes());
    }
    for d in lat.displacements() {
        for v in d {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
    }
    for p in pts {
        for v in p {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
    }
    std::fs::write(path, bytes)
}

fn run_blender(bin: &str, lat: &Lattice, pts: &[[f32; 3]]) -> Result<BlenderRun, String> {
    let dir = std::env::temp_dir();
    let tag = format!("morphkit-ffd-{}-{}", std::process::id(), pts.len());
    let input = dir.join(format!("{tag}-points.bin"));
    let output = dir.join(format!("{tag}-out.bin"));
    let script: PathBuf = [env!("CARGO_MANIFEST_DIR"), "ffd_blender.py"]
        .iter()
        .collect();
    write_points_file(&input, lat, pts).map_err(|e| format!("writing {input:?}: {e}"))?;
    let result = Command::new(bin)
        .args(["-b", "--factory-startup", "--python"])
        .arg(&script)
        .arg("--")
        .arg(&input)
        .arg(&output)
        .env("MORPHKIT_BENCH_RUNS", RUNS.to_string())
        .output();
    let _ = std::fs::remove_file(&input);
    let o = result.map_err(|e| format!("running {bin}: {e}"))?;
    let stdout = String::from_utf8_lossy(&o.stdout);
    let Some(line) = stdout.lines().find(|l| l.starts_with("BLENDER_FFD ")) else {
        let _ = std::fs::remove_file(&output);
        let tail: Vec<&str> = stdout.lines().rev().take(15).collect();
        return Err(format!(
            "no BLENDER_FFD line ({}); last output:\n{}\n{}",
            o.status,
            tail.into_iter().rev().collect::<Vec<_>>().join("\n"),
            String::from_utf8_lossy(&o.stderr)
        ));
    };
    let field = |key: &str| -> Result<&str, String> {
        line.split_whitespace()
            .find_map(|kv| kv.strip_prefix(key).and_then(|v| v.strip_prefix('=')))
            .ok_or_else(|| format!("no {key}= in {line:?}"))
    };
    let num = |key: &str| -> Result<f64, String> {
        field(key)?
            .parse()
            .map_err(|e| format!("{key} in {line:?}: {e}"))
    };
    let raw = std::fs::read(&output).map_err(|e| format!("reading {output:?}: {e}"))?;
    let _ = std::fs::remove_file(&output);
    if raw.len() != pts.len() * 12 {
        return Err(format!(
            "{output:?}: {} bytes, expected {}",
            raw.len(),
            pts.len() * 12
        ));
    }
    let out = raw
        .chunks_exact(12)
        .map(|b| {
            std::array::from_fn(|c| f32::from_le_bytes(b[4 * c..4 * c + 4].try_into().unwrap()))
        })
        .collect();
    if num("n")? as usize != pts.len() {
        return Err(format!("Blender deformed a different count: {line}"));
    }
    Ok(BlenderRun {
        best: num("best_s")?,
        eval: num("eval_s")?,
        get: num("get_s")?,
        runs: format!("{} (Blender {})", field("runs")?, field("version")?),
        out,
    })
}

fn main() {
    let lat = lattice();
    let ffd = Ffd::new(&lat).unwrap();
    let exact = |p: [f64; 3]| ffd.deform(p);

    // gmac_rs: the unit cube as a design block of resolution (3, 3, 3) — its nodes must be
    // our rest lattice, same order — and our moved control points as its deformed nodes.
    let block = DesignBlock::new([1.0; 3], [0.5; 3], [0.0; 3], DEGREE).unwrap();
    assert_eq!(block.nodes.len(), lat.control_points.len());
    let node_mismatch = block
        .nodes
        .iter()
        .zip(lat.rest_points())
        .map(|(a, b)| (0..3).map(|c| (a[c] - b[c]).abs()).fold(0.0, f64::max))
        .fold(0.0, f64::max);
    assert!(
        node_mismatch < 1e-12,
        "gmac_rs's design block is not our rest lattice: {node_mismatch}"
    );
    let gmac_ffd = FreeFormDeformer::new(block).unwrap();
    let gmac_nodes = lat.control_points.clone();

    let blender = blender_binary();
    if let Err(why) = &blender {
        println!("Blender skipped: {why}");
    }

    let all = points(*SIZES.iter().max().unwrap());
    let ms = |t: Duration| t.as_secs_f64() * 1e3;
    let mut rows = Vec::new();
    for n in SIZES {
        let pts = &all[..n];
        println!("-- {n} points");
        // morphkit f32 in place: the same buffer deformed again and again (no copy in the
        // timing; the points drift by at most 0.05 per pass, which changes no work: every
        // point goes through the same arithmetic, inside or out).
        let mut work = pts.to_vec();
        let (t32, _) = best_of(RUNS, || ffd.deform_points_f32(&mut work));
        let outside = |p: &[f32; 3]| p.iter().any(|&v| !(0.0..=1.0).contains(&v));
        let drifted = work.iter().filter(|p| outside(p)).count();
        let skipped = work.chunks(8).filter(|b| b.iter().all(outside)).count();
        drop(work);
        println!(
            "after the 6 in-place passes: {:.2} % of points outside the lattice, {skipped} \
             blocks of 8 wholly outside (skipped by the kernel)",
            100.0 * drifted as f64 / n as f64
        );
        // morphkit f32 into a new Vec, like the peers' APIs (Ffd::deformed_points).
        let (t32_new, out32) = best_of(RUNS, || ffd.deformed_points(pts));
        let d32 = max_diff(pts, &out32, exact);
        drop(out32);
        // morphkit f64: in place on the same buffer, and the result of one pass checked.
        let pts64: Vec<[f64; 3]> = pts.iter().map(|p| p.map(f64::from)).collect();
        let mut once64 = pts64.clone();
        ffd.deform_points(&mut once64);
        let d64 = max_diff(pts, &once64, exact);
        drop(once64);
        let mut work64 = pts64.clone();
        let (t64, _) = best_of(RUNS, || ffd.deform_points(&mut work64));
        drop(work64);
        // morphkit f64 into a new Vec: what gmac_rs's API does (f64 in, a new Vec out).
        let (t64_new, _) = best_of(RUNS, || ffd.deformed_points(&pts64));
        println!(
            "morphkit f32 in place {:.2} ms ({:.0} Mvert/s), into a new Vec {:.2} ms, \
             f64 in place {:.2} ms, f64 into a new Vec {:.2} ms; max |Δ| vs Ffd::deform: \
             f32 {d32:.1e}, f64 {d64:.1e}",
            ms(t32),
            n as f64 / t32.as_secs_f64() / 1e6,
            ms(t32_new),
            ms(t64),
            ms(t64_new)
        );
        // gmac_rs: f64 points in, a new Vec out.
        let (tg, gout) = best_of(RUNS, || gmac_ffd.deform(&pts64, &gmac_nodes).unwrap());
        let dg = max_diff(pts, &gout, exact);
        drop(gout);
        drop(pts64);
        println!(
            "gmac_rs {:.1} ms; max |Δ| vs morphkit Ffd::deform: {dg:.1e}",
            ms(tg)
        );
        let tb = match &blender {
            Ok(bin) => match run_blender(bin, &lat, pts) {
                Ok(b) => {
                    let db = max_diff(pts, &b.out, exact);
                    let moved = max_diff(pts, &b.out, |p| p);
                    println!(
                        "Blender lattice (B-spline) {:.1} ms = evaluation {:.1} + foreach_get \
                         {:.1}; runs {} s; max |Δ| vs morphkit {db:.1e} (a different basis), \
                         max displacement {moved:.1e}",
                        b.best * 1e3,
                        b.eval * 1e3,
                        b.get * 1e3,
                        b.runs
                    );
                    Some(b.best)
                }
                Err(e) => {
                    println!("Blender failed: {e}");
                    None
                }
            },
            Err(_) => None,
        };
        rows.push((n, t32, t32_new, t64, t64_new, tg, tb));
    }

    println!();
    let threads = rayon::current_num_threads();
    println!(
        "Like for like: × gmac_rs = gmac_rs / morphkit f64 into a new Vec (both f64 in, a new \
         Vec out); × Blender = Blender / morphkit f32 into a new Vec (Blender's coordinates are \
         f32 and it copies its evaluated mesh out). In brackets, what morphkit's API also \
         allows: the peer / morphkit f32 in place (a reused buffer, no allocation). \
         Degree (3,3,3) Bernstein; best of {RUNS} after a warm-up for every column; threads: \
         morphkit {threads} (rayon), gmac_rs {threads} (rayon, the same pool), Blender its own \
         task pool on the machine's {} cores.",
        std::thread::available_parallelism().map_or(1, |n| n.get())
    );
    println!(
        "| points | morphkit f32 in place | Mvert/s | f32 → new Vec | f64 in place | f64 → new Vec | gmac_rs | Blender lattice | × gmac_rs (vs f32 in place) | × Blender (vs f32 in place) |"
    );
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for (n, t32, t32_new, t64, t64_new, tg, tb) in rows {
        let a = t32.as_secs_f64();
        let ratio = |peer: f64, like: Duration| {
            format!("{:.1} ({:.1})", peer / like.as_secs_f64(), peer / a)
        };
        println!(
            "| {}M | {:.1} ms | {:.0} | {:.1} ms | {:.1} ms | {:.1} ms | {:.0} ms | {} | {} | {} |",
            n / 1_000_000,
            a * 1e3,
            n as f64 / a / 1e6,
            ms(t32_new),
            ms(t64),
            ms(t64_new),
            ms(tg),
            tb.map_or("–".into(), |t| format!("{:.0} ms", t * 1e3)),
            ratio(tg.as_secs_f64(), t64_new),
            tb.map_or("–".into(), |t| ratio(t, t32_new)),
        );
    }
}
