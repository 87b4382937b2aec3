//! Two hooked staples resist separation; two unhooked ones don't. Built by hand through
//! `Pluviation::initial`; gravity off, opposite pulling forces on the two staples.

use nalgebra::Vector3;
use tangle::geometry::StapleGeometry;
use tangle::stage::Pluviation;

#[path = "../common/hooked_pair.rs"]
mod hooked_pair;
use tangle::{ModelParams, Stepper};

/// Separation growth of the pair of `hooked_pair::upright_over_flat(a_shift)` pulled apart.
fn separation_growth(a_shift: f64) -> f64 {
    let stage = Pluviation {
        initial: hooked_pair::upright_over_flat(a_shift),
        ..Default::default()
    };
    let model = tangle::Model::new(
        ModelParams {
            gravity: 0.0,
            ..Default::default()
        },
        StapleGeometry::default(),
    )
    .unwrap();
    let mut w = stage.build(model).unwrap();
    // Free space: the container would stop the unhooked staple.
    w.boundaries.iter_mut().for_each(|b| b.active = false);
    let per_sphere = 5.0 * 2.98e-5 * 9.81 / 54.0;
    for i in 0..54 {
        w.particles.external_force[i] = Vector3::new(-per_sphere, 0.0, 0.0);
        w.particles.external_force[54 + i] = Vector3::new(per_sphere, 0.0, 0.0);
    }
    let com_gap = |w: &tangle::World| {
        let p = &w.particles.position;
        (p[54..].iter().map(|x| x.x).sum::<f64>() - p[..54].iter().map(|x| x.x).sum::<f64>()) / 54.0
    };
    let g0 = com_gap(&w);
    let mut s = Stepper::new(&w);
    s.run(&mut w, 100_000);
    com_gap(&w) - g0
}

#[test]
fn hooked_staples_resist_separation_unhooked_do_not() {
    let hooked = separation_growth(-3.0e-3);
    let free = separation_growth(-9.5e-3);
    println!(
        "separation growth under 5 staple weights: hooked {:.2} mm, unhooked {:.1} mm",
        hooked * 1e3,
        free * 1e3
    );
    // Hooked: A's leg travels ~2.7 mm to B's crown and stops. Free: 98 m/s² relative for 68 ms.
    assert!(hooked < 4e-3, "hooked pair separated by {hooked}");
    assert!(free > 100e-3, "unhooked pair only separated by {free}");
}
