//! The engine watches itself: each failure is forced and must stop the run at once with the
//! step, the cause, the offending staple and a smaller time step to try.

use crate::common::*;
use nalgebra::{UnitQuaternion, Vector3};
use tangle::watch::Cause;
use tangle::{Placement, Stepper, World};

/// Two free staples (gravity off) at rest, dt = `fraction` × the critical step.
fn pair(fraction: f64) -> World {
    let m = model(|p| p.gravity = 0.0);
    let shape = staple(90.0);
    let dt = fraction * tangle::timestep::limits(&m, std::slice::from_ref(&shape), 1.0).critical();
    let mut w = World::new(m, dt, 0.1e-3);
    for k in 0..2 {
        w.add_staple(
            &shape,
            &Placement::at_rest(
                Vector3::new(0.0, 0.0, 0.01 * k as f64),
                UnitQuaternion::identity(),
            ),
        );
    }
    w
}

#[test]
fn a_nan_stops_the_run_naming_the_staple() {
    let mut w = pair(0.25);
    w.particles.velocity[54 + 7] = Vector3::new(f64::NAN, 0.0, 0.0);
    let mut s = Stepper::new(&w);
    s.run(&mut w, 5000);
    let f = s.failure().expect("the NaN is caught").clone();
    println!("{f}");
    assert!(matches!(f.cause, Cause::NonFinite(_)), "{f}");
    assert_eq!(f.staple, 1);
    assert!(f.step <= 500, "caught at the first check, step {}", f.step);
    assert!(f.suggested_dt < w.dt);
    let msg = f.to_string();
    assert!(msg.contains("step") && msg.contains("staple 1") && msg.contains("time step"));
    // Stepping stays stopped while the failure is pending.
    let step = w.step;
    s.run(&mut w, 100);
    assert_eq!(w.step, step);
}

#[test]
fn a_sphere_leaving_the_domain_stops_the_run() {
    let mut w = pair(0.25);
    // Staple 0 shot off at 200 m/s: 1 m beyond the start's box within ~5 ms.
    for i in 0..54 {
        w.particles.velocity[i] = Vector3::new(200.0, 0.0, 0.0);
    }
    let mut s = Stepper::new(&w);
    s.run(&mut w, 20_000);
    let f = s.failure().expect("the escape is caught");
    println!("{f}");
    assert!(matches!(f.cause, Cause::Escaped(_)), "{f}");
    assert_eq!(f.staple, 0);
}

#[test]
fn an_overstrained_bond_stops_the_run() {
    let mut w = pair(0.25);
    // Strain the crown's middle bonds of staple 1 by 60 %: sphere 54 + 27 pulled along x.
    w.particles.position[54 + 27].x += 0.6 * 0.45e-3;
    let mut s = Stepper::new(&w);
    s.watch.every = 1;
    s.run(&mut w, 10);
    let f = s.failure().expect("the strain is caught");
    println!("{f}");
    match f.cause {
        Cause::BondStrain { strain, bound, .. } => assert!(strain.abs() > bound),
        ref c => panic!("wrong cause {c:?}"),
    }
    assert_eq!(f.staple, 1);
}

#[test]
fn kinetic_energy_growing_without_input_stops_the_run() {
    // Three times the critical step: bond modes grow without bound.
    let mut w = pair(3.0);
    for (i, v) in w.particles.velocity.iter_mut().enumerate() {
        *v = Vector3::new(1e-3 * ((i * 7919) % 13) as f64 / 13.0, 0.0, 0.0);
    }
    let mut s = Stepper::new(&w);
    s.watch.max_bond_strain = f64::INFINITY;
    s.run(&mut w, 100_000);
    let f = s.failure().expect("the blow-up is caught");
    println!("{f}");
    assert!(
        matches!(f.cause, Cause::EnergyGrowth { .. } | Cause::NonFinite(_)),
        "{f}"
    );
    assert!(f.step < 100_000);
    // At the default step the same start runs on untroubled.
    let mut w = pair(0.25);
    for (i, v) in w.particles.velocity.iter_mut().enumerate() {
        *v = Vector3::new(1e-3 * ((i * 7919) % 13) as f64 / 13.0, 0.0, 0.0);
    }
    let mut s = Stepper::new(&w);
    s.run(&mut w, 20_000);
    assert!(s.failure().is_none(), "{:?}", s.failure());
}
