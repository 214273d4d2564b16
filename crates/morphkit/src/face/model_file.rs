//! The model file: [safetensors](https://huggingface.co/docs/safetensors), readable from
//! Python with `safetensors.numpy.load_file` or with nothing but `json` and `numpy`.
//!
//! The container is described in [`crate::safetensors`]. The tensors:
//!
//! | tensor | dtype | shape | meaning |
//! |---|---|---|---|
//! | `shape_mean` | F32 | [3n] | S̄ = (x₁, y₁, z₁, x₂, …), in `units` |
//! | `shape_basis` | F32 | [k, 3n] | orthonormal rows sᵢ |
//! | `shape_sigma` | F64 | [k] | σᵢ, decreasing, in `units` |
//! | `color_mean` | F32 | [3n] | T̄ = (r₁, g₁, b₁, …), RGB in [0, 1] |
//! | `color_basis` | F32 | [k′, 3n] | orthonormal rows tᵢ |
//! | `color_sigma` | F64 | [k′] | ρᵢ |
//! | `triangles` | U32 | [t, 3] | vertex ids, counter-clockwise seen from outside as in the training meshes |
//! | `landmarks` | U32 | [l] | landmark vertex ids |
//! | `alignment_reference` | F32 | [3n] or [0] | the shape the training faces were aligned to (similarity Procrustes); empty if not aligned. Align a new face to it before projecting |
//! | `expression_basis` | F32 | [k″, 3n] | version 2 only: orthonormal rows eⱼ of the expression offsets |
//! | `expression_sigma` | F64 | [k″] | version 2 only: τⱼ, decreasing, in `units` |
//! | `uv` | F32 | [n, 2] | optional: texture coordinates (u right, v up, in [0, 1]) per vertex |
//!
//! Metadata: `format` = `morphkit-face-model`, `format_version` = `1` (no expression basis)
//! or `2` (with one: the two tensors above and `expression_total_variance`), `units`,
//! `aligned` (`true`/`false`), `shape_total_variance` and `color_total_variance` (decimal
//! strings), `coefficients` (the convention S = S̄ + Σ αᵢσᵢsᵢ, prior exp(−½‖α‖²)),
//! `training_files` (a JSON list as a string), `source` (optional: where the model came
//! from, e.g. an imported Basel Face Model file). A face is
//! `shape_mean + (alpha * shape_sigma) @ shape_basis [+ (gamma * expression_sigma) @ expression_basis]`.
//! A model without an expression basis is written as version 1, byte for byte as before;
//! the reader accepts both versions, and also F64 means and bases.
//!
//! Reading checks everything — header length, JSON, dtypes, shapes against each other,
//! offsets inside the file and tiling the data, finite values, σ ≥ 0 and decreasing, vertex
//! ids in range — and names the file and the tensor in every error.

use super::pca::Pca;
use super::{FaceError, FaceModel};
use crate::safetensors::{self, Data};

/// The `format_version` of a model without an expression basis.
pub const FORMAT_VERSION: &str = "1";
/// The `format_version` of a model with an expression basis.
pub const FORMAT_VERSION_EXPRESSION: &str = "2";

/// The model as a safetensors file.
pub fn encode_model(model: &FaceModel) -> Vec<u8> {
    let n3 = model.shape.dim();
    let tri: Vec<u32> = model.triangles.iter().flatten().copied().collect();
    let mut tensors: Vec<(&str, Vec<usize>, Data)> = vec![
        ("shape_mean", vec![n3], Data::F32(&model.shape.mean)),
        (
            "shape_basis",
            vec![model.shape.num_components(), n3],
            Data::F32(&model.shape.basis),
        ),
        (
            "shape_sigma",
            vec![model.shape.num_components()],
            Data::F64(&model.shape.sigma),
        ),
        ("color_mean", vec![n3], Data::F32(&model.color.mean)),
        (
            "color_basis",
            vec![model.color.num_components(), n3],
            Data::F32(&model.color.basis),
        ),
        (
            "color_sigma",
            vec![model.color.num_components()],
            Data::F64(&model.color.sigma),
        ),
        ("triangles", vec![model.triangles.len(), 3], Data::U32(&tri)),
        (
            "landmarks",
            vec![model.landmarks.len()],
            Data::U32(&model.landmarks),
        ),
        (
            "alignment_reference",
            vec![model.alignment_reference.len()],
            Data::F32(&model.alignment_reference),
        ),
    ];
    let uv: Vec<f32> = model.uvs.iter().flatten().copied().collect();
    if !uv.is_empty() {
        tensors.push(("uv", vec![model.uvs.len(), 2], Data::F32(&uv)));
    }
    let expression = model.has_expression();
    if expression {
        let e = &model.expression;
        tensors.push((
            "expression_basis",
            vec![e.num_components(), n3],
            Data::F32(&e.basis),
        ));
        tensors.push((
            "expression_sigma",
            vec![e.num_components()],
            Data::F64(&e.sigma),
        ));
    }
    let version = if expression {
        FORMAT_VERSION_EXPRESSION
    } else {
        FORMAT_VERSION
    };
    let numbers = [
        model.shape.total_variance.to_string(),
        model.color.total_variance.to_string(),
        model.expression.total_variance.to_string(),
        serde_json::to_string(&model.training_files).expect("strings serialise"),
    ];
    let mut meta: Vec<(&str, &str)> = vec![
        ("format", "morphkit-face-model"),
        ("format_version", version),
        ("units", &model.units),
        ("aligned", if model.is_aligned() { "true" } else { "false" }),
        ("shape_total_variance", &numbers[0]),
        ("color_total_variance", &numbers[1]),
        ("coefficients", "standard deviations: S = shape_mean + sum_i alpha_i shape_sigma_i shape_basis_i, prior exp(-|alpha|^2/2); the same for colour"),
        ("training_files", &numbers[3]),
    ];
    if expression {
        meta.push(("expression_total_variance", &numbers[2]));
    }
    if !model.source.is_empty() {
        meta.push(("source", &model.source));
    }
    safetensors::encode(&tensors, &meta)
}

/// Reads a model file.
pub fn read_model(path: &std::path::Path) -> Result<FaceModel, FaceError> {
    let file = path.display().to_string();
    let bytes =
        std::fs::read(path).map_err(|e| FaceError::file(&file, format!("cannot read: {e}")))?;
    parse_model(&bytes, &file)
}

/// Parses a model file's bytes; `file` names it in errors.
pub fn parse_model(bytes: &[u8], file: &str) -> Result<FaceModel, FaceError> {
    let err = |m: String| FaceError::file(file, m);
    let f = safetensors::parse(bytes).map_err(|e| err(e.0))?;
    let meta = |key: &str| f.meta(key);
    if meta("format") != Some("morphkit-face-model") {
        return Err(err(
            "not a morphkit face model (__metadata__.format is not \"morphkit-face-model\")".into(),
        ));
    }
    let has_expression = match meta("format_version") {
        Some(FORMAT_VERSION) => false,
        Some(FORMAT_VERSION_EXPRESSION) => true,
        other => {
            return Err(err(format!(
                "format_version {other:?} is not supported (expected {FORMAT_VERSION} or {FORMAT_VERSION_EXPRESSION})"
            )))
        }
    };
    let floats = |name: &str, shape: &[Option<usize>]| -> Result<Vec<f64>, FaceError> {
        f.get(name)
            .and_then(|t| t.f64s(shape))
            .map_err(|e| err(e.0))
    };
    // Means and bases straight to f32 (the in-memory type), without an f64 copy.
    let floats32 = |name: &str, shape: &[Option<usize>]| -> Result<Vec<f32>, FaceError> {
        f.get(name)
            .and_then(|t| t.f32s(shape))
            .map_err(|e| err(e.0))
    };
    let ints = |name: &str, shape: &[Option<usize>], below: usize| -> Result<Vec<u32>, FaceError> {
        f.get(name)
            .and_then(|t| t.u32s(shape, below))
            .map_err(|m| err(format!("{m} (the model has {below} vertices)")))
    };
    let shape_mean = floats32("shape_mean", &[None])?;
    let d = shape_mean.len();
    if d % 3 != 0 || d == 0 {
        return Err(err(format!(
            "tensor shape_mean: {d} values, expected 3 per vertex"
        )));
    }
    let pca_of = |prefix: &str, mean: Vec<f32>| -> Result<Pca, FaceError> {
        let basis = floats32(&format!("{prefix}_basis"), &[None, Some(d)])?;
        let sigma = floats(&format!("{prefix}_sigma"), &[Some(basis.len() / d)])?;
        if let Some(i) =
            (0..sigma.len()).find(|&i| sigma[i] < 0.0 || (i > 0 && sigma[i] > sigma[i - 1]))
        {
            return Err(err(format!(
                "tensor {prefix}_sigma: value {i} ({}) is negative or larger than the one before",
                sigma[i]
            )));
        }
        let key = format!("{prefix}_total_variance");
        let total = meta(&key)
            .and_then(|t| t.parse::<f64>().ok())
            .filter(|t| t.is_finite())
            .ok_or_else(|| err(format!("__metadata__.{key} is missing or not a number")))?;
        Ok(Pca {
            mean,
            basis,
            sigma,
            total_variance: total,
        })
    };
    let shape = pca_of("shape", shape_mean)?;
    let color_mean = floats32("color_mean", &[Some(d)])?;
    let color = pca_of("color", color_mean)?;
    let expression = if has_expression {
        pca_of("expression", vec![0.0; d])?
    } else {
        Pca::empty()
    };
    let tri = ints("triangles", &[None, Some(3)], d / 3)?;
    let landmarks = ints("landmarks", &[None], d / 3)?;
    let alignment_reference = floats32("alignment_reference", &[None])?;
    let uvs: Vec<[f32; 2]> = if f.get("uv").is_ok() {
        let uv = floats32("uv", &[Some(d / 3), Some(2)])?;
        if let Some(i) = uv.iter().position(|v| !v.is_finite()) {
            return Err(err(format!("tensor uv: value {i} is not finite")));
        }
        uv.chunks_exact(2).map(|p| [p[0], p[1]]).collect()
    } else {
        Vec::new()
    };
    let aligned = match meta("aligned") {
        Some("true") => true,
        Some("false") => false,
        other => {
            return Err(err(format!(
                "__metadata__.aligned is {other:?}, expected \"true\" or \"false\""
            )))
        }
    };
    if aligned == alignment_reference.is_empty() || (aligned && alignment_reference.len() != d) {
        return Err(err(format!(
            "tensor alignment_reference: {} values with aligned = {aligned}; expected {}",
            alignment_reference.len(),
            if aligned { d } else { 0 }
        )));
    }
    let training_files = meta("training_files")
        .and_then(|t| serde_json::from_str(t).ok())
        .unwrap_or_default();
    let model = FaceModel {
        shape,
        expression,
        color,
        triangles: tri.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect(),
        landmarks,
        uvs,
        alignment_reference,
        units: meta("units").unwrap_or("").to_string(),
        training_files,
        source: meta("source").unwrap_or("").to_string(),
    };
    model.validate().map_err(|e| err(e.to_string()))?;
    Ok(model)
}
