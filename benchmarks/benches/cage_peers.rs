//! Cage deformation at scale (issue 6): morphkit's mean value and Green bindings of the
//! Stanford dragon (437 645 vertices) to a 98-vertex box cage, timed here; Blender's Mesh
//! Deform modifier on the same mesh and the same cage is timed by `benchmarks/cage_blender.py`,
//! which `benchmarks/cage.sh` runs after this bench and which prints the combined table.
//!
//! `MORPHKIT_DRAGON=path/to/dragon_vrip.ply cargo bench -p morphkit-benchmarks --bench cage_peers`
//! (or `benchmarks/cage.sh`, which fetches the dragon). Environment:
//! - `MORPHKIT_DRAGON` (required): the dragon PLY.
//! - `MORPHKIT_CAGE_OUT`: the folder for the files below (default `target/bench-cage`).
//! - `MORPHKIT_CAGE_LEVELS`: the subdivision levels of the large cases, comma-separated
//!   (default `1,2`: about 1.75M and 7M vertices; empty for none). Large cases are bound with
//!   mean value coordinates only (Green's 290 f32 weights per point would be 8 GB at 7M).
//!
//! Writes to the output folder: `cage_rest.obj` and `cage_deformed.obj` (the 98-vertex cage
//! and its deformation, for Blender), `dragon_mvc.bin` (the dragon deformed by the mean value
//! binding: n × 3 f32, little-endian, for Blender's comparison) and `morphkit.csv` (one row
//! per case and coordinates; columns in [`CSV_HEADER`]).
//!
//! The cage: `box_cage` of the dragon's bounding box, 4 × 4 squares per side, margin 5 % of
//! the box's largest side. The deformation: a twist about the vertical (y) axis through the
//! box's centre, ±0.4 rad from the bottom to the top, and a stretch of x by 1.15 — a smooth
//! non-affine motion of every cage vertex. Times: the bind once (it is seconds), the
//! deformation best of 10 after a warm-up, both as `Binding::deform_cage` (the public call:
//! basis + product into a new Vec) and as `deform_into` a reused buffer. Every number is
//! printed with the 1-minute load average at the time (`/proc/loadavg`), since this machine
//! is shared. Each case runs in a child process of its own; its peak memory is the child's
//! VmHWM, reset through `/proc/self/clear_refs` (Linux) once the mesh is read and subdivided
//! (the RSS at that point is reported as the base), and reset again before sparsifying.
//!
//! Compressed bindings (`Binding::with_coords_compressed`: block-affine fits and 8-bit
//! residuals) of the dragon are bound and timed after the dense ones, with their error bound
//! and the measured largest deviation from the dense deformation (both relative to the
//! diagonal). `MORPHKIT_CAGE_LARGE=compressed` binds the subdivided dragons compressed
//! instead of dense (their rows then have no dense columns; the peak is the compressed
//! binding's).
//!
//! Checks: an affine motion of the cage moves every dragon vertex by the same affine map
//! (mean value coordinates reproduce linear functions) to within 1e-4 of the bounding box's
//! diagonal (f32 weights), and a similarity moves it by the same similarity for Green
//! coordinates; the bench fails otherwise.

use morphkit::cage::binding::{Binding, Coords};
use morphkit::cage::inside::check_enclosed;
use morphkit::cage::make::box_cage;
use morphkit::cage::Cage3;
use morphkit::face::subdivide::subdivide;
use morphkit::mesh::{read_mesh, write_mesh, Mesh};
use morphkit_benchmarks::best_of;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

const CSV_HEADER: &str = "case,vertices,coords,bind_s,bind_load,deform_ms,deform_load,\
deform_into_ms,sparse_ms,sparse_weights,sparse_bound,check,base_mib,peak_mib,\
compressed_bind_s,compressed_ms,compressed_load,compressed_mb,compressed_bound,compressed_dev,\
compressed_peak_mib";
/// Deformations timed per case (best of).
const RUNS: usize = 10;
/// The sparsification tolerance (sum of dropped |weights| per point).
const SPARSE_TOL: f64 = 1e-3;
/// Largest allowed error of the affine / similarity reproduction, relative to the diagonal.
const CHECK_TOL: f64 = 1e-4;

/// The 1-minute load average.
fn load() -> f64 {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse().ok())
        .unwrap_or(f64::NAN)
}

/// Resets the process's peak resident set size (Linux ≥ 4.0); false where unsupported.
fn reset_peak() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

/// The process's peak resident set size since the last reset, in MiB.
fn peak_mib() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
            line.split_whitespace().nth(1)?.parse::<f64>().ok()
        })
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

fn bbox(points: &[[f64; 3]]) -> [[f64; 3]; 2] {
    points.iter().fold([points[0], points[0]], |[lo, hi], p| {
        [
            std::array::from_fn(|k| lo[k].min(p[k])),
            std::array::from_fn(|k| hi[k].max(p[k])),
        ]
    })
}

fn diagonal(b: &[[f64; 3]; 2]) -> f64 {
    (0..3)
        .map(|k| (b[1][k] - b[0][k]).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// The benchmark's cage motion: a twist about the vertical axis through the box's centre,
/// ±0.4 rad from bottom to top, then x stretched by 1.15 about the centre.
fn twist(cage: &Cage3) -> Vec<[f64; 3]> {
    let b = bbox(&cage.vertices);
    let c: [f64; 3] = std::array::from_fn(|k| 0.5 * (b[0][k] + b[1][k]));
    let h = b[1][1] - b[0][1];
    cage.vertices
        .iter()
        .map(|p| {
            let a = 0.8 * (p[1] - c[1]) / h;
            let (x, z) = (p[0] - c[0], p[2] - c[2]);
            let (s, co) = a.sin_cos();
            [
                c[0] + 1.15 * (co * x + s * z),
                p[1],
                c[2] + (-s * x + co * z),
            ]
        })
        .collect()
}

/// x ↦ A x + t.
fn affine(m: [[f64; 3]; 3], t: [f64; 3]) -> impl Fn(&[f64; 3]) -> [f64; 3] {
    move |p| std::array::from_fn(|r| (0..3).map(|c| m[r][c] * p[c]).sum::<f64>() + t[r])
}

/// The largest distance between `moved[i]` and `f(rest[i])`.
fn max_error(rest: &[[f64; 3]], moved: &[[f64; 3]], f: &impl Fn(&[f64; 3]) -> [f64; 3]) -> f64 {
    rest.iter()
        .zip(moved)
        .map(|(p, q)| {
            let e = f(p);
            (0..3).map(|k| (q[k] - e[k]).powi(2)).sum::<f64>().sqrt()
        })
        .fold(0.0, f64::max)
}

/// The motion a binding must reproduce exactly: an affine map (shear and anisotropic scale)
/// for mean value coordinates, a similarity (rotation by 0.5 rad about (1, 2, 2)/3, scale
/// 1.3) for Green coordinates; both with a translation of 0.2 diagonals.
fn exact_motion(coords: Coords, diag: f64) -> impl Fn(&[f64; 3]) -> [f64; 3] {
    let t = [0.2 * diag, -0.1 * diag, 0.05 * diag];
    let m = match coords {
        Coords::MeanValue => [[1.1, 0.2, 0.0], [0.0, 0.9, 0.1], [0.05, 0.0, 1.2]],
        Coords::Green => {
            let (u, a, s) = ([1.0 / 3.0, 2.0 / 3.0, 2.0 / 3.0], 0.5f64, 1.3);
            let (sn, cs) = a.sin_cos();
            // Rodrigues: R = cos a I + sin a [u]× + (1 − cos a) u uᵀ.
            let cross = [[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]];
            std::array::from_fn(|r| {
                std::array::from_fn(|c| {
                    let id = if r == c { cs } else { 0.0 };
                    s * (id + sn * cross[r][c] + (1.0 - cs) * u[r] * u[c])
                })
            })
        }
    };
    affine(m, t)
}

fn write_cage(cage: &Cage3, vertices: &[[f64; 3]], path: &Path) {
    let mesh = Mesh::from_triangles(vertices.to_vec(), &cage.triangles);
    write_mesh(&mesh, path).unwrap_or_else(|e| panic!("writing {}: {e}", path.display()));
}

fn write_f32(points: &[[f64; 3]], path: &Path) {
    let bytes: Vec<u8> = points
        .iter()
        .flat_map(|p| p.iter().flat_map(|&c| (c as f32).to_le_bytes()))
        .collect();
    std::fs::write(path, bytes).unwrap_or_else(|e| panic!("writing {}: {e}", path.display()));
}

fn ms(t: Duration) -> f64 {
    t.as_secs_f64() * 1e3
}

/// One case (a point set and a coordinate system): bind, check, time the deformation,
/// and (if `sparsify`) sparsify and time again. Returns the CSV row and the dense deformation of the twist.
fn run_case(
    name: &str,
    coords: Coords,
    cage: &Cage3,
    deformed: &[[f64; 3]],
    points: &[[f64; 3]],
    sparsify: bool,
) -> (String, Vec<[f64; 3]>) {
    if std::env::var("MORPHKIT_CAGE_LARGE").as_deref() == Ok("compressed") && !sparsify {
        let (cols, out) = run_compressed(name, coords, cage, deformed, points, None);
        let n = points.len();
        return (
            format!("{name},{n},{},,,,,,,,,,,,{cols}", coords.name()),
            out,
        );
    }
    let n = points.len();
    let tag = format!("{name} {n} vertices, {}", coords.name());
    let diag = diagonal(&bbox(points));
    let peak_ok = reset_peak();
    let base = if peak_ok { peak_mib() } else { f64::NAN };

    let load_bind = load();
    let start = Instant::now();
    let mut binding = Binding::with_coords(coords, cage, points, &|_| {}).unwrap();
    let bind = start.elapsed().as_secs_f64();
    println!(
        "{tag}: bind {bind:.2} s ({:.2} µs per point on {} threads; load {load_bind:.2})",
        bind * 1e6 / n as f64 * threads() as f64,
        threads(),
    );

    let err = check_exact_motion(&tag, coords, &binding, cage, points);
    // The twist, dense: the public call (basis + product into a new Vec), then the product
    // alone into a reused buffer.
    let load_deform = load();
    let (t_dense, out) = best_of(RUNS, || binding.deform_cage(deformed).unwrap());
    let basis = coords.of(cage).unwrap().basis(deformed);
    let nv = cage.vertices.len();
    let mut buffer = vec![[0.0; 3]; n];
    let (t_into, _) = best_of(RUNS, || binding.deform_into(&basis, nv, &mut buffer));
    drop(buffer);
    println!(
        "{tag}: deformation {:.1} ms (deform_into a reused buffer {:.1} ms; {:.0} MB of f32 \
         weights; load {load_deform:.2})",
        ms(t_dense),
        ms(t_into),
        (n * binding.columns * 4) as f64 / 1e6
    );

    let peak_dense = if peak_ok { peak_mib() } else { f64::NAN };
    println!(
        "{tag}: peak resident memory {peak_dense:.0} MiB while binding and deforming ({base:.0} \
         MiB before: the mesh, read and held by the bench)"
    );

    // Sparsified (not for the large cases: sparsify builds per-point rows beside the dense
    // weights, about 3× their size at the peak).
    let mut sparse_cols = String::from(",,");
    if sparsify {
        reset_peak();
        let start = Instant::now();
        binding.sparsify(SPARSE_TOL, nv);
        let t_sparsify = start.elapsed().as_secs_f64();
        let per_point = binding.stored_weights() as f64 / n as f64;
        let (t_sparse, sparse) = best_of(RUNS, || binding.deform_cage(deformed).unwrap());
        let sparse_diff = max_error(&out.positions, &sparse.positions, &|p| *p) / diag;
        let sparse_bound = sparse.error_bound / diag;
        drop(sparse);
        let peak = if peak_ok { peak_mib() } else { f64::NAN };
        println!(
            "{tag}: sparsified (tol {SPARSE_TOL:.0e}, {t_sparsify:.2} s, peak {peak:.0} MiB): \
             {per_point:.1} of {} weights per point, deformation {:.1} ms, max |Δ| from dense \
             {sparse_diff:.1e} of the diagonal (bound {sparse_bound:.1e}; load {:.2})",
            binding.columns,
            ms(t_sparse),
            load()
        );
        sparse_cols = format!("{:.3},{per_point:.2},{sparse_bound:.2e}", ms(t_sparse));
    }
    drop(binding);
    let compressed_cols = if sparsify {
        run_compressed(name, coords, cage, deformed, points, Some(&out.positions)).0
    } else {
        ",,,,,,".into()
    };

    let mut row = String::new();
    write!(
        row,
        "{name},{n},{},{bind:.4},{load_bind:.2},{:.3},{load_deform:.2},{:.3},{sparse_cols},{err:.2e},{base:.0},{peak_dense:.0},{compressed_cols}",
        coords.name(),
        ms(t_dense),
        ms(t_into),
    )
    .unwrap();
    (row, out.positions)
}

/// Checks that the binding reproduces the motion its coordinates are built to reproduce
/// exactly (to within [`CHECK_TOL`] of the diagonal, plus the binding's own error bound);
/// returns the error relative to the diagonal.
fn check_exact_motion(
    tag: &str,
    coords: Coords,
    binding: &Binding,
    cage: &Cage3,
    points: &[[f64; 3]],
) -> f64 {
    let diag = diagonal(&bbox(points));
    let motion = exact_motion(coords, diag);
    let moved_cage: Vec<[f64; 3]> = cage.vertices.iter().map(&motion).collect();
    let moved = binding.deform_cage(&moved_cage).unwrap();
    let err = max_error(points, &moved.positions, &motion) / diag;
    let allowed = CHECK_TOL + moved.error_bound / diag;
    let kind = match coords {
        Coords::MeanValue => "affine",
        Coords::Green => "similarity",
    };
    println!("{tag}: {kind} motion of the cage reproduced to {err:.1e} of the diagonal");
    assert!(
        err < allowed,
        "{tag}: the {kind} motion is reproduced only to {err:.1e} of the diagonal (expected < {allowed:.1e})"
    );
    err
}

/// The compressed binding of one case: bind (peak memory reset first), the exact motion's
/// reproduction (to within the bound), the twist timed; its deviation from `dense` (the dense
/// deformation of the twist) if given. Returns the CSV columns from `compressed_bind_s` on and
/// the twisted points.
fn run_compressed(
    name: &str,
    coords: Coords,
    cage: &Cage3,
    deformed: &[[f64; 3]],
    points: &[[f64; 3]],
    dense: Option<&[[f64; 3]]>,
) -> (String, Vec<[f64; 3]>) {
    let n = points.len();
    let tag = format!("{name} {n} vertices, {} compressed", coords.name());
    let diag = diagonal(&bbox(points));
    let peak_ok = reset_peak();
    let load_bind = load();
    let start = Instant::now();
    let binding = Binding::with_coords_compressed(coords, cage, points, &|_| {}).unwrap();
    let bind = start.elapsed().as_secs_f64();
    let mb = binding.stored_bytes() as f64 / 1e6;
    println!(
        "{tag}: bind {bind:.2} s, {mb:.0} MB stored ({:.1} bytes per point; load {load_bind:.2})",
        binding.stored_bytes() as f64 / n as f64
    );
    check_exact_motion(&tag, coords, &binding, cage, points);
    let load_deform = load();
    let (t, out) = best_of(RUNS, || binding.deform_cage(deformed).unwrap());
    let bound = out.error_bound / diag;
    let dev = dense.map_or(f64::NAN, |d| max_error(d, &out.positions, &|p| *p) / diag);
    let peak = if peak_ok { peak_mib() } else { f64::NAN };
    println!(
        "{tag}: deformation {:.1} ms (load {load_deform:.2}); bound {bound:.1e} of the diagonal, \
         max |Δ| from dense {dev:.1e}; peak resident memory {peak:.0} MiB since the bind began",
        ms(t)
    );
    (
        format!(
            "{bind:.4},{:.3},{load_deform:.2},{mb:.1},{bound:.2e},{dev:.2e},{peak:.0}",
            ms(t)
        ),
        out.positions,
    )
}

fn main() {
    let Ok(dragon) = std::env::var("MORPHKIT_DRAGON") else {
        eprintln!(
            "MORPHKIT_DRAGON is not set: give the Stanford dragon PLY (dragon_vrip.ply), or run \
             benchmarks/cage.sh, which fetches it"
        );
        std::process::exit(2);
    };
    let out_dir: PathBuf = std::env::var_os("MORPHKIT_CAGE_OUT")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            [env!("CARGO_MANIFEST_DIR"), "..", "target", "bench-cage"]
                .iter()
                .collect()
        });
    std::fs::create_dir_all(&out_dir).unwrap();
    let levels: Vec<usize> = std::env::var("MORPHKIT_CAGE_LEVELS")
        .unwrap_or_else(|_| "1,2".into())
        .split(',')
        .filter(|s| !s.trim().is_empty())
        .map(|s| {
            s.trim()
                .parse()
                .expect("MORPHKIT_CAGE_LEVELS: comma-separated integers")
        })
        .collect();

    // Each case runs in a child process of its own (this binary with MORPHKIT_CAGE_CASE set),
    // so that its peak memory is its own, not what an earlier case left in the allocator.
    if let Ok(case) = std::env::var("MORPHKIT_CAGE_CASE") {
        let (level, coords) = case
            .split_once(':')
            .and_then(|(l, c)| Some((l.parse().ok()?, Coords::from_name(c)?)))
            .expect("MORPHKIT_CAGE_CASE: LEVEL:mvc or LEVEL:green");
        child(&dragon, &out_dir, level, coords);
        return;
    }
    let (points, triangles, cage) = dragon_and_cage(&dragon, 0);
    println!(
        "dragon: {} vertices, {} triangles; cage: {} vertices, {} triangles",
        points.len(),
        triangles.len(),
        cage.vertices.len(),
        cage.triangles.len()
    );
    write_cage(&cage, &cage.vertices, &out_dir.join("cage_rest.obj"));
    write_cage(&cage, &twist(&cage), &out_dir.join("cage_deformed.obj"));
    drop((points, triangles));
    let csv = out_dir.join("morphkit.csv");
    std::fs::write(&csv, format!("{CSV_HEADER}\n")).unwrap();
    let cases = [(0, Coords::MeanValue), (0, Coords::Green)]
        .into_iter()
        .chain(levels.iter().map(|&l| (l, Coords::MeanValue)));
    for (level, coords) in cases {
        let status = std::process::Command::new(std::env::current_exe().unwrap())
            .env("MORPHKIT_CAGE_CASE", format!("{level}:{}", coords.name()))
            .env("MORPHKIT_CAGE_OUT", &out_dir)
            .status()
            .unwrap();
        assert!(
            status.success(),
            "the case {level}:{} failed: {status}",
            coords.name()
        );
    }
    println!("wrote {}", csv.display());
}

/// The dragon subdivided `level` times (positions, triangles) and the benchmark's cage,
/// which is the same at every level: subdivision keeps the vertices inside the coarse
/// dragon's bounding box.
fn dragon_and_cage(path: &str, level: usize) -> (Vec<[f64; 3]>, Vec<[u32; 3]>, Cage3) {
    let mesh = read_mesh(Path::new(path)).unwrap_or_else(|e| panic!("{e}"));
    let mut triangles: Vec<[u32; 3]> = mesh.triangles().collect();
    let mut points = mesh.positions;
    let b = bbox(&points);
    let side = (0..3).map(|k| b[1][k] - b[0][k]).fold(0.0, f64::max);
    let cage = box_cage(b, 4, 0.05 * side).unwrap();
    assert_eq!((cage.vertices.len(), cage.triangles.len()), (98, 192));
    for l in 1..=level {
        let start = Instant::now();
        (points, triangles) = subdivide(&points, &triangles);
        println!(
            "dragon subdivided {l}×: {} vertices, {} triangles ({:.1} s)",
            points.len(),
            triangles.len(),
            start.elapsed().as_secs_f64()
        );
    }
    (points, triangles, cage)
}

/// One case, in its own process: appends its row to `morphkit.csv`.
fn child(dragon: &str, out_dir: &Path, level: usize, coords: Coords) {
    let (points, triangles, cage) = dragon_and_cage(dragon, level);
    drop(triangles);
    check_enclosed(&cage, &points).unwrap();
    let name = match level {
        0 => "dragon".to_string(),
        l => format!("dragon-sub{l}"),
    };
    let (row, out) = run_case(&name, coords, &cage, &twist(&cage), &points, level == 0);
    if (level, coords) == (0, Coords::MeanValue) {
        write_f32(&out, &out_dir.join("dragon_mvc.bin"));
    }
    use std::io::Write;
    let mut csv = std::fs::OpenOptions::new()
        .append(true)
        .open(out_dir.join("morphkit.csv"))
        .unwrap();
    writeln!(csv, "{row}").unwrap();
}

fn threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}
