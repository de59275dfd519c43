//! `steer`: dynamic simulation of a hydrostatic steering unit.
//!
//! ```text
//! steer rig sim/rig/table1.toml --out DIR        the Table 1 matrix on the test rig
//! steer calibrate sim/rig/table1.toml --out DIR  fit column friction to paper Table 2
//! steer synth-tables --out DIR                   analytic stand-in tables (development)
//! ```

#[macro_use]
mod common;
mod cmd_calibrate;
mod cmd_compare;
mod cmd_compare_designs;
mod cmd_diagnose;
mod cmd_fit;
mod cmd_rig;
mod cmd_run;
mod cmd_sweep;
mod progress;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "steer",
    version,
    about = "Dynamic simulation of hydrostatic steering units"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a rig matrix (relief pressures × wheel speeds) and write rig.csv, time series, plots.
    Rig {
        /// Rig run file, e.g. sim/rig/table1.toml.
        run: PathBuf,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// Worker threads, 1 to 256 (default: all cores); never more than there are runs.
        #[arg(long, value_parser = common::parse_jobs)]
        jobs: Option<usize>,
    },
    /// Fit the column friction so the mean CW/CCW torque matches paper Table 2.
    Calibrate {
        /// Rig run file whose model and speeds are used.
        run: PathBuf,
        /// Output folder (calibration.json: the fitted friction and the fit per speed; the model
        /// file changes only with --update-model).
        #[arg(long)]
        out: PathBuf,
        /// Relief pressure assumed for Table 2, 1 to 400 bar like a rig file's.
        #[arg(long, default_value = "100 bar")]
        relief: String,
        /// Worker threads, 1 to 256 (default: all cores); never more than there are runs.
        #[arg(long, value_parser = common::parse_jobs)]
        jobs: Option<usize>,
        /// Rewrite the model file's [column.friction] with the fitted values.
        #[arg(long)]
        update_model: bool,
    },
    /// Run a manoeuvre on the tractor: time series, summary, plots.
    Run(cmd_run::Args),
    /// Run a sweep of design variants in parallel, with a result cache.
    Sweep(cmd_sweep::Args),
    /// Two models or geometries on the same manoeuvres, side by side.
    CompareDesigns(cmd_compare_designs::Args),
    /// Run a measurement campaign through the model and report where it departs.
    Compare(cmd_compare::Args),
    /// Rank candidate effects by how much of the residual each explains.
    Diagnose(cmd_diagnose::Args),
    /// Fit chosen effects with the baseline's free parameters; write the updated model.
    Fit(cmd_fit::Args),
    /// Write analytic stand-in valve and orbit tables (not geometry results).
    SynthTables {
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
    },
}

/// The folder flags of a command (`--out`, `--cache`), checked before any work.
fn folders(command: &Command) -> Vec<(&'static str, &Path)> {
    let mut v = vec![(
        "--out",
        match command {
            Command::Rig { out, .. }
            | Command::Calibrate { out, .. }
            | Command::SynthTables { out } => out.as_path(),
            Command::Run(a) => a.out.as_path(),
            Command::Sweep(a) => a.out.as_path(),
            Command::CompareDesigns(a) => a.out.as_path(),
            Command::Compare(a) => a.out.as_path(),
            Command::Diagnose(a) => a.out.as_path(),
            Command::Fit(a) => a.out.as_path(),
        },
    )];
    let cache = match command {
        Command::Sweep(a) => a.cache.as_deref(),
        Command::CompareDesigns(a) => a.cache.as_deref(),
        _ => None,
    };
    v.extend(cache.map(|c| ("--cache", c)));
    v
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let checked = folders(&cli.command)
        .into_iter()
        .try_for_each(|(flag, path)| common::check_folder(flag, path));
    let result = checked.and_then(|_| match cli.command {
        Command::Rig { run, out, jobs } => cmd_rig::run(&run, &out, jobs),
        Command::Calibrate {
            run,
            out,
            relief,
            jobs,
            update_model,
        } => cmd_calibrate::run(&run, &out, &relief, jobs, update_model),
        Command::Run(args) => cmd_run::run(args),
        Command::Sweep(args) => cmd_sweep::run(args),
        Command::CompareDesigns(args) => cmd_compare_designs::run(args),
        Command::Compare(args) => cmd_compare::run(args),
        Command::Diagnose(args) => cmd_diagnose::run(args),
        Command::Fit(args) => cmd_fit::run(args),
        Command::SynthTables { out } => {
            hydrosteer_sim::synthetic::write_all(&out).map_err(|e| e.to_string())
        }
    });
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            note!("steer: {message}");
            ExitCode::FAILURE
        }
    }
}
