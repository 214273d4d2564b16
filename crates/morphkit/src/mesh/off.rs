//! Geomview OFF: `OFF`, `COFF` (vertex colours), `NOFF` (vertex normals), `CNOFF` (both).
//!
//! ```text
//! [C][N]OFF            the keyword (its line may also hold the counts)
//! nv nf ne             vertex, face and edge counts (ne is not used, but kept)
//! x y z [nx ny nz] [r g b [a]]      nv vertex lines
//! k i₁ … iₖ [colour]               nf face lines, 0-based indices, any k ≥ 3
//! ```
//!
//! `#` starts a comment anywhere. Colours are floats in [0, 1] or, when every colour value
//! in the file is an integer and one exceeds 1, integers in [0, 255]; the alpha of `r g b a`
//! and anything after a face's indices (face colours) are kept for writing back, as are
//! whole-line comments (written back after the keyword line) and ne.
//!
//! Reading is one pass over the lines, O(file size). Failures, each with its line: an
//! unknown keyword, missing or non-numeric counts, a vertex line with the wrong number of
//! values, a non-number or non-finite value, an index out of range, a face with fewer than
//! 3 corners, fewer lines than the counts say.
//!
//! ```
//! use morphkit::mesh::off::{parse_off, write_off};
//! let text = "OFF\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n";
//! let mesh = parse_off(text.as_bytes(), "q.off").unwrap();
//! assert_eq!(mesh.face(0), &[0, 1, 2, 3]);
//! assert_eq!(write_off(&mesh).unwrap().bytes, text.as_bytes());
//! ```

use super::error::{Failure, Parsed};
use super::{Encoded, Extras, Mesh, MeshError};
use crate::number_text::{lines, parse_f64, push_f32, push_f64, show, tokens};
use std::fmt::Write;

/// What an OFF file held beyond the public fields.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct OffExtras {
    comments: Vec<String>,
    edges: usize,
    integer_colors: bool,
    /// Per vertex alpha, when the colours had one.
    alpha: Vec<f64>,
    /// Per face, the text after its indices; empty when no face had any.
    face_tails: Vec<String>,
    vertex_count: usize,
    face_count: usize,
}

impl OffExtras {
    pub(crate) fn kept_data(&self) -> Vec<String> {
        let mut kept = Vec::new();
        if self.face_tails.iter().any(|t| !t.is_empty()) {
            kept.push("face colours".to_string());
        }
        if !self.alpha.is_empty() {
            kept.push("vertex alpha".to_string());
        }
        if !self.comments.is_empty() {
            kept.push(format!("{} comment lines", self.comments.len()));
        }
        kept
    }
}

/// Parses OFF bytes; `file` names the file in errors.
pub fn parse_off(bytes: &[u8], file: &str) -> Result<Mesh, MeshError> {
    parse(bytes).map_err(|f| f.in_file(file))
}

fn parse(bytes: &[u8]) -> Parsed<Mesh> {
    let bytes = bytes.strip_prefix(b"\xef\xbb\xbf").unwrap_or(bytes);
    let mut ex = OffExtras::default();
    // Data lines: (line number, content without comment), comments collected.
    let mut data = lines(bytes).map(|(n, l)| {
        let (content, comment) = match l.iter().position(|&b| b == b'#') {
            Some(p) => (&l[..p], Some(&l[p..])),
            None => (l, None),
        };
        (n, content, comment)
    });
    let mut next_data = |ex: &mut OffExtras| -> Option<(usize, &[u8])> {
        for (n, content, comment) in data.by_ref() {
            if content.trim_ascii().is_empty() {
                if let Some(c) = comment {
                    ex.comments.push(String::from_utf8_lossy(c).into_owned());
                }
                continue;
            }
            return Some((n, content));
        }
        None
    };
    let Some((first_line, first)) = next_data(&mut ex) else {
        return Err(Failure::file("the file is empty; expected an OFF header"));
    };
    let mut toks = tokens(first);
    let keyword = toks.next().unwrap_or(b"");
    let (colors, normals) = match keyword {
        b"OFF" => (false, false),
        b"COFF" => (true, false),
        b"NOFF" => (false, true),
        b"CNOFF" => (true, true),
        _ => {
            return Err(Failure::line(
                first_line,
                format!(
                    "'{}' is not an OFF keyword; expected OFF, COFF, NOFF or CNOFF",
                    show(keyword)
                ),
            ))
        }
    };
    let mut count_tokens: Vec<&[u8]> = toks.collect();
    let mut counts_line = first_line;
    if count_tokens.is_empty() {
        let Some((n, l)) = next_data(&mut ex) else {
            return Err(Failure::file("no counts line; expected 'nv nf ne'"));
        };
        counts_line = n;
        count_tokens = tokens(l).collect();
    }
    if count_tokens.len() < 2 || count_tokens.len() > 3 {
        return Err(Failure::line(
            counts_line,
            format!("{} counts; expected 'nv nf ne'", count_tokens.len()),
        ));
    }
    let count = |t: &[u8]| -> Parsed<usize> {
        std::str::from_utf8(t)
            .ok()
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| {
                Failure::line(
                    counts_line,
                    format!(
                        "'{}' is not a count; expected 'nv nf ne', whole numbers",
                        show(t)
                    ),
                )
            })
    };
    let nv = count(count_tokens[0])?;
    let nf = count(count_tokens[1])?;
    ex.edges = count_tokens
        .get(2)
        .map(|t| count(t))
        .transpose()?
        .unwrap_or(0);
    // Every vertex or face takes a line of at least 2 bytes.
    if nv.saturating_add(nf) > bytes.len() / 2 || nv > u32::MAX as usize || nf >= u32::MAX as usize
    {
        return Err(Failure::line(
            counts_line,
            format!(
                "{nv} vertices and {nf} faces cannot fit in a file of {} bytes",
                bytes.len()
            ),
        ));
    }
    let mut mesh = Mesh::default();
    mesh.positions.reserve(nv);
    let mut raw_colors: Vec<[f64; 4]> = Vec::new();
    let mut all_integer = true;
    let mut over_one = false;
    let mut has_alpha = false;
    let values_expected = 3 + if normals { 3 } else { 0 };
    for i in 0..nv {
        let Some((n, l)) = next_data(&mut ex) else {
            return Err(Failure::file(format!(
                "{i} vertex lines; the header says {nv}"
            )));
        };
        let mut vals = [0.0f64; 10];
        let mut k = 0;
        for t in tokens(l) {
            if k == 10 {
                k += 1;
                break;
            }
            vals[k] = parse_f64(t).ok_or_else(|| {
                Failure::line(
                    n,
                    format!("vertex {i}: '{}' is not a finite number", show(t)),
                )
            })?;
            if k >= values_expected && t.iter().any(|b| !b.is_ascii_digit()) {
                all_integer = false;
            }
            k += 1;
        }
        let ok = if colors {
            k == values_expected + 3 || k == values_expected + 4
        } else {
            k == values_expected
        };
        if !ok {
            return Err(Failure::line(
                n,
                format!(
                    "vertex {i}: {k} values; expected {}{}{}",
                    "x y z",
                    if normals { " nx ny nz" } else { "" },
                    if colors { " r g b [a]" } else { "" }
                ),
            ));
        }
        mesh.positions.push([vals[0], vals[1], vals[2]]);
        if normals {
            mesh.normals.push([vals[3], vals[4], vals[5]]);
        }
        if colors {
            let c = &vals[values_expected..];
            over_one |= c[..k - values_expected].iter().any(|&x| x > 1.0);
            has_alpha |= k == values_expected + 4;
            raw_colors.push([
                c[0],
                c[1],
                c[2],
                if k == values_expected + 4 {
                    c[3]
                } else {
                    f64::NAN
                },
            ]);
        }
    }
    if colors {
        ex.integer_colors = all_integer && over_one;
        let scale = if ex.integer_colors { 255.0 } else { 1.0 };
        mesh.colors = raw_colors
            .iter()
            .map(|c| {
                [
                    (c[0] / scale) as f32,
                    (c[1] / scale) as f32,
                    (c[2] / scale) as f32,
                ]
            })
            .collect();
        if has_alpha {
            ex.alpha = raw_colors.iter().map(|c| c[3]).collect();
        }
    }
    if normals {
        mesh.normal_vertex = (0..nv as u32).collect();
    }
    mesh.face_offsets.reserve(nf);
    let mut has_tails = false;
    for f in 0..nf {
        let Some((n, l)) = next_data(&mut ex) else {
            return Err(Failure::file(format!(
                "{f} face lines; the header says {nf}"
            )));
        };
        let mut toks = tokens(l);
        let bad = |m: String| Failure::line(n, format!("face {f}: {m}"));
        let t = toks.next().unwrap_or(b"");
        let k: usize = std::str::from_utf8(t)
            .ok()
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| {
                bad(format!(
                    "'{}' is not a corner count; expected 'k i1 … ik'",
                    show(t)
                ))
            })?;
        if k < 3 {
            return Err(bad(format!("{k} corners; expected at least 3")));
        }
        for _ in 0..k {
            let t = toks
                .next()
                .ok_or_else(|| bad(format!("fewer than {k} indices; expected 'k i1 … ik'")))?;
            let v: usize = std::str::from_utf8(t)
                .ok()
                .and_then(|s| s.parse().ok())
                .ok_or_else(|| bad(format!("'{}' is not a vertex index", show(t))))?;
            if v >= nv {
                return Err(bad(format!(
                    "vertex index {v} is out of range; expected 0..{nv}"
                )));
            }
            mesh.face_indices.push(v as u32);
        }
        let tail: Vec<&[u8]> = toks.collect();
        if !has_tails && !tail.is_empty() {
            has_tails = true;
            ex.face_tails.resize(f, String::new());
        }
        if has_tails {
            let tail: Vec<String> = tail
                .iter()
                .map(|t| String::from_utf8_lossy(t).into_owned())
                .collect();
            ex.face_tails.push(tail.join(" "));
        }
        let end = u32::try_from(mesh.face_indices.len())
            .map_err(|_| bad("more than 2^32 - 1 corners".into()))?;
        mesh.face_offsets.push(end);
    }
    // The rest: only comments (kept) or blank lines.
    if let Some((n, _)) = next_data(&mut ex) {
        return Err(Failure::line(
            n,
            format!("more lines than the header's {nv} vertices and {nf} faces"),
        ));
    }
    ex.vertex_count = nv;
    ex.face_count = nf;
    mesh.extras = Extras::Off(Box::new(ex));
    Ok(mesh)
}

/// Writes a mesh as OFF (`COFF`, `NOFF` or `CNOFF` when it has colours or normals). A mesh
/// read from OFF with its counts unchanged keeps its comments, alpha, face colours and ne.
pub fn write_off(mesh: &Mesh) -> Result<Encoded, MeshError> {
    mesh.validate()?;
    let mut warnings = Vec::new();
    let (normals, warning) = mesh.normals_for_format("OFF");
    let has_normals = !mesh.normals.is_empty();
    warnings.extend(warning);
    let source = match &mesh.extras {
        Extras::Off(e) => Some(e.as_ref()),
        _ => None,
    };
    let fitting = source
        .filter(|e| e.vertex_count == mesh.positions.len() && e.face_count == mesh.num_faces());
    if let (Some(e), None) = (source, fitting) {
        if !e.alpha.is_empty() || !e.face_tails.is_empty() {
            warnings.push(
                "OFF vertex alpha and face colours dropped: the mesh's vertex or face count changed since it was read"
                    .to_string(),
            );
        }
    }
    let mut out = String::with_capacity(40 * mesh.positions.len() + 16 * mesh.face_indices.len());
    let colors = !mesh.colors.is_empty();
    out.push_str(match (colors, has_normals) {
        (false, false) => "OFF\n",
        (true, false) => "COFF\n",
        (false, true) => "NOFF\n",
        (true, true) => "CNOFF\n",
    });
    for c in source.map_or(&[][..], |s| &s.comments[..]) {
        out.push_str(c);
        out.push('\n');
    }
    let edges = fitting.map_or(0, |s| s.edges);
    let _ = writeln!(out, "{} {} {edges}", mesh.positions.len(), mesh.num_faces());
    let integer = fitting.is_some_and(|s| s.integer_colors);
    let alpha = fitting.map_or(&[][..], |s| &s.alpha[..]);
    for (i, p) in mesh.positions.iter().enumerate() {
        for (k, &x) in p
            .iter()
            .chain(normals.get(i).into_iter().flatten())
            .enumerate()
        {
            if k > 0 {
                out.push(' ');
            }
            push_f64(&mut out, x);
        }
        if let Some(c) = mesh.colors.get(i) {
            for &x in c {
                out.push(' ');
                if integer {
                    let _ = write!(out, "{}", (x as f64 * 255.0).round() as i64);
                } else {
                    push_f32(&mut out, x);
                }
            }
            if let Some(&a) = alpha.get(i).filter(|a| !a.is_nan()) {
                out.push(' ');
                push_f64(&mut out, a);
            }
        }
        out.push('\n');
    }
    let tails = fitting.map_or(&[][..], |s| &s.face_tails[..]);
    for (f, face) in mesh.faces().enumerate() {
        let _ = write!(out, "{}", face.len());
        for &v in face {
            let _ = write!(out, " {v}");
        }
        if let Some(t) = tails.get(f).filter(|t| !t.is_empty()) {
            out.push(' ');
            out.push_str(t);
        }
        out.push('\n');
    }
    Ok(Encoded {
        bytes: out.into_bytes(),
        warnings,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coff_with_alpha_face_colours_and_comments_round_trips() {
        let t = "COFF\n# a comment\n3 1 3\n0 0 0 255 0 0 255\n1 0 0 0 255 0 128\n0 1 0 0 0 255 0\n3 0 1 2 0.5 0.5 0.5 1\n";
        let m = parse_off(t.as_bytes(), "c.off").unwrap();
        assert_eq!(m.colors[0], [1.0, 0.0, 0.0]);
        assert_eq!(String::from_utf8(write_off(&m).unwrap().bytes).unwrap(), t);
    }

    #[test]
    fn noff_counts_on_the_keyword_line_and_float_colours() {
        let t = "CNOFF 3 1 0\n0 0 0 0 0 1 1 0.5 0\n1 0 0 0 0 1 1 1 1\n0 1 0 0 0 1 0 0 0\n3 0 1 2\n";
        let m = parse_off(t.as_bytes(), "n.off").unwrap();
        assert_eq!(m.normals.len(), 3);
        assert_eq!(m.normal_vertex, vec![0, 1, 2]);
        assert_eq!(m.colors[0], [1.0, 0.5, 0.0]);
        let back = parse_off(&write_off(&m).unwrap().bytes, "b.off").unwrap();
        assert_eq!(
            (
                &back.positions,
                &back.normals,
                &back.colors,
                &back.face_indices
            ),
            (&m.positions, &m.normals, &m.colors, &m.face_indices)
        );
    }

    #[test]
    fn errors_name_line_and_element() {
        let e = |t: &str| parse_off(t.as_bytes(), "e.off").unwrap_err().to_string();
        assert!(e("").contains("empty"));
        assert!(e("PLY\n").starts_with("e.off:1: 'PLY' is not an OFF keyword"));
        assert!(e("OFF\n3 x 0\n").starts_with("e.off:2: 'x' is not a count"));
        assert!(e("OFF\n1000000000000 1 0\n").contains("cannot fit"));
        assert_eq!(
            e("OFF\n3 1 0\n0 0 0\n1 0\n0 1 0\n3 0 1 2\n"),
            "e.off:4: vertex 1: 2 values; expected x y z"
        );
        assert!(e("OFF\n3 1 0\n0 0 0\n1 0 nan\n0 1 0\n3 0 1 2\n")
            .starts_with("e.off:4: vertex 1: 'nan'"));
        assert_eq!(
            e("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n"),
            "e.off:6: face 0: vertex index 3 is out of range; expected 0..3"
        );
        assert!(e("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n").contains("face 0: 2 corners"));
        assert!(e("OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
            .contains("1 face lines; the header says 2"));
        assert!(e("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1 2\n")
            .starts_with("e.off:7: more lines"));
    }
}
