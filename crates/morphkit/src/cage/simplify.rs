//! Simplifying a cage by edge collapse while keeping it a valid cage around given points.
//!
//! **Algorithm**: Garland & Heckbert, *Surface simplification using quadric error
//! metrics* (SIGGRAPH 1997). Each vertex carries the area-weighted sum of the quadrics of
//! its faces' planes; an edge (a, b) collapses to the point minimising the sum of its ends'
//! quadrics (or, when that 3×3 system is ill-conditioned or its solution far away, the
//! best of a, b and the midpoint). Edges are taken cheapest first from a priority queue
//! (stale entries skipped by per-vertex versions). A collapse is tried at each candidate
//! position, cheapest first, and rejected unless all of these hold:
//! - the **link condition** (the ends share exactly the two opposite vertices of the
//!   edge's faces), which keeps the surface a closed 2-manifold, and at least 4 faces stay;
//!   the merged vertex has at most 20 neighbours;
//! - **no fold**: every moved face keeps its normal within ~73° of its old one and stays
//!   reasonably shaped (compactness 4√3·area/Σ edge² ≥ 0.02);
//! - **no self-intersection**: each moved face is tested exactly
//!   ([`faces_intersect`]) against the faces near it (a [`TriangleGrid`] kept up to date)
//!   and against the other moved faces;
//! - **the points stay inside, with the margin**: the points in the box around the changed
//!   faces (a grid of the points finds them) are each at least `margin` from every moved
//!   face, and none lies in the region the collapse cuts away: the winding number of the
//!   closed surface made of the new faces and the reversed old ones, counted exactly along
//!   a ray ([`ray_crossing`]), is −1 there.
//!
//! Cost: O(F log F) queue work plus, per tried collapse, the faces and points near it.
//! Stops at `target` faces or when no edge can collapse; the result may have more faces.

use super::distance::point_triangle_distance_squared;
use super::inside::{ray_crossing, Crossing};
use super::triangle_grid::{boxes_overlap, triangle_box, Aabb, TriangleGrid};
use super::triangle_intersection::faces_intersect;
use super::Cage3;
use crate::geom::vec3::{cross, dot, sub};
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// The signed solid angle of triangle (a, b, c) seen from `p` (Van Oosterom & Strackee
/// 1983): positive when `p` lies on the side opposite the triangle's normal
/// (b − a) × (c − a); the angles of a closed outward surface sum to 4π for points inside
/// and to 0 outside.
pub fn solid_angle(p: [f64; 3], [a, b, c]: [[f64; 3]; 3]) -> f64 {
    let (a, b, c) = (sub(a, p), sub(b, p), sub(c, p));
    let n = |v: [f64; 3]| dot(v, v).sqrt();
    let (la, lb, lc) = (n(a), n(b), n(c));
    let num = dot(a, cross(b, c));
    let den = la * lb * lc + dot(a, b) * lc + dot(a, c) * lb + dot(b, c) * la;
    2.0 * num.atan2(den)
}

/// Points bucketed in a uniform grid, for box queries.
struct PointGrid {
    origin: [f64; 3],
    inverse_cell: f64,
    dims: [usize; 3],
    offsets: Vec<u32>,
    items: Vec<u32>,
}

impl PointGrid {
    fn new(points: &[[f64; 3]], cell: f64) -> Self {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in points {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        if points.is_empty() {
            (lo, hi) = ([0.0; 3], [0.0; 3]);
        }
        let mut cell = cell;
        if !(cell.is_finite() && cell > 0.0) {
            cell = (0..3).map(|k| hi[k] - lo[k]).fold(1.0, f64::max);
        }
        let count = |cell: f64| {
            std::array::from_fn::<usize, 3, _>(|k| ((hi[k] - lo[k]) / cell).floor() as usize + 1)
        };
        while count(cell).iter().product::<usize>() > (1 << 22) {
            cell *= 2.0;
        }
        let dims = count(cell);
        let mut grid = PointGrid {
            origin: lo,
            inverse_cell: 1.0 / cell,
            dims,
            offsets: vec![0; dims[0] * dims[1] * dims[2] + 1],
            items: vec![0; points.len()],
        };
        let cells: Vec<usize> = points.iter().map(|&p| grid.cell(p)).collect();
        for &c in &cells {
            grid.offsets[c + 1] += 1;
        }
        for i in 1..grid.offsets.len() {
            grid.offsets[i] += grid.offsets[i - 1];
        }
        let mut fill = grid.offsets.clone();
        for (i, &c) in cells.iter().enumerate() {
            grid.items[fill[c] as usize] = i as u32;
            fill[c] += 1;
        }
        grid
    }

    fn coord(&self, x: f64, k: usize) -> usize {
        let i = ((x - self.origin[k]) * self.inverse_cell).floor().max(0.0) as usize;
        i.min(self.dims[k] - 1)
    }

    fn cell(&self, p: [f64; 3]) -> usize {
        let c: [usize; 3] = std::array::from_fn(|k| self.coord(p[k], k));
        (c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]
    }

    /// Calls `f` with every point in the cells `b` overlaps until it returns false; false
    /// when stopped.
    fn all_in(&self, b: &Aabb, mut f: impl FnMut(u32) -> bool) -> bool {
        let lo: [usize; 3] = std::array::from_fn(|k| self.coord(b[0][k], k));
        let hi: [usize; 3] = std::array::from_fn(|k| self.coord(b[1][k], k));
        for z in lo[2]..=hi[2] {
            for y in lo[1]..=hi[1] {
                for x in lo[0]..=hi[0] {
                    let c = (z * self.dims[1] + y) * self.dims[0] + x;
                    for &i in &self.items[self.offsets[c] as usize..self.offsets[c + 1] as usize] {
                        if !f(i) {
                            return false;
                        }
                    }
                }
            }
        }
        true
    }
}

type Quadric = [f64; 10];

/// The most neighbours a vertex may get from a collapse: keeps the fans (and the cost of
/// checking them) small, and the cage's triangles reasonably shaped.
const MAX_VALENCE: usize = 20;

fn plane_quadric([a, b, c]: [[f64; 3]; 3]) -> Quadric {
    let n = cross(sub(b, a), sub(c, a));
    let len = dot(n, n).sqrt();
    if len == 0.0 {
        return [0.0; 10];
    }
    let area = 0.5 * len;
    let n = n.map(|x| x / len);
    let d = -dot(n, a);
    let [x, y, z] = n;
    [
        x * x,
        x * y,
        x * z,
        x * d,
        y * y,
        y * z,
        y * d,
        z * z,
        z * d,
        d * d,
    ]
    .map(|v| v * area)
}

fn quadric_cost(q: &Quadric, [x, y, z]: [f64; 3]) -> f64 {
    q[0] * x * x
        + 2.0 * q[1] * x * y
        + 2.0 * q[2] * x * z
        + 2.0 * q[3] * x
        + q[4] * y * y
        + 2.0 * q[5] * y * z
        + 2.0 * q[6] * y
        + q[7] * z * z
        + 2.0 * q[8] * z
        + q[9]
}

/// The minimiser of the quadric, if well conditioned.
fn quadric_optimum(q: &Quadric) -> Option<[f64; 3]> {
    let m = [[q[0], q[1], q[2]], [q[1], q[4], q[5]], [q[2], q[5], q[7]]];
    let det = dot(m[0], cross(m[1], m[2]));
    let scale = (q[0] + q[4] + q[7]).powi(3);
    if det.is_nan() || det.abs() <= 1e-9 * scale {
        return None;
    }
    let rhs = [-q[3], -q[6], -q[8]];
    let col = |k: usize| {
        let mut n = m;
        for r in 0..3 {
            n[r][k] = rhs[r];
        }
        dot(n[0], cross(n[1], n[2])) / det
    };
    Some([col(0), col(1), col(2)])
}

#[derive(PartialEq)]
struct Candidate {
    cost: f64,
    a: u32,
    b: u32,
    versions: [u32; 2],
}

impl Eq for Candidate {}

impl PartialOrd for Candidate {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Candidate {
    // Reversed: the cheapest on top of the max-heap; ties by vertex ids for determinism.
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .cost
            .total_cmp(&self.cost)
            .then_with(|| (other.a, other.b).cmp(&(self.a, self.b)))
    }
}

struct Decimator<'a> {
    pos: Vec<[f64; 3]>,
    faces: Vec<[u32; 3]>,
    boxes: Vec<Aabb>,
    alive: Vec<bool>,
    alive_faces: usize,
    vf: Vec<Vec<u32>>,
    quadric: Vec<Quadric>,
    version: Vec<u32>,
    grid: TriangleGrid,
    points: &'a [[f64; 3]],
    point_grid: PointGrid,
    margin: f64,
    heap: BinaryHeap<Candidate>,
    scratch: Vec<u32>,
}

fn normal(t: [[f64; 3]; 3]) -> [f64; 3] {
    cross(sub(t[1], t[0]), sub(t[2], t[0]))
}

fn compactness(t: [[f64; 3]; 3]) -> f64 {
    let n = normal(t);
    let area2 = dot(n, n).sqrt(); // twice the area
    let l = |i: usize| {
        let e = sub(t[(i + 1) % 3], t[i]);
        dot(e, e)
    };
    let sum = l(0) + l(1) + l(2);
    if sum == 0.0 {
        0.0
    } else {
        2.0 * 3f64.sqrt() * area2 / sum
    }
}

impl<'a> Decimator<'a> {
    fn new(cage: Cage3, points: &'a [[f64; 3]], margin: f64) -> Self {
        let Cage3 {
            vertices: pos,
            triangles: faces,
        } = cage;
        let mut vf = vec![Vec::new(); pos.len()];
        let mut quadric = vec![[0.0; 10]; pos.len()];
        let tri = |t: [u32; 3]| t.map(|i| pos[i as usize]);
        for (f, &t) in faces.iter().enumerate() {
            let q = plane_quadric(tri(t));
            for &v in &t {
                vf[v as usize].push(f as u32);
                for k in 0..10 {
                    quadric[v as usize][k] += q[k];
                }
            }
        }
        let boxes: Vec<Aabb> = faces.iter().map(|&t| triangle_box(tri(t))).collect();
        let grid = TriangleGrid::of_triangles(&pos, &faces);
        let mean_edge = faces
            .iter()
            .map(|&t| {
                let e = sub(pos[t[1] as usize], pos[t[0] as usize]);
                dot(e, e).sqrt()
            })
            .sum::<f64>()
            / faces.len().max(1) as f64;
        let point_grid = PointGrid::new(points, mean_edge.max(margin));
        let n = pos.len();
        Decimator {
            alive: vec![true; faces.len()],
            alive_faces: faces.len(),
            pos,
            boxes,
            faces,
            vf,
            quadric,
            version: vec![0; n],
            grid,
            points,
            point_grid,
            margin,
            heap: BinaryHeap::new(),
            scratch: Vec::new(),
        }
    }

    fn neighbours(&self, v: u32) -> Vec<u32> {
        let mut n: Vec<u32> = self.vf[v as usize]
            .iter()
            .flat_map(|&f| self.faces[f as usize])
            .filter(|&x| x != v)
            .collect();
        n.sort_unstable();
        n.dedup();
        n
    }

    fn positions_for(&self, a: u32, b: u32) -> Vec<(f64, [f64; 3])> {
        let (pa, pb) = (self.pos[a as usize], self.pos[b as usize]);
        let mut q = self.quadric[a as usize];
        for (x, y) in q.iter_mut().zip(&self.quadric[b as usize]) {
            *x += y;
        }
        let mid = std::array::from_fn(|k| 0.5 * (pa[k] + pb[k]));
        let mut options = vec![pa, pb, mid];
        if let Some(o) = quadric_optimum(&q) {
            let e = sub(pb, pa);
            let d = sub(o, mid);
            if dot(d, d) <= 4.0 * dot(e, e) {
                options.push(o);
            }
        }
        let mut scored: Vec<(f64, [f64; 3])> = options
            .into_iter()
            .map(|p| (quadric_cost(&q, p), p))
            .collect();
        scored.sort_by(|x, y| x.0.total_cmp(&y.0));
        scored
    }

    fn push(&mut self, a: u32, b: u32) {
        let cost = self.positions_for(a, b)[0].0;
        self.heap.push(Candidate {
            cost,
            a,
            b,
            versions: [self.version[a as usize], self.version[b as usize]],
        });
    }

    /// Tries collapsing b into a at each candidate position; true when done.
    fn try_collapse(&mut self, a: u32, b: u32) -> bool {
        if self.alive_faces <= 4 {
            return false;
        }
        let (fa, fb) = (&self.vf[a as usize], &self.vf[b as usize]);
        let shared: Vec<u32> = fa.iter().copied().filter(|f| fb.contains(f)).collect();
        if shared.len() != 2 {
            return false;
        }
        let mut opposite: Vec<u32> = shared
            .iter()
            .map(|&f| {
                let t = self.faces[f as usize];
                *t.iter().find(|&&x| x != a && x != b).unwrap_or(&a)
            })
            .collect();
        opposite.sort_unstable();
        let (na, nb) = (self.neighbours(a), self.neighbours(b));
        let common: Vec<u32> = na
            .iter()
            .copied()
            .filter(|x| nb.binary_search(x).is_ok())
            .collect();
        if common != opposite || na.len() + nb.len() - 4 > MAX_VALENCE {
            return false;
        }
        let changed: Vec<u32> = fa
            .iter()
            .chain(fb.iter())
            .copied()
            .filter(|f| !shared.contains(f))
            .collect();
        // The faces around a or b, each once (the two shared ones are in both lists).
        let mut involved: Vec<u32> = fa.iter().chain(fb.iter()).copied().collect();
        involved.sort_unstable();
        involved.dedup();
        let old_a = self.pos[a as usize];
        let old_faces: Vec<[[f64; 3]; 3]> = involved
            .iter()
            .map(|&f| self.faces[f as usize].map(|i| self.pos[i as usize]))
            .collect();
        let new_index: Vec<[u32; 3]> = changed
            .iter()
            .map(|&f| self.faces[f as usize].map(|i| if i == b { a } else { i }))
            .collect();
        let mut region = [[f64::INFINITY; 3], [f64::NEG_INFINITY; 3]];
        for t in &old_faces {
            let bx = triangle_box(*t);
            for k in 0..3 {
                region[0][k] = region[0][k].min(bx[0][k]);
                region[1][k] = region[1][k].max(bx[1][k]);
            }
        }
        for (_, p) in self.positions_for(a, b) {
            self.pos[a as usize] = p;
            if self.acceptable(&changed, &involved, &new_index, &old_faces, region, p) {
                self.commit(a, b, &shared, &changed, &involved, &new_index);
                return true;
            }
        }
        self.pos[a as usize] = old_a;
        false
    }

    /// The checks of the module docs, with `pos[a]` already at `p`.
    fn acceptable(
        &mut self,
        changed: &[u32],
        involved: &[u32],
        new_index: &[[u32; 3]],
        old_faces: &[[[f64; 3]; 3]],
        mut region: Aabb,
        p: [f64; 3],
    ) -> bool {
        let tri = |t: [u32; 3]| t.map(|i| self.pos[i as usize]);
        let new_faces: Vec<[[f64; 3]; 3]> = new_index.iter().map(|&t| tri(t)).collect();
        for (k, &f) in changed.iter().enumerate() {
            let old = old_faces[involved.iter().position(|&g| g == f).unwrap_or(0)];
            let (no, nn) = (normal(old), normal(new_faces[k]));
            if dot(no, nn) <= 0.3 * dot(no, no).sqrt() * dot(nn, nn).sqrt()
                || compactness(new_faces[k]) < 0.02
            {
                return false;
            }
        }
        let new_boxes: Vec<Aabb> = new_faces.iter().map(|&t| triangle_box(t)).collect();
        for i in 0..new_index.len() {
            for j in i + 1..new_index.len() {
                if boxes_overlap(&new_boxes[i], &new_boxes[j])
                    && faces_intersect(&self.pos, new_index[i], new_index[j])
                {
                    return false;
                }
            }
        }
        let mut scratch = std::mem::take(&mut self.scratch);
        for (&t, bx) in new_index.iter().zip(&new_boxes) {
            self.grid.candidates(bx, &mut scratch);
            for &g in &scratch {
                if !self.alive[g as usize]
                    || involved.contains(&g)
                    || !boxes_overlap(bx, &self.boxes[g as usize])
                {
                    continue;
                }
                if faces_intersect(&self.pos, t, self.faces[g as usize]) {
                    self.scratch = scratch;
                    return false;
                }
            }
        }
        self.scratch = scratch;
        for k in 0..3 {
            region[0][k] = region[0][k].min(p[k]) - self.margin;
            region[1][k] = region[1][k].max(p[k]) + self.margin;
        }
        let margin2 = self.margin * self.margin;
        let near: Vec<Aabb> = new_boxes
            .iter()
            .map(|b| [b[0].map(|c| c - self.margin), b[1].map(|c| c + self.margin)])
            .collect();
        let points = self.points;
        self.point_grid.all_in(&region, |i| {
            let q = points[i as usize];
            let inside_box = |b: &Aabb| (0..3).all(|k| b[0][k] <= q[k] && q[k] <= b[1][k]);
            if new_faces
                .iter()
                .zip(&near)
                .any(|(&t, b)| inside_box(b) && point_triangle_distance_squared(q, t) < margin2)
            {
                return false;
            }
            // The winding number of the closed surface "new faces + reversed old faces"
            // around q: −1 where the collapse cuts space away from the cage.
            let mut change = 0;
            for &t in new_faces.iter() {
                match ray_crossing(q, t) {
                    Crossing::Boundary => return false,
                    Crossing::Count(k) => change += k,
                }
            }
            for &t in old_faces {
                match ray_crossing(q, t) {
                    Crossing::Boundary => return false,
                    Crossing::Count(k) => change -= k,
                }
            }
            change >= 0
        })
    }

    fn commit(
        &mut self,
        a: u32,
        b: u32,
        shared: &[u32],
        changed: &[u32],
        involved: &[u32],
        new_index: &[[u32; 3]],
    ) {
        for &f in involved {
            let bx = self.boxes[f as usize];
            self.grid.remove(f, &bx);
        }
        for &s in shared {
            self.alive[s as usize] = false;
            for v in self.faces[s as usize] {
                if v != a && v != b {
                    self.vf[v as usize].retain(|&g| g != s);
                }
            }
        }
        for (&f, &t) in changed.iter().zip(new_index) {
            self.faces[f as usize] = t;
            let bx = triangle_box(t.map(|i| self.pos[i as usize]));
            self.boxes[f as usize] = bx;
            self.grid.insert(f, &bx);
        }
        self.vf[a as usize] = changed.to_vec();
        self.vf[b as usize].clear();
        let qb = self.quadric[b as usize];
        for (x, y) in self.quadric[a as usize].iter_mut().zip(&qb) {
            *x += y;
        }
        self.version[a as usize] += 1;
        self.version[b as usize] += 1;
        self.alive_faces -= 2;
        for n in self.neighbours(a) {
            self.push(a, n);
        }
    }

    fn run(&mut self, target: usize) {
        for f in 0..self.faces.len() {
            let t = self.faces[f];
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                if a < b {
                    self.push(a, b);
                }
            }
        }
        let mut rebuild_at = self.alive_faces / 2;
        while self.alive_faces > target {
            if self.alive_faces <= rebuild_at {
                self.rebuild_grids();
                rebuild_at = self.alive_faces / 2;
            }
            let Some(c) = self.heap.pop() else { break };
            let (a, b) = (c.a as usize, c.b as usize);
            if c.versions != [self.version[a], self.version[b]]
                || self.vf[a].is_empty()
                || self.vf[b].is_empty()
            {
                continue;
            }
            self.try_collapse(c.a, c.b);
        }
    }

    /// Re-sizes the grids' cells to the current faces (which grow as the cage coarsens,
    /// so that a query keeps touching few cells).
    fn rebuild_grids(&mut self) {
        let live: Vec<(u32, Aabb)> = (0..self.faces.len())
            .filter(|&f| self.alive[f])
            .map(|f| (f as u32, self.boxes[f]))
            .collect();
        self.grid = TriangleGrid::of_boxes(&live);
        let (mut total, mut count) = (0.0, 0usize);
        for &(f, _) in &live {
            let t = self.faces[f as usize];
            let e = sub(self.pos[t[1] as usize], self.pos[t[0] as usize]);
            total += dot(e, e).sqrt();
            count += 1;
        }
        let mean_edge = total / count.max(1) as f64;
        self.point_grid = PointGrid::new(self.points, mean_edge.max(self.margin));
    }

    /// The surviving faces over the surviving vertices, renumbered in order.
    fn into_cage(self) -> Cage3 {
        let mut map = vec![u32::MAX; self.pos.len()];
        let mut vertices = Vec::new();
        let mut triangles = Vec::new();
        for (f, &t) in self.faces.iter().enumerate() {
            if !self.alive[f] {
                continue;
            }
            triangles.push(t.map(|i| {
                if map[i as usize] == u32::MAX {
                    map[i as usize] = vertices.len() as u32;
                    vertices.push(self.pos[i as usize]);
                }
                map[i as usize]
            }));
        }
        Cage3 {
            vertices,
            triangles,
        }
    }
}

/// Simplifies a valid `cage` towards `target` faces, keeping it valid and every one of
/// `points` (inside it) at least `margin` from its surface. The result may have more than
/// `target` faces when no further collapse is allowed.
pub fn simplify(cage: Cage3, points: &[[f64; 3]], target: usize, margin: f64) -> Cage3 {
    let mut d = Decimator::new(cage, points, margin);
    d.run(target);
    d.into_cage()
}

#[cfg(test)]
mod tests {
    use super::super::validate::validate;
    use super::*;
    use crate::mesh::primitives::icosphere;

    #[test]
    fn quadric_of_a_plane() {
        let q = plane_quadric([[0.0, 0.0, 1.0], [2.0, 0.0, 1.0], [0.0, 2.0, 1.0]]);
        // Area 2, plane z = 1: cost = 2 (z − 1)².
        assert!((quadric_cost(&q, [5.0, -3.0, 4.0]) - 18.0).abs() < 1e-12);
        assert!(quadric_optimum(&q).is_none()); // a plane's minimiser is not a point
    }

    #[test]
    fn solid_angles_of_a_closed_surface() {
        let m = icosphere(1, 1.0).unwrap();
        let sum = |p| -> f64 {
            m.triangles()
                .map(|t| solid_angle(p, t.map(|i| m.positions[i as usize])))
                .sum()
        };
        assert!((sum([0.1, 0.2, 0.0]) - 4.0 * std::f64::consts::PI).abs() < 1e-9);
        assert!(sum([3.0, 0.0, 0.0]).abs() < 1e-9);
    }

    #[test]
    fn a_fine_sphere_simplifies_around_its_points() {
        let m = icosphere(3, 1.0).unwrap();
        let cage = Cage3 {
            triangles: m.triangles().collect(),
            vertices: m.positions.clone(),
        };
        let inner: Vec<[f64; 3]> = m.positions.iter().map(|p| p.map(|c| c * 0.8)).collect();
        let out = simplify(cage, &inner, 100, 0.05);
        validate(&out).unwrap();
        assert!(out.triangles.len() <= 100, "{}", out.triangles.len());
        let interior = super::super::inside::CageInterior::new(&out);
        assert!(inner.iter().all(|&p| interior.contains(p)));
        let (d, _) = super::super::distance::min_distance(&inner, &out).unwrap();
        assert!(d >= 0.05, "{d}");
    }
}
