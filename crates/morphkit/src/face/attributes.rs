//! Attribute directions (Blanz & Vetter 1999, §4.2): from faces Sᵢ, Tᵢ with labels μᵢ (say
//! "weight"), the direction in which the label grows,
//!
//! ΔS = Σᵢ (μᵢ − μ̄)(Sᵢ − S̄) / Σᵢ (μᵢ − μ̄)²,   ΔT = Σᵢ (μᵢ − μ̄)(Tᵢ − T̄) / Σᵢ (μᵢ − μ̄)².
//!
//! **Sign convention**: adding +ΔS moves a face towards *higher* labels (the lecture writes
//! S̄ − Sᵢ, the opposite sign). Labels are centred, and the sum is divided by Σ(μᵢ − μ̄)², so
//! ΔS is the least-squares slope of the shapes on the label: S + a·ΔS is the face with its
//! label raised by a (in label units). The same direction in coefficient space is
//! δαᵢ = sᵢ·ΔS / σᵢ (δβᵢ = tᵢ·ΔT / ρᵢ), the projection of ΔS onto the model.
//! Faces are aligned to the model's alignment reference first when the model was built
//! aligned. O(m · n · k).
//!
//! The labels file is CSV: a header line `file,NAME1,NAME2,…`, then one line per face: the
//! mesh's file name (relative to the faces folder) and one number per column.
//!
//! The direction file is JSON: `{"attribute": NAME, "vertices": n, "faces": m,
//! "label_mean": μ̄, "label_std": s, "shape": [3n], "color": [3n], "shape_coefficients": [k],
//! "color_coefficients": [k′]}`.

use super::model::Coefficients;
use super::{FaceError, FaceModel};
use crate::mesh::Mesh;
use serde_json::{json, Value};

/// A labels table.
#[derive(Clone, Debug, PartialEq)]
pub struct Labels {
    /// The column names after `file`.
    pub columns: Vec<String>,
    /// (file name, one value per column).
    pub rows: Vec<(String, Vec<f64>)>,
    /// The labels file, for errors.
    pub source: String,
}

impl Labels {
    /// Parses CSV text (see the module docs); `file` names it in errors.
    pub fn parse(text: &str, file: &str) -> Result<Labels, FaceError> {
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
        let (_, head) = lines.next().ok_or_else(|| {
            FaceError::file(file, "empty labels file; expected a header `file,NAME,…`")
        })?;
        let head: Vec<String> = head.split(',').map(|s| s.trim().to_string()).collect();
        if head.len() < 2 {
            return Err(FaceError::file(
                file,
                "line 1: the header needs a file column and at least one label column",
            ));
        }
        let mut rows = Vec::new();
        for (i, line) in lines {
            let cells: Vec<&str> = line.split(',').map(str::trim).collect();
            if cells.len() != head.len() {
                return Err(FaceError::file(
                    file,
                    format!(
                        "line {}: {} fields, expected {} like the header",
                        i + 1,
                        cells.len(),
                        head.len()
                    ),
                ));
            }
            let values = cells[1..]
                .iter()
                .zip(&head[1..])
                .map(|(c, h)| {
                    c.parse::<f64>()
                        .ok()
                        .filter(|v| v.is_finite())
                        .ok_or_else(|| {
                            FaceError::file(
                                file,
                                format!("line {}: column {h}: {c:?} is not a finite number", i + 1),
                            )
                        })
                })
                .collect::<Result<Vec<f64>, _>>()?;
            rows.push((cells[0].to_string(), values));
        }
        if rows.is_empty() {
            return Err(FaceError::file(file, "no faces after the header"));
        }
        Ok(Labels {
            columns: head[1..].to_vec(),
            rows,
            source: file.to_string(),
        })
    }

    /// Reads a labels file.
    pub fn read(path: &std::path::Path) -> Result<Labels, FaceError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| FaceError::file(&file, format!("cannot read: {e}")))?;
        Labels::parse(&text, &file)
    }

    /// The values of column `name`, one per row; an error listing the columns if unknown.
    pub fn column(&self, name: &str) -> Result<Vec<f64>, FaceError> {
        let c = self.columns.iter().position(|c| c == name).ok_or_else(|| {
            FaceError::file(
                &self.source,
                format!(
                    "no column {name:?}; the columns are {}",
                    self.columns.join(", ")
                ),
            )
        })?;
        Ok(self.rows.iter().map(|(_, v)| v[c]).collect())
    }
}

/// A learnt attribute direction (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct AttributeDirection {
    pub attribute: String,
    /// ΔS, 3n values (mesh units per label unit).
    pub shape: Vec<f64>,
    /// ΔT, 3n values (colour per label unit).
    pub color: Vec<f64>,
    /// δα, one per shape component.
    pub shape_coefficients: Vec<f64>,
    /// δβ, one per colour component.
    pub color_coefficients: Vec<f64>,
    /// δγ, one per expression component (empty for a model without an expression basis):
    /// with one, (δα, δγ) are the joint least-squares coefficients of ΔS, as in
    /// [`FaceModel::project`].
    pub expression_coefficients: Vec<f64>,
    pub label_mean: f64,
    pub label_std: f64,
    pub faces: usize,
}

/// The direction of `labels` (one per face) in `model`'s frame from registered `faces`.
/// Errors: counts that differ, fewer than 2 faces, labels that are all equal, faces not
/// registered to the model.
pub fn attribute_direction(
    model: &FaceModel,
    faces: &[Mesh],
    labels: &[f64],
    attribute: &str,
) -> Result<AttributeDirection, FaceError> {
    if faces.len() != labels.len() {
        return Err(FaceError::Invalid(format!(
            "{} faces but {} labels",
            faces.len(),
            labels.len()
        )));
    }
    let m = faces.len();
    if m < 2 {
        return Err(FaceError::Invalid(format!(
            "an attribute needs at least 2 labelled faces, got {m}"
        )));
    }
    let mean = labels.iter().sum::<f64>() / m as f64;
    let mu: Vec<f64> = labels.iter().map(|l| l - mean).collect();
    let ss: f64 = mu.iter().map(|u| u * u).sum();
    if ss <= 0.0 {
        return Err(FaceError::Invalid(format!(
            "the labels of {attribute:?} are all equal; there is no direction"
        )));
    }
    let d = model.shape.dim();
    let mut shape = vec![0.0; d];
    let mut color = vec![0.0; d];
    let with_color = faces.iter().all(|f| f.colors.len() == f.positions.len());
    for (i, (f, u)) in faces.iter().zip(&mu).enumerate() {
        model.check_registered(f, &format!("face {i}"))?;
        let a = model.alignment_of(f);
        for (j, p) in f.positions.iter().enumerate() {
            let q = a.apply(*p);
            for k in 0..3 {
                shape[3 * j + k] += u * q[k] / ss;
            }
        }
        if with_color {
            for (j, c) in f.colors.iter().enumerate() {
                for k in 0..3 {
                    color[3 * j + k] += u * c[k] as f64 / ss;
                }
            }
        }
    }
    let coeffs = |p: &super::Pca, v: &[f64]| -> Vec<f64> {
        (0..p.num_components())
            .map(|i| {
                p.component(i)
                    .iter()
                    .zip(v)
                    .map(|(&b, x)| b as f64 * x)
                    .sum::<f64>()
                    / p.sigma[i]
            })
            .collect()
    };
    // With an expression basis, ΔS is shared between identity and expression: solve for both
    // at once (the two bases are not orthogonal to each other).
    let (shape_coefficients, expression_coefficients) = if model.has_expression() {
        let moved: Vec<f64> = model
            .shape
            .mean
            .iter()
            .zip(&shape)
            .map(|(&m, d)| m as f64 + d)
            .collect();
        model.project_with_expression(&moved, 0.0)
    } else {
        (coeffs(&model.shape, &shape), Vec::new())
    };
    Ok(AttributeDirection {
        attribute: attribute.to_string(),
        shape_coefficients,
        expression_coefficients,
        color_coefficients: coeffs(&model.color, &color),
        shape,
        color,
        label_mean: mean,
        label_std: (ss / (m - 1) as f64).sqrt(),
        faces: m,
    })
}

impl AttributeDirection {
    /// The JSON file (see the module docs).
    pub fn to_json(&self) -> String {
        json!({
            "attribute": self.attribute,
            "vertices": self.shape.len() / 3,
            "faces": self.faces,
            "label_mean": self.label_mean,
            "label_std": self.label_std,
            "shape": self.shape,
            "color": self.color,
            "shape_coefficients": self.shape_coefficients,
            "color_coefficients": self.color_coefficients,
            "expression_coefficients": self.expression_coefficients,
        })
        .to_string()
    }

    /// Parses the JSON file `file`.
    pub fn from_json(text: &str, file: &str) -> Result<Self, FaceError> {
        let v: Value = serde_json::from_str(text)
            .map_err(|e| FaceError::file(file, format!("not JSON: {e}")))?;
        let list = |key: &str| -> Result<Vec<f64>, FaceError> {
            v.get(key)
                .and_then(Value::as_array)
                .and_then(|a| {
                    a.iter()
                        .map(|x| x.as_f64().filter(|x| x.is_finite()))
                        .collect()
                })
                .ok_or_else(|| {
                    FaceError::file(
                        file,
                        format!("\"{key}\" is missing or not a list of finite numbers"),
                    )
                })
        };
        let num = |key: &str| v.get(key).and_then(Value::as_f64).unwrap_or(f64::NAN);
        Ok(AttributeDirection {
            attribute: v
                .get("attribute")
                .and_then(Value::as_str)
                .unwrap_or("")
                .to_string(),
            shape: list("shape")?,
            color: list("color")?,
            shape_coefficients: list("shape_coefficients")?,
            color_coefficients: list("color_coefficients")?,
            // Absent in files written before expression bases existed.
            expression_coefficients: match v.get("expression_coefficients") {
                None => Vec::new(),
                Some(_) => list("expression_coefficients")?,
            },
            label_mean: num("label_mean"),
            label_std: num("label_std"),
            faces: v.get("faces").and_then(Value::as_u64).unwrap_or(0) as usize,
        })
    }

    /// Checks that the direction fits `model` (3n values each, at most k coefficients).
    pub fn check(&self, model: &FaceModel, file: &str) -> Result<(), FaceError> {
        let d = model.shape.dim();
        if self.shape.len() != d || self.color.len() != d {
            return Err(FaceError::file(file, format!(
                "the direction has {} shape and {} colour values; the model needs {d} (3 per vertex)",
                self.shape.len(),
                self.color.len()
            )));
        }
        if self.shape_coefficients.len() > model.shape.num_components()
            || self.color_coefficients.len() > model.color.num_components()
            || self.expression_coefficients.len() > model.expression.num_components()
        {
            return Err(FaceError::file(
                file,
                "the direction has more coefficients than the model has components",
            ));
        }
        Ok(())
    }

    /// Applies the direction with `amount` (label units) to the face of `coefficients`: the
    /// mesh is S(α, γ) + amount·ΔS, T(β) + amount·ΔT (in vertex space, so nothing outside the
    /// model's span is lost); the returned coefficients are α + amount·δα, β + amount·δβ and
    /// γ + amount·δγ.
    pub fn apply(
        &self,
        model: &FaceModel,
        coefficients: &Coefficients,
        amount: f64,
    ) -> Result<(Mesh, Coefficients), FaceError> {
        model.instance(coefficients)?; // checks the coefficients
        let s: Vec<f64> = model
            .shape_vector(&coefficients.shape, &coefficients.expression)
            .iter()
            .zip(&self.shape)
            .map(|(s, d)| s + amount * d)
            .collect();
        let t: Vec<f64> = model
            .color
            .reconstruct(&coefficients.color)
            .iter()
            .zip(&self.color)
            .map(|(s, d)| s + amount * d)
            .collect();
        let add = |c: &[f64], d: &[f64]| -> Vec<f64> {
            (0..c.len().max(d.len()))
                .map(|i| c.get(i).unwrap_or(&0.0) + amount * d.get(i).unwrap_or(&0.0))
                .collect()
        };
        let out = Coefficients {
            shape: add(&coefficients.shape, &self.shape_coefficients),
            color: add(&coefficients.color, &self.color_coefficients),
            expression: if self.expression_coefficients.is_empty() {
                coefficients.expression.clone()
            } else {
                add(&coefficients.expression, &self.expression_coefficients)
            },
        };
        Ok((model.mesh_from(&s, &t), out))
    }
}
