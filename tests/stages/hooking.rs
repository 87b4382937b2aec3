//! Two hooked staples resist separation; two unhooked ones don't. Built by hand through
//! `Pluviation::initial`; gravity off, opposite pulling forces on the two staples.

use tangle::Stepper;
use tangle::scene::hooked_pair::{com_gap, pulled_apart};

/// Separation growth of the pair of `upright_over_flat(a_shift)` pulled apart by five staple
/// weights each over 100,000 steps.
fn separation_growth(a_shift: f64) -> f64 {
    let mut w = pulled_apart(a_shift, tangle::timestep::DEFAULT_SAFETY).unwrap();
    let g0 = com_gap(&w);
    let mut s = Stepper::new(&w);
    s.run(&mut w, 100_000);
    assert!(s.failure().is_none(), "{:?}", s.failure());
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
