//! Sparsifying a dense cage binding: per point, drop the smallest weights while their
//! absolute sum stays ≤ `tol`, and give the dropped vertex weight to the point's largest kept
//! vertex weight, so Σᵢwᵢ = 1 still holds. A moved point then differs from the dense result
//! by at most d_w·D + d_ψ·S (the largest dropped vertex and face weight sums, the deformed
//! cage's diameter and largest face-normal scale; [`Deformed::error_bound`](super::binding::Deformed)).
//! O(N·K log K) for N points and K weights each, in parallel over chunks of points.

use super::binding::{Binding, Weights, CHUNK};
use rayon::prelude::*;

impl Binding {
    /// Drops, per point, the smallest weights whose absolute sum stays ≤ `tol`, keeping
    /// Σ vertex weights (see the module doc for the error bound). Columns from
    /// `vertex_columns` on are face terms (Green coordinates); pass `self.columns` when every
    /// column is a vertex weight.
    ///
    /// # Panics
    /// If the binding is compressed (its bound would be lost; sparsify first, then
    /// [`Binding::compress`]).
    pub fn sparsify(&mut self, tol: f64, vertex_columns: usize) {
        assert!(
            !self.is_compressed(),
            "sparsify a dense binding, not a compressed one"
        );
        // Packed chunk by chunk (not a Vec per point), so the peak is the dense weights plus
        // about twice the sparse ones.
        struct Packed {
            counts: Vec<u32>,
            columns: Vec<u32>,
            values: Vec<f32>,
            dropped: [f64; 2],
        }
        let chunks: Vec<Packed> = (0..self.points.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let rows = c * CHUNK..((c + 1) * CHUNK).min(self.points);
                let mut out = Packed {
                    counts: Vec::with_capacity(rows.len()),
                    columns: Vec::new(),
                    values: Vec::new(),
                    dropped: [0.0; 2],
                };
                for p in rows {
                    let (kept, d) = sparse_row(&self.row(p), tol, vertex_columns);
                    out.counts.push(kept.len() as u32);
                    out.columns.extend(kept.iter().map(|k| k.0));
                    out.values.extend(kept.iter().map(|k| k.1));
                    out.dropped = [out.dropped[0].max(d[0]), out.dropped[1].max(d[1])];
                }
                out
            })
            .collect();
        let stored: usize = chunks.iter().map(|c| c.values.len()).sum();
        let mut offsets = Vec::with_capacity(self.points + 1);
        let mut columns = Vec::with_capacity(stored);
        let mut values = Vec::with_capacity(stored);
        let mut dropped = self.dropped;
        offsets.push(0u64);
        for chunk in chunks {
            for &n in &chunk.counts {
                offsets.push(offsets.last().expect("starts with 0") + u64::from(n));
            }
            columns.extend_from_slice(&chunk.columns);
            values.extend_from_slice(&chunk.values);
            dropped = [
                dropped[0].max(chunk.dropped[0]),
                dropped[1].max(chunk.dropped[1]),
            ];
        }
        self.weights = Weights::Sparse {
            offsets,
            columns,
            values,
        };
        self.dropped = dropped;
    }
}

/// A point's kept (column, weight) pairs and its dropped vertex and face weight sums.
type SparseRow = (Vec<(u32, f32)>, [f64; 2]);

/// One point's sparse weights: drop the smallest while their absolute sum stays ≤ `tol`,
/// and give the dropped vertex weight to the largest kept vertex weight.
fn sparse_row(row: &[(usize, f32)], tol: f64, vertex_columns: usize) -> SparseRow {
    let mut order: Vec<usize> = (0..row.len()).collect();
    order.sort_by(|&a, &b| row[a].1.abs().total_cmp(&row[b].1.abs()));
    let mut keep = vec![true; row.len()];
    let mut dropped_sum = 0.0;
    let mut dropped = [0.0; 2];
    let mut dropped_vertex_signed = 0.0f64;
    for &i in &order {
        let a = row[i].1.abs() as f64;
        if dropped_sum + a > tol {
            break;
        }
        dropped_sum += a;
        keep[i] = false;
        if row[i].0 < vertex_columns {
            dropped[0] += a;
            dropped_vertex_signed += row[i].1 as f64;
        } else {
            dropped[1] += a;
        }
    }
    let mut kept: Vec<(u32, f32)> = row
        .iter()
        .zip(&keep)
        .filter(|(_, &k)| k)
        .map(|(&(c, v), _)| (c as u32, v))
        .collect();
    if let Some(big) = kept
        .iter_mut()
        .filter(|(c, _)| (*c as usize) < vertex_columns)
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
    {
        big.1 += dropped_vertex_signed as f32;
    }
    (kept, dropped)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kept_columns(row: &SparseRow) -> Vec<u32> {
        row.0.iter().map(|k| k.0).collect()
    }

    #[test]
    fn the_smallest_weights_go_while_their_sum_stays_within_tol() {
        // Dyadic weights: every sum is exact. 1/16 + 1/16 = 1/8 ≤ tol drops both; the
        // next, 1/8, would make 1/4 > tol and stays.
        let row = [(0, 0.5f32), (1, 0.25), (2, 0.125), (3, 0.0625), (4, 0.0625)];
        let sparse = sparse_row(&row, 0.125, 5);
        assert_eq!(kept_columns(&sparse), [0, 1, 2]);
        assert_eq!(sparse.1, [0.125, 0.0]);
        // The dropped vertex weight goes to the largest kept one: Σ stays 1.
        assert_eq!(sparse.0[0], (0, 0.625));
        // A sum exactly at tol is dropped ("≤ tol"), one just above it is not.
        let row = [(0, 0.5f32), (1, 0.25), (2, 0.25)];
        assert_eq!(kept_columns(&sparse_row(&row, 0.25, 3)), [0, 2]);
        assert_eq!(kept_columns(&sparse_row(&row, 0.2, 3)), [0, 1, 2]);
    }

    #[test]
    fn face_weights_are_dropped_but_never_given_the_vertex_weight() {
        // Columns 0–1 are vertex weights, 2–3 face weights (Green coordinates). The face
        // weight in column 2 is the largest: the dropped vertex weight still goes to the
        // largest *vertex* weight, column 0.
        let row = [(0, 0.75f32), (1, 0.25), (2, -2.0), (3, 0.5)];
        let sparse = sparse_row(&row, 0.25, 2);
        assert_eq!(kept_columns(&sparse), [0, 2, 3]);
        assert_eq!(sparse.0[0], (0, 1.0));
        assert_eq!(sparse.0[1], (2, -2.0));
        assert_eq!(sparse.1, [0.25, 0.0]);
        // A face weight dropped: counted apart, and no vertex weight moves.
        let row = [(0, 0.75f32), (1, 0.25), (2, -2.0), (3, 0.125)];
        let sparse = sparse_row(&row, 0.125, 2);
        assert_eq!(kept_columns(&sparse), [0, 1, 2]);
        assert_eq!(sparse.1, [0.0, 0.125]);
        assert_eq!(sparse.0[0], (0, 0.75));
    }
}
