//! Pluviation: staples dropped into the container from random non-overlapping positions (or
//! from positions the user gives) until the bed is at rest ([`super::settle::Settling`]).

use super::record::{Column, Record, Series, column};
use super::run::{Stage, StageContext, StageError};
use super::settle::{SettleRecord, Settling, bed_height};
use crate::boundary::Motion;
use crate::geometry::StapleGeometry;
use crate::rigid::StapleModel;
use crate::scene::{Container, PlacementError, random_placements};
use crate::{Model, Placement, World};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// A staple placed by hand: angle, centre-of-mass position and orientation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExplicitStaple {
    /// Crown–leg angle θ, degrees.
    pub theta_deg: f64,
    /// Centre of mass, m.
    pub position: [f64; 3],
    /// Orientation quaternion (w, x, y, z) of the body frame (crown along x, legs towards −y).
    pub orientation: [f64; 4],
}

/// Parameters of a pluviation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Pluviation {
    /// Number of random staples (paper: 1000); ignored when `initial` is given.
    pub staples: usize,
    /// Staple shape (θ and dimensions) of the random staples.
    pub staple: StapleGeometry,
    /// Staples placed by hand instead of at random.
    pub initial: Vec<ExplicitStaple>,
    /// Container (paper: 60 × 40 × 30 mm).
    pub container: Container,
    /// Top of the drop region above the bottom, m; 0 picks a column at 3 % solid fraction.
    pub drop_top: f64,
    /// Seed of the random placement.
    pub seed: u64,
    /// When the bed counts as settled, and the time limit (an error if reached).
    pub settling: Settling,
    /// Staple model of this stage: `flexible` (bonded spheres, the paper's) or `rigid`.
    #[serde(default, skip_serializing_if = "StapleModel::is_flexible")]
    pub staple_model: StapleModel,
}

impl Default for Pluviation {
    fn default() -> Self {
        Self {
            staples: 1000,
            staple: StapleGeometry::default(),
            initial: Vec::new(),
            container: Container::default(),
            drop_top: 0.0,
            seed: 1,
            settling: Settling::default(),
            staple_model: StapleModel::Flexible,
        }
    }
}

/// What a pluviation records.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PluviationRecord {
    /// The settling history.
    pub settle: SettleRecord,
    /// Final bed height, m.
    pub bed_height: f64,
    /// Final packing fraction: sphere volume / (container area × bed height).
    pub packing_fraction: f64,
    /// Steps taken.
    pub steps: u64,
    /// Simulated time at which the settling began, s (a continued settling needs it).
    pub settle_start: f64,
    /// Step count at which it began.
    pub settle_start_step: u64,
    /// Time before which the bed may not be called settled (its highest sphere's fall), s.
    pub settle_min_time: f64,
}

impl Record for PluviationRecord {
    const GROUP: &'static str = "pluviation";
    const COLUMNS: &'static [Column<Self>] = &[
        column!("time", "s", settle.time),
        column!("kinetic_per_staple", "J", settle.kinetic_per_staple),
        column!("bed_height", "m", settle.bed_height),
        column!(scalar "final_bed_height", "m", bed_height),
        column!(scalar "packing_fraction", "1", packing_fraction),
        column!(scalar "settle_start", "s", settle_start),
        column!(scalar "settle_start_step", "1", settle_start_step),
        column!(scalar "settle_min_time", "s", settle_min_time),
    ];
}

/// Why a stage failed.
#[derive(Debug, thiserror::Error)]
pub enum PluviationError {
    /// The engine's watch stopped the run (the world holds the failing state).
    #[error("pluviation: {0}")]
    Unstable(Box<crate::watch::Failure>),
    /// The staples could not be placed.
    #[error(transparent)]
    Placement(#[from] PlacementError),
    /// Two hand-placed staples overlap.
    #[error(
        "[[pluviation.initial]] staples {a} and {b} overlap (sphere surfaces {gap:.3e} m apart, negative = interpenetrating); move them apart by at least that much"
    )]
    Overlap {
        /// First staple (index in the list).
        a: usize,
        /// Second staple.
        b: usize,
        /// Surface gap of the worst sphere pair, m (negative).
        gap: f64,
    },
    /// Bad staple geometry.
    #[error(transparent)]
    Geometry(#[from] crate::geometry::staple::GeometryError),
    /// The bed did not settle in time.
    #[error(
        "pluviation did not settle within settling.max_time = {max_time} s: mean kinetic energy per \
         staple {kinetic:.3e} J, threshold {threshold:.3e} J; raise settling.max_time or settling.fraction"
    )]
    NotSettled {
        /// The limit, s.
        max_time: f64,
        /// Last mean kinetic energy per staple, J.
        kinetic: f64,
        /// The threshold, J.
        threshold: f64,
    },
}

impl Pluviation {
    /// Builds the world: staples above (and inside) the container, walls fixed.
    pub fn build(&self, model: Model) -> Result<World, PluviationError> {
        let shape = self.staple.build()?;
        let mut shapes = vec![shape.clone()];
        let mut hand: Vec<(crate::geometry::StapleShape, Placement)> = Vec::new();
        for s in &self.initial {
            let g = StapleGeometry {
                theta_deg: s.theta_deg,
                ..self.staple
            };
            let sh = g.build()?;
            let [w, x, y, z] = s.orientation;
            let q = UnitQuaternion::new_normalize(Quaternion::new(w, x, y, z));
            hand.push((sh.clone(), Placement::at_rest(Vector3::from(s.position), q)));
            shapes.push(sh);
        }
        let dt = crate::timestep::dt_for(&model, &shapes, StapleModel::Flexible);
        let mut world = World::new(
            model,
            dt,
            crate::rigid::FLEXIBLE_SKIN_DIAMETERS * self.staple.sphere_diameter,
        );
        if !hand.is_empty() {
            for (sh, p) in &hand {
                world.add_staple(sh, p);
            }
            if let Some((a, b, gap)) = first_overlap(&world) {
                return Err(PluviationError::Overlap { a, b, gap });
            }
        } else {
            let c = &self.container;
            let solid = self.staples as f64 * shape.sphere_count() as f64 * std::f64::consts::PI
                / 6.0
                * self.staple.sphere_diameter.powi(3);
            let top = if self.drop_top > 0.0 {
                self.drop_top
            } else {
                (solid / (0.03 * c.length * c.width)).max(c.height)
            };
            let margin = 0.3e-3;
            let lo = Vector3::new(-0.5 * c.length + margin, -0.5 * c.width + margin, margin);
            let hi = Vector3::new(0.5 * c.length - margin, 0.5 * c.width - margin, top);
            for p in random_placements(&shape, self.staples, lo, hi, 1e-5, self.seed)? {
                world.add_staple(&shape, &p);
            }
        }
        for b in self.container.boundaries(Motion::Fixed) {
            world.add_boundary(b);
        }
        // Staples are built at rest in their shapes, so going rigid changes nothing but dt.
        world.set_staple_model(self.staple_model);
        Ok(world)
    }

    /// Runs `world` until the bed settles; returns the record.
    pub fn settle(&self, world: &mut World) -> Result<PluviationRecord, PluviationError> {
        let mut rec = PluviationRecord::default();
        self.settle_resumable(world, &mut rec, |_, _, _| true)?;
        Ok(rec)
    }

    /// Settles `world` into `rec`, or continues a settling whose checks so far are in `rec`
    /// (`world` saved at one of them), calling `on_check(world, header, checks)` at every check
    /// (the record so far is `header` with `settle: checks`): a point it can be saved at and
    /// continued from, where returning false stops it (`Ok(false)`).
    pub fn settle_resumable(
        &self,
        world: &mut World,
        rec: &mut PluviationRecord,
        mut on_check: impl FnMut(&World, &PluviationRecord, &SettleRecord) -> bool,
    ) -> Result<bool, PluviationError> {
        if rec.settle.time.is_empty() {
            // Nothing has settled before the highest sphere could have fallen to the bottom.
            let g = world.model.params.gravity;
            let top = world
                .particles
                .position
                .iter()
                .map(|x| x.z)
                .fold(0.0, f64::max);
            *rec = PluviationRecord {
                settle_start: world.time,
                settle_start_step: world.step,
                settle_min_time: if g > 0.0 { (2.0 * top / g).sqrt() } else { 0.0 },
                ..Default::default()
            };
        }
        let mut stepper = crate::Stepper::new(world);
        let (start, min_time) = (rec.settle_start, rec.settle_min_time);
        let mut settle = std::mem::take(&mut rec.settle);
        // What the record holds besides the checks (cheap: its checks are in `settle`).
        let header = rec.clone();
        let done = self.settling.run_resumable(
            world,
            &mut stepper,
            min_time,
            start,
            &mut settle,
            |w, s| on_check(w, &header, s),
        );
        rec.settle = settle;
        rec.steps = world.step - rec.settle_start_step;
        if !done {
            return Ok(false);
        }
        if let Some(f) = rec.settle.failure.take() {
            return Err(PluviationError::Unstable(Box::new(f)));
        }
        if !rec.settle.settled {
            return Err(PluviationError::NotSettled {
                max_time: self.settling.max_time,
                kinetic: rec
                    .settle
                    .kinetic_per_staple
                    .last()
                    .copied()
                    .unwrap_or(f64::NAN),
                threshold: rec.settle.threshold,
            });
        }
        rec.bed_height = bed_height(world);
        let c = &self.container;
        let solid: f64 = world
            .particles
            .radius
            .iter()
            .map(|r| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3))
            .sum();
        rec.packing_fraction = solid / (c.length * c.width * rec.bed_height);
        Ok(true)
    }
}

impl Stage for Pluviation {
    fn name(&self) -> &'static str {
        PluviationRecord::GROUP
    }

    fn staple_model(&self) -> StapleModel {
        self.staple_model
    }

    fn csv(&self, record: &Series) -> String {
        PluviationRecord::from_series(record).csv()
    }

    fn summary(&self, record: &Series) -> String {
        let r = PluviationRecord::from_series(record);
        format!(
            "packing fraction {:.3}, bed height {:.2} mm",
            r.packing_fraction,
            r.bed_height * 1e3
        )
    }

    /// Checkpoints where the context's policy says at the settling checks, and stops there
    /// resumably when a stop is requested. Continues a settling with the record in
    /// `ctx.resume`.
    fn run(&self, world: &mut World, ctx: &mut StageContext<'_>) -> Result<Series, StageError> {
        let mut rec = ctx
            .resume
            .take()
            .map(|s| PluviationRecord::from_series(&s))
            .unwrap_or_default();
        let total = self.settling.max_time;
        let done = self.settle_resumable(world, &mut rec, |w, header, checks| {
            ctx.resumable();
            ctx.progress(w.time - header.settle_start, total);
            if ctx.stop_requested() || ctx.failed() {
                return false;
            }
            if ctx.checkpoint_due() {
                // The record is put together for a checkpoint only, not at every check.
                let r = PluviationRecord {
                    settle: checks.clone(),
                    ..header.clone()
                };
                ctx.checkpoint(w.time - header.settle_start, w, &r.series());
            }
            true
        });
        match done {
            Ok(true) => Ok(rec.series()),
            Ok(false) => Err(StageError::Interrupted(rec.series())),
            Err(PluviationError::Unstable(f)) => Err(StageError::Unstable(f)),
            Err(e) => Err(StageError::Failed(e.to_string())),
        }
    }
}

/// The worst interpenetration between spheres of different staples, if any is deeper than 1 % of
/// a diameter: (staple a, staple b, surface gap in m).
fn first_overlap(world: &World) -> Option<(usize, usize, f64)> {
    let p = &world.particles;
    let d = 2.0 * p.radius.iter().cloned().fold(0.0, f64::max);
    crate::geometry::touching::touching_pairs(&p.position, &p.radius, &p.staple)
        .into_iter()
        .map(|(i, j)| {
            let (i, j) = (i as usize, j as usize);
            let gap = (p.position[j] - p.position[i]).norm() - p.radius[i] - p.radius[j];
            (p.staple[i] as usize, p.staple[j] as usize, gap)
        })
        .filter(|w| w.2 < -0.01 * d)
        .fold(None, |worst, w| match worst {
            Some(x) if x.2 <= w.2 => Some(x),
            _ => Some(w),
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_staple_models_start_from_the_same_column() {
        // The paired rigid-against-flexible study rests on this: one seed, one column. The
        // staples are placed by the same draws (the model is not an input of the placement);
        // freezing them into bodies then moves each sphere by the round-off of rebuilding it
        // from its body's frame.
        for theta_deg in [20.0, 90.0] {
            for seed in [1, 7] {
                let stage = |staple_model| Pluviation {
                    staples: 40,
                    seed,
                    staple: StapleGeometry {
                        theta_deg,
                        ..StapleGeometry::default()
                    },
                    staple_model,
                    ..Default::default()
                };
                let flexible = stage(StapleModel::Flexible).build(Model::paper()).unwrap();
                let rigid = stage(StapleModel::Rigid).build(Model::paper()).unwrap();
                assert!(rigid.rigid.is_some() && flexible.rigid.is_none());
                // Bit for bit, the rigid start is the flexible one frozen: the placement does
                // not depend on the model.
                let mut frozen = stage(StapleModel::Flexible).build(Model::paper()).unwrap();
                frozen.set_staple_model(StapleModel::Rigid);
                assert_eq!(frozen.particles.position, rigid.particles.position);
                assert_eq!(frozen.particles.velocity, rigid.particles.velocity);
                let (fb, rb) = (
                    frozen.rigid.as_ref().unwrap(),
                    rigid.rigid.as_ref().unwrap(),
                );
                assert_eq!(fb.position, rb.position);
                assert_eq!(fb.orientation, rb.orientation);
                assert_eq!(frozen.dt.to_bits(), rigid.dt.to_bits());
                let (f, r) = (&flexible.particles, &rigid.particles);
                assert_eq!(flexible.staples, rigid.staples);
                assert_eq!(f.len(), r.len());
                let moved = f
                    .position
                    .iter()
                    .zip(&r.position)
                    .map(|(a, b)| (a - b).norm())
                    .fold(0.0, f64::max);
                assert!(moved < 1e-17, "θ = {theta_deg}°, seed {seed}: {moved:e} m");
                assert!(r.velocity.iter().all(|v| v.norm() < 1e-18));
                // Each body sits at its staple's centre of mass in the flexible world.
                let bodies = rigid.rigid.as_ref().unwrap();
                for k in 0..flexible.staples.len() {
                    let spheres = flexible.staples.spheres(k);
                    let mass: f64 = spheres.clone().map(|i| f.mass[i]).sum();
                    let centre = spheres
                        .map(|i| f.mass[i] * f.position[i])
                        .sum::<Vector3<f64>>()
                        / mass;
                    let off = (centre - bodies.position[k]).norm();
                    assert!(off < 1e-17, "staple {k}: {off:e} m");
                }
                // A different seed is a different column.
                let other = Pluviation {
                    seed: seed + 1,
                    ..stage(StapleModel::Flexible)
                };
                assert_ne!(
                    other.build(Model::paper()).unwrap().particles.position,
                    f.position
                );
            }
        }
    }
}
