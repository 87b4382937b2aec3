//! What a job that runs whole cycles (the vibration, the unconfined vibration) does at each of
//! them: store the state if its cycle count is kept, checkpoint when the policy says so, and
//! move the progress bar with an ETA.

use super::job::Chain;
use super::progress::JobProgress;
use super::spec::CheckpointPolicy;
use crate::World;
use crate::checkpoint::{StateMeta, write_checkpoint, write_state};
use crate::stage::Series;
use std::path::PathBuf;
use std::time::Instant;

/// The per-cycle bookkeeping of one cycled job, from cycle `start` to `max`.
pub(super) struct CycleStops<'a> {
    /// The chain.
    pub chain: &'a Chain,
    /// Stage name in the states' meta (`vibration`, `unconfined`); the checkpoint's is
    /// `<stage>_checkpoint`.
    pub stage: &'static str,
    /// Cycle counts whose states are still to be stored.
    pub todo: &'a [u64],
    /// The file of the state kept after k cycles.
    pub kept: fn(&Chain, u64) -> PathBuf,
    /// The job's checkpoint.
    pub checkpoint: PathBuf,
    /// The states' configuration hash.
    pub hash: &'a str,
    /// When to checkpoint.
    pub policy: &'a CheckpointPolicy,
    /// First cycle of this run.
    pub start: u64,
    /// Last cycle.
    pub max: u64,
    /// The progress bar.
    pub bar: JobProgress,
    started: Instant,
    last_checkpoint: Instant,
}

impl<'a> CycleStops<'a> {
    /// The bookkeeping of a job that starts now.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        chain: &'a Chain,
        stage: &'static str,
        todo: &'a [u64],
        kept: fn(&Chain, u64) -> PathBuf,
        checkpoint: PathBuf,
        hash: &'a str,
        policy: &'a CheckpointPolicy,
        (start, max): (u64, u64),
        bar: JobProgress,
    ) -> Self {
        Self {
            chain,
            stage,
            todo,
            kept,
            checkpoint,
            hash,
            policy,
            start,
            max,
            bar,
            started: Instant::now(),
            last_checkpoint: Instant::now(),
        }
    }

    /// The stops of [`crate::stage::StageContext::with_stops`]: every whole cycle of the run.
    pub fn stops(&self) -> Vec<f64> {
        (self.start..=self.max).map(|k| k as f64).collect()
    }

    /// The meta data of a state of this job after `k` cycles (`stage` as stored).
    fn meta(&self, stage: String, k: u64) -> StateMeta {
        StateMeta {
            stage,
            theta_deg: self.chain.theta_deg,
            seed: self.chain.seed,
            cycles: k,
            extension_ratio: 0.0,
            config: self.chain.config_json(),
            config_hash: self.hash.to_string(),
        }
    }

    /// What happens at stop `at` with the world `w` and the stage's record so far.
    pub fn at(&mut self, at: f64, w: &World, series: Option<&Series>) -> Result<(), String> {
        let (k, start, max) = (at.round() as u64, self.start, self.max);
        let series = [series.cloned().unwrap_or_default()];
        if self.todo.contains(&k) {
            let m = self.meta(self.stage.to_string(), k);
            write_state(&(self.kept)(self.chain, k), w, &m, &series).map_err(|e| e.to_string())?;
        }
        let due = k > start
            && (k % self.policy.every_cycles == 0
                || self.last_checkpoint.elapsed().as_secs_f64() > self.policy.every_seconds);
        if due && k < max {
            let m = self.meta(format!("{}_checkpoint", self.stage), k);
            write_checkpoint(&self.checkpoint, w, &m, &series).map_err(|e| e.to_string())?;
            self.last_checkpoint = Instant::now();
        }
        let eta = if k > start {
            self.started.elapsed().as_secs_f64() / (k - start) as f64 * (max - k) as f64
        } else {
            f64::NAN
        };
        self.bar.set(
            k - start,
            &format!("{}: cycle {k}/{max}, ETA {eta:.0} s", self.stage),
        );
        Ok(())
    }
}
