//! The rest geometry of a triangle cage that the 3D coordinate systems precompute once:
//! the cheap checks of a [`Cage3`], its undirected edges (each once, so per-edge work is
//! shared by the two triangles on it), each triangle's edges with their direction, and the
//! unit outward normals, plane offsets and areas of the triangles.
//!
//! Checks (O(V + T)): at least 4 vertices and 4 triangles, every coordinate finite, every
//! index below the vertex count, and no triangle of (near) zero area: ‖(b − a) × (c − a)‖ ≤
//! 10⁻¹² · (longest edge)² is an error naming the triangle. Closedness, manifoldness and
//! orientation are *not* checked here.
//!
//! [`closest_on_triangle`] (Ericson, *Real-Time Collision Detection*, 2005, §5.1.5) gives the
//! barycentric coordinates of the point of a triangle closest to a query point, used to
//! snap points lying on the cage surface.

use super::{Cage3, CageError};
use crate::geom::vec3::{cross, dot, sub};
use std::cell::RefCell;
use std::collections::HashMap;

/// A triangle whose doubled area is at most this times its longest edge squared is
/// degenerate (dimensionless; 10⁻¹² is far below any cage a user draws).
const DEGENERATE_RATIO: f64 = 1e-12;

/// The checked rest cage and its per-edge and per-triangle data.
#[derive(Clone, Debug)]
pub(crate) struct RestTriangles {
    pub vertices: Vec<[f64; 3]>,
    pub triangles: Vec<[u32; 3]>,
    /// The undirected edges, `[a, b]` with a < b, each once.
    pub edges: Vec<[u32; 2]>,
    /// For triangle t, `face_edges[t][l]` is the edge from corner l to corner l + 1 (mod 3).
    pub face_edges: Vec<[u32; 3]>,
    /// +1 where the triangle runs along its edge as stored (a → b), −1 where it runs b → a.
    pub face_signs: Vec<[f64; 3]>,
    /// Unit outward normals n (counter-clockwise corners seen from outside).
    pub normals: Vec<[f64; 3]>,
    /// n · (corner 0): a point x is at signed height n · x − offset above the plane.
    pub offsets: Vec<f64>,
    /// ‖(b − a) × (c − a)‖, twice the area.
    pub double_areas: Vec<f64>,
    /// The diagonal of the cage's bounding box (the length unit of tolerances).
    pub scale: f64,
}

impl RestTriangles {
    /// Checks `cage` and precomputes its edges, normals and areas.
    pub fn new(cage: &Cage3) -> Result<Self, CageError> {
        // Counts, finiteness, index range and exactly-zero areas; near-zero areas below.
        super::validate::check_elements(cage)?;
        let mut lo = cage.vertices[0];
        let mut hi = lo;
        for p in &cage.vertices {
            for c in 0..3 {
                lo[c] = lo[c].min(p[c]);
                hi[c] = hi[c].max(p[c]);
            }
        }
        let scale = dot(sub(hi, lo), sub(hi, lo)).sqrt();
        let nt = cage.triangles.len();
        let mut edge_of: HashMap<(u32, u32), u32> = HashMap::with_capacity(nt * 3 / 2);
        let mut rest = RestTriangles {
            vertices: cage.vertices.clone(),
            triangles: cage.triangles.clone(),
            edges: Vec::with_capacity(nt * 3 / 2),
            face_edges: Vec::with_capacity(nt),
            face_signs: Vec::with_capacity(nt),
            normals: Vec::with_capacity(nt),
            offsets: Vec::with_capacity(nt),
            double_areas: Vec::with_capacity(nt),
            scale,
        };
        for (face, tri) in cage.triangles.iter().enumerate() {
            let p = tri.map(|i| cage.vertices[i as usize]);
            let c = cross(sub(p[1], p[0]), sub(p[2], p[0]));
            let double_area = dot(c, c).sqrt();
            let longest = (0..3)
                .map(|l| {
                    let e = sub(p[(l + 1) % 3], p[l]);
                    dot(e, e)
                })
                .fold(0.0, f64::max);
            // (Written so that a NaN area is degenerate too.)
            if double_area.is_nan() || double_area <= DEGENERATE_RATIO * longest {
                return Err(CageError::DegenerateTriangle {
                    face,
                    vertices: *tri,
                });
            }
            let n = c.map(|x| x / double_area);
            let mut edges = [0u32; 3];
            let mut signs = [0f64; 3];
            for l in 0..3 {
                let (a, b) = (tri[l], tri[(l + 1) % 3]);
                let key = (a.min(b), a.max(b));
                let next = rest.edges.len() as u32;
                edges[l] = *edge_of.entry(key).or_insert_with(|| {
                    rest.edges.push([key.0, key.1]);
                    next
                });
                signs[l] = if a < b { 1.0 } else { -1.0 };
            }
            rest.face_edges.push(edges);
            rest.face_signs.push(signs);
            rest.offsets.push(dot(n, p[0]));
            rest.normals.push(n);
            rest.double_areas.push(double_area);
        }
        Ok(rest)
    }

    /// The corners of triangle `t`.
    pub fn corners(&self, t: usize) -> [[f64; 3]; 3] {
        self.triangles[t].map(|i| self.vertices[i as usize])
    }
}

thread_local! {
    static SCRATCH: RefCell<Vec<f64>> = const { RefCell::new(Vec::new()) };
}

/// Runs `f` on this thread's scratch buffer of at least `len` numbers (grown once, reused by
/// every later call on the thread, so the per-point evaluations do not allocate).
pub(crate) fn with_scratch<R>(len: usize, f: impl FnOnce(&mut [f64]) -> R) -> R {
    SCRATCH.with(|s| {
        let mut s = s.borrow_mut();
        if s.len() < len {
            s.resize(len, 0.0);
        }
        f(&mut s[..len])
    })
}

/// The barycentric coordinates (λ₀, λ₁, λ₂), each in [0, 1], Σ = 1, of the point of triangle
/// `abc` closest to `p`, and its squared distance to `p`.
pub(crate) fn closest_on_triangle(p: [f64; 3], [a, b, c]: [[f64; 3]; 3]) -> ([f64; 3], f64) {
    let ab = sub(b, a);
    let ac = sub(c, a);
    let ap = sub(p, a);
    let d1 = dot(ab, ap);
    let d2 = dot(ac, ap);
    let bary = 'region: {
        if d1 <= 0.0 && d2 <= 0.0 {
            break 'region [1.0, 0.0, 0.0];
        }
        let bp = sub(p, b);
        let d3 = dot(ab, bp);
        let d4 = dot(ac, bp);
        if d3 >= 0.0 && d4 <= d3 {
            break 'region [0.0, 1.0, 0.0];
        }
        let vc = d1 * d4 - d3 * d2;
        if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
            let v = d1 / (d1 - d3);
            break 'region [1.0 - v, v, 0.0];
        }
        let cp = sub(p, c);
        let d5 = dot(ab, cp);
        let d6 = dot(ac, cp);
        if d6 >= 0.0 && d5 <= d6 {
            break 'region [0.0, 0.0, 1.0];
        }
        let vb = d5 * d2 - d1 * d6;
        if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
            let w = d2 / (d2 - d6);
            break 'region [1.0 - w, 0.0, w];
        }
        let va = d3 * d6 - d5 * d4;
        if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
            let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
            break 'region [0.0, 1.0 - w, w];
        }
        let denom = 1.0 / (va + vb + vc);
        let v = vb * denom;
        let w = vc * denom;
        [1.0 - v - w, v, w]
    };
    let q: [f64; 3] = std::array::from_fn(|k| bary[0] * a[k] + bary[1] * b[k] + bary[2] * c[k]);
    let d = sub(p, q);
    (bary, dot(d, d))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::cage::Coordinates3;
    use crate::mesh::primitives::{cuboid, icosphere};

    fn cage_of(mesh: crate::mesh::Mesh) -> Cage3 {
        Cage3 {
            triangles: mesh.triangles().collect(),
            vertices: mesh.positions,
        }
    }

    /// The icosphere of radius 1 subdivided once (42 vertices, 80 triangles).
    pub(crate) fn sphere() -> Cage3 {
        cage_of(icosphere(1, 1.0).unwrap())
    }

    /// The box [0, 1] × [0, 1.2] × [0, 0.9], its quads fanned into triangles.
    pub(crate) fn block() -> Cage3 {
        cage_of(cuboid([0.0, 0.0, 0.0], [1.0, 1.2, 0.9]).unwrap())
    }

    pub(crate) fn weights(c: &impl Coordinates3, x: [f64; 3]) -> Vec<f64> {
        let mut w = vec![0.0; c.len()];
        c.weights(x, &mut w);
        w
    }

    /// The unit tetrahedron, faces outward.
    pub(crate) fn tetrahedron() -> Cage3 {
        Cage3 {
            vertices: vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [0.0, 0.0, 1.0],
            ],
            triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        }
    }

    #[test]
    fn edges_are_shared_and_normals_point_out() {
        let r = RestTriangles::new(&tetrahedron()).unwrap();
        assert_eq!(r.edges.len(), 6);
        assert_eq!(r.normals[0], [0.0, 0.0, -1.0]);
        let s = 1.0 / 3f64.sqrt();
        for (a, b) in r.normals[3].iter().zip([s, s, s]) {
            assert!((a - b).abs() < 1e-15);
        }
        // Every edge is used twice, once in each direction.
        let mut uses = [0.0; 6];
        for (e, s) in r.face_edges.iter().zip(&r.face_signs) {
            for l in 0..3 {
                uses[e[l] as usize] += s[l];
            }
        }
        assert!(uses.iter().all(|&u| u == 0.0));
    }

    #[test]
    fn bad_cages_name_what_is_wrong() {
        let mut c = tetrahedron();
        c.vertices[2][1] = f64::NAN;
        assert_eq!(
            RestTriangles::new(&c).unwrap_err(),
            CageError::NonFinite { index: 2 }
        );
        let mut c = tetrahedron();
        c.triangles[1][2] = 9;
        let e = RestTriangles::new(&c).unwrap_err();
        assert_eq!(
            e.to_string(),
            "cage triangle 1 refers to vertex 9 but the cage has 4 vertices"
        );
        let mut c = tetrahedron();
        c.triangles[3] = [1, 2, 2];
        assert!(matches!(
            RestTriangles::new(&c).unwrap_err(),
            CageError::DegenerateTriangle { face: 3, .. }
        ));
        let mut c = tetrahedron();
        c.vertices.truncate(3);
        assert!(matches!(
            RestTriangles::new(&c).unwrap_err(),
            CageError::TooFewVertices { count: 3, .. }
        ));
    }

    #[test]
    fn closest_point_regions() {
        let t = [[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 2.0, 0.0]];
        let (b, d) = closest_on_triangle([0.5, 0.5, 3.0], t);
        assert_eq!((b, d), ([0.5, 0.25, 0.25], 9.0));
        let (b, d) = closest_on_triangle([-1.0, -1.0, 0.0], t);
        assert_eq!((b, d), ([1.0, 0.0, 0.0], 2.0));
        let (b, d) = closest_on_triangle([1.0, -1.0, 0.0], t);
        assert_eq!((b, d), ([0.5, 0.5, 0.0], 1.0));
        let (b, d) = closest_on_triangle([2.0, 2.0, 0.0], t);
        assert_eq!((b, d), ([0.0, 0.5, 0.5], 2.0));
    }
}
