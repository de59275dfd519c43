//! `flowareas`: flow areas of a rotary valve and chamber volumes of orbit motors, from meshes.
//!
//! Subcommands: `synth` (reference meshes from a parameter file), `mesh` (the valve table
//! from a spool and a sleeve mesh), `plot` (a picture of a table), `gerotor` (orbit motors),
//! `check` (mesh health of scanned or exported parts).
//! Every error is printed as one message and the exit status is non-zero.

use clap::{Parser, Subcommand};

#[macro_use]
mod console;

mod cmd_check;
mod cmd_gerotor;
mod cmd_mesh;
mod cmd_plot;
mod cmd_synth;

#[derive(Parser, Debug)]
#[command(
    name = "flowareas",
    version,
    about = "Flow areas of rotary steering valves and orbit-motor chambers from CAD meshes"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Generate reference meshes (binary STL, OBJ) and their manifest from a parameter file.
    Synth(cmd_synth::SynthArgs),
    /// Flow areas of every rotary-valve connection at every relative angle, from two meshes.
    Mesh(cmd_mesh::MeshArgs),
    /// Picture (SVG and PNG) of a table written by `mesh` or `gerotor`.
    Plot(cmd_plot::PlotArgs),
    /// Chamber volumes and commutation areas of an orbit motor (gerotor).
    Gerotor(cmd_gerotor::GerotorArgs),
    /// Mesh-health report of scanned or exported parts, with a picture of the unrolled interface.
    Check(cmd_check::CheckArgs),
}

fn main() {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Synth(a) => cmd_synth::run(a),
        Command::Mesh(a) => cmd_mesh::run(a),
        Command::Plot(a) => cmd_plot::run(a),
        Command::Gerotor(a) => cmd_gerotor::run(a),
        Command::Check(a) => cmd_check::run(a),
    };
    if let Err(message) = result {
        tell!("flowareas: error: {message}");
        std::process::exit(1);
    }
}
