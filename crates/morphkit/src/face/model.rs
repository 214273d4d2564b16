//! [`FaceModel`]: the morphable model — shape and colour PCA over one triangle mesh — and
//! what it does: make a face from coefficients, draw random faces from the prior, and project
//! a registered mesh onto the model.
//!
//! S = S̄ + Σᵢ αᵢσᵢsᵢ and T = T̄ + Σᵢ βᵢρᵢtᵢ with unit components sᵢ, tᵢ and the training
//! standard deviations σᵢ, ρᵢ: **coefficients are in standard deviations**, and the prior is
//! p(α, β) ∝ exp(−½‖α‖² − ½‖β‖²). An instance costs O(k · n) (in parallel); with k = 199
//! and n = 28k vertices that is a few milliseconds.
//!
//! Projection of a registered mesh (same vertex count and order as the model) minimises
//! ‖S(α) − S‖² + λ‖α‖² (and the same for colours), which for an orthonormal basis has the
//! closed form αᵢ = σᵢ sᵢ·(S − S̄)/(σᵢ² + λ); λ ("prior") is in units of σ², i.e. cm² for
//! shapes of cm: a component whose σᵢ² ≪ λ is pulled to 0, one with σᵢ² ≫ λ is kept. If the
//! model was built from aligned faces, the mesh is first aligned by a similarity to the
//! shape every training face was aligned to ([`FaceModel::alignment_reference`]), and the
//! reconstruction is mapped back into the mesh's frame.
//!
//! **Expression.** A model may also have an expression basis (an imported Basel Face Model
//! has one; a built model has none): a third PCA of expression *offsets* added to the shape,
//! S = S̄ + Σᵢ αᵢσᵢsᵢ + Σⱼ γⱼτⱼeⱼ, with unit eⱼ, standard deviations τⱼ and the same prior
//! exp(−½‖γ‖²); its mean is zero (a file's expression mean is folded into S̄). Expression
//! coefficients work like the others: sampled with them, given in the coefficient file as
//! `"expression"`, kept by `edit`. Projection then solves the joint least squares
//! (BᵀB + λI)c = Bᵀ(S − S̄) for c = (α, γ), B = [σᵢsᵢ | τⱼeⱼ] (the two bases are not
//! orthogonal to each other): O(n (k + k″)²) for the normal equations.
//!
//! ```
//! use morphkit::face::{build_model, BuildOptions, Coefficients};
//! use morphkit::face::synth::Generator;
//! let g = Generator::new(0);
//! let faces: Vec<_> = g.population(1, 6).into_iter().map(|f| f.mesh).collect();
//! // Not aligned, so that projection gives back exactly the sampled coefficients.
//! let options = BuildOptions { align: false, ..Default::default() };
//! let model = build_model(&faces, &options).unwrap();
//! let c = model.sample(3, 1.0);
//! let face = model.instance(&c).unwrap();
//! assert_eq!(face.positions.len(), g.num_vertices());
//! let back = model.project(&face, 0.0).unwrap();
//! assert!((back.coefficients.shape[0] - c.shape[0]).abs() < 1e-4);
//! ```

use super::pca::Pca;
use super::procrustes::{similarity_fit, Similarity};
use super::FaceError;
use crate::mesh::Mesh;
use crate::random::Rng;
use rayon::prelude::*;
use serde_json::{json, Value};

/// A morphable face model.
#[derive(Clone, Debug, PartialEq)]
pub struct FaceModel {
    /// Shape PCA over 3n coordinates (x₁, y₁, z₁, x₂, …).
    pub shape: Pca,
    /// Expression PCA over 3n coordinates, added to the shape (zero mean); `Pca::empty()`
    /// if the model has no expression basis (every built model).
    pub expression: Pca,
    /// Colour PCA over 3n channels (r₁, g₁, b₁, r₂, …), in [0, 1]. k = 0 if the training
    /// meshes had no colours.
    pub color: Pca,
    /// The triangles of every face.
    pub triangles: Vec<[u32; 3]>,
    /// Landmark vertex ids (for the synthetic faces: MediaPipe's 468, ids 0–467).
    pub landmarks: Vec<u32>,
    /// Texture coordinates, one (u, v) per vertex (u right, v up, in [0, 1]; in the file as
    /// `uv`), or empty. Built models on the canonical face's topology get the canonical
    /// face's ([`super::synth::canonical_uvs_for`]).
    pub uvs: Vec<[f32; 2]>,
    /// If the training shapes were aligned (generalised Procrustes) before the PCA: the shape
    /// they were all fitted to, 3n values (close to the mean; in the file as
    /// `alignment_reference`). Empty if they were not aligned.
    pub alignment_reference: Vec<f32>,
    /// The length unit of the shapes ("cm" for the synthetic faces).
    pub units: String,
    /// The training files, in order (may be empty).
    pub training_files: Vec<String>,
    /// Where the model came from if it was not built here (e.g. "Basel Face Model
    /// model2019_bfm.h5"); empty for a built model.
    pub source: String,
}

/// Model coefficients in standard deviations; the JSON file is
/// `{"shape": [α₁, …], "color": [β₁, …], "expression": [γ₁, …]}` (`"expression"` only for
/// a model with an expression basis; written only when not empty). Fewer coefficients than
/// components mean zeros for the rest.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Coefficients {
    pub shape: Vec<f64>,
    pub color: Vec<f64>,
    pub expression: Vec<f64>,
}

impl Coefficients {
    /// `{"shape": [...], "color": [...]}`, plus `"expression": [...]` if there are any.
    pub fn to_json(&self) -> String {
        if self.expression.is_empty() {
            json!({"shape": self.shape, "color": self.color}).to_string()
        } else {
            json!({"shape": self.shape, "color": self.color, "expression": self.expression})
                .to_string()
        }
    }

    /// Parses the JSON file `file` (its name is used in errors).
    pub fn from_json(text: &str, file: &str) -> Result<Self, FaceError> {
        let v: Value = serde_json::from_str(text)
            .map_err(|e| FaceError::file(file, format!("not JSON: {e}")))?;
        let list = |key: &str| -> Result<Vec<f64>, FaceError> {
            match v.get(key) {
                None | Some(Value::Null) => Ok(Vec::new()),
                Some(Value::Array(a)) => a
                    .iter()
                    .enumerate()
                    .map(|(i, x)| {
                        x.as_f64().filter(|x| x.is_finite()).ok_or_else(|| {
                            FaceError::file(
                                file,
                                format!("\"{key}\"[{i}]: {x} is not a finite number"),
                            )
                        })
                    })
                    .collect(),
                Some(other) => Err(FaceError::file(
                    file,
                    format!("\"{key}\" must be a list of numbers, not {other}"),
                )),
            }
        };
        if !v.is_object() {
            return Err(FaceError::file(
                file,
                "expected an object {\"shape\": [...], \"color\": [...]}",
            ));
        }
        Ok(Coefficients {
            shape: list("shape")?,
            color: list("color")?,
            expression: list("expression")?,
        })
    }
}

/// The result of [`FaceModel::project`].
#[derive(Clone, Debug)]
pub struct Projection {
    pub coefficients: Coefficients,
    /// The similarity that mapped the mesh onto the model frame (identity if the model is
    /// not aligned).
    pub alignment: Similarity,
    /// The model's face for the coefficients, in the input mesh's frame.
    pub reconstruction: Mesh,
    /// Root-mean-square vertex distance between the input and the reconstruction (mesh units).
    pub rms_distance: f64,
    /// Root-mean-square colour channel difference (0 if the input has no colours).
    pub rms_color: f64,
}

impl FaceModel {
    /// The number of vertices n.
    pub fn num_vertices(&self) -> usize {
        self.shape.dim() / 3
    }

    /// Checks that the parts agree: dimensions 3n, basis sizes, triangle and landmark ids.
    pub fn validate(&self) -> Result<(), FaceError> {
        let bad = |m: String| Err(FaceError::Invalid(format!("invalid face model: {m}")));
        let n = self.num_vertices();
        if !self.shape.dim().is_multiple_of(3) || n == 0 {
            return bad(format!(
                "shape mean has {} values; expected 3 per vertex",
                self.shape.dim()
            ));
        }
        let parts = [
            ("shape", &self.shape),
            ("color", &self.color),
            ("expression", &self.expression),
        ];
        for (name, p) in parts {
            if name == "expression" && p.dim() == 0 && p.num_components() == 0 {
                continue; // no expression basis
            }
            if p.dim() != 3 * n {
                return bad(format!(
                    "{name} mean has {} values; expected {}",
                    p.dim(),
                    3 * n
                ));
            }
            if p.basis.len() != p.num_components() * p.dim() {
                return bad(format!(
                    "{name} basis has {} values; expected {} × {}",
                    p.basis.len(),
                    p.num_components(),
                    p.dim()
                ));
            }
        }
        if !self.uvs.is_empty() && self.uvs.len() != n {
            return bad(format!(
                "{} texture coordinates for {n} vertices",
                self.uvs.len()
            ));
        }
        if let Some(t) = self
            .triangles
            .iter()
            .position(|t| t.iter().any(|&v| v as usize >= n))
        {
            return bad(format!(
                "triangle {t} {:?} refers to a vertex ≥ {n}",
                self.triangles[t]
            ));
        }
        if self.is_aligned() && self.alignment_reference.len() != 3 * n {
            return bad(format!(
                "alignment reference has {} values; expected {}",
                self.alignment_reference.len(),
                3 * n
            ));
        }
        if let Some(l) = self.landmarks.iter().position(|&v| v as usize >= n) {
            return bad(format!(
                "landmark {l} is vertex {}, but there are {n}",
                self.landmarks[l]
            ));
        }
        Ok(())
    }

    /// Whether the model was built from aligned shapes.
    pub fn is_aligned(&self) -> bool {
        !self.alignment_reference.is_empty()
    }

    /// Coefficients of the mean face (no coefficients: all zero).
    pub fn mean_coefficients(&self) -> Coefficients {
        Coefficients::default()
    }

    /// Random coefficients from the prior, scaled: αᵢ, βᵢ ~ N(0, sigma²), one per component.
    pub fn sample(&self, seed: u64, sigma: f64) -> Coefficients {
        let mut rng = Rng::new(seed);
        let shape = (0..self.shape.num_components())
            .map(|_| sigma * rng.normal())
            .collect();
        let color = (0..self.color.num_components())
            .map(|_| sigma * rng.normal())
            .collect();
        // Drawn last, so that models without expressions sample as before.
        let expression = (0..self.expression.num_components())
            .map(|_| sigma * rng.normal())
            .collect();
        Coefficients {
            shape,
            color,
            expression,
        }
    }

    /// Whether the model has an expression basis.
    pub fn has_expression(&self) -> bool {
        self.expression.num_components() > 0
    }

    /// The shape vector for identity coefficients `alpha` and expression coefficients
    /// `gamma`: S̄ + Σ αᵢσᵢsᵢ + Σ γⱼτⱼeⱼ (3n values). The coefficients must have been
    /// checked (at most k and k″).
    pub(crate) fn shape_vector(&self, alpha: &[f64], gamma: &[f64]) -> Vec<f64> {
        let mut s = self.shape.reconstruct(alpha);
        if self.has_expression() && !gamma.is_empty() {
            let e = self.expression.reconstruct(gamma);
            s.iter_mut().zip(&e).for_each(|(s, e)| *s += e);
        }
        s
    }

    fn check(&self, c: &Coefficients) -> Result<(), FaceError> {
        for (name, v, p) in [
            ("shape", &c.shape, &self.shape),
            ("color", &c.color, &self.color),
            ("expression", &c.expression, &self.expression),
        ] {
            if v.len() > p.num_components() {
                return Err(FaceError::Invalid(format!(
                    "{} {name} coefficients, but the model has {} {name} components",
                    v.len(),
                    p.num_components()
                )));
            }
            if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                return Err(FaceError::Invalid(format!(
                    "{name} coefficient {i} is not finite"
                )));
            }
        }
        Ok(())
    }

    /// The face for coefficients `c`: a triangle mesh with per-vertex colours (clamped to
    /// [0, 1]). Errors if `c` has more coefficients than the model has components.
    pub fn instance(&self, c: &Coefficients) -> Result<Mesh, FaceError> {
        self.check(c)?;
        let s = self.shape_vector(&c.shape, &c.expression);
        let t = self.color.reconstruct(&c.color);
        Ok(self.mesh_from(&s, &t))
    }

    /// A mesh from a flat shape vector and a flat colour vector (colours clamped to [0, 1]).
    pub(crate) fn mesh_from(&self, s: &[f64], t: &[f64]) -> Mesh {
        let positions = s.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect();
        let mut mesh = Mesh::from_triangles(positions, &self.triangles);
        mesh.colors = t
            .chunks_exact(3)
            .map(|c| std::array::from_fn(|k| c[k].clamp(0.0, 1.0) as f32))
            .collect();
        mesh
    }

    /// The mean shape as points.
    pub fn mean_shape(&self) -> Vec<[f64; 3]> {
        self.shape
            .mean
            .chunks_exact(3)
            .map(|p| [p[0] as f64, p[1] as f64, p[2] as f64])
            .collect()
    }

    /// Checks that `mesh` is registered to the model (same vertex count); `file` names it.
    pub fn check_registered(&self, mesh: &Mesh, file: &str) -> Result<(), FaceError> {
        if mesh.positions.len() != self.num_vertices() {
            return Err(FaceError::file(
                file,
                format!(
                    "{} vertices, but the model has {}; only registered meshes (the model's vertices, in its order) can be used",
                    mesh.positions.len(),
                    self.num_vertices()
                ),
            ));
        }
        Ok(())
    }

    /// The similarity that maps `mesh` onto the model's frame: a fit to the mean if the model
    /// was built aligned, else the identity.
    pub fn alignment_of(&self, mesh: &Mesh) -> Similarity {
        if self.is_aligned() {
            let r: Vec<[f64; 3]> = self
                .alignment_reference
                .chunks_exact(3)
                .map(|p| [p[0] as f64, p[1] as f64, p[2] as f64])
                .collect();
            similarity_fit(&mesh.positions, &r)
        } else {
            Similarity::IDENTITY
        }
    }

    /// Projects a registered mesh onto the model with the prior weight λ = `prior` (see the
    /// module docs). A mesh without colours gets colour coefficients 0.
    pub fn project(&self, mesh: &Mesh, prior: f64) -> Result<Projection, FaceError> {
        self.check_registered(mesh, "mesh")?;
        if !(prior >= 0.0 && prior.is_finite()) {
            return Err(FaceError::Invalid(format!(
                "prior weight {prior} must be finite and ≥ 0"
            )));
        }
        let alignment = self.alignment_of(mesh);
        let s: Vec<f64> = mesh
            .positions
            .iter()
            .flat_map(|p| alignment.apply(*p))
            .collect();
        let (shape, expression) = if self.has_expression() {
            self.project_with_expression(&s, prior)
        } else {
            (self.shape.project(&s, prior), Vec::new())
        };
        let has_color =
            mesh.colors.len() == mesh.positions.len() && self.color.num_components() > 0;
        let t: Vec<f64> = mesh.colors.iter().flatten().map(|&c| c as f64).collect();
        let color = if has_color {
            self.color.project(&t, prior)
        } else {
            Vec::new()
        };
        let coefficients = Coefficients {
            shape,
            color,
            expression,
        };
        let mut reconstruction = self.instance(&coefficients)?;
        let back = alignment.inverse();
        for p in &mut reconstruction.positions {
            *p = back.apply(*p);
        }
        let n = mesh.positions.len().max(1) as f64;
        let rms_distance = (mesh
            .positions
            .iter()
            .zip(&reconstruction.positions)
            .map(|(a, b)| (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>())
            .sum::<f64>()
            / n)
            .sqrt();
        let rms_color =
            if mesh.colors.len() == reconstruction.colors.len() && !mesh.colors.is_empty() {
                (mesh
                    .colors
                    .iter()
                    .zip(&reconstruction.colors)
                    .map(|(a, b)| (0..3).map(|k| ((a[k] - b[k]) as f64).powi(2)).sum::<f64>())
                    .sum::<f64>()
                    / (3.0 * n))
                    .sqrt()
            } else {
                0.0
            };
        Ok(Projection {
            coefficients,
            alignment,
            reconstruction,
            rms_distance,
            rms_color,
        })
    }

    /// The joint regularised least squares of identity and expression coefficients (see the
    /// module docs): (BᵀB + λI)c = Bᵀ(s − S̄) with B = [σᵢsᵢ | τⱼeⱼ].
    pub(crate) fn project_with_expression(&self, s: &[f64], prior: f64) -> (Vec<f64>, Vec<f64>) {
        use faer::linalg::solvers::Solve;
        use faer::Mat;
        let (k, ke, d) = (
            self.shape.num_components(),
            self.expression.num_components(),
            self.shape.dim(),
        );
        let r: Vec<f64> = s
            .iter()
            .zip(&self.shape.mean)
            .map(|(x, &m)| x - m as f64)
            .collect();
        // sᵢ·eⱼ (k × k″) as one f32 product of the stored bases; the right-hand side in f64.
        let sb = faer::MatRef::from_row_major_slice(&self.shape.basis, k, d);
        let eb = faer::MatRef::from_row_major_slice(&self.expression.basis, ke, d);
        let cross: Mat<f32> = sb * eb.transpose();
        let dots = |p: &Pca| -> Vec<f64> {
            (0..p.num_components())
                .into_par_iter()
                .map(|i| {
                    p.component(i)
                        .iter()
                        .zip(&r)
                        .map(|(&b, r)| b as f64 * r)
                        .sum()
                })
                .collect()
        };
        let (sr, er) = (dots(&self.shape), dots(&self.expression));
        let sig = |i: usize| {
            if i < k {
                self.shape.sigma[i]
            } else {
                self.expression.sigma[i - k]
            }
        };
        let a = Mat::<f64>::from_fn(k + ke, k + ke, |i, j| {
            let g = match (i < k, j < k) {
                (true, true) | (false, false) => f64::from(u8::from(i == j)),
                (true, false) => cross[(i, j - k)] as f64,
                (false, true) => cross[(j, i - k)] as f64,
            };
            sig(i) * sig(j) * g + if i == j { prior } else { 0.0 }
        });
        let b = Mat::<f64>::from_fn(k + ke, 1, |i, _| {
            sig(i) * if i < k { sr[i] } else { er[i - k] }
        });
        let x = a.partial_piv_lu().solve(&b);
        let c: Vec<f64> = (0..k + ke)
            .map(|i| {
                if x[(i, 0)].is_finite() {
                    x[(i, 0)]
                } else {
                    0.0
                }
            })
            .collect();
        (c[..k].to_vec(), c[k..].to_vec())
    }
}
