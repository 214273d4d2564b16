//! glTF 2.0 (Khronos): `.gltf` (JSON) and `.glb` (binary), the format trimesh, Blender and
//! three.js exchange. Read through the `gltf` crate, written directly.
//!
//! **Reading** takes the triangles of every mesh the default scene (else the first scene)
//! places, each node's world transform applied (positions by the 4 × 4 matrix, normals by
//! its cofactor, winding reversed where the transform mirrors); a file without scenes gives
//! every mesh untransformed. Triangle strips and fans are turned into triangles; point and
//! line primitives are skipped (a file with no triangles is an error). Per primitive:
//! `POSITION`, `NORMAL` (one per vertex, when every primitive has them), `COLOR_0` (RGB of a
//! float or normalised-integer RGB/RGBA accessor; alpha dropped; primitives without it are
//! white, glTF's default) and the indices (none: every vertex in order). Buffers come from
//! the GLB's binary chunk, `data:` URIs (base64), or files next to the `.gltf` when read
//! with [`read_mesh`](super::read_mesh). Materials, textures, texture coordinates,
//! skins, morph targets and animations are not read.
//!
//! **Writing** makes one node, one mesh, one triangle primitive (polygons fan-triangulated,
//! with a warning), and one buffer — inside the `.glb`, or base64 in the `.gltf`, so either
//! is one self-contained file: `POSITION` as f32 with its bounds, `NORMAL` when the mesh has
//! one unit normal per vertex, `COLOR_0` as f32 RGB when it has colours, indices as u32.
//! glTF stores f32 positions: coordinates beyond f32's range are an error, others are
//! rounded to the nearest f32. Colours are written and read as stored (glTF's vertex
//! colours are linear, as the renderer's are).
//!
//! ```
//! use morphkit::mesh::{encode_mesh, parse_mesh, primitives::icosphere, MeshFormat, WriteOptions};
//! let mut sphere = icosphere(1, 1.0).unwrap();
//! sphere.colors = vec![[0.25, 0.5, 1.0]; sphere.positions.len()];
//! let glb = encode_mesh(&sphere, MeshFormat::Glb, &WriteOptions::default()).unwrap();
//! let back = parse_mesh(&glb.bytes, MeshFormat::Glb, "sphere.glb").unwrap();
//! assert_eq!((back.positions.len(), back.num_faces()), (sphere.positions.len(), sphere.num_faces()));
//! assert_eq!(back.colors, sphere.colors);
//! ```

use super::error::Failure;
use super::{Encoded, Mesh, MeshError};
use crate::number_text::json_number;
use std::path::Path;

/// Parses a `.gltf` or `.glb` file's bytes; `file` names it in errors. `folder`, when given,
/// is where the buffers a `.gltf` names by relative URI are read from.
pub fn parse_gltf(bytes: &[u8], file: &str, folder: Option<&Path>) -> Result<Mesh, MeshError> {
    let err = |f: Failure| MeshError::Parse {
        file: file.to_string(),
        at: f.at,
        message: f.message,
    };
    let gltf = gltf::Gltf::from_slice(bytes)
        .map_err(|e| err(Failure::file(format!("not a valid glTF 2.0 file: {e}"))))?;
    let buffers = load_buffers(&gltf, folder).map_err(|m| err(Failure::file(m)))?;
    let mut out = Collected::default();
    let doc = &gltf.document;
    match doc.default_scene().or_else(|| doc.scenes().next()) {
        Some(scene) => {
            for node in scene.nodes() {
                visit(&node, IDENTITY4, &buffers, &mut out).map_err(|m| err(Failure::file(m)))?;
            }
        }
        None => {
            for mesh in doc.meshes() {
                add_mesh(&mesh, IDENTITY4, &buffers, &mut out)
                    .map_err(|m| err(Failure::file(m)))?;
            }
        }
    }
    if out.triangles.is_empty() {
        return Err(err(Failure::file(
            "no triangles: the file's scene places no mesh with triangle primitives",
        )));
    }
    let n = out.positions.len();
    let mut mesh = Mesh::from_triangles(out.positions, &out.triangles);
    if out.any_colors {
        mesh.colors = out.colors;
    }
    if out.all_normals && out.normals.len() == n {
        mesh.normals = out.normals;
        mesh.normal_vertex = (0..n as u32).collect();
    }
    mesh.validate()?;
    Ok(mesh)
}

/// A 4 × 4 matrix, column-major (glTF's order): `m[column][row]`.
type Mat4 = [[f64; 4]; 4];

const IDENTITY4: Mat4 = [
    [1.0, 0.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, 0.0],
    [0.0, 0.0, 1.0, 0.0],
    [0.0, 0.0, 0.0, 1.0],
];

fn mul4(a: &Mat4, b: &Mat4) -> Mat4 {
    std::array::from_fn(|c| std::array::from_fn(|r| (0..4).map(|k| a[k][r] * b[c][k]).sum()))
}

/// What the primitives read so far add up to.
#[derive(Default)]
struct Collected {
    positions: Vec<[f64; 3]>,
    normals: Vec<[f64; 3]>,
    colors: Vec<[f32; 3]>,
    triangles: Vec<[u32; 3]>,
    any_colors: bool,
    all_normals: bool,
    primitives: usize,
}

/// The buffers' bytes, in the document's order.
fn load_buffers(gltf: &gltf::Gltf, folder: Option<&Path>) -> Result<Vec<Vec<u8>>, String> {
    gltf.document
        .buffers()
        .map(|b| {
            let data = match b.source() {
                gltf::buffer::Source::Bin => gltf
                    .blob
                    .clone()
                    .ok_or("buffer 0 is the binary chunk, but the file has none")?,
                gltf::buffer::Source::Uri(uri) => {
                    if let Some(rest) = uri.strip_prefix("data:") {
                        let (_, data) = rest
                            .split_once(";base64,")
                            .ok_or_else(|| format!("buffer {}: a data URI that is not base64", b.index()))?;
                        base64_decode(data)
                            .ok_or_else(|| format!("buffer {}: invalid base64 data", b.index()))?
                    } else {
                        let folder = folder.ok_or_else(|| {
                            format!("buffer {} is the external file '{uri}', which only a file read from disk can name", b.index())
                        })?;
                        let path = folder.join(percent_decode(uri));
                        std::fs::read(&path).map_err(|e| {
                            format!("buffer {}: cannot read '{}': {e}", b.index(), path.display())
                        })?
                    }
                }
            };
            if data.len() < b.length() {
                return Err(format!(
                    "buffer {} holds {} bytes, but the file says {}",
                    b.index(),
                    data.len(),
                    b.length()
                ));
            }
            Ok(data)
        })
        .collect()
}

fn visit(
    node: &gltf::Node,
    parent: Mat4,
    buffers: &[Vec<u8>],
    out: &mut Collected,
) -> Result<(), String> {
    let local = node.transform().matrix().map(|c| c.map(f64::from));
    let world = mul4(&parent, &local);
    if let Some(mesh) = node.mesh() {
        add_mesh(&mesh, world, buffers, out)?;
    }
    for child in node.children() {
        visit(&child, world, buffers, out)?;
    }
    Ok(())
}

fn add_mesh(
    mesh: &gltf::Mesh,
    m: Mat4,
    buffers: &[Vec<u8>],
    out: &mut Collected,
) -> Result<(), String> {
    use gltf::mesh::Mode;
    let linear: [[f64; 3]; 3] = std::array::from_fn(|r| std::array::from_fn(|c| m[c][r]));
    let cof = cofactor(&linear);
    let det: f64 = (0..3).map(|c| linear[0][c] * cof[0][c]).sum();
    for (p, primitive) in mesh.primitives().enumerate() {
        let name = format!("mesh {} primitive {p}", mesh.index());
        let mode = primitive.mode();
        if !matches!(
            mode,
            Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
        ) {
            continue;
        }
        let reader = primitive.reader(|b| buffers.get(b.index()).map(|v| &v[..]));
        let positions: Vec<[f32; 3]> = reader
            .read_positions()
            .ok_or_else(|| format!("{name}: no POSITION attribute"))?
            .collect();
        let n = positions.len();
        let first = out.positions.len();
        if first + n > u32::MAX as usize {
            return Err("more than 2³² − 1 vertices".into());
        }
        for q in &positions {
            let q = q.map(f64::from);
            let p = std::array::from_fn(|r| (0..3).map(|c| m[c][r] * q[c]).sum::<f64>() + m[3][r]);
            if !p.iter().all(|v: &f64| v.is_finite()) {
                return Err(format!("{name}: a position is not finite"));
            }
            out.positions.push(p);
        }
        let normals: Option<Vec<[f32; 3]>> = reader.read_normals().map(|r| r.collect());
        out.all_normals = (out.primitives == 0 || out.all_normals) && normals.is_some();
        if let Some(normals) = normals.filter(|v| v.len() == n) {
            for v in normals {
                let v = v.map(f64::from);
                let t: [f64; 3] = std::array::from_fn(|r| (0..3).map(|c| cof[r][c] * v[c]).sum());
                let len = (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt();
                out.normals.push(if len > 0.0 && len.is_finite() {
                    t.map(|c| c / len)
                } else {
                    [0.0; 3]
                });
            }
        } else {
            out.all_normals = false;
        }
        let colors: Option<Vec<[f32; 3]>> =
            reader.read_colors(0).map(|c| c.into_rgb_f32().collect());
        // Earlier vertices without colours are white.
        out.colors.resize(first, [1.0; 3]);
        match colors.filter(|c| c.len() == n) {
            Some(c) => {
                out.any_colors = true;
                out.colors.extend(c);
            }
            None => out.colors.resize(first + n, [1.0; 3]),
        }
        let indices: Vec<u32> = match reader.read_indices() {
            Some(i) => i.into_u32().collect(),
            None => (0..n as u32).collect(),
        };
        if let Some(&bad) = indices.iter().find(|&&i| i as usize >= n) {
            return Err(format!(
                "{name}: index {bad} is out of range ({n} vertices)"
            ));
        }
        let base = first as u32;
        let mut push = |t: [u32; 3]| {
            if t[0] != t[1] && t[1] != t[2] && t[0] != t[2] {
                let t = t.map(|i| i + base);
                out.triangles
                    .push(if det < 0.0 { [t[0], t[2], t[1]] } else { t });
            }
        };
        match mode {
            Mode::Triangles => indices
                .chunks_exact(3)
                .for_each(|c| push([c[0], c[1], c[2]])),
            Mode::TriangleStrip => {
                for k in 2..indices.len() {
                    let (a, b, c) = (indices[k - 2], indices[k - 1], indices[k]);
                    push(if k % 2 == 0 { [a, b, c] } else { [b, a, c] });
                }
            }
            _ => {
                for k in 2..indices.len() {
                    push([indices[0], indices[k - 1], indices[k]]);
                }
            }
        }
        out.primitives += 1;
    }
    Ok(())
}

/// The cofactor matrix of `a` (det(a) · a⁻ᵀ): how normals transform under `a`.
fn cofactor(a: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    std::array::from_fn(|r| {
        std::array::from_fn(|c| {
            let (r1, r2) = ((r + 1) % 3, (r + 2) % 3);
            let (c1, c2) = ((c + 1) % 3, (c + 2) % 3);
            a[r1][c1] * a[r2][c2] - a[r1][c2] * a[r2][c1]
        })
    })
}

/// Encodes `mesh` as a `.glb` (`binary`) or a `.gltf` with its buffer embedded (see the
/// module docs).
pub fn write_gltf(mesh: &Mesh, binary: bool) -> Result<Encoded, MeshError> {
    mesh.validate()?;
    let mut warnings = Vec::new();
    let triangles: Vec<[u32; 3]> = mesh.triangles().collect();
    if mesh.faces().any(|f| f.len() != 3) {
        warnings.push(format!(
            "polygons fan-triangulated: glTF holds triangles ({} faces → {} triangles)",
            mesh.num_faces(),
            triangles.len()
        ));
    }
    let mut bin: Vec<u8> = Vec::new();
    let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    for (i, p) in mesh.positions.iter().enumerate() {
        for c in 0..3 {
            let v = p[c] as f32;
            if !v.is_finite() {
                return Err(MeshError::Invalid(format!(
                    "vertex {i}: coordinate {} does not fit glTF's f32 positions (±3.4e38)",
                    p[c]
                )));
            }
            lo[c] = lo[c].min(v);
            hi[c] = hi[c].max(v);
            bin.extend_from_slice(&v.to_le_bytes());
        }
    }
    let n = mesh.positions.len();
    let mut views = vec![(0usize, bin.len(), Some(34962))];
    let mut accessors = vec![format!(
        "{{\"bufferView\": 0, \"componentType\": 5126, \"count\": {n}, \"type\": \"VEC3\", \"min\": [{}], \"max\": [{}]}}",
        join(&lo),
        join(&hi)
    )];
    let mut attributes = vec!["\"POSITION\": 0".to_string()];
    let mut add_vec3 =
        |bin: &mut Vec<u8>, name: &str, values: &mut dyn Iterator<Item = [f32; 3]>| {
            let start = bin.len();
            for v in values {
                for c in v {
                    bin.extend_from_slice(&c.to_le_bytes());
                }
            }
            views.push((start, bin.len() - start, Some(34962)));
            accessors.push(format!(
            "{{\"bufferView\": {}, \"componentType\": 5126, \"count\": {n}, \"type\": \"VEC3\"}}",
            views.len() - 1
        ));
            attributes.push(format!("\"{name}\": {}", accessors.len() - 1));
        };
    if mesh.has_per_vertex_normals() {
        let unit = |v: &[f64; 3]| {
            let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            if l > 0.0 && l.is_finite() {
                v.map(|c| (c / l) as f32)
            } else {
                [0.0, 0.0, 1.0]
            }
        };
        add_vec3(&mut bin, "NORMAL", &mut mesh.normals.iter().map(unit));
    } else if !mesh.normals.is_empty() {
        warnings.push(
            "normals dropped: glTF holds one normal per vertex and this mesh's are per corner"
                .into(),
        );
    }
    if mesh.colors.len() == n && n > 0 {
        add_vec3(
            &mut bin,
            "COLOR_0",
            &mut mesh.colors.iter().map(|c| c.map(|v| v.clamp(0.0, 1.0))),
        );
    }
    let start = bin.len();
    for t in &triangles {
        for i in t {
            bin.extend_from_slice(&i.to_le_bytes());
        }
    }
    views.push((start, bin.len() - start, Some(34963)));
    accessors.push(format!(
        "{{\"bufferView\": {}, \"componentType\": 5125, \"count\": {}, \"type\": \"SCALAR\"}}",
        views.len() - 1,
        3 * triangles.len()
    ));
    let indices = accessors.len() - 1;
    let uri = if binary {
        String::new()
    } else {
        format!(
            ", \"uri\": \"data:application/octet-stream;base64,{}\"",
            base64_encode(&bin)
        )
    };
    let views: Vec<String> = views
        .iter()
        .map(|&(offset, length, target)| {
            format!(
                "{{\"buffer\": 0, \"byteOffset\": {offset}, \"byteLength\": {length}{}}}",
                target.map_or(String::new(), |t| format!(", \"target\": {t}"))
            )
        })
        .collect();
    let json = format!(
        "{{\"asset\": {{\"version\": \"2.0\", \"generator\": \"morphkit\"}},\n \"scene\": 0, \"scenes\": [{{\"nodes\": [0]}}], \"nodes\": [{{\"mesh\": 0}}],\n \"meshes\": [{{\"primitives\": [{{\"attributes\": {{{}}}, \"indices\": {indices}, \"mode\": 4}}]}}],\n \"accessors\": [\n  {}],\n \"bufferViews\": [\n  {}],\n \"buffers\": [{{\"byteLength\": {}{uri}}}]}}\n",
        attributes.join(", "),
        accessors.join(",\n  "),
        views.join(",\n  "),
        bin.len()
    );
    let bytes = if binary {
        glb(json.into_bytes(), bin)
    } else {
        json.into_bytes()
    };
    Ok(Encoded { bytes, warnings })
}

fn join(v: &[f32; 3]) -> String {
    v.iter()
        .map(|&x| json_number(f64::from(x)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The GLB container: a 12-byte header, the JSON chunk (padded with spaces) and the binary
/// chunk (padded with zeros), each 4-byte aligned.
fn glb(mut json: Vec<u8>, mut bin: Vec<u8>) -> Vec<u8> {
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin);
    out
}

const BASE64: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

fn base64_encode(data: &[u8]) -> String {
    let mut s = String::with_capacity(data.len().div_ceil(3) * 4);
    for chunk in data.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let v = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= chunk.len() {
                s.push(BASE64[(v >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

fn base64_decode(text: &str) -> Option<Vec<u8>> {
    let mut out = Vec::with_capacity(text.len() / 4 * 3);
    let (mut acc, mut bits) = (0u32, 0);
    for c in text.bytes().filter(|c| !c.is_ascii_whitespace()) {
        if c == b'=' {
            break;
        }
        let v = BASE64.iter().position(|&b| b == c)? as u32;
        acc = (acc << 6) | v;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    Some(out)
}

/// `%XX` escapes of a relative URI decoded (file names with spaces).
fn percent_decode(uri: &str) -> String {
    let b = uri.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' && i + 2 < b.len() {
            if let Ok(v) = u8::from_str_radix(&uri[i + 1..i + 3], 16) {
                out.push(v);
                i += 3;
                continue;
            }
        }
        out.push(b[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::primitives::{cuboid, icosphere};

    #[test]
    fn base64_round_trips() {
        for n in 0..10 {
            let data: Vec<u8> = (0..n).map(|i| (i * 37 + 5) as u8).collect();
            assert_eq!(base64_decode(&base64_encode(&data)).unwrap(), data);
        }
        assert_eq!(base64_encode(b"Man"), "TWFu");
        assert_eq!(base64_encode(b"Ma"), "TWE=");
        assert_eq!(percent_decode("a%20b.bin"), "a b.bin");
    }

    #[test]
    fn both_containers_round_trip_positions_normals_colours() {
        let mut m = icosphere(2, 1.5).unwrap();
        for p in &mut m.positions {
            *p = p.map(|c| c as f32 as f64);
        }
        crate::mesh::vertex_normals::set_vertex_normals(&mut m);
        m.colors = (0..m.positions.len())
            .map(|i| [(i % 256) as f32 / 255.0, 0.5, 1.0])
            .collect();
        for binary in [true, false] {
            let e = write_gltf(&m, binary).unwrap();
            assert!(e.warnings.is_empty(), "{:?}", e.warnings);
            let back = parse_gltf(&e.bytes, "x", None).unwrap();
            assert_eq!(back.positions, m.positions);
            assert_eq!(back.face_indices, m.face_indices);
            assert_eq!(back.colors, m.colors);
            assert!(back.has_per_vertex_normals());
            for (a, b) in back.normals.iter().zip(&m.normals) {
                let l = (b[0] * b[0] + b[1] * b[1] + b[2] * b[2]).sqrt();
                assert!((0..3).all(|c| (a[c] - b[c] / l).abs() < 1e-6));
            }
        }
    }

    #[test]
    fn polygons_are_triangulated_and_bad_files_are_errors() {
        let cube = cuboid([0.0; 3], [1.0, 2.0, 3.0]).unwrap();
        let e = write_gltf(&cube, true).unwrap();
        assert!(e.warnings[0].contains("fan-triangulated"));
        let back = parse_gltf(&e.bytes, "c.glb", None).unwrap();
        assert_eq!(back.num_faces(), 12);
        assert!((crate::mesh::volume::signed_volume(&back) - 6.0).abs() < 1e-12);
        let mut far = cube.clone();
        far.positions[0][0] = 1e39;
        assert!(write_gltf(&far, true)
            .unwrap_err()
            .to_string()
            .contains("f32"));
        let msg = |bytes: &[u8]| parse_gltf(bytes, "b.gltf", None).unwrap_err().to_string();
        assert!(msg(b"not json").starts_with("b.gltf: not a valid glTF 2.0 file"));
        let external =
            r#"{"asset": {"version": "2.0"}, "buffers": [{"byteLength": 4, "uri": "x.bin"}]}"#;
        assert!(msg(external.as_bytes()).contains("external file 'x.bin'"));
        let empty = r#"{"asset": {"version": "2.0"}}"#;
        assert!(msg(empty.as_bytes()).contains("no triangles"));
    }

    #[test]
    fn node_transforms_apply_and_mirrors_keep_faces_outward() {
        let cube = cuboid([0.0; 3], [1.0; 3]).unwrap();
        let text = String::from_utf8(write_gltf(&cube, false).unwrap().bytes).unwrap();
        // Move the node by (10, 0, 0) and mirror it in x.
        let moved = text.replace(
            "\"nodes\": [{\"mesh\": 0}]",
            "\"nodes\": [{\"mesh\": 0, \"matrix\": [-1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 10, 0, 0, 1]}]",
        );
        let back = parse_gltf(moved.as_bytes(), "m.gltf", None).unwrap();
        let [lo, hi] = back.bounding_box().unwrap();
        assert_eq!((lo[0], hi[0]), (9.0, 10.0));
        assert!((crate::mesh::volume::signed_volume(&back) - 1.0).abs() < 1e-12);
    }
}
