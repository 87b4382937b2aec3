//! Multi-rate steps (`src/multi_rate.rs`): the split integrator keeps what velocity Verlet
//! keeps — energy without dissipation, momentum without walls, the same bits for any thread
//! count — at a contact step several times the single-rate one.

use crate::common::*;
use crate::conservation::box_scene;
use crate::determinism::state_bits;
use nalgebra::{UnitQuaternion, Vector3};
use tangle::energy::Energy;
use tangle::{Placement, Stepper, World};

const SUBSTEPS: u32 = 4;

#[test]
fn energy_is_conserved_with_bond_substeps() {
    let m = model(|p| {
        p.restitution = 1.0;
        p.bond_damping_ratio = 0.0;
        p.friction = 0.0;
    });
    let mut w = box_scene(m, 4, 7);
    let single = tangle::timestep::dt_for(&w.model, &w.staples.shapes, Default::default());
    w.set_bond_substeps(SUBSTEPS);
    assert_eq!(
        w.dt,
        SUBSTEPS as f64 * single,
        "four single-rate steps per step"
    );
    let mut s = Stepper::new(&w);
    let e0 = Energy::of(&w).total();
    let (mut worst, mut ke_max, mut contact_max, mut bond_max) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    // The conservation test's 1e5 single-rate steps of simulated time.
    for _ in 0..100 {
        s.run(&mut w, 1000 / SUBSTEPS as u64);
        let e = Energy::of(&w);
        worst = worst.max((e.total() - e0).abs());
        ke_max = ke_max.max(e.kinetic + e.rotational);
        contact_max = contact_max.max(e.contact);
        bond_max = bond_max.max(e.bond);
    }
    let rel = worst / ke_max;
    println!(
        "energy over {} steps of {:.3e} s: max |ΔE| {worst:.3e} J, max kinetic {ke_max:.3e} J, \
         relative {rel:.2e}, max contact energy {contact_max:.2e} J, max bond energy {bond_max:.2e} J",
        w.step, w.dt
    );
    assert!(
        contact_max > 0.0 && bond_max > 0.0,
        "the scene must exercise contacts and bonds"
    );
    // The single-rate test's bound: the split costs no more than the step it replaces.
    assert!(rel < 1e-3, "relative energy drift {rel:e}");
}

#[test]
fn momentum_is_conserved_with_bond_substeps() {
    let m = model(|p| p.gravity = 0.0);
    let mut w = World::new(m, default_dt(&m), 0.1e-3);
    // 20 mm apart: closer, the two staples start interpenetrating, and the blow-up that
    // follows conserves momentum too (the watch stopped it at step ~500 before this was checked).
    for (x, theta, v, spin) in [
        (-10e-3, 90.0, 0.3, Vector3::new(0.0, 5.0, 30.0)),
        (10e-3, 20.0, -0.3, Vector3::new(10.0, 0.0, -20.0)),
    ] {
        w.add_staple(
            &staple(theta),
            &Placement {
                position: Vector3::new(x, 0.5e-3 * x.signum(), 0.0),
                orientation: UnitQuaternion::from_scaled_axis(Vector3::new(
                    0.0,
                    0.0,
                    0.4 * x.signum(),
                )),
                velocity: Vector3::new(v, 0.01, 0.0),
                angular_velocity: spin,
            },
        );
    }
    w.set_bond_substeps(SUBSTEPS);
    let (p0, l0) = (w.linear_momentum(), w.angular_momentum());
    let v_staple0 = |w: &World| w.particles.velocity[..54].iter().sum::<Vector3<f64>>() / 54.0;
    let before = v_staple0(&w);
    let mut s = Stepper::new(&w);
    s.run(&mut w, 15_000);
    assert!(s.failure().is_none(), "{:?}", s.failure());
    let (p1, l1) = (w.linear_momentum(), w.angular_momentum());
    println!(
        "momentum drift {:.2e}, angular momentum drift {:.2e}",
        (p1 - p0).norm() / p0.norm(),
        (l1 - l0).norm() / l0.norm()
    );
    assert!(
        (v_staple0(&w) - before).norm() > 0.05,
        "the staples must collide"
    );
    assert!((p1 - p0).norm() < 1e-12 * p0.norm().max(1e-9));
    assert!((l1 - l0).norm() < 1e-9 * l0.norm());
}

/// 24 staples thrown down into a box (enough for several runs of whole staples, `gather.rs`),
/// stepped 12,000 multi-rate steps on `threads` threads, contacts on the spheres' mean motion
/// if `mean`; the world and at how many of 12 checks pair contacts were touching.
fn thrown_down(threads: usize, mean: bool) -> (World, usize) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let mut w = box_scene(tangle::Model::paper(), 24, 11);
        w.particles.velocity.iter_mut().for_each(|v| v.z -= 1.5);
        w.set_bond_substeps(SUBSTEPS);
        w.model.params.multi_rate_mean_contacts = mean;
        let mut s = Stepper::new(&w);
        let mut touching = 0;
        for _ in 0..12 {
            s.run(&mut w, 1000);
            touching += w.contacts.shear.iter().any(|x| x.norm() > 0.0) as usize;
        }
        (w, touching)
    })
}

#[test]
fn bond_substeps_are_bit_identical_for_1_2_and_3_threads() {
    let (one, touching) = thrown_down(1, false);
    println!("pair contacts at {touching} of 12 chunk ends");
    assert!(touching > 0, "the scene must hold pair contacts");
    for threads in [2, 3] {
        let other = thrown_down(threads, false).0;
        assert!(
            state_bits(&one) == state_bits(&other),
            "{threads} threads differ from 1"
        );
    }
}

#[test]
fn contacts_on_the_mean_motion_are_bit_identical_for_1_and_2_threads_and_change_the_step() {
    let (one, touching) = thrown_down(1, true);
    assert!(touching > 0, "the scene must hold pair contacts");
    assert!(
        state_bits(&one) == state_bits(&thrown_down(2, true).0),
        "2 threads differ from 1"
    );
    assert!(
        state_bits(&one) != state_bits(&thrown_down(1, false).0),
        "the contacts' view of the motion changes the step"
    );
}
