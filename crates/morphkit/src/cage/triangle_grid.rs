//! A uniform grid of triangles' bounding boxes, for finding the triangles that may meet a
//! given box (self-intersection tests, distance queries, cage simplification).
//!
//! Each triangle is listed in every cell its bounding box overlaps. The cell size is the
//! mean bounding-box extent of the triangles, enlarged when needed so that the grid has at
//! most about 8 cells per triangle; for a surface of well-shaped triangles a query then
//! touches O(1) cells and O(1) triangles. Triangles can be inserted and removed (by the
//! box they were inserted with), and boxes beyond the grid are clamped to its border cells,
//! so the grid stays correct (if slower) when a surface moves outside its initial bounds.
//! Memory: O(cells + Σ cells per triangle).

/// An axis-aligned box `[min, max]`.
pub type Aabb = [[f64; 3]; 2];

/// The bounding box of a triangle.
pub fn triangle_box(t: [[f64; 3]; 3]) -> Aabb {
    [
        std::array::from_fn(|k| t[0][k].min(t[1][k]).min(t[2][k])),
        std::array::from_fn(|k| t[0][k].max(t[1][k]).max(t[2][k])),
    ]
}

/// True when the closed boxes overlap.
pub fn boxes_overlap(a: &Aabb, b: &Aabb) -> bool {
    (0..3).all(|k| a[0][k] <= b[1][k] && b[0][k] <= a[1][k])
}

/// A uniform grid of triangle ids by bounding box.
#[derive(Clone, Debug)]
pub struct TriangleGrid {
    origin: [f64; 3],
    inverse_cell: f64,
    dims: [usize; 3],
    cells: Vec<Vec<u32>>,
}

impl TriangleGrid {
    /// An empty grid over `bounds` for `count` triangles of typical extent `extent`.
    pub fn new(bounds: Aabb, count: usize, extent: f64) -> Self {
        let size: [f64; 3] = std::array::from_fn(|k| (bounds[1][k] - bounds[0][k]).max(0.0));
        let volume = size.iter().map(|s| s.max(1e-300)).product::<f64>();
        let max_cells = (8 * count).max(64) as f64;
        let largest = size.iter().fold(0.0f64, |m, &s| m.max(s));
        let mut cell = extent.max((volume / max_cells).cbrt());
        if !(cell.is_finite() && cell > 0.0) {
            cell = if largest > 0.0 { largest } else { 1.0 };
        }
        let dims = size.map(|s| ((s / cell).floor() as usize + 1).min(1024));
        TriangleGrid {
            origin: bounds[0],
            inverse_cell: 1.0 / cell,
            dims,
            cells: vec![Vec::new(); dims[0] * dims[1] * dims[2]],
        }
    }

    /// A grid holding `triangles` (ids = their positions in the slice).
    pub fn of_triangles(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> Self {
        let boxes: Vec<(u32, Aabb)> = triangles
            .iter()
            .enumerate()
            .map(|(i, t)| (i as u32, triangle_box(t.map(|i| positions[i as usize]))))
            .collect();
        TriangleGrid::of_boxes(&boxes)
    }

    /// A grid holding triangles given by id and bounding box, its cells sized to them.
    pub fn of_boxes(boxes: &[(u32, Aabb)]) -> Self {
        let mut bounds = [[f64::INFINITY; 3], [f64::NEG_INFINITY; 3]];
        let mut extent = 0.0;
        for (_, b) in boxes {
            for k in 0..3 {
                bounds[0][k] = bounds[0][k].min(b[0][k]);
                bounds[1][k] = bounds[1][k].max(b[1][k]);
                extent += b[1][k] - b[0][k];
            }
        }
        if boxes.is_empty() {
            bounds = [[0.0; 3]; 2];
        }
        let mut grid = TriangleGrid::new(
            bounds,
            boxes.len(),
            extent / (3 * boxes.len().max(1)) as f64,
        );
        for (i, b) in boxes {
            grid.insert(*i, b);
        }
        grid
    }

    fn cell_range(&self, b: &Aabb) -> [[usize; 3]; 2] {
        let index = |x: f64, k: usize| {
            let i = ((x - self.origin[k]) * self.inverse_cell).floor();
            (i.max(0.0) as usize).min(self.dims[k] - 1)
        };
        [
            std::array::from_fn(|k| index(b[0][k], k)),
            std::array::from_fn(|k| index(b[1][k], k)),
        ]
    }

    fn for_cells(&self, b: &Aabb, mut f: impl FnMut(usize)) {
        let [lo, hi] = self.cell_range(b);
        for z in lo[2]..=hi[2] {
            for y in lo[1]..=hi[1] {
                for x in lo[0]..=hi[0] {
                    f((z * self.dims[1] + y) * self.dims[0] + x);
                }
            }
        }
    }

    /// Lists triangle `id` in the cells its box `b` overlaps.
    pub fn insert(&mut self, id: u32, b: &Aabb) {
        let mut cells = Vec::new();
        self.for_cells(b, |c| cells.push(c));
        for c in cells {
            self.cells[c].push(id);
        }
    }

    /// Removes triangle `id`, inserted with box `b`.
    pub fn remove(&mut self, id: u32, b: &Aabb) {
        let mut cells = Vec::new();
        self.for_cells(b, |c| cells.push(c));
        for c in cells {
            if let Some(k) = self.cells[c].iter().position(|&t| t == id) {
                self.cells[c].swap_remove(k);
            }
        }
    }

    /// The ids of the triangles listed in the cells `b` overlaps (sorted, without repeats;
    /// a superset of the triangles whose boxes overlap `b`) into `out`.
    pub fn candidates(&self, b: &Aabb, out: &mut Vec<u32>) {
        out.clear();
        self.for_cells(b, |c| out.extend_from_slice(&self.cells[c]));
        out.sort_unstable();
        out.dedup();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_overlapping_and_forgets_removed() {
        let p = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [9.0, 9.0, 9.0],
            [10.0, 9.0, 9.0],
            [9.0, 10.0, 9.0],
        ];
        let tris = [[0, 1, 2], [3, 4, 5]];
        let mut g = TriangleGrid::of_triangles(&p, &tris);
        let mut out = Vec::new();
        g.candidates(&[[0.5, 0.5, -0.1], [0.6, 0.6, 0.1]], &mut out);
        assert!(out.contains(&0) && !out.contains(&1));
        // Far outside the grid: clamped to the border cells, still found.
        g.candidates(&[[20.0; 3], [30.0; 3]], &mut out);
        assert!(out.contains(&1));
        let b = triangle_box(tris[1].map(|i| p[i as usize]));
        g.remove(1, &b);
        g.candidates(&b, &mut out);
        assert!(!out.contains(&1));
        assert!(boxes_overlap(&b, &[[9.5, 9.5, 8.0], [20.0; 3]]));
        assert!(!boxes_overlap(&b, &[[10.5; 3], [20.0; 3]]));
    }
}
