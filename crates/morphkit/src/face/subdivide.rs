//! Interpolating subdivision of a triangle mesh: every triangle is split into four at its
//! edge midpoints, and the new edge vertices are placed by Loop's edge rule
//! (3/8 of each edge end plus 1/8 of each opposite vertex; the plain midpoint on boundary
//! edges), while **the old vertices keep their ids and positions** — so landmarks defined on
//! the coarse mesh are still vertex ids of the fine one.
//!
//! Source: C. Loop, "Smooth Subdivision Surfaces Based on Triangles", 1987 (the odd-vertex
//! rule only; moving the even vertices as Loop does would shift the landmarks).
//! One level maps V vertices, E edges, F triangles to V + E vertices and 4F triangles, in
//! O(F) time with a hash map of edges. The result is not C¹ like Loop's limit surface, but
//! creases of the coarse mesh are softened at every level.
//!
//! ```
//! use morphkit::face::subdivide::subdivide;
//! let (p, t) = subdivide(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], &[[0, 1, 2]]);
//! assert_eq!((p.len(), t.len()), (6, 4));
//! assert_eq!(p[3], [0.5, 0.0, 0.0]); // a boundary edge: the midpoint
//! ```

use std::collections::HashMap;

/// One level of subdivision. Vertices `0..positions.len()` are unchanged; new vertices
/// follow in the order their edges are first met. Triangles keep their orientation.
///
/// # Panics
/// If a triangle refers to a vertex that does not exist.
pub fn subdivide(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let key = |a: u32, b: u32| (a.min(b), a.max(b));
    // Per edge: its new vertex id and the opposite vertices seen so far.
    let mut edges: HashMap<(u32, u32), (u32, [u32; 2], u8)> =
        HashMap::with_capacity(triangles.len() * 2);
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
    (out, tris)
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
}
