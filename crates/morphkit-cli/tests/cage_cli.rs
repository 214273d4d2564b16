//! Integration tests of `morphkit cage make|bind|deform`: the real binary on generated meshes
//! — a shape-following cage and a box cage read back and checked with the library, a mesh
//! bound and moved by a cage, and bad input (exit code 2 with a message naming the problem).

mod common;

use common::{assert_input_error, morphkit, scratch, stderr, stdout};
use morphkit::cage::inside::check_enclosed;
use morphkit::cage::validate::validate;
use morphkit::cage::Cage3;
use morphkit::mesh::read_mesh;

fn read_cage(path: &std::path::Path) -> Cage3 {
    Cage3::from_mesh(&read_mesh(path).unwrap())
}

/// A sphere of radius 1 (642 vertices) and its 2 × 2 box cage, in `dir`.
fn sphere_and_box(dir: &std::path::Path) {
    let o = morphkit(
        &[
            "mesh",
            "primitive",
            "icosphere",
            "--subdivisions",
            "3",
            "-o",
            "s.ply",
        ],
        dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let o = morphkit(
        &["cage", "make", "s.ply", "--box", "2", "-o", "box.obj"],
        dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
}

/// Writes `box.obj`'s vertices moved by `f` to `name`.
fn move_cage(dir: &std::path::Path, name: &str, f: impl Fn([f64; 3]) -> [f64; 3]) {
    let mut m = read_mesh(&dir.join("box.obj")).unwrap();
    m.positions.iter_mut().for_each(|p| *p = f(*p));
    morphkit::mesh::write_mesh(&m, &dir.join(name)).unwrap();
}

fn affine(p: [f64; 3]) -> [f64; 3] {
    [
        1.5 * p[0] + 0.3 * p[1] + 2.0,
        -0.2 * p[0] + 0.8 * p[1] + 0.1 * p[2],
        0.4 * p[1] + 1.2 * p[2] - 1.0,
    ]
}

fn similarity(p: [f64; 3]) -> [f64; 3] {
    let (s, c) = 0.6f64.sin_cos();
    [
        1.3 * (c * p[0] - s * p[2]) + 0.5,
        1.3 * p[1] - 2.0,
        1.3 * (s * p[0] + c * p[2]),
    ]
}

fn assert_moved_by(dir: &std::path::Path, out: &str, f: impl Fn([f64; 3]) -> [f64; 3]) {
    let rest = read_mesh(&dir.join("s.ply")).unwrap();
    let moved = read_mesh(&dir.join(out)).unwrap();
    assert_eq!(moved.face_indices, rest.face_indices);
    for (p, q) in rest.positions.iter().zip(&moved.positions) {
        let want = f(*p);
        let d = (0..3).map(|k| (q[k] - want[k]).powi(2)).sum::<f64>().sqrt();
        assert!(d < 1e-4, "{out}: {q:?} vs {want:?}");
    }
}

#[test]
fn bind_then_deform_follows_the_cage() {
    let dir = scratch("cage-deform");
    sphere_and_box(&dir);
    move_cage(&dir, "affine.obj", affine);
    move_cage(&dir, "similar.obj", similarity);
    let o = morphkit(
        &[
            "cage",
            "bind",
            "s.ply",
            "--cage",
            "box.obj",
            "-o",
            "s.binding",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("642 vertices × 26 weights (mvc"),
        "{}",
        stdout(&o)
    );
    let o = morphkit(
        &[
            "cage",
            "deform",
            "s.ply",
            "--binding",
            "s.binding",
            "--deformed",
            "affine.obj",
            "-o",
            "a.ply",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    // Mean value coordinates reproduce affine motions; Green coordinates similarities.
    assert_moved_by(&dir, "a.ply", affine);
    let o = morphkit(
        &[
            "cage",
            "deform",
            "s.ply",
            "--cage",
            "box.obj",
            "--coords",
            "green",
            "--deformed",
            "similar.obj",
            "-o",
            "g.obj",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_moved_by(&dir, "g.obj", similarity);
    // A sparse binding states its bound, and stays within it.
    let o = morphkit(
        &[
            "cage",
            "bind",
            "s.ply",
            "--cage",
            "box.obj",
            "--sparsify",
            "0.01",
            "-o",
            "sparse.binding",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let said_bind = stdout(&o);
    let o = morphkit(
        &[
            "cage",
            "deform",
            "s.ply",
            "--binding",
            "sparse.binding",
            "--deformed",
            "affine.obj",
            "-o",
            "sp.ply",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    // "… (sparse binding: within 1.234e-4 of the dense result)": the sparse result is that
    // close to the dense one (a.ply, the same deformed cage), and not equal to it.
    let bound = stated_bound(&stdout(&o), "sparse");
    let d = max_distance(&dir.join("a.ply"), &dir.join("sp.ply"));
    assert!(d > 0.0 && d <= bound * 1.001 + 1e-6, "{d} > {bound}");
    // The bound is the tolerance × the deformed cage's size (a few units here): weights
    // were dropped, so it is not 0, and it is not vacuous.
    assert!(bound > 0.0 && bound < 0.1, "{bound}");
    // Weights were dropped: fewer stored than the dense 642 × 26.
    let stored: usize = said_bind
        .split("(mvc, ")
        .nth(1)
        .and_then(|t| t.split(" stored, sparse)").next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("no stored count in {said_bind}"));
    assert!(stored > 0 && stored < 642 * 26, "{said_bind}");
}

/// The bound `cage deform` states for a `kind` ("sparse", "compressed") binding.
fn stated_bound(said: &str, kind: &str) -> f64 {
    said.split(&format!("{kind} binding: within "))
        .nth(1)
        .and_then(|t| t.split_whitespace().next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("no {kind} bound in {said}"))
}

/// The largest distance between the vertices of two meshes of the same vertex count.
fn max_distance(a: &std::path::Path, b: &std::path::Path) -> f64 {
    let (a, b) = (read_mesh(a).unwrap(), read_mesh(b).unwrap());
    assert_eq!(a.positions.len(), b.positions.len());
    a.positions
        .iter()
        .zip(&b.positions)
        .map(|(p, q)| (0..3).map(|k| (p[k] - q[k]).powi(2)).sum::<f64>().sqrt())
        .fold(0.0, f64::max)
}

#[test]
fn compressed_binding_deforms_within_its_bound() {
    let dir = scratch("cage-compressed");
    sphere_and_box(&dir);
    // A non-affine motion: each cage vertex pushed out along its own direction.
    move_cage(&dir, "bent.obj", |p| {
        let r = 1.0 + 0.2 * (3.0 * p[0]).sin() * p[2].cos();
        [r * p[0], r * p[1] + 0.1 * p[0] * p[0], r * p[2]]
    });
    for coords in ["mvc", "green"] {
        let mut outs = vec![];
        for (name, extra) in [("dense", None), ("packed", Some("--compress"))] {
            let binding = format!("{name}-{coords}.binding");
            let mut args = vec![
                "cage", "bind", "s.ply", "--cage", "box.obj", "--coords", coords, "-o", &binding,
            ];
            args.extend(extra);
            let o = morphkit(&args, &dir);
            assert!(o.status.success(), "{}", stderr(&o));
            if extra.is_some() {
                assert!(stdout(&o).contains("compressed"), "{}", stdout(&o));
            }
            let out = format!("{name}-{coords}.ply");
            let o = morphkit(
                &[
                    "cage",
                    "deform",
                    "s.ply",
                    "--binding",
                    &binding,
                    "--deformed",
                    "bent.obj",
                    "-o",
                    &out,
                ],
                &dir,
            );
            assert!(o.status.success(), "{}", stderr(&o));
            outs.push((out, stdout(&o)));
        }
        // "… (compressed binding: within 1.234e-4 of the dense result)"
        let bound = stated_bound(&outs[1].1, "compressed");
        let d = max_distance(&dir.join(&outs[0].0), &dir.join(&outs[1].0));
        // The bound is printed to 4 digits; f32 rounding adds about 1e-7 of the cage's size.
        assert!(
            d > 0.0 && d <= bound * 1.001 + 1e-6,
            "{coords}: {d} > {bound}"
        );
        // 642 vertices make only 6 blocks of 128: the bound is still about 1 % of the
        // sphere's diameter (the dragon's 3,400 blocks give 2e-4 of its diagonal).
        assert!(bound < 0.05, "{coords}: {bound}");
    }
    // Compressed and sparse do not combine: a usage error.
    let o = morphkit(
        &[
            "cage",
            "bind",
            "s.ply",
            "--cage",
            "box.obj",
            "--compress",
            "--sparsify",
            "0.01",
            "-o",
            "x.binding",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--sparsify"), "{}", stderr(&o));
    assert!(!dir.join("x.binding").exists());
}

#[test]
fn deform_rejects_what_does_not_fit() {
    let dir = scratch("cage-deform-bad");
    sphere_and_box(&dir);
    let o = morphkit(
        &[
            "cage",
            "bind",
            "s.ply",
            "--cage",
            "box.obj",
            "-o",
            "s.binding",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    // A deformed cage with other triangles.
    let mut m = read_mesh(&dir.join("box.obj")).unwrap();
    let cage = Cage3::from_mesh(&m);
    let tris: Vec<[u32; 3]> = cage.triangles.iter().rev().copied().collect();
    m = morphkit::mesh::Mesh::from_triangles(cage.vertices.clone(), &tris);
    morphkit::mesh::write_mesh(&m, &dir.join("reordered.obj")).unwrap();
    let deform = |extra: &[&str]| {
        let mut a = vec!["cage", "deform", "s.ply"];
        a.extend_from_slice(extra);
        a.extend_from_slice(&["-o", "out.ply"]);
        morphkit(&a, &dir)
    };
    assert_input_error(
        &deform(&["--binding", "s.binding", "--deformed", "reordered.obj"]),
        "reordered.obj: the deformed cage has triangle 0 is",
    );
    // A binding of another mesh.
    let o = morphkit(
        &[
            "mesh",
            "primitive",
            "icosphere",
            "--subdivisions",
            "2",
            "-o",
            "small.ply",
        ],
        &dir,
    );
    assert!(o.status.success());
    let o = morphkit(
        &[
            "cage",
            "deform",
            "small.ply",
            "--binding",
            "s.binding",
            "--deformed",
            "box.obj",
            "-o",
            "x.ply",
        ],
        &dir,
    );
    assert_input_error(
        &o,
        "small.ply with s.binding: the binding is for a mesh of 642 vertices, not 162",
    );
    assert_input_error(
        &deform(&[
            "--binding",
            "s.binding",
            "--coords",
            "green",
            "--deformed",
            "box.obj",
        ]),
        "--coords goes with --cage",
    );
    std::fs::write(dir.join("junk.binding"), b"not a binding at all").unwrap();
    assert_input_error(
        &deform(&["--binding", "junk.binding", "--deformed", "box.obj"]),
        "junk.binding: header length",
    );
    // Vertices outside the cage: an error for Green coordinates, a warning for MVC.
    let o = morphkit(
        &[
            "mesh",
            "primitive",
            "icosphere",
            "--radius",
            "3",
            "-o",
            "big.ply",
        ],
        &dir,
    );
    assert!(o.status.success());
    let o = morphkit(
        &[
            "cage",
            "bind",
            "big.ply",
            "--cage",
            "box.obj",
            "--coords",
            "green",
            "-o",
            "b.binding",
        ],
        &dir,
    );
    assert_input_error(&o, "Green coordinates are defined only inside the cage");
    let o = morphkit(
        &[
            "cage",
            "bind",
            "big.ply",
            "--cage",
            "box.obj",
            "-o",
            "b.binding",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("warning: 642 of the 642 vertices of big.ply lie outside"),
        "{}",
        stderr(&o)
    );
    // An open cage.
    let mut open = read_mesh(&dir.join("box.obj")).unwrap();
    let c = Cage3::from_mesh(&open);
    open = morphkit::mesh::Mesh::from_triangles(c.vertices, &c.triangles[1..]);
    morphkit::mesh::write_mesh(&open, &dir.join("open.obj")).unwrap();
    let o = morphkit(
        &[
            "cage",
            "bind",
            "s.ply",
            "--cage",
            "open.obj",
            "-o",
            "o.binding",
        ],
        &dir,
    );
    assert_input_error(&o, "open.obj: the cage is open");
}

#[test]
fn make_follows_a_torus_and_encloses_it() {
    let dir = scratch("cage-make");
    let o = morphkit(
        &[
            "mesh",
            "primitive",
            "torus",
            "--major",
            "1",
            "--minor",
            "0.3",
            "-o",
            "t.ply",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let o = morphkit(
        &["cage", "make", "t.ply", "--faces", "300", "-o", "cage.obj"],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.contains("every one of the 1152 mesh vertices inside"),
        "{out}"
    );
    assert!(out.contains("min distance"), "{out}");
    let cage = read_cage(&dir.join("cage.obj"));
    validate(&cage).unwrap();
    assert!(cage.triangles.len() <= 300);
    let torus = read_mesh(&dir.join("t.ply")).unwrap();
    check_enclosed(&cage, &torus.positions).unwrap();
    // The hole stays open.
    let interior = morphkit::cage::inside::CageInterior::new(&cage);
    assert!(!interior.contains([0.0, 0.0, 0.0]));
}

#[test]
fn box_cage_has_the_right_counts() {
    let dir = scratch("cage-box");
    let o = morphkit(&["mesh", "primitive", "icosphere", "-o", "s.off"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = morphkit(
        &[
            "cage", "make", "s.off", "--box", "3", "--margin", "0.1", "-o", "box.ply",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("56 vertices, 108 faces"),
        "{}",
        stdout(&o)
    );
    let cage = read_cage(&dir.join("box.ply"));
    validate(&cage).unwrap();
    // Radius 1, diagonal 2√3: the box reaches 1 + 0.1·2√3 on every side.
    let reach = 1.0 + 0.2 * 3f64.sqrt();
    let max = cage.vertices.iter().fold(0.0f64, |m, p| m.max(p[0].abs()));
    assert!((max - reach).abs() < 1e-3, "{max} vs {reach}");
}

#[test]
fn bad_input() {
    let dir = scratch("cage-bad");
    let o = morphkit(
        &[
            "cage",
            "make",
            "missing.obj",
            "--faces",
            "100",
            "-o",
            "c.obj",
        ],
        &dir,
    );
    assert_input_error(&o, "missing.obj");
    let o = morphkit(&["mesh", "primitive", "icosphere", "-o", "s.obj"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = morphkit(
        &[
            "cage",
            "make",
            "s.obj",
            "--faces",
            "4",
            "--resolution",
            "16",
            "-o",
            "c.obj",
        ],
        &dir,
    );
    assert_input_error(&o, "could not simplify the cage to 4 faces");
    assert!(!dir.join("c.obj").exists());
    let o = morphkit(
        &["cage", "make", "s.obj", "--faces", "2", "-o", "c.obj"],
        &dir,
    );
    assert_input_error(&o, "at least 4");
    let o = morphkit(&["cage", "make", "s.obj", "-o", "c.obj"], &dir);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let o = morphkit(
        &["cage", "make", "s.obj", "--box", "2", "-o", "s.obj"],
        &dir,
    );
    assert_input_error(&o, "is the input file");
    let o = morphkit(
        &["cage", "make", "s.obj", "--box", "2", "-o", "c.png"],
        &dir,
    );
    assert_input_error(&o, "unknown mesh extension");
    let o = morphkit(
        &[
            "cage",
            "make",
            "s.obj",
            "--box",
            "2",
            "--margin=-1",
            "-o",
            "c.obj",
        ],
        &dir,
    );
    assert_input_error(&o, "--margin");
}
