//! Verification 4: a staple lying on a plane under tilted gravity sticks below tan α = μ and
//! slides above, with acceleration g·(sin α − μ·cos α).

use crate::common::*;
use nalgebra::{UnitQuaternion, Vector3};
use tangle::boundary::{Boundary, Motion, Plane, Shape};
use tangle::{Placement, Stepper, World};

/// Settles a flat staple on z = 0, tilts gravity by α and returns (mean x-acceleration, x-drift).
fn slide(tan_alpha: f64) -> (f64, f64) {
    slide_stepped(tan_alpha, 1, false)
}

/// [`slide`] with the tilted part on the multi-rate step of `substeps` bond sub-steps
/// (`mean`: contacts on the mean motion), over the same simulated time.
fn slide_stepped(tan_alpha: f64, substeps: u32, mean: bool) -> (f64, f64) {
    let m = model(|p| {
        p.bond_damping_ratio = 0.3;
        p.multi_rate_mean_contacts = mean;
    });
    let dt = default_dt(&m);
    let mut w = World::new(m, dt, 0.1e-3);
    let r = 0.225e-3;
    w.add_staple(
        &staple(90.0),
        &Placement::at_rest(Vector3::new(0.0, 0.0, r + 1e-7), UnitQuaternion::identity()),
    );
    w.add_boundary(Boundary::new(
        "floor",
        Shape::Plane(Plane::new(Vector3::zeros(), Vector3::z())),
        Motion::Fixed,
    ));
    w.drag = 300.0;
    let mut s = Stepper::new(&w);
    s.run(&mut w, 40_000);
    w.drag = 0.0;
    let g = w.model.params.gravity;
    let alpha = tan_alpha.atan();
    w.model.gravity = Vector3::new(g * alpha.sin(), 0.0, -g * alpha.cos());
    let com = |w: &World| {
        w.particles.position.iter().map(|x| x.x).sum::<f64>() / w.particles.len() as f64
    };
    let vcom = |w: &World| {
        w.particles.velocity.iter().map(|v| v.x).sum::<f64>() / w.particles.len() as f64
    };
    let x0 = com(&w);
    w.set_bond_substeps(substeps);
    let mut s = Stepper::new(&w);
    // The same simulated time whatever the step (a capped multi-rate step is under n×).
    let steps = |k: u64| (k as f64 * dt / w.dt).round() as u64;
    let (load, measure) = (steps(5_000), steps(30_000));
    // Let the tangential springs load (a few contact periods), then measure over 20 ms.
    s.run(&mut w, load);
    let (t1, v1) = (w.time, vcom(&w));
    s.run(&mut w, measure);
    let (t2, v2) = (w.time, vcom(&w));
    ((v2 - v1) / (t2 - t1), com(&w) - x0)
}

#[test]
fn staple_sticks_below_the_friction_angle() {
    let (accel, drift) = slide(0.8 * 0.3);
    println!("tan α = 0.24: acceleration {accel:.3e} m/s², drift {drift:.3e} m");
    // Elastic creep of the tangential springs is ~μ·m·g/k_t ~ 1e-8 m; sliding for 25 ms would be ~1e-4 m.
    assert!(drift.abs() < 1e-7, "drift {drift}");
    assert!(accel.abs() < 1e-3);
}

#[test]
fn staple_slides_above_the_friction_angle_at_the_coulomb_rate() {
    let tan_alpha: f64 = 1.25 * 0.3;
    let (accel, drift) = slide(tan_alpha);
    let alpha = tan_alpha.atan();
    let expected = 9.81 * (alpha.sin() - 0.3 * alpha.cos());
    println!("tan α = 0.375: acceleration {accel:.4} m/s² vs {expected:.4}, drift {drift:.3e}");
    assert!(drift > 1e-5);
    // The normal load is shared by 54 vibrating contacts: 2 % covers its fluctuation.
    assert!(
        (accel / expected - 1.0).abs() < 0.02,
        "acceleration {accel} vs {expected}"
    );
}

/// The multi-rate step (issue 19) keeps Coulomb friction: on its longer contact step, plain
/// and with contacts on the mean motion, the staple sticks below the friction angle and
/// slides above it at the rate of the single-rate step (so the adaptive staples' stronger
/// 100-staple pulls are not a wrong friction law).
#[test]
fn the_multi_rate_step_sticks_and_slides_as_the_single_rate_one() {
    let tan_alpha: f64 = 1.25 * 0.3;
    let alpha = tan_alpha.atan();
    let expected = 9.81 * (alpha.sin() - 0.3 * alpha.cos());
    // Plain sub-steps alias the bonds' oscillation into the tangential springs: the sticking
    // staple creeps ~8x the single-rate 1.7e-8 m (still no slide); the mean motion removes it.
    for (substeps, mean, creep) in [(4, false, 1e-6), (5, true, 1e-7)] {
        let (accel, drift) = slide_stepped(0.8 * 0.3, substeps, mean);
        println!(
            "n = {substeps}, mean {mean}, tan α = 0.24: {accel:.3e} m/s², drift {drift:.3e} m"
        );
        assert!(
            drift.abs() < creep && accel.abs() < 1e-3,
            "{substeps}: sticks"
        );
        let (accel, drift) = slide_stepped(tan_alpha, substeps, mean);
        println!("n = {substeps}, mean {mean}, tan α = 0.375: {accel:.4} m/s² vs {expected:.4}");
        assert!(drift > 1e-5);
        assert!(
            (accel / expected - 1.0).abs() < 0.02,
            "{substeps}: acceleration {accel} vs {expected}"
        );
    }
}
