//! Progress on stderr for long commands (sweeps, runs of more than a few simulated days): a bar
//! with rate and ETA on a terminal (indicatif), a plain line every 5 % otherwise, nothing when
//! off.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

static RUN_PROGRESS: AtomicBool = AtomicBool::new(false);

/// Turns progress of long runs on for this process (the CLI's `run`, `compare`, `check`;
/// library callers and tests stay quiet).
pub fn set_run_progress(on: bool) {
    RUN_PROGRESS.store(on, Ordering::Relaxed);
}

/// Whether long runs show progress in this process.
pub fn run_progress() -> bool {
    RUN_PROGRESS.load(Ordering::Relaxed)
}

/// A progress counter of `total` units.
pub struct Progress {
    bar: Option<indicatif::ProgressBar>,
    total: u64,
    done: AtomicU64,
    next_line: AtomicU64,
    started: std::time::Instant,
    plain: bool,
    label: String,
    unit: &'static str,
}

impl Progress {
    /// A counter of `total` `unit`s labelled `label`, shown when `on`.
    pub fn new(total: u64, label: &str, unit: &'static str, on: bool) -> Self {
        use std::io::IsTerminal;
        let tty = std::io::stderr().is_terminal();
        let bar = (on && tty).then(|| {
            let b = indicatif::ProgressBar::new(total);
            let template =
                format!("{label} {{bar:40}} {{pos}}/{{len}} {unit}  {{per_sec}}  ETA {{eta}}");
            if let Ok(style) = indicatif::ProgressStyle::with_template(&template) {
                b.set_style(style);
            }
            b
        });
        Progress {
            bar,
            total,
            done: AtomicU64::new(0),
            next_line: AtomicU64::new(0),
            started: std::time::Instant::now(),
            plain: on && !tty,
            label: label.to_string(),
            unit,
        }
    }

    /// Counts `n` more units done.
    pub fn inc(&self, n: u64) {
        let k = self.done.fetch_add(n, Ordering::Relaxed) + n;
        if let Some(b) = &self.bar {
            b.inc(n);
        } else if self.plain {
            let step = (self.total / 20).max(1);
            let due = self.next_line.load(Ordering::Relaxed);
            if k >= due.max(step) || k == self.total {
                self.next_line
                    .store((k / step + 1) * step, Ordering::Relaxed);
                let el = self.started.elapsed().as_secs_f64();
                let rate = k as f64 / el.max(1e-9);
                let eta = self.total.saturating_sub(k) as f64 / rate.max(1e-9);
                eprintln!(
                    "{}: {k}/{} {} ({:.0} %), {rate:.1} {}/s, ETA {eta:.0} s",
                    self.label,
                    self.total,
                    self.unit,
                    100.0 * k as f64 / self.total.max(1) as f64,
                    self.unit
                );
            }
        }
    }

    /// Clears the bar.
    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
