//! The model file: [safetensors](https://huggingface.co/docs/safetensors), readable from
//! Python with `safetensors.numpy.load_file` or with nothing but `json` and `numpy`.
//!
//! Layout: an 8-byte little-endian u64 N, then N bytes of JSON header (UTF-8, padded with
//! spaces to a multiple of 8), then the tensor data, little-endian, row-major. The header
//! maps each tensor name to `{"dtype", "shape", "data_offsets": [begin, end]}` (offsets into
//! the data that follows the header; the tensors tile it without gaps or overlaps), and
//! `"__metadata__"` to a map of strings.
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
use serde_json::{json, Map, Value};

/// The `format_version` of a model without an expression basis.
pub const FORMAT_VERSION: &str = "1";
/// The `format_version` of a model with an expression basis.
pub const FORMAT_VERSION_EXPRESSION: &str = "2";

enum Data<'a> {
    F32(&'a [f32]),
    F64(&'a [f64]),
    U32(&'a [u32]),
}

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
    let mut header = Map::new();
    let version = if expression {
        FORMAT_VERSION_EXPRESSION
    } else {
        FORMAT_VERSION
    };
    header.insert(
        "__metadata__".into(),
        json!({
            "format": "morphkit-face-model",
            "format_version": version,
            "units": model.units,
            "aligned": model.is_aligned().to_string(),
            "shape_total_variance": model.shape.total_variance.to_string(),
            "color_total_variance": model.color.total_variance.to_string(),
            "coefficients": "standard deviations: S = shape_mean + sum_i alpha_i shape_sigma_i shape_basis_i, prior exp(-|alpha|^2/2); the same for colour",
            "training_files": serde_json::to_string(&model.training_files).expect("strings serialise"),
        }),
    );
    let meta = header["__metadata__"]
        .as_object_mut()
        .expect("the metadata is an object");
    if expression {
        meta.insert(
            "expression_total_variance".into(),
            model.expression.total_variance.to_string().into(),
        );
    }
    if !model.source.is_empty() {
        meta.insert("source".into(), model.source.clone().into());
    }
    let mut offset = 0usize;
    for (name, shape, data) in &tensors {
        let (dtype, bytes) = match data {
            Data::F32(d) => ("F32", 4 * d.len()),
            Data::F64(d) => ("F64", 8 * d.len()),
            Data::U32(d) => ("U32", 4 * d.len()),
        };
        header.insert(
            (*name).into(),
            json!({"dtype": dtype, "shape": shape, "data_offsets": [offset, offset + bytes]}),
        );
        offset += bytes;
    }
    let mut text = Value::Object(header).to_string().into_bytes();
    while text.len() % 8 != 0 {
        text.push(b' ');
    }
    let mut out = Vec::with_capacity(8 + text.len() + offset);
    out.extend_from_slice(&(text.len() as u64).to_le_bytes());
    out.extend_from_slice(&text);
    for (_, _, data) in &tensors {
        match data {
            Data::F32(d) => d
                .iter()
                .for_each(|v| out.extend_from_slice(&v.to_le_bytes())),
            Data::F64(d) => d
                .iter()
                .for_each(|v| out.extend_from_slice(&v.to_le_bytes())),
            Data::U32(d) => d
                .iter()
                .for_each(|v| out.extend_from_slice(&v.to_le_bytes())),
        }
    }
    out
}

struct Tensor<'a> {
    dtype: String,
    shape: Vec<usize>,
    bytes: &'a [u8],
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
    if bytes.len() < 8 {
        return Err(err(format!(
            "{} bytes: too short for a safetensors file (8-byte header length)",
            bytes.len()
        )));
    }
    let n = u64::from_le_bytes(bytes[..8].try_into().expect("8 bytes"));
    if n > (bytes.len() - 8) as u64 {
        return Err(err(format!(
            "header length {n} is larger than the rest of the file ({} bytes): truncated or not a safetensors file",
            bytes.len() - 8
        )));
    }
    let header_end = 8 + n as usize;
    let header: Value = std::str::from_utf8(&bytes[8..header_end])
        .ok()
        .and_then(|t| serde_json::from_str(t).ok())
        .ok_or_else(|| err("the header is not valid UTF-8 JSON".into()))?;
    let Value::Object(header) = header else {
        return Err(err("the header is not a JSON object".into()));
    };
    let data = &bytes[header_end..];
    let mut tensors = std::collections::HashMap::new();
    let mut ranges = Vec::new();
    let mut metadata = Map::new();
    for (name, v) in &header {
        if name == "__metadata__" {
            metadata = v
                .as_object()
                .cloned()
                .ok_or_else(|| err("__metadata__ is not an object".into()))?;
            continue;
        }
        let terr = |m: &str| err(format!("tensor {name}: {m}"));
        let dtype = v
            .get("dtype")
            .and_then(Value::as_str)
            .ok_or_else(|| terr("no \"dtype\""))?
            .to_string();
        let shape: Vec<usize> = v
            .get("shape")
            .and_then(Value::as_array)
            .and_then(|a| a.iter().map(|d| d.as_u64().map(|d| d as usize)).collect())
            .ok_or_else(|| terr("\"shape\" is not a list of non-negative integers"))?;
        let off: Vec<u64> = v
            .get("data_offsets")
            .and_then(Value::as_array)
            .and_then(|a| a.iter().map(Value::as_u64).collect())
            .filter(|o: &Vec<u64>| o.len() == 2)
            .ok_or_else(|| terr("\"data_offsets\" is not [begin, end]"))?;
        let (b, e) = (off[0], off[1]);
        if b > e || e > data.len() as u64 {
            return Err(terr(&format!(
                "data_offsets [{b}, {e}] lie outside the {} data bytes (truncated file?)",
                data.len()
            )));
        }
        let size = match dtype.as_str() {
            "F32" | "U32" | "I32" => 4,
            "F64" => 8,
            other => {
                return Err(terr(&format!(
                    "dtype {other} is not supported (F32, F64, U32, I32)"
                )))
            }
        };
        let count = shape
            .iter()
            .try_fold(1usize, |a, &d| a.checked_mul(d))
            .ok_or_else(|| terr("shape overflows"))?;
        if count.checked_mul(size) != Some((e - b) as usize) {
            return Err(terr(&format!(
                "shape {shape:?} of {dtype} needs {} bytes, but data_offsets span {}",
                count * size,
                e - b
            )));
        }
        ranges.push((b, e, name.clone()));
        tensors.insert(
            name.clone(),
            Tensor {
                dtype,
                shape,
                bytes: &data[b as usize..e as usize],
            },
        );
    }
    ranges.sort();
    let mut at = 0;
    for (b, e, name) in &ranges {
        if *b != at {
            return Err(err(format!(
                "tensor {name}: data starts at {b}, expected {at} (gap or overlap)"
            )));
        }
        at = *e;
    }
    if at != data.len() as u64 {
        return Err(err(format!(
            "{} bytes after the last tensor",
            data.len() as u64 - at
        )));
    }
    let meta = |key: &str| metadata.get(key).and_then(Value::as_str);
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
    let get = |name: &str| {
        tensors
            .get(name)
            .ok_or_else(|| err(format!("tensor {name} is missing")))
    };
    let floats =
        |name: &str, shape: &[Option<usize>]| -> Result<(Vec<f64>, Vec<usize>), FaceError> {
            let t = get(name)?;
            check_shape(t, name, shape).map_err(err)?;
            let v: Vec<f64> = match t.dtype.as_str() {
                "F32" => t
                    .bytes
                    .chunks_exact(4)
                    .map(|c| f32::from_le_bytes(c.try_into().unwrap()) as f64)
                    .collect(),
                "F64" => t
                    .bytes
                    .chunks_exact(8)
                    .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
                    .collect(),
                d => {
                    return Err(err(format!(
                        "tensor {name}: dtype {d}, expected F32 or F64"
                    )))
                }
            };
            if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                return Err(err(format!("tensor {name}: value {i} is not finite")));
            }
            Ok((v, t.shape.clone()))
        };
    // Means and bases straight to f32 (the in-memory type), without an f64 copy.
    let floats32 =
        |name: &str, shape: &[Option<usize>]| -> Result<(Vec<f32>, Vec<usize>), FaceError> {
            let t = get(name)?;
            check_shape(t, name, shape).map_err(err)?;
            let v: Vec<f32> = match t.dtype.as_str() {
                "F32" => t
                    .bytes
                    .chunks_exact(4)
                    .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
                    .collect(),
                "F64" => t
                    .bytes
                    .chunks_exact(8)
                    .map(|c| f64::from_le_bytes(c.try_into().unwrap()) as f32)
                    .collect(),
                d => {
                    return Err(err(format!(
                        "tensor {name}: dtype {d}, expected F32 or F64"
                    )))
                }
            };
            if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                return Err(err(format!(
                    "tensor {name}: value {i} is not finite (as f32)"
                )));
            }
            Ok((v, t.shape.clone()))
        };
    let ints = |name: &str, shape: &[Option<usize>], below: usize| -> Result<Vec<u32>, FaceError> {
        let t = get(name)?;
        check_shape(t, name, shape).map_err(err)?;
        let v: Vec<i64> = match t.dtype.as_str() {
            "U32" => t
                .bytes
                .chunks_exact(4)
                .map(|c| u32::from_le_bytes(c.try_into().unwrap()) as i64)
                .collect(),
            "I32" => t
                .bytes
                .chunks_exact(4)
                .map(|c| i32::from_le_bytes(c.try_into().unwrap()) as i64)
                .collect(),
            d => {
                return Err(err(format!(
                    "tensor {name}: dtype {d}, expected U32 or I32"
                )))
            }
        };
        if let Some(i) = v.iter().position(|&x| x < 0 || x as usize >= below) {
            return Err(err(format!(
                "tensor {name}: entry {i} is vertex {}, but the model has {below} vertices",
                v[i]
            )));
        }
        Ok(v.into_iter().map(|x| x as u32).collect())
    };
    let (shape_mean, s) = floats32("shape_mean", &[None])?;
    let d = s[0];
    if d % 3 != 0 || d == 0 {
        return Err(err(format!(
            "tensor shape_mean: {d} values, expected 3 per vertex"
        )));
    }
    let pca_of = |prefix: &str, mean: Vec<f32>| -> Result<Pca, FaceError> {
        let (basis, bs) = floats32(&format!("{prefix}_basis"), &[None, Some(d)])?;
        let (sigma, _) = floats(&format!("{prefix}_sigma"), &[Some(bs[0])])?;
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
    let (color_mean, _) = floats32("color_mean", &[Some(d)])?;
    let color = pca_of("color", color_mean)?;
    let expression = if has_expression {
        pca_of("expression", vec![0.0; d])?
    } else {
        Pca::empty()
    };
    let tri = ints("triangles", &[None, Some(3)], d / 3)?;
    let landmarks = ints("landmarks", &[None], d / 3)?;
    let (alignment_reference, _) = floats32("alignment_reference", &[None])?;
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
        alignment_reference,
        units: meta("units").unwrap_or("").to_string(),
        training_files,
        source: meta("source").unwrap_or("").to_string(),
    };
    model.validate().map_err(|e| err(e.to_string()))?;
    Ok(model)
}

fn check_shape(t: &Tensor, name: &str, want: &[Option<usize>]) -> Result<(), String> {
    let ok = t.shape.len() == want.len()
        && t.shape
            .iter()
            .zip(want)
            .all(|(s, w)| w.is_none_or(|w| *s == w));
    if ok {
        Ok(())
    } else {
        let want: Vec<String> = want
            .iter()
            .map(|w| w.map_or("*".into(), |w| w.to_string()))
            .collect();
        Err(format!(
            "tensor {name}: shape {:?}, expected [{}]",
            t.shape,
            want.join(", ")
        ))
    }
}
