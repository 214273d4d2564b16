//! Checking that a 3D cage is usable: a closed, manifold, consistently and outward oriented
//! triangle surface that does not intersect itself.
//!
//! The checks, in order, each reporting the first offender (in face order):
//! 1. at least 4 vertices and one triangle, all coordinates finite, all indices in range;
//! 2. no degenerate triangle: a repeated index or three collinear corners (exact: the
//!    three axis projections all have zero signed area, by [`orient2d`]);
//! 3. every undirected edge used by exactly two triangles — once is an open edge, three or
//!    more a non-manifold edge — in opposite directions (consistent orientation); O(E log E)
//!    by sorting the directed edges;
//! 4. every vertex manifold: the triangles around it form a single fan (their link edges
//!    form one cycle), not two cones touching at the vertex;
//! 5. outward: the signed volume ([`triangles_volume`]) is positive;
//! 6. no self-intersection: every pair of triangles whose bounding boxes overlap (found
//!    with a [`TriangleGrid`]) is tested exactly by [`faces_intersect`] — faces that share
//!    a vertex or an edge may meet only there. About O(F) for well-shaped triangles, in
//!    parallel; a 10 000-face cage takes a few milliseconds.
//!
//! Unreferenced vertices are allowed (they get no weight from the surface).
//!
//! ```
//! use morphkit::cage::{validate::validate, Cage3, CageError};
//! use morphkit::mesh::primitives::cuboid;
//! let mut cage = Cage3::from_mesh(&cuboid([0.0; 3], [1.0; 3]).unwrap());
//! validate(&cage).unwrap();
//! cage.triangles.pop();
//! assert!(matches!(validate(&cage), Err(CageError::OpenEdge { .. })));
//! ```

use super::triangle_grid::{boxes_overlap, triangle_box, TriangleGrid};
use super::triangle_intersection::faces_intersect;
use super::{Cage3, CageError};
use crate::geom::{orient2d, Point2};
use crate::mesh::volume::triangles_volume;
use rayon::prelude::*;

/// Checks everything listed in the module docs; the error names the first offending
/// vertex, edge or face(s).
pub fn validate(cage: &Cage3) -> Result<(), CageError> {
    check_elements(cage)?;
    check_edges(&cage.triangles)?;
    check_vertex_fans(cage.vertices.len(), &cage.triangles)?;
    let volume = triangles_volume(&cage.vertices, cage.triangles.iter().copied());
    if volume.is_nan() || volume <= 0.0 {
        return Err(CageError::InsideOut { volume });
    }
    if let Some(faces) = first_self_intersection(&cage.vertices, &cage.triangles) {
        return Err(CageError::SelfIntersection { faces });
    }
    Ok(())
}

/// Counts, finiteness, index range and degenerate triangles.
pub(crate) fn check_elements(cage: &Cage3) -> Result<(), CageError> {
    let n = cage.vertices.len();
    if n < 4 {
        return Err(CageError::TooFewVertices {
            count: n,
            needed: 4,
        });
    }
    if let Some(index) = cage
        .vertices
        .iter()
        .position(|p| !p.iter().all(|c| c.is_finite()))
    {
        return Err(CageError::NonFinite { index });
    }
    if cage.triangles.len() < 4 {
        return Err(CageError::TooFewTriangles {
            count: cage.triangles.len(),
            needed: 4,
        });
    }
    for (face, t) in cage.triangles.iter().enumerate() {
        if let Some(&index) = t.iter().find(|&&i| i as usize >= n) {
            return Err(CageError::IndexOutOfRange {
                face,
                index,
                count: n,
            });
        }
        if is_degenerate(cage.triangles[face].map(|i| cage.vertices[i as usize])) {
            return Err(CageError::DegenerateTriangle { face, vertices: *t });
        }
    }
    Ok(())
}

/// Zero area, exactly: all three axis projections are collinear.
fn is_degenerate([a, b, c]: [[f64; 3]; 3]) -> bool {
    [(0, 1), (1, 2), (2, 0)].iter().all(|&(i, j)| {
        let p = |q: [f64; 3]| Point2::new(q[i], q[j]);
        orient2d(p(a), p(b), p(c)) == 0.0
    })
}

/// Every edge in exactly two triangles, in opposite directions.
pub(crate) fn check_edges(triangles: &[[u32; 3]]) -> Result<(), CageError> {
    // (low, high, forward, face)
    let mut edges: Vec<(u32, u32, bool, u32)> = triangles
        .iter()
        .enumerate()
        .flat_map(|(f, t)| {
            (0..3).map(move |k| {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                (a.min(b), a.max(b), a < b, f as u32)
            })
        })
        .collect();
    edges.par_sort_unstable();
    let mut worst: Option<(u32, CageError)> = None;
    for group in edges.chunk_by(|x, y| x.0 == y.0 && x.1 == y.1) {
        let first = group[0];
        let directed = if first.2 {
            [first.0, first.1]
        } else {
            [first.1, first.0]
        };
        let error = match group.len() {
            2 if group[0].2 != group[1].2 => continue,
            1 => CageError::OpenEdge {
                edge: directed,
                face: first.3 as usize,
            },
            2 => CageError::InconsistentOrientation {
                edge: directed,
                faces: [group[0].3 as usize, group[1].3 as usize],
            },
            uses => CageError::NonManifoldEdge {
                edge: [first.0, first.1],
                faces: group.iter().map(|e| e.3 as usize).collect(),
                uses,
            },
        };
        if worst.as_ref().is_none_or(|w| first.3 < w.0) {
            worst = Some((first.3, error));
        }
    }
    worst.map_or(Ok(()), |(_, e)| Err(e))
}

/// Every vertex's triangles form one fan. Assumes [`check_edges`] passed, so that around
/// each vertex v the corners (v, x, y) map each x to one y, a permutation of the link.
pub(crate) fn check_vertex_fans(vertices: usize, triangles: &[[u32; 3]]) -> Result<(), CageError> {
    let mut count = vec![0u32; vertices + 1];
    for t in triangles {
        for &v in t {
            count[v as usize + 1] += 1;
        }
    }
    for i in 1..count.len() {
        count[i] += count[i - 1];
    }
    let mut fill = count.clone();
    let mut links = vec![(0u32, 0u32); 3 * triangles.len()];
    for t in triangles {
        for k in 0..3 {
            let v = t[k] as usize;
            links[fill[v] as usize] = (t[(k + 1) % 3], t[(k + 2) % 3]);
            fill[v] += 1;
        }
    }
    let bad = (0..vertices).into_par_iter().find_first(|&v| {
        let link = &links[count[v] as usize..count[v + 1] as usize];
        let Some(&(start, _)) = link.first() else {
            return false;
        };
        let (mut x, mut steps) = (start, 0);
        loop {
            let Some(&(_, y)) = link.iter().find(|e| e.0 == x) else {
                return true;
            };
            x = y;
            steps += 1;
            if x == start || steps > link.len() {
                break;
            }
        }
        steps != link.len()
    });
    match bad {
        Some(vertex) => Err(CageError::NonManifoldVertex { vertex }),
        None => Ok(()),
    }
}

/// The first pair of faces (lowest first face, then lowest second) that intersect other
/// than along their shared elements.
pub(crate) fn first_self_intersection(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
) -> Option<[usize; 2]> {
    let grid = TriangleGrid::of_triangles(positions, triangles);
    let boxes: Vec<_> = triangles
        .iter()
        .map(|t| triangle_box(t.map(|i| positions[i as usize])))
        .collect();
    (0..triangles.len())
        .into_par_iter()
        .map_init(Vec::new, |candidates, f| {
            grid.candidates(&boxes[f], candidates);
            candidates
                .iter()
                .map(|&g| g as usize)
                .filter(|&g| g > f && boxes_overlap(&boxes[f], &boxes[g]))
                .find(|&g| faces_intersect(positions, triangles[f], triangles[g]))
                .map(|g| [f, g])
        })
        .find_first(|x| x.is_some())
        .flatten()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::primitives::icosphere;

    fn sphere() -> Cage3 {
        let m = icosphere(2, 1.0).unwrap();
        Cage3 {
            triangles: m.triangles().collect(),
            vertices: m.positions,
        }
    }

    fn message(c: &Cage3) -> String {
        validate(c).unwrap_err().to_string()
    }

    #[test]
    fn a_sphere_is_valid() {
        validate(&sphere()).unwrap();
    }

    #[test]
    fn elements() {
        let mut c = sphere();
        c.vertices[5][1] = f64::NAN;
        assert_eq!(validate(&c), Err(CageError::NonFinite { index: 5 }));
        let mut c = sphere();
        c.triangles[7][2] = 10_000;
        assert!(message(&c).contains("triangle 7"), "{}", message(&c));
        let mut c = sphere();
        c.triangles[3] = [1, 1, 2];
        assert!(matches!(
            validate(&c),
            Err(CageError::DegenerateTriangle { face: 3, .. })
        ));
        let mut c = sphere();
        c.vertices = c.vertices[..3].to_vec();
        assert!(matches!(
            validate(&c),
            Err(CageError::TooFewVertices { count: 3, .. })
        ));
    }

    #[test]
    fn open_edge_names_its_vertices() {
        let mut c = sphere();
        let removed = c.triangles.remove(10);
        let m = message(&c);
        match validate(&c).unwrap_err() {
            CageError::OpenEdge { edge, .. } => {
                assert!(edge.iter().all(|v| removed.contains(v)), "{edge:?}");
                assert!(m.contains(&format!("edge {}–{}", edge[0], edge[1])), "{m}");
            }
            e => panic!("{e}"),
        }
        assert!(m.contains("open"), "{m}");
    }

    #[test]
    fn flipped_face_names_the_edge_and_both_faces() {
        let mut c = sphere();
        c.triangles[12].swap(1, 2);
        match validate(&c).unwrap_err() {
            CageError::InconsistentOrientation { faces, edge } => {
                assert!(faces.contains(&12), "{faces:?}");
                let t = c.triangles[12];
                assert!(edge.iter().all(|v| t.contains(v)));
                let m = message(&c);
                assert!(m.contains(&format!("edge {}–{}", edge[0], edge[1])), "{m}");
                assert!(
                    m.contains(&format!("faces {} and {}", faces[0], faces[1])),
                    "{m}"
                );
            }
            e => panic!("{e}"),
        }
    }

    #[test]
    fn inside_out() {
        let mut c = sphere();
        for t in &mut c.triangles {
            t.swap(1, 2);
        }
        let m = message(&c);
        assert!(m.contains("inside out"), "{m}");
    }

    /// A tetrahedron with outward faces.
    fn tetrahedron() -> Cage3 {
        Cage3 {
            vertices: vec![
                [0.0, 0.0, 0.0],
                [0.0, 0.0, 1.0],
                [1.0, 1.0, 0.5],
                [1.0, -1.0, 0.5],
            ],
            triangles: vec![[0, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]],
        }
    }

    /// `a` and `a` mapped by `f` (an orientation-reversing map), as one cage; vertices
    /// below `keep` are shared.
    fn with_mirror(a: &Cage3, keep: u32, f: impl Fn([f64; 3]) -> [f64; 3]) -> Cage3 {
        let mut c = a.clone();
        let n = a.vertices.len() as u32;
        c.vertices
            .extend(a.vertices[keep as usize..].iter().map(|&p| f(p)));
        for t in &a.triangles {
            let m = t.map(|i| if i < keep { i } else { i - keep + n });
            c.triangles.push([m[0], m[2], m[1]]);
        }
        c
    }

    #[test]
    fn non_manifold_edge_and_vertex() {
        let a = tetrahedron();
        validate(&a).unwrap();
        // Mirrored in x and glued along edge 0–1: the edge has four faces.
        let glued = with_mirror(&a, 2, |p| [-p[0], p[1], p[2]]);
        match validate(&glued).unwrap_err() {
            CageError::NonManifoldEdge { edge, uses, .. } => {
                assert_eq!((edge, uses), ([0, 1], 4));
            }
            e => panic!("{e}"),
        }
        assert!(message(&glued).contains("edge 0–1"), "{}", message(&glued));
        // Reflected through vertex 0 (the origin): two tetrahedra touching at vertex 0 only.
        let touching = with_mirror(&a, 1, |p| p.map(|c| -c));
        assert_eq!(
            validate(&touching),
            Err(CageError::NonManifoldVertex { vertex: 0 })
        );
        assert!(message(&touching).contains("vertex 0"));
    }

    #[test]
    fn self_intersection_names_two_faces() {
        // Two spheres overlapping, as one cage.
        let mut c = sphere();
        let s = sphere();
        let n = c.vertices.len() as u32;
        c.vertices
            .extend(s.vertices.iter().map(|p| [p[0] + 1.0, p[1], p[2]]));
        c.triangles
            .extend(s.triangles.iter().map(|t| t.map(|i| i + n)));
        match validate(&c).unwrap_err() {
            CageError::SelfIntersection { faces: [f, g] } => {
                assert!(f < s.triangles.len() && g >= s.triangles.len());
                let p = |t: [u32; 3]| t.map(|i| c.vertices[i as usize]);
                assert!(super::super::triangle_intersection::triangles_intersect(
                    p(c.triangles[f]),
                    p(c.triangles[g])
                ));
            }
            e => panic!("{e}"),
        }
        // Apart, they are fine.
        for p in &mut c.vertices[n as usize..] {
            p[0] += 2.0;
        }
        validate(&c).unwrap();
        // One vertex pushed through the opposite side of the sphere.
        let mut dent = sphere();
        let top = (0..dent.vertices.len())
            .max_by(|&i, &j| dent.vertices[i][2].total_cmp(&dent.vertices[j][2]))
            .unwrap();
        dent.vertices[top][2] = -1.5;
        assert!(matches!(
            validate(&dent),
            Err(CageError::SelfIntersection { .. })
        ));
    }
}
