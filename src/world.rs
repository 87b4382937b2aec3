//! The simulated system: spheres (structure of arrays), staples, bonds, boundaries, contact
//! history, time. A checkpoint is a `World`; the [`crate::step::Stepper`] owns only scratch.
//!
//! Staples own contiguous sphere ranges (`Staples::first_sphere`), so a later rigid-body model can
//! replace a range by one body without renumbering anything else.

use crate::bond::Bond;
use crate::boundary::Boundary;
use crate::geometry::StapleShape;
use crate::model::Model;
use nalgebra::{UnitQuaternion, Vector3};

pub use crate::particles::{Particles, Staples};

/// Stored tangential displacement of one sphere–boundary contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallSlot {
    /// Boundary index, or [`WallSlot::EMPTY`].
    pub boundary: u32,
    /// Tangential spring displacement, m.
    pub shear: Vector3<f64>,
}

impl WallSlot {
    /// Marker of an unused slot.
    pub const EMPTY: u32 = u32::MAX;
    /// An unused slot.
    pub const FREE: WallSlot = WallSlot {
        boundary: Self::EMPTY,
        shear: Vector3::new(0.0, 0.0, 0.0),
    };
}

/// Boundary contacts one sphere can hold at once (a box corner plus a rod).
pub const WALL_SLOTS: usize = 4;

/// Sphere-pair contact history as a half neighbour list in CSR form (i < j, sorted by j).
///
/// It holds every pair within the neighbour cutoff; pairs not touching carry zero history.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ContactStore {
    /// `first[i]..first[i+1]` index the pairs whose first sphere is i (length = spheres + 1).
    pub first: Vec<u32>,
    /// Second sphere of each pair.
    pub partner: Vec<u32>,
    /// Tangential spring displacement of each pair, m.
    pub shear: Vec<Vector3<f64>>,
}

impl ContactStore {
    /// Number of stored pairs.
    pub fn len(&self) -> usize {
        self.partner.len()
    }

    /// True when no pair is stored.
    pub fn is_empty(&self) -> bool {
        self.partner.is_empty()
    }
}

/// The whole simulated system.
#[derive(Debug, Clone)]
pub struct World {
    /// Resolved physical model.
    pub model: Model,
    /// Sphere state.
    pub particles: Particles,
    /// Staple bookkeeping.
    pub staples: Staples,
    /// Bonds between spheres of a staple.
    pub bonds: Vec<Bond>,
    /// Walls and rods.
    pub boundaries: Vec<Boundary>,
    /// Sphere-pair contact history.
    pub contacts: ContactStore,
    /// Sphere–boundary contact history, `WALL_SLOTS` per sphere.
    pub wall_contacts: Vec<[WallSlot; WALL_SLOTS]>,
    /// Total force each boundary received at the last step, N.
    pub boundary_force: Vec<Vector3<f64>>,
    /// Force on each sphere from the last evaluation, N (part of the state: velocity Verlet's
    /// second half-kick and a resumed run both need it).
    pub force: Vec<Vector3<f64>>,
    /// Torque on each sphere from the last evaluation, N·m.
    pub torque: Vec<Vector3<f64>>,
    /// True when `force` and `torque` belong to the current positions.
    pub forces_current: bool,
    /// Time step, s.
    pub dt: f64,
    /// Neighbour-list skin, m.
    pub skin: f64,
    /// Background viscous drag rate, 1/s: force −c·m·v and torque −c·I·ω on every sphere
    /// (dynamic relaxation for settling and static tests; 0 for physical runs).
    pub drag: f64,
    /// Simulated time, s.
    pub time: f64,
    /// Steps taken.
    pub step: u64,
    /// Largest |axial bond strain| seen so far.
    pub max_bond_strain: f64,
    /// Rigid-body state when staples are simulated as rigid bodies ([`crate::rigid`]); the
    /// bonds are then kept but not evaluated.
    pub rigid: Option<crate::rigid::RigidBodies>,
    /// Adaptive staples ([`crate::adaptive`]): a body per staple and which staples are
    /// flexible now (`rigid` is then `None`, and the steps are multi-rate).
    pub adaptive: Option<crate::adaptive::Adaptive>,
}

/// Initial rigid-body placement of a staple.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement {
    /// Centre of mass, m.
    pub position: Vector3<f64>,
    /// Orientation of the body frame.
    pub orientation: UnitQuaternion<f64>,
    /// Centre-of-mass velocity, m/s.
    pub velocity: Vector3<f64>,
    /// Angular velocity, rad/s.
    pub angular_velocity: Vector3<f64>,
}

impl Placement {
    /// At rest at `position` with `orientation`.
    pub fn at_rest(position: Vector3<f64>, orientation: UnitQuaternion<f64>) -> Self {
        Self {
            position,
            orientation,
            velocity: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
        }
    }
}

impl World {
    /// An empty world with time step `dt` (s) and neighbour skin `skin` (m).
    pub fn new(model: Model, dt: f64, skin: f64) -> Self {
        Self {
            model,
            particles: Particles::default(),
            staples: Staples {
                first_sphere: vec![0],
                ..Default::default()
            },
            bonds: Vec::new(),
            boundaries: Vec::new(),
            contacts: ContactStore::default(),
            wall_contacts: Vec::new(),
            boundary_force: Vec::new(),
            force: Vec::new(),
            torque: Vec::new(),
            forces_current: false,
            dt,
            skin,
            drag: 0.0,
            time: 0.0,
            step: 0,
            max_bond_strain: 0.0,
            rigid: None,
            adaptive: None,
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn push_sphere(
        &mut self,
        position: Vector3<f64>,
        velocity: Vector3<f64>,
        orientation: UnitQuaternion<f64>,
        angular_velocity: Vector3<f64>,
        radius: f64,
        mass: f64,
        staple: u32,
    ) {
        let p = &mut self.particles;
        p.position.push(position);
        p.velocity.push(velocity);
        p.orientation.push(orientation);
        p.angular_velocity.push(angular_velocity);
        p.radius.push(radius);
        p.mass.push(mass);
        p.inertia.push(self.model.sphere_inertia(mass, radius));
        p.staple.push(staple);
        p.frozen.push(false);
        p.external_force.push(Vector3::zeros());
        p.external_torque.push(Vector3::zeros());
        self.wall_contacts.push([WallSlot::FREE; WALL_SLOTS]);
        self.force.push(Vector3::zeros());
        self.torque.push(Vector3::zeros());
        self.forces_current = false;
    }

    /// Ends a staple's sphere range. Adding spheres resets the pair history, so build the
    /// scene before stepping it.
    fn close_staple(&mut self) {
        self.staples.first_sphere.push(self.particles.len() as u32);
        self.contacts.first = vec![0; self.particles.len() + 1];
        self.contacts.partner.clear();
        self.contacts.shear.clear();
    }

    /// Adds a staple of `shape` (wire mass shared equally by its spheres), bonds at rest.
    /// Returns its staple index.
    pub fn add_staple(&mut self, shape: &StapleShape, at: &Placement) -> usize {
        assert!(self.rigid.is_none(), "add staples before making them rigid");
        let shape_id = match self.staples.shapes.iter().position(|s| s == shape) {
            Some(k) => k,
            None => {
                self.staples.shapes.push(shape.clone());
                self.staples.shapes.len() - 1
            }
        } as u32;
        let staple = self.staples.len() as u32;
        let g = &shape.geometry;
        let sphere_mass = g.wire_mass(self.model.params.density) / shape.sphere_count() as f64;
        let radius = 0.5 * g.sphere_diameter;
        let base = self.particles.len();
        for body in &shape.sphere_positions {
            let arm = at.orientation.transform_vector(body);
            self.push_sphere(
                at.position + arm,
                at.velocity + at.angular_velocity.cross(&arm),
                at.orientation,
                at.angular_velocity,
                radius,
                sphere_mass,
                staple,
            );
        }
        for (k, &len) in shape.bond_rest_lengths.iter().enumerate() {
            let (i, j) = (base + k, base + k + 1);
            let stiffness = self.model.bond_stiffness(g.sphere_diameter, len);
            let p = &self.particles;
            let m_star = crate::bond::reduced(p.mass[i], p.mass[j]);
            let i_star = crate::bond::reduced(p.inertia[i], p.inertia[j]);
            let damping = stiffness.damping(self.model.params.bond_damping_ratio, m_star, i_star);
            let kin = p.bond_kinematics(i, j);
            self.bonds
                .push(Bond::at_rest(i as u32, j as u32, &kin, stiffness, damping));
        }
        self.staples.shape.push(shape_id);
        self.close_staple();
        staple as usize
    }

    /// Adds one unbonded sphere of the staples' material (its own one-sphere "staple").
    pub fn add_sphere(
        &mut self,
        position: Vector3<f64>,
        velocity: Vector3<f64>,
        radius: f64,
        mass: f64,
    ) -> usize {
        assert!(
            self.rigid.is_none(),
            "add spheres before making staples rigid"
        );
        let staple = self.staples.len() as u32;
        let index = self.particles.len();
        self.push_sphere(
            position,
            velocity,
            UnitQuaternion::identity(),
            Vector3::zeros(),
            radius,
            mass,
            staple,
        );
        self.staples.shape.push(u32::MAX);
        self.close_staple();
        index
    }

    /// Adds a boundary and returns its index.
    pub fn add_boundary(&mut self, boundary: Boundary) -> usize {
        self.boundaries.push(boundary);
        self.boundary_force.push(Vector3::zeros());
        self.forces_current = false;
        self.boundaries.len() - 1
    }

    /// The weight m·g of the first staple, N (0 without staples): the unit of the strength
    /// floors.
    pub fn staple_weight(&self) -> f64 {
        if self.staples.is_empty() {
            return 0.0;
        }
        let mass: f64 = self
            .staples
            .spheres(0)
            .map(|i| self.particles.mass[i])
            .sum();
        mass * self.model.gravity.norm()
    }

    /// Total linear momentum, kg·m/s.
    pub fn linear_momentum(&self) -> Vector3<f64> {
        let p = &self.particles;
        (0..p.len()).map(|i| p.mass[i] * p.velocity[i]).sum()
    }

    /// Total angular momentum about the origin (orbital + spin), kg·m²/s.
    pub fn angular_momentum(&self) -> Vector3<f64> {
        let p = &self.particles;
        (0..p.len())
            .map(|i| {
                p.mass[i] * p.position[i].cross(&p.velocity[i])
                    + p.inertia[i] * p.angular_velocity[i]
            })
            .sum()
    }
}
