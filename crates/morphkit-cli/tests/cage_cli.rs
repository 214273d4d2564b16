//! Integration tests of `morphkit cage make`: the real binary on generated meshes — a
//! shape-following cage and a box cage read back and checked with the library, and bad
//! input (exit code 2 with a message naming the problem).

mod common;

use common::{assert_input_error, morphkit, scratch, stderr, stdout};
use morphkit::cage::inside::check_enclosed;
use morphkit::cage::validate::validate;
use morphkit::cage::Cage3;
use morphkit::mesh::read_mesh;

fn read_cage(path: &std::path::Path) -> Cage3 {
    let m = read_mesh(path).unwrap();
    Cage3 {
        triangles: m.triangles().collect(),
        vertices: m.positions,
    }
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
