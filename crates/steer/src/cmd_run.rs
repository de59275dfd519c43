//! `steer run` (issue 6): Run a manoeuvre on the tractor.

use std::path::PathBuf;

/// Arguments of `steer run`.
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
        "{}: `steer run` is not built yet (issue 6)",
        args.input.display()
    ))
}
