//! Building a [`FaceModel`] from m registered meshes (Blanz & Vetter 1999, §3): optional
//! similarity alignment of the shapes (generalised Procrustes, [`super::procrustes`]), then
//! separate PCAs of the shape vectors and of the colour vectors ([`super::pca`]).
//!
//! "Registered" means the meshes share one vertex order and one triangle list: vertex j is
//! the same point of the face in every mesh. The first mesh is the reference; any mesh with
//! another vertex count, another triangle list, or colours when the first has none (or the
//! reverse) is an error naming its file and the first difference.
//!
//! Cost: alignment O(iterations · m · n); PCA O(m² · n) for the Gram matrix and the basis
//! plus O(m³) for the eigen-decomposition — 200 faces of 50k vertices take a few seconds.
//! Memory: the m shape and colour vectors in f64 (2 · 8 · 3n · m bytes) plus the bases.

use super::pca::{pca, ComponentCount, Pca};
use super::procrustes::generalized_procrustes;
use super::{FaceError, FaceModel};
use crate::mesh::Mesh;

/// The landmarks of MediaPipe's face mesh: its 468 canonical vertices, which the synthetic
/// faces keep as vertices 0–467 ([`super::synth`]).
pub const MEDIAPIPE_LANDMARKS: u32 = 468;

/// The landmark ids ([`BuildOptions::landmarks`]) of a model built from meshes of
/// `num_vertices` vertices: vertices 0 … `count` − 1 when `count` is given (0: none), else
/// MediaPipe's 468 ([`MEDIAPIPE_LANDMARKS`], vertices 0–467) when the meshes have at least
/// that many vertices, as the synthetic faces do, and none when they have fewer. A `count`
/// beyond the vertices is not checked here; [`ModelBuilder::finish`] reports it.
///
/// ```
/// use morphkit::face::build::landmark_ids;
/// assert_eq!(landmark_ids(None, 28_881).len(), 468);
/// assert!(landmark_ids(None, 100).is_empty());
/// assert_eq!(landmark_ids(Some(3), 28_881), [0, 1, 2]);
/// ```
pub fn landmark_ids(count: Option<u32>, num_vertices: usize) -> Vec<u32> {
    let default = if num_vertices >= MEDIAPIPE_LANDMARKS as usize {
        MEDIAPIPE_LANDMARKS
    } else {
        0
    };
    (0..count.unwrap_or(default)).collect()
}

/// Options of [`build_model`].
#[derive(Clone, Debug, PartialEq)]
pub struct BuildOptions {
    /// Align the shapes by similarities (scale, rotation, translation) before the PCA.
    /// Default: true.
    pub align: bool,
    /// How many shape and colour components to keep. Default: [`ComponentCount::All`]
    /// (at most m − 1, lossless on the training set).
    pub components: ComponentCount,
    /// Landmark vertex ids stored with the model. Default: none.
    pub landmarks: Vec<u32>,
    /// The length unit recorded in the model. Default: "cm".
    pub units: String,
    /// Names of the training meshes, for errors and the model's metadata. Default: none
    /// (errors then say "mesh 3").
    pub names: Vec<String>,
}

impl Default for BuildOptions {
    fn default() -> Self {
        BuildOptions {
            align: true,
            components: ComponentCount::All,
            landmarks: Vec::new(),
            units: "cm".into(),
            names: Vec::new(),
        }
    }
}

/// Collects registered meshes one at a time (so that a caller reading files need not hold
/// the meshes themselves), then builds the model.
#[derive(Debug)]
pub struct ModelBuilder {
    options: BuildOptions,
    triangles: Option<(Vec<u32>, Vec<u32>)>,
    first: String,
    first_has_colors: bool,
    shapes: Vec<Vec<[f64; 3]>>,
    colors: Vec<f64>,
    names: Vec<String>,
}

impl ModelBuilder {
    pub fn new(options: BuildOptions) -> Self {
        ModelBuilder {
            options,
            triangles: None,
            first: String::new(),
            first_has_colors: false,
            shapes: Vec::new(),
            colors: Vec::new(),
            names: Vec::new(),
        }
    }

    /// Adds one mesh; `name` (its file) is used in errors. Errors if it is not registered to
    /// the first mesh added.
    pub fn add(&mut self, mesh: Mesh, name: &str) -> Result<(), FaceError> {
        mesh.validate()
            .map_err(|e| FaceError::file(name, e.to_string()))?;
        let has_colors = !mesh.colors.is_empty();
        match &self.triangles {
            None => {
                if mesh.num_faces() == 0 {
                    return Err(FaceError::file(name, "the mesh has no faces"));
                }
                self.triangles = Some((mesh.face_offsets.clone(), mesh.face_indices.clone()));
                self.first = name.to_string();
                self.first_has_colors = has_colors;
            }
            Some((offsets, indices)) => {
                let first = &self.first;
                let n0 = self.shapes[0].len();
                if mesh.positions.len() != n0 {
                    return Err(FaceError::file(
                        name,
                        format!("{} vertices, but {first} has {n0}; registered faces need identical vertices", mesh.positions.len()),
                    ));
                }
                if mesh.face_offsets.len() != offsets.len()
                    || mesh.face_indices.len() != indices.len()
                {
                    return Err(FaceError::file(
                        name,
                        format!("{} faces, but {first} has {}; registered faces need identical triangles", mesh.num_faces(), offsets.len() - 1),
                    ));
                }
                if mesh.face_offsets != *offsets || mesh.face_indices != *indices {
                    let f = (0..mesh.num_faces())
                        .find(|&f| {
                            mesh.face(f) != &indices[offsets[f] as usize..offsets[f + 1] as usize]
                        })
                        .unwrap_or(0);
                    return Err(FaceError::file(
                        name,
                        format!(
                            "face {f} is {:?}, but in {first} it is {:?}; registered faces need identical triangles",
                            mesh.face(f),
                            &indices[offsets[f] as usize..offsets[f + 1] as usize]
                        ),
                    ));
                }
                if has_colors != self.first_has_colors {
                    return Err(FaceError::file(
                        name,
                        format!(
                            "{} vertex colours, but {first} {}; all faces need colours or none",
                            if has_colors { "has" } else { "has no" },
                            if self.first_has_colors {
                                "has"
                            } else {
                                "has none"
                            }
                        ),
                    ));
                }
            }
        }
        if has_colors {
            self.colors
                .extend(mesh.colors.iter().flatten().map(|&c| c as f64));
        }
        self.shapes.push(mesh.positions);
        self.names.push(name.to_string());
        Ok(())
    }

    /// The number of meshes added.
    pub fn len(&self) -> usize {
        self.shapes.len()
    }

    /// True before the first mesh.
    pub fn is_empty(&self) -> bool {
        self.shapes.is_empty()
    }

    /// Aligns (if asked) and runs the two PCAs.
    pub fn finish(mut self) -> Result<FaceModel, FaceError> {
        let m = self.shapes.len();
        if m < 2 {
            return Err(FaceError::Invalid(format!(
                "a face model needs at least 2 faces, got {m}"
            )));
        }
        let alignment_reference = if self.options.align {
            let (_, r) = generalized_procrustes(&mut self.shapes, 100);
            r.iter().flatten().map(|&v| v as f32).collect()
        } else {
            Vec::new()
        };
        let n = self.shapes[0].len();
        let (offsets, indices) = self.triangles.take().expect("a first mesh");
        let first = Mesh::new(Vec::new(), offsets, indices);
        let triangles: Vec<[u32; 3]> = first.triangles().collect();
        if let Some(l) = self.options.landmarks.iter().find(|&&l| l as usize >= n) {
            return Err(FaceError::Invalid(format!(
                "landmark vertex {l} is out of range; the faces have {n} vertices"
            )));
        }
        let mut data = Vec::with_capacity(3 * n * m);
        for s in std::mem::take(&mut self.shapes) {
            data.extend(s.iter().flatten());
        }
        let shape = pca(data, 3 * n, self.options.components)?;
        let colors = if self.first_has_colors {
            std::mem::take(&mut self.colors)
        } else {
            vec![0.0; 3 * n * m]
        };
        let color_count = match self.options.components {
            ComponentCount::Fixed(_) if !self.first_has_colors => ComponentCount::All,
            c => c,
        };
        let color = pca(colors, 3 * n, color_count)?;
        let names = if self.options.names.is_empty() {
            self.names
        } else {
            self.options.names
        };
        let uvs = super::synth::canonical_uvs_for(n, &triangles).unwrap_or_default();
        let model = FaceModel {
            shape,
            expression: Pca::empty(),
            color,
            triangles,
            landmarks: self.options.landmarks,
            uvs,
            alignment_reference,
            units: self.options.units,
            training_files: names,
            source: String::new(),
        };
        model.validate()?;
        Ok(model)
    }
}

/// A model from registered meshes (see the module docs); names for errors come from
/// `options.names` or are "mesh i".
pub fn build_model(meshes: &[Mesh], options: &BuildOptions) -> Result<FaceModel, FaceError> {
    let mut b = ModelBuilder::new(options.clone());
    for (i, m) in meshes.iter().enumerate() {
        let name = options
            .names
            .get(i)
            .cloned()
            .unwrap_or_else(|| format!("mesh {i}"));
        b.add(m.clone(), &name)?;
    }
    b.finish()
}
