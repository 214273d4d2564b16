//! Free-form deformation of a mesh file: a lattice around it, its top layer of control
//! points lifted, the mesh deformed (normals by the Jacobian), det J reported.
//!
//! `cargo run --release -p morphkit --example 301_ffd -- MESH OUT_MESH`

use morphkit::ffd::deform_mesh::{deform_mesh, jacobian_dets};
use morphkit::ffd::{Basis, Ffd, JacobianStats, Lattice, Sequence};
use morphkit::mesh::{read_mesh, write_mesh};

fn main() -> Result<(), morphkit::Error> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() != 3 {
        eprintln!("usage: 301_ffd MESH OUT_MESH");
        std::process::exit(2);
    }
    let mut mesh = read_mesh(args[1].as_ref())?;
    let Some([lo, hi]) = mesh.bounding_box() else {
        eprintln!("{}: no vertices", args[1]);
        std::process::exit(2);
    };
    let mut lattice = Lattice::around_box(Basis::Bernstein, 3, lo, hi, [3, 3, 3], 0.05)?;
    let lift = 0.3 * (hi[2] - lo[2]);
    for i in 1..3 {
        for j in 1..3 {
            let p = lattice.index(i, j, 3);
            lattice.control_points[p][2] += lift;
        }
    }
    let seq = Sequence::new(vec![Ffd::new(&lattice)?]);
    let stats = JacobianStats::of(&jacobian_dets(&seq, &mesh.positions));
    let start = std::time::Instant::now();
    deform_mesh(&seq, &mut mesh, &|_| {});
    println!(
        "{} vertices in {:.1} ms; det J from {:.3} to {:.3}, {} folds",
        mesh.positions.len(),
        start.elapsed().as_secs_f64() * 1e3,
        stats.min,
        stats.max,
        stats.folds
    );
    for warning in write_mesh(&mesh, args[2].as_ref())? {
        eprintln!("warning: {warning}");
    }
    Ok(())
}
