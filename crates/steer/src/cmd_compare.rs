//! `steer compare` (issue 8): Compare the model with a measurement campaign.

use std::path::PathBuf;

/// Arguments of `steer compare`.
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
        "{}: `steer compare` is not built yet (issue 8)",
        args.input.display()
    ))
}
