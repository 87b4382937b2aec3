//! Running and inspecting a pipeline: a small dependency scheduler over the chains' jobs.
//!
//! Before anything runs, every existing output is checked: a damaged file (does not open, is
//! incomplete, fails a checksum, has another schema) is renamed `<file>.corrupt` (set aside, not
//! deleted) and its stage runs again; one made with another configuration is *stale* and stops
//! the run with a bad-input error, computing nothing (only the user can say which is wanted).
//! Jobs whose inputs exist run on `jobs` worker threads; a failed job only stops its dependants;
//! a job that finds its input damaged sets it aside and waits for its producer to run again.

use super::execute::{self, Stop};
use super::files::{FileStatus, Preflight, newest_checkpoint, preflight, probe};
use super::job::{Chain, JobGraph, StageKey};
use super::lock::Lock;
use super::progress::Progress;
use super::spec::PipelineSpec;
use crate::checkpoint::read_state;
use std::path::Path;
use std::sync::{Condvar, Mutex};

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
    /// `--only JOB` cannot start yet: its input has not completed, or another tangle holds the
    /// job (exit code 4, [`EXIT_NOT_READY`]); nothing was computed, try again later.
    #[error("{0}")]
    NotReady(String),
}

/// Exit code of `tangle run --only JOB` when the job cannot start yet ([`RunError::NotReady`]):
/// a queue of jobs (`tools/job_queue.sh`) tries it again later without counting a failure.
pub const EXIT_NOT_READY: i32 = 4;

#[derive(Debug, Clone, PartialEq)]
enum State {
    Pending,
    Running,
    Done,
    Failed(String),
    Skipped,
    Interrupted,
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

/// Whether job `j` may start before its input job has completed: a pull needs only the
/// vibration state at its N, which a vibration still on its way to a larger N has already
/// written (a stored state is final: written whole, then renamed into place).
fn input_stored(g: &JobGraph, j: usize) -> bool {
    let c = &g.chains[g.jobs[j].chain];
    let cycles = match (g.jobs[j].stage, &c.unconfined) {
        (StageKey::Pull { cycles }, _) => cycles,
        (StageKey::Unconfined, Some(u)) => u.from_cycles,
        _ => return false,
    };
    matches!(
        probe(&c.vibration_file(cycles), &c.vibration_hash()),
        FileStatus::Valid(_)
    )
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

/// Appends one attempt of a job to its chain's `clock.csv` (`stage,outcome,wall_s,finished_unix_s`):
/// the wall time a run cost, summed over a job's attempts, survives the run's log. A clock that
/// cannot be written costs the run nothing but a line.
fn clock(c: &Chain, stage: StageKey, outcome: &str, wall_s: f64) {
    use std::io::Write as _;
    let path = c.dir.join("clock.csv");
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let line = format!("{},{outcome},{wall_s:.1},{now}\n", stage.name());
    let header = !path.exists();
    let written = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&path)
        .and_then(|mut f| {
            if header {
                f.write_all(b"stage,outcome,wall_s,finished_unix_s\n")?;
            }
            f.write_all(line.as_bytes())
        });
    if let Err(e) = written {
        eprintln!(
            "{}: the job clock could not be written: {e}",
            path.display()
        );
    }
}

fn run_stage(
    c: &Chain,
    stage: StageKey,
    spec: &PipelineSpec,
    progress: &Progress,
) -> Result<(), Stop> {
    let t = std::time::Instant::now();
    let result = run_stage_unclocked(c, stage, spec, progress);
    let outcome = match &result {
        Ok(()) => "done",
        Err(Stop::Interrupted) => "interrupted",
        Err(_) => "failed",
    };
    clock(c, stage, outcome, t.elapsed().as_secs_f64());
    result
}

fn run_stage_unclocked(
    c: &Chain,
    stage: StageKey,
    spec: &PipelineSpec,
    progress: &Progress,
) -> Result<(), Stop> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| match stage {
        StageKey::Pluviation => execute::pluviation(c, &spec.checkpoint, progress),
        StageKey::Vibration => execute::vibration(c, &spec.checkpoint, progress),
        StageKey::Pull { cycles } => execute::pull(c, cycles, &spec.checkpoint, progress),
        StageKey::Unconfined => super::unconfined::unconfined(c, &spec.checkpoint, progress),
    }))
    .unwrap_or_else(|_| {
        Err(Stop::Failed(
            "internal error (panic); see the message above".into(),
        ))
    })
}

/// Runs (or resumes) everything; returns the number of jobs executed.
pub fn run(spec: &PipelineSpec, out: &Path, jobs: usize) -> Result<usize, RunError> {
    run_measured(spec, out, jobs, &std::collections::BTreeSet::new())
}

/// Runs (or resumes) everything but the jobs in `measured` (ids `<chain>/<stage>`) whose states
/// no other job needs ([`super::measured::without_measured`]); returns the number of jobs
/// executed.
pub fn run_measured(
    spec: &PipelineSpec,
    out: &Path,
    jobs: usize,
    measured: &std::collections::BTreeSet<String>,
) -> Result<usize, RunError> {
    std::fs::create_dir_all(out)
        .map_err(|e| RunError::BadInput(format!("{}: cannot create: {e}", out.display())))?;
    let _lock = Lock::acquire(&folder_lock(out), &mut |m| println!("{m}"))
        .map_err(|e| RunError::BadInput(e.to_string()))?;
    let (graph, left_out) = super::measured::without_measured(JobGraph::new(spec, out), measured);
    if left_out > 0 {
        println!("{left_out} stages measured already (digests), left out");
    }
    for j in 0..graph.jobs.len() {
        let path = job_lock(&graph, j);
        if let Some(holder) = Lock::live_holder(&path) {
            return Err(RunError::BadInput(format!(
                "{} is held by {holder}: a task of this folder's sweep is running that job; wait for the sweep or choose another --out",
                path.display()
            )));
        }
    }
    checked(preflight(&graph.chains))?;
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
    let sched = Mutex::new((states, Rerun::default()));
    let cv = Condvar::new();
    std::thread::scope(|s| {
        for _ in 0..jobs.max(1) {
            s.spawn(|| worker(&sched, &cv, &graph, spec, &progress));
        }
    });
    progress.finish();
    let (states, rerun) = sched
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
        Ok(rerun.completed)
    }
}

/// Says which damaged files were set aside; stale ones stop the run.
fn checked(found: Preflight) -> Result<(), RunError> {
    for line in &found.set_aside {
        eprintln!("{line}");
    }
    if found.problems.is_empty() {
        Ok(())
    } else {
        Err(RunError::BadInput(found.problems.join("\n")))
    }
}

/// The lock of a whole run on `out`.
fn folder_lock(out: &Path) -> std::path::PathBuf {
    out.join("tangle.lock")
}

/// The lock of job `j` alone (what a SLURM task takes): `<chain>/<stage>.lock`.
fn job_lock(graph: &JobGraph, j: usize) -> std::path::PathBuf {
    let job = &graph.jobs[j];
    graph.chains[job.chain]
        .dir
        .join(format!("{}.lock", job.stage.name()))
}

fn interrupted_message(out: &Path) -> String {
    format!(
        "stopped on request; completed stages and checkpoints are saved in {}; run the same command again to resume",
        out.display()
    )
}

/// Runs the one job `id` (see [`job_ids`]) if its inputs are complete: what a SLURM array task
/// does. Returns 1, or 0 if its output is already valid.
pub fn run_only(spec: &PipelineSpec, out: &Path, id: &str) -> Result<usize, RunError> {
    run_only_in(JobGraph::new(spec, out), spec, out, id)
}

/// [`run_only`] on `graph` (the whole pipeline's, or one less the jobs measured elsewhere).
pub(super) fn run_only_in(
    graph: JobGraph,
    spec: &PipelineSpec,
    out: &Path,
    id: &str,
) -> Result<usize, RunError> {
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
    create_dirs(std::slice::from_ref(chain))?;
    // The job's lock first, then the folder's check: a whole run starting in between sees it.
    let _lock =
        Lock::acquire(&job_lock(&graph, j), &mut |m| println!("{m}")).map_err(|e| match e {
            super::lock::LockError::Held { .. } => RunError::NotReady(e.to_string()),
            _ => RunError::BadInput(e.to_string()),
        })?;
    if let Some(holder) = Lock::live_holder(&folder_lock(out)) {
        return Err(RunError::BadInput(format!(
            "{} is held by {holder}: a whole run is writing this folder; wait for it or choose another --out",
            folder_lock(out).display()
        )));
    }
    checked(preflight(std::slice::from_ref(chain)))?;
    // Probe after the preflight: it may have set a corrupt file aside.
    if is_done(&graph, j) {
        println!("nothing to do: {id} is up to date in {}", out.display());
        return Ok(0);
    }
    if !input_stored(&graph, j)
        && let Some(&d) = graph.jobs[j].deps.iter().find(|&&d| !is_done(&graph, d))
    {
        return Err(RunError::NotReady(format!(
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
        Err(Stop::DamagedInput(e)) => {
            let producer = graph.jobs[j].deps.first().map(|&d| graph.id(d));
            Err(RunError::Failed(format!(
                "{id}: {e}; run {} again, then this job",
                producer.unwrap_or_else(|| "its input's job".into())
            )))
        }
    }
}

/// The order in which ready jobs start: the pluviations (minutes, they unlock the rest); the
/// pulls at the smallest N (a pull waits for its chain's whole vibration, so these start as
/// each vibration ends); the vibrations; the pulls at the largest N; the unconfined
/// vibrations; the other pulls ascending in N. Ties go seed by seed, every angle of a seed
/// before the next seed. So a grid stopped early, or run a few hours at a time on machines
/// that do not keep its states (`tangle run --digests`), holds whole comparisons — both angles
/// of a seed at N = 0, then at the largest N — rather than every pull of its first chain. The
/// states do not depend on it.
fn priority(graph: &JobGraph, k: usize) -> (usize, u64, usize) {
    let job = &graph.jobs[k];
    let c = &graph.chains[job.chain];
    let tier = match job.stage {
        StageKey::Pluviation => 0,
        StageKey::Vibration => 2,
        StageKey::Unconfined => 4,
        StageKey::Pull { cycles } => {
            let ns = &c.cycles;
            if Some(&cycles) == ns.first() {
                1
            } else if Some(&cycles) == ns.last() {
                3
            } else {
                5 + ns.iter().position(|&n| n == cycles).unwrap_or(0)
            }
        }
    };
    (tier, c.seed, job.chain)
}

/// Jobs run again because an input was damaged.
#[derive(Debug, Default)]
struct Rerun {
    /// Jobs that found a damaged input (once each: a second time fails them, since something
    /// keeps destroying files).
    found_damage: Vec<usize>,
    /// Producers that were running when a dependant found their output damaged: they run once
    /// more after they finish (the run in progress may have chosen its work before the damage).
    after_finish: Vec<usize>,
    /// Jobs that completed.
    completed: usize,
}

fn worker(
    sched: &Mutex<(Vec<State>, Rerun)>,
    cv: &Condvar,
    graph: &JobGraph,
    spec: &PipelineSpec,
    progress: &Progress,
) {
    let deps = |k: usize| graph.jobs[k].deps.iter().copied();
    loop {
        let k = {
            let mut guard = sched.lock().expect("lock");
            loop {
                let states = &mut guard.0;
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
                let next = (0..states.len())
                    .filter(|&k| {
                        states[k] == State::Pending && deps(k).all(|d| states[d] == State::Done)
                    })
                    .min_by_key(|&k| priority(graph, k));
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
                guard = cv.wait(guard).expect("lock");
            }
        };
        let c = &graph.chains[graph.jobs[k].chain];
        let result = run_stage(c, graph.jobs[k].stage, spec, progress);
        progress.stage_done();
        let mut guard = sched.lock().expect("lock");
        let (states, rerun) = &mut *guard;
        states[k] = match result {
            Ok(()) if rerun.after_finish.contains(&k) => {
                rerun.completed += 1;
                rerun.after_finish.retain(|&j| j != k);
                progress.add_stage();
                State::Pending
            }
            Ok(()) => {
                rerun.completed += 1;
                State::Done
            }
            Err(Stop::Interrupted) => State::Interrupted,
            Err(Stop::Failed(e)) => {
                eprintln!("[{}] failed: {e}", graph.id(k));
                State::Failed(e)
            }
            Err(Stop::DamagedInput(e)) if !rerun.found_damage.contains(&k) => {
                rerun.found_damage.push(k);
                eprintln!("[{}] {e}; its input's stage runs again", graph.id(k));
                progress.add_stage();
                for d in deps(k) {
                    match states[d] {
                        State::Done => {
                            states[d] = State::Pending;
                            progress.add_stage();
                        }
                        State::Running if !rerun.after_finish.contains(&d) => {
                            rerun.after_finish.push(d)
                        }
                        _ => {}
                    }
                }
                State::Pending
            }
            Err(Stop::DamagedInput(e)) => {
                eprintln!("[{}] failed: {e} (again)", graph.id(k));
                State::Failed(e)
            }
        };
        cv.notify_all();
    }
}

/// One line per stage: done, partial (with progress), pending, stale or corrupt.
pub fn status(spec: &PipelineSpec, out: &Path) -> Vec<String> {
    // A checkpoint, or the one before it (all a kill between their two renames leaves).
    let checkpoint = |ck: std::path::PathBuf, hash: &str| newest_checkpoint(&ck, hash);
    let word = |s: &FileStatus| match s {
        FileStatus::Missing => "pending".to_string(),
        FileStatus::Valid(_) => "done".to_string(),
        FileStatus::Stale => "stale (config changed)".to_string(),
        FileStatus::Corrupt(e) => format!("corrupt ({e})"),
    };
    let mut lines = Vec::new();
    for c in Chain::expand(spec, out) {
        let mut pluviation = word(&probe(&c.pluviation_file(), &c.pluviation_hash()));
        let done = matches!(
            probe(&c.pluviation_file(), &c.pluviation_hash()),
            FileStatus::Valid(_)
        );
        if let (false, Some((ck, _))) = (
            done,
            checkpoint(c.pluviation_checkpoint(), &c.pluviation_hash()),
        ) {
            let t = read_state(&ck).map_or(f64::NAN, |s| s.world.time);
            pluviation = format!("partial: checkpoint at t = {t:.4} s");
        }
        lines.push(format!("{}: pluviation {pluviation}", c.label()));
        let vh = c.vibration_hash();
        let mut vib = Vec::new();
        for &n in &c.cycles {
            vib.push(format!("N={n} {}", word(&probe(&c.vibration_file(n), &vh))));
        }
        if let Some((_, m)) = checkpoint(c.vibration_checkpoint(), &vh) {
            vib.push(format!(
                "partial: checkpoint at cycle {}/{}",
                m.cycles, c.vibration.cycles
            ));
        }
        lines.push(format!("{}: vibration {}", c.label(), vib.join(", ")));
        for &n in &c.cycles {
            let mut pull = word(&probe(&c.pull_file(n), &c.pull_hash()));
            let done = matches!(probe(&c.pull_file(n), &c.pull_hash()), FileStatus::Valid(_));
            if let (false, Some((_, m))) = (done, checkpoint(c.pull_checkpoint(n), &c.pull_hash()))
            {
                pull = format!(
                    "partial: checkpoint at u/L = {:.3}/{}",
                    m.extension_ratio, c.pull.max_extension_ratio
                );
            }
            lines.push(format!("{}: pull N={n} {pull}", c.label()));
        }
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ready_jobs_start_breadth_first() {
        let mut spec = PipelineSpec::parse(
            "[grid]\ntheta_deg = [20.0, 90.0]\ncycles = [0, 2, 5, 9]\nseeds = [1, 2]\n",
        )
        .unwrap();
        spec.normalise().unwrap();
        let g = JobGraph::new(&spec, Path::new("out"));
        let mut order: Vec<usize> = (0..g.jobs.len()).collect();
        order.sort_by_key(|&k| priority(&g, k));
        let ids: Vec<String> = order.iter().map(|&k| g.id(k)).collect();
        let expected = [
            "theta020.0_seed1/pluviation",
            "theta090.0_seed1/pluviation",
            "theta020.0_seed2/pluviation",
            "theta090.0_seed2/pluviation",
            "theta020.0_seed1/pull_N0",
            "theta090.0_seed1/pull_N0",
            "theta020.0_seed2/pull_N0",
            "theta090.0_seed2/pull_N0",
            "theta020.0_seed1/vibration",
            "theta090.0_seed1/vibration",
            "theta020.0_seed2/vibration",
            "theta090.0_seed2/vibration",
            "theta020.0_seed1/pull_N9",
            "theta090.0_seed1/pull_N9",
            "theta020.0_seed2/pull_N9",
            "theta090.0_seed2/pull_N9",
            "theta020.0_seed1/pull_N2",
            "theta090.0_seed1/pull_N2",
            "theta020.0_seed2/pull_N2",
            "theta090.0_seed2/pull_N2",
            "theta020.0_seed1/pull_N5",
            "theta090.0_seed1/pull_N5",
            "theta020.0_seed2/pull_N5",
            "theta090.0_seed2/pull_N5",
        ];
        assert_eq!(ids, expected);
    }
}
