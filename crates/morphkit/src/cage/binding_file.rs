//! The cage binding file: a [safetensors](crate::safetensors) file holding the rest cage and
//! the weights of a [`Binding`] (dense, sparse or compressed storage); see the README's "Cage
//! binding file" section for its tensors and metadata. Dense and sparse files are
//! `format_version` 1, compressed ones 2; this code reads both. Every malformed file is a
//! [`CageError::File`] naming the file and what was wrong.

use super::binding::{Binding, Weights};
use super::compressed_weights::CompressedWeights;
use super::{Cage3, CageError};
use crate::number_text::shorten;
use crate::safetensors::{self, Data};

/// The `format` metadata of a binding file.
pub const FORMAT: &str = "morphkit-cage-binding";
/// The `format_version` of dense and sparse binding files.
pub const FORMAT_VERSION: &str = "1";
/// The `format_version` of compressed binding files (this code reads both).
pub const FORMAT_VERSION_COMPRESSED: &str = "2";

impl Binding {
    /// The binding as a safetensors file (see the README's "Cage binding file").
    pub fn encode(&self) -> Vec<u8> {
        let verts: Vec<f64> = self.cage.vertices.iter().flatten().copied().collect();
        let tris: Vec<u32> = self.cage.triangles.iter().flatten().copied().collect();
        let nv = self.cage.vertices.len();
        let nt = self.cage.triangles.len();
        let mut tensors = vec![
            ("cage_vertices", vec![nv, 3], Data::F64(&verts)),
            ("cage_triangles", vec![nt, 3], Data::U32(&tris)),
        ];
        let dropped = [self.dropped[0].to_string(), self.dropped[1].to_string()];
        let counts: Vec<u32>;
        match &self.weights {
            Weights::Dense(w) => {
                tensors.push(("weights", vec![self.points, self.columns], Data::F32(w)))
            }
            Weights::Sparse {
                offsets,
                columns,
                values,
            } => {
                // Per-point counts (each ≤ K) rather than offsets, so U32 always suffices.
                counts = offsets.windows(2).map(|w| (w[1] - w[0]) as u32).collect();
                tensors.push(("weights_counts", vec![counts.len()], Data::U32(&counts)));
                tensors.push(("weights_columns", vec![columns.len()], Data::U32(columns)));
                tensors.push(("weights_values", vec![values.len()], Data::F32(values)));
            }
            Weights::Compressed(c) => tensors.extend(c.tensors()),
        }
        let points = self.points.to_string();
        let columns = self.columns.to_string();
        let block;
        let mut metadata = vec![
            ("format", FORMAT),
            ("format_version", FORMAT_VERSION),
            ("coordinates", &self.coordinates),
            ("points", &points),
            ("columns", &columns),
            ("storage", self.storage().name()),
            ("dropped_vertex_weight", &dropped[0]),
            ("dropped_face_weight", &dropped[1]),
        ];
        if let Some(sum) = &self.points_sha256 {
            metadata.push(("points_sha256", sum.as_str()));
        }
        if let Weights::Compressed(c) = &self.weights {
            // Version 1 readers do not know this storage; dense and sparse files stay "1".
            metadata[1].1 = FORMAT_VERSION_COMPRESSED;
            block = c.block().to_string();
            metadata.push(("block_size", &block));
        }
        safetensors::encode(&tensors, &metadata)
    }

    /// Parses a binding file's bytes; `file` names it in errors.
    pub fn parse(bytes: &[u8], file: &str) -> Result<Binding, CageError> {
        let err = |m: String| CageError::File {
            file: file.to_string(),
            message: m,
        };
        let f = safetensors::parse(bytes).map_err(|e| err(e.0))?;
        if f.meta("format") != Some(FORMAT) {
            return Err(err(format!(
                "not a morphkit cage binding (__metadata__.format is not \"{FORMAT}\")"
            )));
        }
        let version = f.meta("format_version");
        if version != Some(FORMAT_VERSION) && version != Some(FORMAT_VERSION_COMPRESSED) {
            let found = match version {
                Some(v) => format!("format_version \"{}\" is not supported", shorten(v)),
                None => "__metadata__.format_version is missing".to_string(),
            };
            return Err(err(format!(
                "{found}; expected {FORMAT_VERSION} or {FORMAT_VERSION_COMPRESSED}",
            )));
        }
        let number = |key: &str| -> Result<f64, CageError> {
            f.meta(key)
                .and_then(|t| t.parse::<f64>().ok())
                .filter(|v| v.is_finite() && *v >= 0.0)
                .ok_or_else(|| err(format!("__metadata__.{key} is missing or not a number ≥ 0")))
        };
        let points = number("points")? as usize;
        let columns = number("columns")? as usize;
        let dropped = [
            number("dropped_vertex_weight")?,
            number("dropped_face_weight")?,
        ];
        let verts = f
            .get("cage_vertices")
            .and_then(|t| t.f64s(&[None, Some(3)]))
            .map_err(|e| err(e.0))?;
        let nv = verts.len() / 3;
        let tris = f
            .get("cage_triangles")
            .and_then(|t| t.u32s(&[None, Some(3)], nv))
            .map_err(|e| err(e.0))?;
        let weights = match f.meta("storage") {
            Some("dense") => Weights::Dense(
                f.get("weights")
                    .and_then(|t| t.f32s(&[Some(points), Some(columns)]))
                    .map_err(|e| err(e.0))?,
            ),
            Some("sparse") => {
                let counts = f
                    .get("weights_counts")
                    .and_then(|t| t.u32s(&[Some(points)], columns + 1))
                    .map_err(|e| err(e.0))?;
                let columns_t = f
                    .get("weights_columns")
                    .and_then(|t| t.u32s(&[None], columns))
                    .map_err(|e| err(e.0))?;
                let values = f
                    .get("weights_values")
                    .and_then(|t| t.f32s(&[Some(columns_t.len())]))
                    .map_err(|e| err(e.0))?;
                let mut offsets = Vec::with_capacity(points + 1);
                offsets.push(0u64);
                for &c in &counts {
                    offsets.push(offsets.last().unwrap() + c as u64);
                }
                if offsets.last().map(|&o| o as usize) != Some(values.len()) {
                    return Err(err(format!(
                        "tensor weights_counts: the counts add up to {}, but there are {} weights",
                        offsets.last().unwrap(),
                        values.len()
                    )));
                }
                Weights::Sparse {
                    offsets,
                    columns: columns_t,
                    values,
                }
            }
            Some("compressed") => {
                if version != Some(FORMAT_VERSION_COMPRESSED) {
                    return Err(err(format!(
                        "__metadata__.storage is \"compressed\", which needs format_version {FORMAT_VERSION_COMPRESSED}, not {FORMAT_VERSION}"
                    )));
                }
                let block = number("block_size")? as usize;
                Weights::Compressed(
                    CompressedWeights::parse(&f, points, columns, block).map_err(|e| err(e.0))?,
                )
            }
            other => {
                let found = match other {
                    Some(v) => format!("__metadata__.storage \"{}\" is unknown", shorten(v)),
                    None => "__metadata__.storage is missing".to_string(),
                };
                return Err(err(format!(
                    "{found}; expected \"dense\", \"sparse\" or \"compressed\""
                )));
            }
        };
        let points_sha256 = match f.meta("points_sha256") {
            Some(sum) if sum.len() == 64 && sum.bytes().all(|b| b.is_ascii_hexdigit()) => {
                Some(sum.to_ascii_lowercase())
            }
            Some(sum) => {
                return Err(err(format!(
                    "__metadata__.points_sha256 \"{}\" is not a checksum; expected 64 hex digits",
                    shorten(sum)
                )))
            }
            None => None, // written before the checksum was recorded
        };
        let coordinates = f
            .meta("coordinates")
            .ok_or_else(|| err("__metadata__.coordinates is missing".into()))?
            .to_string();
        Ok(Binding {
            coordinates,
            cage: Cage3 {
                vertices: verts.chunks_exact(3).map(|v| [v[0], v[1], v[2]]).collect(),
                triangles: tris.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect(),
            },
            points,
            columns,
            weights,
            dropped,
            points_sha256,
        })
    }
}
