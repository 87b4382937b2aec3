//! The unconfined vibration as a pipeline job (the paper's last experiment): `[unconfined]` in a
//! pipeline file starts, for the chains of the θ it names, from the confined vibration's state at
//! `from_cycles`, removes the side walls and vibrates the bottom alone, keeping the states at the
//! cycle counts of `keep` as `unconfined_K<k>.h5`; resumable from its checkpoint like the
//! vibration. The table itself is `unconfined_spec.rs`.
//!
//! ```toml
//! [unconfined]
//! from_cycles = 1000          # one of [grid] cycles
//! keep = [0, 10, 30, 100]     # unconfined cycles at which the state is kept (0: just freed)
//! theta_deg = [90.0]          # default: every θ of the grid
//! [unconfined.stage]          # tangle::stage::Unconfined (cycles = the largest of keep)
//! staple_model = "rigid"
//! ```

use super::cycled::CycleStops;
use super::execute::{Stop, ckerr, meta, read_input, say, stopped};
use super::files::{FileStatus, probe, read_checkpoint, remove_checkpoints};
use super::job::Chain;
use super::progress::Progress;
use super::spec::CheckpointPolicy;
use crate::checkpoint::write_checkpoint;
use crate::stage::{StageContext, StageError, Unconfined, drive};

/// Runs (or resumes) the chain's unconfined vibration, writing each missing kept state and a
/// checkpoint on `policy`; a stop request saves a checkpoint.
pub fn unconfined(
    chain: &Chain,
    policy: &CheckpointPolicy,
    progress: &Progress,
) -> Result<(), Stop> {
    let _saves_on_stop = crate::interrupt::Checkpointing::enter();
    let Some(spec) = chain.unconfined.as_ref() else {
        return Err(Stop::Failed(format!(
            "{}: this chain has no [unconfined] vibration",
            chain.label()
        )));
    };
    let hash = chain.unconfined_hash();
    let todo: Vec<u64> = spec
        .keep
        .iter()
        .copied()
        .filter(|&k| {
            !matches!(
                probe(&chain.unconfined_file(k), &hash),
                FileStatus::Valid(_)
            )
        })
        .collect();
    let Some(&max) = todo.last() else {
        return Ok(());
    };
    let ck = chain.unconfined_checkpoint();
    // A checkpoint past the first missing kept state (one recomputed after damage) is no use:
    // start again from the vibrated bed (states are deterministic).
    let from_ck = read_checkpoint(&ck, &hash, &mut |m| say(progress, chain, m))
        .filter(|f| f.meta.cycles <= todo[0]);
    let (mut world, resume, start) = match from_ck {
        Some(f) => {
            let resume = f.series.into_iter().find(|s| s.group == "unconfined");
            (f.world, resume, f.meta.cycles)
        }
        None => {
            let input = chain.vibration_file(spec.from_cycles);
            (read_input(&input)?.world, None, 0)
        }
    };
    say(
        progress,
        chain,
        &format!(
            "unconfined vibration: from unconfined cycle {start} to {max} (the bed vibrated {} cycles)",
            spec.from_cycles
        ),
    );
    let stage = Unconfined {
        cycles: max,
        ..spec.stage
    };
    let mut cycles = CycleStops::new(
        chain,
        "unconfined",
        &todo,
        Chain::unconfined_file,
        ck.clone(),
        &hash,
        policy,
        (start, max),
        progress.job(chain.label(), "cycles", max - start),
    );
    let stops = cycles.stops();
    let mut ctx = StageContext::default()
        .resuming(resume)
        .with_messages(|m| say(progress, chain, m))
        .with_stops(stops, |at, w, series| cycles.at(at, w, series));
    let result = drive(&stage, &mut world, &mut ctx);
    drop(ctx);
    match result {
        Ok(_) => {}
        Err(StageError::Interrupted(series)) => {
            let k = stage_cycles_done(&stage, &world);
            let m = meta(chain, "unconfined_checkpoint", k, 0.0, hash);
            write_checkpoint(&ck, &world, &m, std::slice::from_ref(&series)).map_err(ckerr)?;
            say(
                progress,
                chain,
                &format!(
                    "unconfined vibration: stop requested; checkpoint in {}",
                    ck.display()
                ),
            );
            return Err(Stop::Interrupted);
        }
        Err(e) => {
            let k = stage_cycles_done(&stage, &world);
            return Err(stopped(chain, "unconfined", &world, k, e));
        }
    }
    cycles.bar.done();
    remove_checkpoints(&ck);
    Ok(())
}

/// Unconfined cycles `world` has done (the bottom's sinusoid started at the walls' removal).
fn stage_cycles_done(stage: &Unconfined, world: &crate::World) -> u64 {
    crate::stage::Vibration {
        frequency: stage.frequency,
        ..Default::default()
    }
    .cycles_done(world)
}
