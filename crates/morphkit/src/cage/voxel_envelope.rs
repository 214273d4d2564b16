//! A closed, manifold envelope of a mesh from voxels: the starting surface of
//! [`super::make::make_cage`].
//!
//! **Algorithm**:
//! 1. mark the voxels (cubes of side `h`) that hold a vertex of the mesh or a sample of one
//!    of its triangles (barycentric samples at most h/2 apart);
//! 2. dilate the marked set by `d` voxels (the 26-neighbourhood, separably along x, y, z);
//! 3. flood-fill the outside from the grid's padded border (6-connected) and take the
//!    solid as everything the flood did not reach, which fills every cavity;
//! 4. make the boundary manifold: wherever the 2×2×2 voxels around a grid point split into
//!    more than one face-connected solid part or more than one empty part (two voxels
//!    touching along an edge or at a corner only), fill all eight, and repeat 3–4 until no
//!    such point is left (the solid only grows, so this ends);
//! 5. emit a quad for each face between a solid and an outside voxel, oriented outwards,
//!    split into two triangles; grid points are shared, so the surface is closed.
//!
//! **Guarantee**: every mesh vertex lies inside, at distance ≥ d·h from the surface (the
//! surface is made of faces of voxels more than d voxels away, in some axis, from the
//! vertex's voxel). **Cost**: O(grid cells + samples) time and memory; the grid is padded by
//! d + 2 voxels on every side.

use super::{Cage3, CageError};
use std::collections::VecDeque;

/// A solid voxel set on a regular grid.
struct Voxels {
    origin: [f64; 3],
    h: f64,
    dims: [usize; 3],
    solid: Vec<bool>,
}

impl Voxels {
    fn index(&self, [x, y, z]: [usize; 3]) -> usize {
        (z * self.dims[1] + y) * self.dims[0] + x
    }

    fn cell_of(&self, p: [f64; 3]) -> [usize; 3] {
        std::array::from_fn(|k| {
            let i = ((p[k] - self.origin[k]) / self.h).floor().max(0.0) as usize;
            i.min(self.dims[k] - 1)
        })
    }
}

/// The envelope of `positions` and `triangles` on voxels of side `h`, dilated by `dilation`
/// voxels. Errors when the grid would exceed `max_cells` cells.
pub fn voxel_envelope(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    h: f64,
    dilation: usize,
    max_cells: usize,
) -> Result<Cage3, CageError> {
    let Some(&first) = positions.first() else {
        return Err(CageError::Invalid("the mesh has no vertices".into()));
    };
    if !(h.is_finite() && h > 0.0) {
        return Err(CageError::Invalid(format!(
            "voxel size {h}; expected a finite number above 0"
        )));
    }
    let (mut lo, mut hi) = (first, first);
    for p in positions {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let pad = dilation + 2;
    let dims: [usize; 3] =
        std::array::from_fn(|k| ((hi[k] - lo[k]) / h).floor() as usize + 1 + 2 * pad);
    let cells = dims.iter().try_fold(1usize, |n, &d| n.checked_mul(d));
    if cells.is_none_or(|c| c > max_cells) {
        return Err(CageError::Invalid(format!(
            "the voxel grid would have {dims:?} cells; expected at most {max_cells} in all"
        )));
    }
    let mut v = Voxels {
        origin: std::array::from_fn(|k| lo[k] - pad as f64 * h),
        h,
        dims,
        solid: vec![false; dims[0] * dims[1] * dims[2]],
    };
    mark_surface(&mut v, positions, triangles);
    dilate(&mut v, dilation);
    fill_cavities(&mut v);
    while make_manifold(&mut v) {
        fill_cavities(&mut v);
    }
    Ok(boundary(&v))
}

fn mark_surface(v: &mut Voxels, positions: &[[f64; 3]], triangles: &[[u32; 3]]) {
    for &p in positions {
        let c = v.cell_of(p);
        let i = v.index(c);
        v.solid[i] = true;
    }
    for t in triangles {
        let [a, b, c] = t.map(|i| positions[i as usize]);
        let len = |p: [f64; 3], q: [f64; 3]| {
            ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
        };
        let longest = len(a, b).max(len(b, c)).max(len(c, a));
        let n = (2.0 * longest / v.h).ceil().min(1e4) as usize;
        if n <= 1 {
            continue; // the corners are marked already
        }
        for i in 0..=n {
            for j in 0..=n - i {
                let (s, r) = (i as f64 / n as f64, j as f64 / n as f64);
                let p = std::array::from_fn(|k| a[k] + s * (b[k] - a[k]) + r * (c[k] - a[k]));
                let cell = v.cell_of(p);
                let idx = v.index(cell);
                v.solid[idx] = true;
            }
        }
    }
}

/// Dilation by a (2d+1)³ cube, one axis at a time.
fn dilate(v: &mut Voxels, d: usize) {
    if d == 0 {
        return;
    }
    let dims = v.dims;
    for axis in 0..3 {
        let stride = [1, dims[0], dims[0] * dims[1]][axis];
        let len = dims[axis];
        let src = v.solid.clone();
        for start in 0..src.len() {
            let coord = (start / stride) % len;
            if coord != 0 {
                continue; // visit each line once, from its first cell
            }
            // Running count of solid cells in the window [i − d, i + d] along the line.
            let at = |i: usize| src[start + i * stride];
            let mut count = (0..=d.min(len - 1)).filter(|&i| at(i)).count();
            for i in 0..len {
                v.solid[start + i * stride] = count > 0;
                if i + d + 1 < len && at(i + d + 1) {
                    count += 1;
                }
                if i >= d && at(i - d) {
                    count -= 1;
                }
            }
        }
    }
}

/// Solid := everything not 6-connected to the grid's corner (which the padding keeps empty).
fn fill_cavities(v: &mut Voxels) {
    let dims = v.dims;
    let mut outside = vec![false; v.solid.len()];
    let mut queue = VecDeque::from([[0usize; 3]]);
    outside[0] = true;
    while let Some(c) = queue.pop_front() {
        for k in 0..3 {
            for up in [false, true] {
                let mut n = c;
                if up {
                    if n[k] + 1 >= dims[k] {
                        continue;
                    }
                    n[k] += 1;
                } else {
                    if n[k] == 0 {
                        continue;
                    }
                    n[k] -= 1;
                }
                let i = v.index(n);
                if !outside[i] && !v.solid[i] {
                    outside[i] = true;
                    queue.push_back(n);
                }
            }
        }
    }
    for (s, o) in v.solid.iter_mut().zip(&outside) {
        *s = !o;
    }
}

/// The number of face-connected parts of the voxels of the 2×2×2 block (bit i = voxel
/// (i & 1, i >> 1 & 1, i >> 2 & 1)) that are in `set`.
fn parts(set: u8) -> usize {
    let mut seen = 0u8;
    let mut count = 0;
    for start in 0..8 {
        if set & (1 << start) == 0 || seen & (1 << start) != 0 {
            continue;
        }
        count += 1;
        let mut stack = vec![start];
        seen |= 1 << start;
        while let Some(i) = stack.pop() {
            for bit in [1, 2, 4] {
                let j = i ^ bit;
                if set & (1 << j) != 0 && seen & (1 << j) == 0 {
                    seen |= 1 << j;
                    stack.push(j);
                }
            }
        }
    }
    count
}

/// Fills the 2×2×2 blocks whose solid or empty part is not face-connected; true if any.
fn make_manifold(v: &mut Voxels) -> bool {
    let bad: Vec<bool> = (0..=255u8).map(|s| parts(s) > 1 || parts(!s) > 1).collect();
    let dims = v.dims;
    let mut fill = Vec::new();
    for z in 0..dims[2] - 1 {
        for y in 0..dims[1] - 1 {
            for x in 0..dims[0] - 1 {
                let mut set = 0u8;
                for i in 0..8 {
                    let c = [x + (i & 1), y + (i >> 1 & 1), z + (i >> 2 & 1)];
                    if v.solid[v.index(c)] {
                        set |= 1 << i;
                    }
                }
                if bad[set as usize] {
                    fill.push([x, y, z]);
                }
            }
        }
    }
    for &[x, y, z] in &fill {
        for i in 0..8 {
            let c = [x + (i & 1), y + (i >> 1 & 1), z + (i >> 2 & 1)];
            let idx = v.index(c);
            v.solid[idx] = true;
        }
    }
    !fill.is_empty()
}

/// The faces between solid and empty voxels, as outward triangles over shared grid points.
fn boundary(v: &Voxels) -> Cage3 {
    let dims = v.dims;
    let pdims = dims.map(|d| d + 1);
    let mut id = vec![u32::MAX; pdims[0] * pdims[1] * pdims[2]];
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    let mut point = |p: [usize; 3], vertices: &mut Vec<[f64; 3]>| {
        let i = (p[2] * pdims[1] + p[1]) * pdims[0] + p[0];
        if id[i] == u32::MAX {
            id[i] = vertices.len() as u32;
            vertices.push(std::array::from_fn(|k| v.origin[k] + p[k] as f64 * v.h));
        }
        id[i]
    };
    for z in 0..dims[2] {
        for y in 0..dims[1] {
            for x in 0..dims[0] {
                let c = [x, y, z];
                if !v.solid[v.index(c)] {
                    continue;
                }
                for a in 0..3 {
                    for up in [false, true] {
                        let mut n = c;
                        let empty = if up {
                            n[a] += 1;
                            n[a] >= dims[a] || !v.solid[v.index(n)]
                        } else {
                            n[a] == 0 || {
                                n[a] -= 1;
                                !v.solid[v.index(n)]
                            }
                        };
                        if !empty {
                            continue;
                        }
                        let (u, w) = ((a + 1) % 3, (a + 2) % 3);
                        let mut base = c;
                        if up {
                            base[a] += 1;
                        }
                        let corner = |du: usize, dw: usize| {
                            let mut p = base;
                            p[u] += du;
                            p[w] += dw;
                            p
                        };
                        let mut q = [corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1)];
                        if !up {
                            q.reverse();
                        }
                        let q = q.map(|p| point(p, &mut vertices));
                        triangles.push([q[0], q[1], q[2]]);
                        triangles.push([q[0], q[2], q[3]]);
                    }
                }
            }
        }
    }
    Cage3 {
        vertices,
        triangles,
    }
}

#[cfg(test)]
mod tests {
    use super::super::validate::validate;
    use super::*;

    #[test]
    fn diagonal_voxels_become_manifold() {
        // Two points whose voxels touch only at a corner, then along an edge.
        for pair in [
            [[0.5, 0.5, 0.5], [1.5, 1.5, 1.5]],
            [[0.5, 0.5, 0.5], [1.5, 1.5, 0.5]],
        ] {
            let cage = voxel_envelope(&pair, &[], 1.0, 0, 1 << 20).unwrap();
            validate(&cage).unwrap();
        }
    }

    #[test]
    fn torus_envelope_is_valid_and_keeps_its_hole() {
        let t = crate::mesh::primitives::torus(1.0, 0.3, 32, 16).unwrap();
        let tris: Vec<[u32; 3]> = t.triangles().collect();
        let cage = voxel_envelope(&t.positions, &tris, 0.1, 1, 1 << 20).unwrap();
        validate(&cage).unwrap();
        let inside = super::super::inside::CageInterior::new(&cage);
        assert!(!inside.contains([0.0, 0.0, 0.0]), "the hole was filled");
        assert!(t.positions.iter().all(|&p| inside.contains(p)));
        let (d, _) = super::super::distance::min_distance(&t.positions, &cage).unwrap();
        assert!(d >= 0.1 - 1e-12, "{d}");
    }
}
