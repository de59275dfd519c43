//! What every command shares: messages that survive a closed pipe, the `--out` check, the
//! worker pool and the parsers of numeric flags.

use std::path::Path;

/// `println!` that ignores a failed write: `steer … | head -1` closes stdout early, and
/// `println!` would then panic (exit 101) before the command has written its files.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($arg)*);
    }};
}

/// `eprintln!` that ignores a failed write (stderr piped into a reader that has gone).
macro_rules! note {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}

/// Most worker threads `--jobs` accepts: far beyond any core count the runs could use, and
/// low enough that a typo (`--jobs 100000`) cannot spawn threads until the machine stalls.
pub const MAX_JOBS: usize = 256;

/// Fewest samples per run and channel `--max-points` accepts: a manoeuvre passes through
/// several regimes (hold, ramp, steady, reversal, each direction), and with fewer samples some
/// are not sampled at all, so the fit and its error table no longer describe the run.
pub const MIN_MAX_POINTS: usize = 20;

/// Parser of `--jobs`: an integer in 1..=MAX_JOBS.
pub fn parse_jobs(text: &str) -> Result<usize, String> {
    let n: usize = text
        .trim()
        .parse()
        .map_err(|_| format!("`{text}` is not a whole number of worker threads"))?;
    if n == 0 || n > MAX_JOBS {
        return Err(format!(
            "{n} worker threads: give 1 to {MAX_JOBS} (or leave --jobs out to use all cores)"
        ));
    }
    Ok(n)
}

/// Parser of `--max-points`: an integer of at least MIN_MAX_POINTS.
pub fn parse_max_points(text: &str) -> Result<usize, String> {
    let n: usize = text
        .trim()
        .parse()
        .map_err(|_| format!("`{text}` is not a whole number of samples"))?;
    if n < MIN_MAX_POINTS {
        return Err(format!(
            "{n} samples per run and channel cannot resolve a manoeuvre's regimes; give at least {MIN_MAX_POINTS}"
        ));
    }
    Ok(n)
}

/// Build the global worker pool with `jobs` threads (already within 1..=MAX_JOBS), never more
/// than `runs` when the number of parallel runs is known: idle threads only cost start-up.
pub fn pool(jobs: Option<usize>, runs: Option<usize>) -> Result<(), String> {
    if let Some(j) = jobs {
        let threads = runs.map_or(j, |r| j.min(r.max(1))).clamp(1, MAX_JOBS);
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build_global()
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// Check a folder flag (`--out`, `--cache`) before any work: the folder may exist or not,
/// but neither it nor the nearest existing folder above it may be a file, or the command would
/// fail only when it writes, after all the simulation.
pub fn check_folder(flag: &str, path: &Path) -> Result<(), String> {
    for p in path.ancestors().filter(|p| !p.as_os_str().is_empty()) {
        match std::fs::metadata(p) {
            Ok(m) if m.is_dir() => return Ok(()),
            Ok(_) if p == path => {
                return Err(format!(
                    "{flag} {} is a file, not a folder: give a folder (it is created if missing)",
                    path.display()
                ));
            }
            Ok(_) => {
                return Err(format!(
                    "{flag} {}: {} is a file, not a folder",
                    path.display(),
                    p.display()
                ));
            }
            Err(_) => continue,
        }
    }
    Ok(())
}

/// A command-line quantity (`--baseline-peak "3.2 N·m"`) in SI units; the error names the
/// option and the text as given, without the file-and-key frame of a config value.
pub fn option_quantity(
    option: &str,
    text: &str,
    kind: hydrosteer_sim::units::Kind,
) -> Result<f64, String> {
    hydrosteer_sim::units::Quantity::Text(text.to_string())
        .si(kind, Path::new(option), option)
        .map_err(|e| match e {
            hydrosteer_sim::error::SimError::Value { message, .. } => {
                format!("{option} \"{text}\": {message}")
            }
            other => other.to_string(),
        })
}
