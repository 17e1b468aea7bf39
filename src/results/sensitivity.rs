//! The sensitivity figure of a sweep (`sensitivity.png`, `.svg`): for each
//! evaluation metric and each swept parameter with more than one value, the
//! metric at each job's last evaluation against the job's value of that
//! parameter, mean ± std over seeds, one line per agent and combination of
//! the other swept values.

use std::path::{Path, PathBuf};

use crate::render::sensitivity::{figure, Line, Panel};
use crate::run::{is_graph_metric, JobOutput};
use crate::spec::Spec;

/// Draw experiment `id`'s sensitivity figure into `dir` if it has a sweep;
/// returns the files written (none without a sweep).
pub fn draw(spec: &Spec, id: &str, dir: &Path, jobs: &[JobOutput]) -> Result<Vec<PathBuf>, String> {
    let Some(sweep) = spec.experiments.get(id).and_then(|e| e.sweep.as_ref()) else {
        return Ok(Vec::new());
    };
    let mut metrics: Vec<&str> = Vec::new();
    for j in jobs {
        for e in &j.evals {
            if !is_graph_metric(&e.metric) && !metrics.contains(&e.metric.as_str()) {
                metrics.push(&e.metric);
            }
        }
    }
    let axes: Vec<_> = sweep
        .axes
        .iter()
        .enumerate()
        .filter(|(_, a)| a.values.len() > 1)
        .collect();
    let mut panels = Vec::new();
    for metric in &metrics {
        for &(k, axis) in &axes {
            // x positions: the value itself when every value is a number, else its rank
            let numeric: Option<Vec<f64>> = axis.values.iter().map(|v| v.as_number()).collect();
            let xs: Vec<f64> = numeric.unwrap_or_else(|| (0..axis.values.len()).map(|i| i as f64).collect());
            let shown: Vec<String> = axis.values.iter().map(|v| v.show()).collect();
            let mut lines: Vec<Line> = Vec::new();
            for j in jobs {
                let Some((_, Some(value))) = j.sweep.get(k) else {
                    continue;
                };
                let Some(x) = shown.iter().position(|s| s == value).map(|i| xs[i]) else {
                    continue;
                };
                let Some(last) = j.evals.iter().filter(|e| e.metric == *metric).max_by_key(|e| e.step) else {
                    continue;
                };
                let others: Vec<String> = j
                    .sweep
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| *i != k)
                    .filter_map(|(_, (n, v))| Some(format!("{n}={}", v.as_ref()?)))
                    .collect();
                let label = if others.is_empty() {
                    j.agent.clone()
                } else {
                    format!("{} {}", j.agent, others.join(" "))
                };
                match lines.iter_mut().find(|l| l.label == label) {
                    Some(l) => l.points.push((x, j.seed, last.value)),
                    None => lines.push(Line {
                        label,
                        points: vec![(x, j.seed, last.value)],
                    }),
                }
            }
            if lines.is_empty() {
                continue;
            }
            panels.push(Panel {
                title: format!("{id}: final {} against {}", metric.replace('_', " "), axis.name),
                x_label: axis.name.clone(),
                y_label: format!("final {}", metric.replace('_', " ")),
                ticks: xs.iter().copied().zip(shown.iter().cloned()).collect(),
                lines,
                y_range: crate::registry::Registry::get().metric(metric).and_then(|d| d.bounds),
            });
        }
    }
    if panels.is_empty() {
        return Ok(Vec::new());
    }
    let mut files = Vec::new();
    for ext in ["png", "svg"] {
        let path = dir.join(format!("sensitivity.{ext}"));
        figure(&panels, axes.len().max(1), &path).map_err(|e| format!("{}: {e}", path.display()))?;
        files.push(path);
    }
    Ok(files)
}
