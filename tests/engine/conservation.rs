//! Verification 5: energy conservation without dissipation; momentum without walls.

use crate::common::*;
use nalgebra::{UnitQuaternion, Vector3};
use tangle::boundary::{Boundary, Motion, Plane, Shape};
use tangle::energy::Energy;
use tangle::{Placement, Stepper, World};

/// A few staples dropped into a small open box.
pub fn box_scene(m: tangle::Model, staples: usize, seed: u64) -> World {
    let dt = default_dt(&m);
    let mut w = World::new(m, dt, 0.1e-3);
    let mut rng = Lcg(seed);
    for k in 0..staples {
        let q = UnitQuaternion::from_scaled_axis(
            Vector3::new(rng.next(), rng.next(), rng.next()) * 3.0,
        );
        let pos = Vector3::new(0.0, 0.0, 8e-3 + 14e-3 * k as f64)
            + Vector3::new(rng.next(), rng.next(), 0.0) * 2e-3;
        let v = Vector3::new(rng.next(), rng.next(), rng.next()) * 0.1;
        let wv = Vector3::new(rng.next(), rng.next(), rng.next()) * 20.0;
        w.add_staple(
            &staple(if k % 2 == 0 { 90.0 } else { 20.0 }),
            &Placement {
                position: pos,
                orientation: q,
                velocity: v,
                angular_velocity: wv,
            },
        );
    }
    box_walls(&mut w, 12e-3);
    w
}

/// A floor at z = 0 and four side walls at ±`half` (m) in x and y.
pub fn box_walls(w: &mut World, half: f64) {
    for (name, p, n) in [
        ("bottom", Vector3::zeros(), Vector3::z()),
        ("x_min", Vector3::new(-half, 0.0, 0.0), Vector3::x()),
        ("x_max", Vector3::new(half, 0.0, 0.0), -Vector3::x()),
        ("y_min", Vector3::new(0.0, -half, 0.0), Vector3::y()),
        ("y_max", Vector3::new(0.0, half, 0.0), -Vector3::y()),
    ] {
        w.add_boundary(Boundary::new(
            name,
            Shape::Plane(Plane::new(p, n)),
            Motion::Fixed,
        ));
    }
}

/// Small deterministic generator for test scenes (uniform in [-1, 1)).
pub struct Lcg(pub u64);
impl Lcg {
    /// Next value.
    pub fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

#[test]
fn energy_is_conserved_without_damping_or_friction() {
    let m = model(|p| {
        p.restitution = 1.0;
        p.bond_damping_ratio = 0.0;
        p.friction = 0.0;
    });
    let mut w = box_scene(m, 4, 7);
    let mut s = Stepper::new(&w);
    let e0 = Energy::of(&w).total();
    let (mut worst, mut ke_max, mut contact_max) = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..100 {
        s.run(&mut w, 1000);
        let e = Energy::of(&w);
        worst = worst.max((e.total() - e0).abs());
        ke_max = ke_max.max(e.kinetic + e.rotational);
        contact_max = contact_max.max(e.contact);
    }
    let rel = worst / ke_max;
    println!(
        "energy over 1e5 steps: max |ΔE| {worst:.3e} J, max kinetic {ke_max:.3e} J, relative {rel:.2e}, \
         max contact energy {contact_max:.2e} J, {} steps, {} rebuilds",
        w.step, s.neighbors.rebuilds
    );
    assert!(contact_max > 0.0, "the scene must exercise contacts");
    // Verlet's energy error is bounded and O((ω·dt)²) of the oscillating energies; 1e-3 of the
    // kinetic energy scale leaves room for the small-rotation gradient of the bending law.
    assert!(rel < 1e-3, "relative energy drift {rel:e}");
}

#[test]
fn momentum_is_conserved_without_walls() {
    let m = model(|p| p.gravity = 0.0);
    let dt = default_dt(&m);
    let mut w = World::new(m, dt, 0.1e-3);
    let q = UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 0.0, 0.4));
    w.add_staple(
        &staple(90.0),
        &Placement {
            // 20 mm apart: at ±4 mm the staples started interpenetrating, and the blow-up
            // that followed (stopped by the watch at step 500) conserved momentum too.
            position: Vector3::new(-10e-3, 0.0, 0.0),
            orientation: q,
            velocity: Vector3::new(0.3, 0.02, 0.0),
            angular_velocity: Vector3::new(0.0, 5.0, 30.0),
        },
    );
    w.add_staple(
        &staple(20.0),
        &Placement {
            position: Vector3::new(10e-3, 1e-3, 0.2e-3),
            orientation: q.inverse(),
            velocity: Vector3::new(-0.3, 0.0, 0.01),
            angular_velocity: Vector3::new(10.0, 0.0, -20.0),
        },
    );
    let (p0, l0) = (w.linear_momentum(), w.angular_momentum());
    let mut s = Stepper::new(&w);
    let v_staple0 = |w: &World| w.particles.velocity[..54].iter().sum::<Vector3<f64>>() / 54.0;
    let before = v_staple0(&w);
    s.run(&mut w, 60_000);
    assert!(s.failure().is_none(), "{:?}", s.failure());
    let touched = (v_staple0(&w) - before).norm() > 0.05;
    let (p1, l1) = (w.linear_momentum(), w.angular_momentum());
    println!(
        "momentum drift {:.2e}, angular momentum drift {:.2e}",
        (p1 - p0).norm() / p0.norm(),
        (l1 - l0).norm() / l0.norm()
    );
    assert!(touched, "the staples must collide");
    assert!((p1 - p0).norm() < 1e-12 * p0.norm().max(1e-9));
    assert!((l1 - l0).norm() < 1e-9 * l0.norm());
}
