//! Exploration schedules.

/// ε-greedy exploration as the RGL code has it (hrl_dev `discrete/dqn.py`
/// and `distributional_dqn.py`, hbrl `dqn.py`): ε stays at `start` for
/// `delay` interactions, then decays linearly to `end` over `period`
/// interactions, and stays there. The counter is global to the learner (it
/// is not reset per episode).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Epsilon {
    pub start: f64,
    pub end: f64,
    pub delay: u32,
    pub period: u32,
}

impl Epsilon {
    /// ε after `steps` exploring interactions.
    pub fn at(&self, steps: u64) -> f64 {
        let delay = u64::from(self.delay);
        if steps <= delay {
            return self.start;
        }
        let progress = (steps - delay) as f64 / f64::from(self.period.max(1));
        if progress >= 1.0 {
            self.end
        } else {
            self.start + (self.end - self.start) * progress
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn epsilon_waits_then_decays_linearly_over_interactions_then_stays() {
        let e = Epsilon {
            start: 1.0,
            end: 0.01,
            delay: 20,
            period: 1000,
        };
        assert_eq!(e.at(0), 1.0);
        assert_eq!(e.at(20), 1.0);
        assert!((e.at(520) - (1.0 - 0.99 * 0.5)).abs() < 1e-12);
        assert_eq!(e.at(1020), 0.01);
        assert_eq!(e.at(1_000_000), 0.01);
    }
}
