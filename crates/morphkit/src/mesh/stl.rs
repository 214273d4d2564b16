//! STL, ASCII and binary.
//!
//! Binary: an 80-byte header, a little-endian `u32` triangle count n, then n records of
//! 50 bytes (normal, three vertices as f32, a 16-bit attribute). A file is taken as binary
//! exactly when its size is 84 + 50·n — binary files often start with "solid" too, so the
//! first word decides nothing; otherwise a file starting with `solid` is read as ASCII
//! (`solid name`, `facet normal …`, `outer loop`, `vertex x y z` ×3, `endloop`,
//! `endfacet`, …, `endsolid`; several solids in one file are read one after another).
//!
//! STL has no shared vertices: corners are welded by exact position (a hash map on the
//! coordinates' bits, −0 and +0 the same), so the mesh is indexed; O(n) expected. The
//! stored facet normals are not read (they are recomputed on writing, from the corners'
//! order, and often wrong in files). The header or solid name and non-zero attribute words
//! are kept for writing back.
//!
//! Writing: binary by default, ASCII on request or when the source was ASCII; polygons are
//! fan-triangulated; each facet's normal is the normalised cross product of its edges
//! ((0, 0, 0) for a degenerate one). Binary STL stores f32: positions that f32 cannot hold
//! exactly are rounded, with a warning, and positions beyond f32's range (which would be
//! written as ±∞) are refused; colours and vertex normals are dropped, with a warning.
//!
//! Failures: a binary file whose size does not match its count, an ASCII file with a wrong
//! keyword, a non-number or a facet with fewer than 3 vertices (with the line), NaN or ∞.
//!
//! ```
//! use morphkit::mesh::stl::{parse_stl, write_stl};
//! let text = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n\
//! endloop\nendfacet\nfacet normal 0 0 1\nouter loop\nvertex 1 0 0\nvertex 1 1 0\nvertex 0 1 0\n\
//! endloop\nendfacet\nendsolid t\n";
//! let mesh = parse_stl(text.as_bytes(), "t.stl").unwrap();
//! assert_eq!((mesh.positions.len(), mesh.num_faces()), (4, 2)); // welded
//! let binary = write_stl(&mesh, false).unwrap();
//! assert_eq!(binary.bytes.len(), 84 + 2 * 50);
//! ```

use super::error::{Failure, Parsed};
use super::{Encoded, Extras, Mesh, MeshError};
use crate::number_text::{lines, parse_f64, push_f64, show, shown_number, tokens};
use std::collections::HashMap;

/// What an STL file held beyond the public fields.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct StlExtras {
    /// The file was ASCII.
    pub ascii: bool,
    /// ASCII: the first solid's name; binary: the 80-byte header.
    header: Vec<u8>,
    /// Binary: the attribute word of each triangle, when any is non-zero.
    attributes: Vec<u16>,
    face_count: usize,
}

impl StlExtras {
    pub(crate) fn kept_data(&self) -> Vec<String> {
        let mut kept = Vec::new();
        if self.attributes.iter().any(|&a| a != 0) {
            kept.push("triangle attribute words".to_string());
        }
        kept
    }
}

/// Parses STL bytes (ASCII or binary, detected by size); `file` names the file in errors.
pub fn parse_stl(bytes: &[u8], file: &str) -> Result<Mesh, MeshError> {
    parse(bytes).map_err(|f| f.in_file(file))
}

/// Welds corners by exact position.
struct Welder {
    map: HashMap<[u64; 3], u32>,
    mesh: Mesh,
}

impl Welder {
    fn with_capacity(n: usize) -> Self {
        Welder {
            map: HashMap::with_capacity(n),
            mesh: Mesh::default(),
        }
    }

    fn vertex(&mut self, p: [f64; 3]) -> u32 {
        let key = p.map(|c| (c + 0.0).to_bits()); // -0 + 0 = +0
        let positions = &mut self.mesh.positions;
        *self.map.entry(key).or_insert_with(|| {
            positions.push(p);
            (positions.len() - 1) as u32
        })
    }

    fn end_face(&mut self) -> Result<(), String> {
        let end = u32::try_from(self.mesh.face_indices.len())
            .map_err(|_| "more than 2^32 - 1 corners".to_string())?;
        self.mesh.face_offsets.push(end);
        Ok(())
    }
}

fn parse(bytes: &[u8]) -> Parsed<Mesh> {
    let start = bytes
        .iter()
        .position(|b| !b.is_ascii_whitespace())
        .unwrap_or(bytes.len());
    let solid = bytes[start..].starts_with(b"solid");
    if bytes.len() >= 84 {
        let n = u32::from_le_bytes(bytes[80..84].try_into().unwrap()) as u64;
        if 84 + 50 * n == bytes.len() as u64 {
            // An ASCII file whose size happens to fit the rule still reads as ASCII.
            return parse_binary(bytes, n as usize).or_else(|e| {
                if solid {
                    parse_ascii(bytes).map_err(|_| e)
                } else {
                    Err(e)
                }
            });
        }
    }
    if solid {
        return parse_ascii(bytes);
    }
    if bytes.len() < 84 {
        return Err(Failure::file(format!(
            "{} bytes, not 'solid …'; expected an ASCII STL or a binary one of at least 84 bytes",
            bytes.len()
        )));
    }
    let n = u32::from_le_bytes(bytes[80..84].try_into().unwrap()) as u64;
    Err(Failure::byte(
        80,
        format!(
            "binary STL header says {n} triangles, {} bytes, but the file has {} bytes",
            84 + 50 * n,
            bytes.len()
        ),
    ))
}

fn parse_binary(bytes: &[u8], n: usize) -> Parsed<Mesh> {
    let mut w = Welder::with_capacity(n / 2 + 3);
    w.mesh.face_indices.reserve(3 * n);
    w.mesh.face_offsets.reserve(n);
    let mut attributes = Vec::new();
    let mut has_attributes = false;
    for (t, record) in bytes[84..].chunks_exact(50).enumerate() {
        for k in 0..3 {
            let mut p = [0.0; 3];
            for (a, c) in p.iter_mut().enumerate() {
                let o = 12 + 12 * k + 4 * a;
                *c = f32::from_le_bytes(record[o..o + 4].try_into().unwrap()) as f64;
            }
            if !p.iter().all(|c| c.is_finite()) {
                return Err(Failure::byte(
                    84 + 50 * t + 12 + 12 * k,
                    format!("triangle {t}: vertex {k} is {p:?}; expected finite coordinates"),
                ));
            }
            let v = w.vertex(p);
            w.mesh.face_indices.push(v);
        }
        w.end_face().map_err(|m| Failure::byte(84 + 50 * t, m))?;
        let attr = u16::from_le_bytes([record[48], record[49]]);
        if attr != 0 && !has_attributes {
            has_attributes = true;
            attributes.resize(t, 0);
        }
        if has_attributes {
            attributes.push(attr);
        }
    }
    let mut mesh = w.mesh;
    mesh.extras = Extras::Stl(Box::new(StlExtras {
        ascii: false,
        header: bytes[..80].to_vec(),
        attributes,
        face_count: n,
    }));
    Ok(mesh)
}

fn parse_ascii(bytes: &[u8]) -> Parsed<Mesh> {
    #[derive(PartialEq, Clone, Copy, Debug)]
    enum State {
        Outside,
        InSolid,
        InFacet,
        InLoop,
        EndLoop,
    }
    let mut w = Welder::with_capacity(bytes.len() / 100);
    let mut state = State::Outside;
    let mut name: Option<Vec<u8>> = None;
    let mut corners = 0usize;
    let mut facet = 0usize;
    let mut last_line = 0;
    for (number, line) in lines(bytes) {
        last_line = number;
        let mut toks = tokens(line);
        let Some(keyword) = toks.next() else { continue };
        let err = |m: String| Failure::line(number, format!("facet {facet}: {m}"));
        let unexpected = |expected: &str| {
            Failure::line(
                number,
                format!("'{}' in facet {facet}; expected {expected}", show(keyword)),
            )
        };
        state = match (state, keyword) {
            (State::Outside, b"solid") => {
                if name.is_none() {
                    let rest = line.trim_ascii();
                    name = Some(rest[5..].trim_ascii().to_vec());
                }
                State::InSolid
            }
            (State::Outside, _) => return Err(unexpected("'solid'")),
            (State::InSolid, b"facet") => {
                if toks.next() != Some(b"normal") {
                    return Err(err("expected 'facet normal nx ny nz'".into()));
                }
                State::InFacet
            }
            (State::InSolid, b"endsolid") => State::Outside,
            (State::InSolid, _) => return Err(unexpected("'facet normal' or 'endsolid'")),
            (State::InFacet, b"outer") => {
                corners = 0;
                State::InLoop
            }
            (State::InFacet, _) => return Err(unexpected("'outer loop'")),
            (State::InLoop, b"vertex") => {
                let mut p = [0.0; 3];
                for c in p.iter_mut() {
                    let t = toks
                        .next()
                        .ok_or_else(|| err("expected 'vertex x y z'".into()))?;
                    *c = parse_f64(t).ok_or_else(|| {
                        err(format!(
                            "'{}' is not a finite number; expected 'vertex x y z'",
                            show(t)
                        ))
                    })?;
                }
                if toks.next().is_some() {
                    return Err(err(
                        "more than three coordinates; expected 'vertex x y z'".into()
                    ));
                }
                let v = w.vertex(p);
                w.mesh.face_indices.push(v);
                corners += 1;
                State::InLoop
            }
            (State::InLoop, b"endloop") => {
                if corners < 3 {
                    return Err(err(format!("{corners} vertices; expected at least 3")));
                }
                w.end_face().map_err(|m| Failure::line(number, m))?;
                facet += 1;
                State::EndLoop
            }
            (State::InLoop, _) => return Err(unexpected("'vertex x y z' or 'endloop'")),
            (State::EndLoop, b"endfacet") => State::InSolid,
            (State::EndLoop, _) => return Err(unexpected("'endfacet'")),
        };
    }
    if state != State::Outside {
        return Err(Failure::line(
            last_line,
            format!("the file ends inside facet {facet} or its solid; expected 'endfacet' and 'endsolid'"),
        ));
    }
    let mut mesh = w.mesh;
    mesh.extras = Extras::Stl(Box::new(StlExtras {
        ascii: true,
        header: name.unwrap_or_default(),
        attributes: Vec::new(),
        face_count: facet,
    }));
    Ok(mesh)
}

fn facet_normal(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> [f64; 3] {
    let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    let n = [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ];
    let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    if len > 0.0 && len.is_finite() {
        n.map(|x| x / len)
    } else {
        [0.0; 3]
    }
}

/// Writes a mesh as STL, ASCII or binary. See the module docs for what is kept.
pub fn write_stl(mesh: &Mesh, ascii: bool) -> Result<Encoded, MeshError> {
    mesh.validate()?;
    let mut warnings = Vec::new();
    if !mesh.colors.is_empty() {
        warnings.push("colours dropped: STL has none".to_string());
    }
    if !mesh.normals.is_empty() {
        warnings.push(
            "vertex normals dropped: STL stores one normal per facet (recomputed from the corners)"
                .to_string(),
        );
    }
    let polygons = mesh.faces().filter(|f| f.len() > 3).count();
    if polygons > 0 {
        warnings.push(format!(
            "{polygons} polygons with more than 3 corners triangulated (fan): STL holds triangles only"
        ));
    }
    let source = match &mesh.extras {
        Extras::Stl(e) => Some(e.as_ref()),
        _ => None,
    };
    let n = mesh.num_triangles();
    let p = &mesh.positions;
    let bytes = if ascii {
        let name = source
            .filter(|s| s.ascii)
            .map_or("morphkit".to_string(), |s| {
                String::from_utf8_lossy(&s.header).into_owned()
            });
        let mut out = String::with_capacity(200 * n + 40);
        out.push_str("solid ");
        out.push_str(&name);
        out.push('\n');
        for [a, b, c] in mesh.triangles() {
            let (a, b, c) = (p[a as usize], p[b as usize], p[c as usize]);
            out.push_str("  facet normal");
            for x in facet_normal(a, b, c) {
                out.push(' ');
                push_f64(&mut out, x);
            }
            out.push_str("\n    outer loop\n");
            for q in [a, b, c] {
                out.push_str("      vertex");
                for x in q {
                    out.push(' ');
                    push_f64(&mut out, x);
                }
                out.push('\n');
            }
            out.push_str("    endloop\n  endfacet\n");
        }
        out.push_str("endsolid ");
        out.push_str(&name);
        out.push('\n');
        out.into_bytes()
    } else {
        if n > u32::MAX as usize {
            return Err(MeshError::Invalid(format!(
                "{n} triangles; binary STL holds at most 2^32 - 1"
            )));
        }
        // f32 cannot hold them: written, they would read back as ±∞, which no reader takes.
        if let Some((i, x)) = p.iter().enumerate().find_map(|(i, q)| {
            q.iter()
                .find(|&&x| (x as f32).is_infinite())
                .map(|&x| (i, x))
        }) {
            return Err(MeshError::Invalid(format!(
                "vertex {i}: coordinate {} does not fit binary STL, which stores f32 (at most ±3.4e38); expected smaller coordinates, or write ASCII STL, PLY, OBJ or OFF",
                shown_number(x)
            )));
        }
        let mut out = Vec::with_capacity(84 + 50 * n);
        match source.filter(|s| !s.ascii && s.header.len() == 80) {
            Some(s) => out.extend_from_slice(&s.header),
            None => {
                out.extend_from_slice(b"binary STL written by morphkit");
                out.resize(80, b' ');
            }
        }
        out.extend_from_slice(&(n as u32).to_le_bytes());
        let attributes = source
            .filter(|s| !s.ascii && s.face_count == mesh.num_faces() && polygons == 0)
            .map_or(&[][..], |s| &s.attributes[..]);
        let rounded = p
            .iter()
            .flatten()
            .filter(|&&x| x as f32 as f64 != x)
            .count();
        for (t, [a, b, c]) in mesh.triangles().enumerate() {
            let (a, b, c) = (p[a as usize], p[b as usize], p[c as usize]);
            for x in facet_normal(a, b, c) {
                out.extend_from_slice(&(x as f32).to_le_bytes());
            }
            for q in [a, b, c] {
                for x in q {
                    out.extend_from_slice(&(x as f32).to_le_bytes());
                }
            }
            out.extend_from_slice(&attributes.get(t).copied().unwrap_or(0).to_le_bytes());
        }
        if rounded > 0 {
            warnings.push(format!(
                "{rounded} coordinates rounded to single precision: binary STL stores f32"
            ));
        }
        out
    };
    Ok(Encoded { bytes, warnings })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::tetra;

    /// The triangles as coordinates (welding renumbers the vertices).
    fn corners(m: &Mesh) -> Vec<[[f64; 3]; 3]> {
        m.triangles()
            .map(|t| t.map(|v| m.positions[v as usize]))
            .collect()
    }

    #[test]
    fn binary_starting_with_solid_is_binary() {
        let mut bytes = write_stl(&tetra(), false).unwrap().bytes;
        bytes[..5].copy_from_slice(b"solid");
        let m = parse_stl(&bytes, "b.stl").unwrap();
        assert_eq!(m.positions.len(), 4);
        assert_eq!(corners(&m), corners(&tetra()));
        // Written back, the header (with its "solid") is kept.
        assert_eq!(write_stl(&m, false).unwrap().bytes, bytes);
    }

    #[test]
    fn ascii_round_trip_and_normals() {
        let out = write_stl(&tetra(), true).unwrap();
        let text = String::from_utf8(out.bytes.clone()).unwrap();
        assert!(
            text.starts_with("solid morphkit\n  facet normal 0 0 -1\n"),
            "{text}"
        );
        let m = parse_stl(&out.bytes, "a.stl").unwrap();
        assert_eq!(corners(&m), corners(&tetra()));
        assert_eq!(write_stl(&m, true).unwrap().bytes, out.bytes);
    }

    #[test]
    fn welds_negative_zero_and_keeps_attributes() {
        let mut bytes = write_stl(&tetra(), false).unwrap().bytes;
        // Make the first corner of triangle 1 a -0.0 x coordinate, and set an attribute.
        let o = 84 + 50 + 12;
        bytes[o..o + 4].copy_from_slice(&(-0.0f32).to_le_bytes());
        bytes[84 + 48] = 7;
        let m = parse_stl(&bytes, "w.stl").unwrap();
        assert_eq!(m.positions.len(), 4);
        let back = write_stl(&m, false).unwrap().bytes;
        assert_eq!(back[84 + 48], 7);
    }

    #[test]
    fn errors() {
        let e = |b: &[u8]| parse_stl(b, "e.stl").unwrap_err().to_string();
        let mut bytes = write_stl(&tetra(), false).unwrap().bytes;
        bytes.pop();
        assert_eq!(
            e(&bytes),
            "e.stl: byte 80: binary STL header says 4 triangles, 284 bytes, but the file has 283 bytes"
        );
        assert!(e(b"hello").contains("expected an ASCII STL"));
        assert!(
            e(b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 x 0\n")
                .starts_with("e.stl:5: facet 0: 'x' is not a finite number")
        );
        assert!(e(
            b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\n"
        )
        .contains("e.stl:6: facet 0: 2 vertices"));
        assert!(e(b"solid x\nfacet normal 0 0 1\nouter loop\n").contains("ends inside facet 0"));
        assert!(e(b"solid x\nfacet normal 0 0 1\nloop\n")
            .starts_with("e.stl:3: 'loop' in facet 0; expected 'outer loop'"));
        let mut nan = write_stl(&tetra(), false).unwrap().bytes;
        nan[84 + 50 * 2 + 12..84 + 50 * 2 + 16].copy_from_slice(&f32::NAN.to_le_bytes());
        assert!(
            e(&nan).starts_with("e.stl: byte 196: triangle 2: vertex 0"),
            "{}",
            e(&nan)
        );
    }

    #[test]
    fn warns_about_rounding() {
        let mut m = tetra();
        m.positions[1][0] = 0.1;
        let out = write_stl(&m, false).unwrap();
        assert!(out
            .warnings
            .iter()
            .any(|w| w.contains("1 coordinates rounded")));
    }
}
