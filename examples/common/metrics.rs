//! Reading a run's `metrics.csv` (experiment, env, agent, seed, step,
//! metric, value) for the figure examples, and the mean ± std they print.

use std::path::Path;

/// One row of metrics.csv.
pub struct Row {
    pub agent: String,
    pub seed: u64,
    pub step: u64,
    pub metric: String,
    pub value: f64,
}

pub fn read(path: &Path) -> Result<Vec<Row>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut rows = Vec::new();
    for (k, line) in text.lines().enumerate().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let bad = || format!("{}:{}: not a metrics row: {line}", path.display(), k + 1);
        if f.len() != 7 {
            return Err(bad());
        }
        rows.push(Row {
            agent: f[2].to_string(),
            seed: f[3].parse().map_err(|_| bad())?,
            step: f[4].parse().map_err(|_| bad())?,
            metric: f[5].to_string(),
            value: f[6].parse().map_err(|_| bad())?,
        });
    }
    Ok(rows)
}

/// Mean and population standard deviation.
pub fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len().max(1) as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n;
    (mean, var.sqrt())
}
