//! Pluviation settles with every staple inside the container; failing to settle is an error.

use crate::bed;
use tangle::stage::{Pluviation, Settling};

#[test]
fn small_pluviation_settles_inside_the_container() {
    let (world, rec) = bed::settled();
    println!(
        "settled after {:.3} s ({} steps): bed height {:.2} mm, packing fraction {:.3}",
        world.time,
        rec.steps,
        rec.bed_height * 1e3,
        rec.packing_fraction
    );
    let p = &world.particles;
    let c = bed::container();
    for i in 0..p.len() {
        assert!(
            c.contains(&p.position[i], p.radius[i]),
            "sphere {i} at {:?}",
            p.position[i]
        );
    }
    // Settled means below the criterion (1 % of m·g·d per staple) and far below the fall.
    let ke = &rec.settle.kinetic_per_staple;
    let peak = ke.iter().cloned().fold(0.0, f64::max);
    let s = bed::stage();
    let m = tangle::Model::paper();
    let staple_weight_d =
        s.staple.wire_mass(m.params.density) * m.params.gravity * s.staple.sphere_diameter;
    let last = *ke.last().unwrap();
    println!(
        "kinetic energy per staple: last {last:.3e} J, peak {peak:.3e} J, criterion {:.3e} J",
        s.settling.fraction * staple_weight_d
    );
    assert!(last < s.settling.fraction * staple_weight_d);
    assert!(last < 1e-2 * peak, "the fall's energy is dissipated");
    assert!(rec.bed_height < 15e-3 && rec.bed_height > 1e-3);
    assert!(rec.packing_fraction > 0.005 && rec.packing_fraction < 0.6);
}

#[test]
fn pluviation_that_cannot_settle_in_time_is_an_error() {
    let stage = Pluviation {
        staples: 4,
        settling: Settling {
            max_time: 2e-3,
            ..Settling::default()
        },
        ..bed::stage()
    };
    let mut world = stage.build(tangle::Model::paper()).unwrap();
    let e = stage.settle(&mut world).unwrap_err();
    assert!(e.to_string().contains("did not settle"), "{e}");
}
