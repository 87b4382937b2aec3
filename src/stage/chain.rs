//! A linear chain of stages on one world — what `tangle scene` and the studies run, and where a
//! new stage joins by one line in the caller's list. The pipeline's branching graph runs the
//! same stages one job at a time through the same [`drive`].

use super::record::Series;
use super::run::{Stage, StageContext, StageError, drive};
use crate::World;
use std::time::Instant;

/// Where a chain's stages send their outputs.
pub trait ChainSink {
    /// The context `stage` runs with (stop points, progress, messages).
    fn context(&mut self, stage: &dyn Stage) -> StageContext<'_>;

    /// Called when `stage` has completed on `world` with `record`, after `wall_s` seconds.
    fn finished(
        &mut self,
        stage: &dyn Stage,
        world: &World,
        record: &Series,
        wall_s: f64,
    ) -> Result<(), String>;
}

/// What one stage of a chain left.
#[derive(Debug, Clone)]
pub struct StageOutcome {
    /// The stage's name.
    pub name: &'static str,
    /// Its record.
    pub record: Series,
    /// Wall time, s.
    pub wall_s: f64,
    /// Time steps it took.
    pub steps: u64,
}

/// The stage that stopped a chain and why (the world holds the state it stopped in).
#[derive(Debug, thiserror::Error)]
#[error("{stage}: {error}")]
pub struct ChainError {
    /// The stage's name.
    pub stage: &'static str,
    /// Why.
    pub error: StageError,
}

/// Runs `stages` in order on `world`, each through [`drive`] with the sink's context, and
/// tells the sink as each completes.
pub fn run_chain(
    world: &mut World,
    stages: &[&dyn Stage],
    sink: &mut dyn ChainSink,
) -> Result<Vec<StageOutcome>, ChainError> {
    let mut outcomes = Vec::with_capacity(stages.len());
    for &stage in stages {
        let t = Instant::now();
        let step = world.step;
        let name = stage.name();
        let record = {
            let mut ctx = sink.context(stage);
            drive(stage, world, &mut ctx)
        }
        .map_err(|error| ChainError { stage: name, error })?;
        let wall_s = t.elapsed().as_secs_f64();
        sink.finished(stage, world, &record, wall_s)
            .map_err(|e| ChainError {
                stage: name,
                error: StageError::Failed(e),
            })?;
        outcomes.push(StageOutcome {
            name,
            record,
            wall_s,
            steps: world.step - step,
        });
    }
    Ok(outcomes)
}
