//! Unconfined vibration, the paper's last experiment (its Fig. 12): a vibrated bundle, let come
//! to rest, loses its side walls and the bottom alone vibrates vertically (the experiment's
//! 2 mm at 20 Hz, Γ ≈ 3.2). Without confinement the staples at the bundle's sides fall away
//! and the bundle spreads on the floor; the stage records, beside the vibration's own columns,
//! the bundle's footprint at every sample, and ⟨T⟩ through the vibration's entanglement record.

use super::record::{Column, Record, Series, column};
use super::run::{Stage, StageContext, StageError};
use super::settle::Settling;
use super::vibration::{Vibration, VibrationRecord};
use crate::analysis::tracking::EntanglementTrack;
use crate::boundary::{Boundary, BoundaryRole, Motion, Plane, Shape};
use crate::rigid::StapleModel;
use crate::{Stepper, World};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Parameters of an unconfined vibration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Unconfined {
    /// Amplitude A of the bottom's motion, m (the paper's unconfined experiment: 2 mm).
    pub amplitude: f64,
    /// Frequency f, Hz (the paper's unconfined experiment: 20 Hz).
    pub frequency: f64,
    /// Cycles to run in all.
    pub cycles: u64,
    /// Samples of the record per cycle.
    pub samples_per_cycle: u32,
    /// Staple model of this stage.
    pub staple_model: StapleModel,
    /// Relaxation in the still box before the side walls go (the input is a bed in motion).
    pub relax: Settling,
    /// Record every staple's entanglement partners every this many cycles (0: off).
    pub track_every: f64,
    /// The floor's fence, as a multiple of the box's half-length and half-width: fixed walls
    /// added where the side walls were, this much farther from the centre (the experiment's
    /// bundle spreads "into a thin layer of staples on the floor of the container"). On an
    /// unbounded floor a staple that bounces free travels on for ever: at 100 staples one was
    /// 1 m away after about 200 cycles.
    pub fence_scale: f64,
}

impl Default for Unconfined {
    fn default() -> Self {
        Self {
            amplitude: 2e-3,
            frequency: 20.0,
            cycles: 100,
            samples_per_cycle: 20,
            staple_model: StapleModel::Flexible,
            relax: Settling {
                max_time: 0.3,
                ..Settling::default()
            },
            track_every: super::vibration::DEFAULT_TRACK_CYCLES,
            fence_scale: 4.0,
        }
    }
}

/// What an unconfined vibration records: the vibration's columns (cycles counted from the
/// walls' removal) and the bundle's footprint at each sample.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct UnconfinedRecord {
    /// Whether the bed came to rest before the walls were removed (1) or the relaxation ran out
    /// of time (0).
    pub relaxed: f64,
    /// The vibration's samples.
    pub vibration: VibrationRecord,
    /// [`footprint_area`] at each sample, m².
    pub footprint_area: Vec<f64>,
    /// [`spread_radius`] at each sample, m.
    pub spread_radius: Vec<f64>,
}

impl Record for UnconfinedRecord {
    const GROUP: &'static str = "unconfined";
    const COLUMNS: &'static [Column<Self>] = &[
        column!("time", "s", vibration.time),
        column!("cycle", "1", vibration.cycle),
        column!("container_z", "m", vibration.container_z),
        column!("kinetic_per_staple", "J", vibration.kinetic_per_staple),
        column!("bed_height", "m", vibration.bed_height),
        column!("top", "m", vibration.top),
        column!("footprint_area", "m^2", footprint_area),
        column!("spread_radius", "m", spread_radius),
        column!(scalar "relaxed", "1", relaxed),
    ];

    fn extra_columns(&self) -> Vec<(String, String, Vec<f64>)> {
        self.vibration.entanglement.columns("cycle")
    }

    fn read_extra(&mut self, s: &Series) {
        self.vibration.entanglement =
            EntanglementTrack::from_columns(|n| s.column(n).map(<[f64]>::to_vec), "cycle")
                .unwrap_or_default();
    }
}

/// The `q`-quantile (0–1, nearest rank) of `v`, which it sorts.
fn quantile(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

/// Area of the horizontal rectangle that holds the central 95 % of the sphere centres in x and
/// in y (2.5 % to 97.5 % in each), m²: the bundle's footprint, blind to a few staples that
/// slid far away.
pub fn footprint_area(world: &World) -> f64 {
    let p = &world.particles;
    if p.is_empty() {
        return 0.0;
    }
    let mut x: Vec<f64> = p.position.iter().map(|r| r.x).collect();
    let mut y: Vec<f64> = p.position.iter().map(|r| r.y).collect();
    let span = |v: &mut Vec<f64>| -quantile(v, 0.025) + quantile(v, 0.975);
    span(&mut x) * span(&mut y)
}

/// Root-mean-square horizontal distance of the sphere centres from their mean, m.
pub fn spread_radius(world: &World) -> f64 {
    let p = &world.particles;
    let n = p.len().max(1) as f64;
    let (cx, cy) = p
        .position
        .iter()
        .fold((0.0, 0.0), |(a, b), r| (a + r.x / n, b + r.y / n));
    let ms: f64 = p
        .position
        .iter()
        .map(|r| (r.x - cx).powi(2) + (r.y - cy).powi(2))
        .sum::<f64>()
        / n;
    ms.sqrt()
}

impl Unconfined {
    /// Whether `world` is an unconfined vibration in progress: its side walls are gone and its
    /// bottom moves (a resumed run continues where it stands).
    pub fn in_progress(world: &World) -> bool {
        let walls_gone = world
            .boundaries
            .iter()
            .filter(|b| b.role == BoundaryRole::SideWall)
            .all(|b| !b.active);
        let moving = world
            .boundaries
            .iter()
            .any(|b| b.role == BoundaryRole::Bottom && matches!(b.motion, Motion::Sinusoid { .. }));
        walls_gone && moving
    }

    /// The vibration this stage runs once the walls are gone.
    fn vibration(&self) -> Vibration {
        Vibration {
            amplitude: self.amplitude,
            frequency: self.frequency,
            cycles: self.cycles,
            samples_per_cycle: self.samples_per_cycle,
            staple_model: self.staple_model,
            track_every: self.track_every,
        }
    }

    /// Stops the box, lets the bed come to rest, and removes the side walls; a failure of the
    /// engine's watch on the way is returned.
    fn free(&self, world: &mut World, rec: &mut UnconfinedRecord) -> Result<(), StageError> {
        world.set_staple_model(self.staple_model);
        // The input is a vibrated bed at a whole cycle (the box at its rest height, moving):
        // stopping the box there keeps it in place.
        for b in world.boundaries.iter_mut() {
            if b.role.is_container() {
                b.motion = Motion::Fixed;
            }
        }
        let mut stepper = Stepper::new(world);
        let mut relax = self.relax.run(world, &mut stepper);
        if let Some(f) = relax.failure.take() {
            return Err(StageError::Unstable(Box::new(f)));
        }
        rec.relaxed = relax.settled as u8 as f64;
        let mut fence = Vec::new();
        for b in world.boundaries.iter_mut() {
            if b.role == BoundaryRole::SideWall {
                b.active = false;
                if let Shape::Plane(p) = b.shape {
                    let at = Vector3::new(p.point.x, p.point.y, 0.0) * self.fence_scale;
                    fence.push(Boundary::new(
                        format!("fence_{}", b.name),
                        Shape::Plane(Plane::new(at, p.normal)),
                        Motion::Fixed,
                    ));
                }
            }
        }
        for b in fence {
            world.add_boundary(b);
        }
        world.forces_current = false;
        Ok(())
    }
}

impl Stage for Unconfined {
    fn name(&self) -> &'static str {
        UnconfinedRecord::GROUP
    }

    fn staple_model(&self) -> StapleModel {
        self.staple_model
    }

    fn csv(&self, record: &Series) -> String {
        UnconfinedRecord::from_series(record).csv()
    }

    fn summary(&self, record: &Series) -> String {
        let r = UnconfinedRecord::from_series(record);
        format!(
            "{:.0} cycles unconfined at {} Hz, footprint {:.0} mm²",
            r.vibration.cycle.last().copied().unwrap_or(0.0),
            self.frequency,
            r.footprint_area.last().copied().unwrap_or(f64::NAN) * 1e6
        )
    }

    /// Frees the bed (unless `world` is a run in progress), then vibrates it, handing the state
    /// out at the cycle counts in `ctx.stops` and reporting progress at every cycle end.
    fn run(&self, world: &mut World, ctx: &mut StageContext<'_>) -> Result<Series, StageError> {
        let mut rec = ctx
            .resume
            .take()
            .map(|s| UnconfinedRecord::from_series(&s))
            .unwrap_or_default();
        if !Self::in_progress(world) {
            rec = UnconfinedRecord::default();
            self.free(world, &mut rec)?;
        }
        let vibration = self.vibration();
        let every: Vec<u64> = (0..=self.cycles).collect();
        let total = self.cycles as f64;
        let relaxed = rec.relaxed;
        let mut vib_rec = std::mem::take(&mut rec.vibration);
        // The footprint columns grow in the sample hook and are read at the stops.
        let columns = std::cell::RefCell::new((
            std::mem::take(&mut rec.footprint_area),
            std::mem::take(&mut rec.spread_radius),
        ));
        let record =
            |vibration: VibrationRecord, (area, spread): (Vec<f64>, Vec<f64>)| UnconfinedRecord {
                relaxed,
                vibration,
                footprint_area: area,
                spread_radius: spread,
            };
        let done = vibration.run_observed(
            world,
            &mut vib_rec,
            &every,
            |k, w, vr| {
                if ctx.is_stop(k as f64) {
                    let r = record(vr.clone(), columns.borrow().clone());
                    ctx.stop(k as f64, w, Some(&r.series()));
                }
                ctx.progress(k as f64, total);
                !ctx.failed()
            },
            |w| {
                let mut c = columns.borrow_mut();
                c.0.push(footprint_area(w));
                c.1.push(spread_radius(w));
            },
        );
        let rec = record(vib_rec, columns.into_inner());
        match done {
            Ok(true) => Ok(rec.series()),
            Ok(false) => Err(StageError::Interrupted(rec.series())),
            Err(f) => Err(StageError::Unstable(Box::new(f))),
        }
    }
}
