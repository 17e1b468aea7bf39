//! The stall guard. Every env step a job takes (training, pretraining or
//! test) beats its [`Beat`]; a watchdog thread of the run looks at the
//! beats, and a running job whose beat has not moved for
//! [`RunOptions::stall_limit`](super::RunOptions::stall_limit) is told to
//! stop. The job stops at its next check (the planner's graph growth checks
//! too, between candidates), fails with [`codes::STALLED`] naming where it
//! was (phase, step, planner and graph size, evaluation), and keeps its
//! results so far: a run that would spin for ever ends instead.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// One job's pulse: the env steps it has taken, and whether the watchdog
/// has told it to stop.
#[derive(Debug, Default)]
pub struct Beat {
    steps: AtomicU64,
    running: AtomicBool,
    /// Shared with the job's planner, which checks it inside long loops.
    stalled: Arc<AtomicBool>,
}

impl Beat {
    /// One env step.
    #[inline]
    pub fn tick(&self) {
        self.steps.fetch_add(1, Ordering::Relaxed);
    }

    /// Whether the watchdog stopped the job.
    pub fn stalled(&self) -> bool {
        self.stalled.load(Ordering::Relaxed)
    }

    /// The flag a planner checks between units of work.
    pub fn halt(&self) -> Arc<AtomicBool> {
        self.stalled.clone()
    }

    pub(super) fn set_running(&self, running: bool) {
        self.running.store(running, Ordering::Relaxed);
    }
}

/// Watch `beats` until `finished` is set: a running job whose beat has not
/// moved for `limit` is stopped. Checks a few times per limit, at least
/// every second; `park` wakes it early (the run is over).
pub(super) fn watch(beats: &[Arc<Beat>], limit: Duration, finished: &AtomicBool) {
    let every = (limit / 8).clamp(Duration::from_millis(10), Duration::from_secs(1));
    // per job: the steps last seen, and since when (while running)
    let mut seen: Vec<Option<(u64, Instant)>> = vec![None; beats.len()];
    while !finished.load(Ordering::Acquire) {
        std::thread::park_timeout(every);
        let now = Instant::now();
        for (beat, last) in beats.iter().zip(seen.iter_mut()) {
            if !beat.running.load(Ordering::Relaxed) {
                *last = None;
                continue;
            }
            let steps = beat.steps.load(Ordering::Relaxed);
            match last {
                Some((s, since)) if *s == steps => {
                    if now.duration_since(*since) >= limit {
                        beat.stalled.store(true, Ordering::Relaxed);
                    }
                }
                _ => *last = Some((steps, now)),
            }
        }
    }
}

/// Run `work` while a watchdog watches `beats` (none without a limit).
pub(super) fn guarded<R>(beats: &[Arc<Beat>], limit: Option<Duration>, work: impl FnOnce() -> R) -> R {
    let Some(limit) = limit else {
        return work();
    };
    let finished = AtomicBool::new(false);
    std::thread::scope(|s| {
        let watchdog = std::thread::Builder::new()
            .name("reach-stall-guard".into())
            .spawn_scoped(s, || watch(beats, limit, &finished));
        let result = work();
        finished.store(true, Ordering::Release);
        if let Ok(w) = &watchdog {
            w.thread().unpark();
        }
        result
    })
}

/// "5 min", "90 s", "0.2 s".
pub fn describe(limit: Duration) -> String {
    let s = limit.as_secs_f64();
    if s >= 120.0 && s % 60.0 == 0.0 {
        format!("{} min", s / 60.0)
    } else if s >= 1.0 {
        format!("{} s", s.round())
    } else {
        format!("{s:.1} s")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_running_job_without_steps_is_stopped_and_a_stepping_one_is_not() {
        let still = Arc::new(Beat::default());
        let moving = Arc::new(Beat::default());
        let idle = Arc::new(Beat::default()); // not running: never stopped
        still.set_running(true);
        moving.set_running(true);
        let beats = vec![still.clone(), moving.clone(), idle.clone()];
        let finished = AtomicBool::new(false);
        std::thread::scope(|s| {
            let watchdog = s.spawn(|| watch(&beats, Duration::from_millis(100), &finished));
            let until = Instant::now() + Duration::from_secs(2);
            while !still.stalled() && Instant::now() < until {
                moving.tick();
                std::thread::sleep(Duration::from_millis(5));
            }
            finished.store(true, Ordering::Release);
            watchdog.thread().unpark();
        });
        assert!(still.stalled(), "no step for the limit: stopped");
        assert!(!moving.stalled(), "a job that steps is left alone");
        assert!(!idle.stalled(), "a job not running is left alone");
    }

    #[test]
    fn limits_read_plainly() {
        assert_eq!(describe(Duration::from_secs(300)), "5 min");
        assert_eq!(describe(Duration::from_secs(90)), "90 s");
        assert_eq!(describe(Duration::from_millis(200)), "0.2 s");
    }
}
