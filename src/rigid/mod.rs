//! Rigid staples: each staple one rigid body made of its spheres (issue 7).
//!
//! A rigid staple keeps its spheres in [`crate::world::Particles`], placed from the body, so
//! contacts, walls, rods, the watch, checkpoints and analysis see spheres exactly as for
//! flexible staples. (Within [`crate::Stepper::run`] the segment contact path places only the
//! spheres its contact list names, see [`segments`]; every sphere is placed, with its load,
//! when the run ends or the watch looks.) What goes is the bond network and its stiffness: the time step is set
//! by the contacts alone ([`crate::timestep::TimeStepLimits::contact`]), about 4.7× the flexible
//! one for the paper's staple.
//!
//! A body's shape is frozen from its spheres when it becomes rigid ([`RigidBodies::from_spheres`]):
//! positions are kept (to round-off), velocities are replaced by the best-fit rigid motion (momentum and
//! angular momentum conserved, the residual reported). Going back to flexible keeps every sphere's
//! state as the body placed it, and the bonds resume from the deformation they had.

pub mod mass;
pub mod rotation;
pub mod segments;
mod switch;

pub use switch::{FLEXIBLE_SKIN_DIAMETERS, RIGID_SKIN_DIAMETERS};

use crate::parallel::MIN_LEN;
use crate::particles::{Particles, Staples};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// How a stage simulates its staples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum StapleModel {
    /// Spheres joined by elastic bonds (the paper's model).
    #[default]
    Flexible,
    /// One rigid body per staple.
    Rigid,
}

impl StapleModel {
    /// True for the default (left out of stored configurations, so hashes do not change).
    pub fn is_flexible(&self) -> bool {
        *self == StapleModel::Flexible
    }
}

/// State and constants of the rigid bodies, one entry per staple (structure of arrays), plus
/// each sphere's place in its body.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RigidBodies {
    /// Centre of mass, m.
    pub position: Vec<Vector3<f64>>,
    /// Orientation of the principal frame (principal → world).
    pub orientation: Vec<UnitQuaternion<f64>>,
    /// Centre-of-mass velocity, m/s.
    pub velocity: Vec<Vector3<f64>>,
    /// Angular momentum about the centre of mass, world frame, kg·m²/s.
    pub angular_momentum: Vec<Vector3<f64>>,
    /// Mass, kg.
    pub mass: Vec<f64>,
    /// Principal moments of inertia, kg·m².
    pub principal_inertia: Vec<Vector3<f64>>,
    /// A body with a frozen sphere does not move.
    pub frozen: Vec<bool>,
    /// Per sphere: its centre in its body's principal frame, m.
    pub offset: Vec<Vector3<f64>>,
    /// Per sphere: its orientation relative to its body's (kept for the bond frames).
    pub sphere_orientation: Vec<UnitQuaternion<f64>>,
    /// Per body: force (N) and torque about the centre of mass (N·m) of the last force
    /// evaluation, as the next half kick uses them; empty when not known (states stored before
    /// they were: the loads are then summed from the spheres' forces).
    pub loads: Vec<(Vector3<f64>, Vector3<f64>)>,
    /// Per body: where its spheres can be, derived from `offset`, the staple shapes and the
    /// sphere radii by [`RigidBodies::set_bounds`] (not stored).
    pub bounds: Vec<BodyBounds>,
}

/// What bounds the spheres of one rigid body, for tests that skip work per body.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BodyBounds {
    /// Radius about the centre of mass that holds every sphere's surface, m.
    pub reach: f64,
    /// Sphere indices of the backbone's vertices: leg-1 tip, corner 1, corner 2, leg-2 tip
    /// (for a staple whose sphere count is not its shape's: first, first, last, last).
    pub vertices: [u32; 4],
    /// Largest distance of a sphere centre from the polyline through the vertices, m (round-off
    /// for a staple frozen straight, the bending it had for one frozen from a bent state).
    pub off_backbone: f64,
}

/// Distance from `x` to the segment from `a` to `b`, m.
fn distance_to_segment(x: &Vector3<f64>, a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let s = if len2 > 0.0 {
        ((x - a).dot(&ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (x - (a + s * ab)).norm()
}

/// Which sphere variables [`RigidBodies::place_spheres_with`] sets from the bodies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SphereUpdate {
    /// Velocity and spin only (the bodies were kicked, not moved).
    Motion,
    /// Centre, velocity and spin: what the force evaluation reads.
    ForForces,
    /// Everything, orientation included (for anything that reads the whole sphere state).
    Full,
}

/// What freezing flexible staples into rigid bodies changed.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ConversionResidual {
    /// Largest change of a sphere centre (round-off of rebuilding it from its body), m.
    pub position_max: f64,
    /// Root-mean-square difference between each sphere's velocity and the rigid fit's, m/s.
    pub velocity_rms: f64,
    /// Largest such difference, m/s.
    pub velocity_max: f64,
    /// Kinetic energy before minus after (the deformation modes' share), J.
    pub kinetic_energy_lost: f64,
}

/// One staple's best rigid fit: its body and its spheres' places in it.
struct StapleFit {
    props: mass::MassProperties,
    velocity: Vector3<f64>,
    angular_momentum: Vector3<f64>,
    sphere_orientation: Vec<UnitQuaternion<f64>>,
    frozen: bool,
}

impl StapleFit {
    /// The fit of staple `k` of `p`: momentum and angular momentum about the centre of mass
    /// are the spheres' own.
    fn of(staples: &Staples, p: &Particles, k: usize) -> Self {
        let r = staples.spheres(k);
        let props = mass::mass_properties(
            &p.position[r.clone()],
            &p.mass[r.clone()],
            &p.inertia[r.clone()],
        );
        let momentum: Vector3<f64> = r.clone().map(|i| p.mass[i] * p.velocity[i]).sum();
        let v = momentum / props.mass;
        let l: Vector3<f64> = r
            .clone()
            .map(|i| {
                let arm = p.position[i] - props.centre;
                p.mass[i] * arm.cross(&(p.velocity[i] - v)) + p.inertia[i] * p.angular_velocity[i]
            })
            .sum();
        let inverse = props.orientation.inverse();
        StapleFit {
            sphere_orientation: r.clone().map(|i| inverse * p.orientation[i]).collect(),
            velocity: v,
            angular_momentum: l,
            frozen: r.clone().any(|i| p.frozen[i]),
            props,
        }
    }
}

impl RigidBodies {
    /// Number of bodies.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// True when there are none.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Freezes every staple of `p` into a rigid body, in place: positions are kept, velocities
    /// and spins become the rigid motion with the staple's momentum and angular momentum.
    pub fn from_spheres(staples: &Staples, p: &mut Particles) -> (Self, ConversionResidual) {
        let mut b = RigidBodies::default();
        let before = p.kinetic_energy();
        for k in 0..staples.len() {
            let fit = StapleFit::of(staples, p, k);
            b.sphere_orientation.extend(fit.sphere_orientation);
            b.offset.extend(fit.props.offsets);
            b.position.push(fit.props.centre);
            b.orientation.push(fit.props.orientation);
            b.velocity.push(fit.velocity);
            b.angular_momentum.push(fit.angular_momentum);
            b.mass.push(fit.props.mass);
            b.principal_inertia.push(fit.props.principal_inertia);
            b.frozen.push(fit.frozen);
        }
        b.set_bounds(staples, &p.radius);
        let old_velocity = p.velocity.clone();
        let old_position = p.position.clone();
        b.place_spheres(p, SphereUpdate::Full);
        let position_max = old_position
            .iter()
            .zip(&p.position)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max);
        let (mut sum2, mut max) = (0.0f64, 0.0f64);
        for (old, new) in old_velocity.iter().zip(&p.velocity) {
            let d = (old - new).norm();
            sum2 += d * d;
            max = max.max(d);
        }
        let residual = ConversionResidual {
            position_max,
            velocity_rms: (sum2 / p.len().max(1) as f64).sqrt(),
            velocity_max: max,
            kinetic_energy_lost: before - p.kinetic_energy(),
        };
        (b, residual)
    }

    /// Freezes staple `k` alone into its body again (the bodies hold every staple, as
    /// [`RigidBodies::from_spheres`] made them): its body becomes the rigid fit of its spheres
    /// now and its spheres are placed from it. Returns the kinetic energy that dropped (its
    /// deformation modes' share), J. [`RigidBodies::bounds`] are not updated.
    pub fn refreeze(&mut self, staples: &Staples, p: &mut Particles, k: usize) -> f64 {
        let r = staples.spheres(k);
        let energy = |p: &Particles| -> f64 {
            r.clone()
                .map(|i| {
                    0.5 * p.mass[i] * p.velocity[i].norm_squared()
                        + 0.5 * p.inertia[i] * p.angular_velocity[i].norm_squared()
                })
                .sum()
        };
        let before = energy(p);
        let fit = StapleFit::of(staples, p, k);
        self.sphere_orientation[r.clone()].copy_from_slice(&fit.sphere_orientation);
        self.offset[r.clone()].copy_from_slice(&fit.props.offsets);
        self.position[k] = fit.props.centre;
        self.orientation[k] = fit.props.orientation;
        self.velocity[k] = fit.velocity;
        self.angular_momentum[k] = fit.angular_momentum;
        self.mass[k] = fit.props.mass;
        self.principal_inertia[k] = fit.props.principal_inertia;
        self.frozen[k] = fit.frozen;
        self.place_staple(p, k, r.clone());
        before - energy(p)
    }

    /// Places the spheres `r` of body `k` fully from it (one staple, in sphere order).
    pub fn place_staple(&self, p: &mut Particles, k: usize, r: std::ops::Range<usize>) {
        let q = &self.orientation[k];
        let omega =
            rotation::angular_velocity(q, &self.angular_momentum[k], &self.principal_inertia[k]);
        let rot = q.to_rotation_matrix().into_inner();
        for i in r {
            let arm = rot * self.offset[i];
            p.position[i] = self.position[k] + arm;
            p.orientation[i] = *q * self.sphere_orientation[i];
            p.velocity[i] = self.velocity[k] + omega.cross(&arm);
            p.angular_velocity[i] = omega;
        }
    }

    /// Fills [`RigidBodies::bounds`] from the offsets, the staple shapes and the sphere radii
    /// `radius`, m.
    pub fn set_bounds(&mut self, staples: &Staples, radius: &[f64]) {
        self.bounds = (0..staples.len())
            .map(|k| {
                let r = staples.spheres(k);
                if r.is_empty() {
                    return BodyBounds::default();
                }
                let reach = r
                    .clone()
                    .map(|i| self.offset[i].norm() + radius[i])
                    .fold(0.0, f64::max);
                let shape = staples.shapes.get(staples.shape[k] as usize);
                let local = match shape {
                    Some(s) if s.sphere_positions.len() == r.len() => {
                        [s.leg1_tip, s.corner1, s.corner2, s.leg2_tip]
                    }
                    _ => [0, 0, r.len() - 1, r.len() - 1],
                };
                let vertices = local.map(|v| (r.start + v) as u32);
                let o = vertices.map(|v| self.offset[v as usize]);
                let off_backbone = r
                    .map(|i| {
                        (0..3)
                            .map(|s| distance_to_segment(&self.offset[i], &o[s], &o[s + 1]))
                            .fold(f64::INFINITY, f64::min)
                    })
                    .fold(0.0, f64::max);
                BodyBounds {
                    reach,
                    vertices,
                    off_backbone,
                }
            })
            .collect();
    }

    /// Each body's rotation matrix and world angular velocity into `out` (once per step, not
    /// per sphere).
    pub(crate) fn frames(&self, out: &mut Vec<(Matrix3<f64>, Vector3<f64>)>) {
        (0..self.len())
            .into_par_iter()
            .with_min_len(MIN_LEN)
            .map(|k| {
                let q = &self.orientation[k];
                let w = rotation::angular_velocity(
                    q,
                    &self.angular_momentum[k],
                    &self.principal_inertia[k],
                );
                (q.to_rotation_matrix().into_inner(), w)
            })
            .collect_into_vec(out);
    }

    /// Sets the sphere variables `what` names from the bodies.
    pub fn place_spheres(&self, p: &mut Particles, what: SphereUpdate) {
        self.place_spheres_with(p, what, &mut Vec::new());
    }

    /// [`RigidBodies::place_spheres`] with caller-owned scratch for the body frames (the
    /// stepper's, so that a step allocates nothing).
    pub fn place_spheres_with(
        &self,
        p: &mut Particles,
        what: SphereUpdate,
        frames: &mut Vec<(Matrix3<f64>, Vector3<f64>)>,
    ) {
        self.place_spheres_of(p, what, frames, &[]);
    }

    /// [`RigidBodies::place_spheres_with`] for the staples whose entry in `flexible` is false
    /// (every staple when it is empty): the rigid ones of a world of adaptive staples.
    pub fn place_spheres_of(
        &self,
        p: &mut Particles,
        what: SphereUpdate,
        frames: &mut Vec<(Matrix3<f64>, Vector3<f64>)>,
        flexible: &[bool],
    ) {
        self.frames(frames);
        let frames = &*frames;
        let Particles {
            position,
            velocity,
            orientation,
            angular_velocity,
            staple,
            ..
        } = p;
        let staple = &*staple;
        position
            .par_iter_mut()
            .zip(velocity.par_iter_mut())
            .zip(orientation.par_iter_mut())
            .zip(angular_velocity.par_iter_mut())
            .enumerate()
            .with_min_len(MIN_LEN)
            .for_each(|(i, (((x, v), q), w))| {
                let k = staple[i] as usize;
                if flexible.get(k) == Some(&true) {
                    return;
                }
                let (r, omega) = &frames[k];
                let arm = r * self.offset[i];
                if what != SphereUpdate::Motion {
                    *x = self.position[k] + arm;
                }
                if what == SphereUpdate::Full {
                    *q = self.orientation[k] * self.sphere_orientation[i];
                }
                *v = self.velocity[k] + omega.cross(&arm);
                *w = *omega;
            });
    }

    /// Sums sphere forces `force` (N) and torques `torque` (N·m) into each body's force and
    /// torque about its centre of mass, in ascending sphere order (thread-count independent).
    pub fn loads(
        &self,
        staples: &Staples,
        p: &Particles,
        force: &[Vector3<f64>],
        torque: &[Vector3<f64>],
        out: &mut Vec<(Vector3<f64>, Vector3<f64>)>,
    ) {
        out.clear();
        (0..self.len())
            .into_par_iter()
            .with_min_len(MIN_LEN)
            .map(|k| {
                let c = self.position[k];
                staples
                    .spheres(k)
                    .fold((Vector3::zeros(), Vector3::zeros()), |(f, t), i| {
                        (
                            f + force[i],
                            t + (p.position[i] - c).cross(&force[i]) + torque[i],
                        )
                    })
            })
            .collect_into_vec(out);
    }

    /// Velocity Verlet's half kick by [`RigidBodies::loads`]: v += F/m·h, L += τ·h.
    pub fn kick(&mut self, h: f64) {
        let (mass, frozen, loads) = (&self.mass, &self.frozen, &self.loads);
        self.velocity
            .par_iter_mut()
            .zip(self.angular_momentum.par_iter_mut())
            .enumerate()
            .with_min_len(MIN_LEN)
            .for_each(|(k, (v, l))| {
                if frozen[k] {
                    *v = Vector3::zeros();
                    *l = Vector3::zeros();
                } else {
                    *v += loads[k].0 * (h / mass[k]);
                    *l += loads[k].1 * h;
                }
            });
    }

    /// Velocity Verlet's drift: x += v·dt and the free rotation of [`rotation::free_rotation`].
    pub fn drift(&mut self, dt: f64) {
        let (velocity, momentum, inertia) = (
            &self.velocity,
            &self.angular_momentum,
            &self.principal_inertia,
        );
        self.position
            .par_iter_mut()
            .zip(self.orientation.par_iter_mut())
            .enumerate()
            .with_min_len(MIN_LEN)
            .for_each(|(k, (x, q))| {
                *x += velocity[k] * dt;
                *q = rotation::free_rotation(*q, &momentum[k], &inertia[k], dt);
            });
    }

    /// Translational plus rotational kinetic energy of the bodies, J.
    pub fn kinetic_energy(&self) -> f64 {
        (0..self.len())
            .map(|k| {
                0.5 * self.mass[k] * self.velocity[k].norm_squared()
                    + rotation::rotational_energy(
                        &self.orientation[k],
                        &self.angular_momentum[k],
                        &self.principal_inertia[k],
                    )
            })
            .sum()
    }
}
