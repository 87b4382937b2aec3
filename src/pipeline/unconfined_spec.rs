//! `[unconfined]` of a pipeline file: which chains take the unconfined vibration, from which
//! vibrated state, which of its states are kept, and the stage's parameters (the job itself is
//! `unconfined.rs`).

use crate::stage::Unconfined;
use serde::{Deserialize, Serialize};

/// `[unconfined]` of a pipeline file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UnconfinedSpec {
    /// The confined vibration's cycle count N the unconfined vibration starts from.
    pub from_cycles: u64,
    /// Unconfined cycle counts at which the state is kept (0: the bed just freed, at rest).
    pub keep: Vec<u64>,
    /// Crown–leg angles whose chains take it, degrees (empty: every θ of the grid).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub theta_deg: Vec<f64>,
    /// The stage's parameters (its `cycles` is the largest of `keep`).
    #[serde(default)]
    pub stage: Unconfined,
}

impl UnconfinedSpec {
    /// Sorts `keep`, sets the stage's cycles and checks everything against the grid's cycle
    /// counts and angles; the error names the key and the fix.
    pub fn normalise(&mut self, grid_cycles: &[u64], grid_theta: &[f64]) -> Result<(), String> {
        if !grid_cycles.contains(&self.from_cycles) {
            return Err(format!(
                "[unconfined] from_cycles = {} is not one of [grid] cycles {grid_cycles:?}: the unconfined vibration starts from a kept vibration state",
                self.from_cycles
            ));
        }
        self.keep.sort_unstable();
        self.keep.dedup();
        let Some(&last) = self.keep.last() else {
            return Err("[unconfined] keep must list at least one cycle count".into());
        };
        for t in &self.theta_deg {
            if !grid_theta.contains(t) {
                return Err(format!(
                    "[unconfined] theta_deg = {t} is not one of [grid] theta_deg {grid_theta:?}"
                ));
            }
        }
        let s = &self.stage;
        if !(s.amplitude > 0.0 && s.amplitude.is_finite()) {
            return Err(format!(
                "[unconfined.stage] amplitude = {} must be > 0 m (paper: 2e-3)",
                s.amplitude
            ));
        }
        if !(s.fence_scale >= 1.0 && s.fence_scale.is_finite()) {
            return Err(format!(
                "[unconfined.stage] fence_scale = {} must be >= 1 (the fence around the floor, in box half-widths; default 4)",
                s.fence_scale
            ));
        }
        if !(s.frequency > 0.0 && s.frequency.is_finite()) {
            return Err(format!(
                "[unconfined.stage] frequency = {} must be > 0 Hz (paper: 20)",
                s.frequency
            ));
        }
        if s.samples_per_cycle == 0 {
            return Err("[unconfined.stage] samples_per_cycle must be >= 1".into());
        }
        if !(s.track_every >= 0.0) {
            return Err(format!(
                "[unconfined.stage] track_every = {} must be >= 0 cycles (0: off)",
                s.track_every
            ));
        }
        self.stage.cycles = last;
        Ok(())
    }

    /// Whether the chain of angle `theta` (degrees) takes the unconfined vibration.
    pub fn applies_to(&self, theta: f64) -> bool {
        self.theta_deg.is_empty() || self.theta_deg.contains(&theta)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(text: &str) -> UnconfinedSpec {
        toml::from_str(text).unwrap()
    }

    #[test]
    fn keep_sets_the_cycles_and_bad_values_name_their_key() {
        let mut s = spec("from_cycles = 10\nkeep = [30, 0, 10, 10]\n");
        s.normalise(&[0, 10], &[20.0, 90.0]).unwrap();
        assert_eq!(s.keep, vec![0, 10, 30]);
        assert_eq!(s.stage.cycles, 30);
        assert!(s.applies_to(20.0) && s.applies_to(90.0));
        let e = spec("from_cycles = 5\nkeep = [1]\n")
            .normalise(&[0, 10], &[90.0])
            .unwrap_err();
        assert!(
            e.contains("from_cycles = 5") && e.contains("[grid] cycles"),
            "{e}"
        );
        let e = spec("from_cycles = 10\nkeep = []\n")
            .normalise(&[10], &[90.0])
            .unwrap_err();
        assert!(e.contains("keep"), "{e}");
        let e = spec("from_cycles = 10\nkeep = [1]\ntheta_deg = [45.0]\n")
            .normalise(&[10], &[90.0])
            .unwrap_err();
        assert!(e.contains("theta_deg = 45"), "{e}");
        let e = spec("from_cycles = 10\nkeep = [1]\n[stage]\nfrequency = 0.0\n")
            .normalise(&[10], &[90.0])
            .unwrap_err();
        assert!(e.contains("[unconfined.stage] frequency"), "{e}");
        let e = spec("from_cycles = 10\nkeep = [1]\n[stage]\nfence_scale = 0.5\n")
            .normalise(&[10], &[90.0])
            .unwrap_err();
        assert!(e.contains("[unconfined.stage] fence_scale = 0.5"), "{e}");
        let mut only = spec("from_cycles = 10\nkeep = [1]\ntheta_deg = [90.0]\n");
        only.normalise(&[10], &[20.0, 90.0]).unwrap();
        assert!(only.applies_to(90.0) && !only.applies_to(20.0));
    }
}
