use super::*;
use crate::ffd::Basis;
use crate::mesh::ply::{parse_ply, write_ply, PlyEncoding};
use crate::mesh::primitives::torus;
use crate::mesh::vertex_normals::set_vertex_normals;
use std::path::PathBuf;

/// A torus of 512 vertices with per-vertex normals.
fn mesh() -> Mesh {
    let mut m = torus(1.0, 0.4, 32, 16).unwrap();
    set_vertex_normals(&mut m);
    m
}

/// Two edited lattices around `m`: a bend (Bernstein) and a local bump (B-spline).
fn lattices(m: &Mesh) -> Vec<Lattice> {
    let [lo, hi] = m.bounding_box().unwrap();
    let mut a = Lattice::around_box(Basis::Bernstein, 3, lo, hi, [3, 2, 2], 0.05).unwrap();
    let top = a.index(1, 1, 2);
    a.control_points[top][2] += 0.5;
    let q = a.index(2, 1, 2);
    a.control_points[q][0] += 0.2;
    a.control_points[q][2] += 0.5;
    let mut b = Lattice::around_box(Basis::BSpline, 3, lo, hi, [4, 4, 3], 0.3).unwrap();
    let p = b.index(2, 2, 2);
    b.control_points[p][1] += 0.15;
    vec![a, b]
}

/// A file in a fresh scratch folder.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("morphkit-apply-mesh-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// Runs `f` with a progress callback and returns what it reported in total.
fn counted<R>(f: impl FnOnce(&Progress<'_>) -> R) -> (R, usize) {
    let total = AtomicUsize::new(0);
    let r = f(&|n| {
        total.fetch_add(n, Ordering::Relaxed);
    });
    (r, total.into_inner())
}

/// Streams the binary PLY `bytes` through `lattices` in chunks of `chunk` vertices.
fn stream(bytes: &[u8], lattices: &[Lattice], chunk: usize, name: &str) -> (Vec<u8>, usize) {
    let path = scratch(name);
    std::fs::write(&path, bytes).unwrap();
    let options = ApplyMeshOptions {
        chunk,
        ..Default::default()
    };
    let s = open_stream(&path, MeshFormat::Ply, &options)
        .unwrap()
        .expect("a binary PLY streams");
    let mut out = Vec::new();
    let (done, reported) =
        counted(|p| apply_mesh_stream(lattices, s, &mut out, &options, p).unwrap());
    std::fs::remove_file(&path).unwrap();
    assert!(done.streamed);
    assert_eq!(done.vertices, reported);
    (out, reported)
}

#[test]
fn streamed_in_small_chunks_equals_in_memory() {
    let m = mesh();
    let lats = lattices(&m);
    let input = write_ply(&m, PlyEncoding::BinaryLittleEndian)
        .unwrap()
        .bytes;
    // 512 vertices in chunks of 100: six chunks, the last one short.
    let (small, reported) = stream(&input, &lats, 100, "small.ply");
    assert_eq!(reported, m.positions.len());
    let (whole, _) = stream(&input, &lats, DEFAULT_CHUNK, "whole.ply");
    assert_eq!(small, whole, "the chunk size does not change the file");
    assert_eq!(small.len(), input.len());

    // The same mesh in memory, as read from the same file.
    let mut in_memory = parse_ply(&input, "t.ply").unwrap();
    let (done, reported) =
        counted(|p| apply_mesh(&lats, &mut in_memory, &ApplyMeshOptions::default(), p).unwrap());
    assert!(!done.streamed);
    assert_eq!((done.vertices, reported), (512, 512));
    assert!(done.jacobian.is_none() && done.enclosed.is_none() && done.volume_kept.is_none());
    let streamed = parse_ply(&small, "s.ply").unwrap();
    assert_eq!(streamed.positions, in_memory.positions);
    assert_eq!(streamed.normals, in_memory.normals);
    assert_eq!(streamed.face_indices, m.face_indices);
    assert_ne!(
        streamed.positions, m.positions,
        "the lattices move the mesh"
    );
    // Encoded the same way, the in-memory mesh is the streamed file byte for byte.
    assert_eq!(
        write_ply(&in_memory, PlyEncoding::BinaryLittleEndian)
            .unwrap()
            .bytes,
        small
    );
    // The header and everything after the vertex records (the faces) are copied unchanged.
    let header = input
        .windows(11)
        .position(|w| w == b"end_header\n")
        .unwrap()
        + 11;
    let text = std::str::from_utf8(&input[..header]).unwrap();
    let vertex_props = text
        .split("element ")
        .find(|e| e.starts_with("vertex"))
        .unwrap();
    let record: usize = vertex_props
        .lines()
        .filter_map(|l| l.strip_prefix("property "))
        .map(|l| if l.starts_with("double") { 8 } else { 4 })
        .sum();
    assert_eq!(record, 48, "x y z nx ny nz as doubles");
    let faces = header + 512 * record;
    assert!(faces < input.len());
    assert_eq!(small[..header], input[..header]);
    assert_eq!(small[faces..], input[faces..]);
    assert_ne!(small[header..faces], input[header..faces]);
}

#[test]
fn lattices_compose_in_order() {
    let m = mesh();
    let lats = lattices(&m);
    let options = ApplyMeshOptions::default();
    let mut both = m.clone();
    let (_, reported) = counted(|p| apply_mesh(&lats, &mut both, &options, p).unwrap());
    assert_eq!(
        reported,
        m.positions.len(),
        "vertices through the whole sequence"
    );
    let mut one_by_one = m.clone();
    for l in &lats {
        apply_mesh(std::slice::from_ref(l), &mut one_by_one, &options, &|_| {}).unwrap();
    }
    assert_eq!(both.positions, one_by_one.positions);
    let seq = Sequence::new(lats.iter().map(|l| Ffd::new(l).unwrap()).collect());
    for ((p, q), n) in m.positions.iter().zip(&both.positions).zip(&both.normals) {
        let r = seq.deform(*p);
        assert!((0..3).all(|c| (r[c] - q[c]).abs() < 1e-12), "{r:?} {q:?}");
        assert!((n[0] * n[0] + n[1] * n[1] + n[2] * n[2] - 1.0).abs() < 1e-9);
    }
    for (a, b) in both.normals.iter().zip(&one_by_one.normals) {
        assert!((0..3).all(|c| (a[c] - b[c]).abs() < 1e-9), "{a:?} {b:?}");
    }
}

#[test]
fn volume_is_preserved_to_the_tolerance() {
    let m = mesh();
    let v0 = signed_volume(&m);
    let lats = lattices(&m);
    let mut plain = m.clone();
    apply_mesh(&lats, &mut plain, &ApplyMeshOptions::default(), &|_| {}).unwrap();
    assert!(
        (signed_volume(&plain) - v0).abs() > 0.01 * v0,
        "the edit changes the volume"
    );
    let mut kept = m.clone();
    let options = ApplyMeshOptions {
        preserve_volume: true,
        jacobian: true,
        ..Default::default()
    };
    let done = apply_mesh(&lats, &mut kept, &options, &|_| {}).unwrap();
    let v = signed_volume(&kept);
    assert!((v - v0).abs() <= 1e-4 * v0, "{v} vs {v0}");
    let correction = done.volume_kept.unwrap();
    assert_eq!(correction.target, v0);
    assert!((correction.before - signed_volume(&plain)).abs() < 1e-9 * v0);
    assert!((correction.after - v).abs() < 1e-9 * v0);
    assert!(correction.iterations >= 1);
    assert_ne!(correction.lattice, lats[1], "the last lattice is corrected");
    // The first lattice is kept: the correction is the last lattice's.
    let enclosed = done.enclosed.unwrap().unwrap();
    assert_eq!(enclosed.before, v0);
    assert_eq!(enclosed.after, v);
    let stats = done.jacobian.unwrap();
    assert!(stats.min < 1.0 && stats.max > 1.0 && stats.folds == 0);
    assert_eq!(kept.colors.len(), m.positions.len());
    assert!(kept.colors.iter().any(|c| c != &[1.0, 1.0, 1.0]));
    // A tighter tolerance is reached too.
    let mut tight = m.clone();
    let options = ApplyMeshOptions {
        preserve_volume: true,
        volume_tolerance: 1e-9,
        ..Default::default()
    };
    apply_mesh(&lats, &mut tight, &options, &|_| {}).unwrap();
    assert!((signed_volume(&tight) - v0).abs() <= 1e-9 * v0);
}

#[test]
fn the_report_says_when_a_mesh_encloses_no_volume() {
    let open = Mesh::from_triangles(
        vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ],
        &[[0, 1, 2], [0, 1, 3]],
    );
    let [lo, hi] = open.bounding_box().unwrap();
    let mut lat = Lattice::around_box(Basis::Bernstein, 3, lo, hi, [2, 2, 2], 0.05).unwrap();
    lat.control_points[13][2] += 0.3;
    let options = ApplyMeshOptions {
        jacobian: true,
        ..Default::default()
    };
    let mut m = open.clone();
    let done = apply_mesh(std::slice::from_ref(&lat), &mut m, &options, &|_| {}).unwrap();
    assert!(done.enclosed.unwrap().is_err());
    assert_eq!(done.jacobian.unwrap().folds, 0);

    // Volume preservation refuses it, and leaves the mesh as it was.
    let mut m = open.clone();
    let options = ApplyMeshOptions {
        preserve_volume: true,
        ..Default::default()
    };
    let e = apply_mesh(std::slice::from_ref(&lat), &mut m, &options, &|_| {}).unwrap_err();
    assert!(matches!(e, FfdError::NotClosed(_)), "{e}");
    assert!(e.to_string().contains("needs a closed mesh"), "{e}");
    assert_eq!(m, open);
}

#[test]
fn bad_requests_are_errors() {
    let m = mesh();
    let options = ApplyMeshOptions::default();
    let e = apply_mesh(&[], &mut m.clone(), &options, &|_| {}).unwrap_err();
    assert!(e.to_string().contains("no lattice"), "{e}");
    let flat = Lattice::around_box(
        Basis::Bernstein,
        2,
        [0.0; 3],
        [1.0, 1.0, 0.0],
        [2, 2, 0],
        0.0,
    )
    .unwrap();
    let e = apply_mesh(&[flat], &mut m.clone(), &options, &|_| {}).unwrap_err();
    assert!(
        e.to_string().contains("2D; a mesh needs a 3D lattice"),
        "{e}"
    );

    // No vertex inside the last lattice: the correction cannot change the volume.
    let far =
        Lattice::around_box(Basis::Bernstein, 3, [10.0; 3], [11.0; 3], [1, 1, 1], 0.0).unwrap();
    let options = ApplyMeshOptions {
        preserve_volume: true,
        ..Default::default()
    };
    let mut lats = lattices(&m);
    lats.push(far);
    let e = apply_mesh(&lats, &mut m.clone(), &options, &|_| {}).unwrap_err();
    assert!(
        matches!(&e, FfdError::VolumeNotKept { lattice: 2, .. }),
        "{e}"
    );

    // What does not stream: other formats, and the options that need the whole mesh.
    let ply = scratch("open.ply");
    std::fs::write(
        &ply,
        write_ply(&m, PlyEncoding::BinaryLittleEndian)
            .unwrap()
            .bytes,
    )
    .unwrap();
    assert!(
        open_stream(&ply, MeshFormat::Ply, &ApplyMeshOptions::default())
            .unwrap()
            .is_some()
    );
    assert!(
        open_stream(&ply, MeshFormat::Obj, &ApplyMeshOptions::default())
            .unwrap()
            .is_none()
    );
    for options in [
        ApplyMeshOptions {
            jacobian: true,
            ..Default::default()
        },
        ApplyMeshOptions {
            preserve_volume: true,
            ..Default::default()
        },
    ] {
        assert!(open_stream(&ply, MeshFormat::Ply, &options)
            .unwrap()
            .is_none());
        let s = PlyVertexStream::open(&ply).unwrap().unwrap();
        let e = apply_mesh_stream(&lattices(&m), s, &mut Vec::new(), &options, &|_| {});
        assert!(e.is_err());
    }
    let ascii = scratch("ascii.ply");
    std::fs::write(&ascii, write_ply(&m, PlyEncoding::Ascii).unwrap().bytes).unwrap();
    assert!(
        open_stream(&ascii, MeshFormat::Ply, &ApplyMeshOptions::default())
            .unwrap()
            .is_none()
    );
    let obj = scratch("t.obj");
    assert!(
        open_stream(&obj, MeshFormat::Ply, &ApplyMeshOptions::default())
            .unwrap()
            .is_none()
    );
    for p in [ply, ascii] {
        std::fs::remove_file(p).unwrap();
    }
}
