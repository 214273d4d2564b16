//! The morphable face model: building a model from 200 registered faces of 50k vertices, and
//! sampling + writing one face. Run: `cargo bench -p morphkit-benchmarks --bench face`.
//!
//! Targets (issue 5): build < 10 s on 2 cores; sample + write a face < 100 ms.
//! The 50k-vertex faces are a 224 × 224 grid (50 176 vertices) deformed by 40 smooth random
//! fields and per-vertex noise (so all m − 1 components exist), with random colours — the synthetic face generator's refinement levels give 28 881
//! or 115 521 vertices, not 50k, so those sizes are timed too (at 28 881).

use morphkit::face::synth::Generator;
use morphkit::face::{build_model, BuildOptions, ComponentCount};
use morphkit::mesh::{encode_mesh, Mesh, MeshFormat, WriteOptions};
use morphkit::random::Rng;
use morphkit_benchmarks::best_of;
use std::time::Instant;

/// `m` grid "faces" of `side²` vertices.
fn grid_population(m: usize, side: usize) -> Vec<Mesh> {
    let mut rng = Rng::new(5);
    let fields: Vec<([f64; 2], f64, [f64; 3])> = (0..40)
        .map(|_| {
            (
                [rng.uniform(), rng.uniform()],
                0.05 + 0.2 * rng.uniform(),
                [rng.normal(), rng.normal(), rng.normal()],
            )
        })
        .collect();
    let mut tris = Vec::new();
    for y in 0..side - 1 {
        for x in 0..side - 1 {
            let v = (y * side + x) as u32;
            let s = side as u32;
            tris.push([v, v + 1, v + s]);
            tris.push([v + 1, v + s + 1, v + s]);
        }
    }
    (0..m)
        .map(|_| {
            let a: Vec<f64> = fields.iter().map(|_| rng.normal()).collect();
            let mut positions = Vec::with_capacity(side * side);
            let mut colors = Vec::with_capacity(side * side);
            for y in 0..side {
                for x in 0..side {
                    let (u, v) = (x as f64 / side as f64, y as f64 / side as f64);
                    let mut p = [20.0 * u, 20.0 * v, 0.0];
                    let mut c = [0.6f64, 0.45, 0.35];
                    for ((centre, r, d), a) in fields.iter().zip(&a) {
                        let w = a
                            * (-((u - centre[0]).powi(2) + (v - centre[1]).powi(2))
                                / (2.0 * r * r))
                                .exp();
                        for k in 0..3 {
                            p[k] += 0.3 * w * d[k];
                            c[k] += 0.02 * w * d[k];
                        }
                    }
                    // Per-vertex noise: every face its own direction, so k = m − 1 as for real scans.
                    for q in p.iter_mut() {
                        *q += 0.005 * rng.normal();
                    }
                    positions.push(p);
                    colors.push(c.map(|v| v.clamp(0.0, 1.0) as f32));
                }
            }
            let mut mesh = Mesh::from_triangles(positions, &tris);
            mesh.colors = colors;
            mesh
        })
        .collect()
}

fn run(name: &str, faces: &[Mesh]) {
    let n = faces[0].positions.len();
    for align in [true, false] {
        let opts = BuildOptions {
            align,
            components: ComponentCount::All,
            ..Default::default()
        };
        let (t, model) = best_of(2, || build_model(faces, &opts).unwrap());
        println!(
            "build  {name}: {} faces × {n} vertices, align {align}: {:.2} s ({} + {} components)",
            faces.len(),
            t.as_secs_f64(),
            model.shape.num_components(),
            model.color.num_components()
        );
        if !align {
            continue;
        }
        let path =
            std::env::temp_dir().join(format!("morphkit-bench-face-{}.ply", std::process::id()));
        let mut seed = 0;
        let (t, bytes) = best_of(10, || {
            seed += 1;
            let face = model.instance(&model.sample(seed, 1.0)).unwrap();
            let bytes = encode_mesh(&face, MeshFormat::Ply, &WriteOptions::default())
                .unwrap()
                .bytes;
            std::fs::write(&path, &bytes).unwrap();
            bytes.len()
        });
        let _ = std::fs::remove_file(&path);
        println!("sample {name}: one face with {} components, made + encoded + written ({bytes} bytes): {:.1} ms", model.shape.num_components(), t.as_secs_f64() * 1e3);
    }
}

fn main() {
    let t = Instant::now();
    let grid = grid_population(200, 224);
    println!(
        "(made 200 grid faces of {} vertices in {:.1} s)",
        grid[0].positions.len(),
        t.elapsed().as_secs_f64()
    );
    run("grid 224²", &grid);
    drop(grid);
    let t = Instant::now();
    let g = Generator::new(3);
    let faces: Vec<Mesh> = g.population(1, 200).into_iter().map(|f| f.mesh).collect();
    println!(
        "(made 200 synthetic faces of {} vertices in {:.1} s)",
        g.num_vertices(),
        t.elapsed().as_secs_f64()
    );
    run("synth L3", &faces);
}
