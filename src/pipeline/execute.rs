//! One job of the pipeline: the stage's input state read from its file, the stage run through
//! [`crate::stage::drive`], its states written where the job graph says, with the meta data and
//! hash that make them count as done.

use super::cycled::CycleStops;
use super::files::{
    FileStatus, checkpoints, probe, read_checkpoint, remove_checkpoints, set_aside, set_aside_text,
};
use super::job::Chain;
use super::progress::Progress;
use super::spec::CheckpointPolicy;
use crate::checkpoint::{
    CheckpointError, StateFile, StateMeta, read_state, write_checkpoint, write_diagnostic,
    write_state,
};
use crate::stage::{
    PluviationRecord, PullRecord, Record, Series, Stage, StageContext, StageError, drive,
};
use crate::{Model, World};
use std::path::PathBuf;
use std::time::Instant;

/// Why one job did not complete.
#[derive(Debug)]
pub enum Stop {
    /// It failed (the message says why and where a failing state was saved).
    Failed(String),
    /// A stop was requested; what it had done is checkpointed.
    Interrupted,
    /// The state it starts from is damaged and was set aside (the message says which and why):
    /// the stage that produces it must run again first.
    DamagedInput(String),
}

impl From<String> for Stop {
    fn from(e: String) -> Self {
        Stop::Failed(e)
    }
}

pub(super) fn ckerr(e: CheckpointError) -> String {
    e.to_string()
}

pub(super) fn meta(chain: &Chain, stage: &str, cycles: u64, ratio: f64, hash: String) -> StateMeta {
    StateMeta {
        stage: stage.into(),
        theta_deg: chain.theta_deg,
        seed: chain.seed,
        cycles,
        extension_ratio: ratio,
        config: chain.config_json(),
        config_hash: hash,
    }
}

/// Saves the state a numerical failure left as `<chain>/failure_<stage>.h5` and returns the
/// failure message naming it.
fn diagnose(chain: &Chain, stage: &str, world: &World, n: u64, failure: &str) -> Stop {
    let path = chain.dir.join(format!("failure_{stage}.h5"));
    let m = meta(chain, "diagnostic", n, 0.0, String::new());
    let saved = match write_diagnostic(&path, world, &m, failure) {
        Ok(()) => format!("the failing state is in {}", path.display()),
        Err(e) => format!("the failing state could not be saved: {e}"),
    };
    Stop::Failed(format!("{failure}; {saved}"))
}

pub(super) fn say(progress: &Progress, chain: &Chain, msg: &str) {
    progress.line(&format!("[{}] {msg}", chain.label()));
}

/// Reads the state a stage starts from; a damaged one is set aside.
pub(super) fn read_input(path: &std::path::Path) -> Result<StateFile, Stop> {
    read_state(path).map_err(|e| {
        if !path.is_file() {
            return Stop::Failed(format!("{}: the input state is missing", path.display()));
        }
        match set_aside(path) {
            Ok(moved) => Stop::DamagedInput(format!("damaged input: {e}; {moved}")),
            Err(stuck) => Stop::Failed(format!("damaged input: {e}; {stuck}")),
        }
    })
}

/// A stage error as the job's stop: an unstable run leaves a diagnosis named `stage`.
pub(super) fn stopped(chain: &Chain, stage: &str, world: &World, n: u64, e: StageError) -> Stop {
    match e {
        StageError::Unstable(f) => diagnose(chain, stage, world, n, &format!("{stage}: {f}")),
        StageError::Interrupted(_) => Stop::Interrupted,
        StageError::Failed(e) => Stop::Failed(e),
    }
}

/// Builds and pluviates the chain's bed into `pluviation.h5`, continuing from its checkpoint if
/// one is valid; checkpoints on `policy` at the settling checks, and on a stop request.
pub fn pluviation(
    chain: &Chain,
    policy: &CheckpointPolicy,
    progress: &Progress,
) -> Result<(), Stop> {
    let bar = progress.job(chain.label(), "stage", 1);
    let t = Instant::now();
    let hash = chain.pluviation_hash();
    let ck = chain.pluviation_checkpoint();
    let (mut world, resume) = match read_checkpoint(&ck, &hash, &mut |m| say(progress, chain, m)) {
        Some(file) => {
            say(
                progress,
                chain,
                &format!(
                    "pluviation: from its checkpoint at t = {:.4} s",
                    file.world.time
                ),
            );
            let resume = file
                .series
                .into_iter()
                .find(|s| s.group == chain.pluviation.name());
            (file.world, resume)
        }
        None => {
            let model =
                Model::new(chain.model, chain.pluviation.staple).map_err(|e| e.to_string())?;
            let world = chain.pluviation.build(model).map_err(|e| e.to_string())?;
            say(
                progress,
                chain,
                &format!(
                    "pluviation: {} staples, {} spheres",
                    world.staples.len(),
                    world.particles.len()
                ),
            );
            (world, None)
        }
    };
    let save = |w: &World, series: &Series| {
        let m = meta(chain, "pluviation_checkpoint", 0, 0.0, hash.clone());
        write_checkpoint(&ck, w, &m, std::slice::from_ref(series)).map_err(ckerr)
    };
    let mut ctx = StageContext::default()
        .resuming(resume)
        .with_messages(|m| say(progress, chain, m))
        .with_checkpoints(policy.every_seconds, |_, w, series| save(w, series));
    let result = drive(&chain.pluviation, &mut world, &mut ctx);
    // Held until the state is saved: the context's mark ends with it.
    let _saving = crate::interrupt::Checkpointing::enter();
    drop(ctx);
    let series = match result {
        Ok(series) => series,
        Err(StageError::Interrupted(series)) => {
            save(&world, &series)?;
            say(
                progress,
                chain,
                &format!(
                    "pluviation: stop requested; checkpoint at t = {:.4} s in {}",
                    world.time,
                    ck.display()
                ),
            );
            return Err(Stop::Interrupted);
        }
        Err(e) => return Err(stopped(chain, "pluviation", &world, 0, e)),
    };
    let m = meta(chain, "pluviation", 0, 0.0, hash);
    write_state(&chain.pluviation_file(), &world, &m, &[series.clone()]).map_err(ckerr)?;
    remove_checkpoints(&ck);
    let rec = PluviationRecord::from_series(&series);
    say(
        progress,
        chain,
        &format!(
            "pluviation done in {:.1} s: packing fraction {:.3}, bed height {:.2} mm",
            t.elapsed().as_secs_f64(),
            rec.packing_fraction,
            rec.bed_height * 1e3
        ),
    );
    bar.done();
    Ok(())
}

/// Vibrates the chain from its most advanced valid state, writing each missing kept N and a
/// checkpoint on `policy`; a stop request saves a checkpoint.
pub fn vibration(
    chain: &Chain,
    policy: &CheckpointPolicy,
    progress: &Progress,
) -> Result<(), Stop> {
    let _saves_on_stop = crate::interrupt::Checkpointing::enter();
    let hash = chain.vibration_hash();
    let VibrationStart { todo, start, file } = vibration_start(chain, &hash, progress)?;
    let mut world = file.world;
    // Only as far as the last kept N still missing (a state recomputed after damage, say).
    let stage = crate::stage::Vibration {
        cycles: todo.last().copied().unwrap_or(chain.vibration.cycles),
        ..chain.vibration
    };
    let max = stage.cycles;
    say(
        progress,
        chain,
        &format!(
            "vibration: from cycle {} ({}) to {max}",
            start.0,
            start.1.display()
        ),
    );
    let mut cycles = CycleStops::new(
        chain,
        "vibration",
        &todo,
        Chain::vibration_file,
        chain.vibration_checkpoint(),
        &hash,
        policy,
        (start.0, max),
        progress.job(chain.label(), "cycles", max - start.0),
    );
    let stops = cycles.stops();
    let resume = file
        .series
        .into_iter()
        .find(|s| s.group == chain.vibration.name());
    let mut ctx = StageContext::default()
        .resuming(resume)
        .with_messages(|m| say(progress, chain, m))
        .with_stops(stops, |at, w, series| cycles.at(at, w, series));
    match drive(&stage, &mut world, &mut ctx) {
        Ok(_) => {}
        Err(StageError::Interrupted(series)) => {
            drop(ctx);
            let k = stage.cycles_done(&world);
            let m = meta(chain, "vibration_checkpoint", k, 0.0, hash);
            write_checkpoint(&chain.vibration_checkpoint(), &world, &m, &[series.clone()])
                .map_err(ckerr)?;
            let at = series
                .column("cycle")
                .and_then(|c| c.last().copied())
                .unwrap_or(k as f64);
            say(
                progress,
                chain,
                &format!(
                    "vibration: stop requested; checkpoint at cycle {at:.3} in {}",
                    chain.vibration_checkpoint().display()
                ),
            );
            return Err(Stop::Interrupted);
        }
        Err(StageError::Failed(e)) => {
            drop(ctx);
            let k = stage.cycles_done(&world);
            return Err(Stop::Failed(format!(
                "{e} (vibration stopped there, at cycle {k} of {max})"
            )));
        }
        Err(e) => {
            drop(ctx);
            let k = stage.cycles_done(&world);
            return Err(stopped(chain, "vibration", &world, k, e));
        }
    }
    drop(ctx);
    cycles.bar.done();
    remove_checkpoints(&chain.vibration_checkpoint());
    Ok(())
}

/// Where a vibration starts, and what it must write.
struct VibrationStart {
    /// The kept N still missing.
    todo: Vec<u64>,
    /// The cycles of the state it starts from, and its file.
    start: (u64, PathBuf),
    /// That file's contents.
    file: StateFile,
}

/// Where a vibration starts: the most advanced state that reads back whole and is not past the
/// first kept N still missing: a checkpoint (it may lie mid-cycle), a kept N, or the pluviation
/// (states are deterministic, so starting earlier reproduces the later ones bit for bit). A
/// damaged one is set aside and the choice made again without it.
fn vibration_start(chain: &Chain, hash: &str, progress: &Progress) -> Result<VibrationStart, Stop> {
    loop {
        let todo: Vec<u64> = chain
            .cycles
            .iter()
            .copied()
            .filter(|&n| !matches!(probe(&chain.vibration_file(n), hash), FileStatus::Valid(_)))
            .collect();
        let first_missing = todo.first().copied().unwrap_or(u64::MAX);
        let ck = chain.vibration_checkpoint();
        let mut candidates: Vec<(u64, PathBuf)> = Vec::new();
        for p in chain.cycles.iter().map(|&n| chain.vibration_file(n)) {
            if let FileStatus::Valid(m) = probe(&p, hash) {
                if m.cycles <= first_missing {
                    candidates.push((m.cycles, p));
                }
            }
        }
        // Oldest first: on a tie of cycles the newest, pushed last, wins below.
        for p in checkpoints(&ck).into_iter().rev() {
            match probe(&p, hash) {
                FileStatus::Valid(m) if m.cycles < first_missing => candidates.push((m.cycles, p)),
                FileStatus::Corrupt(e) => say(
                    progress,
                    chain,
                    &format!("damaged checkpoint: {e}; {}", set_aside_text(&p)),
                ),
                _ => {}
            }
        }
        // Most cycles first; on a tie the later pushed (the newest checkpoint) first.
        let best = candidates
            .into_iter()
            .enumerate()
            .max_by_key(|(i, (n, _))| (*n, *i))
            .map(|(_, c)| c);
        let Some((n, path)) = best else {
            let file = read_input(&chain.pluviation_file())?;
            let start = (0, chain.pluviation_file());
            return Ok(VibrationStart { todo, start, file });
        };
        match read_state(&path) {
            Ok(file) => {
                let start = (n, path);
                return Ok(VibrationStart { todo, start, file });
            }
            // Chosen again next time round unless it is out of the way.
            Err(e) => match set_aside(&path) {
                Ok(moved) => say(
                    progress,
                    chain,
                    &format!("damaged state: {e}; {moved}; starting from an earlier one"),
                ),
                Err(stuck) => return Err(Stop::Failed(format!("damaged state: {e}; {stuck}"))),
            },
        }
    }
}

/// Pulls the state after `n` cycles into `pull_N<n>.h5`, with its snapshots, continuing from
/// its checkpoint if one is valid; checkpoints on `policy` and after each snapshot, and on a
/// stop request.
pub fn pull(
    chain: &Chain,
    n: u64,
    policy: &CheckpointPolicy,
    progress: &Progress,
) -> Result<(), Stop> {
    let t = Instant::now();
    let hash = chain.pull_hash();
    let ck = chain.pull_checkpoint(n);
    let (file, from) = match read_checkpoint(&ck, &hash, &mut |m| say(progress, chain, m)) {
        Some(file) => {
            let from = format!("checkpoint at u/L = {:.3}", file.meta.extension_ratio);
            (file, from)
        }
        None => (read_input(&chain.vibration_file(n))?, "the start".into()),
    };
    let mut world: World = file.world;
    let resume = file
        .series
        .into_iter()
        .find(|s| s.group == chain.pull.name());
    say(progress, chain, &format!("pull from N = {n}, from {from}"));
    let total = (chain.pull.max_extension_ratio * 1000.0).round() as u64;
    let mut bar = progress.job(chain.label(), "u/L x 1e-3", total);
    let save = |stage: &str, at: f64, w: &World, series: &Series| {
        let m = meta(chain, stage, n, at, hash.clone());
        write_checkpoint(&ck, w, &m, std::slice::from_ref(series)).map_err(ckerr)
    };
    let mut ctx = StageContext::default()
        .resuming(resume)
        .with_messages(|m| say(progress, chain, m))
        .with_stops(Vec::new(), |ratio, w, _| {
            let m = meta(chain, "pull_snapshot", n, ratio, hash.clone());
            write_state(&chain.pull_snapshot_file(n, ratio), w, &m, &[]).map_err(ckerr)
        })
        .with_checkpoints(policy.every_seconds, |at, w, series| {
            save("pull_checkpoint", at, w, series)
        })
        .with_progress(|r, _| {
            bar.set(
                (r * 1000.0).round() as u64,
                &format!("pull from N = {n}: u/L = {r:.3}"),
            )
        });
    let result = drive(&chain.pull, &mut world, &mut ctx);
    // Held until the state is saved: the context's mark ends with it.
    let _saving = crate::interrupt::Checkpointing::enter();
    drop(ctx);
    bar.done();
    let series = match result {
        Ok(series) => series,
        Err(StageError::Interrupted(series)) => {
            let at = series
                .column("extension_ratio")
                .and_then(|c| c.last().copied())
                .unwrap_or(0.0);
            save("pull_checkpoint", at, &world, &series)?;
            say(
                progress,
                chain,
                &format!(
                    "pull from N = {n}: stop requested; checkpoint at u/L = {at:.3} in {}",
                    ck.display()
                ),
            );
            return Err(Stop::Interrupted);
        }
        Err(e) => return Err(stopped(chain, &format!("pull_N{n}"), &world, n, e)),
    };
    let rec = PullRecord::from_series(&series);
    let ratio = rec.extension_ratio.last().copied().unwrap_or(0.0);
    let m = meta(chain, "pull", n, ratio, hash);
    write_state(&chain.pull_file(n), &world, &m, &[series]).map_err(ckerr)?;
    remove_checkpoints(&ck);
    let fmax = crate::analysis::peaks::pull_max_force(&rec.force);
    say(
        progress,
        chain,
        &format!(
            "pull from N = {n} done in {:.1} s: peak force {fmax:.3e} N",
            t.elapsed().as_secs_f64()
        ),
    );
    Ok(())
}
