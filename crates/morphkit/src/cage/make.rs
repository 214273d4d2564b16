//! Making a cage around a mesh: a coarse envelope that follows its shape, or a subdivided
//! bounding box.
//!
//! **[`make_cage`]**: (1) the [`voxel_envelope`] of the mesh on a grid of `resolution`
//! voxels along its longest side (default 3√N, clamped to 16–128), dilated by
//! ⌈margin / h⌉ + 1 voxels so that every vertex starts at least one voxel farther than the
//! margin from the surface; (2) quadric edge collapse ([`simplify`]) to at most N faces,
//! each collapse checked to keep the cage closed, manifold, unfolded and free of
//! self-intersections, and every mesh vertex inside with the margin; (3) the result is
//! checked again as a whole: [`validate`], every vertex inside ([`check_enclosed`], exact),
//! and the smallest vertex-to-cage distance ([`min_distance`]) at least the margin. When
//! no further collapse is allowed above N faces, coarser envelopes (resolution × 2/3 each
//! time, down to 12) are tried; when none reaches N the result is
//! [`CageError::FaceTargetUnreachable`], naming the fewest faces reached (a small N on a
//! shape with handles, or a margin too large for N, can do that).
//!
//! **[`box_cage`]**: the bounding box enlarged by the margin on every side, each side
//! divided into K × K squares of two triangles, vertices shared: 6K² + 2 vertices and 12K²
//! triangles.
//!
//! **[`cage_around`]**: either of the two with the margin given as a fraction of the mesh's
//! bounding-box diagonal (what `morphkit cage make` and the Python binding take).
//!
//! Costs: the envelope is O(resolution³); the simplification O(F log F) in the envelope's
//! F faces, plus the mesh vertices near each collapse.
//!
//! ```
//! use morphkit::cage::make::{make_cage, MakeOptions};
//! use morphkit::mesh::primitives::torus;
//! let t = torus(1.0, 0.3, 32, 16).unwrap();
//! let triangles: Vec<[u32; 3]> = t.triangles().collect();
//! let options = MakeOptions { faces: 300, margin: 0.02, resolution: None };
//! let cage = make_cage(&t.positions, &triangles, &options).unwrap();
//! assert!(cage.triangles.len() <= 300);
//! ```

use super::distance::min_distance;
use super::inside::check_enclosed;
use super::simplify::simplify;
use super::validate::validate;
use super::voxel_envelope::voxel_envelope;
use super::{Cage3, CageError};

/// How [`make_cage`] builds a cage.
#[derive(Clone, Debug, PartialEq)]
pub struct MakeOptions {
    /// The most faces (triangles) the cage may have; at least 4.
    pub faces: usize,
    /// The smallest distance kept between every mesh vertex and the cage, in the mesh's
    /// units; ≥ 0.
    pub margin: f64,
    /// Voxels along the mesh's longest side for the initial envelope (4–512); `None`
    /// chooses 3√faces, clamped to 16–128.
    pub resolution: Option<usize>,
}

/// The most voxel cells the envelope may use.
const MAX_VOXELS: usize = 1 << 26;

/// The bounding box of non-empty, finite positions.
fn bounds(positions: &[[f64; 3]]) -> Result<[[f64; 3]; 2], CageError> {
    let Some(&first) = positions.first() else {
        return Err(CageError::Invalid("the mesh has no vertices".into()));
    };
    let mut b = [first, first];
    for (i, p) in positions.iter().enumerate() {
        if !p.iter().all(|c| c.is_finite()) {
            return Err(CageError::Invalid(format!(
                "mesh vertex {i} is not finite: {p:?}"
            )));
        }
        for k in 0..3 {
            b[0][k] = b[0][k].min(p[k]);
            b[1][k] = b[1][k].max(p[k]);
        }
    }
    Ok(b)
}

fn check_margin(margin: f64) -> Result<(), CageError> {
    if margin.is_finite() && margin >= 0.0 {
        Ok(())
    } else {
        Err(CageError::Invalid(format!(
            "margin {margin}; expected a finite number ≥ 0"
        )))
    }
}

/// A cage of at most `options.faces` triangles around the mesh (see the module docs).
/// `triangles` may be empty (a point cloud), but then thin parts are only followed where
/// the vertices are closer together than the voxels.
pub fn make_cage(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    options: &MakeOptions,
) -> Result<Cage3, CageError> {
    let b = bounds(positions)?;
    check_margin(options.margin)?;
    if options.faces < 4 {
        return Err(CageError::Invalid(format!(
            "{} faces asked for; a closed cage needs at least 4",
            options.faces
        )));
    }
    if let Some(&bad) = triangles
        .iter()
        .flatten()
        .find(|&&i| i as usize >= positions.len())
    {
        return Err(CageError::Invalid(format!(
            "a mesh triangle uses vertex {bad}, but the mesh has {} vertices",
            positions.len()
        )));
    }
    let resolution = match options.resolution {
        Some(r) if (4..=512).contains(&r) => r,
        Some(r) => {
            return Err(CageError::Invalid(format!(
                "resolution {r}; expected 4 to 512 voxels along the longest side"
            )))
        }
        None => ((3.0 * (options.faces as f64).sqrt()).round() as usize).clamp(16, 128),
    };
    let longest = (0..3).map(|k| b[1][k] - b[0][k]).fold(0.0, f64::max);
    let extent = if longest > 0.0 {
        longest
    } else {
        (4.0 * options.margin).max(1.0)
    };
    // A finer envelope follows the shape better but may get stuck above N faces (its
    // collapses are more constrained); then coarser ones are tried, unless the resolution
    // was given.
    let mut reached = usize::MAX;
    let mut r = resolution;
    loop {
        let h = extent / r as f64;
        let dilation = (options.margin / h).ceil() as usize + 1;
        let envelope = voxel_envelope(positions, triangles, h, dilation, MAX_VOXELS)?;
        validate(&envelope)?;
        let cage = simplify(envelope, positions, options.faces, options.margin);
        if cage.triangles.len() <= options.faces {
            return finish(cage, positions, options.margin);
        }
        reached = reached.min(cage.triangles.len());
        let next = r * 2 / 3;
        if options.resolution.is_some() || next < 12 {
            return Err(CageError::FaceTargetUnreachable {
                target: options.faces,
                reached,
            });
        }
        r = next;
    }
}

/// Which cage [`cage_around`] makes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CageShape {
    /// [`make_cage`]: at most `faces` triangles following the shape; `resolution` as in
    /// [`MakeOptions`].
    Envelope {
        faces: usize,
        resolution: Option<usize>,
    },
    /// [`box_cage`]: the bounding box, each side divided into `divisions` × `divisions`
    /// squares.
    Box { divisions: usize },
}

/// A cage around the mesh, `margin` being a fraction of its bounding-box diagonal (the
/// smallest distance from every vertex to the envelope; how far the box is enlarged).
///
/// ```
/// use morphkit::cage::make::{cage_around, CageShape};
/// let square = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 1.0]];
/// let c = cage_around(&square, &[], &CageShape::Box { divisions: 1 }, 0.1).unwrap();
/// assert_eq!(c.triangles.len(), 12);
/// ```
pub fn cage_around(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    shape: &CageShape,
    margin: f64,
) -> Result<Cage3, CageError> {
    check_margin(margin)?;
    let b = bounds(positions)?;
    let diagonal = (0..3)
        .map(|k| (b[1][k] - b[0][k]).powi(2))
        .sum::<f64>()
        .sqrt();
    let margin = margin * diagonal;
    match *shape {
        CageShape::Envelope { faces, resolution } => make_cage(
            positions,
            triangles,
            &MakeOptions {
                faces,
                margin,
                resolution,
            },
        ),
        CageShape::Box { divisions } => box_cage(b, divisions, margin),
    }
}

/// The final checks: valid, every point inside, at least `margin` away.
fn finish(cage: Cage3, points: &[[f64; 3]], margin: f64) -> Result<Cage3, CageError> {
    validate(&cage)?;
    check_enclosed(&cage, points)?;
    if let Some((d, i)) = min_distance(points, &cage) {
        if d < margin * (1.0 - 1e-9) {
            return Err(CageError::Invalid(format!(
                "mesh vertex {i} is {d} from the cage, closer than the margin {margin}"
            )));
        }
    }
    Ok(cage)
}

/// The box `bbox` (`[min, max]`) enlarged by `margin` on every side, each side divided
/// into `k` × `k` squares of two triangles, outward, vertices shared.
///
/// ```
/// use morphkit::cage::make::box_cage;
/// let c = box_cage([[0.0; 3], [1.0, 2.0, 3.0]], 3, 0.1).unwrap();
/// assert_eq!((c.vertices.len(), c.triangles.len()), (6 * 9 + 2, 12 * 9));
/// ```
pub fn box_cage(bbox: [[f64; 3]; 2], k: usize, margin: f64) -> Result<Cage3, CageError> {
    check_margin(margin)?;
    if !(1..=1000).contains(&k) {
        return Err(CageError::Invalid(format!(
            "{k} divisions per box side; expected 1 to 1000"
        )));
    }
    let lo = bbox[0].map(|c| c - margin);
    let hi = bbox[1].map(|c| c + margin);
    for a in 0..3 {
        if !(lo[a].is_finite() && hi[a].is_finite() && hi[a] > lo[a]) {
            return Err(CageError::Invalid(format!(
                "the box is empty or not finite along axis {a} ({} to {}); give a margin above 0 for a flat mesh",
                lo[a], hi[a]
            )));
        }
    }
    let n = k + 1;
    let mut id = vec![u32::MAX; n * n * n];
    let mut vertices = Vec::with_capacity(6 * k * k + 2);
    let mut vertex = |g: [usize; 3], vertices: &mut Vec<[f64; 3]>| {
        let i = (g[2] * n + g[1]) * n + g[0];
        if id[i] == u32::MAX {
            id[i] = vertices.len() as u32;
            vertices.push(std::array::from_fn(|a| {
                if g[a] == k {
                    hi[a]
                } else {
                    lo[a] + (hi[a] - lo[a]) * g[a] as f64 / k as f64
                }
            }));
        }
        id[i]
    };
    let mut triangles = Vec::with_capacity(12 * k * k);
    for a in 0..3 {
        let (u, w) = ((a + 1) % 3, (a + 2) % 3);
        for side in [0, k] {
            for i in 0..k {
                for j in 0..k {
                    let g = |du: usize, dw: usize| {
                        let mut g = [0; 3];
                        g[a] = side;
                        g[u] = i + du;
                        g[w] = j + dw;
                        g
                    };
                    let mut q = [g(0, 0), g(1, 0), g(1, 1), g(0, 1)];
                    if side == 0 {
                        q.reverse();
                    }
                    let q = q.map(|g| vertex(g, &mut vertices));
                    triangles.push([q[0], q[1], q[2]]);
                    triangles.push([q[0], q[2], q[3]]);
                }
            }
        }
    }
    let cage = Cage3 {
        vertices,
        triangles,
    };
    validate(&cage)?;
    Ok(cage)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::primitives::{cuboid, icosphere, torus};
    use crate::mesh::Mesh;

    fn triangles(m: &Mesh) -> Vec<[u32; 3]> {
        m.triangles().collect()
    }

    #[test]
    fn box_cage_counts_and_bounds() {
        for k in 1..=4 {
            let c = box_cage([[-1.0, 0.0, 2.0], [1.0, 1.0, 5.0]], k, 0.5).unwrap();
            assert_eq!(c.vertices.len(), 6 * k * k + 2);
            assert_eq!(c.triangles.len(), 12 * k * k);
            let lo = c.vertices.iter().fold([f64::INFINITY; 3], |m, p| {
                std::array::from_fn(|a| m[a].min(p[a]))
            });
            let hi = c.vertices.iter().fold([f64::NEG_INFINITY; 3], |m, p| {
                std::array::from_fn(|a| m[a].max(p[a]))
            });
            assert_eq!((lo, hi), ([-1.5, -0.5, 1.5], [1.5, 1.5, 5.5]));
            let v = crate::mesh::volume::triangles_volume(&c.vertices, c.triangles.iter().copied());
            assert!((v - 3.0 * 2.0 * 4.0).abs() < 1e-9, "{v}");
        }
        assert!(box_cage([[0.0; 3], [1.0, 1.0, 0.0]], 2, 0.0).is_err());
        assert!(box_cage([[0.0; 3], [1.0; 3]], 0, 0.0).is_err());
    }

    #[test]
    fn cage_around_takes_the_margin_as_a_fraction_of_the_diagonal() {
        // A 3 × 4 × 12 box: diagonal 13, so a margin of 0.1 is 1.3.
        let corners = [
            [0.0, 0.0, 0.0],
            [3.0, 4.0, 12.0],
            [3.0, 0.0, 0.0],
            [0.0, 4.0, 6.0],
        ];
        let shape = CageShape::Box { divisions: 2 };
        let c = cage_around(&corners, &[], &shape, 0.1).unwrap();
        assert_eq!(c, box_cage([[0.0; 3], [3.0, 4.0, 12.0]], 2, 1.3).unwrap());
        let t = torus(1.0, 0.3, 32, 16).unwrap();
        let envelope = CageShape::Envelope {
            faces: 150,
            resolution: None,
        };
        let c = cage_around(&t.positions, &triangles(&t), &envelope, 0.01).unwrap();
        let diagonal = (2.6f64.powi(2) * 2.0 + 0.6f64.powi(2)).sqrt();
        let (d, _) = min_distance(&t.positions, &c).unwrap();
        assert!(d >= 0.01 * diagonal * (1.0 - 1e-9), "{d}");
        assert!(c.triangles.len() <= 150);
        assert!(cage_around(&corners, &[], &shape, -0.1).is_err());
        assert!(cage_around(&[], &[], &shape, 0.1).is_err());
    }

    fn check_made(m: &Mesh, faces: usize, margin: f64) -> Cage3 {
        let options = MakeOptions {
            faces,
            margin,
            resolution: None,
        };
        let cage = make_cage(&m.positions, &triangles(m), &options).unwrap();
        validate(&cage).unwrap();
        assert!(cage.triangles.len() <= faces, "{}", cage.triangles.len());
        check_enclosed(&cage, &m.positions).unwrap();
        let (d, _) = min_distance(&m.positions, &cage).unwrap();
        assert!(d >= margin * (1.0 - 1e-9), "{d}");
        cage
    }

    #[test]
    fn torus_keeps_its_hole() {
        let t = torus(1.0, 0.3, 48, 24).unwrap();
        let cage = check_made(&t, 200, 0.03);
        let interior = super::super::inside::CageInterior::new(&cage);
        assert!(!interior.contains([0.0, 0.0, 0.0]), "the hole was closed");
    }

    #[test]
    fn non_convex_l_shape_is_followed() {
        // Two boxes forming an L, as one point set with both boxes' faces.
        let a = cuboid([0.0, 0.0, 0.0], [3.0, 1.0, 1.0]).unwrap();
        let b = cuboid([0.0, 1.0, 0.0], [1.0, 3.0, 1.0]).unwrap();
        let mut m = a.clone();
        let n = m.positions.len() as u32;
        m.positions.extend(b.positions.iter().copied());
        let tb: Vec<[u32; 3]> = b.triangles().map(|t| t.map(|i| i + n)).collect();
        let mut tris = triangles(&a);
        tris.extend(tb);
        let m = Mesh::from_triangles(m.positions, &tris);
        let cage = check_made(&m, 100, 0.05);
        // The concave corner is not filled in: (2, 2, 0.5) is far outside the L.
        let interior = super::super::inside::CageInterior::new(&cage);
        assert!(!interior.contains([2.2, 2.2, 0.5]));
    }

    #[test]
    fn sphere_and_unreachable_targets() {
        let s = icosphere(3, 1.0).unwrap();
        check_made(&s, 60, 0.02);
        let options = MakeOptions {
            faces: 4,
            margin: 0.02,
            resolution: Some(16),
        };
        match make_cage(&s.positions, &triangles(&s), &options) {
            Err(CageError::FaceTargetUnreachable { target: 4, reached }) => assert!(reached > 4),
            other => panic!("{other:?}"),
        }
        let options = MakeOptions {
            faces: 3,
            ..options
        };
        assert!(make_cage(&s.positions, &triangles(&s), &options).is_err());
        assert!(make_cage(
            &[],
            &[],
            &MakeOptions {
                faces: 100,
                ..options.clone()
            }
        )
        .is_err());
    }
}
