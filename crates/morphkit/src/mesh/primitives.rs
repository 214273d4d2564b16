//! Generated meshes for demos and tests: an icosphere, a torus and a box.
//!
//! All are closed and consistently oriented with outward normals (counter-clockwise seen
//! from outside), so [`signed_volume`](super::volume::signed_volume) is positive and close
//! to the analytic volume:
//! - [`icosphere`]: the icosahedron, each triangle split into four `subdivisions` times,
//!   new vertices pushed onto the sphere. 10·4ˢ + 2 vertices, 20·4ˢ triangles. Its volume
//!   approaches 4/3 π r³ from below (−3.4 % at s = 2, −0.22 % at s = 4).
//! - [`torus`]: `nu` × `nv` quads around the ring and the tube, volume → 2π² R r².
//! - [`cuboid`]: 8 vertices and 6 quads.
//!
//! Parameters out of range (non-finite or non-positive sizes, too few segments, more than
//! 10 subdivisions = 20 971 520 triangles) are errors, not panics.
//!
//! ```
//! use morphkit::mesh::primitives::torus;
//! use morphkit::mesh::volume::{is_closed, signed_volume};
//! let t = torus(2.0, 0.5, 64, 32).unwrap();
//! assert!(is_closed(&t));
//! let exact = 2.0 * std::f64::consts::PI.powi(2) * 2.0 * 0.25;
//! assert!((signed_volume(&t) / exact - 1.0).abs() < 0.01);
//! ```

use super::{Mesh, MeshError};
use std::collections::HashMap;

fn check_size(what: &str, x: f64) -> Result<(), MeshError> {
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        Err(MeshError::Invalid(format!(
            "{what} is {x}; expected a finite number above 0"
        )))
    }
}

/// A sphere of `radius` around the origin: the icosahedron subdivided `subdivisions`
/// times (0 ..= 10).
pub fn icosphere(subdivisions: u32, radius: f64) -> Result<Mesh, MeshError> {
    check_size("the radius", radius)?;
    if subdivisions > 10 {
        return Err(MeshError::Invalid(format!(
            "{subdivisions} subdivisions; expected at most 10 (20 971 520 triangles)"
        )));
    }
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut positions: Vec<[f64; 3]> = vec![
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ];
    let mut tris: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    let unit = |p: [f64; 3]| {
        let l = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        p.map(|c| c / l)
    };
    for p in &mut positions {
        *p = unit(*p);
    }
    for _ in 0..subdivisions {
        let mut mid: HashMap<(u32, u32), u32> = HashMap::with_capacity(tris.len() * 3 / 2);
        let mut next = Vec::with_capacity(tris.len() * 4);
        let mut midpoint = |a: u32, b: u32, positions: &mut Vec<[f64; 3]>| {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                let (p, q) = (positions[a as usize], positions[b as usize]);
                positions.push(unit([p[0] + q[0], p[1] + q[1], p[2] + q[2]]));
                (positions.len() - 1) as u32
            })
        };
        for &[a, b, c] in &tris {
            let ab = midpoint(a, b, &mut positions);
            let bc = midpoint(b, c, &mut positions);
            let ca = midpoint(c, a, &mut positions);
            next.extend_from_slice(&[[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        tris = next;
    }
    for p in &mut positions {
        *p = p.map(|c| c * radius);
    }
    Ok(Mesh::from_triangles(positions, &tris))
}

/// A torus around the z axis: ring radius `major`, tube radius `minor` (< `major`), `nu`
/// segments around the ring and `nv` around the tube (each ≥ 3), as quads.
pub fn torus(major: f64, minor: f64, nu: u32, nv: u32) -> Result<Mesh, MeshError> {
    check_size("the major radius", major)?;
    check_size("the minor radius", minor)?;
    if minor >= major {
        return Err(MeshError::Invalid(format!(
            "minor radius {minor} ≥ major radius {major}; the torus would intersect itself"
        )));
    }
    if nu < 3 || nv < 3 || (nu as u64) * (nv as u64) > 1 << 26 {
        return Err(MeshError::Invalid(format!(
            "{nu} × {nv} segments; expected at least 3 each and at most 2^26 quads"
        )));
    }
    let tau = std::f64::consts::TAU;
    let mut positions = Vec::with_capacity((nu * nv) as usize);
    for i in 0..nu {
        let (su, cu) = (tau * i as f64 / nu as f64).sin_cos();
        for j in 0..nv {
            let (sv, cv) = (tau * j as f64 / nv as f64).sin_cos();
            let r = major + minor * cv;
            positions.push([r * cu, r * su, minor * sv]);
        }
    }
    let id = |i: u32, j: u32| (i % nu) * nv + (j % nv);
    let mut indices = Vec::with_capacity(4 * (nu * nv) as usize);
    for i in 0..nu {
        for j in 0..nv {
            indices.extend_from_slice(&[id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    let offsets = (0..=nu * nv).map(|f| 4 * f).collect();
    Ok(Mesh::new(positions, offsets, indices))
}

/// The axis-aligned box from `min` to `max` (each coordinate of `max` above `min`'s).
pub fn cuboid(min: [f64; 3], max: [f64; 3]) -> Result<Mesh, MeshError> {
    for k in 0..3 {
        check_size("the box's extent", max[k] - min[k])?;
    }
    let positions = (0..8)
        .map(|i| {
            [
                if i & 1 == 0 { min[0] } else { max[0] },
                if i & 2 == 0 { min[1] } else { max[1] },
                if i & 4 == 0 { min[2] } else { max[2] },
            ]
        })
        .collect();
    let indices = vec![
        0, 4, 6, 2, // −x
        1, 3, 7, 5, // +x
        0, 1, 5, 4, // −y
        2, 6, 7, 3, // +y
        0, 2, 3, 1, // −z
        4, 5, 7, 6, // +z
    ];
    Ok(Mesh::new(positions, (0..=24).step_by(4).collect(), indices))
}

/// The regular octahedron with vertices at `center` ± `radius` along each axis (in the order
/// +x, −x, +y, −y, +z, −z), eight outward triangles: the smallest closed convex mesh with
/// vertices of valence 4.
pub fn octahedron(center: [f64; 3], radius: f64) -> Result<Mesh, MeshError> {
    check_size("the octahedron's radius", radius)?;
    let positions = (0..6)
        .map(|i| {
            let mut p = center;
            p[i / 2] += if i % 2 == 0 { radius } else { -radius };
            p
        })
        .collect();
    let indices = vec![
        0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4, 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5,
    ];
    Ok(Mesh::new(positions, (0..=24).step_by(3).collect(), indices))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::volume::{closedness, signed_volume};

    #[test]
    fn icosphere_is_closed_outward_and_near_the_sphere_volume() {
        let exact = 4.0 / 3.0 * std::f64::consts::PI * 8.0;
        let mut last_error = f64::MAX;
        for s in 0..=4 {
            let m = icosphere(s, 2.0).unwrap();
            m.validate().unwrap();
            assert_eq!(m.positions.len(), 10 * 4usize.pow(s) + 2);
            assert_eq!(m.num_faces(), 20 * 4usize.pow(s));
            closedness(&m).unwrap();
            let v = signed_volume(&m);
            let error = 1.0 - v / exact;
            assert!(error > 0.0 && error < last_error, "s = {s}: {v} vs {exact}");
            println!("icosphere({s}): volume error {:.4} %", 100.0 * error);
            last_error = error;
        }
        assert!(last_error < 0.003, "{last_error}");
        assert!(icosphere(11, 1.0).is_err());
        assert!(icosphere(1, f64::NAN).is_err());
        assert!(icosphere(1, -1.0).is_err());
    }

    #[test]
    fn torus_and_box() {
        let t = torus(3.0, 1.0, 96, 48).unwrap();
        t.validate().unwrap();
        closedness(&t).unwrap();
        let exact = 2.0 * std::f64::consts::PI.powi(2) * 3.0;
        assert!((signed_volume(&t) / exact - 1.0).abs() < 0.005);
        assert!(torus(1.0, 1.0, 8, 8).is_err());
        assert!(torus(2.0, 1.0, 2, 8).is_err());
        let b = cuboid([-1.0, 0.0, 1.0], [1.0, 3.0, 1.5]).unwrap();
        closedness(&b).unwrap();
        assert!((signed_volume(&b) - 3.0).abs() < 1e-12);
        assert!(cuboid([0.0; 3], [1.0, 0.0, 1.0]).is_err());
    }

    #[test]
    fn octahedron_is_closed_and_outward() {
        let m = octahedron([1.0, 2.0, 3.0], 2.0).unwrap();
        let t: Vec<[u32; 3]> = m.triangles().collect();
        assert_eq!((m.positions.len(), t.len()), (6, 8));
        // Signed volume about the centre, Σ a·(b × c)/6: (4/3)·r³ when every face is outward.
        let rel = |v: u32| crate::geom::vec3::sub(m.positions[v as usize], [1.0, 2.0, 3.0]);
        let volume: f64 = (t.iter())
            .map(|f| {
                crate::geom::vec3::dot(rel(f[0]), crate::geom::vec3::cross(rel(f[1]), rel(f[2])))
            })
            .sum::<f64>()
            / 6.0;
        assert!((volume - 4.0 / 3.0 * 8.0).abs() < 1e-12, "{volume}");
        assert!(octahedron([0.0; 3], 0.0).is_err());
    }
}
