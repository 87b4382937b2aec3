//! Running and inspecting a pipeline: a small dependency scheduler over the chains' jobs.
//!
//! Before anything runs, every existing output is checked: a file that does not open or is
//! incomplete is renamed `<file>.corrupt` (set aside, not deleted) and one made with another
//! configuration is *stale*; either makes the run stop with a bad-input error, computing nothing.
//! Jobs whose inputs exist run on `jobs` worker threads; a failed job only stops its dependants.

use super::job::{Chain, JobGraph, StageKey};
use super::progress::Progress;
use super::spec::PipelineSpec;
use crate::analysis::tracking::EntanglementTrack;
use crate::checkpoint::{
    CheckpointError, Series, StateMeta, read_meta, read_state, write_diagnostic, write_state,
};
use crate::stage::{PluviationRecord, PullRecord, VibrationRecord};
use crate::{Model, World};
use std::path::{Path, PathBuf};
use std::sync::{Condvar, Mutex};
use std::time::Instant;

/// Why a run stopped.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// Bad input or unusable existing files (exit code 2); nothing was computed.
    #[error("{0}")]
    BadInput(String),
    /// Some jobs failed (exit code 1); the others completed.
    #[error("{0}")]
    Failed(String),
    /// A stop was requested (SIGTERM, SIGINT); checkpoints were saved, rerun to resume (exit
    /// code 3).
    #[error("{0}")]
    Interrupted(String),
}

/// Why one stage did not complete.
#[derive(Debug)]
enum Stop {
    Failed(String),
    Interrupted,
}

impl From<String> for Stop {
    fn from(e: String) -> Self {
        Stop::Failed(e)
    }
}

#[derive(Debug, Clone, PartialEq)]
enum State {
    Pending,
    Running,
    Done,
    Failed(String),
    Skipped,
    Interrupted,
}

/// What a file on disk means for its stage.
#[derive(Debug, Clone, PartialEq)]
pub enum FileStatus {
    /// Absent.
    Missing,
    /// Complete and made with this configuration.
    Valid(StateMeta),
    /// Complete but made with another configuration.
    Stale,
    /// Does not open, incomplete, or another schema version.
    Corrupt(String),
}

fn probe(path: &Path, hash: &str) -> FileStatus {
    if !path.exists() {
        return FileStatus::Missing;
    }
    match read_meta(path) {
        Ok(m) if m.config_hash == hash => FileStatus::Valid(m),
        Ok(_) => FileStatus::Stale,
        Err(e) => FileStatus::Corrupt(e.to_string()),
    }
}

fn ckerr(e: CheckpointError) -> String {
    e.to_string()
}

fn meta(chain: &Chain, stage: &str, cycles: u64, ratio: f64, hash: String) -> StateMeta {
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

fn col(name: &str, units: &str, v: &[f64]) -> (String, String, Vec<f64>) {
    (name.into(), units.into(), v.to_vec())
}

fn pluviation_series(r: &PluviationRecord) -> Series {
    Series {
        group: "pluviation".into(),
        columns: vec![
            col("time", "s", &r.settle.time),
            col("kinetic_per_staple", "J", &r.settle.kinetic_per_staple),
            col("bed_height", "m", &r.settle.bed_height),
            col("final_bed_height", "m", &[r.bed_height]),
            col("packing_fraction", "1", &[r.packing_fraction]),
        ],
    }
}

fn vibration_series(r: &VibrationRecord) -> Series {
    let mut columns = vec![
        col("time", "s", &r.time),
        col("cycle", "1", &r.cycle),
        col("container_z", "m", &r.container_z),
        col("kinetic_per_staple", "J", &r.kinetic_per_staple),
        col("bed_height", "m", &r.bed_height),
        col("top", "m", &r.top),
    ];
    columns.extend(r.entanglement.columns("cycle"));
    Series {
        group: "vibration".into(),
        columns,
    }
}

fn vibration_record(series: &[Series]) -> VibrationRecord {
    let Some(s) = series.iter().find(|s| s.group == "vibration") else {
        return VibrationRecord::default();
    };
    let get = |n: &str| s.column(n).map(|c| c.to_vec()).unwrap_or_default();
    VibrationRecord {
        time: get("time"),
        cycle: get("cycle"),
        container_z: get("container_z"),
        kinetic_per_staple: get("kinetic_per_staple"),
        bed_height: get("bed_height"),
        top: get("top"),
        entanglement: EntanglementTrack::from_columns(
            |n| s.column(n).map(<[f64]>::to_vec),
            "cycle",
        )
        .unwrap_or_default(),
        ..Default::default()
    }
}

fn pull_series(r: &PullRecord) -> Series {
    let mut columns = vec![
        col("time", "s", &r.time),
        col("extension", "m", &r.extension),
        col("extension_ratio", "1", &r.extension_ratio),
        col("force_left", "N", &r.force_left),
        col("force_right", "N", &r.force_right),
        col("force", "N", &r.force),
        col("force_instant", "N", &r.force_instant),
        col("separation", "m", &[r.separation]),
        col("speed", "m/s", &[r.speed]),
        col("max_force_sample", "1", &[r.max_force_sample as f64]),
        col("tension_at_max_force", "N", &r.tension_at_max_force),
    ];
    columns.extend(r.entanglement.columns("extension_ratio"));
    Series {
        group: "pull".into(),
        columns,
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

fn say(progress: &Progress, chain: &Chain, msg: &str) {
    progress.line(&format!("[{}] {msg}", chain.label()));
}

/// Puts `world` on the stage's staple model, saying what the rigid fit changed.
fn switch_model(
    chain: &Chain,
    world: &mut World,
    model: crate::rigid::StapleModel,
    stage: &str,
    progress: &Progress,
) {
    let from = world.staple_model();
    if let Some(r) = world.set_staple_model(model) {
        say(
            progress,
            chain,
            &format!(
                "{stage}: staples made rigid, dt = {:.3e} s (velocity residual rms {:.2e} m/s, max {:.2e} m/s; kinetic energy of deformation dropped {:.2e} J)",
                world.dt, r.velocity_rms, r.velocity_max, r.kinetic_energy_lost
            ),
        );
    } else if from != model {
        say(
            progress,
            chain,
            &format!("{stage}: staples made flexible, dt = {:.3e} s", world.dt),
        );
    }
}

fn run_pluviation(chain: &Chain, progress: &Progress) -> Result<(), Stop> {
    let bar = progress.job(chain.label(), "stage", 1);
    let t = Instant::now();
    let model = Model::new(chain.model, chain.pluviation.staple).map_err(|e| e.to_string())?;
    let mut world = chain.pluviation.build(model).map_err(|e| e.to_string())?;
    say(
        progress,
        chain,
        &format!(
            "pluviation: {} staples, {} spheres",
            world.staples.len(),
            world.particles.len()
        ),
    );
    let rec = match chain.pluviation.settle(&mut world) {
        Ok(r) => r,
        Err(e @ crate::stage::PluviationError::Unstable(_)) => {
            return Err(diagnose(chain, "pluviation", &world, 0, &e.to_string()));
        }
        Err(e) => return Err(Stop::Failed(e.to_string())),
    };
    let m = meta(chain, "pluviation", 0, 0.0, chain.pluviation_hash());
    write_state(
        &chain.pluviation_file(),
        &world,
        &m,
        &[pluviation_series(&rec)],
    )
    .map_err(ckerr)?;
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

fn run_vibration(
    chain: &Chain,
    policy: &super::spec::CheckpointPolicy,
    progress: &Progress,
) -> Result<(), Stop> {
    let _saves_on_stop = crate::interrupt::Checkpointing::enter();
    let hash = chain.vibration_hash();
    let todo: Vec<u64> = chain
        .cycles
        .iter()
        .copied()
        .filter(|&n| probe(&chain.vibration_file(n), &hash) == FileStatus::Missing)
        .collect();
    // Start from the most advanced valid state not past the first missing N: the checkpoint (if
    // before it: it may lie mid-cycle), a kept N, or the pluviation (states are deterministic, so
    // starting earlier reproduces the later ones bit for bit).
    let first_missing = todo.first().copied().unwrap_or(u64::MAX);
    let mut start: (u64, PathBuf) = (0, chain.pluviation_file());
    let candidates: Vec<PathBuf> = chain
        .cycles
        .iter()
        .map(|&n| chain.vibration_file(n))
        .collect();
    for p in candidates {
        if let FileStatus::Valid(m) = probe(&p, &hash) {
            if m.cycles >= start.0 && m.cycles <= first_missing {
                start = (m.cycles, p);
            }
        }
    }
    if let FileStatus::Valid(m) = probe(&chain.vibration_checkpoint(), &hash) {
        if m.cycles >= start.0 && m.cycles < first_missing {
            start = (m.cycles, chain.vibration_checkpoint());
        }
    }
    let file = read_state(&start.1).map_err(ckerr)?;
    let mut world = file.world;
    switch_model(
        chain,
        &mut world,
        chain.vibration.staple_model,
        "vibration",
        progress,
    );
    let mut rec = vibration_record(&file.series);
    let max = chain.vibration.cycles;
    say(
        progress,
        chain,
        &format!(
            "vibration: from cycle {} ({}) to {max}",
            start.0,
            start.1.display()
        ),
    );
    let t = Instant::now();
    let mut last_ck = Instant::now();
    let mut bar = progress.job(chain.label(), "cycles", max - start.0);
    let mut failure: Option<String> = None;
    let stops: Vec<u64> = (start.0..=max).collect();
    let completed = chain
        .vibration
        .run(&mut world, &mut rec, &stops, |k, w, rec| {
            if failure.is_some() {
                return;
            }
            let series = [vibration_series(rec)];
            if todo.contains(&k) {
                let m = meta(chain, "vibration", k, 0.0, hash.clone());
                if let Err(e) = write_state(&chain.vibration_file(k), w, &m, &series) {
                    failure = Some(ckerr(e));
                }
            }
            let due = k > start.0
                && (k % policy.every_cycles == 0
                    || last_ck.elapsed().as_secs_f64() > policy.every_seconds);
            if due && k < max {
                let m = meta(chain, "vibration_checkpoint", k, 0.0, hash.clone());
                if let Err(e) = write_state(&chain.vibration_checkpoint(), w, &m, &series) {
                    failure = Some(ckerr(e));
                }
                last_ck = Instant::now();
            }
            let eta = if k > start.0 {
                t.elapsed().as_secs_f64() / (k - start.0) as f64 * (max - k) as f64
            } else {
                f64::NAN
            };
            bar.set(
                k - start.0,
                &format!("vibration: cycle {k}/{max}, ETA {eta:.0} s"),
            );
        });
    if let Some(e) = failure {
        return Err(Stop::Failed(e));
    }
    let completed = match completed {
        Ok(c) => c,
        Err(f) => {
            let k = chain.vibration.cycles_done(&world);
            return Err(diagnose(
                chain,
                "vibration",
                &world,
                k,
                &format!("vibration: {f}"),
            ));
        }
    };
    if !completed {
        let k = chain.vibration.cycles_done(&world);
        let m = meta(chain, "vibration_checkpoint", k, 0.0, hash);
        write_state(
            &chain.vibration_checkpoint(),
            &world,
            &m,
            &[vibration_series(&rec)],
        )
        .map_err(ckerr)?;
        say(
            progress,
            chain,
            &format!(
                "vibration: stop requested; checkpoint at cycle {:.3} in {}",
                rec.cycle.last().copied().unwrap_or(k as f64),
                chain.vibration_checkpoint().display()
            ),
        );
        return Err(Stop::Interrupted);
    }
    bar.done();
    let _ = std::fs::remove_file(chain.vibration_checkpoint());
    Ok(())
}

fn run_pull(chain: &Chain, n: u64, progress: &Progress) -> Result<(), Stop> {
    let t = Instant::now();
    let file = read_state(&chain.vibration_file(n)).map_err(ckerr)?;
    let mut world: World = file.world;
    switch_model(chain, &mut world, chain.pull.staple_model, "pull", progress);
    let hash = chain.pull_hash();
    let mut failure: Option<String> = None;
    say(progress, chain, &format!("pull from N = {n}"));
    let total = (chain.pull.max_extension_ratio * 1000.0).round() as u64;
    let mut bar = progress.job(chain.label(), "u/L x 1e-3", total);
    let rec = chain.pull.run_with_progress(
        &mut world,
        |ratio, w| {
            let m = meta(chain, "pull_snapshot", n, ratio, hash.clone());
            if let Err(e) = write_state(&chain.pull_snapshot_file(n, ratio), w, &m, &[]) {
                failure.get_or_insert(ckerr(e));
            }
        },
        |r| {
            bar.set(
                (r * 1000.0).round() as u64,
                &format!("pull from N = {n}: u/L = {r:.3}"),
            )
        },
    );
    bar.done();
    if let Some(e) = failure {
        return Err(Stop::Failed(e));
    }
    if let Some(f) = &rec.failure {
        let stage = format!("pull_N{n}");
        return Err(diagnose(
            chain,
            &stage,
            &world,
            n,
            &format!("pull from N = {n}: {f}"),
        ));
    }
    let ratio = rec.extension_ratio.last().copied().unwrap_or(0.0);
    let m = meta(chain, "pull", n, ratio, hash);
    write_state(&chain.pull_file(n), &world, &m, &[pull_series(&rec)]).map_err(ckerr)?;
    let fmax = rec.force.iter().cloned().fold(0.0, f64::max);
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

/// Every output of a chain with the hash it must carry.
fn outputs(chain: &Chain) -> Vec<(PathBuf, String)> {
    let mut v = vec![(chain.pluviation_file(), chain.pluviation_hash())];
    for &n in &chain.cycles {
        v.push((chain.vibration_file(n), chain.vibration_hash()));
        v.push((chain.pull_file(n), chain.pull_hash()));
    }
    v.push((chain.vibration_checkpoint(), chain.vibration_hash()));
    v
}

/// Checks existing files; sets corrupt ones aside. Returns the problems found.
fn preflight(chains: &[Chain]) -> Vec<String> {
    let mut problems = Vec::new();
    for c in chains {
        for (path, hash) in outputs(c) {
            match probe(&path, &hash) {
                FileStatus::Stale => problems.push(format!(
                    "{}: stale (made with another configuration); move it away or choose another --out",
                    path.display()
                )),
                FileStatus::Corrupt(why) => {
                    let aside = path.with_extension("h5.corrupt");
                    let moved = std::fs::rename(&path, &aside).is_ok();
                    problems.push(format!(
                        "{why}{}",
                        if moved { format!(" — set aside as {}; rerun to recompute it", aside.display()) } else { String::new() }
                    ));
                }
                _ => {}
            }
        }
    }
    problems
}

/// Every job id of a pipeline, chain by chain in grid order, stages in run order.
pub fn job_ids(spec: &PipelineSpec) -> Vec<String> {
    let g = JobGraph::new(spec, Path::new(""));
    (0..g.jobs.len()).map(|j| g.id(j)).collect()
}

/// Whether every output of job `j` is valid (a pluviation also counts as done once its
/// vibration is: the vibration states are what later stages need).
fn is_done(g: &JobGraph, j: usize) -> bool {
    let valid = |k: usize| {
        g.outputs(k)
            .iter()
            .all(|(p, h)| matches!(probe(p, h), FileStatus::Valid(_)))
    };
    valid(j)
        || (g.jobs[j].stage == StageKey::Pluviation
            && g.jobs
                .iter()
                .position(|k| k.chain == g.jobs[j].chain && k.stage == StageKey::Vibration)
                .is_some_and(valid))
}

/// The state of every job of `g`: done where its outputs are valid, else pending.
fn job_states(g: &JobGraph) -> Vec<State> {
    (0..g.jobs.len())
        .map(|j| {
            if is_done(g, j) {
                State::Done
            } else {
                State::Pending
            }
        })
        .collect()
}

fn create_dirs(chains: &[Chain]) -> Result<(), RunError> {
    for c in chains {
        std::fs::create_dir_all(&c.dir)
            .map_err(|e| RunError::Failed(format!("{}: {e}", c.dir.display())))?;
    }
    Ok(())
}

fn run_stage(
    c: &Chain,
    stage: StageKey,
    spec: &PipelineSpec,
    progress: &Progress,
) -> Result<(), Stop> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| match stage {
        StageKey::Pluviation => run_pluviation(c, progress),
        StageKey::Vibration => run_vibration(c, &spec.checkpoint, progress),
        StageKey::Pull { cycles } => run_pull(c, cycles, progress),
    }))
    .unwrap_or_else(|_| {
        Err(Stop::Failed(
            "internal error (panic); see the message above".into(),
        ))
    })
}

/// Runs (or resumes) everything; returns the number of jobs executed.
pub fn run(spec: &PipelineSpec, out: &Path, jobs: usize) -> Result<usize, RunError> {
    std::fs::create_dir_all(out)
        .map_err(|e| RunError::BadInput(format!("{}: cannot create: {e}", out.display())))?;
    let graph = JobGraph::new(spec, out);
    let problems = preflight(&graph.chains);
    if !problems.is_empty() {
        return Err(RunError::BadInput(problems.join("\n")));
    }
    create_dirs(&graph.chains)?;
    let states = job_states(&graph);
    let pending = states.iter().filter(|s| **s == State::Pending).count();
    if pending == 0 {
        println!(
            "nothing to do: all {} stages of `{}` are up to date in {}",
            states.len(),
            spec.name,
            out.display()
        );
        return Ok(0);
    }
    println!(
        "{pending} of {} stages to run on {} worker(s)",
        states.len(),
        jobs.max(1)
    );
    let progress = Progress::new(pending);
    let sched = Mutex::new(states);
    let cv = Condvar::new();
    std::thread::scope(|s| {
        for _ in 0..jobs.max(1) {
            s.spawn(|| worker(&sched, &cv, &graph, spec, &progress));
        }
    });
    progress.finish();
    let states = sched
        .into_inner()
        .expect("no worker panicked holding the lock");
    let failed: Vec<String> = states
        .iter()
        .enumerate()
        .filter_map(|(j, s)| match s {
            State::Failed(e) => Some(format!("{}: {e}", graph.id(j))),
            State::Skipped => Some(format!("{}: skipped (an input failed)", graph.id(j))),
            _ => None,
        })
        .collect();
    if !failed.is_empty() {
        Err(RunError::Failed(failed.join("\n")))
    } else if crate::interrupt::requested() {
        Err(RunError::Interrupted(interrupted_message(out)))
    } else {
        Ok(pending)
    }
}

fn interrupted_message(out: &Path) -> String {
    format!(
        "stopped on request; completed stages and vibration checkpoints are saved in {}; run the same command again to resume",
        out.display()
    )
}

/// Runs the one job `id` (see [`job_ids`]) if its inputs are complete: what a SLURM array task
/// does. Returns 1, or 0 if its output is already valid.
pub fn run_only(spec: &PipelineSpec, out: &Path, id: &str) -> Result<usize, RunError> {
    let graph = JobGraph::new(spec, out);
    let Some(j) = graph.find(id) else {
        let n = graph.jobs.len();
        return Err(RunError::BadInput(format!(
            "--only {id}: no such job in pipeline `{}`; its {n} jobs are {} … {} (list them all with `tangle jobs PIPELINE`)",
            spec.name,
            graph.id(0),
            graph.id(n - 1),
        )));
    };
    let chain = &graph.chains[graph.jobs[j].chain];
    std::fs::create_dir_all(out)
        .map_err(|e| RunError::BadInput(format!("{}: cannot create: {e}", out.display())))?;
    let problems = preflight(std::slice::from_ref(chain));
    if !problems.is_empty() {
        return Err(RunError::BadInput(problems.join("\n")));
    }
    create_dirs(std::slice::from_ref(chain))?;
    // Probe after the preflight: it may have set a corrupt file aside.
    if is_done(&graph, j) {
        println!("nothing to do: {id} is up to date in {}", out.display());
        return Ok(0);
    }
    if let Some(&d) = graph.jobs[j].deps.iter().find(|&&d| !is_done(&graph, d)) {
        return Err(RunError::Failed(format!(
            "{id}: its input {} has not completed; run that job first",
            graph.id(d)
        )));
    }
    let progress = Progress::new(1);
    let result = run_stage(chain, graph.jobs[j].stage, spec, &progress);
    progress.stage_done();
    progress.finish();
    match result {
        Ok(()) => Ok(1),
        Err(Stop::Failed(e)) => Err(RunError::Failed(format!("{id}: {e}"))),
        Err(Stop::Interrupted) => Err(RunError::Interrupted(interrupted_message(out))),
    }
}

fn worker(
    sched: &Mutex<Vec<State>>,
    cv: &Condvar,
    graph: &JobGraph,
    spec: &PipelineSpec,
    progress: &Progress,
) {
    let deps = |k: usize| graph.jobs[k].deps.iter().copied();
    loop {
        let k = {
            let mut states = sched.lock().expect("lock");
            loop {
                let mut changed = true;
                while changed {
                    changed = false;
                    for k in 0..states.len() {
                        if states[k] == State::Pending
                            && deps(k)
                                .any(|d| matches!(states[d], State::Failed(_) | State::Skipped))
                        {
                            states[k] = State::Skipped;
                            changed = true;
                        }
                    }
                }
                // Once a stop is requested nothing new starts; running jobs save and return.
                let next = (0..states.len()).find(|&k| {
                    states[k] == State::Pending && deps(k).all(|d| states[d] == State::Done)
                });
                if let Some(k) = next.filter(|_| !crate::interrupt::requested()) {
                    states[k] = State::Running;
                    break k;
                }
                let waiting = |s: &State| {
                    *s == State::Running || (*s == State::Pending && !crate::interrupt::requested())
                };
                if !states.iter().any(waiting) {
                    cv.notify_all();
                    return;
                }
                states = cv.wait(states).expect("lock");
            }
        };
        let c = &graph.chains[graph.jobs[k].chain];
        let result = run_stage(c, graph.jobs[k].stage, spec, progress);
        progress.stage_done();
        let mut states = sched.lock().expect("lock");
        states[k] = match result {
            Ok(()) => State::Done,
            Err(Stop::Interrupted) => State::Interrupted,
            Err(Stop::Failed(e)) => {
                eprintln!("[{}] failed: {e}", graph.id(k));
                State::Failed(e)
            }
        };
        cv.notify_all();
    }
}

/// One line per stage: done, partial (with progress), pending, stale or corrupt.
pub fn status(spec: &PipelineSpec, out: &Path) -> Vec<String> {
    let word = |s: &FileStatus| match s {
        FileStatus::Missing => "pending".to_string(),
        FileStatus::Valid(_) => "done".to_string(),
        FileStatus::Stale => "stale (config changed)".to_string(),
        FileStatus::Corrupt(e) => format!("corrupt ({e})"),
    };
    let mut lines = Vec::new();
    for c in Chain::expand(spec, out) {
        lines.push(format!(
            "{}: pluviation {}",
            c.label(),
            word(&probe(&c.pluviation_file(), &c.pluviation_hash()))
        ));
        let vh = c.vibration_hash();
        let mut vib = Vec::new();
        for &n in &c.cycles {
            vib.push(format!("N={n} {}", word(&probe(&c.vibration_file(n), &vh))));
        }
        if let FileStatus::Valid(m) = probe(&c.vibration_checkpoint(), &vh) {
            vib.push(format!(
                "partial: checkpoint at cycle {}/{}",
                m.cycles, c.vibration.cycles
            ));
        }
        lines.push(format!("{}: vibration {}", c.label(), vib.join(", ")));
        for &n in &c.cycles {
            lines.push(format!(
                "{}: pull N={n} {}",
                c.label(),
                word(&probe(&c.pull_file(n), &c.pull_hash()))
            ));
        }
    }
    lines
}
