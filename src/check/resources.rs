//! Warnings about what a checked spec's jobs will cost, from the registry's
//! cost model ([`crate::registry::cost`]): memory above a limit, env steps
//! that crawl, evaluations that never end, budgets and seed counts that
//! would run for days. The run goes ahead; the warning says why it may not
//! finish.

use crate::diag::{codes, Diagnostic};
use crate::registry::cost::{job_cost, JobCost};
use crate::spec::Spec;

/// The memory a job may need before `reach check` warns, when no
/// `--memory-limit` is given: 8 GiB.
pub const DEFAULT_MEMORY_LIMIT: u64 = 8 << 30;
/// A job longer than this is worth a warning (one day of one core).
pub const LONG_JOB_SECONDS: f64 = 24.0 * 3600.0;
/// An env step slower than this (fewer than 10 steps a second) is a warning.
pub const SLOW_STEP_SECONDS: f64 = 0.1;
/// An evaluation longer than this (each time it runs) is a warning.
pub const LONG_EVALUATION_SECONDS: f64 = 600.0;
/// More jobs than this in one experiment is a warning.
pub const MANY_JOBS: usize = 10_000;

/// What to warn above.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// Bytes one job may allocate.
    pub memory: u64,
}

impl Default for Limits {
    fn default() -> Limits {
        Limits {
            memory: DEFAULT_MEMORY_LIMIT,
        }
    }
}

/// The cost warnings of every experiment of `spec`, at the experiment's and
/// agent's definitions when the spec came from a script.
pub fn resources(spec: &Spec, limits: &Limits) -> Vec<Diagnostic> {
    let mut out = Vec::new();
    for (id, exp) in &spec.experiments {
        let at = |d: Diagnostic, agent: Option<&str>| {
            let d = match agent.and_then(|a| spec.origins.of(a)) {
                Some(span) => d.at(span, "this agent"),
                None => d,
            };
            match spec.origins.of(id) {
                Some(span) if agent.is_some() => d.also(span, "in this experiment"),
                Some(span) => d.at(span, "this experiment"),
                None => d,
            }
        };
        let mut total = 0.0;
        for agent in &exp.agents {
            let Some(cost) = job_cost(spec, id, agent) else {
                continue;
            };
            total += cost.seconds * exp.seeds.len() as f64;
            for d in job_warnings(id, agent, &cost, exp.budget_steps, limits) {
                out.push(at(d, Some(agent)));
            }
        }
        let jobs = exp.agents.len() * exp.seeds.len();
        if jobs > MANY_JOBS {
            let d = Diagnostic::warning(
                codes::TIME_ESTIMATE,
                format!(
                    "experiment `{id}` runs {jobs} jobs ({} agent(s) x {} seeds): about {} of compute in all",
                    exp.agents.len(),
                    exp.seeds.len(),
                    duration(total)
                ),
            )
            .help("each (agent, seed) pair is a job; run fewer seeds, or a range of them with `--seeds`");
            out.push(at(d, None));
        }
    }
    out
}

fn job_warnings(exp: &str, agent: &str, cost: &JobCost, budget: u64, limits: &Limits) -> Vec<Diagnostic> {
    let mut out = Vec::new();
    if cost.bytes > limits.memory as f64 {
        let parts: Vec<String> = cost
            .memory
            .iter()
            .filter(|(_, b)| *b >= 1.0e6)
            .map(|(what, b)| format!("{what} {}", bytes(*b)))
            .collect();
        out.push(
            Diagnostic::warning(
                codes::MEMORY_ESTIMATE,
                format!(
                    "each job of agent `{agent}` in experiment `{exp}` needs about {} ({}), above the limit of {}",
                    bytes(cost.bytes),
                    parts.join(", "),
                    bytes(limits.memory as f64)
                ),
            )
            .help("a job that cannot allocate its buffers fails alone; shrink `buffer:` or raise `--memory-limit`"),
        );
    }
    if cost.step_seconds > SLOW_STEP_SECONDS {
        out.push(
            Diagnostic::warning(
                codes::TIME_ESTIMATE,
                format!(
                    "each env step of agent `{agent}` takes about {} ({:.2e} network parameters)",
                    duration(cost.step_seconds),
                    cost.parameters
                ),
            )
            .help("hidden layers this wide make every update slow; `[64, 64]` or `[256, 256]` are usual"),
        );
    }
    let mut evaluations = 0.0;
    for e in &cost.evaluations {
        evaluations += e.seconds;
        if e.seconds / e.count.max(1.0) > LONG_EVALUATION_SECONDS {
            out.push(
                Diagnostic::warning(
                    codes::TIME_ESTIMATE,
                    format!(
                        "each `{}` evaluation of agent `{agent}` runs {} {} (up to {:.2e} env steps): about {} each time, {} times",
                        e.metric,
                        e.episodes,
                        e.unit,
                        e.steps,
                        duration(e.seconds / e.count.max(1.0)),
                        e.count
                    ),
                )
                .help(format!("fewer {} per evaluation (the default is 30) measure almost as well", e.unit)),
            );
        }
    }
    let training = cost.seconds - evaluations;
    if training > LONG_JOB_SECONDS {
        out.push(
            Diagnostic::warning(
                codes::TIME_ESTIMATE,
                format!(
                    "each job of agent `{agent}` in experiment `{exp}` trains for about {} ({budget} env steps)",
                    duration(training)
                ),
            )
            .help("a smaller `budget:` first shows whether the agent learns"),
        );
    }
    out
}

/// `1.5 GiB`.
fn bytes(b: f64) -> String {
    const UNITS: [&str; 6] = ["bytes", "KiB", "MiB", "GiB", "TiB", "PiB"];
    let mut x = b;
    let mut unit = 0;
    while x >= 1024.0 && unit < UNITS.len() - 1 {
        x /= 1024.0;
        unit += 1;
    }
    if unit == 0 {
        format!("{x:.0} bytes")
    } else {
        format!("{x:.1} {}", UNITS[unit])
    }
}

/// `3.2 h`, `41 years`.
fn duration(s: f64) -> String {
    if s < 1.0 {
        format!("{:.0} ms", s * 1000.0)
    } else if s < 120.0 {
        format!("{s:.0} s")
    } else if s < 7200.0 {
        format!("{:.0} min", s / 60.0)
    } else if s < 172_800.0 {
        format!("{:.1} h", s / 3600.0)
    } else if s < 3.0e7 {
        format!("{:.0} days", s / 86_400.0)
    } else {
        format!("{:.2e} years", s / 3.156e7)
    }
}

/// `--memory-limit`: `8G`, `512M`, `2GiB`, `1000000` (bytes).
pub fn parse_size(text: &str) -> Result<u64, String> {
    let t = text.trim();
    let split = t.find(|c: char| !(c.is_ascii_digit() || c == '.')).unwrap_or(t.len());
    let (number, unit) = t.split_at(split);
    let n: f64 = number
        .parse()
        .map_err(|_| format!("`{text}` is not a size: write `8G`, `512M` or a number of bytes"))?;
    let scale: f64 = match unit.trim().to_ascii_lowercase().as_str() {
        "" | "b" => 1.0,
        "k" | "kb" | "kib" => 1024.0,
        "m" | "mb" | "mib" => 1024.0 * 1024.0,
        "g" | "gb" | "gib" => 1024.0 * 1024.0 * 1024.0,
        "t" | "tb" | "tib" => 1024.0_f64.powi(4),
        other => return Err(format!("`{other}` is not a size unit: use K, M, G or T")),
    };
    let bytes = n * scale;
    if !(bytes.is_finite() && bytes >= 1.0 && bytes < u64::MAX as f64) {
        return Err(format!("`{text}` is not a size of at least one byte"));
    }
    Ok(bytes as u64)
}
