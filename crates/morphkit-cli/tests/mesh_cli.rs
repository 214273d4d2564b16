//! Integration tests of `morphkit mesh`: the real binary on real files — round trips of
//! every format, conversions and their warnings, and bad files (exit code 2, a message
//! naming the file and line or byte offset, no output left behind).

mod common;

use common::{assert_input_error, morphkit, scratch, stderr, stdout};
use std::path::Path;

/// An OBJ with everything OBJ readers must keep, in the writer's own number format.
const RICH_OBJ: &str = "# a unit square and a triangle\nmtllib square.mtl\no square\n\
v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0 0.5\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n\
g quad\nusemtl red\ns off\nf 1/1/1 2/2/1 3/3/1 4/4/1\ng tri\nf 2//1 5//1 3//1\nl 1 3\n";

/// An ASCII PLY with an extra vertex property, a face property and an extra element.
const RICH_PLY: &str = "ply\nformat ascii 1.0\ncomment scanned\nelement vertex 4\n\
property float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\n\
property uchar blue\nproperty float confidence\nelement face 2\n\
property list uchar int vertex_indices\nproperty int patch\nelement edge 1\nproperty int vertex1\n\
property int vertex2\nend_header\n0 0 0 255 0 0 0.5\n1 0 0 0 255 0 0.25\n1 1 0 0 0 255 1\n\
0 1 0 9 9 9 0\n3 0 1 2 7\n3 0 2 3 8\n0 2\n";

const TETRA_OFF: &str = "OFF\n# a tetrahedron\n4 4 6\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n\
3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";

const TRI_STL: &str =
    "solid tri\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 0\n\
   vertex 0 1 0\n  endloop\n endfacet\nendsolid tri\n";

fn files(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

fn line_value(out: &str, key: &str) -> String {
    out.lines()
        .find_map(|l| l.strip_prefix(key))
        .unwrap_or_else(|| panic!("no '{key}' in {out}"))
        .trim()
        .to_string()
}

#[test]
fn primitives_are_closed_and_report_their_volume() {
    let dir = scratch("mesh-primitive");
    let o = morphkit(
        &[
            "mesh",
            "primitive",
            "icosphere",
            "--subdivisions",
            "4",
            "--radius",
            "2",
            "-o",
            "s.ply",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("wrote s.ply: 2562 vertices, 5120 faces"),
        "{}",
        stdout(&o)
    );
    let o = morphkit(&["mesh", "info", "s.ply"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert_eq!(line_value(&out, "vertices:"), "2562");
    assert_eq!(line_value(&out, "closed:"), "yes");
    assert!(out.contains("3-gons: 5120"), "{out}");
    let v: f64 = line_value(&out, "volume:").parse().unwrap();
    let exact = 4.0 / 3.0 * std::f64::consts::PI * 8.0;
    assert!((v / exact - 1.0).abs() < 0.003, "{v} vs {exact}");

    let o = morphkit(
        &[
            "mesh",
            "primitive",
            "torus",
            "--major",
            "2",
            "--minor",
            "0.5",
            "--normals",
            "-o",
            "t.obj",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&morphkit(&["mesh", "info", "t.obj"], &dir));
    assert_eq!(line_value(&out, "closed:"), "yes");
    assert!(
        out.contains("4-gons: 1152") && out.contains("normals: yes, 1152"),
        "{out}"
    );
    let o = morphkit(
        &["mesh", "primitive", "box", "--size", "2", "-o", "b.off"],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&morphkit(&["mesh", "info", "b.off"], &dir));
    assert_eq!(line_value(&out, "volume:"), "8");
}

#[test]
fn every_format_round_trips_through_every_other() {
    let dir = scratch("mesh-round-trip");
    let o = morphkit(
        &[
            "mesh",
            "primitive",
            "icosphere",
            "--subdivisions",
            "2",
            "-o",
            "s.off",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let reference = stdout(&morphkit(&["mesh", "info", "s.off"], &dir));
    let keep = |s: &str| -> Vec<String> {
        s.lines()
            .filter(|l| {
                l.starts_with("vertices") || l.starts_with("faces") || l.starts_with("closed")
            })
            .map(String::from)
            .collect()
    };
    for (to, extra) in [
        ("a.obj", None),
        ("a.ply", None),
        ("b.ply", Some("--ascii")),
        ("a.stl", None),
        ("b.stl", Some("--ascii")),
        ("a.off", None),
    ] {
        let mut args = vec!["mesh", "convert", "s.off", "-o", to];
        args.extend(extra);
        let o = morphkit(&args, &dir);
        assert!(o.status.success(), "{to}: {}", stderr(&o));
        let info = stdout(&morphkit(&["mesh", "info", to], &dir));
        assert_eq!(keep(&info), keep(&reference), "{to}");
        // And back to OFF: the same file (not from STL, whose welding renumbers vertices).
        if !to.ends_with(".stl") {
            let back = format!("back-{to}.off");
            let o = morphkit(&["mesh", "convert", to, "-o", &back], &dir);
            assert!(o.status.success(), "{}", stderr(&o));
            assert_eq!(
                std::fs::read(dir.join(&back)).unwrap(),
                std::fs::read(dir.join("s.off")).unwrap(),
                "{to}"
            );
        }
    }
    let text = std::fs::read_to_string(dir.join("b.stl")).unwrap();
    assert!(text.starts_with("solid "));
    assert_eq!(
        std::fs::metadata(dir.join("a.stl")).unwrap().len(),
        84 + 50 * 320
    );
}

#[test]
fn obj_and_ply_keep_everything_when_written_back() {
    let dir = scratch("mesh-keep");
    std::fs::write(dir.join("rich.obj"), RICH_OBJ).unwrap();
    std::fs::write(dir.join("rich.ply"), RICH_PLY).unwrap();
    let o = morphkit(&["mesh", "convert", "rich.obj", "-o", "copy.obj"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).is_empty(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(dir.join("copy.obj")).unwrap(),
        RICH_OBJ
    );
    let out = stdout(&morphkit(&["mesh", "info", "rich.obj"], &dir));
    assert!(out.contains("texture coordinates: yes"), "{out}");
    assert!(out.contains("3-gons: 1, 4-gons: 1"), "{out}");
    assert!(out.contains("closed: no (edge"), "{out}");

    let o = morphkit(&["mesh", "convert", "rich.ply", "-o", "copy.ply"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(dir.join("copy.ply")).unwrap(),
        RICH_PLY
    );
    let o = morphkit(
        &["mesh", "convert", "rich.ply", "--binary", "-o", "bin.ply"],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let o = morphkit(
        &["mesh", "convert", "bin.ply", "--ascii", "-o", "again.ply"],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(dir.join("again.ply")).unwrap(),
        RICH_PLY
    );
    let out = stdout(&morphkit(&["mesh", "info", "bin.ply"], &dir));
    assert!(out.contains("colours: yes"), "{out}");
}

#[test]
fn conversions_warn_about_dropped_data() {
    let dir = scratch("mesh-warn");
    std::fs::write(dir.join("rich.obj"), RICH_OBJ).unwrap();
    std::fs::write(dir.join("rich.ply"), RICH_PLY).unwrap();
    let o = morphkit(&["mesh", "convert", "rich.obj", "-o", "r.ply"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains(
            "warning: r.ply: OBJ data not converted to PLY and dropped: 4 texture coordinates (vt)"
        ),
        "{e}"
    );
    let o = morphkit(&["mesh", "convert", "rich.ply", "-o", "r.stl"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("warning: r.stl: colours dropped: STL has none"),
        "{e}"
    );
    assert!(e.contains("vertex properties confidence"), "{e}");
    assert!(e.contains("element 'edge'"), "{e}");
    let o = morphkit(&["mesh", "convert", "rich.obj", "-o", "r.off"], &dir);
    assert!(
        stderr(&o).contains("group/object statements"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn convert_can_compute_vertex_normals() {
    let dir = scratch("mesh-normals");
    std::fs::write(dir.join("tetra.off"), TETRA_OFF).unwrap();
    let o = morphkit(
        &[
            "mesh",
            "convert",
            "tetra.off",
            "--compute-normals",
            "-o",
            "n.ply",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&morphkit(&["mesh", "info", "n.ply"], &dir));
    assert!(out.contains("normals: yes, 4 (one per vertex)"), "{out}");
    let o = morphkit(&["mesh", "convert", "n.ply", "-o", "n.off"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::read_to_string(dir.join("n.off"))
        .unwrap()
        .starts_with("NOFF\n"));
}

#[test]
fn stl_ascii_is_welded() {
    let dir = scratch("mesh-stl");
    std::fs::write(dir.join("tri.stl"), TRI_STL).unwrap();
    std::fs::write(dir.join("tetra.off"), TETRA_OFF).unwrap();
    let out = stdout(&morphkit(&["mesh", "info", "tri.stl"], &dir));
    assert_eq!(line_value(&out, "vertices:"), "3");
    assert!(out.contains("boundary edge"), "{out}");
    let o = morphkit(&["mesh", "convert", "tetra.off", "-o", "t.stl"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&morphkit(&["mesh", "info", "t.stl"], &dir));
    assert_eq!(line_value(&out, "vertices:"), "4");
    assert_eq!(line_value(&out, "closed:"), "yes");
    let v: f64 = line_value(&out, "volume:").parse().unwrap();
    assert!((v - 1.0 / 6.0).abs() < 1e-7, "{v}");
}

#[test]
fn bad_files_exit_2_naming_file_and_place_and_leave_no_output() {
    let dir = scratch("mesh-bad");
    let mut ply_binary =
        b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n".to_vec();
    let header_len = ply_binary.len();
    ply_binary.extend_from_slice(&[0u8; 36]);
    ply_binary.extend_from_slice(&[3, 0, 0, 0, 0, 1, 0, 0, 0, 7, 0, 0, 0]);
    let mut stl_binary = vec![0u8; 84 + 50];
    stl_binary[80] = 2; // claims two triangles, holds one
    let cases: Vec<(&str, Vec<u8>, String)> = vec![
        ("bad.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n".to_vec(), "bad.obj:4: face 0: vertex index 9 is out of range".into()),
        ("nan.obj", b"v 0 0 0\nv 1 nan 0\n".to_vec(), "nan.obj:2: vertex 1: 'nan' is not a finite number".into()),
        ("bad.ply", ply_binary, format!("bad.ply: byte {}: face 0: property 'vertex_indices': vertex index 7 is out of range", header_len + 36)),
        ("huge.ply", b"ply\nformat ascii 1.0\nelement vertex 1000000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n".to_vec(), "huge.ply: 1000000000000 vertices".into()),
        ("head.ply", b"ply\nformat ascii 1.0\nelement vertex 1\nproperty real x\nend_header\n".to_vec(), "head.ply:4: property type 'real' is unknown".into()),
        ("bad.stl", stl_binary, "bad.stl: byte 80: binary STL header says 2 triangles, 184 bytes, but the file has 134 bytes".into()),
        ("text.stl", b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 zero\n".to_vec(), "text.stl:4: facet 0: 'zero' is not a finite number".into()),
        ("bad.off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1\n3 0 1 2\n".to_vec(), "bad.off:5: vertex 2: 2 values; expected x y z".into()),
        ("short.off", b"OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n".to_vec(), "short.off: 1 face lines; the header says 2".into()),
    ];
    for (name, bytes, expected) in &cases {
        std::fs::write(dir.join(name), bytes).unwrap();
        let o = morphkit(&["mesh", "info", name], &dir);
        assert_input_error(&o, expected);
        let o = morphkit(&["mesh", "convert", name, "-o", "out.obj"], &dir);
        assert_input_error(&o, expected);
        assert!(!dir.join("out.obj").exists(), "{name}: output left behind");
    }
    let mut expected_files: Vec<String> = cases.iter().map(|c| c.0.to_string()).collect();
    expected_files.sort();
    assert_eq!(files(&dir), expected_files, "no temporary files left");
}

#[test]
fn usage_errors_exit_2() {
    let dir = scratch("mesh-usage");
    std::fs::write(dir.join("t.off"), TETRA_OFF).unwrap();
    assert_input_error(
        &morphkit(&["mesh", "convert", "t.off", "-o", "t.off"], &dir),
        "output 't.off' is the input file",
    );
    assert_input_error(
        &morphkit(&["mesh", "convert", "t.off", "-o", "t.dae"], &dir),
        "output 't.dae': unknown mesh extension; expected .obj, .ply, .stl, .off, .gltf or .glb",
    );
    assert_input_error(
        &morphkit(&["mesh", "info", "missing.obj"], &dir),
        "missing.obj: cannot read",
    );
    assert_input_error(
        &morphkit(&["mesh", "info", "t.txt"], &dir),
        "t.txt: unknown mesh extension",
    );
    assert_input_error(
        &morphkit(
            &[
                "mesh",
                "primitive",
                "icosphere",
                "--subdivisions",
                "12",
                "-o",
                "s.obj",
            ],
            &dir,
        ),
        "12 subdivisions; expected at most 10",
    );
    assert_input_error(
        &morphkit(
            &[
                "mesh",
                "primitive",
                "torus",
                "--major",
                "1",
                "--minor",
                "2",
                "-o",
                "s.obj",
            ],
            &dir,
        ),
        "minor radius 2",
    );
    assert_eq!(files(&dir), vec!["t.off".to_string()]);
}

#[test]
fn gltf_and_glb_round_trip_with_colours_and_every_command_reads_them() {
    use morphkit::mesh::read_mesh;
    let dir = scratch("mesh-gltf");
    std::fs::write(dir.join("t.ply"), RICH_PLY).unwrap();
    let ply = read_mesh(&dir.join("t.ply")).unwrap();
    for ext in ["gltf", "glb"] {
        let name = format!("t.{ext}");
        let o = morphkit(&["mesh", "convert", "t.ply", "-o", &name], &dir);
        assert!(o.status.success(), "{ext}: {}", stderr(&o));
        // The PLY's extra property and elements cannot go to glTF: said so.
        assert!(stderr(&o).contains("dropped"), "{ext}: {}", stderr(&o));
        let back = read_mesh(&dir.join(&name)).unwrap();
        assert_eq!(back.positions, ply.positions, "{ext}");
        assert_eq!(back.colors, ply.colors, "{ext}: vertex colours kept");
        assert_eq!(back.face_indices, ply.face_indices, "{ext}");
        let info = stdout(&morphkit(&["mesh", "info", &name], &dir));
        assert!(
            info.contains("vertices: 4") && info.contains("colours: yes"),
            "{info}"
        );
        // Back to PLY, and rendered.
        let o = morphkit(&["mesh", "convert", &name, "-o", "again.ply"], &dir);
        assert!(o.status.success(), "{ext}: {}", stderr(&o));
        assert_eq!(
            read_mesh(&dir.join("again.ply")).unwrap().colors,
            ply.colors
        );
        let o = morphkit(
            &[
                "render",
                &name,
                "--no-cull",
                "--size",
                "32x32",
                "-o",
                "t.png",
            ],
            &dir,
        );
        assert!(o.status.success(), "{ext}: {}", stderr(&o));
    }
    // A .gltf whose buffer is a file beside it is read through that file.
    let text = std::fs::read_to_string(dir.join("t.gltf")).unwrap();
    let start = text.find("data:").unwrap();
    let end = start + text[start..].find('"').unwrap();
    let b64 = &text[start + "data:application/octet-stream;base64,".len()..end];
    let glb = std::fs::read(dir.join("t.glb")).unwrap();
    let json_len = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
    let bin = &glb[20 + json_len + 8..];
    std::fs::create_dir_all(dir.join("sub")).unwrap();
    std::fs::write(dir.join("sub/buffer data.bin"), bin).unwrap();
    let external = text.replace(
        &format!("data:application/octet-stream;base64,{b64}"),
        "buffer%20data.bin",
    );
    std::fs::write(dir.join("sub/ext.gltf"), external).unwrap();
    assert_eq!(
        read_mesh(&dir.join("sub/ext.gltf")).unwrap().positions,
        ply.positions
    );
    // Bad files: exit 2 naming the file.
    std::fs::write(dir.join("bad.glb"), b"glTF\x02\0\0\0garbage").unwrap();
    std::fs::write(
        dir.join("lines.gltf"),
        "{\"asset\": {\"version\": \"2.0\"}}",
    )
    .unwrap();
    std::fs::write(
        dir.join("missing.gltf"),
        text.replace(
            &format!("data:application/octet-stream;base64,{b64}"),
            "nowhere.bin",
        ),
    )
    .unwrap();
    for (file, expected) in [
        ("bad.glb", "bad.glb: not a valid glTF 2.0 file"),
        ("lines.gltf", "lines.gltf: no triangles"),
        ("missing.gltf", "cannot read"),
    ] {
        assert_input_error(&morphkit(&["mesh", "info", file], &dir), expected);
    }
}
