//! `steer fit` (issue 8): Fit effects.

use std::path::PathBuf;

/// Arguments of `steer fit`.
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
        "{}: `steer fit` is not built yet (issue 8)",
        args.input.display()
    ))
}
