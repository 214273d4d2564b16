//! Wavefront OBJ, read and written so that a file read and written back keeps everything.
//!
//! Understood statements:
//! - `v x y z`, `v x y z w` (the `w` is kept for writing back), `v x y z r g b` (colours in
//!   [0, 1] → [`Mesh::colors`]);
//! - `vn x y z` → [`Mesh::normals`]; each normal belongs to the vertex of the first corner
//!   that references it ([`Mesh::normal_vertex`]);
//! - `vt …` → counted (texture coordinates are kept verbatim; corners keep their `vt`
//!   index);
//! - `f` with any number (≥ 3) of corners `v`, `v/vt`, `v//vn` or `v/vt/vn`; 1-based or
//!   negative (relative: −1 is the last one defined so far) indices;
//! - a `\` at the end of a line continues it on the next.
//!
//! Everything else — comments, blank lines, `vt`, `o`, `g`, `s`, `usemtl`, `mtllib`, `l`,
//! `p`, unknown statements — is kept verbatim with its position among the `v`/`vn`/`f`
//! statements and written back in place. Written back, a file differs from its source only
//! in number formatting (shortest round-trip form), negative indices (written 1-based),
//! comments after data on a `v`/`vn`/`f` line (dropped) and line endings (`\n`); a file in
//! that form is written back byte for byte.
//!
//! A mesh from another format (or one whose counts or face sizes changed since it was
//! read) is written as plain `v` (with colours), `vn` and `f v//vn` lines: corner normals
//! then come from [`Mesh::normal_vertex`], the first normal of each vertex.
//!
//! Reading is one pass over the lines, O(file size); the whole file is in memory.
//! Failures: a non-number or non-finite value, a wrong value count, an index of 0 or out of
//! range, a face with fewer than 3 corners — each reported with its line and the
//! element's number (0-based: "vertex 0" is the first `v`).
//!
//! ```
//! use morphkit::mesh::obj::{parse_obj, write_obj};
//! let text = "# a triangle\nv 0 0 0\nv 1 0 0\nv 0 1 0\ng tri\nf 1 2 -1\n";
//! let mesh = parse_obj(text.as_bytes(), "t.obj").unwrap();
//! assert_eq!(mesh.face(0), &[0, 1, 2]);
//! let back = write_obj(&mesh).unwrap();
//! assert_eq!(String::from_utf8(back.bytes).unwrap(), text.replace("-1", "3"));
//! ```

use super::error::{Failure, Parsed};
use super::{offsets_fingerprint, Encoded, Extras, Mesh, MeshError, NO_INDEX};
use crate::number_text::{lines, parse_f64, push_f32_bytes, push_f64_bytes, show, tokens};

/// One run of statements in file order.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Item {
    Vertices(u32),
    Normals(u32),
    Faces(u32),
    /// Lines kept verbatim.
    Verbatim(u32),
}

/// What an OBJ file held beyond the public fields.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct ObjExtras {
    items: Vec<Item>,
    /// The verbatim lines, each ended by `\n`.
    text: Vec<u8>,
    /// Vertices written with an explicit w, and their w.
    w: Vec<(u32, f64)>,
    /// With colours: the vertices whose line had none.
    uncolored: Vec<u32>,
    /// Per corner: the 0-based `vt` index or [`NO_INDEX`]; empty when no corner has one.
    corner_vt: Vec<u32>,
    /// Per corner: the 0-based `vn` index or [`NO_INDEX`]; empty when no corner has one.
    corner_vn: Vec<u32>,
    /// The number of `vt` statements.
    pub uv_count: usize,
    vertex_count: usize,
    normal_count: usize,
    face_fingerprint: u64,
}

impl ObjExtras {
    fn push(&mut self, item: Item) {
        use Item::*;
        match (self.items.last_mut(), item) {
            (Some(Vertices(n)), Vertices(1))
            | (Some(Normals(n)), Normals(1))
            | (Some(Faces(n)), Faces(1))
            | (Some(Verbatim(n)), Verbatim(1))
                if *n < u32::MAX =>
            {
                *n += 1
            }
            _ => self.items.push(item),
        }
    }

    /// True when the mesh still has the counts and face sizes this was read with.
    fn fits(&self, mesh: &Mesh) -> bool {
        mesh.positions.len() == self.vertex_count
            && mesh.normals.len() == self.normal_count
            && offsets_fingerprint(&mesh.face_offsets) == self.face_fingerprint
            && (self.corner_vt.is_empty() || self.corner_vt.len() == mesh.face_indices.len())
            && (self.corner_vn.is_empty() || self.corner_vn.len() == mesh.face_indices.len())
    }

    /// What would be lost writing to another format (for warnings).
    pub(crate) fn kept_data(&self) -> Vec<String> {
        let mut kept = Vec::new();
        if self.uv_count > 0 {
            kept.push(format!("{} texture coordinates (vt)", self.uv_count));
        }
        let mut counts = [0usize; 4]; // groups/objects, materials, comments, other
        for (_, line) in lines(&self.text) {
            let first = tokens(line).next().unwrap_or(b"");
            match first {
                b"g" | b"o" => counts[0] += 1,
                b"usemtl" | b"mtllib" => counts[1] += 1,
                b"vt" | b"" => {}
                t if t.starts_with(b"#") => counts[2] += 1,
                _ => counts[3] += 1,
            }
        }
        for (n, what) in counts.iter().zip([
            "group/object statements",
            "material statements",
            "comment lines",
            "other statements (s, l, p, …)",
        ]) {
            if *n > 0 {
                kept.push(format!("{n} {what}"));
            }
        }
        if !self.w.is_empty() {
            kept.push(format!("{} vertex w values", self.w.len()));
        }
        kept
    }
}

/// Parses OBJ bytes; `file` names the file in errors.
pub fn parse_obj(bytes: &[u8], file: &str) -> Result<Mesh, MeshError> {
    parse(bytes).map_err(|f| f.in_file(file))
}

/// The statements of the OBJ and MTL specifications other than `v`, `vn` and `f`, which are
/// kept verbatim.
const OTHER_STATEMENTS: &[&[u8]] = &[
    b"vt",
    b"vp",
    b"l",
    b"p",
    b"o",
    b"g",
    b"s",
    b"mg",
    b"usemtl",
    b"mtllib",
    b"cstype",
    b"deg",
    b"bmat",
    b"step",
    b"curv",
    b"curv2",
    b"surf",
    b"parm",
    b"trim",
    b"hole",
    b"scrv",
    b"sp",
    b"end",
    b"con",
    b"bevel",
    b"c_interp",
    b"d_interp",
    b"lod",
    b"shadow_obj",
    b"trace_obj",
    b"ctech",
    b"stech",
    b"call",
    b"csh",
];

/// A positive index that refers to an element not defined yet when it was read.
struct ForwardRef {
    line: usize,
    face: usize,
    index: u32,
    what: &'static str,
}

fn parse(bytes: &[u8]) -> Parsed<Mesh> {
    // UTF-16 (with a byte-order mark) is decoded; it is written back as UTF-8.
    let decoded;
    let bytes = match bytes {
        [0xfe, 0xff, rest @ ..] | [0xff, 0xfe, rest @ ..] => {
            let big = bytes[0] == 0xfe;
            let units: Vec<u16> = rest
                .chunks_exact(2)
                .map(|c| {
                    if big {
                        u16::from_be_bytes([c[0], c[1]])
                    } else {
                        u16::from_le_bytes([c[0], c[1]])
                    }
                })
                .collect();
            decoded = String::from_utf16_lossy(&units).into_bytes();
            &decoded[..]
        }
        _ => bytes,
    };
    let bytes = bytes.strip_prefix(b"\xef\xbb\xbf").unwrap_or(bytes);
    if let Some(at) = bytes.iter().position(|&b| b == 0) {
        return Err(Failure::byte(
            at,
            "a NUL byte: this is binary data; expected an OBJ file, which is text",
        ));
    }
    // A statement that no OBJ file has, on the first line that is not a comment: with no
    // vertex in the file it is not an OBJ file (rather than an empty mesh).
    let mut first_unknown: Option<(usize, Vec<u8>)> = None;
    let mut seen_statement = false;
    let mut mesh = Mesh::default();
    let mut ex = ObjExtras::default();
    let mut face_indices: Vec<u32> = Vec::new();
    let mut has_colors = false;
    let mut forward: Vec<ForwardRef> = Vec::new();
    let mut joined: Vec<u8> = Vec::new();
    let mut pending_raw: Vec<&[u8]> = Vec::new();
    let mut start_line = 0;
    let mut corner = Vec::with_capacity(16);
    let (mut has_vt, mut has_vn) = (false, false);

    for (number, raw) in lines(bytes) {
        // Line continuation: a trailing backslash joins the next line.
        let trimmed = raw.trim_ascii_end();
        if let Some(head) = trimmed.strip_suffix(b"\\") {
            if pending_raw.is_empty() {
                start_line = number;
                joined.clear();
            }
            pending_raw.push(raw);
            joined.extend_from_slice(head);
            joined.push(b' ');
            continue;
        }
        let (line_no, logical): (usize, &[u8]) = if pending_raw.is_empty() {
            (number, raw)
        } else {
            joined.extend_from_slice(raw);
            (start_line, &joined)
        };
        let data = match logical.iter().position(|&b| b == b'#') {
            Some(p) => &logical[..p],
            None => logical,
        };
        let mut toks = tokens(data);
        let keyword = toks.next().unwrap_or(b"");
        let err = |m: String| Failure::line(line_no, m);
        match keyword {
            b"v" => {
                let i = mesh.positions.len();
                let mut vals = [0.0f64; 7];
                let mut n = 0;
                for t in toks {
                    if n == 7 {
                        n += 1;
                        break;
                    }
                    vals[n] = parse_f64(t).ok_or_else(|| {
                        err(format!(
                            "vertex {i}: '{}' is not a finite number; expected v x y z [w] or v x y z r g b",
                            show(t)
                        ))
                    })?;
                    n += 1;
                }
                let color =
                    match n {
                        3 => None,
                        4 => {
                            ex.w.push((i as u32, vals[3]));
                            None
                        }
                        6 => Some([vals[3] as f32, vals[4] as f32, vals[5] as f32]),
                        _ => {
                            return Err(err(format!(
                            "vertex {i}: {} values; expected v x y z, v x y z w or v x y z r g b",
                            if n > 7 { "more than 7".to_string() } else { n.to_string() }
                        )))
                        }
                    };
                match color {
                    Some(c) => {
                        if !has_colors {
                            has_colors = true;
                            ex.uncolored.extend(0..i as u32);
                            mesh.colors.resize(i, [1.0; 3]);
                        }
                        mesh.colors.push(c);
                    }
                    None if has_colors => {
                        ex.uncolored.push(i as u32);
                        mesh.colors.push([1.0; 3]);
                    }
                    None => {}
                }
                if i == u32::MAX as usize {
                    return Err(err("more than 2^32 - 1 vertices".into()));
                }
                mesh.positions.push([vals[0], vals[1], vals[2]]);
                ex.push(Item::Vertices(1));
            }
            b"vn" => {
                let i = mesh.normals.len();
                let mut vals = [0.0f64; 3];
                let mut n = 0;
                for t in toks {
                    if n == 3 {
                        return Err(err(format!(
                            "normal {i}: more than 3 values; expected vn x y z"
                        )));
                    }
                    vals[n] = parse_f64(t).ok_or_else(|| {
                        err(format!(
                            "normal {i}: '{}' is not a finite number; expected vn x y z",
                            show(t)
                        ))
                    })?;
                    n += 1;
                }
                if n != 3 {
                    return Err(err(format!("normal {i}: {n} values; expected vn x y z")));
                }
                if i == u32::MAX as usize {
                    return Err(err("more than 2^32 - 1 normals".into()));
                }
                mesh.normals.push(vals);
                ex.push(Item::Normals(1));
            }
            b"f" => {
                let f = mesh.face_offsets.len() - 1;
                corner.clear();
                for t in toks {
                    corner.push(parse_corner(
                        t,
                        f,
                        line_no,
                        &mesh,
                        ex.uv_count,
                        &mut forward,
                    )?);
                }
                if corner.len() < 3 {
                    return Err(err(format!(
                        "face {f}: {} corners; expected at least 3",
                        corner.len()
                    )));
                }
                let first_corner = face_indices.len();
                if !has_vt && corner.iter().any(|c| c[1] != NO_INDEX) {
                    has_vt = true;
                    ex.corner_vt.resize(first_corner, NO_INDEX);
                }
                if !has_vn && corner.iter().any(|c| c[2] != NO_INDEX) {
                    has_vn = true;
                    ex.corner_vn.resize(first_corner, NO_INDEX);
                }
                for c in &corner {
                    face_indices.push(c[0]);
                    if has_vt {
                        ex.corner_vt.push(c[1]);
                    }
                    if has_vn {
                        ex.corner_vn.push(c[2]);
                    }
                }
                let end = u32::try_from(face_indices.len())
                    .map_err(|_| err("more than 2^32 - 1 face corners".into()))?;
                mesh.face_offsets.push(end);
                ex.push(Item::Faces(1));
            }
            _ => {
                if keyword == b"vt" {
                    ex.uv_count += 1;
                }
                if !keyword.is_empty() && !seen_statement {
                    seen_statement = true;
                    if !OTHER_STATEMENTS.contains(&keyword) {
                        first_unknown = Some((line_no, keyword.to_vec()));
                    }
                }
                let raws: &[&[u8]] = if pending_raw.is_empty() {
                    &[raw]
                } else {
                    pending_raw.push(raw);
                    &pending_raw
                };
                for r in raws {
                    ex.text.extend_from_slice(r);
                    ex.text.push(b'\n');
                    ex.push(Item::Verbatim(1));
                }
            }
        }
        pending_raw.clear();
    }
    if !pending_raw.is_empty() {
        return Err(Failure::line(
            start_line,
            "the file ends inside a continued line (a trailing '\\'); expected another line",
        ));
    }
    for r in &forward {
        let count = match r.what {
            "vertex" => mesh.positions.len(),
            "texture coordinate" => ex.uv_count,
            _ => mesh.normals.len(),
        };
        if r.index as usize >= count {
            return Err(Failure::line(
                r.line,
                format!(
                    "face {}: {} index {} is out of range; the file has {count} ({}s)",
                    r.face,
                    r.what,
                    r.index as u64 + 1,
                    r.what
                ),
            ));
        }
    }
    mesh.face_indices = face_indices;
    mesh.normal_vertex = vec![NO_INDEX; mesh.normals.len()];
    if !ex.corner_vn.is_empty() {
        for (&n, &v) in ex.corner_vn.iter().zip(&mesh.face_indices) {
            if n != NO_INDEX && mesh.normal_vertex[n as usize] == NO_INDEX {
                mesh.normal_vertex[n as usize] = v;
            }
        }
    }
    ex.vertex_count = mesh.positions.len();
    ex.normal_count = mesh.normals.len();
    ex.face_fingerprint = offsets_fingerprint(&mesh.face_offsets);
    if let Some((line, keyword)) = first_unknown.filter(|_| mesh.positions.is_empty()) {
        return Err(Failure::line(
            line,
            format!(
                "'{}' is not an OBJ statement and the file has no vertex; expected an OBJ file (v, vn, vt, f, o, g … lines)",
                show(&keyword)
            ),
        ));
    }
    mesh.extras = Extras::Obj(Box::new(ex));
    Ok(mesh)
}

/// One corner `v`, `v/vt`, `v//vn` or `v/vt/vn` as 0-based [v, vt, vn] (absent: NO_INDEX).
fn parse_corner(
    token: &[u8],
    face: usize,
    line: usize,
    mesh: &Mesh,
    uv_count: usize,
    forward: &mut Vec<ForwardRef>,
) -> Parsed<[u32; 3]> {
    let mut out = [NO_INDEX; 3];
    let mut parts = token.split(|&b| b == b'/');
    let counts = [mesh.positions.len(), uv_count, mesh.normals.len()];
    let what = ["vertex", "texture coordinate", "normal"];
    for k in 0..3 {
        let Some(part) = parts.next() else { break };
        if part.is_empty() && k > 0 {
            continue;
        }
        let bad = |why: &str| {
            Failure::line(
                line,
                format!(
                    "face {face}: corner '{}': {why}; expected v, v/vt, v//vn or v/vt/vn with 1-based or negative indices",
                    show(token)
                ),
            )
        };
        let value: i64 = std::str::from_utf8(part)
            .ok()
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| bad(&format!("'{}' is not an index", show(part))))?;
        let count = counts[k] as i64;
        let index = if value > 0 {
            let i = value - 1;
            if i >= u32::MAX as i64 {
                return Err(bad("index too large"));
            }
            if i >= count {
                forward.push(ForwardRef {
                    line,
                    face,
                    index: i as u32,
                    what: what[k],
                });
            }
            i
        } else if value < 0 {
            let i = count + value;
            if i < 0 {
                return Err(Failure::line(
                    line,
                    format!(
                        "face {face}: {} index {value} is out of range; only {count} {}(s) are defined before this line",
                        what[k], what[k]
                    ),
                ));
            }
            i
        } else {
            return Err(bad("index 0 (OBJ indices start at 1)"));
        };
        out[k] = index as u32;
    }
    if parts.next().is_some() {
        return Err(Failure::line(
            line,
            format!(
                "face {face}: corner '{}' has more than three parts; expected v, v/vt, v//vn or v/vt/vn",
                show(token)
            ),
        ));
    }
    Ok(out)
}

/// Writes a mesh as OBJ. A mesh read from OBJ (and still of the same counts and face
/// sizes) is written back with all its statements in place; otherwise plain `v`/`vn`/`f`.
/// Warnings say what could not be kept.
pub fn write_obj(mesh: &Mesh) -> Result<Encoded, MeshError> {
    mesh.validate()?;
    let mut out = Vec::with_capacity(40 * mesh.positions.len() + 20 * mesh.face_indices.len());
    let mut warnings = Vec::new();
    match &mesh.extras {
        Extras::Obj(ex) if ex.fits(mesh) => write_with_extras(mesh, ex, &mut out),
        other => {
            if let Extras::Obj(ex) = other {
                let kept = ex.kept_data();
                if !kept.is_empty() || !ex.corner_vt.is_empty() {
                    warnings.push(format!(
                        "OBJ data dropped because the mesh's counts or face sizes changed since it was read: {}",
                        if kept.is_empty() { "corner texture indices".to_string() } else { kept.join(", ") }
                    ));
                }
            }
            write_plain(mesh, &mut out);
        }
    }
    Ok(Encoded {
        bytes: out,
        warnings,
    })
}

fn push_vertex(out: &mut Vec<u8>, p: &[f64; 3], w: Option<f64>, color: Option<&[f32; 3]>) {
    out.push(b'v');
    for &c in p.iter().chain(w.as_ref()) {
        out.push(b' ');
        push_f64_bytes(out, c);
    }
    if let Some(c) = color {
        for &k in c {
            out.push(b' ');
            push_f32_bytes(out, k);
        }
    }
    out.push(b'\n');
}

fn push_normal(out: &mut Vec<u8>, n: &[f64; 3]) {
    out.extend_from_slice(b"vn");
    for &c in n {
        out.push(b' ');
        push_f64_bytes(out, c);
    }
    out.push(b'\n');
}

fn push_face(out: &mut Vec<u8>, vs: &[u32], vts: Option<&[u32]>, vns: Option<&[u32]>) {
    use std::io::Write;
    out.push(b'f');
    for (k, &v) in vs.iter().enumerate() {
        let vt = vts.map_or(NO_INDEX, |t| t[k]);
        let vn = vns.map_or(NO_INDEX, |t| t[k]);
        let _ = write!(out, " {}", v as u64 + 1);
        match (vt != NO_INDEX, vn != NO_INDEX) {
            (false, false) => {}
            (true, false) => {
                let _ = write!(out, "/{}", vt as u64 + 1);
            }
            (false, true) => {
                let _ = write!(out, "//{}", vn as u64 + 1);
            }
            (true, true) => {
                let _ = write!(out, "/{}/{}", vt as u64 + 1, vn as u64 + 1);
            }
        }
    }
    out.push(b'\n');
}

fn write_with_extras(mesh: &Mesh, ex: &ObjExtras, out: &mut Vec<u8>) {
    let (mut v, mut n, mut f) = (0usize, 0usize, 0usize);
    let mut text_lines = lines(&ex.text).map(|(_, l)| l);
    let mut w = ex.w.iter().peekable();
    let mut uncolored = ex.uncolored.iter().peekable();
    for item in &ex.items {
        match *item {
            Item::Vertices(count) => {
                for _ in 0..count {
                    let wv = w.next_if(|(i, _)| *i as usize == v).map(|(_, w)| *w);
                    let plain = uncolored.next_if(|&&i| i as usize == v).is_some();
                    let color = (!plain).then(|| mesh.colors.get(v)).flatten();
                    push_vertex(out, &mesh.positions[v], wv, color);
                    v += 1;
                }
            }
            Item::Normals(count) => {
                for _ in 0..count {
                    push_normal(out, &mesh.normals[n]);
                    n += 1;
                }
            }
            Item::Faces(count) => {
                for _ in 0..count {
                    let (a, b) = (
                        mesh.face_offsets[f] as usize,
                        mesh.face_offsets[f + 1] as usize,
                    );
                    let vts = (!ex.corner_vt.is_empty()).then(|| &ex.corner_vt[a..b]);
                    let vns = (!ex.corner_vn.is_empty()).then(|| &ex.corner_vn[a..b]);
                    push_face(out, &mesh.face_indices[a..b], vts, vns);
                    f += 1;
                }
            }
            Item::Verbatim(count) => {
                for _ in 0..count {
                    let line = text_lines.next().unwrap_or(b"");
                    out.extend_from_slice(line); // bytes as they were, any encoding
                    out.push(b'\n');
                }
            }
        }
    }
}

fn write_plain(mesh: &Mesh, out: &mut Vec<u8>) {
    for (i, p) in mesh.positions.iter().enumerate() {
        push_vertex(out, p, None, mesh.colors.get(i));
    }
    for nrm in &mesh.normals {
        push_normal(out, nrm);
    }
    let of = mesh.normal_of_vertex();
    let mut vns = Vec::new();
    for face in mesh.faces() {
        vns.clear();
        vns.extend(face.iter().map(|&v| of[v as usize]));
        let has = vns.iter().any(|&n| n != NO_INDEX);
        push_face(out, face, None, has.then_some(&vns[..]));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn random_bytes_are_not_an_empty_obj() {
        let mut state = 12345u32;
        let noise: Vec<u8> = (0..4096)
            .map(|_| {
                state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                (state >> 24) as u8
            })
            .collect();
        let e = parse_obj(&noise, "noise.obj").unwrap_err().to_string();
        assert!(
            e.starts_with("noise.obj: byte ") && e.contains("NUL"),
            "{e}"
        );
        let e = parse_obj(b"hello world\nthis is text\n", "t.obj").unwrap_err();
        assert!(
            e.to_string()
                .starts_with("t.obj:1: 'hello' is not an OBJ statement"),
            "{e}"
        );
        // Comments only, or known statements without geometry, are an empty mesh.
        for ok in ["# nothing\n", "o empty\ng group\n", ""] {
            assert_eq!(
                parse_obj(ok.as_bytes(), "e.obj").unwrap().positions.len(),
                0
            );
        }
        // Unknown statements in a file with vertices are kept, as before.
        assert!(parse_obj(b"v 0 0 0\nfoo 1\n", "k.obj").is_ok());
    }

    const FULL: &str =
        "# cube corner\nmtllib a.mtl\no thing\nv 0 0 0\nv 1 0 0 0.5\nv 1 1 0\nv 0 1 0\n\
vt 0 0\nvt 1 0\nvt 1 1\nvn 0 0 1\nvn 0 0 -1\ng top\nusemtl red\ns 1\nf 1/1/1 2/2/1 3/3/1\n\
f 1//2 3//2 4//2\nl 1 2\nf 1 2 3 4\n# end\n";

    #[test]
    fn reads_every_corner_form() {
        let m = parse_obj(FULL.as_bytes(), "a.obj").unwrap();
        m.validate().unwrap();
        assert_eq!(m.positions.len(), 4);
        assert_eq!(m.num_faces(), 3);
        assert_eq!(m.face(2), &[0, 1, 2, 3]);
        assert_eq!(m.normals.len(), 2);
        assert_eq!(m.normal_vertex, vec![0, 0]);
        assert!(m.has_uvs());
        assert!(m.colors.is_empty());
    }

    #[test]
    fn writes_back_byte_for_byte() {
        let m = parse_obj(FULL.as_bytes(), "a.obj").unwrap();
        let out = write_obj(&m).unwrap();
        assert!(out.warnings.is_empty());
        assert_eq!(String::from_utf8(out.bytes.clone()).unwrap(), FULL);
        assert_eq!(parse_obj(&out.bytes, "b.obj").unwrap(), m);
    }

    #[test]
    fn negative_indices_colours_and_continuation() {
        let t = "v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0\nf -3 -2 \\\n -1\n";
        let m = parse_obj(t.as_bytes(), "c.obj").unwrap();
        assert_eq!(m.face(0), &[0, 1, 2]);
        assert_eq!(
            m.colors,
            vec![[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 1.0]]
        );
        let back = String::from_utf8(write_obj(&m).unwrap().bytes).unwrap();
        assert_eq!(back, "v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0\nf 1 2 3\n");
        // Verbatim continued lines are kept as they were.
        let t = "v 0 0 0\nv 1 0 0\nv 0 1 0\ng a \\\nb\nf 1 2 3\n";
        let m = parse_obj(t.as_bytes(), "d.obj").unwrap();
        assert_eq!(String::from_utf8(write_obj(&m).unwrap().bytes).unwrap(), t);
    }

    #[test]
    fn errors_name_line_and_element() {
        let e = |t: &str| parse_obj(t.as_bytes(), "e.obj").unwrap_err().to_string();
        assert_eq!(
            e("v 0 0 0\nv 1 x 0\n"),
            "e.obj:2: vertex 1: 'x' is not a finite number; expected v x y z [w] or v x y z r g b"
        );
        assert!(e("v 0 0 nan\n").contains("e.obj:1: vertex 0"));
        assert!(e("v 0 0\n").contains("vertex 0: 2 values"));
        assert!(e("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n")
            .starts_with("e.obj:4: face 0: vertex index 4 is out of range"));
        assert!(e("v 0 0 0\nf 1 -2 1\n").contains("e.obj:2: face 0: vertex index -2"));
        assert!(e("v 0 0 0\nf 0 1 1\n").contains("index 0"));
        assert!(e("v 0 0 0\nf 1 1\n").contains("face 0: 2 corners"));
        assert!(e("v 0 0 0\nf 1/1 1 1\n").contains("texture coordinate index 1"));
        assert!(e("v 0 0 0\nf 1//1 1 1\n").contains("normal index 1"));
        assert!(e("v 0 0 0\nf 1/a 1 1\n").contains("'a' is not an index"));
        assert!(e("vn 0 0\n").contains("normal 0: 2 values"));
        assert!(e("v 0 0 0 \\\n").contains("ends inside a continued line"));
    }

    #[test]
    fn non_utf8_statements_and_utf16_files() {
        let latin1 = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl Terraind\xe6k\nf 1 2 3\n";
        let m = parse_obj(latin1, "l.obj").unwrap();
        assert_eq!(write_obj(&m).unwrap().bytes, latin1);
        let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
        let mut utf16 = vec![0xfe, 0xff];
        utf16.extend(text.encode_utf16().flat_map(|u| u.to_be_bytes()));
        let m = parse_obj(&utf16, "u.obj").unwrap();
        assert_eq!(m.face(0), &[0, 1, 2]);
        assert_eq!(write_obj(&m).unwrap().bytes, text.as_bytes());
    }

    #[test]
    fn changed_mesh_is_written_plain_with_a_warning() {
        let mut m = parse_obj(FULL.as_bytes(), "a.obj").unwrap();
        m.positions.push([5.0, 5.0, 5.0]);
        let out = write_obj(&m).unwrap();
        assert_eq!(out.warnings.len(), 1, "{:?}", out.warnings);
        assert!(
            out.warnings[0].contains("texture coordinates"),
            "{:?}",
            out.warnings
        );
        let back = parse_obj(&out.bytes, "b.obj").unwrap();
        assert_eq!(back.positions, m.positions);
        assert_eq!(back.face_indices, m.face_indices);
        assert_eq!(back.normals, m.normals);
        // Plain output: each corner takes its vertex's first normal.
        assert_eq!(back.normal_vertex, vec![0, NO_INDEX]);
    }
}
