//! `steer compare-designs` (issue 7): Compare two designs.

use std::path::PathBuf;

/// Arguments of `steer compare-designs`.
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
        "{}: `steer compare-designs` is not built yet (issue 7)",
        args.input.display()
    ))
}
