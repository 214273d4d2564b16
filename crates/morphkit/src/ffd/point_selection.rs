//! Choosing control points by their indices with wildcards and ranges: the text `i,j[,k]`
//! has one part per axis, each a single index (`2`), a wildcard (`*`: every index on that
//! axis) or an inclusive range (`1..3` is 1, 2 and 3; `..2` from the first, `1..` to the
//! last). A selection is the product of its parts, so `0,*,*` is the whole face i = 0 of a
//! 3D lattice and `1..2,0,*` the edge rows i = 1 and 2 at j = 0.
//!
//! ```
//! use morphkit::ffd::{point_selection::select_points, Basis, Lattice};
//! let lat = Lattice::around_box(Basis::Bernstein, 3, [0.0; 3], [1.0; 3], [2, 1, 1], 0.0).unwrap();
//! assert_eq!(select_points(&lat, "0,*,*").unwrap().len(), 4);
//! assert_eq!(select_points(&lat, "1..2,0,*").unwrap(), vec![4, 5, 8, 9]);
//! assert!(select_points(&lat, "0,2,0").is_err()); // j runs from 0 to 1
//! ```

use super::{FfdError, Lattice};

/// The indices into `lattice.control_points` of the control points that `text` selects (see
/// the module docs), in storage order, each once. A part that is not an index, a wildcard or
/// a range, an index beyond the lattice, an empty range, or the wrong number of parts is
/// [`FfdError::Selection`].
pub fn select_points(lattice: &Lattice, text: &str) -> Result<Vec<usize>, FfdError> {
    let dim = lattice.dim;
    let counts = lattice.counts();
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != dim {
        return Err(FfdError::Selection(format!(
            "expected {dim} comma-separated indices (a number, * or a range a..b) for a {dim}D lattice"
        )));
    }
    let mut ranges = [(0usize, 0usize); 3];
    for (axis, part) in parts.iter().enumerate() {
        ranges[axis] = axis_range(part, axis, counts[axis])?;
    }
    let mut out = Vec::new();
    for i in ranges[0].0..=ranges[0].1 {
        for j in ranges[1].0..=ranges[1].1 {
            for k in ranges[2].0..=ranges[2].1 {
                out.push(lattice.index(i, j, k));
            }
        }
    }
    Ok(out)
}

/// The inclusive index range that `part` selects on an axis with `count` control points.
fn axis_range(part: &str, axis: usize, count: usize) -> Result<(usize, usize), FfdError> {
    let name = ["i", "j", "k"][axis];
    let last = count - 1;
    let bad = |why: String| FfdError::Selection(format!("{name} = '{part}': {why}"));
    let index = |s: &str, default: usize| -> Result<usize, FfdError> {
        if s.is_empty() {
            return Ok(default);
        }
        let v: usize = s.parse().map_err(|_| {
            bad("expected an index (a whole number ≥ 0), * or a range a..b".to_string())
        })?;
        if v > last {
            return Err(FfdError::Selection(format!(
                "index {name} = {v} is out of range; the lattice has {count} control points on that axis (0 … {last})"
            )));
        }
        Ok(v)
    };
    if part == "*" {
        return Ok((0, last));
    }
    let (lo, hi) = match part.split_once("..") {
        Some((a, b)) => {
            let b = b.strip_prefix('=').unwrap_or(b);
            (index(a.trim(), 0)?, index(b.trim(), last)?)
        }
        None if !part.is_empty() => {
            let v = index(part, 0)?;
            (v, v)
        }
        None => {
            return Err(bad(
                "empty; expected an index, * or a range a..b".to_string()
            ))
        }
    };
    if lo > hi {
        return Err(bad(format!("the range is empty ({lo} > {hi})")));
    }
    Ok((lo, hi))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ffd::Basis;

    fn lattice(dim: usize) -> Lattice {
        let d = if dim == 2 { [3, 2, 0] } else { [3, 2, 1] };
        let max = if dim == 2 { [1.0, 1.0, 0.0] } else { [1.0; 3] };
        Lattice::around_box(Basis::Bernstein, dim, [0.0; 3], max, d, 0.0).unwrap()
    }

    #[test]
    fn wildcards_ranges_and_single_indices() {
        let l = lattice(3);
        let ijk = |t: &str| -> Vec<[usize; 3]> {
            select_points(&l, t)
                .unwrap()
                .into_iter()
                .map(|i| l.ijk(i))
                .collect()
        };
        assert_eq!(ijk("1,2,0"), vec![[1, 2, 0]]);
        assert_eq!(ijk("0,*,*").len(), 3 * 2);
        assert_eq!(ijk("*,*,*").len(), 4 * 3 * 2);
        assert_eq!(
            ijk("1..2, 0, *"),
            vec![[1, 0, 0], [1, 0, 1], [2, 0, 0], [2, 0, 1]]
        );
        assert_eq!(ijk("2..,1..=1,1"), vec![[2, 1, 1], [3, 1, 1]]);
        assert_eq!(ijk("..1,0,0"), vec![[0, 0, 0], [1, 0, 0]]);
        let flat = lattice(2);
        assert_eq!(select_points(&flat, "*,1").unwrap().len(), 4);
    }

    #[test]
    fn bad_selections_say_what_is_wrong() {
        let l = lattice(3);
        let err = |t: &str| select_points(&l, t).unwrap_err().to_string();
        assert!(err("1,2").contains("expected 3 comma-separated indices"));
        assert!(err("4,0,0").contains(
            "index i = 4 is out of range; the lattice has 4 control points on that axis (0 … 3)"
        ));
        assert!(err("0,x,0").contains("j = 'x': expected an index"));
        assert!(err("0,0,1..5").contains("index k = 5 is out of range"));
        assert!(err("2..1,0,0").contains("the range is empty (2 > 1)"));
        assert!(err("0,,0").contains("j = '': empty"));
        assert!(err("-1,0,0").contains("expected an index"));
    }
}
