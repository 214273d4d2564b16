//! [`Mesh`]: the polygon mesh every reader returns and every writer takes — positions,
//! polygon faces in CSR form, optional normals and per-vertex colours, and (privately)
//! everything else its file held, kept for writing it back (see the [module docs](super)).
//! [`Mesh::validate`] is the structural check that tests and readers call.

use super::{Extras, MeshError, MeshFormat};

/// "No such index": an unreferenced normal in [`Mesh::normal_vertex`], an absent corner
/// attribute.
pub const NO_INDEX: u32 = u32::MAX;

/// A polygon mesh.
///
/// Faces are stored in CSR form: face `f` is
/// `face_indices[face_offsets[f] as usize..face_offsets[f + 1] as usize]`, its corners in
/// order (counter-clockwise seen from outside for a consistently oriented closed mesh).
/// Build one with [`Mesh::new`] or [`Mesh::from_triangles`], or read one with [`read_mesh`];
/// check one with [`Mesh::validate`].
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    /// Vertex positions.
    pub positions: Vec<[f64; 3]>,
    /// Polygon faces in CSR form: face f is
    /// `face_indices[face_offsets[f] as usize..face_offsets[f+1] as usize]`.
    /// `face_offsets.len() == number of faces + 1`, `face_offsets[0] == 0`. `u32`: at most
    /// 2³² − 1 corners in all.
    pub face_offsets: Vec<u32>,
    /// The corners of all faces, one vertex index each.
    pub face_indices: Vec<u32>,
    /// Normals (PLY nx/ny/nz: one per vertex; OBJ vn: its own list).
    pub normals: Vec<[f64; 3]>,
    /// For each normal, the vertex it belongs to (PLY: i; OBJ: the position index of the
    /// first face corner that references that vn; [`NO_INDEX`] if no corner references it).
    pub normal_vertex: Vec<u32>,
    /// Per-vertex RGB colours in [0, 1], empty or one per vertex (OBJ "v x y z r g b", PLY
    /// red/green/blue, COFF).
    pub colors: Vec<[f32; 3]>,
    /// Everything else the source file had, kept for writing back to the same format.
    pub(crate) extras: Extras,
}

impl Default for Mesh {
    /// The empty mesh: no vertices, no faces (`face_offsets == [0]`).
    fn default() -> Self {
        Mesh::new(Vec::new(), vec![0], Vec::new())
    }
}

impl Mesh {
    /// A mesh from positions and CSR faces, without normals or colours. Not checked: call
    /// [`Mesh::validate`] on data you did not make yourself.
    pub fn new(positions: Vec<[f64; 3]>, face_offsets: Vec<u32>, face_indices: Vec<u32>) -> Self {
        Mesh {
            positions,
            face_offsets,
            face_indices,
            normals: Vec::new(),
            normal_vertex: Vec::new(),
            colors: Vec::new(),
            extras: Extras::None,
        }
    }

    /// A triangle mesh.
    ///
    /// # Panics
    /// If there are 2³² or more corners (more than `u32` offsets can address).
    pub fn from_triangles(positions: Vec<[f64; 3]>, triangles: &[[u32; 3]]) -> Self {
        let corners = u32::try_from(3 * triangles.len()).expect("fewer than 2^32 corners");
        let offsets = (0..=corners).step_by(3).collect();
        let indices = triangles.iter().flatten().copied().collect();
        Mesh::new(positions, offsets, indices)
    }

    /// The number of faces.
    pub fn num_faces(&self) -> usize {
        self.face_offsets.len().saturating_sub(1)
    }

    /// The vertex indices of face `f`, in order.
    ///
    /// # Panics
    /// If `f >= self.num_faces()` or the offsets are invalid.
    pub fn face(&self, f: usize) -> &[u32] {
        &self.face_indices[self.face_offsets[f] as usize..self.face_offsets[f + 1] as usize]
    }

    /// Iterates over the faces' vertex indices.
    pub fn faces(&self) -> impl ExactSizeIterator<Item = &[u32]> + '_ {
        self.face_offsets
            .windows(2)
            .map(|w| &self.face_indices[w[0] as usize..w[1] as usize])
    }

    /// Fan triangulation of every face: face (c₀, c₁, …, cₖ) gives (c₀, cᵢ, cᵢ₊₁) for
    /// i = 1 … k − 1, in face order; the triangles keep the face's orientation. Exact for
    /// convex planar polygons; a concave polygon's fan may overlap itself (its signed area and
    /// volume contributions are still right).
    pub fn triangles(&self) -> impl Iterator<Item = [u32; 3]> + '_ {
        self.faces().flat_map(|f| {
            let c0 = f.first().copied().unwrap_or(0);
            f.windows(2).skip(1).map(move |w| [c0, w[0], w[1]])
        })
    }

    /// The number of fan triangles, Σ (face size − 2).
    pub fn num_triangles(&self) -> usize {
        self.faces().map(|f| f.len().saturating_sub(2)).sum()
    }

    /// The smallest box holding all positions, `[min, max]`; `None` without vertices.
    pub fn bounding_box(&self) -> Option<[[f64; 3]; 2]> {
        let first = *self.positions.first()?;
        Some(self.positions.iter().fold([first, first], |[lo, hi], p| {
            [
                std::array::from_fn(|k| lo[k].min(p[k])),
                std::array::from_fn(|k| hi[k].max(p[k])),
            ]
        }))
    }

    /// Checks the invariants: `face_offsets` starts at 0, never decreases, ends at
    /// `face_indices.len()`; every face has at least 3 corners; every index is a vertex;
    /// positions and normals are finite; one `normal_vertex` per normal, each a vertex or
    /// [`NO_INDEX`]; colours empty or one per vertex.
    pub fn validate(&self) -> Result<(), MeshError> {
        let invalid = |m: String| Err(MeshError::Invalid(m));
        let n = self.positions.len();
        if let Some(i) = self
            .positions
            .iter()
            .position(|p| !p.iter().all(|c| c.is_finite()))
        {
            return invalid(format!(
                "vertex {i}: position {:?} is not finite",
                self.positions[i]
            ));
        }
        if self.face_offsets.first() != Some(&0) {
            return invalid("face_offsets must start with 0".into());
        }
        for (f, w) in self.face_offsets.windows(2).enumerate() {
            if w[1] < w[0] + 3 {
                return invalid(format!(
                    "face {f}: {} corners (offsets {}..{}); expected at least 3",
                    w[1] as i64 - w[0] as i64,
                    w[0],
                    w[1]
                ));
            }
        }
        let last = *self.face_offsets.last().unwrap_or(&0) as usize;
        if last != self.face_indices.len() {
            return invalid(format!(
                "face_offsets ends at {last} but there are {} face indices",
                self.face_indices.len()
            ));
        }
        if let Some(c) = self.face_indices.iter().position(|&v| v as usize >= n) {
            let f = self.face_offsets.partition_point(|&o| o as usize <= c) - 1;
            return invalid(format!(
                "face {f}: vertex index {} is out of range; the mesh has {n} vertices",
                self.face_indices[c]
            ));
        }
        if self.normals.len() != self.normal_vertex.len() {
            return invalid(format!(
                "{} normals but {} normal_vertex entries; expected one per normal",
                self.normals.len(),
                self.normal_vertex.len()
            ));
        }
        if let Some(i) = self
            .normals
            .iter()
            .position(|p| !p.iter().all(|c| c.is_finite()))
        {
            return invalid(format!("normal {i}: {:?} is not finite", self.normals[i]));
        }
        if let Some(i) = self
            .normal_vertex
            .iter()
            .position(|&v| v != NO_INDEX && v as usize >= n)
        {
            return invalid(format!(
                "normal {i} belongs to vertex {}, out of range; the mesh has {n} vertices",
                self.normal_vertex[i]
            ));
        }
        if !self.colors.is_empty() && self.colors.len() != n {
            return invalid(format!(
                "{} colours for {n} vertices; expected none or one per vertex",
                self.colors.len()
            ));
        }
        Ok(())
    }

    /// The format the mesh was read from, while it still keeps that file's extra data.
    pub fn source_format(&self) -> Option<MeshFormat> {
        match self.extras {
            Extras::None => None,
            Extras::Obj(_) => Some(MeshFormat::Obj),
            Extras::Ply(_) => Some(MeshFormat::Ply),
            Extras::Stl(_) => Some(MeshFormat::Stl),
            Extras::Off(_) => Some(MeshFormat::Off),
        }
    }

    /// Forgets everything the source file held beyond the public fields; writing then
    /// produces a plain file of the target format.
    pub fn clear_extras(&mut self) {
        self.extras = Extras::None;
    }

    /// True when the source file had texture coordinates (OBJ `vt`, PLY `u`/`v`, `s`/`t` or
    /// `texture_u`/`texture_v` vertex properties, PLY face `texcoord` lists).
    pub fn has_uvs(&self) -> bool {
        match &self.extras {
            Extras::Obj(e) => e.uv_count > 0,
            Extras::Ply(e) => e.has_uvs(),
            _ => false,
        }
    }

    /// For each vertex, the index of the first normal that belongs to it ([`NO_INDEX`] for
    /// none).
    pub fn normal_of_vertex(&self) -> Vec<u32> {
        let mut of = vec![NO_INDEX; self.positions.len()];
        for (i, &v) in self.normal_vertex.iter().enumerate() {
            if let Some(slot) = of.get_mut(v as usize) {
                if *slot == NO_INDEX {
                    *slot = i as u32;
                }
            }
        }
        of
    }

    /// True when there is exactly one normal per vertex, normal i belonging to vertex i (as
    /// PLY, OFF and [`vertex_normals::set_vertex_normals`] make them).
    pub fn has_per_vertex_normals(&self) -> bool {
        self.normals.len() == self.positions.len()
            && self
                .normal_vertex
                .iter()
                .enumerate()
                .all(|(i, &v)| v as usize == i)
    }

    /// Normals one per vertex, for formats that store them so: normal i of the result is
    /// the first normal belonging to vertex i, or (0, 0, 0) when none does. Also returns
    /// the number of vertices without a normal and the number of normals that could not be
    /// kept (a vertex's second, third … normal, unreferenced normals).
    /// [`per_vertex_normals`](Self::per_vertex_normals) for a format holding one normal per
    /// vertex, and the warning to give when that loses or invents normals.
    pub(crate) fn normals_for_format(&self, format: &str) -> (Vec<[f64; 3]>, Option<String>) {
        let (normals, missing, dropped) = self.per_vertex_normals();
        let warning = (!self.normals.is_empty() && (missing > 0 || dropped > 0)).then(|| {
            format!(
                "normals: {format} holds one per vertex; {dropped} normals dropped (a vertex's second or later, or unreferenced), {missing} vertices without one written as 0 0 0"
            )
        });
        (normals, warning)
    }

    pub(crate) fn per_vertex_normals(&self) -> (Vec<[f64; 3]>, usize, usize) {
        if self.normals.is_empty() || self.has_per_vertex_normals() {
            return (self.normals.clone(), 0, 0);
        }
        let of = self.normal_of_vertex();
        let missing = of.iter().filter(|&&i| i == NO_INDEX).count();
        let kept = of.len() - missing;
        let normals = of
            .iter()
            .map(|&i| {
                self.normals
                    .get(i as usize)
                    .copied()
                    .unwrap_or([0.0, 0.0, 0.0])
            })
            .collect();
        (normals, missing, self.normals.len() - kept)
    }
}

/// A cheap fingerprint of the face sizes, to tell whether a mesh's faces still have the
/// shape they were read with (FNV-1a over the offsets).
pub(crate) fn offsets_fingerprint(offsets: &[u32]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &o in offsets {
        h = (h ^ o as u64).wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quad_and_triangle() -> Mesh {
        Mesh::new(
            vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [1.0, 1.0, 0.0],
                [0.0, 1.0, 0.0],
                [2.0, 0.0, 0.0],
            ],
            vec![0, 4, 7],
            vec![0, 1, 2, 3, 1, 4, 2],
        )
    }

    #[test]
    fn faces_and_fan_triangles() {
        let m = quad_and_triangle();
        m.validate().unwrap();
        assert_eq!(m.num_faces(), 2);
        assert_eq!(m.face(1), &[1, 4, 2]);
        let t: Vec<_> = m.triangles().collect();
        assert_eq!(t, vec![[0, 1, 2], [0, 2, 3], [1, 4, 2]]);
        assert_eq!(m.num_triangles(), 3);
        assert_eq!(m.bounding_box(), Some([[0.0, 0.0, 0.0], [2.0, 1.0, 0.0]]));
        assert!(Mesh::default().validate().is_ok());
        assert_eq!(Mesh::default().bounding_box(), None);
    }

    #[test]
    fn validate_names_the_problem() {
        let mut m = quad_and_triangle();
        m.face_indices[5] = 9;
        assert_eq!(
            m.validate().unwrap_err().to_string(),
            "invalid mesh: face 1: vertex index 9 is out of range; the mesh has 5 vertices"
        );
        let mut m = quad_and_triangle();
        m.face_offsets = vec![0, 4, 6];
        assert!(m
            .validate()
            .unwrap_err()
            .to_string()
            .contains("face 1: 2 corners"));
        let mut m = quad_and_triangle();
        m.face_offsets = vec![0, 4, 8];
        assert!(m.validate().unwrap_err().to_string().contains("ends at 8"));
        let mut m = quad_and_triangle();
        m.face_offsets = vec![0, 4, 2];
        assert!(m.validate().is_err());
        let mut m = quad_and_triangle();
        m.positions[2][1] = f64::NAN;
        assert!(m.validate().unwrap_err().to_string().contains("vertex 2"));
        let mut m = quad_and_triangle();
        m.colors = vec![[1.0; 3]];
        assert!(m.validate().is_err());
        let mut m = quad_and_triangle();
        m.normals = vec![[0.0, 0.0, 1.0]];
        assert!(m.validate().is_err());
        m.normal_vertex = vec![7];
        assert!(m.validate().is_err());
        m.normal_vertex = vec![NO_INDEX];
        assert!(m.validate().is_ok());
    }

    #[test]
    fn per_vertex_normals_from_a_shared_list() {
        let mut m = quad_and_triangle();
        m.normals = vec![[0.0, 0.0, 1.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]];
        m.normal_vertex = vec![2, 2, 0];
        let (n, missing, dropped) = m.per_vertex_normals();
        assert_eq!(n[2], [0.0, 0.0, 1.0]);
        assert_eq!(n[0], [1.0, 0.0, 0.0]);
        assert_eq!(n[1], [0.0, 0.0, 0.0]);
        assert_eq!((missing, dropped), (3, 1));
        assert!(!m.has_per_vertex_normals());
    }
}
