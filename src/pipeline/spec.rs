//! Pipeline files (`pipelines/*.toml`): raw TOML → validated spec.
//!
//! ```toml
//! name = "quick"                    # default: the file stem
//! [grid]
//! theta_deg = [20.0, 90.0]          # crown–leg angles
//! cycles = [0, 1, 2]                # vibration cycle counts N at which to pull
//! seeds = [1, 2]                    # realisations
//! [model]       # tangle::ModelParams
//! [pluviation]  # tangle::stage::Pluviation (θ and seed come from the grid)
//! [vibration]   # tangle::stage::Vibration (cycles = the grid's largest N)
//! [pull]        # tangle::stage::Pull (container = the pluviation's)
//! [checkpoint]  # every_cycles, every_seconds
//! [slurm]       # tangle::pipeline::slurm::SlurmResources (optional)
//! ```

use crate::ModelParams;
use crate::scene::file::SceneFile;
use crate::stage::{Pluviation, Pull, Vibration};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The parameter grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Grid {
    /// Crown–leg angles θ, degrees.
    pub theta_deg: Vec<f64>,
    /// Vibration cycle counts N at which the state is kept and pulled.
    pub cycles: Vec<u64>,
    /// Realisation seeds.
    pub seeds: Vec<u64>,
}

/// How often a vibration run writes an intermediate checkpoint.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CheckpointPolicy {
    /// Every this many cycles.
    pub every_cycles: u64,
    /// Or when this much wall time has passed since the last one (checked at cycle ends), s.
    pub every_seconds: f64,
}

impl Default for CheckpointPolicy {
    fn default() -> Self {
        Self {
            every_cycles: 10,
            every_seconds: 300.0,
        }
    }
}

/// A pipeline file as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PipelineSpec {
    /// Name; default output folder `runs/<name>/`.
    #[serde(default)]
    pub name: String,
    /// The grid.
    pub grid: Grid,
    /// Physical parameters.
    #[serde(default)]
    pub model: ModelParams,
    /// Pluviation parameters.
    #[serde(default)]
    pub pluviation: Pluviation,
    /// Vibration parameters.
    #[serde(default)]
    pub vibration: Vibration,
    /// Pull parameters.
    #[serde(default)]
    pub pull: Pull,
    /// Intermediate checkpoints.
    #[serde(default)]
    pub checkpoint: CheckpointPolicy,
    /// Resources for `tangle slurm` (estimated from the scene where absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slurm: Option<super::slurm::SlurmResources>,
}

/// A pipeline file that cannot be used (bad input: exit code 2).
#[derive(Debug, thiserror::Error)]
#[error("{path}: {message}")]
pub struct PipelineError {
    /// The file.
    pub path: String,
    /// What is wrong, naming the key and the allowed range.
    pub message: String,
}

impl PipelineSpec {
    /// Reads and validates a pipeline file.
    pub fn load(path: &Path) -> Result<Self, PipelineError> {
        let err = |message: String| PipelineError {
            path: path.display().to_string(),
            message,
        };
        let text = std::fs::read_to_string(path).map_err(|e| err(format!("cannot read: {e}")))?;
        let mut spec: PipelineSpec = toml::from_str(&text).map_err(|e| err(e.to_string()))?;
        if spec.name.is_empty() {
            spec.name = path
                .file_stem()
                .map_or("pipeline".into(), |s| s.to_string_lossy().into_owned());
        }
        spec.normalise().map_err(err)?;
        Ok(spec)
    }

    /// Sorts the grid, derives the dependent fields and range-checks everything.
    pub fn normalise(&mut self) -> Result<(), String> {
        let g = &mut self.grid;
        if g.theta_deg.is_empty() || g.cycles.is_empty() || g.seeds.is_empty() {
            return Err(
                "[grid] theta_deg, cycles and seeds must each list at least one value".into(),
            );
        }
        for &t in &g.theta_deg {
            if !(0.0..=180.0).contains(&t) {
                return Err(format!(
                    "[grid] theta_deg = {t} is outside the allowed range [0, 180] degrees"
                ));
            }
        }
        g.cycles.sort_unstable();
        g.cycles.dedup();
        g.seeds.sort_unstable();
        g.seeds.dedup();
        g.theta_deg.sort_by(f64::total_cmp);
        g.theta_deg.dedup();
        if self.pluviation.staples == 0 && self.pluviation.initial.is_empty() {
            return Err(
                "[pluviation] staples = 0: at least one staple is needed (allowed: >= 1)".into(),
            );
        }
        if self.checkpoint.every_cycles == 0 {
            return Err("[checkpoint] every_cycles must be >= 1".into());
        }
        self.vibration.cycles = *g.cycles.last().expect("non-empty");
        self.pull.container = self.pluviation.container;
        let scene = SceneFile {
            model: self.model,
            pluviation: self.pluviation.clone(),
            vibration: self.vibration,
            pull: self.pull.clone(),
        };
        scene.validate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<PipelineSpec, String> {
        let mut s: PipelineSpec = toml::from_str(text).map_err(|e| e.to_string())?;
        s.normalise()?;
        Ok(s)
    }

    #[test]
    fn grid_is_sorted_and_max_cycles_drives_vibration() {
        let s = parse("[grid]\ntheta_deg = [90.0, 20.0]\ncycles = [5, 0, 2, 2]\nseeds = [3, 1]\n")
            .unwrap();
        assert_eq!(s.grid.cycles, vec![0, 2, 5]);
        assert_eq!(s.grid.theta_deg, vec![20.0, 90.0]);
        assert_eq!(s.vibration.cycles, 5);
    }

    #[test]
    fn bad_values_name_key_and_range() {
        let e = parse("[grid]\ntheta_deg = [200.0]\ncycles = [0]\nseeds = [1]\n").unwrap_err();
        assert!(e.contains("theta_deg") && e.contains("[0, 180]"), "{e}");
        let e = parse(
            "[grid]\ntheta_deg = [90.0]\ncycles = [0]\nseeds = [1]\n[pluviation]\nstaples = -4\n",
        )
        .unwrap_err();
        assert!(e.contains("staples"), "{e}");
        let e =
            parse("[grid]\ntheta_deg = [90.0]\ncycles = [0]\nseeds = [1]\n[pull]\nspeeed = 1.0\n")
                .unwrap_err();
        assert!(e.contains("speeed"), "{e}");
    }
}
