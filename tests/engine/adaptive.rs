//! Adaptive staples (`src/adaptive/`, `src/step/adaptive.rs`): with no staple flexible they
//! step the bits of rigid staples, with every staple flexible those of the multi-rate step;
//! switching keeps momentum, follows the loads, and does not depend on the thread count.

use crate::common::*;
use crate::conservation::box_scene;
use crate::determinism::state_bits;
use nalgebra::{UnitQuaternion, Vector3};
use tangle::adaptive::{AdaptiveParams, Criterion};
use tangle::rigid::StapleModel;
use tangle::step::RigidPath;
use tangle::{Placement, Stepper, World};

const SUBSTEPS: u32 = 5;

/// Thresholds no load reaches: every staple stays as it is.
fn never() -> AdaptiveParams {
    AdaptiveParams {
        flexible_above: 1e9,
        rigid_below: 0.0,
        ..AdaptiveParams::default()
    }
}

/// `pairs` pairs of staples in free space (no gravity, no walls), 30 mm apart, spinning,
/// each of which meets head-on after ~4,000 steps of the contact step.
fn colliding_pairs(pairs: usize) -> World {
    let m = model(|p| p.gravity = 0.0);
    let mut w = World::new(m, default_dt(&m), 0.1e-3);
    let cases = [
        (-10e-3, 90.0, 0.3, Vector3::new(0.0, 5.0, 30.0)),
        (10e-3, 20.0, -0.3, Vector3::new(10.0, 0.0, -20.0)),
    ];
    for (k, (x, theta, v, spin)) in (0..pairs).flat_map(|k| cases.map(|c| (k, c))) {
        let y = 30e-3 * k as f64;
        w.add_staple(
            &staple(theta),
            &Placement {
                position: Vector3::new(x, y + 0.5e-3 * x.signum(), 0.0),
                orientation: UnitQuaternion::from_scaled_axis(Vector3::new(
                    0.0,
                    0.0,
                    0.4 * x.signum(),
                )),
                velocity: Vector3::new(v, 0.01, 0.0),
                angular_velocity: spin * (1.0 + 0.1 * k as f64),
            },
        );
    }
    w
}

/// Sphere pairs touching now (with tangential history).
fn touching_pairs(w: &World) -> usize {
    w.contacts.shear.iter().filter(|s| s.norm() > 0.0).count()
}

/// 12 staples thrown down into a small box, moving.
fn thrown() -> World {
    let mut w = box_scene(tangle::Model::paper(), 12, 5);
    w.particles.velocity.iter_mut().for_each(|v| v.z -= 1.5);
    w
}

#[test]
fn adaptive_staples_that_stay_rigid_step_the_bits_of_rigid_staples() {
    let mut a = colliding_pairs(1);
    let mut r = a.clone();
    a.make_adaptive(never(), SUBSTEPS).unwrap();
    r.set_staple_model(StapleModel::Rigid);
    // The same step and skin: the rigid world's own differ only by the fractions.
    r.dt = a.dt;
    r.skin = a.skin;
    assert_eq!(a.particles, r.particles, "the same rigid fit");
    let mut sa = Stepper::new(&a);
    let mut sr = Stepper::with_rigid_path(&r, RigidPath::Spheres);
    let before = a.particles.velocity[0];
    for _ in 0..12 {
        sa.run(&mut a, 1000);
        sr.run(&mut r, 1000);
        assert!(state_bits(&a) == state_bits(&r), "step {}", a.step);
    }
    assert!(sa.failure().is_none() && sr.failure().is_none());
    assert!(
        (a.particles.velocity[0] - before).norm() > 0.05,
        "the staples must collide"
    );
    assert_eq!(a.adaptive.as_ref().unwrap().flexible_count(), 0);
}

#[test]
fn adaptive_staples_that_stay_flexible_step_the_bits_of_the_multi_rate_step() {
    let mut a = thrown();
    a.make_adaptive(never(), SUBSTEPS).unwrap();
    let ad = a.adaptive.as_mut().unwrap();
    ad.flexible.iter_mut().for_each(|f| *f = true);
    let mut m = a.clone();
    m.adaptive = None;
    let mut sa = Stepper::new(&a);
    let mut sm = Stepper::new(&m);
    let mut touching = 0;
    for _ in 0..12 {
        sa.run(&mut a, 1000);
        sm.run(&mut m, 1000);
        assert!(state_bits(&a) == state_bits(&m), "step {}", a.step);
        touching += touching_pairs(&a);
    }
    assert!(sa.failure().is_none() && sm.failure().is_none());
    assert!(
        a.max_bond_strain > 0.0 && touching > 0,
        "bonds and contacts must act"
    );
    assert_eq!(a.adaptive.as_ref().unwrap().flexible_count(), 12);
}

/// Thresholds the thrown scene crosses both ways within a few thousand steps.
fn lively() -> AdaptiveParams {
    AdaptiveParams {
        flexible_above: 0.02,
        rigid_below: 0.02,
        quiet_checks: 3,
        check_every: 5,
        ..AdaptiveParams::default()
    }
}

/// Eight colliding pairs (1,728 spheres: passes split between threads), adaptive with
/// [`lively`] thresholds for 12,000 steps, then 500 steps in which every staple is quiet, on
/// `threads` threads, the thresholds measuring `criterion`.
fn switching(threads: usize, criterion: Criterion) -> World {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let mut w = colliding_pairs(8);
        let params = AdaptiveParams {
            criterion,
            ..lively()
        };
        w.make_adaptive(params, SUBSTEPS).unwrap();
        let mut s = Stepper::new(&w);
        s.run(&mut w, 12_000);
        // Ringing in free space, they never calm: then every staple quiet at once.
        let a = w.adaptive.as_mut().unwrap();
        a.params.rigid_below = 1e9;
        a.params.flexible_above = 1e9;
        s.run(&mut w, 500);
        assert!(s.failure().is_none(), "{:?}", s.failure());
        w
    })
}

#[test]
fn switching_staples_are_bit_identical_for_1_and_2_threads() {
    switching_is_bit_identical_for_1_and_2_threads(Criterion::Load);
}

#[test]
fn switching_staples_on_load_change_are_bit_identical_for_1_and_2_threads() {
    switching_is_bit_identical_for_1_and_2_threads(Criterion::LoadChange);
}

fn switching_is_bit_identical_for_1_and_2_threads(criterion: Criterion) {
    let one = switching(1, criterion);
    let a = one.adaptive.as_ref().unwrap();
    println!(
        "{} switches to flexible, {} to rigid, {} flexible at the end, {:.3e} J dropped",
        a.to_flexible,
        a.to_rigid,
        a.flexible_count(),
        a.kinetic_energy_dropped
    );
    assert!(
        a.to_flexible > 0 && a.to_rigid > 0,
        "switches both ways must happen"
    );
    let two = switching(2, criterion);
    assert!(
        state_bits(&one) == state_bits(&two),
        "2 threads differ from 1"
    );
    assert_eq!(one.adaptive, two.adaptive);
}

#[test]
fn switching_in_and_out_conserves_momentum() {
    let mut w = colliding_pairs(1);
    let (p0, l0) = (w.linear_momentum(), w.angular_momentum());
    w.make_adaptive(lively(), SUBSTEPS).unwrap();
    let (p1, l1) = (w.linear_momentum(), w.angular_momentum());
    assert!((p1 - p0).norm() < 1e-13 * p0.norm(), "rigid fit");
    assert!((l1 - l0).norm() < 1e-12 * l0.norm(), "rigid fit");
    let mut s = Stepper::new(&w);
    s.run(&mut w, 15_000);
    let flexible = w.adaptive.as_ref().unwrap().flexible_count();
    assert!(s.failure().is_none(), "{:?}", s.failure());
    // Then every staple quiet at once: the flexible ones turn rigid, mid-flight and ringing.
    let a = w.adaptive.as_mut().unwrap();
    a.params.rigid_below = 1e9;
    a.params.flexible_above = 1e9;
    s.run(&mut w, 500);
    let (p2, l2) = (w.linear_momentum(), w.angular_momentum());
    let a = w.adaptive.as_ref().unwrap();
    assert!(s.failure().is_none(), "{:?}", s.failure());
    assert!(
        flexible > 0 && a.flexible_count() == 0,
        "{flexible} flexible after the collision"
    );
    println!(
        "{} switches to flexible, {} to rigid; momentum drift {:.2e}, angular momentum drift {:.2e}",
        a.to_flexible,
        a.to_rigid,
        (p2 - p0).norm() / p0.norm(),
        (l2 - l0).norm() / l0.norm()
    );
    assert!(
        a.to_flexible > 0 && a.to_rigid > 0,
        "the collision must switch staples both ways"
    );
    assert!((p2 - p0).norm() < 1e-12 * p0.norm());
    assert!((l2 - l0).norm() < 1e-9 * l0.norm());
}

#[test]
fn a_loaded_staple_turns_flexible_an_unloaded_one_stays_rigid_and_it_turns_back_once_released() {
    // Two staples falling freely and spinning, far apart: the second is bent by external
    // loads (three-point bending of its crown: the corners pulled, the middle pushed), the
    // first carries nothing but its weight and its spin.
    let m = tangle::Model::paper();
    let mut w = World::new(m, default_dt(&m), 0.1e-3);
    for x in [-20e-3, 20e-3] {
        w.add_staple(
            &staple(90.0),
            &Placement {
                position: Vector3::new(x, 0.0, 0.0),
                orientation: UnitQuaternion::identity(),
                velocity: Vector3::zeros(),
                angular_velocity: Vector3::new(3.0, -2.0, 5.0),
            },
        );
    }
    let shape = staple(90.0);
    let first = w.staples.first_sphere[1] as usize;
    let (c1, c2) = (first + shape.corner1, first + shape.corner2);
    let middle = (c1 + c2) / 2;
    let f = 5e-3; // 5 mN: about 1.4 wire diameters of deflection
    w.particles.external_force[c1].z = 0.5 * f;
    w.particles.external_force[c2].z = 0.5 * f;
    w.particles.external_force[middle].z = -f;
    w.make_adaptive(AdaptiveParams::default(), SUBSTEPS)
        .unwrap();
    let mut s = Stepper::new(&w);
    s.run(&mut w, 50);
    assert!(s.failure().is_none(), "{:?}", s.failure());
    println!("dt {:.3e} s", w.dt);
    let a = w.adaptive.as_ref().unwrap();
    assert_eq!(a.flexible, vec![false, true], "{:?}", a.deflection);
    // Released, it springs back and rings (the bonds' damping acts on their own fast modes,
    // hardly on a leg's bending): a background drag calms it, and once quiet it turns rigid
    // again and gives up the kinetic energy of its vibration.
    w.particles
        .external_force
        .iter_mut()
        .for_each(|f| *f = Vector3::zeros());
    w.drag = 300.0;
    s.run(&mut w, 20_000);
    assert!(s.failure().is_none(), "{:?}", s.failure());
    let a = w.adaptive.as_ref().unwrap();
    println!(
        "switches to flexible {}, to rigid {}, kinetic energy dropped {:.3e} J",
        a.to_flexible, a.to_rigid, a.kinetic_energy_dropped
    );
    assert_eq!(a.flexible, vec![false, false], "{:?}", a.deflection);
    assert_eq!((a.to_flexible, a.to_rigid), (1, 1));
}

/// Distance (m) of staple `k`'s middle crown sphere from the line through its corners.
fn crown_sag(w: &World, k: usize) -> f64 {
    let shape = staple(90.0);
    let first = w.staples.first_sphere[k] as usize;
    let x = &w.particles.position;
    let (a, b) = (x[first + shape.corner1], x[first + shape.corner2]);
    let m = x[first + (shape.corner1 + shape.corner2) / 2];
    let axis = (b - a).normalize();
    let r = m - a;
    (r - axis * r.dot(&axis)).norm()
}

#[test]
fn on_load_change_a_steadily_loaded_staple_stays_rigid_and_a_changed_load_turns_it_flexible() {
    // One staple in free space, its crown in three-point bending (corners pushed one way,
    // the middle the other) from the start: the `load` criterion makes it flexible within a
    // few checks (the test above), `load_change` keeps it rigid, since the load it was frozen
    // under does not change.
    let m = model(|p| p.gravity = 0.0);
    let mut w = World::new(m, default_dt(&m), 0.1e-3);
    w.add_staple(
        &staple(90.0),
        &Placement {
            position: Vector3::zeros(),
            orientation: UnitQuaternion::identity(),
            velocity: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
        },
    );
    let shape = staple(90.0);
    let (c1, c2) = (shape.corner1, shape.corner2);
    let middle = (c1 + c2) / 2;
    let bend = |w: &mut World, f: f64| {
        let e = &mut w.particles.external_force;
        e[c1].z = 0.5 * f;
        e[c2].z = 0.5 * f;
        e[middle].z = -f;
    };
    let f = 5e-3; // about 1.4 wire diameters of deflection, on the criterion's scale
    bend(&mut w, f);
    let straight = crown_sag(&w, 0);
    let params = AdaptiveParams {
        criterion: Criterion::LoadChange,
        ..AdaptiveParams::default()
    };
    w.make_adaptive(params, SUBSTEPS).unwrap();
    w.drag = 300.0;
    let mut s = Stepper::new(&w);
    s.run(&mut w, 500);
    let a = w.adaptive.as_ref().unwrap();
    assert_eq!(a.flexible, vec![false], "{:?}", a.deflection);
    assert!(
        !a.reference.is_empty(),
        "the first check takes the references"
    );
    // The load doubled: the change is the first load's again, past the threshold.
    bend(&mut w, 2.0 * f);
    s.run(&mut w, 30);
    let a = w.adaptive.as_ref().unwrap();
    assert_eq!(a.flexible, vec![true], "{:?}", a.deflection);
    // Held, the staple bends under it and calms (the drag); once its load has kept steady
    // for the quiet checks it is frozen as it is, bent.
    s.run(&mut w, 40_000);
    assert!(s.failure().is_none(), "{:?}", s.failure());
    let a = w.adaptive.as_ref().unwrap();
    assert_eq!(a.flexible, vec![false], "{:?}", a.deflection);
    assert_eq!((a.to_flexible, a.to_rigid), (1, 1));
    let sag = crown_sag(&w, 0);
    println!("crown sag: straight {straight:.3e} m, frozen under 10 mN {sag:.3e} m");
    assert!(
        sag - straight > 1e-6,
        "frozen bent: {sag:e} against {straight:e}"
    );
    // Still frozen bent a while on, under the same load.
    s.run(&mut w, 2_000);
    assert_eq!(w.adaptive.as_ref().unwrap().flexible, vec![false]);
    assert!((crown_sag(&w, 0) - sag).abs() < 1e-9);
    // Eased back to the first load (not released: the watch bounds the kinetic energy by the
    // work the external forces present could do), the change is past the threshold again.
    bend(&mut w, f);
    s.run(&mut w, 30);
    let a = w.adaptive.as_ref().unwrap();
    assert_eq!(a.flexible, vec![true], "{:?}", a.deflection);
    assert!(s.failure().is_none(), "{:?}", s.failure());
}
