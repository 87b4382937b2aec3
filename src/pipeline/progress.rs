//! Progress display: indicatif bars on a terminal (one per running job and one overall), plain
//! periodic lines otherwise (logs, CI, SLURM).

use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::time::{Duration, Instant};

/// Shared progress display of a run.
pub struct Progress {
    multi: Option<MultiProgress>,
    overall: Option<ProgressBar>,
}

/// The display of one running job.
pub struct JobProgress {
    bar: Option<ProgressBar>,
    label: String,
    last_line: Instant,
}

impl Progress {
    /// Bars if stdout is a terminal, plain lines otherwise; `total` stages to run.
    pub fn new(total: usize) -> Self {
        if !std::io::stdout().is_terminal() {
            return Self {
                multi: None,
                overall: None,
            };
        }
        let multi = MultiProgress::new();
        let overall = multi.add(ProgressBar::new(total as u64));
        overall.set_style(
            ProgressStyle::with_template(
                "{prefix:>24} [{bar:30}] {pos}/{len} stages, {elapsed} elapsed",
            )
            .expect("valid template")
            .progress_chars("=> "),
        );
        overall.set_prefix("all jobs");
        Self {
            multi: Some(multi),
            overall: Some(overall),
        }
    }

    /// Prints a line above the bars (or plainly).
    pub fn line(&self, msg: &str) {
        match &self.multi {
            Some(m) => {
                let _ = m.println(msg);
            }
            None => println!("{msg}"),
        }
    }

    /// Starts the display of a job with `length` units of work (cycles, or u/L in thousandths).
    pub fn job(&self, label: String, unit: &str, length: u64) -> JobProgress {
        let bar = self.multi.as_ref().map(|m| {
            let b = m.insert_before(
                self.overall.as_ref().expect("set with multi"),
                ProgressBar::new(length.max(1)),
            );
            b.set_style(
                ProgressStyle::with_template(&format!(
                    "{{prefix:>24}} [{{bar:30}}] {{pos}}/{{len}} {unit} {{msg}} ETA {{eta}}"
                ))
                .expect("valid template")
                .progress_chars("=> "),
            );
            b.set_prefix(label.clone());
            b.enable_steady_tick(Duration::from_millis(500));
            b
        });
        JobProgress {
            bar,
            label,
            last_line: Instant::now(),
        }
    }

    /// Counts one finished stage.
    pub fn stage_done(&self) {
        if let Some(o) = &self.overall {
            o.inc(1);
        }
    }

    /// Counts one more stage to run (one that must run again).
    pub fn add_stage(&self) {
        if let Some(o) = &self.overall {
            o.inc_length(1);
        }
    }

    /// Removes the bars.
    pub fn finish(&self) {
        if let Some(o) = &self.overall {
            o.finish();
        }
    }
}

impl JobProgress {
    /// Updates the position; without a terminal prints a line at most every 10 s.
    pub fn set(&mut self, position: u64, what: &str) {
        match &self.bar {
            Some(b) => {
                b.set_position(position);
                b.set_message(what.to_string());
            }
            None => {
                if self.last_line.elapsed() > Duration::from_secs(10) {
                    println!("[{}] {what}", self.label);
                    self.last_line = Instant::now();
                }
            }
        }
    }

    /// Ends the job's bar.
    pub fn done(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
