//! Progress on stderr: a bar per job on a terminal ([`Progress`]), plain
//! log lines otherwise ([`Lines`]); [`Notes`] prints what jobs want the
//! person running them to know.

use std::collections::HashMap;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::run::{is_graph_metric, Event, JobId, Quiet, Sink};

/// The progress display of a run: bars on a terminal, lines otherwise,
/// nothing when `shown` is false. Notes are printed whenever it is shown.
pub enum Show {
    Quiet,
    Bars(Progress),
    Lines(Lines),
}

impl Show {
    pub fn new(shown: bool) -> Show {
        if !shown {
            Show::Quiet
        } else if std::io::IsTerminal::is_terminal(&std::io::stderr()) {
            Show::Bars(Progress::new())
        } else {
            Show::Lines(Lines::default())
        }
    }

    /// The sink showing it.
    pub fn sink(&self) -> &dyn Sink {
        match self {
            Show::Quiet => &Quiet,
            Show::Bars(p) => p,
            Show::Lines(l) => l,
        }
    }

    /// Whether anything is shown.
    pub fn shown(&self) -> bool {
        !matches!(self, Show::Quiet)
    }
}

/// Prints [`Event::Note`]s on stderr.
pub struct Notes;

impl Sink for Notes {
    fn event(&self, _: &JobId<'_>, event: &Event<'_>) {
        if let Event::Note(text) = event {
            crate::errln!("note: {text}");
        }
    }
}

/// Plain lines on stderr: one per evaluation metric, phase and job end,
/// and a line every [`Lines::EVERY`] of a long evaluation.
#[derive(Default)]
pub struct Lines {
    /// Per job, when its evaluation was last shown (or began).
    shown: Mutex<HashMap<(String, u64), Instant>>,
}

impl Lines {
    /// How often a long evaluation says how far it is.
    pub const EVERY: Duration = Duration::from_secs(10);

    /// Whether job `job`'s evaluation should be shown now.
    fn due(&self, job: &JobId<'_>, first: bool) -> bool {
        let Ok(mut shown) = self.shown.lock() else {
            return false;
        };
        let now = Instant::now();
        let last = shown.entry((job.agent.to_string(), job.seed)).or_insert(now);
        if first {
            *last = now;
            return false;
        }
        if now.duration_since(*last) >= Lines::EVERY {
            *last = now;
            return true;
        }
        false
    }
}

impl Sink for Lines {
    fn event(&self, job: &JobId<'_>, event: &Event<'_>) {
        let who = format!("{} seed {}", job.agent, job.seed);
        match event {
            Event::Evaluating {
                step,
                metric,
                done,
                total,
                unit,
            } if self.due(job, *done == 1) && done < total => {
                crate::errln!("{who} step {step:>8}: evaluating {metric}: {done}/{total} {unit}");
            }
            Event::Metric { step, metric, value } if !is_graph_metric(metric) => {
                crate::errln!("{who} step {step:>8}: {metric} {value:.3}");
            }
            Event::Phase { phase, step } => crate::errln!("{who} step {step:>8}: {phase} begins"),
            Event::End {
                steps, error: Some(e), ..
            } => crate::errln!("{who}: failed after {steps} steps: {e}"),
            Event::End {
                steps, cancelled: true, ..
            } => crate::errln!("{who}: cancelled after {steps} steps"),
            Event::End { steps, .. } => crate::errln!("{who}: done after {steps} steps"),
            _ => {}
        }
    }
}

/// A progress bar per job (steps, ETA, the latest accuracy and graph size).
pub struct Progress {
    multi: MultiProgress,
    bars: Mutex<HashMap<(String, u64), ProgressBar>>,
    style: ProgressStyle,
}

impl Progress {
    pub fn new() -> Progress {
        let style = ProgressStyle::with_template("{prefix:>24} [{bar:30}] {pos:>7}/{len:7} {eta:>4} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> ");
        Progress {
            multi: MultiProgress::with_draw_target(ProgressDrawTarget::stderr_with_hz(4)),
            bars: Mutex::new(HashMap::new()),
            style,
        }
    }

    fn bar(&self, job: &JobId<'_>) -> Option<ProgressBar> {
        let bars = self.bars.lock().ok()?;
        bars.get(&(job.agent.to_string(), job.seed)).cloned()
    }
}

impl Default for Progress {
    fn default() -> Progress {
        Progress::new()
    }
}

impl Sink for Progress {
    fn event(&self, job: &JobId<'_>, event: &Event<'_>) {
        match event {
            Event::Start { budget } => {
                let bar = self.multi.add(ProgressBar::new(*budget));
                bar.set_style(self.style.clone());
                bar.set_prefix(format!("{} seed {}", job.agent, job.seed));
                bar.enable_steady_tick(Duration::from_millis(500));
                if let Ok(mut bars) = self.bars.lock() {
                    bars.insert((job.agent.to_string(), job.seed), bar);
                }
            }
            // a lock per step would serialise the jobs: update every 1024 steps
            Event::Step { step } if step % 1024 == 0 => {
                if let Some(bar) = self.bar(job) {
                    bar.set_position(*step);
                }
            }
            Event::Evaluating {
                metric,
                done,
                total,
                unit,
                ..
            } => {
                if let Some(bar) = self.bar(job) {
                    bar.set_message(format!("evaluating {metric}: {done}/{total} {unit}"));
                }
            }
            Event::Metric { metric, value, .. } if !is_graph_metric(metric) => {
                if let Some(bar) = self.bar(job) {
                    bar.set_message(format!("{metric} {value:.2}"));
                }
            }
            Event::End {
                steps,
                error,
                cancelled,
            } => {
                if let Some(bar) = self.bar(job) {
                    bar.set_position(*steps);
                    // `finish` would fill the bar to its length: only a
                    // job that ran its budget ends full
                    match (error, cancelled) {
                        (Some(e), _) => bar.abandon_with_message(format!("failed: {e}")),
                        (None, true) => bar.abandon_with_message("cancelled"),
                        (None, false) => bar.finish(),
                    }
                }
            }
            _ => {}
        }
    }
}
