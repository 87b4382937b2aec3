//! Rigid staples: a free asymmetric top, exact switching, and agreement with flexible staples
//! where the bonds should not matter.

use crate::common::*;
use crate::conservation::box_scene;
use nalgebra::{UnitQuaternion, Vector3};
use tangle::boundary::{Boundary, Motion, Plane, Shape};
use tangle::rigid::{SphereUpdate, StapleModel};
use tangle::{Placement, Stepper, World};

/// One paper staple spinning in free space about an axis close to its intermediate principal
/// axis (the unstable one), with a centre-of-mass drift.
fn spinning_staple() -> World {
    let m = model(|p| p.gravity = 0.0);
    let mut w = World::new(m, 1.0, 0.1e-3);
    w.add_staple(
        &staple(90.0),
        &Placement {
            position: Vector3::new(0.01, -0.02, 0.03),
            orientation: UnitQuaternion::from_euler_angles(0.4, -0.9, 0.2),
            velocity: Vector3::new(0.1, -0.05, 0.2),
            angular_velocity: Vector3::zeros(),
        },
    );
    w.set_staple_model(StapleModel::Rigid);
    let b = w.rigid.as_mut().unwrap();
    // ω mostly along the intermediate axis (body y), 200 rad/s, a little on the others.
    let w_body = Vector3::new(4.0, 200.0, 3.0);
    let l_body = b.principal_inertia[0].component_mul(&w_body);
    b.angular_momentum[0] = b.orientation[0].transform_vector(&l_body);
    b.place_spheres(&mut w.particles, SphereUpdate::Motion);
    w
}

fn pair_distances(w: &World) -> Vec<f64> {
    let x = &w.particles.position;
    (0..x.len())
        .flat_map(|i| (i + 1..x.len()).map(move |j| (x[i] - x[j]).norm()))
        .collect()
}

#[test]
fn free_asymmetric_staple_conserves_energy_and_angular_momentum() {
    let mut w = spinning_staple();
    let (e0, l0, p0) = (
        tangle::energy::kinetic_energy(&w),
        w.angular_momentum(),
        w.linear_momentum(),
    );
    let d0 = pair_distances(&w);
    // Time step: 1/200 of the spin period (contacts set the step in a scene; here there are
    // none, so choose it for the rotation).
    let period = 2.0 * std::f64::consts::PI / 200.0;
    w.dt = period / 200.0;
    let mut s = Stepper::new(&w);
    let mut worst = 0.0f64;
    let body_inertia = w.rigid.as_ref().unwrap().principal_inertia[0];
    // 60 spin periods: the intermediate-axis instability flips the staple several times.
    let mut flips = 0;
    let mut last_sign = 1.0;
    for _ in 0..60 * 200 / 100 {
        s.run(&mut w, 100);
        let e = tangle::energy::kinetic_energy(&w);
        worst = worst.max((e / e0 - 1.0).abs());
        let b = w.rigid.as_ref().unwrap();
        let w_body = b.orientation[0]
            .inverse_transform_vector(&b.angular_momentum[0])
            .component_div(&body_inertia);
        if w_body.y.signum() != last_sign {
            flips += 1;
            last_sign = w_body.y.signum();
        }
    }
    println!("free staple: energy error {worst:.2e}, {flips} flips of the intermediate axis");
    assert!(
        flips >= 2,
        "the intermediate-axis motion must flip ({flips})"
    );
    assert!(worst < 1e-3, "energy error {worst:e}");
    // The body's ½MV² + ½ωᵀIω equals the spheres' kinetic energy: the inertia tensor from the
    // spheres (their spin included) is the one the spheres carry.
    let body = w.rigid.as_ref().unwrap().kinetic_energy();
    let spheres = tangle::energy::kinetic_energy(&w);
    assert!(
        (body / spheres - 1.0).abs() < 1e-12,
        "{body:e} vs {spheres:e}"
    );
    // Sphere-summed momenta: the rigid reduction and placement lose nothing.
    let l = w.angular_momentum();
    let p = w.linear_momentum();
    assert!((l - l0).norm() < 1e-9 * l0.norm(), "{l:?} vs {l0:?}");
    assert!((p - p0).norm() < 1e-12 * p0.norm());
    // The spheres kept their shape.
    let d = pair_distances(&w);
    let strain = d
        .iter()
        .zip(&d0)
        .map(|(a, b)| (a / b - 1.0).abs())
        .fold(0.0, f64::max);
    assert!(strain < 1e-12, "pair distance changed by {strain:e}");
}

#[test]
fn rigid_to_flexible_is_exact_and_back_conserves_momenta() {
    let mut w = box_scene(tangle::Model::paper(), 3, 5);
    w.set_staple_model(StapleModel::Rigid);
    let mut s = Stepper::new(&w);
    s.run(&mut w, 3000);
    let before = w.particles.clone();
    assert!(w.set_staple_model(StapleModel::Flexible).is_none());
    // Nothing moved, and the bonds carry no force: the rigid motion kept their rest state.
    assert_eq!(before, w.particles);
    assert_eq!(
        w.dt,
        tangle::timestep::dt_for(
            &w.model,
            &w.staples.shapes,
            tangle::rigid::StapleModel::Flexible
        )
    );
    let mut s = Stepper::new(&w);
    s.compute_forces(&mut w);
    let bond_energy = tangle::energy::Energy::of(&w).bond;
    assert!(
        bond_energy < 1e-18,
        "bond energy after rigid motion {bond_energy:e} J"
    );

    // Flexible again for a while (the bonds vibrate), then rigid: positions are kept to round-off,
    // momentum and angular momentum of each staple are conserved, the residual is reported.
    s.run(&mut w, 3000);
    let (x, p0, l0) = (
        w.particles.position.clone(),
        w.linear_momentum(),
        w.angular_momentum(),
    );
    let r = w.set_staple_model(StapleModel::Rigid).unwrap();
    let moved = x
        .iter()
        .zip(&w.particles.position)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    assert!(moved < 1e-17 && moved == r.position_max, "{moved:e}");
    assert!((w.linear_momentum() - p0).norm() <= 1e-12 * p0.norm().max(1e-12));
    assert!((w.angular_momentum() - l0).norm() <= 1e-12 * l0.norm().max(1e-15));
    println!("flexible → rigid residual: {r:?}");
    assert!(r.velocity_rms > 0.0 && r.kinetic_energy_lost >= 0.0);
}

#[test]
fn rigid_staple_stands_on_its_legs_at_the_flexible_height() {
    // A θ = 90° staple dropped legs down on a floor comes to rest standing on its leg tips:
    // with bonds as stiff as the paper's, the flexible rest height differs from the rigid one
    // by the legs' compression under the staple's weight, a tiny fraction of a diameter.
    let settle = |model: StapleModel| {
        let m = tangle::Model::paper();
        let mut w = World::new(m, default_dt(&tangle::Model::paper()), 0.1e-3);
        // Body −y (the legs) to world −z.
        let q = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.5 * std::f64::consts::PI);
        w.add_staple(
            &staple(90.0),
            &Placement::at_rest(Vector3::new(0.0, 0.0, 5e-3), q),
        );
        w.add_boundary(Boundary::new(
            "bottom",
            Shape::Plane(Plane {
                point: Vector3::zeros(),
                normal: Vector3::z(),
            }),
            Motion::Fixed,
        ));
        w.set_staple_model(model);
        w.drag = 30.0;
        let mut s = Stepper::new(&w);
        let steps = (0.15 / w.dt) as u64;
        s.run(&mut w, steps);
        assert!(s.failure().is_none());
        let z = &w.particles.position;
        let com = z.iter().map(|x| x.z).sum::<f64>() / z.len() as f64;
        let top = z.iter().map(|x| x.z).fold(f64::MIN, f64::max);
        // Still standing: the crown is a leg's length above the floor.
        assert!(top > 5e-3, "{model:?} staple fell over (top at {top:e} m)");
        (com, max_speed(&w), steps)
    };
    let (flex, v_flex, n_flex) = settle(StapleModel::Flexible);
    let (rigid, v_rigid, n_rigid) = settle(StapleModel::Rigid);
    println!(
        "rest height: flexible {flex:.6e} m ({n_flex} steps), rigid {rigid:.6e} m ({n_rigid} steps)"
    );
    assert!(v_flex < 1e-3 && v_rigid < 1e-3, "{v_flex} {v_rigid}");
    assert!(n_rigid * 4 < n_flex, "rigid staples take a larger step");
    let d = 0.45e-3;
    assert!((flex - rigid).abs() < 0.02 * d, "{flex} vs {rigid}");
}
