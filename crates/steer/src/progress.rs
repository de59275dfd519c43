//! The one module that names the progress-bar library (indicatif). Bars for work of a known
//! size (rig cases, sweep variants); for work whose size is not known in advance (a diagnosis,
//! a fit, a calibration: the optimiser decides how many model runs it needs) a ticker showing
//! how many model runs have finished and for how long, so a minute of silence never looks like
//! a hang. Both draw on stderr only when it is a terminal: piped or captured output stays clean.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use hydrosteer_sim::solver::integrations_finished;
use indicatif::{ProgressBar, ProgressStyle};

/// A bar over `len` items of `unit` (e.g. "runs"), with a message per item.
pub struct Bar(ProgressBar);

impl Bar {
    /// A bar "[####    ] 3/28 runs, 00:00:04 elapsed, eta 00:00:30 <message>".
    pub fn new(len: usize, unit: &str) -> Self {
        let bar = ProgressBar::new(len as u64);
        let template =
            format!("{{bar:40}} {{pos}}/{{len}} {unit}, {{elapsed}} elapsed, eta {{eta}} {{msg}}");
        // the template is ours and fixed: only the unit is inserted, and braces in it would
        // be ours too; fall back to the default style rather than fail a run over a picture
        if let Ok(style) = ProgressStyle::with_template(&template) {
            bar.set_style(style);
        }
        Self(bar)
    }

    /// One more item done, with what it was.
    pub fn done(&self, message: String) {
        self.0.set_message(message);
        self.0.inc(1);
    }

    /// Remove the bar (the command prints its own summary).
    pub fn clear(&self) {
        self.0.finish_and_clear();
    }
}

/// Run `work`, showing "<label>: N model runs, 00:00:12" until it returns (for a diagnosis,
/// a fit, a calibration: many runs, how many not known beforehand).
pub fn counting_runs<T>(label: &str, work: impl FnOnce() -> T) -> T {
    spin(label, true, work)
}

/// Run `work`, showing "<label>, 00:00:12" until it returns (one long run).
pub fn ticking<T>(label: &str, work: impl FnOnce() -> T) -> T {
    spin(label, false, work)
}

fn spin<T>(label: &str, count_runs: bool, work: impl FnOnce() -> T) -> T {
    let start = integrations_finished();
    let spinner = ProgressBar::new_spinner();
    if let Ok(style) = ProgressStyle::with_template("{spinner} {msg}, {elapsed}") {
        spinner.set_style(style);
    }
    spinner.set_message(label.to_string());
    let done = AtomicBool::new(false);
    let result = std::thread::scope(|scope| {
        scope.spawn(|| {
            while !done.load(Ordering::Relaxed) {
                if count_runs {
                    let n = integrations_finished() - start;
                    spinner.set_message(format!("{label}: {n} model runs"));
                }
                spinner.tick();
                std::thread::sleep(Duration::from_millis(200));
            }
        });
        // set on the way out, a panic in `work` included: the scope joins the spinner
        // thread, which would otherwise spin for ever
        struct Done<'a>(&'a AtomicBool);
        impl Drop for Done<'_> {
            fn drop(&mut self) {
                self.0.store(true, Ordering::Relaxed);
            }
        }
        let _done = Done(&done);
        work()
    });
    spinner.finish_and_clear();
    result
}
