//! Jobs: one chain per (θ, seed) — pluviation, one vibration run to the largest N, one pull per N —
//! with the file names and configuration hashes that identify each stage's output.

use super::spec::PipelineSpec;
use crate::ModelParams;
use crate::stage::{Pluviation, Pull, Vibration};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Version of what a pull records, part of its hash: 2 made `force` the interval mean (it was
/// the force of an instant) and added the entanglement record and the tension at the maximum,
/// so pulls stored before are rerun rather than mixed with new ones. Vibration states only
/// gained columns (their record starts where a resumed run begins), so their hash stays.
pub const PULL_RECORD_VERSION: u32 = 2;

/// The resolved configuration of one (θ, seed) chain.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Chain {
    /// Crown–leg angle, degrees.
    pub theta_deg: f64,
    /// Realisation seed.
    pub seed: u64,
    /// Physical parameters.
    pub model: ModelParams,
    /// Pluviation with θ and seed applied.
    pub pluviation: Pluviation,
    /// Vibration to the largest N.
    pub vibration: Vibration,
    /// Pull parameters.
    pub pull: Pull,
    /// The N values to keep and pull.
    pub cycles: Vec<u64>,
    /// Output folder of this chain.
    #[serde(skip)]
    pub dir: PathBuf,
}

/// The chain folders (`theta*_seed*`) of a run folder, sorted.
pub fn chain_dirs(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.is_dir()
                && p.file_name()
                    .is_some_and(|n| n.to_string_lossy().starts_with("theta"))
        })
        .collect();
    v.sort();
    Ok(v)
}

/// Whether a file name in a chain folder is a final stage state: not a viewer file
/// (`*.view.h5`), a diagnostic (`failure_*`) or the transient vibration checkpoint.
pub fn is_state_file(name: &str) -> bool {
    name.ends_with(".h5")
        && !name.ends_with(".view.h5")
        && !name.starts_with("failure_")
        && !name.starts_with("vibration_checkpoint")
}

/// FNV-1a 64-bit hash as 16 hex digits (stable across platforms and versions).
pub fn fnv_hex(text: &str) -> String {
    let mut h: u64 = 0xcbf29ce484222325;
    for b in text.as_bytes() {
        h ^= *b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    format!("{h:016x}")
}

fn json<T: Serialize>(v: &T) -> String {
    serde_json::to_string(v).expect("configuration serialises")
}

impl Chain {
    /// Expands a spec into its chains under `out`, θ-major.
    pub fn expand(spec: &PipelineSpec, out: &Path) -> Vec<Chain> {
        let mut chains = Vec::new();
        for &theta in &spec.grid.theta_deg {
            for &seed in &spec.grid.seeds {
                let mut pluviation = spec.pluviation.clone();
                pluviation.staple.theta_deg = theta;
                pluviation.seed = seed;
                chains.push(Chain {
                    theta_deg: theta,
                    seed,
                    model: spec.model,
                    pluviation,
                    vibration: spec.vibration,
                    pull: spec.pull.clone(),
                    cycles: spec.grid.cycles.clone(),
                    dir: out.join(Self::folder_name(theta, seed)),
                });
            }
        }
        chains
    }

    fn folder_name(theta_deg: f64, seed: u64) -> String {
        format!("theta{theta_deg:05.1}_seed{seed}")
    }

    /// The chain's folder name under the run folder, e.g. `theta090.0_seed1`.
    pub fn name(&self) -> String {
        Self::folder_name(self.theta_deg, self.seed)
    }

    /// Short label for messages.
    pub fn label(&self) -> String {
        format!("θ={}° seed={}", self.theta_deg, self.seed)
    }

    /// The chain's full configuration as JSON (stored in every file).
    pub fn config_json(&self) -> String {
        json(self)
    }

    /// Hash of what determines the pluviation.
    pub fn pluviation_hash(&self) -> String {
        fnv_hex(&json(&(&self.model, &self.pluviation)))
    }

    /// Hash of what determines the vibration states (not the largest N: a longer run passes
    /// through the same states).
    pub fn vibration_hash(&self) -> String {
        let v = Vibration {
            cycles: 0,
            ..self.vibration
        };
        fnv_hex(&json(&(&self.model, &self.pluviation, &v)))
    }

    /// Hash of what determines a pull.
    pub fn pull_hash(&self) -> String {
        let v = Vibration {
            cycles: 0,
            ..self.vibration
        };
        fnv_hex(&json(&(
            &self.model,
            &self.pluviation,
            &v,
            &self.pull,
            PULL_RECORD_VERSION,
        )))
    }

    /// Pluviation output.
    pub fn pluviation_file(&self) -> PathBuf {
        self.dir.join("pluviation.h5")
    }

    /// Vibration state at N cycles.
    pub fn vibration_file(&self, n: u64) -> PathBuf {
        self.dir.join(format!("vibration_N{n:06}.h5"))
    }

    /// Intermediate vibration checkpoint (latest only).
    pub fn vibration_checkpoint(&self) -> PathBuf {
        self.dir.join("vibration_checkpoint.h5")
    }

    /// Pull output for the state at N cycles.
    pub fn pull_file(&self, n: u64) -> PathBuf {
        self.dir.join(format!("pull_N{n:06}.h5"))
    }

    /// Pull snapshot at u/L.
    pub fn pull_snapshot_file(&self, n: u64, ratio: f64) -> PathBuf {
        self.dir.join(format!("pull_N{n:06}_u{ratio:.3}.h5"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv_is_stable() {
        assert_eq!(fnv_hex(""), "cbf29ce484222325");
        assert_eq!(fnv_hex("a"), "af63dc4c8601ec8c");
    }
}
