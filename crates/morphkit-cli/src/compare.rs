//! `morphkit compare`: which of two triangulations of the same points is better, by the
//! lexicographic order of their sorted angle vectors.

use crate::failure::bad_input;
use anyhow::{Context, Result};
use morphkit::points::{parse_points, PointFormat};
use morphkit::triangulation::validate::validate;
use morphkit::triangulation::{
    angle_vector, compare_angle_vectors, file, first_difference, QualityReport,
};
use std::cmp::Ordering;
use std::path::PathBuf;

/// Compare two triangulations of the same points by their angle vectors.
#[derive(clap::Args)]
#[command(
    after_help = "The angle vector lists all 3t angles in ascending order; the better
triangulation has the lexicographically larger one (its smallest angle is larger, or equal and
its second smallest larger, …). The Delaunay triangulation is the best of all.

Examples:
  morphkit triangulate examples/data/points.csv --method naive -o naive.json
  morphkit triangulate examples/data/points.csv -o delaunay.json
  morphkit compare delaunay.json naive.json"
)]
pub struct Args {
    /// First triangulation JSON (as written by `morphkit triangulate -o X.json`).
    a: PathBuf,
    /// Second triangulation JSON, of the same points.
    b: PathBuf,
}

pub fn run(args: Args) -> Result<()> {
    let (name_a, name_b) = (args.a.display().to_string(), args.b.display().to_string());
    let read = |path: &PathBuf, name: &str| -> Result<_> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| bad_input(format!("{name}: cannot read: {e}")))?;
        let points = parse_points(&text, PointFormat::Json, name)?;
        let t = file::parse_triangles(&text, &points).with_context(|| name.to_string())?;
        validate(&points, &t)
            .map_err(|e| bad_input(format!("{name}: not a valid triangulation: {e}")))?;
        Ok((points, t))
    };
    let (points, ta) = read(&args.a, &name_a)?;
    let (points_b, tb) = read(&args.b, &name_b)?;
    if points != points_b {
        return Err(bad_input(format!(
            "{name_a} and {name_b} triangulate different points; expected the same points"
        )));
    }
    for (name, t) in [(&name_a, &ta), (&name_b, &tb)] {
        let q = QualityReport::new(&points, t);
        say!(
            "{name}: {} triangles, min angle {:.3}°, mean min angle {:.3}°",
            q.triangles,
            q.min_angle_deg,
            q.mean_min_angle_deg
        );
    }
    let (va, vb) = (angle_vector(&points, &ta), angle_vector(&points, &tb));
    match (compare_angle_vectors(&va, &vb), first_difference(&va, &vb)) {
        (Ordering::Equal, _) | (_, None) => say!("equal: the angle vectors agree (to 1e-10 rad)"),
        (order, Some((i, x, y))) => {
            let better = if order == Ordering::Greater {
                &name_a
            } else {
                &name_b
            };
            say!(
                "{better} is better: the angle vectors first differ at angle {} of {} ({:.4}° vs {:.4}°)",
                i + 1,
                va.len(),
                x.to_degrees(),
                y.to_degrees()
            );
        }
    }
    Ok(())
}
