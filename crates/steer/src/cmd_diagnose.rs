//! `steer diagnose` (issue 8): Rank candidate effects.

use std::path::PathBuf;

/// Arguments of `steer diagnose`.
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
        "{}: `steer diagnose` is not built yet (issue 8)",
        args.input.display()
    ))
}
