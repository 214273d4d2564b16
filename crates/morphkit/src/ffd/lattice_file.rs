//! The lattice file: JSON, what `morphkit ffd init` writes and `ffd apply` reads.
//!
//! ```json
//! {"basis": "bernstein", "origin": [x, y, z], "axes": [[Sx, Sy, Sz], [Tx, Ty, Tz], [Ux, Uy, Uz]],
//!  "degree": [l, m, n], "control_points": [[x, y, z], …]}
//! ```
//! - `basis`: `"bernstein"` (then `degree` gives the Bernstein degrees (l, m, n)) or
//!   `"bspline"` (then `divisions` gives (l, m, n): l + 1, m + 1, n + 1 control points per
//!   axis of uniform cubic B-splines);
//! - `origin` X₀ and `axes` S, T, U: the parallelepiped;
//! - `control_points`: Pᵢⱼₖ at index (i·(m+1) + j)·(n+1) + k; optional — when absent the
//!   lattice is at rest.
//!
//! A 2D lattice has two coordinates everywhere: `origin` [x, y], `axes` [S, T], `degree`
//! (or `divisions`) [l, m], control point (i, j) at index i·(m+1) + j.
//!
//! Every error names the file and the key (and index) that is wrong; a syntax error names the
//! line and column.
//!
//! ```
//! use morphkit::ffd::lattice_file::{parse_lattice, to_json};
//! let text = r#"{"basis": "bernstein", "origin": [0, 0], "axes": [[4, 0], [0, 2]], "degree": [1, 1]}"#;
//! let lat = parse_lattice(text, "l.json").unwrap();
//! assert_eq!((lat.dim, lat.control_points.len()), (2, 4));
//! assert_eq!(parse_lattice(&to_json(&lat), "l.json").unwrap(), lat);
//! ```

use super::{Basis, FfdError, Lattice};
use crate::number_text::json_number;
use serde_json::Value;
use std::fmt::Write;
use std::path::Path;

/// Reads a lattice file.
pub fn read_lattice(path: &Path) -> Result<Lattice, FfdError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| FfdError::File {
        file: file.clone(),
        message: format!("cannot read: {e}"),
    })?;
    parse_lattice(&text, &file)
}

/// Parses the text of a lattice file; `file` names it in errors.
pub fn parse_lattice(text: &str, file: &str) -> Result<Lattice, FfdError> {
    let err = |message: String| FfdError::File {
        file: file.to_string(),
        message,
    };
    let value: Value = serde_json::from_str(text.trim_start_matches('\u{feff}')).map_err(|e| {
        err(format!(
            "line {}, column {}: {}",
            e.line(),
            e.column(),
            strip_position(&e.to_string())
        ))
    })?;
    let obj = value.as_object().ok_or_else(|| {
        err("expected a JSON object with \"basis\", \"origin\", \"axes\", …".into())
    })?;
    let basis = match obj.get("basis").and_then(Value::as_str) {
        Some("bernstein") => Basis::Bernstein,
        Some("bspline") => Basis::BSpline,
        other => {
            return Err(err(format!(
                "\"basis\" is {}; expected \"bernstein\" or \"bspline\"",
                other.map_or("missing".to_string(), |s| format!("\"{s}\""))
            )))
        }
    };
    let origin = obj
        .get("origin")
        .ok_or_else(|| err("\"origin\" is missing".into()))?;
    let origin = vector(origin, None).map_err(|m| err(format!("\"origin\": {m}")))?;
    let dim = origin.len();
    if dim != 2 && dim != 3 {
        return Err(err(format!(
            "\"origin\" has {dim} coordinates; expected 2 (a 2D lattice) or 3"
        )));
    }
    let axes = obj
        .get("axes")
        .and_then(Value::as_array)
        .ok_or_else(|| err(format!("\"axes\" is missing; expected {dim} edge vectors")))?;
    if axes.len() != dim {
        return Err(err(format!(
            "\"axes\" has {} vectors; a {dim}D lattice needs {dim}",
            axes.len()
        )));
    }
    let mut ax = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 1.0]];
    for (i, a) in axes.iter().enumerate() {
        let v = vector(a, Some(dim)).map_err(|m| err(format!("\"axes\"[{i}]: {m}")))?;
        ax[i][..dim].copy_from_slice(&v);
    }
    let key = match basis {
        Basis::Bernstein => "degree",
        Basis::BSpline => "divisions",
    };
    let divisions = obj
        .get(key)
        .and_then(Value::as_array)
        .ok_or_else(|| err(format!("\"{key}\" is missing; expected {dim} integers ≥ 1")))?;
    if divisions.len() != dim {
        return Err(err(format!(
            "\"{key}\" has {} entries; expected {dim}",
            divisions.len()
        )));
    }
    let mut div = [0usize; 3];
    for (i, d) in divisions.iter().enumerate() {
        div[i] = d
            .as_u64()
            .filter(|&d| d >= 1)
            .ok_or_else(|| err(format!("\"{key}\"[{i}] is {d}; expected an integer ≥ 1")))?
            as usize;
        div[i] = div[i].min(usize::MAX / 2);
    }
    let mut origin3 = [0.0; 3];
    origin3[..dim].copy_from_slice(&origin);
    let mut lattice = if dim == 2 {
        Lattice::rest_2d(
            basis,
            [origin3[0], origin3[1]],
            [[ax[0][0], ax[0][1]], [ax[1][0], ax[1][1]]],
            [div[0], div[1]],
        )
    } else {
        Lattice::rest(basis, origin3, ax, div)
    }
    .map_err(|e| err(e.to_string()))?;
    if let Some(points) = obj.get("control_points") {
        let points = points
            .as_array()
            .ok_or_else(|| err("\"control_points\" is not an array of points".into()))?;
        if points.len() != lattice.control_points.len() {
            return Err(err(format!(
                "\"control_points\" has {} points; {key} {:?} needs {}",
                points.len(),
                &div[..dim],
                lattice.control_points.len()
            )));
        }
        for (i, p) in points.iter().enumerate() {
            let v =
                vector(p, Some(dim)).map_err(|m| err(format!("\"control_points\"[{i}]: {m}")))?;
            lattice.control_points[i][..dim].copy_from_slice(&v);
        }
    }
    Ok(lattice)
}

/// The text of a lattice file for `lattice`.
pub fn to_json(lattice: &Lattice) -> String {
    let dim = lattice.dim;
    let v = |x: &[f64; 3]| {
        let parts: Vec<String> = x[..dim].iter().map(|&c| json_number(c)).collect();
        format!("[{}]", parts.join(", "))
    };
    let mut s = String::new();
    let key = match lattice.basis {
        Basis::Bernstein => "degree",
        Basis::BSpline => "divisions",
    };
    let div: Vec<String> = lattice.divisions[..dim]
        .iter()
        .map(|d| d.to_string())
        .collect();
    let axes: Vec<String> = lattice.axes[..dim].iter().map(v).collect();
    let _ = write!(
        s,
        "{{\"basis\": \"{}\",\n \"origin\": {},\n \"axes\": [{}],\n \"{key}\": [{}],\n \"control_points\": [",
        lattice.basis.name(),
        v(&lattice.origin),
        axes.join(", "),
        div.join(", ")
    );
    for (i, p) in lattice.control_points.iter().enumerate() {
        let sep = if i == 0 { "\n  " } else { ",\n  " };
        let _ = write!(s, "{sep}{}", v(p));
    }
    s.push_str("]}\n");
    s
}

/// A JSON array of finite numbers, of length `len` when given.
fn vector(v: &Value, len: Option<usize>) -> Result<Vec<f64>, String> {
    let a = v
        .as_array()
        .ok_or_else(|| format!("{v} is not an array of numbers"))?;
    if let Some(len) = len {
        if a.len() != len {
            return Err(format!("{v} has {} numbers; expected {len}", a.len()));
        }
    }
    a.iter()
        .map(|x| {
            x.as_f64()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("{x} is not a finite number"))
        })
        .collect()
}

/// serde_json's message without its trailing " at line L column C".
fn strip_position(message: &str) -> &str {
    message.find(" at line ").map_or(message, |i| &message[..i])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_3d_moved_lattice() {
        let mut lat = Lattice::rest(
            Basis::BSpline,
            [1.0, 2.0, 3.0],
            [[1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.5, 3.0]],
            [4, 2, 3],
        )
        .unwrap();
        lat.control_points[7][1] += 0.1234567890123;
        let back = parse_lattice(&to_json(&lat), "x.json").unwrap();
        assert_eq!(back, lat);
    }

    #[test]
    fn errors_name_the_key() {
        let cases = [
            ("{", "x.json: line 1, column 1: EOF while parsing an object"),
            ("[]", "expected a JSON object"),
            (r#"{"basis": "nurbs"}"#, "\"basis\" is \"nurbs\"; expected"),
            (
                r#"{"basis": "bernstein", "origin": [0, 0, 0, 0]}"#,
                "has 4 coordinates",
            ),
            (
                r#"{"basis": "bernstein", "origin": [0, 0], "axes": [[1, 0], [0, "a"]], "degree": [1, 1]}"#,
                "\"axes\"[1]: \"a\" is not a finite number",
            ),
            (
                r#"{"basis": "bernstein", "origin": [0, 0], "axes": [[1, 0], [0, 1]], "degree": [1, 0]}"#,
                "\"degree\"[1] is 0; expected an integer ≥ 1",
            ),
            (
                r#"{"basis": "bspline", "origin": [0, 0], "axes": [[1, 0], [0, 1]], "degree": [1, 1]}"#,
                "\"divisions\" is missing",
            ),
            (
                r#"{"basis": "bernstein", "origin": [0, 0], "axes": [[1, 0], [2, 0]], "degree": [1, 1]}"#,
                "span no volume",
            ),
            (
                r#"{"basis": "bernstein", "origin": [0, 0], "axes": [[1, 0], [0, 1]], "degree": [1, 1], "control_points": [[0, 0]]}"#,
                "\"control_points\" has 1 points; degree [1, 1] needs 4",
            ),
        ];
        for (text, expect) in cases {
            let e = parse_lattice(text, "x.json").unwrap_err().to_string();
            assert!(e.contains(expect), "{text}: {e}");
            assert!(e.starts_with("x.json: "), "{e}");
        }
    }
}
