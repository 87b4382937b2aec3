//! Tensile pull: relax, insert six rods at each end, relax, remove the side walls, then move the
//! two rod sets apart along x and record force against extension.
//!
//! Rods are vertical cylinders on two lines x = ±(length/2 − inset), evenly across y. They grow
//! from zero radius over `insert_time` (a gentle insertion into the bed rather than a sudden
//! overlap), then the bed relaxes again. The rod sets then move at ±`speed`; the extension is
//! u = 2·speed·(t − t_pull), L the initial separation of the two lines, and the force on a set is
//! the x-force the staples exert on its rods (positive when they hold it back).
//!
//! Quasi-static rate: the default speed, 1 % of sqrt(g·l) ≈ 3.5 mm/s per set, keeps the kinetic
//! energy of the pull far below the gravitational energy scale of a staple; the two sets' forces
//! agreeing (their difference is inertia) is the check the record carries.

use super::record::{Column, Record, Series, column};
use super::run::{Stage, StageContext, StageError};
use super::settle::{SettleRecord, Settling};
use crate::analysis::force_chains::tensile_backbone_forces;
use crate::analysis::tracking::EntanglementTrack;
use crate::boundary::{Boundary, BoundaryRole, Cylinder, Motion, Shape};
use crate::rigid::StapleModel;
use crate::scene::Container;
use crate::{Stepper, World};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Parameters of a tensile pull.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Pull {
    /// Container whose side walls are removed (must match the pluviation's).
    pub container: Container,
    /// Relaxation before the rods and after their insertion.
    pub relax: Settling,
    /// Rods per end (paper: 6).
    pub rods_per_end: usize,
    /// Rod diameter, m.
    pub rod_diameter: f64,
    /// Distance of each rod line from its end wall, m.
    pub inset: f64,
    /// Time over which rods grow to full size, s.
    pub insert_time: f64,
    /// Speed of each rod set, m/s (0: 1 % of sqrt(g·l)).
    pub speed: f64,
    /// Stop at this normalised extension u/L (paper: 3).
    pub max_extension_ratio: f64,
    /// Record a sample every this much u/L.
    pub sample_every: f64,
    /// Hand out full snapshots at these u/L.
    pub snapshots: Vec<f64>,
    /// Staple model of this stage: `flexible` (bonded spheres, the paper's) or `rigid`.
    #[serde(default, skip_serializing_if = "StapleModel::is_flexible")]
    pub staple_model: StapleModel,
    /// Record every staple's entanglement partners every this much u/L (rates on a fixed
    /// interval, [`crate::analysis::tracking`]); 0 turns it off.
    #[serde(
        default = "default_track_every",
        skip_serializing_if = "is_default_track"
    )]
    pub track_every: f64,
    /// Factor on the bonds' axial and shear springs during the pull (unset: the model's, 1
    /// by default): a stiff mode a quasi-static pull does not need (`src/stiff_modes.rs`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bond_axial_shear_scale: Option<f64>,
    /// Factor on the spheres' rotational inertia during the pull (unset: the model's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotational_inertia_scale: Option<f64>,
    /// Bond sub-steps per contact step during the pull proper (unset: the model's, 1 by
    /// default): the multi-rate step of [`crate::multi_rate`] (flexible pulls only; the
    /// relaxations and the rods' insertion before it step single-rate).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bond_substeps: Option<u32>,
    /// Whether the multi-rate step's contacts see each sphere's mean motion over the step
    /// during the pull (unset: the model's `multi_rate_mean_contacts`): set here, a pull of
    /// another pipeline's beds keeps their stage hashes (issue 23's check of adaptive pulls).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean_contacts: Option<bool>,
    /// Stop once the bundle has parted ([`super::parted`]): its force stayed below this many
    /// staple weights m·g for `parted_extension` of u/L after reaching it (0: pull to the end).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub parted_floor_weights: f64,
    /// The stretch of u/L below the floor that makes a bundle parted.
    #[serde(
        default = "default_parted_extension",
        skip_serializing_if = "is_default_parted_extension"
    )]
    pub parted_extension: f64,
    /// Adaptive staples in the pull proper ([`crate::adaptive`]; a flexible pull with
    /// `bond_substeps` ≥ 2): `adaptive = { flexible_above = 0.5, rigid_below = 0.25 }`. An
    /// experiment: its accuracy is being measured (`docs/accuracy.md`, adaptive staples).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub adaptive: Option<crate::adaptive::AdaptiveParams>,
}

/// Default stretch of u/L below the floor after which a bundle counts as parted.
pub const DEFAULT_PARTED_EXTENSION: f64 = 0.25;

fn default_parted_extension() -> f64 {
    DEFAULT_PARTED_EXTENSION
}

// Left out of stored configurations at their defaults, so existing job hashes do not change.
fn is_default_parted_extension(v: &f64) -> bool {
    *v == DEFAULT_PARTED_EXTENSION
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// Default interval of the pull's entanglement record, u/L.
pub const DEFAULT_TRACK_EXTENSION: f64 = 0.05;

fn default_track_every() -> f64 {
    DEFAULT_TRACK_EXTENSION
}

// Left out of stored configurations at its default, so existing job hashes do not change.
fn is_default_track(v: &f64) -> bool {
    *v == DEFAULT_TRACK_EXTENSION
}

impl Default for Pull {
    fn default() -> Self {
        Self {
            container: Container::default(),
            relax: Settling {
                max_time: 0.3,
                ..Settling::default()
            },
            rods_per_end: 6,
            rod_diameter: 1.0e-3,
            inset: 5e-3,
            insert_time: 0.02,
            speed: 0.0,
            max_extension_ratio: 3.0,
            sample_every: 0.005,
            snapshots: vec![0.5, 1.0, 2.0, 3.0],
            staple_model: StapleModel::Flexible,
            track_every: DEFAULT_TRACK_EXTENSION,
            bond_axial_shear_scale: None,
            rotational_inertia_scale: None,
            bond_substeps: None,
            mean_contacts: None,
            parted_floor_weights: 0.0,
            parted_extension: DEFAULT_PARTED_EXTENSION,
            adaptive: None,
        }
    }
}

/// What a pull records.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PullRecord {
    /// Relaxation before the rods.
    pub relax_before: SettleRecord,
    /// Relaxation after inserting the rods.
    pub relax_after: SettleRecord,
    /// Initial rod-line separation L, m.
    pub separation: f64,
    /// Rod-set speed used, m/s.
    pub speed: f64,
    /// Sample times, s.
    pub time: Vec<f64>,
    /// Extension u, m.
    pub extension: Vec<f64>,
    /// Normalised extension u/L.
    pub extension_ratio: Vec<f64>,
    /// Force holding back the −x rod set, N: its mean over the interval since the previous
    /// sample (the time-integral of the rod force over the steps, divided by their duration;
    /// the first sample, with no interval before it, is the force of that instant).
    pub force_left: Vec<f64>,
    /// Force holding back the +x rod set, N (interval mean, as `force_left`).
    pub force_right: Vec<f64>,
    /// Bundle force, the mean of the two, N (interval mean).
    pub force: Vec<f64>,
    /// Bundle force at the sample's instant, N (for comparison; it rattles with each contact).
    pub force_instant: Vec<f64>,
    /// Sample index of the largest bundle force (the first, if repeated).
    pub max_force_sample: usize,
    /// Per staple, the backbone tension at that sample, N
    /// ([`crate::analysis::force_chains::tensile_backbone_forces`]).
    pub tension_at_max_force: Vec<f64>,
    /// Entanglement partners every `track_every` u/L of the pull (progress in u/L).
    pub entanglement: EntanglementTrack,
    /// The numerical failure that stopped the pull early, if any (the world holds that state).
    #[serde(skip)]
    pub failure: Option<crate::watch::Failure>,
}

impl Record for PullRecord {
    const GROUP: &'static str = "pull";
    const COLUMNS: &'static [Column<Self>] = &[
        column!("time", "s", time),
        column!("extension", "m", extension),
        column!("extension_ratio", "1", extension_ratio),
        column!("force_left", "N", force_left),
        column!("force_right", "N", force_right),
        column!("force", "N", force),
        column!("force_instant", "N", force_instant),
        column!(scalar "separation", "m", separation),
        column!(scalar "speed", "m/s", speed),
        column!(scalar "max_force_sample", "1", max_force_sample),
        column!(per_staple "tension_at_max_force", "N", tension_at_max_force),
    ];

    fn extra_columns(&self) -> Vec<(String, String, Vec<f64>)> {
        self.entanglement.columns("extension_ratio")
    }

    fn read_extra(&mut self, s: &Series) {
        self.entanglement = EntanglementTrack::from_columns(
            |n| s.column(n).map(<[f64]>::to_vec),
            "extension_ratio",
        )
        .unwrap_or_default();
    }
}

impl Pull {
    /// Rod-set speed, m/s.
    pub fn rod_speed(&self, world: &World) -> f64 {
        self.speed_for(
            world.model.params.gravity,
            world.model.reference_staple.crown_length,
        )
    }

    /// Rod-set speed for gravity `g` (m/s²) and crown length `l` (m): `speed`, or if that is 0
    /// the quasi-static default 1 % of sqrt(g·l), m/s.
    pub fn speed_for(&self, g: f64, l: f64) -> f64 {
        if self.speed > 0.0 {
            self.speed
        } else {
            0.01 * (g * l).sqrt()
        }
    }

    /// Runs the whole pull on a settled or vibrated `world`, calling `at_snapshot(u/L, world)`.
    pub fn run(&self, world: &mut World, at_snapshot: impl FnMut(f64, &World)) -> PullRecord {
        self.run_with_progress(world, at_snapshot, |_| {})
    }

    /// [`Pull::run`], also calling `on_sample(u/L)` at every recorded sample (progress display).
    pub fn run_with_progress(
        &self,
        world: &mut World,
        mut at_snapshot: impl FnMut(f64, &World),
        mut on_sample: impl FnMut(f64),
    ) -> PullRecord {
        let mut rec = PullRecord::default();
        let _ = self.run_resumable(world, &mut rec, |event, w, _| {
            match event {
                PullEvent::Snapshot(r) => at_snapshot(r, w),
                PullEvent::Sample(r) => on_sample(r),
            }
            true
        });
        rec
    }

    /// Whether `world` is a pull in progress (its rods move): [`Pull::run_resumable`] then
    /// continues it.
    pub fn in_progress(world: &World) -> bool {
        world
            .boundaries
            .iter()
            .any(|b| b.role == BoundaryRole::Rod && matches!(b.motion, Motion::Linear { .. }))
    }

    /// Runs the pull into `rec`, or continues one in progress (`world` a state saved at one of
    /// its samples, `rec` the record up to there): relax, rods, relax, side walls off, then the
    /// pull proper, calling `on_event(event, world, rec)` at every sample and snapshot. A sample
    /// is a resumable point; `on_event` returning false there stops the pull (returns `false`,
    /// `world` and `rec` consistent). A numerical failure ends it with `rec.failure` set.
    pub fn run_resumable(
        &self,
        world: &mut World,
        rec: &mut PullRecord,
        mut on_event: impl FnMut(PullEvent, &World, &PullRecord) -> bool,
    ) -> bool {
        world.set_staple_model(self.staple_model);
        // A continued pull's world already has them (the call then changes nothing).
        let params = world.model.params;
        world.set_stiff_modes(
            self.bond_axial_shear_scale
                .unwrap_or(params.bond_axial_shear_scale),
            self.rotational_inertia_scale
                .unwrap_or(params.rotational_inertia_scale),
        );
        // The rods' insertion and the relaxations step single-rate: a growing rod squeezes
        // wires against their neighbours, and with the contacts on the multi-rate step that
        // strained single bonds 5x more (39 % against 7.7 %, quick scene, seed 4); the pull
        // proper takes the sub-steps (a continued pull's world already has them).
        let substeps = self.bond_substeps.unwrap_or(params.bond_substeps);
        if let Some(m) = self.mean_contacts {
            world.model.params.multi_rate_mean_contacts = m;
        }
        world.set_bond_substeps(if Self::in_progress(world) {
            substeps
        } else {
            1
        });
        let n = self.rods_per_end;
        let x_line = 0.5 * self.container.length - self.inset;
        let separation = 2.0 * x_line;
        let mut stepper;
        if !Self::in_progress(world) {
            for b in world.boundaries.iter_mut() {
                if b.role.is_container() {
                    b.motion = Motion::Fixed;
                }
            }
            stepper = Stepper::new(world);
            *rec = PullRecord {
                relax_before: self.relax.run(world, &mut stepper),
                ..Default::default()
            };
            if let Some(f) = rec.relax_before.failure.take() {
                rec.failure = Some(f);
                return true;
            }
            let c = &self.container;
            for (side, x) in [("left", -x_line), ("right", x_line)] {
                for k in 0..n {
                    let y = -0.5 * c.width + (k as f64 + 0.5) * c.width / n as f64;
                    let rod = Cylinder::vertical(x, y, 0.5 * self.rod_diameter)
                        .growing(world.time, self.insert_time);
                    world.add_boundary(
                        Boundary::new(
                            format!("rod_{side}_{k}"),
                            Shape::Cylinder(rod),
                            Motion::Fixed,
                        )
                        .with_role(BoundaryRole::Rod),
                    );
                }
            }
            stepper = Stepper::new(world);
            stepper.run(world, (self.insert_time / world.dt).ceil() as u64);
            rec.relax_after = self.relax.run(world, &mut stepper);
            if let Some(f) = stepper.take_failure().or(rec.relax_after.failure.take()) {
                rec.failure = Some(f);
                return true;
            }
            for b in world.boundaries.iter_mut() {
                if b.role == BoundaryRole::SideWall {
                    b.active = false;
                }
            }
            let v = self.rod_speed(world);
            let t_pull = world.time;
            let mut k = 0;
            for b in world
                .boundaries
                .iter_mut()
                .filter(|b| b.role == BoundaryRole::Rod)
            {
                let dir = if k < n { -1.0 } else { 1.0 };
                b.motion = Motion::Linear {
                    velocity: Vector3::new(dir * v, 0.0, 0.0),
                    start_time: t_pull,
                    start_offset: Vector3::zeros(),
                };
                k += 1;
            }
            world.forces_current = false;
            world.set_bond_substeps(substeps);
            if let Some(params) = self.adaptive {
                // Validated with the pipeline file (`scene::file`) or by `tangle bench pull`.
                world
                    .make_adaptive(params, substeps)
                    .expect("adaptive staples' settings");
            }
            rec.separation = separation;
            rec.speed = v;
            rec.entanglement = EntanglementTrack::every(self.track_every);
        } else {
            stepper = Stepper::new(world);
        }
        let first_rod = world
            .boundaries
            .iter()
            .position(|b| b.role == BoundaryRole::Rod)
            .expect("the pull has its rods");
        let t_pull = match world.boundaries[first_rod].motion {
            Motion::Linear { start_time, .. } => start_time,
            _ => unreachable!("the rods move once the pull proper starts"),
        };
        let v = rec.speed;
        let mut pending: Vec<f64> = self.snapshots.clone();
        pending.sort_by(f64::total_cmp);
        // A continued pull has handed out the snapshots up to its last sample, at that sample's
        // nominal u/L (the measured one falls short of it by the step's rounding).
        let done_ratio = match rec.force.len() {
            0 => f64::NEG_INFINITY,
            k => ((k - 1) as f64 * self.sample_every).min(self.max_extension_ratio),
        };
        let mut next_snapshot = pending.iter().filter(|&&p| p <= done_ratio + 1e-12).count();
        let mut sample = rec.force.len() as u64;
        // The forces of the settled bed before the first sample are not part of the pull (and
        // a continued pull starts right after a sample, with nothing accumulated).
        let _ = stepper.take_mean_boundary_force();
        let rod_forces = |forces: &[Vector3<f64>]| {
            let left: f64 = forces[..n].iter().map(|f| f.x).sum();
            let right: f64 = -forces[n..].iter().map(|f| f.x).sum::<f64>();
            (left, right)
        };
        let parted_floor = self.parted_floor_weights * world.staple_weight();
        loop {
            let ratio = (sample as f64 * self.sample_every).min(self.max_extension_ratio);
            let target = t_pull + ratio * separation / (2.0 * v);
            let steps = ((target - world.time) / world.dt).round().max(0.0) as u64;
            stepper.run(world, steps);
            if let Some(f) = stepper.take_failure() {
                rec.failure = Some(f);
                return true;
            }
            let instant = rod_forces(&world.boundary_force[first_rod..]);
            let (left, right) = match stepper.take_mean_boundary_force() {
                Some(mean) => rod_forces(&mean[first_rod..]),
                None => instant,
            };
            let u = 2.0 * v * (world.time - t_pull);
            rec.time.push(world.time);
            rec.extension.push(u);
            rec.extension_ratio.push(u / separation);
            rec.force_left.push(left);
            rec.force_right.push(right);
            let force = 0.5 * (left + right);
            rec.force.push(force);
            rec.force_instant.push(0.5 * (instant.0 + instant.1));
            // The first sample is an instant (no interval before it), too noisy to be the
            // maximum unless it is the only one.
            let k = rec.force.len() - 1;
            if k <= 1 || force > rec.force[rec.max_force_sample] {
                rec.max_force_sample = k;
                rec.tension_at_max_force = tensile_backbone_forces(world);
            }
            rec.entanglement.observe(world, ratio, 1e-9);
            while next_snapshot < pending.len() && pending[next_snapshot] <= ratio + 1e-12 {
                on_event(PullEvent::Snapshot(pending[next_snapshot]), world, rec);
                next_snapshot += 1;
            }
            let parted = parted_floor > 0.0
                && super::parted::has_parted(
                    &rec.force,
                    &rec.extension_ratio,
                    parted_floor,
                    self.parted_extension,
                );
            if ratio >= self.max_extension_ratio || parted {
                on_event(PullEvent::Sample(ratio), world, rec);
                return true;
            }
            sample += 1;
            if !on_event(PullEvent::Sample(ratio), world, rec) {
                return false;
            }
        }
    }
}

/// What a pull hands its caller on the way.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PullEvent {
    /// A recorded sample at this u/L: a point the pull can be saved at and continued from.
    Sample(f64),
    /// The snapshot at this u/L.
    Snapshot(f64),
}

impl Stage for Pull {
    fn name(&self) -> &'static str {
        PullRecord::GROUP
    }

    fn staple_model(&self) -> StapleModel {
        self.staple_model
    }

    fn csv(&self, record: &Series) -> String {
        PullRecord::from_series(record).csv()
    }

    fn summary(&self, record: &Series) -> String {
        let r = PullRecord::from_series(record);
        format!(
            "L = {:.1} mm, speed {:.2e} m/s, to u/L = {:.3}: peak force {:.3e} N",
            r.separation * 1e3,
            r.speed,
            r.extension_ratio.last().copied().unwrap_or(0.0),
            crate::analysis::peaks::pull_max_force(&r.force)
        )
    }

    /// Hands the state out at its own `snapshots` (u/L); reports progress in u/L at every
    /// sample, checkpoints where the context's policy says (and after each snapshot), and stops
    /// resumably at a sample when a stop is requested. Continues a pull in progress with the
    /// record in `ctx.resume`.
    fn run(&self, world: &mut World, ctx: &mut StageContext<'_>) -> Result<Series, StageError> {
        let mut rec = match ctx.resume.take() {
            Some(s) if Self::in_progress(world) => PullRecord::from_series(&s),
            _ => PullRecord::default(),
        };
        let total = self.max_extension_ratio;
        let mut snapshot_taken = false;
        let completed = self.run_resumable(world, &mut rec, |event, w, rec| match event {
            PullEvent::Snapshot(r) => {
                ctx.stop(r, w, None);
                snapshot_taken = true;
                true
            }
            PullEvent::Sample(r) => {
                ctx.resumable();
                ctx.progress(r, total);
                if ctx.stop_requested() || ctx.failed() {
                    return false;
                }
                if r < total && (snapshot_taken || ctx.checkpoint_due()) {
                    ctx.checkpoint(r, w, &rec.series());
                    snapshot_taken = false;
                }
                true
            }
        });
        if let Some(f) = rec.failure.take() {
            return Err(StageError::Unstable(Box::new(f)));
        }
        if completed {
            Ok(rec.series())
        } else {
            Err(StageError::Interrupted(rec.series()))
        }
    }
}
