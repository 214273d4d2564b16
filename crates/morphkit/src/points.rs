//! Point-set files: the control points and landmarks that every command reads.
//!
//! Formats, chosen by extension:
//! - **`.pts`** (ibug / 300-W): `version: 1`, `n_points: N`, then `{`, N lines `x y`, `}`.
//! - **`.txt` / `.csv`**: one point a line, `x y` or `x,y`; `#` starts a comment; a first
//!   line that is not two numbers (a header such as `x,y`) is skipped.
//! - **`.json`**: `[[x, y], …]`, or an object with such an array under `"points"` (so the
//!   output of `morphkit triangulate` reads back).
//!
//! Coordinates are image pixels: x to the right, y down, the centre of the top-left pixel at
//! (0, 0). Every error names the file and, where there is one, the line; non-numbers,
//! NaN/∞, a wrong count and an empty file are all errors.
//!
//! ```
//! use morphkit::points::{parse_points, PointFormat};
//! let pts = parse_points("# x,y\n1,2\n3.5, 4\n", PointFormat::Text, "a.csv").unwrap();
//! assert_eq!(pts.len(), 2);
//! let err = parse_points("1 2\n3 x\n", PointFormat::Text, "b.txt").unwrap_err();
//! assert_eq!(err.to_string(), "b.txt:2: 'x' is not a number; expected \"x y\" or \"x,y\"");
//! ```

use crate::geom::Point2;
use crate::number_text::{json_number, shorten};
use std::fmt;
use std::path::Path;

/// A point-file format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PointFormat {
    /// ibug `.pts`.
    Pts,
    /// `.txt` or `.csv`: "x y" or "x,y" a line.
    Text,
    /// `.json`: `[[x, y], …]`.
    Json,
}

impl PointFormat {
    /// The format for a file name's extension (case-insensitive), if it is one of ours.
    pub fn from_path(path: &Path) -> Option<Self> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "pts" => Some(PointFormat::Pts),
            "txt" | "csv" => Some(PointFormat::Text),
            "json" => Some(PointFormat::Json),
            _ => None,
        }
    }
}

/// A bad point file: which file, which line (when known) and what was expected.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub struct PointsError {
    pub file: String,
    pub line: Option<usize>,
    pub message: String,
}

impl fmt::Display for PointsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(line) => write!(f, "{}:{}: {}", self.file, line, self.message),
            None => write!(f, "{}: {}", self.file, self.message),
        }
    }
}

/// Reads a point file, choosing the format by extension.
pub fn read_points(path: &Path) -> Result<Vec<Point2>, PointsError> {
    let file = path.display().to_string();
    let err = |message: String| PointsError {
        file: file.clone(),
        line: None,
        message,
    };
    let format = PointFormat::from_path(path).ok_or_else(|| {
        err("unknown point-file extension; expected .pts, .txt, .csv or .json".into())
    })?;
    let text = std::fs::read_to_string(path).map_err(|e| err(format!("cannot read: {e}")))?;
    parse_points(&text, format, &file)
}

/// Parses point-file text; `file` is the name used in error messages.
pub fn parse_points(
    text: &str,
    format: PointFormat,
    file: &str,
) -> Result<Vec<Point2>, PointsError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text); // a UTF-8 byte-order mark
    let err = |line: Option<usize>, message: String| PointsError {
        file: file.to_string(),
        line,
        message,
    };
    let points = match format {
        PointFormat::Text => parse_text(text).map_err(|(l, m)| err(Some(l), m))?,
        PointFormat::Pts => parse_pts(text).map_err(|(l, m)| err(l, m))?,
        PointFormat::Json => parse_json(text).map_err(|(l, m)| err(l, m))?,
    };
    if points.is_empty() {
        return Err(err(None, "no points; expected at least one point".into()));
    }
    Ok(points)
}

type LineError = (usize, String);

/// Parses "x y" or "x,y" into a finite point.
fn parse_xy(line: &str) -> Result<Point2, String> {
    let fields: Vec<&str> = if line.contains(',') {
        line.split(',').map(str::trim).collect()
    } else {
        line.split_whitespace().collect()
    };
    if fields.len() != 2 {
        return Err(format!(
            "found {} values; expected \"x y\" or \"x,y\"",
            fields.len()
        ));
    }
    let mut xy = [0.0; 2];
    for (v, f) in xy.iter_mut().zip(&fields) {
        *v = f.parse::<f64>().map_err(|_| {
            format!(
                "'{}' is not a number; expected \"x y\" or \"x,y\"",
                shorten(f)
            )
        })?;
        if !v.is_finite() {
            return Err(format!(
                "'{}' is not finite; expected a finite coordinate",
                shorten(f)
            ));
        }
    }
    Ok(Point2::new(xy[0], xy[1]))
}

fn parse_text(text: &str) -> Result<Vec<Point2>, LineError> {
    let mut points = Vec::new();
    let mut first_data_line = true;
    for (i, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        match parse_xy(line) {
            Ok(p) => points.push(p),
            // A header: the first line, and made of words rather than numbers.
            Err(_)
                if first_data_line
                    && line.chars().any(|c| c.is_alphabetic())
                    && !looks_numeric(line) => {}
            Err(m) => return Err((i + 1, m)),
        }
        first_data_line = false;
    }
    Ok(points)
}

/// True when some field of the line parses as a number (then it is data, not a header).
fn looks_numeric(line: &str) -> bool {
    line.split([',', ' ', '\t'])
        .any(|f| !f.is_empty() && f.trim().parse::<f64>().is_ok())
}

fn parse_pts(text: &str) -> Result<Vec<Point2>, (Option<usize>, String)> {
    let mut declared: Option<usize> = None;
    let mut lines = text.lines().enumerate();
    // Header up to "{".
    loop {
        let Some((i, raw)) = lines.next() else {
            return Err((
                None,
                "missing '{'; expected an ibug .pts file (version: 1, n_points: N, { … })".into(),
            ));
        };
        let line = raw.trim();
        if line.is_empty() {
            continue;
        }
        if line == "{" {
            break;
        }
        let Some((key, value)) = line.split_once(':') else {
            return Err((
                Some(i + 1),
                format!(
                    "'{}' is not a header line; expected 'key: value' or '{{'",
                    shorten(line)
                ),
            ));
        };
        if key.trim() == "version" && value.trim() != "1" {
            return Err((
                Some(i + 1),
                format!(
                    "version '{}' is not supported; expected 'version: 1'",
                    shorten(value.trim())
                ),
            ));
        }
        if key.trim() == "n_points" && declared.is_some() {
            return Err((
                Some(i + 1),
                "a second 'n_points' line; expected one".to_string(),
            ));
        }
        if key.trim() == "n_points" {
            let n = value.trim().parse::<usize>().map_err(|_| {
                (
                    Some(i + 1),
                    format!(
                        "n_points '{}' is not a count; expected a whole number",
                        shorten(value.trim())
                    ),
                )
            })?;
            declared = Some(n);
        }
    }
    let declared = declared.ok_or((None, "no 'n_points: N' line before '{'".to_string()))?;
    let mut points = Vec::with_capacity(declared.min(text.len() / 4));
    loop {
        let Some((i, raw)) = lines.next() else {
            return Err((None, "missing closing '}'".into()));
        };
        let line = raw.trim();
        if line.is_empty() {
            continue;
        }
        if line == "}" {
            if points.len() != declared {
                return Err((
                    Some(i + 1),
                    format!("found {} points; n_points says {declared}", points.len()),
                ));
            }
            break;
        }
        points.push(parse_xy(line).map_err(|m| (Some(i + 1), m))?);
    }
    if let Some((i, _)) = lines.find(|(_, l)| !l.trim().is_empty()) {
        return Err((Some(i + 1), "text after the closing '}'".into()));
    }
    Ok(points)
}

fn parse_json(text: &str) -> Result<Vec<Point2>, (Option<usize>, String)> {
    let value: serde_json::Value =
        serde_json::from_str(text).map_err(|e| (Some(e.line()), format!("invalid JSON: {e}")))?;
    let array = match &value {
        serde_json::Value::Array(a) => a,
        serde_json::Value::Object(o) => match o.get("points") {
            Some(serde_json::Value::Array(a)) => a,
            _ => {
                return Err((
                    None,
                    "expected [[x, y], …] or {\"points\": [[x, y], …]}".into(),
                ))
            }
        },
        _ => {
            return Err((
                None,
                "expected [[x, y], …] or {\"points\": [[x, y], …]}".into(),
            ))
        }
    };
    array
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let xy = v
                .as_array()
                .filter(|a| a.len() == 2)
                .and_then(|a| Some([a[0].as_f64()?, a[1].as_f64()?]));
            match xy {
                Some([x, y]) if x.is_finite() && y.is_finite() => Ok(Point2::new(x, y)),
                _ => Err((
                    None,
                    format!(
                        "point {i} is {}; expected [x, y] with two finite numbers",
                        shorten(&v.to_string())
                    ),
                )),
            }
        })
        .collect()
}

/// The text of a point file in `format`.
pub fn format_points(points: &[Point2], format: PointFormat) -> String {
    use std::fmt::Write;
    let mut s = String::with_capacity(24 * points.len() + 40);
    match format {
        PointFormat::Pts => {
            let _ = writeln!(s, "version: 1\nn_points: {}\n{{", points.len());
            points.iter().for_each(|p| {
                let _ = writeln!(s, "{} {}", p.x, p.y);
            });
            s.push_str("}\n");
        }
        PointFormat::Text => points.iter().for_each(|p| {
            let _ = writeln!(s, "{} {}", p.x, p.y);
        }),
        PointFormat::Json => {
            let rows: Vec<String> = points
                .iter()
                .map(|p| format!("[{}, {}]", json_number(p.x), json_number(p.y)))
                .collect();
            let _ = writeln!(s, "[{}]", rows.join(", "));
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn text(s: &str) -> Result<Vec<Point2>, PointsError> {
        parse_points(s, PointFormat::Text, "f.txt")
    }

    #[test]
    fn text_formats() {
        assert_eq!(
            text("x y\n1 2\n3\t4 # c\n").unwrap(),
            vec![Point2::new(1.0, 2.0), Point2::new(3.0, 4.0)]
        );
        assert_eq!(
            text("1,2\n\n -3 , 4e2\n").unwrap()[1],
            Point2::new(-3.0, 400.0)
        );
        assert_eq!(text("1 2 3\n").unwrap_err().line, Some(1));
        assert_eq!(
            text("1 2\nnan 3\n").unwrap_err().to_string(),
            "f.txt:2: 'nan' is not finite; expected a finite coordinate"
        );
        assert_eq!(text("1 2\ninf 3\n").unwrap_err().line, Some(2));
        assert_eq!(
            text("# only a comment\n").unwrap_err().to_string(),
            "f.txt: no points; expected at least one point"
        );
        assert_eq!(text("x,y\nx,y\n").unwrap_err().line, Some(2));
    }

    #[test]
    fn pts_format() {
        let ok = "version: 1\nn_points: 2\n{\n1 2\n3 4\n}\n";
        assert_eq!(
            parse_points(ok, PointFormat::Pts, "a.pts").unwrap().len(),
            2
        );
        let short = "version: 1\nn_points: 3\n{\n1 2\n3 4\n}\n";
        assert_eq!(
            parse_points(short, PointFormat::Pts, "a.pts")
                .unwrap_err()
                .to_string(),
            "a.pts:6: found 2 points; n_points says 3"
        );
        let open = "version: 1\nn_points: 1\n{\n1 2\n";
        assert!(parse_points(open, PointFormat::Pts, "a.pts")
            .unwrap_err()
            .message
            .contains("missing closing"));
        let huge = "version: 1\nn_points: 18446744073709551615\n{\n1 2\n}\n";
        assert!(parse_points(huge, PointFormat::Pts, "a.pts")
            .unwrap_err()
            .message
            .contains("found 1 points"));
        let v2 = "version: 2\nn_points: 1\n{\n1 2\n}\n";
        assert_eq!(
            parse_points(v2, PointFormat::Pts, "a.pts")
                .unwrap_err()
                .line,
            Some(1)
        );
        let twice = "version: 1\nn_points: 1\nn_points: 2\n{\n1 2\n}\n";
        assert_eq!(
            parse_points(twice, PointFormat::Pts, "a.pts")
                .unwrap_err()
                .line,
            Some(3)
        );
        assert_eq!(
            parse_points("\u{feff}1 2\n", PointFormat::Text, "bom.txt").unwrap(),
            vec![Point2::new(1.0, 2.0)]
        );
        let bad = "version: 1\nn_points: 1\n{\n1 y\n}\n";
        assert_eq!(
            parse_points(bad, PointFormat::Pts, "a.pts")
                .unwrap_err()
                .line,
            Some(4)
        );
    }

    #[test]
    fn json_format_and_round_trip() {
        let pts = vec![Point2::new(0.1, 2.0), Point2::new(-3.0, 1e-9)];
        for f in [PointFormat::Json, PointFormat::Pts, PointFormat::Text] {
            assert_eq!(parse_points(&format_points(&pts, f), f, "x").unwrap(), pts);
        }
        let obj = r#"{"points": [[1, 2], [3, 4]], "triangles": []}"#;
        assert_eq!(
            parse_points(obj, PointFormat::Json, "o.json")
                .unwrap()
                .len(),
            2
        );
        let bad = parse_points("[[1, 2], [3]]", PointFormat::Json, "b.json").unwrap_err();
        assert_eq!(
            bad.to_string(),
            "b.json: point 1 is [3]; expected [x, y] with two finite numbers"
        );
        assert_eq!(
            parse_points("[[1, 2],\n [3, 4]", PointFormat::Json, "c.json")
                .unwrap_err()
                .line,
            Some(2)
        );
    }
}
