//! The triangulation JSON file: what `morphkit triangulate -o OUT.json` writes.
//!
//! ```json
//! {"points": [[x, y], …], "triangles": [[a, b, c], …], "hull": [i, …],
//!  "halfedges": [e, …], "duplicates": [[i, first], …]}
//! ```
//! - `points`: the input points as given (pixels, y down);
//! - `triangles`: indices into `points`, each triangle ordered so that the orientation
//!   determinant (b − a) × (c − a) on the coordinates as given is positive (clockwise on screen
//!   with y down);
//! - `hull`: the convex-hull vertices in the same orientation;
//! - `halfedges`: twin of half-edge `e` (edge `e % 3` of triangle `e / 3`, from vertex
//!   `e % 3` to the next), −1 on the hull;
//! - `duplicates`: input points merged into an earlier identical one.
//!
//! [`parse_triangles`] reads the `triangles` back (for flipping a given triangulation).

use super::{Triangulation, TriangulationError, EMPTY};
use crate::geom::{orient2d, Point2};
use crate::number_text::json_number;
use std::fmt::Write;

/// The JSON text of triangulation `t` of `points`.
pub fn to_json(points: &[Point2], t: &Triangulation) -> String {
    let mut s = String::with_capacity(48 * points.len() + 40 * t.len() + 64);
    s.push_str("{\"points\": [");
    for (i, p) in points.iter().enumerate() {
        let sep = if i == 0 { "" } else { ", " };
        let _ = write!(s, "{sep}[{}, {}]", json_number(p.x), json_number(p.y));
    }
    s.push_str("],\n\"triangles\": [");
    for (i, [a, b, c]) in t.iter().enumerate() {
        let sep = if i == 0 { "" } else { ", " };
        let _ = write!(s, "{sep}[{a}, {b}, {c}]");
    }
    s.push_str("],\n\"hull\": ");
    join(&mut s, t.hull.iter().map(|v| v.to_string()));
    s.push_str(",\n\"halfedges\": ");
    join(
        &mut s,
        t.halfedges.iter().map(|&e| {
            if e == EMPTY {
                "-1".to_string()
            } else {
                e.to_string()
            }
        }),
    );
    s.push_str(",\n\"duplicates\": ");
    join(
        &mut s,
        t.duplicates
            .iter()
            .map(|d| format!("[{}, {}]", d.index, d.first)),
    );
    s.push_str("}\n");
    s
}

fn join(s: &mut String, items: impl Iterator<Item = String>) {
    s.push('[');
    for (i, item) in items.enumerate() {
        if i > 0 {
            s.push_str(", ");
        }
        s.push_str(&item);
    }
    s.push(']');
}

/// Why a triangles array could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TrianglesError {
    #[error("invalid JSON: {0}")]
    Json(String),
    #[error("no \"triangles\" array")]
    Missing,
    #[error("triangle {index} is {value}; expected [a, b, c] with three point indices")]
    Malformed { index: usize, value: String },
    #[error(transparent)]
    Triangulation(#[from] TriangulationError),
}

/// Reads the `triangles` of a triangulation JSON over `points`. Triangles may be given in
/// either orientation; they are reordered to the positive one. A zero-area triangle, an
/// index out of range or an edge used by more than two triangles is an error.
pub fn parse_triangles(text: &str, points: &[Point2]) -> Result<Triangulation, TrianglesError> {
    let value: serde_json::Value =
        serde_json::from_str(text).map_err(|e| TrianglesError::Json(e.to_string()))?;
    triangles_from_value(&value, points)
}

/// [`parse_triangles`] on an already parsed JSON document.
pub fn triangles_from_value(
    value: &serde_json::Value,
    points: &[Point2],
) -> Result<Triangulation, TrianglesError> {
    let list = value
        .get("triangles")
        .and_then(|v| v.as_array())
        .ok_or(TrianglesError::Missing)?;
    let mut triangles = Vec::with_capacity(3 * list.len());
    for (index, v) in list.iter().enumerate() {
        let malformed = || TrianglesError::Malformed {
            index,
            value: v.to_string(),
        };
        let ids = v
            .as_array()
            .filter(|a| a.len() == 3)
            .ok_or_else(malformed)?;
        let mut tri = [0u32; 3];
        for (slot, id) in tri.iter_mut().zip(ids) {
            *slot = id
                .as_u64()
                .and_then(|i| u32::try_from(i).ok())
                .ok_or_else(malformed)?;
        }
        if let Some(&vertex) = tri.iter().find(|&&i| i as usize >= points.len()) {
            return Err(TriangulationError::BadIndex {
                triangle: index,
                vertex,
                n: points.len(),
            }
            .into());
        }
        let [a, b, c] = tri.map(|i| points[i as usize]);
        let o = orient2d(a, b, c);
        if o == 0.0 {
            return Err(TriangulationError::Degenerate {
                triangle: index,
                a: tri[0],
                b: tri[1],
                c: tri[2],
            }
            .into());
        }
        if o < 0.0 {
            tri.swap(1, 2);
        }
        triangles.extend_from_slice(&tri);
    }
    let mut t = Triangulation::from_triangles(triangles, points.len())?;
    t.duplicates = super::distinct_sites(points).1;
    Ok(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip() {
        let pts = crate::random::uniform(30, 1, 10.0);
        let t = super::super::delaunay(&pts).unwrap();
        let text = to_json(&pts, &t);
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(v["triangles"].as_array().unwrap().len(), t.len());
        let back = parse_triangles(&text, &pts).unwrap();
        assert_eq!(back.triangles, t.triangles);
        assert_eq!(back.halfedges, t.halfedges);
    }

    #[test]
    fn bad_triangles() {
        let pts = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [2.0, 0.0]].map(Point2::from);
        let e = |s: &str| parse_triangles(s, &pts).unwrap_err().to_string();
        assert_eq!(
            e(r#"{"triangles": [[0, 1]]}"#),
            "triangle 0 is [0,1]; expected [a, b, c] with three point indices"
        );
        assert_eq!(
            e(r#"{"triangles": [[0, 1, 9]]}"#),
            "triangle 0 uses vertex 9, but there are only 4 points"
        );
        assert_eq!(
            e(r#"{"triangles": [[0, 1, 3]]}"#),
            "triangle 0 (0, 1, 3) is degenerate (zero area)"
        );
        assert_eq!(e(r#"{"points": []}"#), "no \"triangles\" array");
        // Clockwise input is reoriented.
        let t = parse_triangles(r#"{"triangles": [[0, 2, 1]]}"#, &pts).unwrap();
        assert_eq!(t.triangle(0), [0, 1, 2]);
    }
}
