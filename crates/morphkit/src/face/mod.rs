//! The 3D morphable face model (Blanz & Vetter, "A Morphable Model for the Synthesis of 3D
//! Faces", SIGGRAPH 1999): a face is a shape vector S = (x₁, y₁, z₁, …, xₙ, yₙ, zₙ) and a
//! texture vector T = (r₁, g₁, b₁, …) over one fixed mesh topology; new faces are the mean
//! plus a linear combination of principal components,
//!
//! S = S̄ + Σᵢ αᵢ σᵢ sᵢ,   T = T̄ + Σᵢ βᵢ ρᵢ tᵢ,   p(α) ∝ exp(−½‖α‖²), p(β) ∝ exp(−½‖β‖²).
//!
//! **Coefficients are in units of standard deviations**: sᵢ is a unit vector, σᵢ the
//! standard deviation of the training shapes along it, so αᵢ = 1 is one standard deviation
//! and a face drawn with α ~ N(0, I) is distributed like the training set (to second order).
//!
//! | file | what it computes |
//! |---|---|
//! | [`subdivide`] | interpolating subdivision of a triangle mesh (old vertices keep their ids and positions) |
//! | [`synth`] | a synthetic, registered population of faces with colours and labelled attributes |
//! | [`procrustes`] | similarity (Umeyama) and generalised Procrustes alignment |
//! | [`pca`] | principal components of m vectors by the m×m Gram matrix |
//! | [`build`] | a [`FaceModel`] from m registered meshes; the default landmarks ([`build::landmark_ids`]) |
//! | [`model`] | [`FaceModel`]: instances, sampling, projection with a prior, coefficient files |
//! | [`model_file`] | the model file (safetensors) |
//! | [`attributes`] | attribute directions ΔS, ΔT from labelled faces (labels CSV, direction JSON) |
//! | [`variance_chart`] | the chart (SVG) of the variance explained by the first k components |
//! | [`fit`] | fitting the model to photos: landmarks, camera, shape, light, texture |
//! | [`bfm`] | import of a Basel Face Model 2017/2019 `.h5` file, with its expression basis |
//!
//! Units: shapes are in the units of the meshes (the synthetic faces: cm; an imported Basel
//! Face Model: mm unless converted, see `bfm`), recorded in [`FaceModel::units`]; colours are
//! RGB in [0, 1]. A model may have an expression basis, a third PCA added to the shape
//! ([`FaceModel::expression`]; imported BFMs have one, built models do not).

// Coordinate loops (`for c in 0..3`) index several arrays at once; iterators would hide that.
#![allow(clippy::needless_range_loop)]

pub mod attributes;
pub mod bfm;
pub mod build;
pub mod fit;
pub mod model;
pub mod model_file;
pub mod pca;
pub mod procrustes;
pub mod subdivide;
pub mod synth;
pub mod variance_chart;

pub use attributes::{AttributeDirection, Labels};
pub use build::{build_model, BuildOptions, ModelBuilder};
pub use model::{Coefficients, FaceModel};
pub use pca::ComponentCount;
pub use pca::Pca;

/// Why a face model, a population or a coefficient file is not usable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FaceError {
    /// A problem with one named file (a mesh that does not match, a corrupt model file, a
    /// bad labels or coefficient file).
    #[error("{file}: {message}")]
    File { file: String, message: String },
    /// A bad request (too few faces, a component count out of range, …).
    #[error("{0}")]
    Invalid(String),
}

impl FaceError {
    pub(crate) fn file(file: impl Into<String>, message: impl Into<String>) -> Self {
        FaceError::File {
            file: file.into(),
            message: message.into(),
        }
    }
}

#[cfg(test)]
mod tests;
