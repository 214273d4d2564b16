//! Which model vertex each point of a landmark file is.
//!
//! - [`LandmarkMap::MediaPipe468`]: point i is the model's landmark i (for the synthetic
//!   models, vertex i of MediaPipe's canonical face — what `morphkit landmarks` writes).
//! - [`LandmarkMap::Ibug68`]: the 68 iBUG 300-W points. On a model with the 468 MediaPipe
//!   landmarks, point j is landmark [`IBUG68_FROM_MESH`]`[j]` (the correspondence documented
//!   in `landmarks::ibug68`); on a model with 68 landmarks, landmark j. Points 0–16 (the jaw
//!   line) lie on the face's visible outline, not on fixed vertices: they are **contour**
//!   landmarks, re-assigned to the fitted silhouette at every round (see `contour`).
//! - [`LandmarkMap::Vertices`]: any other scheme, from a JSON file
//!   `{"vertices": [v₀, v₁, …], "contour": [i, …]}` (model vertex ids, one per point; the
//!   optional `contour` lists the point indices that slide along the outline), or a bare list
//!   `[v₀, v₁, …]`.

use super::super::{FaceError, FaceModel};
use crate::landmarks::IBUG68_FROM_MESH;
use serde_json::Value;

/// How points of a landmark file correspond to model vertices.
#[derive(Clone, Debug, PartialEq)]
pub enum LandmarkMap {
    MediaPipe468,
    Ibug68,
    /// Vertex ids, one per point, and the indices of the contour points.
    Vertices {
        vertices: Vec<u32>,
        contour: Vec<usize>,
    },
}

/// One landmark: point `point` of the file is model vertex `vertex`; a contour landmark's
/// vertex is only the starting guess.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Correspondence {
    pub point: usize,
    pub vertex: u32,
    pub contour: bool,
}

/// The iBUG 68 points on the jaw line (contour landmarks).
pub const IBUG68_CONTOUR: std::ops::Range<usize> = 0..17;

impl LandmarkMap {
    /// `mediapipe468`, `ibug68`, or the JSON text of a map file (`file` names it in errors).
    pub fn from_json(text: &str, file: &str) -> Result<LandmarkMap, FaceError> {
        let v: Value = serde_json::from_str(text)
            .map_err(|e| FaceError::file(file, format!("not JSON: {e}")))?;
        let ids = |v: &Value, what: &str| -> Result<Vec<u64>, FaceError> {
            let list = v.as_array().ok_or_else(|| {
                FaceError::file(file, format!("\"{what}\" must be a list of integers"))
            })?;
            list.iter()
                .enumerate()
                .map(|(i, x)| {
                    x.as_u64().ok_or_else(|| {
                        FaceError::file(
                            file,
                            format!("\"{what}\"[{i}] is not a non-negative integer"),
                        )
                    })
                })
                .collect()
        };
        let (vertices, contour) = match &v {
            Value::Array(_) => (ids(&v, "vertices")?, Vec::new()),
            Value::Object(o) => {
                let vertices = o.get("vertices").ok_or_else(|| {
                    FaceError::file(file, "expected {\"vertices\": [...], \"contour\": [...]}")
                })?;
                let contour = match o.get("contour") {
                    None => Vec::new(),
                    Some(c) => ids(c, "contour")?,
                };
                (ids(vertices, "vertices")?, contour)
            }
            _ => {
                return Err(FaceError::file(
                    file,
                    "expected a list of vertex ids or {\"vertices\": [...]}",
                ))
            }
        };
        if let Some(&c) = contour.iter().find(|&&c| c as usize >= vertices.len()) {
            return Err(FaceError::file(
                file,
                format!(
                    "contour point {c}, but there are {} vertices",
                    vertices.len()
                ),
            ));
        }
        let vertices = vertices
            .into_iter()
            .map(|v| {
                u32::try_from(v)
                    .map_err(|_| FaceError::file(file, format!("vertex id {v} is too large")))
            })
            .collect::<Result<_, _>>()?;
        Ok(LandmarkMap::Vertices {
            vertices,
            contour: contour.into_iter().map(|c| c as usize).collect(),
        })
    }

    /// The name for messages and the fit file.
    pub fn name(&self) -> &'static str {
        match self {
            LandmarkMap::MediaPipe468 => "mediapipe468",
            LandmarkMap::Ibug68 => "ibug68",
            LandmarkMap::Vertices { .. } => "vertices",
        }
    }

    /// How many points a landmark file for this map has.
    pub fn num_points(&self) -> usize {
        match self {
            LandmarkMap::MediaPipe468 => 468,
            LandmarkMap::Ibug68 => 68,
            LandmarkMap::Vertices { vertices, .. } => vertices.len(),
        }
    }

    /// The built-in map of a landmark file of `num_points` points: 468 → MediaPipe's face
    /// mesh, 68 → ibug's 68 points, else none (a map file is needed).
    ///
    /// ```
    /// use morphkit::face::fit::LandmarkMap;
    /// assert_eq!(LandmarkMap::for_count(68).unwrap().name(), "ibug68");
    /// assert!(LandmarkMap::for_count(5).is_none());
    /// ```
    pub fn for_count(num_points: usize) -> Option<LandmarkMap> {
        match num_points {
            468 => Some(LandmarkMap::MediaPipe468),
            68 => Some(LandmarkMap::Ibug68),
            _ => None,
        }
    }

    /// The correspondences of a file of `num_points` points to `model`'s vertices; errors if
    /// the count does not match the map or the model lacks the landmarks the map needs.
    pub fn resolve(
        &self,
        model: &FaceModel,
        num_points: usize,
    ) -> Result<Vec<Correspondence>, FaceError> {
        let want = self.num_points();
        if num_points != want {
            return Err(FaceError::Invalid(format!(
                "{num_points} landmarks, but the {} map has {want} points",
                self.name()
            )));
        }
        let n = model.num_vertices();
        let landmark = |i: usize| -> Result<u32, FaceError> {
            model.landmarks.get(i).copied().ok_or_else(|| {
                FaceError::Invalid(format!(
                    "the {} map needs model landmark {i}, but the model has {} landmarks",
                    self.name(),
                    model.landmarks.len()
                ))
            })
        };
        let list: Vec<Correspondence> = match self {
            LandmarkMap::MediaPipe468 => (0..468)
                .map(|i| {
                    Ok(Correspondence {
                        point: i,
                        vertex: landmark(i)?,
                        contour: false,
                    })
                })
                .collect::<Result<_, FaceError>>()?,
            LandmarkMap::Ibug68 => {
                let direct = model.landmarks.len() == 68;
                (0..68)
                    .map(|j| {
                        Ok(Correspondence {
                            point: j,
                            vertex: landmark(if direct { j } else { IBUG68_FROM_MESH[j] })?,
                            contour: IBUG68_CONTOUR.contains(&j),
                        })
                    })
                    .collect::<Result<_, FaceError>>()?
            }
            LandmarkMap::Vertices { vertices, contour } => vertices
                .iter()
                .enumerate()
                .map(|(i, &v)| Correspondence {
                    point: i,
                    vertex: v,
                    contour: contour.contains(&i),
                })
                .collect(),
        };
        if let Some(c) = list.iter().find(|c| c.vertex as usize >= n) {
            return Err(FaceError::Invalid(format!(
                "landmark {} is vertex {}, but the model has {n} vertices",
                c.point, c.vertex
            )));
        }
        Ok(list)
    }
}

impl std::str::FromStr for LandmarkMap {
    type Err = FaceError;
    /// `mediapipe468` or `ibug68` (a map file is read with [`LandmarkMap::from_json`]).
    fn from_str(s: &str) -> Result<Self, FaceError> {
        match s {
            "mediapipe468" => Ok(LandmarkMap::MediaPipe468),
            "ibug68" => Ok(LandmarkMap::Ibug68),
            _ => Err(FaceError::Invalid(format!(
                "landmark map '{s}': expected mediapipe468, ibug68 or a MAP.json file"
            ))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn map_files_parse_and_bad_ones_say_why() {
        let m =
            LandmarkMap::from_json(r#"{"vertices": [4, 9, 2], "contour": [0]}"#, "m.json").unwrap();
        assert_eq!(
            m,
            LandmarkMap::Vertices {
                vertices: vec![4, 9, 2],
                contour: vec![0]
            }
        );
        assert_eq!(
            LandmarkMap::from_json("[1, 2]", "m.json")
                .unwrap()
                .num_points(),
            2
        );
        for (text, says) in [
            ("{", "not JSON"),
            (r#"{"vertices": [1, -2]}"#, "\"vertices\"[1]"),
            (r#"{"vertices": [1], "contour": [3]}"#, "contour point 3"),
            ("7", "expected a list"),
        ] {
            let e = LandmarkMap::from_json(text, "m.json")
                .unwrap_err()
                .to_string();
            assert!(e.contains("m.json") && e.contains(says), "{e}");
        }
    }
}
