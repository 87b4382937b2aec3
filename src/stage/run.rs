//! The one shape of a stage: [`Stage::run`] advances a world through the stage and returns its
//! record as a series; a [`StageContext`] carries what the caller wants on the way (the stop
//! points at which to hand the state out, progress, messages, the record of an interrupted run
//! to resume) and the stop request. The pipeline, `tangle scene` and the studies all run stages
//! through [`drive`].

use super::record::Series;
use crate::World;
use crate::rigid::StapleModel;

/// Why a stage did not complete.
#[derive(Debug, thiserror::Error)]
pub enum StageError {
    /// The engine's watch stopped the run; the world holds the failing state (for diagnosis).
    #[error("{0}")]
    Unstable(Box<crate::watch::Failure>),
    /// A stop was requested ([`crate::interrupt`]); the world and the record so far (here) are
    /// consistent and resumable.
    #[error("stop requested")]
    Interrupted(Series),
    /// Anything else: a bed that did not settle, an output that could not be written.
    #[error("{0}")]
    Failed(String),
}

/// Handed the state at a stop point: (where, in the stage's progress unit; the world; the
/// record so far, for stages that store it with the state).
pub type OnStop<'a> = dyn FnMut(f64, &World, Option<&Series>) -> Result<(), String> + 'a;

/// What a caller wants from a stage on the way, and how to reach it.
pub struct StageContext<'a> {
    /// Where to hand the state out, in the stage's progress unit (vibration: cycles; pull:
    /// u/L).
    pub stops: Vec<f64>,
    /// The record of an interrupted run of this stage that the world continues.
    pub resume: Option<Series>,
    on_stop: Box<OnStop<'a>>,
    on_progress: Box<dyn FnMut(f64, f64) + 'a>,
    say: Box<dyn FnMut(&str) + 'a>,
    stop_error: Option<String>,
    checkpoints: Option<Checkpoints<'a>>,
}

/// Where and how often a stage that can continue mid-way saves itself.
struct Checkpoints<'a> {
    every: std::time::Duration,
    last: std::time::Instant,
    save: Box<OnCheckpoint<'a>>,
    /// Held from the first resumable point on: a stop request then waits for the checkpoint.
    guard: Option<crate::interrupt::Checkpointing>,
}

/// Saves a resumable state: (where, in the stage's progress unit; the world; the record so far).
pub type OnCheckpoint<'a> = dyn FnMut(f64, &World, &Series) -> Result<(), String> + 'a;

impl Default for StageContext<'_> {
    fn default() -> Self {
        Self {
            stops: Vec::new(),
            resume: None,
            on_stop: Box::new(|_, _, _| Ok(())),
            on_progress: Box::new(|_, _| {}),
            say: Box::new(|_| {}),
            stop_error: None,
            checkpoints: None,
        }
    }
}

impl<'a> StageContext<'a> {
    /// Hands the state out at `stops` to `f`; an error from `f` fails the stage.
    pub fn with_stops(
        mut self,
        stops: Vec<f64>,
        f: impl FnMut(f64, &World, Option<&Series>) -> Result<(), String> + 'a,
    ) -> Self {
        self.stops = stops;
        self.on_stop = Box::new(f);
        self
    }

    /// Reports progress as (done, total) in the stage's progress unit.
    pub fn with_progress(mut self, f: impl FnMut(f64, f64) + 'a) -> Self {
        self.on_progress = Box::new(f);
        self
    }

    /// Sends the stage's messages (one line each) to `f`.
    pub fn with_messages(mut self, f: impl FnMut(&str) + 'a) -> Self {
        self.say = Box::new(f);
        self
    }

    /// Lets a stage that can continue mid-way save itself through `f` at its resumable points
    /// when `every_seconds` of wall time have passed since the last save (or since the start).
    pub fn with_checkpoints(
        mut self,
        every_seconds: f64,
        f: impl FnMut(f64, &World, &Series) -> Result<(), String> + 'a,
    ) -> Self {
        self.checkpoints = Some(Checkpoints {
            every: std::time::Duration::try_from_secs_f64(every_seconds.max(0.0))
                .unwrap_or(std::time::Duration::MAX),
            last: std::time::Instant::now(),
            save: Box::new(f),
            guard: None,
        });
        self
    }

    /// Marks that the stage has reached a point it can be saved at and continued from: from
    /// now on a stop request waits for its checkpoint instead of ending the process.
    pub fn resumable(&mut self) {
        if let Some(c) = &mut self.checkpoints {
            c.guard
                .get_or_insert_with(crate::interrupt::Checkpointing::enter);
        }
    }

    /// Whether the checkpoint policy asks for a save now (never without checkpoints).
    pub fn checkpoint_due(&self) -> bool {
        self.checkpoints
            .as_ref()
            .is_some_and(|c| c.last.elapsed() >= c.every)
    }

    /// Saves a resumable state (a no-op without checkpoints); a failed save fails the stage.
    pub fn checkpoint(&mut self, at: f64, world: &World, record: &Series) {
        let Some(c) = &mut self.checkpoints else {
            return;
        };
        if self.stop_error.is_none() {
            if let Err(e) = (c.save)(at, world, record) {
                self.stop_error = Some(e);
            }
        }
        c.last = std::time::Instant::now();
    }

    /// Continues the interrupted run whose record is `series`.
    pub fn resuming(mut self, series: Option<Series>) -> Self {
        self.resume = series;
        self
    }

    /// Whether a stop was requested; a stage checks it where it can stop resumably.
    pub fn stop_requested(&self) -> bool {
        crate::interrupt::requested()
    }

    /// Whether `at` is one of the stop points.
    pub fn is_stop(&self, at: f64) -> bool {
        self.stops
            .iter()
            .any(|&s| (s - at).abs() <= 1e-9 * s.abs().max(1.0))
    }

    /// Hands the state out at `at`; the first error is kept and later stops are skipped.
    pub fn stop(&mut self, at: f64, world: &World, record: Option<&Series>) {
        if self.stop_error.is_none() {
            if let Err(e) = (self.on_stop)(at, world, record) {
                self.stop_error = Some(e);
            }
        }
    }

    /// Whether a hand-out or a checkpoint has failed (the stage then fails; it may stop early).
    pub fn failed(&self) -> bool {
        self.stop_error.is_some()
    }

    /// Reports progress.
    pub fn progress(&mut self, done: f64, total: f64) {
        (self.on_progress)(done, total);
    }

    /// Sends a message.
    pub fn say(&mut self, message: &str) {
        (self.say)(message);
    }

    /// The error of a failed stop-point hand-out, if any (it fails the stage).
    pub fn take_stop_error(&mut self) -> Option<String> {
        self.stop_error.take()
    }
}

/// A stage of the protocol.
pub trait Stage {
    /// The stage's name: its series group and the stage part of its files.
    fn name(&self) -> &'static str;

    /// The staple model it runs with.
    fn staple_model(&self) -> StapleModel;

    /// Advances `world` through the stage; returns its record.
    fn run(&self, world: &mut World, ctx: &mut StageContext<'_>) -> Result<Series, StageError>;

    /// The sampled columns of a record this stage returned, as CSV text
    /// ([`super::record::Record::csv`] of its record type).
    fn csv(&self, record: &Series) -> String;

    /// One line on what a record says (for messages): e.g. the packing fraction, the peak force.
    fn summary(&self, record: &Series) -> String;
}

/// Runs `stage` on `world`: puts the world on the stage's staple model (saying what the switch
/// changed), runs it, turns a panic into a failure and a failed stop-point hand-out into one.
pub fn drive(
    stage: &dyn Stage,
    world: &mut World,
    ctx: &mut StageContext<'_>,
) -> Result<Series, StageError> {
    let name = stage.name();
    let model = stage.staple_model();
    let from = world.staple_model();
    if let Some(r) = world.set_staple_model(model) {
        ctx.say(&format!(
            "{name}: staples made rigid, dt = {:.3e} s (velocity residual rms {:.2e} m/s, max {:.2e} m/s; kinetic energy of deformation dropped {:.2e} J)",
            world.dt, r.velocity_rms, r.velocity_max, r.kinetic_energy_lost
        ));
    } else if from != model {
        ctx.say(&format!(
            "{name}: staples made flexible, dt = {:.3e} s",
            world.dt
        ));
    }
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| stage.run(world, ctx)))
        .unwrap_or_else(|_| {
            Err(StageError::Failed(format!(
                "{name}: internal error (panic); see the message above"
            )))
        });
    match ctx.take_stop_error() {
        Some(e) => Err(StageError::Failed(e)),
        None => result,
    }
}
