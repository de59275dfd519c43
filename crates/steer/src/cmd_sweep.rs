//! `steer sweep` (issue 7): Run a parameter sweep.

use std::path::PathBuf;

/// Arguments of `steer sweep`.
#[derive(clap::Args)]
pub struct Args {
    /// Input file.
    pub input: PathBuf,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
}

/// Execute the command.
pub fn run(args: Args) -> Result<(), String> {
    Err(format!(
        "{}: `steer sweep` is not built yet (issue 7)",
        args.input.display()
    ))
}
