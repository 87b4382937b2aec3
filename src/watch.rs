//! The engine watching itself: every few hundred steps the stepper checks that nothing has gone
//! numerically wrong and stops at the first sign of it, naming the step, the cause, the staple
//! and a smaller time step to try.
//!
//! Checks: a non-finite position, velocity, spin or force; a sphere leaving the domain (the box
//! of the spheres and walls at the start, grown by [`Watch::margin`]); a bond strained past
//! [`Watch::max_bond_strain`] (strains of 1e-4 are typical; rods squeezing a staple in a small
//! bed reach 10 % with the paper's softened E, so the bound is 50 %: beyond it the linear
//! bond law means nothing and the run has blown up); kinetic energy past any physical bound —
//! ten times the start's kinetic and elastic energy, plus the potential energy of falling
//! through the whole domain, the work external forces could do across it and external torques
//! over 100 rad, and the kinetic energy every sphere would have at twice the fastest boundary's
//! speed (what vibration and rods can give).

use crate::World;
use crate::boundary::Shape;
pub use crate::energy::kinetic_energy;
use nalgebra::Vector3;

/// Steps between checks (a check is one pass over the spheres: well under 1 % of the steps).
pub const DEFAULT_EVERY: u64 = 500;

/// What made a run stop.
#[derive(Debug, Clone, PartialEq)]
pub enum Cause {
    /// A non-finite value in the named per-sphere quantity.
    NonFinite(&'static str),
    /// A sphere outside the domain, at this position (m).
    Escaped([f64; 3]),
    /// A bond's axial strain past the bound.
    BondStrain {
        /// Bond index.
        bond: usize,
        /// Its strain.
        strain: f64,
        /// The bound.
        bound: f64,
    },
    /// Total kinetic energy past the physical bound, J.
    EnergyGrowth {
        /// Kinetic energy now, J.
        kinetic: f64,
        /// The bound, J.
        bound: f64,
    },
}

/// A numerical failure found by the watch.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "numerical failure at step {step} (t = {time:.6e} s): {cause_text}; staple {staple}, sphere {sphere}; \
     try a time step of at most {suggested_dt:.3e} s (now {dt:.3e} s: lower [model] time_step_fraction or check the input)"
)]
pub struct Failure {
    /// Step at which it was found.
    pub step: u64,
    /// Simulated time, s.
    pub time: f64,
    /// The cause.
    pub cause: Cause,
    /// Human-readable cause.
    pub cause_text: String,
    /// Offending staple.
    pub staple: usize,
    /// Offending sphere.
    pub sphere: usize,
    /// Time step in use, s.
    pub dt: f64,
    /// Time step to try instead, s.
    pub suggested_dt: f64,
}

/// The watch's bounds, fixed when a stepper is made for a world.
#[derive(Debug, Clone, PartialEq)]
pub struct Watch {
    /// Steps between checks.
    pub every: u64,
    /// Largest allowed |axial bond strain|.
    pub max_bond_strain: f64,
    /// How far beyond the starting box a sphere may go, m.
    pub margin: f64,
    /// Domain corners, m.
    pub lo: Vector3<f64>,
    /// Domain corners, m.
    pub hi: Vector3<f64>,
    /// Kinetic plus stored elastic energy (bonds, contacts) at the start, J.
    pub kinetic_start: f64,
    /// Total mass, kg.
    pub mass: f64,
    /// The world's critical time step (bonds and contacts, [`crate::timestep`]), s.
    pub critical_dt: f64,
}

impl Default for Watch {
    /// Everything unbounded but non-finite values and the bond strain.
    fn default() -> Self {
        Self {
            every: DEFAULT_EVERY,
            max_bond_strain: 0.5,
            margin: 1.0,
            lo: Vector3::repeat(f64::NEG_INFINITY),
            hi: Vector3::repeat(f64::INFINITY),
            kinetic_start: 0.0,
            mass: 0.0,
            critical_dt: f64::INFINITY,
        }
    }
}

impl Watch {
    /// The default watch for `world` as it stands.
    pub fn for_world(world: &World) -> Self {
        let mut lo = Vector3::repeat(f64::INFINITY);
        let mut hi = Vector3::repeat(f64::NEG_INFINITY);
        for x in &world.particles.position {
            lo = lo.inf(x);
            hi = hi.sup(x);
        }
        for b in world.boundaries.iter().filter(|b| b.active) {
            if let Shape::Plane(p) = b.shape {
                let x = p.point + b.motion.offset(world.time);
                lo = lo.inf(&x);
                hi = hi.sup(&x);
            }
        }
        Self {
            every: DEFAULT_EVERY,
            max_bond_strain: 0.5,
            margin: 1.0,
            lo,
            hi,
            kinetic_start: {
                let e = crate::energy::Energy::of(world);
                e.kinetic + e.rotational + e.bond + e.contact
            },
            mass: world.particles.mass.iter().sum(),
            critical_dt: if world.staples.shapes.is_empty() {
                f64::INFINITY
            } else {
                crate::timestep::critical_dt(
                    &world.model,
                    &world.staples.shapes,
                    world.staple_model(),
                )
            },
        }
    }

    /// The kinetic-energy bound now, J.
    pub fn kinetic_bound(&self, world: &World) -> f64 {
        let g = world.model.params.gravity.abs();
        let height = (self.hi.z - self.lo.z).max(0.0) + 2.0 * self.margin;
        let v_boundary = world
            .boundaries
            .iter()
            .filter(|b| b.active)
            .map(|b| b.velocity(world.time).norm())
            .fold(0.0, f64::max);
        let p = &world.particles;
        let external: f64 = p.external_force.iter().map(|f| f.norm()).sum();
        // External torques may turn a sphere any number of times: allow 100 rad of their work.
        let torque_work: f64 = 100.0 * p.external_torque.iter().map(|t| t.norm()).sum::<f64>();
        let diagonal = (self.hi - self.lo).norm() + 2.0 * self.margin * 3f64.sqrt();
        10.0 * (self.kinetic_start
            + self.mass * g * height
            + external * diagonal
            + torque_work
            + 0.5 * self.mass * (2.0 * v_boundary).powi(2))
            + 1e-30
    }

    /// Checks `world`; `bond_strains` are the axial strains per bond at its present positions.
    pub fn check(&self, world: &World, bond_strains: impl Iterator<Item = f64>) -> Option<Failure> {
        let p = &world.particles;
        let fail = |cause: Cause, sphere: usize| {
            let staple = staple_of(world, sphere);
            let cause_text = match &cause {
                Cause::NonFinite(what) => format!("non-finite {what}"),
                Cause::Escaped(x) => format!(
                    "a sphere left the domain (at [{:.3e}, {:.3e}, {:.3e}] m, more than {} m outside the starting box)",
                    x[0], x[1], x[2], self.margin
                ),
                Cause::BondStrain {
                    bond,
                    strain,
                    bound,
                } => format!("bond {bond} strained {strain:.3e} (bound {bound})"),
                Cause::EnergyGrowth { kinetic, bound } => format!(
                    "kinetic energy {kinetic:.3e} J grew past any physical bound ({bound:.3e} J)"
                ),
            };
            Some(Failure {
                step: world.step,
                time: world.time,
                cause,
                cause_text,
                staple,
                sphere,
                dt: world.dt,
                // Half the step, and no more than the default fraction of the critical one.
                suggested_dt: (0.5 * world.dt)
                    .min(crate::timestep::DEFAULT_SAFETY * self.critical_dt),
            })
        };
        if let Some((i, what)) = first_non_finite(world) {
            return fail(Cause::NonFinite(what), i);
        }
        let (lo, hi) = (
            self.lo - Vector3::repeat(self.margin),
            self.hi + Vector3::repeat(self.margin),
        );
        for (i, x) in p.position.iter().enumerate() {
            if (0..3).any(|k| x[k] < lo[k] || x[k] > hi[k]) {
                return fail(Cause::Escaped([x.x, x.y, x.z]), i);
            }
        }
        if let Some((bond, strain)) = bond_strains
            .enumerate()
            .filter(|(_, s)| s.abs() > self.max_bond_strain || !s.is_finite())
            .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
        {
            let sphere = world.bonds[bond].i as usize;
            return fail(
                Cause::BondStrain {
                    bond,
                    strain,
                    bound: self.max_bond_strain,
                },
                sphere,
            );
        }
        let kinetic = kinetic_energy(world);
        let bound = self.kinetic_bound(world);
        if kinetic > bound {
            let fastest = (0..p.len())
                .max_by(|&a, &b| {
                    p.velocity[a]
                        .norm_squared()
                        .total_cmp(&p.velocity[b].norm_squared())
                })
                .unwrap_or(0);
            return fail(Cause::EnergyGrowth { kinetic, bound }, fastest);
        }
        None
    }
}

fn finite(v: &Vector3<f64>) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// The first sphere with a non-finite position, velocity, spin, force or torque, and which.
pub fn first_non_finite(world: &World) -> Option<(usize, &'static str)> {
    let p = &world.particles;
    (0..p.len()).find_map(|i| {
        [
            ("position", finite(&p.position[i])),
            ("velocity", finite(&p.velocity[i])),
            ("angular velocity", finite(&p.angular_velocity[i])),
            ("force", finite(&world.force[i]) && finite(&world.torque[i])),
        ]
        .into_iter()
        .find(|c| !c.1)
        .map(|(what, _)| (i, what))
    })
}

fn staple_of(world: &World, sphere: usize) -> usize {
    world.particles.staple.get(sphere).copied().unwrap_or(0) as usize
}
