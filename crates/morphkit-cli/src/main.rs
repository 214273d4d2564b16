//! The `morphkit` command-line program: a thin layer over the library.
//!
//! Each subcommand lives in its own file and only parses arguments, calls the library and
//! writes files. Errors become one message on stderr; the exit code is 2 for bad input or
//! usage and 1 for an internal failure.

/// `println!` that ignores a closed stdout (`morphkit … | head` must not fail).
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout().lock(), $($arg)*);
    }};
}

mod average;
mod batch;
mod cage;
mod compare;
mod demo;
mod face;
mod face_points;
mod failure;
mod ffd;
mod interrupt;
mod landmarks;
mod limits;
mod mesh;
mod method_arg;
mod morph;
mod output;
mod progress;
mod render;
mod triangulate;
mod warp;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Warping, morphing and deforming images, meshes and faces.
#[derive(Parser)]
#[command(name = "morphkit", version, about, propagate_version = true)]
#[command(
    after_help = "Start with `morphkit demo`, which writes a gallery of results into ./morphkit-demo/."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    Triangulate(triangulate::Args),
    Compare(compare::Args),
    Warp(warp::Args),
    Morph(morph::Args),
    Average(average::Args),
    Ffd(ffd::Args),
    Demo(demo::Args),
    Mesh(mesh::Args),
    Render(render::Args),
    Face(face::Args),
    Cage(cage::Args),
    Landmarks(landmarks::Args),
    Batch(batch::Args),
}

fn main() -> ExitCode {
    failure::install_panic_hook();
    interrupt::install();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // clap prints help/version to stdout (exit 0) and usage errors to stderr (exit 2).
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() { 2 } else { 0 });
        }
    };
    let result = match cli.command {
        Command::Triangulate(args) => triangulate::run(args),
        Command::Compare(args) => compare::run(args),
        Command::Warp(args) => warp::run(args),
        Command::Morph(args) => morph::run(args),
        Command::Average(args) => average::run(args),
        Command::Ffd(args) => ffd::run(args),
        Command::Demo(args) => demo::run(args),
        Command::Mesh(args) => mesh::run(args),
        Command::Render(args) => render::run(args),
        Command::Face(args) => face::run(args),
        Command::Cage(args) => cage::run(args),
        Command::Landmarks(args) => landmarks::run(args),
        Command::Batch(args) => batch::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => failure::report(&e),
    }
}
