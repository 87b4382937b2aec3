//! Vibration: the container (bottom and side walls) moves as z(t) = A·sin(2πf(t − t₀)).
//!
//! Default A = 2.5 mm (the experiments') and f = 20 Hz, i.e. Γ = A(2πf)²/g ≈ 4.0. tangle keeps
//! real density and g and scales only E, so rigid-body time scales are physical; but the
//! experiments' 30 Hz (Γ ≈ 9) throws staples of a loose test bed over the 30 mm rim here (32 mm
//! measured on ten staples, less dissipation than acrylic and plastic steel), which the paper's
//! criterion "staples move but are not ejected" rules out. At 20 Hz every cycle lifts the bed off
//! the bottom (Γ > 1) and the tests check that nothing rises above the rim.
//! Cycle k ends at t₀ + k/f; the stage can hand the state out at any list of cycle counts.

use super::record::{Column, Record, Series, column};
use super::run::{Stage, StageContext, StageError};
use super::settle::{bed_height, kinetic_per_staple};
use crate::analysis::tracking::EntanglementTrack;
use crate::boundary::{BoundaryRole, Motion};
use crate::rigid::StapleModel;
use crate::watch::Failure;
use crate::{Stepper, World};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Parameters of a vibration run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Vibration {
    /// Amplitude A, m (paper: 2.5 mm).
    pub amplitude: f64,
    /// Frequency f, Hz (default 20 Hz, Γ ≈ 4).
    pub frequency: f64,
    /// Cycles to run in all.
    pub cycles: u64,
    /// Samples of the record per cycle.
    pub samples_per_cycle: u32,
    /// Staple model of this stage: `flexible` (bonded spheres, the paper's) or `rigid`.
    #[serde(default, skip_serializing_if = "StapleModel::is_flexible")]
    pub staple_model: StapleModel,
    /// Record every staple's entanglement partners every this many cycles, for rates on a
    /// fixed interval ([`crate::analysis::tracking`]); 0 turns it off.
    #[serde(
        default = "default_track_every",
        skip_serializing_if = "is_default_track"
    )]
    pub track_every: f64,
}

/// Default interval of the entanglement record, cycles.
pub const DEFAULT_TRACK_CYCLES: f64 = 1.0;

fn default_track_every() -> f64 {
    DEFAULT_TRACK_CYCLES
}

// Left out of stored configurations at its default, so existing job hashes do not change.
fn is_default_track(v: &f64) -> bool {
    *v == DEFAULT_TRACK_CYCLES
}

impl Default for Vibration {
    fn default() -> Self {
        Self {
            amplitude: 2.5e-3,
            frequency: 20.0,
            cycles: 10,
            samples_per_cycle: 20,
            staple_model: StapleModel::Flexible,
            track_every: DEFAULT_TRACK_CYCLES,
        }
    }
}

/// What a vibration run records.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct VibrationRecord {
    /// Sample times, s.
    pub time: Vec<f64>,
    /// Cycles completed at each sample (fractional).
    pub cycle: Vec<f64>,
    /// Container displacement at each sample, m.
    pub container_z: Vec<f64>,
    /// Mean kinetic energy per staple, J.
    pub kinetic_per_staple: Vec<f64>,
    /// Bed height above the container bottom, m.
    pub bed_height: Vec<f64>,
    /// Highest sphere top above the container bottom, m (compare with the rim height).
    pub top: Vec<f64>,
    /// Time steps per cycle, 1/(f·dt).
    pub steps_per_cycle: f64,
    /// Dimensionless peak acceleration Γ = A(2πf)²/g.
    pub gamma: f64,
    /// Entanglement partners every `track_every` cycles (progress in cycles).
    pub entanglement: EntanglementTrack,
}

impl Record for VibrationRecord {
    const GROUP: &'static str = "vibration";
    const COLUMNS: &'static [Column<Self>] = &[
        column!("time", "s", time),
        column!("cycle", "1", cycle),
        column!("container_z", "m", container_z),
        column!("kinetic_per_staple", "J", kinetic_per_staple),
        column!("bed_height", "m", bed_height),
        column!("top", "m", top),
    ];

    fn extra_columns(&self) -> Vec<(String, String, Vec<f64>)> {
        self.entanglement.columns("cycle")
    }

    fn read_extra(&mut self, s: &Series) {
        self.entanglement =
            EntanglementTrack::from_columns(|n| s.column(n).map(<[f64]>::to_vec), "cycle")
                .unwrap_or_default();
    }
}

impl Vibration {
    /// Γ = A(2πf)²/g.
    pub fn gamma(&self, gravity: f64) -> f64 {
        self.amplitude * (2.0 * std::f64::consts::PI * self.frequency).powi(2) / gravity
    }

    /// The sinusoid's phase origin t₀ in `world`, starting the motion now if it is not running.
    fn start(&self, world: &mut World) -> f64 {
        let mut t0 = None;
        for b in world
            .boundaries
            .iter_mut()
            .filter(|b| b.role.is_container())
        {
            match b.motion {
                Motion::Sinusoid { start_time, .. } => t0 = Some(start_time),
                _ => {
                    b.motion = Motion::Sinusoid {
                        axis: Vector3::z(),
                        amplitude: self.amplitude,
                        frequency: self.frequency,
                        start_time: world.time,
                    };
                }
            }
        }
        t0.unwrap_or(world.time)
    }

    /// Cycles completed by `world` (an already vibrating world resumes where it stands).
    pub fn cycles_done(&self, world: &World) -> u64 {
        let t0 = world
            .boundaries
            .iter()
            .find_map(|b| match b.motion {
                Motion::Sinusoid { start_time, .. } if b.role == BoundaryRole::Bottom => {
                    Some(start_time)
                }
                _ => None,
            })
            .unwrap_or(world.time);
        // Cycle ends land within half a step of t₀ + k/f, on either side.
        ((world.time - t0 + 0.5 * world.dt) * self.frequency)
            .floor()
            .max(0.0) as u64
    }

    /// Vibrates `world` up to `self.cycles`, appending to `rec`, and calls
    /// `at_stop(k, world, rec)` on reaching each cycle count k in `stops` (to checkpoint, or to
    /// branch into a pull); `at_stop` returns false to end the run there (a write failed). A
    /// world that is already vibrating resumes where it stands, mid-cycle included. Returns
    /// false if it stopped early: at a sample because a stop was requested
    /// ([`crate::interrupt`]), or where `at_stop` said so; `world` and `rec` are then
    /// consistent and resumable. Fails with
    /// the engine watch's [`Failure`] if the run goes numerically wrong (`world` holds that
    /// state, for diagnosis).
    pub fn run(
        &self,
        world: &mut World,
        rec: &mut VibrationRecord,
        stops: &[u64],
        at_stop: impl FnMut(u64, &World, &VibrationRecord) -> bool,
    ) -> Result<bool, Failure> {
        self.run_observed(world, rec, stops, at_stop, |_| {})
    }

    /// [`Vibration::run`], also calling `on_sample(world)` after each sample is recorded (a
    /// stage built on this one records its own columns beside the vibration's, sample for
    /// sample: the unconfined vibration's footprint).
    pub fn run_observed(
        &self,
        world: &mut World,
        rec: &mut VibrationRecord,
        stops: &[u64],
        mut at_stop: impl FnMut(u64, &World, &VibrationRecord) -> bool,
        mut on_sample: impl FnMut(&World),
    ) -> Result<bool, Failure> {
        world.set_staple_model(self.staple_model);
        let t0 = self.start(world);
        let mut stepper = Stepper::new(world);
        rec.steps_per_cycle = 1.0 / (self.frequency * world.dt);
        rec.gamma = self.gamma(world.model.params.gravity);
        let period = 1.0 / self.frequency;
        let samples = self.samples_per_cycle.max(1) as u64;
        let mut k = self.cycles_done(world);
        if rec.entanglement.at.is_empty() {
            rec.entanglement = EntanglementTrack::every(self.track_every);
        }
        let slack = 0.5 * world.dt * self.frequency;
        rec.entanglement
            .observe(world, (world.time - t0) * self.frequency, slack);
        let mid_cycle = world.time > t0 + k as f64 * period + 0.5 * world.dt;
        if stops.contains(&k) && !mid_cycle && !at_stop(k, world, rec) {
            return Ok(false);
        }
        while k < self.cycles {
            for s in 1..=samples {
                let target = t0 + (k as f64 + s as f64 / samples as f64) * period;
                if target < world.time + 0.5 * world.dt {
                    continue; // recorded before an interruption
                }
                if crate::interrupt::requested() {
                    return Ok(false);
                }
                let n = ((target - world.time) / world.dt).round().max(0.0) as u64;
                stepper.run(world, n);
                if let Some(f) = stepper.take_failure() {
                    return Err(f);
                }
                let z = world
                    .boundaries
                    .iter()
                    .find(|b| b.role == BoundaryRole::Bottom)
                    .map_or(0.0, |b| b.motion.offset(world.time).z);
                rec.time.push(world.time);
                rec.cycle.push((world.time - t0) * self.frequency);
                rec.container_z.push(z);
                rec.kinetic_per_staple.push(kinetic_per_staple(world));
                rec.bed_height.push(bed_height(world) - z);
                let p = &world.particles;
                let top = (0..p.len())
                    .map(|i| p.position[i].z + p.radius[i])
                    .fold(f64::MIN, f64::max);
                rec.top.push(top - z);
                rec.entanglement
                    .observe(world, (world.time - t0) * self.frequency, slack);
                on_sample(world);
            }
            k += 1;
            if stops.contains(&k) && !at_stop(k, world, rec) {
                return Ok(false);
            }
        }
        Ok(true)
    }
}

impl Stage for Vibration {
    fn name(&self) -> &'static str {
        VibrationRecord::GROUP
    }

    fn staple_model(&self) -> StapleModel {
        self.staple_model
    }

    fn csv(&self, record: &Series) -> String {
        VibrationRecord::from_series(record).csv()
    }

    fn summary(&self, record: &Series) -> String {
        let r = VibrationRecord::from_series(record);
        format!(
            "{:.0} cycles at {} Hz, bed height {:.2} mm",
            r.cycle.last().copied().unwrap_or(0.0),
            self.frequency,
            r.bed_height.last().copied().unwrap_or(f64::NAN) * 1e3
        )
    }

    /// Hands the state and record out at the cycle counts in `ctx.stops`; reports progress in
    /// cycles at every cycle end.
    fn run(&self, world: &mut World, ctx: &mut StageContext<'_>) -> Result<Series, StageError> {
        let mut rec = ctx
            .resume
            .take()
            .map(|s| VibrationRecord::from_series(&s))
            .unwrap_or_default();
        let every: Vec<u64> = (0..=self.cycles).collect();
        let total = self.cycles as f64;
        let done = self.run(world, &mut rec, &every, |k, w, rec| {
            if ctx.is_stop(k as f64) {
                ctx.stop(k as f64, w, Some(&rec.series()));
            }
            ctx.progress(k as f64, total);
            !ctx.failed()
        });
        match done {
            Ok(true) => Ok(rec.series()),
            Ok(false) => Err(StageError::Interrupted(rec.series())),
            Err(f) => Err(StageError::Unstable(Box::new(f))),
        }
    }
}
