//! Loop subdivision of a triangle mesh (C. Loop, "Smooth Subdivision Surfaces Based on
//! Triangles", 1987): every triangle is split into four at its edge midpoints.
//!
//! - **Odd (new edge) vertices**: 3/8 of each edge end plus 1/8 of each opposite vertex; the
//!   plain midpoint on boundary edges.
//! - **Even (old) vertices**, in [`subdivide_smooth`] only: an interior vertex of valence n
//!   moves to (1 − nβ)·p + β·Σ neighbours with Warren's β = 3/(8n) (3/16 for n = 3); a
//!   boundary vertex to 3/4·p + 1/8·(its two boundary neighbours); a vertex with any other
//!   number of boundary edges (non-manifold) stays. Repeated, this converges to Loop's limit
//!   surface: C² except at extraordinary vertices (C¹ there), with no creases.
//! - [`subdivide`] keeps the old vertices where they are. The result interpolates the coarse
//!   mesh but keeps its vertices as dimples and its edges as creases at every level; it is
//!   meant for texture coordinates, which must stay where the coarse layout put them.
//!
//! Both keep the old vertices' ids, so landmarks defined on the coarse mesh are vertex ids
//! of the fine one (with [`subdivide_smooth`], on the smooth surface rather than at the
//! coarse positions). One level maps V vertices, E edges, F triangles to V + E vertices and
//! 4F triangles, in O(F) time with a hash map of edges. Both give the same triangles.
//!
//! ```
//! use morphkit::face::subdivide::{subdivide, subdivide_smooth};
//! let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
//! let (q, t) = subdivide(&p, &[[0, 1, 2]]);
//! assert_eq!((q.len(), t.len()), (6, 4));
//! assert_eq!(q[3], [0.5, 0.0, 0.0]); // a boundary edge: the midpoint
//! let (r, u) = subdivide_smooth(&p, &[[0, 1, 2]]);
//! assert_eq!(u, t);
//! assert_eq!(r[0], [0.125, 0.125, 0.0]); // 3/4 of itself, 1/8 of each boundary neighbour
//! ```

use std::collections::HashMap;

/// One level of interpolating subdivision: vertices `0..positions.len()` are unchanged; new
/// vertices follow in the order their edges are first met. Triangles keep their orientation.
///
/// # Panics
/// If a triangle refers to a vertex that does not exist.
pub fn subdivide(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let (out, tris, _) = split(positions, triangles);
    (out, tris)
}

/// One level of Loop subdivision: as [`subdivide`], and the old vertices (ids
/// `0..positions.len()`) move by Loop's even rule (see the module docs).
///
/// # Panics
/// If a triangle refers to a vertex that does not exist.
pub fn subdivide_smooth(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let (mut out, tris, edges) = split(positions, triangles);
    let n = positions.len();
    // Per old vertex: Σ neighbours, valence, Σ boundary neighbours, boundary edges.
    let mut sum = vec![[0.0; 3]; n];
    let mut valence = vec![0u32; n];
    let mut boundary_sum = vec![[0.0; 3]; n];
    let mut boundary = vec![0u32; n];
    // In a fixed order (the hash map's is random): the same sums, to the last bit, every run.
    let mut sorted: Vec<_> = edges
        .iter()
        .map(|(&k, &(_, _, count))| (k, count))
        .collect();
    sorted.sort_unstable();
    for ((a, b), count) in sorted {
        let (a, b) = (a as usize, b as usize);
        for (v, other) in [(a, b), (b, a)] {
            valence[v] += 1;
            for k in 0..3 {
                sum[v][k] += positions[other][k];
            }
            if count == 1 {
                boundary[v] += 1;
                for k in 0..3 {
                    boundary_sum[v][k] += positions[other][k];
                }
            }
        }
    }
    for v in 0..n {
        let p = positions[v];
        out[v] = match (boundary[v], valence[v]) {
            (0, k) if k >= 3 => {
                let beta = if k == 3 {
                    3.0 / 16.0
                } else {
                    3.0 / (8.0 * k as f64)
                };
                let keep = 1.0 - k as f64 * beta;
                std::array::from_fn(|c| keep * p[c] + beta * sum[v][c])
            }
            (2, _) => std::array::from_fn(|c| 0.75 * p[c] + 0.125 * boundary_sum[v][c]),
            _ => p,
        };
    }
    (out, tris)
}

/// Per edge (smaller id, larger id): its new vertex, up to two opposite vertices, and how
/// many triangles have it.
type Edges = HashMap<(u32, u32), (u32, [u32; 2], u8)>;

/// The 1-to-4 split with the odd vertices placed; old vertices unchanged.
fn split(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> (Vec<[f64; 3]>, Vec<[u32; 3]>, Edges) {
    let key = |a: u32, b: u32| (a.min(b), a.max(b));
    // Per edge: its new vertex id and the opposite vertices seen so far.
    let mut edges: Edges = HashMap::with_capacity(triangles.len() * 2);
    let mut next = positions.len() as u32;
    let mut mids = Vec::with_capacity(triangles.len());
    for t in triangles {
        let mut m = [0u32; 3];
        for e in 0..3 {
            let (a, b, c) = (t[e], t[(e + 1) % 3], t[(e + 2) % 3]);
            let entry = edges.entry(key(a, b)).or_insert_with(|| {
                next += 1;
                (next - 1, [0, 0], 0)
            });
            if entry.2 < 2 {
                entry.1[entry.2 as usize] = c;
            }
            entry.2 = entry.2.saturating_add(1);
            m[e] = entry.0;
        }
        mids.push(m);
    }
    let mut out = positions.to_vec();
    out.resize(next as usize, [0.0; 3]);
    for (&(a, b), &(id, opp, count)) in &edges {
        let (pa, pb) = (positions[a as usize], positions[b as usize]);
        out[id as usize] = if count == 2 {
            let (pc, pd) = (positions[opp[0] as usize], positions[opp[1] as usize]);
            std::array::from_fn(|k| 0.375 * (pa[k] + pb[k]) + 0.125 * (pc[k] + pd[k]))
        } else {
            std::array::from_fn(|k| 0.5 * (pa[k] + pb[k]))
        };
    }
    let mut tris = Vec::with_capacity(4 * triangles.len());
    for (t, m) in triangles.iter().zip(&mids) {
        // m[0] on edge (t0, t1), m[1] on (t1, t2), m[2] on (t2, t0).
        tris.push([t[0], m[0], m[2]]);
        tris.push([m[0], t[1], m[1]]);
        tris.push([m[2], m[1], t[2]]);
        tris.push([m[0], m[1], m[2]]);
    }
    (out, tris, edges)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_and_kept_vertices() {
        let p = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 1.0, 1.0],
        ];
        let t = [[0, 1, 2], [1, 3, 2]];
        let (q, s) = subdivide(&p, &t);
        assert_eq!(q.len(), 4 + 5);
        assert_eq!(s.len(), 8);
        assert_eq!(&q[..4], &p[..]);
        // The shared edge (1, 2): 3/8 (p1 + p2) + 1/8 (p0 + p3).
        let shared = q[4..]
            .iter()
            .filter(|v| (v[2] - 0.125).abs() < 1e-12)
            .count();
        assert_eq!(shared, 1);
    }

    /// A closed octahedron, subdivided smoothly again and again, tends to a smooth convex
    /// surface: every vertex's normal agrees with its neighbours' ever more closely.
    #[test]
    fn smooth_subdivision_smooths_an_octahedron() {
        let o = crate::mesh::primitives::octahedron([0.0; 3], 1.0).unwrap();
        let mut t: Vec<[u32; 3]> = o.triangles().collect();
        let mut p = o.positions;
        let mut worst = Vec::new();
        for _ in 0..4 {
            (p, t) = subdivide_smooth(&p, &t);
            let mesh = crate::mesh::Mesh::from_triangles(p.clone(), &t);
            let n = crate::mesh::vertex_normals::vertex_normals(&mesh);
            let mut w: f64 = 1.0;
            for tri in &t {
                for e in 0..3 {
                    let (a, b) = (tri[e] as usize, tri[(e + 1) % 3] as usize);
                    w = w.min(crate::geom::vec3::dot(n[a], n[b]));
                }
            }
            worst.push(w);
        }
        // The largest angle between neighbouring normals shrinks by about 0.71 per level
        // (60°, 43°, 30°, 21°: the rate at the six valence-4 vertices; the edge lengths
        // halve, so the surface tends to a smooth one).
        for k in 1..worst.len() {
            let (a, b) = (worst[k - 1].acos(), worst[k].acos());
            assert!(b < 0.75 * a, "level {k}: {a} → {b} rad");
        }
        assert!(worst[3].acos().to_degrees() < 25.0);
        // Symmetric about the origin, and inside the octahedron (an approximating scheme).
        assert!(p
            .iter()
            .all(|v| v.iter().map(|x| x.abs()).sum::<f64>() < 1.0));
        // The old vertex 0 stays on the x axis (by symmetry) and moves inward.
        assert!(p[0][1].abs() < 1e-12 && p[0][2].abs() < 1e-12 && p[0][0] < 1.0);
    }

    #[test]
    fn boundary_vertices_follow_the_boundary_curve() {
        // A fan of four triangles around vertex 0 whose rim is a square: 0 is interior
        // (valence 4), the rim vertices are boundary vertices.
        let p = vec![
            [0.0, 0.0, 1.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [-1.0, 0.0, 0.0],
            [0.0, -1.0, 0.0],
        ];
        let t = [[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 1]];
        let (q, s) = subdivide_smooth(&p, &t);
        assert_eq!(s, subdivide(&p, &t).1);
        // Interior, valence 4: β = 3/32; (1 − 4β)·p0 + β·Σ rim = 5/8·(0, 0, 1).
        assert!((q[0][2] - 0.625).abs() < 1e-12 && q[0][0].abs() < 1e-12);
        // A rim corner: 3/4·(1, 0, 0) + 1/8·((0, 1, 0) + (0, −1, 0)); stays in z = 0.
        assert_eq!(q[1], [0.75, 0.0, 0.0]);
    }
}
