//! Tensile pull of a small bed: the force starts from the relaxed bed's residual level and rises
//! once the rods drag staples, snapshots come at the requested u/L.
//!
//! Not tested here: that the two rod sets' forces agree at quasi-static rates. Ten loose staples
//! do not form a connected bundle (each rod set drags its own staples over the floor), so they
//! cannot agree; a 40-staple bed does to about 20 % (see the issue notes), at a run time too long
//! for `make test`.

use crate::bed;
use tangle::stage::{Pull, Settling};

#[test]
fn pull_force_rises_once_the_rods_drag_staples() {
    let (settled, _) = bed::settled();
    let mut w = settled.clone();
    let pull = Pull {
        container: bed::container(),
        relax: Settling {
            fraction: 1e-2,
            check_interval: 1000,
            checks: 3,
            max_time: 0.1,
        },
        inset: 4e-3,
        insert_time: 0.01,
        speed: 0.02,
        max_extension_ratio: 0.5,
        sample_every: 0.01,
        snapshots: vec![0.25, 0.5],
        ..Default::default()
    };
    let mut snaps = Vec::new();
    let rec = pull.run(&mut w, |r, w| snaps.push((r, w.particles.len())));
    assert_eq!(
        snaps.iter().map(|s| s.0).collect::<Vec<_>>(),
        vec![0.25, 0.5]
    );
    let n = rec.force.len();
    let f0 = rec.force[0];
    let fmax = rec.force.iter().cloned().fold(0.0, f64::max);
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (l, r) = (
        mean(&rec.force_left[n / 2..]),
        mean(&rec.force_right[n / 2..]),
    );
    println!(
        "L = {:.1} mm, {} samples: F(0) = {f0:.3e} N, max {fmax:.3e} N, second-half means left {l:.3e}, right {r:.3e}",
        rec.separation * 1e3,
        n
    );
    let weight = 10.0 * 2.98e-5 * 9.81;
    assert!(
        f0.abs() < 0.3 * fmax,
        "force before the rods move {f0:e} N vs peak {fmax:e} N"
    );
    assert!(
        fmax > 0.05 * weight,
        "rods must engage the bed: max {fmax:e} N"
    );
    assert!(
        l > 0.0 && r > 0.0,
        "both rod sets are held back by staples: {l:e}, {r:e}"
    );
}
