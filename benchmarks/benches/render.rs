//! The software renderer: a ~100k-triangle sphere and torus at 512 × 512, with and without
//! cast shadows (target: under 20 ms on 2 cores without shadows).
//! Run: `cargo bench -p morphkit-benchmarks --bench render`.

use morphkit::render::{
    render, Camera, DirectedLight, Illumination, MeshData, Pose, Projection, RenderOptions,
};
use morphkit_benchmarks::best_of;

type Mesh = (Vec<[f64; 3]>, Vec<[u32; 3]>, Vec<[f64; 3]>, Vec<[f32; 3]>);

/// A torus with radii `big`, `small` on an `nu` × `nv` grid (2·nu·nv triangles, outward
/// counter-clockwise), exact normals, colours varying with the angles.
fn torus(big: f64, small: f64, nu: usize, nv: usize) -> Mesh {
    let tau = std::f64::consts::TAU;
    let (mut pos, mut nrm, mut col) = (vec![], vec![], vec![]);
    for i in 0..nu {
        let (su, cu) = (tau * i as f64 / nu as f64).sin_cos();
        for j in 0..nv {
            let (sv, cv) = (tau * j as f64 / nv as f64).sin_cos();
            pos.push([(big + small * cv) * cu, small * sv, (big + small * cv) * su]);
            nrm.push([cv * cu, sv, cv * su]);
            col.push([(0.5 + 0.4 * cu) as f32, (0.5 + 0.4 * sv) as f32, 0.6]);
        }
    }
    let id = |i: usize, j: usize| ((i % nu) * nv + j % nv) as u32;
    let mut tris = vec![];
    for i in 0..nu {
        for j in 0..nv {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i, j + 1), id(i + 1, j + 1));
            tris.push([a, c, b]);
            tris.push([b, c, d]);
        }
    }
    orient_outward(&pos, &nrm, &mut tris);
    (pos, tris, nrm, col)
}

/// A UV sphere on a `stacks` × `slices` grid (2·stacks·slices triangles, the pole rows
/// degenerate).
fn sphere(stacks: usize, slices: usize) -> Mesh {
    let (mut pos, mut col) = (vec![], vec![]);
    for i in 0..=stacks {
        let th = std::f64::consts::PI * i as f64 / stacks as f64;
        for j in 0..slices {
            let ph = std::f64::consts::TAU * j as f64 / slices as f64;
            pos.push([th.sin() * ph.cos(), th.cos(), th.sin() * ph.sin()]);
            col.push([0.8, (0.5 + 0.3 * ph.cos()) as f32, 0.6]);
        }
    }
    let id = |i: usize, j: usize| (i * slices + j % slices) as u32;
    let mut tris = vec![];
    for i in 0..stacks {
        for j in 0..slices {
            tris.push([id(i, j), id(i, j + 1), id(i + 1, j)]);
            tris.push([id(i, j + 1), id(i + 1, j + 1), id(i + 1, j)]);
        }
    }
    let nrm = pos.clone();
    orient_outward(&pos, &nrm, &mut tris);
    (pos, tris, nrm, col)
}

/// Makes every triangle counter-clockwise seen from the side its vertex normals point to.
fn orient_outward(pos: &[[f64; 3]], nrm: &[[f64; 3]], tris: &mut [[u32; 3]]) {
    for t in tris.iter_mut() {
        let [a, b, c] = t.map(|i| pos[i as usize]);
        let (e1, e2) = (
            [0, 1, 2].map(|k| b[k] - a[k]),
            [0, 1, 2].map(|k| c[k] - a[k]),
        );
        let cross = [
            e1[1] * e2[2] - e1[2] * e2[1],
            e1[2] * e2[0] - e1[0] * e2[2],
            e1[0] * e2[1] - e1[1] * e2[0],
        ];
        let n: f64 = (0..3)
            .map(|k| cross[k] * t.iter().map(|&i| nrm[i as usize][k]).sum::<f64>())
            .sum();
        if n < 0.0 {
            t.swap(1, 2);
        }
    }
}

fn main() {
    let ill = Illumination {
        ambient: [0.25; 3],
        lights: vec![DirectedLight {
            direction: [0.5, 0.8, 0.6],
            intensity: [0.8; 3],
        }],
        specular: 0.3,
        shininess: 20.0,
        ..Illumination::default()
    };
    println!(
        "render at 512 × 512, {} hardware threads",
        std::thread::available_parallelism().map_or(1, |n| n.get())
    );
    for (name, (pos, tris, nrm, col)) in [
        ("sphere", sphere(224, 224)),
        ("torus", torus(1.0, 0.4, 250, 200)),
    ] {
        let cam = Camera::framing(
            &pos,
            Pose::from_euler_deg(20.0, 30.0, 0.0),
            Projection::PerspectiveFov { fov_y_deg: 30.0 },
            512,
            512,
            0.95,
        );
        let with_normals = MeshData::new(&pos, &tris)
            .with_colors(&col)
            .with_normals(&nrm);
        let without_normals = MeshData::new(&pos, &tris).with_colors(&col);
        let base = RenderOptions::default();
        let cases = [
            ("normals given", with_normals, base.clone()),
            ("normals computed", without_normals, base.clone()),
            (
                "shadows (map 1024²)",
                with_normals,
                RenderOptions {
                    shadows: true,
                    ..base.clone()
                },
            ),
            (
                "shadows (map 512²)",
                with_normals,
                RenderOptions {
                    shadows: true,
                    shadow_map_size: 512,
                    ..base.clone()
                },
            ),
            (
                "supersample 2",
                with_normals,
                RenderOptions {
                    supersample: 2,
                    ..base.clone()
                },
            ),
        ];
        for (case, mesh, opts) in cases {
            let (t, out) = best_of(10, || render(&mesh, &cam, &ill, &opts).unwrap());
            let covered = out
                .buffers
                .triangle
                .iter()
                .filter(|&&t| t != morphkit::render::NO_TRIANGLE)
                .count();
            println!(
                "{name} ({} triangles), {case}: {:.2} ms ({covered} pixels covered)",
                tris.len(),
                t.as_secs_f64() * 1e3
            );
        }
    }
}
