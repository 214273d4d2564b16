//! Every reader on random bytes and on mutated or truncated valid files: each returns Ok or
//! Err, never panics; whatever it accepts passes `Mesh::validate` and can be written back.

use super::primitives::{cuboid, icosphere};
use super::vertex_normals::set_vertex_normals;
use super::{encode_mesh, parse_mesh, Mesh, MeshFormat, WriteOptions};
use proptest::prelude::*;

const FORMATS: [MeshFormat; 4] = [
    MeshFormat::Obj,
    MeshFormat::Ply,
    MeshFormat::Stl,
    MeshFormat::Off,
];

/// Valid files of every format and encoding: (format, bytes).
fn samples() -> Vec<(MeshFormat, Vec<u8>)> {
    let mut m = icosphere(0, 1.0).unwrap();
    set_vertex_normals(&mut m);
    m.colors = vec![[0.2, 0.4, 0.6]; m.positions.len()];
    let cube = cuboid([0.0; 3], [1.0, 2.0, 3.0]).unwrap();
    let mut out = Vec::new();
    for mesh in [&m, &cube] {
        for f in FORMATS {
            for ascii in [Some(true), Some(false)] {
                out.push((
                    f,
                    encode_mesh(mesh, f, &WriteOptions { ascii }).unwrap().bytes,
                ));
            }
        }
    }
    let be = super::ply::write_ply(&m, super::ply::PlyEncoding::BinaryBigEndian).unwrap();
    out.push((MeshFormat::Ply, be.bytes));
    out.push((
        MeshFormat::Obj,
        b"mtllib a.mtl\nv 0 0 0\nv 1 0 0 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\ng x\nf 1/1/1 2//1 -1/1\n".to_vec(),
    ));
    out
}

fn check(format: MeshFormat, bytes: &[u8]) {
    if let Ok(mesh) = parse_mesh(bytes, format, "fuzz") {
        mesh.validate().unwrap();
        write_back(&mesh);
    }
}

/// Every parsed mesh writes back in every format — or, where a format cannot hold a value
/// the text formats read (binary STL's f32 and a coordinate of 1e158), says so.
fn write_back(mesh: &Mesh) {
    for f in FORMATS {
        if let Err(e) = encode_mesh(mesh, f, &WriteOptions::default()) {
            assert!(e.to_string().contains("does not fit"), "{f:?}: {e}");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        for f in FORMATS {
            check(f, &bytes);
        }
    }

    #[test]
    fn random_text_never_panics(text in "(v|vn|vt|f|ply|format|element|property|OFF|COFF|solid|facet|vertex|[ 0-9./#\n-]){0,60}") {
        for f in FORMATS {
            check(f, text.as_bytes());
        }
    }

    #[test]
    fn mutated_files_never_panic(
        which in 0usize..64,
        edits in proptest::collection::vec((any::<usize>(), any::<u8>()), 1..8),
        cut in any::<usize>(),
        truncate in any::<bool>(),
    ) {
        let samples = samples();
        let (format, mut bytes) = samples[which % samples.len()].clone();
        for (at, b) in edits {
            let i = at % bytes.len();
            bytes[i] = b;
        }
        if truncate {
            bytes.truncate(cut % (bytes.len() + 1));
        }
        check(format, &bytes);
        // Every other reader gets the same bytes too.
        for f in FORMATS.iter().filter(|&&f| f != format) {
            check(*f, &bytes);
        }
    }
}

#[test]
fn every_truncation_of_every_sample_is_handled() {
    for (format, bytes) in samples() {
        for len in 0..bytes.len() {
            check(format, &bytes[..len]);
        }
    }
}

#[test]
fn huge_counts_fail_fast() {
    let cases: [(MeshFormat, &[u8]); 4] = [
        (MeshFormat::Ply, b"ply\nformat binary_little_endian 1.0\nelement vertex 4294967295\nproperty float x\nproperty float y\nproperty float z\nelement face 1000000000000\nproperty list uchar int vertex_indices\nend_header\n"),
        (MeshFormat::Ply, b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nelement face 1000000000000\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n"),
        (MeshFormat::Off, b"OFF\n1000000000000 1000000000000 0\n"),
        (MeshFormat::Ply, b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nproperty list uint float big\nend_header\n0 0 0 4000000000\n"),
    ];
    for (f, b) in cases {
        let e = parse_mesh(b, f, "huge").unwrap_err().to_string();
        assert!(e.starts_with("huge"), "{e}");
    }
    // A binary STL that claims more triangles than it holds.
    let mut stl = vec![0u8; 84];
    stl[80..84].copy_from_slice(&u32::MAX.to_le_bytes());
    assert!(parse_mesh(&stl, MeshFormat::Stl, "s").is_err());
}
