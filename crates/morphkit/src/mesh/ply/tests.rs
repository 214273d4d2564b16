//! Tests of the PLY reader and writer.

use super::*;
use crate::mesh::NO_INDEX;

const RICH: &str = "ply\nformat ascii 1.0\ncomment made by hand\nobj_info scanner 3\n\
element vertex 4\nproperty double x\nproperty double y\nproperty double z\n\
property float nx\nproperty float ny\nproperty float nz\nproperty uchar red\n\
property uchar green\nproperty uchar blue\nproperty ushort quality\nproperty float32 u\n\
property float32 v\nelement face 2\nproperty list uint8 int32 vertex_index\n\
property list uchar float texcoord\nproperty short flags\nelement edge 1\n\
property int vertex1\nproperty int vertex2\ncomment between\nelement material 1\n\
property char kind\nend_header\n\
0.1 0 0 0 0 1 255 0 0 7 0 0\n1 0 0 0 0 1 0 255 0 8 1 0\n1 1 0 0 0 1 0 0 255 9 1 1\n\
0 1 0 0 0 1 10 20 30 65535 0 1\n3 0 1 2 6 0 0 1 0 1 1 -5\n4 0 1 2 3 0 3\n0 2\n-7\n";

#[test]
fn ascii_with_everything_round_trips_byte_for_byte() {
    let m = parse_ply(RICH.as_bytes(), "r.ply").unwrap();
    m.validate().unwrap();
    assert_eq!(m.positions[0], [0.1, 0.0, 0.0]);
    assert_eq!(m.face(1), &[0, 1, 2, 3]);
    assert_eq!(m.normals.len(), 4);
    assert_eq!(m.normal_vertex, vec![0, 1, 2, 3]);
    assert_eq!(m.colors[3], [10.0 / 255.0, 20.0 / 255.0, 30.0 / 255.0]);
    assert!(m.has_uvs());
    let out = write_ply(&m, PlyEncoding::Ascii).unwrap();
    assert!(out.warnings.is_empty(), "{:?}", out.warnings);
    assert_eq!(String::from_utf8(out.bytes).unwrap(), RICH);
}

#[test]
fn binary_both_orders_round_trip() {
    let m = parse_ply(RICH.as_bytes(), "r.ply").unwrap();
    for enc in [
        PlyEncoding::BinaryLittleEndian,
        PlyEncoding::BinaryBigEndian,
    ] {
        let out = write_ply(&m, enc).unwrap();
        let back = parse_ply(&out.bytes, "b.ply").unwrap();
        assert_eq!(back.positions, m.positions);
        assert_eq!(back.face_indices, m.face_indices);
        assert_eq!(back.colors, m.colors);
        assert_eq!(back.normals, m.normals);
        // Back to ASCII: the same text as the source.
        let text = write_ply(&back, PlyEncoding::Ascii).unwrap();
        assert_eq!(String::from_utf8(text.bytes).unwrap(), RICH);
        assert_eq!(write_ply(&back, enc).unwrap().bytes, out.bytes);
    }
}

#[test]
fn new_files_choose_lossless_types() {
    let mut m = Mesh::from_triangles(
        vec![[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [0.0, 0.25, 0.0]],
        &[[0, 1, 2]],
    );
    let text =
        |m: &Mesh| String::from_utf8(write_ply(m, PlyEncoding::Ascii).unwrap().bytes).unwrap();
    assert!(text(&m).contains("property float x\n"));
    m.positions[0][0] = 0.1;
    assert!(text(&m).contains("property double x\n"));
    m.colors = vec![[1.0, 0.0, 0.5]; 3];
    assert!(text(&m).contains("property float red\n"));
    m.colors = vec![[1.0, 0.0, 128.0 / 255.0]; 3];
    let t = text(&m);
    assert!(t.contains("property uchar red\n"), "{t}");
    assert!(
        t.ends_with("0.1 0 0 255 0 128\n0.5 0 0 255 0 128\n0 0.25 0 255 0 128\n3 0 1 2\n"),
        "{t}"
    );
    assert_eq!(parse_ply(t.as_bytes(), "n.ply").unwrap().colors, m.colors);
}

#[test]
fn changed_counts_drop_extras_with_a_warning() {
    let mut m = parse_ply(RICH.as_bytes(), "r.ply").unwrap();
    m.positions.push([0.0, 0.0, 1.0]);
    m.normals.push([0.0, 0.0, 1.0]);
    m.normal_vertex.push(4);
    m.colors.push([1.0, 1.0, 1.0]);
    let out = write_ply(&m, PlyEncoding::Ascii).unwrap();
    assert!(out.warnings[0].contains("quality"), "{:?}", out.warnings);
    let t = String::from_utf8(out.bytes).unwrap();
    assert!(
        t.contains("comment made by hand") && t.contains("element vertex 5"),
        "{t}"
    );
    // Removing normals from an unchanged mesh drops their properties.
    let mut m = parse_ply(RICH.as_bytes(), "r.ply").unwrap();
    m.normals.clear();
    m.normal_vertex.clear();
    let t = String::from_utf8(write_ply(&m, PlyEncoding::Ascii).unwrap().bytes).unwrap();
    assert!(!t.contains("nx") && t.contains("quality"));
}

fn binary_header(body: &str) -> Vec<u8> {
    format!("ply\nformat binary_little_endian 1.0\n{body}end_header\n").into_bytes()
}

#[test]
fn errors_name_place_and_element() {
    let e = |b: &[u8]| parse_ply(b, "e.ply").unwrap_err().to_string();
    assert!(e(b"plx\n").starts_with("e.ply:1: 'plx' is not a PLY file's first line"));
    assert!(
        e(b"ply\nformat ascii 1.0\nelement vertex 1\nproperty flot x\nend_header\n")
            .starts_with("e.ply:4: property type 'flot' is unknown")
    );
    assert!(e(b"ply\nformat ascii 1.0\nelement vertex 1\n").contains("no 'end_header'"));
    let huge = binary_header(
        "element vertex 1000000000\nproperty float x\nproperty float y\nproperty float z\n",
    );
    assert!(
        e(&huge).contains("declares 1000000000 'vertex' elements"),
        "{}",
        e(&huge)
    );
    let mut trunc = binary_header("element vertex 2\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\n");
    let start = trunc.len();
    trunc.extend_from_slice(&[0u8; 24]);
    trunc.extend_from_slice(&[3, 0, 0, 0, 0, 1, 0, 0, 0, 9, 0, 0, 0]);
    let msg = e(&trunc);
    assert!(
        msg.contains(&format!(
            "byte {}: face 0: property 'vertex_indices': vertex index 9 is out of range",
            start + 24
        )),
        "{msg}"
    );
    trunc.truncate(start + 30);
    let msg = e(&trunc);
    assert!(
        msg.contains("face 0") && msg.contains("the file ends"),
        "{msg}"
    );
    let ascii = b"ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n1 nan 0\n";
    assert_eq!(
        e(ascii),
        "e.ply:9: vertex 1: property 'y': NaN is not finite; expected a finite number"
    );
    let ascii = b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 x\n";
    assert!(e(ascii).starts_with("e.ply:8: vertex 0: property 'z': 'x' is not a number"));
    let no_z = b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n0 0\n";
    assert!(e(no_z).contains("no scalar property 'z'"));
    let uchar = b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nproperty uchar q\nend_header\n0 0 0 256\n";
    assert!(
        e(uchar).contains("vertex 0: property 'q': '256' is not an integer in the type's range")
    );
    let small = b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n0 0 0\n0 0 0\n2 0 1\n";
    assert!(e(small).contains(
        "e.ply:13: face 0: property 'vertex_indices': 2 vertex indices; expected at least 3"
    ));
}

#[test]
fn latin1_comments_are_kept_byte_for_byte() {
    let t = b"ply\nformat ascii 1.0\ncomment Terraind\xe6k\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n1 0 0\n0 1 0\n";
    let m = parse_ply(t, "l.ply").unwrap();
    assert_eq!(write_ply(&m, PlyEncoding::Ascii).unwrap().bytes, t);
}

#[test]
fn faces_before_vertices_are_checked_at_the_end() {
    let t = b"ply\nformat ascii 1.0\nelement face 1\nproperty list uchar uint vertex_indices\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n3 0 1 5\n0 0 0\n1 0 0\n0 1 0\n";
    let msg = parse_ply(t, "f.ply").unwrap_err().to_string();
    assert!(
        msg.starts_with("f.ply: face 0: vertex index 5 is out of range"),
        "{msg}"
    );
    let ok = String::from_utf8_lossy(t).replace("3 0 1 5", "3 0 1 2");
    let m = parse_ply(ok.as_bytes(), "f.ply").unwrap();
    assert_eq!(m.face(0), &[0, 1, 2]);
    assert_eq!(
        String::from_utf8(write_ply(&m, PlyEncoding::Ascii).unwrap().bytes).unwrap(),
        ok
    );
}

/// Release-build timing of the binary reader (run by hand; no assertion on time):
/// `cargo test --release -p morphkit ply_speed -- --ignored --nocapture`.
#[test]
#[ignore]
fn ply_speed() {
    let n = 1_000_000usize;
    let positions: Vec<[f64; 3]> = (0..n)
        .map(|i| {
            [
                (i % 1000) as f32 as f64,
                (i / 1000) as f64,
                ((i * 7) % 13) as f64 * 0.5,
            ]
        })
        .collect();
    let tris: Vec<[u32; 3]> = (0..2 * n as u32)
        .map(|f| {
            [
                f % n as u32,
                (f / 2 + 1) % n as u32,
                (f / 2 + 1000) % n as u32,
            ]
        })
        .collect();
    let m = Mesh::from_triangles(positions, &tris);
    let t = std::time::Instant::now();
    let bytes = write_ply(&m, PlyEncoding::BinaryLittleEndian)
        .unwrap()
        .bytes;
    let write = t.elapsed();
    let mut best = f64::MAX;
    for _ in 0..5 {
        let t = std::time::Instant::now();
        let back = parse_ply(&bytes, "speed.ply").unwrap();
        best = best.min(t.elapsed().as_secs_f64());
        assert_eq!(back.num_faces(), 2 * n);
    }
    println!(
        "binary PLY, {} vertices, {} triangles, {:.1} MB: write {:.3} s, read {:.3} s (best of 5)",
        n,
        2 * n,
        bytes.len() as f64 / 1e6,
        write.as_secs_f64(),
        best
    );
    // The text formats, for comparison (one run each).
    for (name, encoded) in [
        (
            "ASCII PLY",
            write_ply(&m, PlyEncoding::Ascii).unwrap().bytes,
        ),
        ("OBJ", crate::mesh::obj::write_obj(&m).unwrap().bytes),
    ] {
        let t = std::time::Instant::now();
        let back = if name == "OBJ" {
            crate::mesh::obj::parse_obj(&encoded, "speed.obj").unwrap()
        } else {
            parse_ply(&encoded, "speed.ply").unwrap()
        };
        println!(
            "{name}, {:.1} MB: read {:.3} s",
            encoded.len() as f64 / 1e6,
            t.elapsed().as_secs_f64()
        );
        assert_eq!(back.positions, m.positions);
    }
}

#[test]
fn no_index_sentinel_is_not_a_vertex() {
    assert_eq!(NO_INDEX, u32::MAX);
}
