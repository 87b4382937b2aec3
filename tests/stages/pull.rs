//! Tensile pull of a small bed: the force starts from the relaxed bed's residual level and rises
//! once the rods drag staples, snapshots come at the requested u/L; and on a connected bundle of
//! 24 staples the two rod sets hold back equal forces, up to what floor friction can make up.

use crate::bed;
use tangle::scene::Container;
use tangle::stage::{Pluviation, Pull, Settling};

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
    assert!(rec.failure.is_none(), "{:?}", rec.failure);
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

#[test]
fn the_two_rod_sets_agree_on_a_connected_bundle_at_a_quasi_static_rate() {
    // 24 staples in a 20 × 12 mm box pile into one bundle (10 loose staples do not connect).
    let container = Container {
        length: 20e-3,
        width: 12e-3,
        height: 30e-3,
    };
    let stage = Pluviation {
        staples: 24,
        container,
        drop_top: 20e-3,
        seed: 5,
        settling: Settling {
            fraction: 1e-2,
            check_interval: 1000,
            checks: 3,
            max_time: 1.0,
        },
        ..Default::default()
    };
    let mut w = stage.build(tangle::Model::paper()).unwrap();
    stage.settle(&mut w).unwrap();
    let pull = Pull {
        container,
        relax: Settling {
            fraction: 1e-2,
            check_interval: 1000,
            checks: 3,
            max_time: 0.05,
        },
        rods_per_end: 3,
        inset: 4e-3,
        insert_time: 0.01,
        speed: 0.01,
        max_extension_ratio: 0.2,
        sample_every: 0.01,
        snapshots: vec![],
        ..Default::default()
    };
    let rec = pull.run(&mut w, |_, _| {});
    assert!(rec.failure.is_none());
    let n = rec.force.len();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (l, r) = (
        mean(&rec.force_left[n / 2..]),
        mean(&rec.force_right[n / 2..]),
    );
    let f = 0.5 * (l + r);
    // With the side walls gone the rods and the floor are the only horizontal forces on the
    // bundle: quasi-statically F_left − F_right is what floor friction balances, at most μ·W.
    let weight: f64 = w.particles.mass.iter().sum::<f64>() * 9.81;
    let friction_bound = w.model.params.friction * weight;
    println!(
        "second half of the pull: left {l:.3e} N, right {r:.3e} N ({:.0} % apart), μW = {friction_bound:.3e} N",
        100.0 * (l - r).abs() / f
    );
    assert!(l > 0.0 && r > 0.0, "both rod sets are held back");
    assert!(
        (l - r).abs() < 0.35 * f,
        "rod sets disagree: {l:e} vs {r:e}"
    );
    assert!(
        (l - r).abs() < friction_bound,
        "imbalance {:e} N beyond what floor friction ({friction_bound:e} N) can hold: inertia",
        (l - r).abs()
    );
}

/// A pull continued from any of its samples — the world and record as they stood there —
/// ends where the uninterrupted pull ends, bit for bit, and hands out each snapshot once, at
/// the same step (also when it continues right after a snapshot).
#[test]
fn a_pull_continued_from_any_sample_ends_bit_identical() {
    continued_pulls_end_bit_identical(None, None, None);
}

/// The same with the pull's stiff modes softened (`src/stiff_modes.rs`): the world carries
/// them into its samples, so a continued pull keeps the softened bonds and the longer step.
#[test]
fn a_pull_with_soft_stiff_modes_continues_bit_identically_at_its_longer_step() {
    let dt = continued_pulls_end_bit_identical(Some(0.1), Some(10.0), None);
    let paper = continued_pulls_end_bit_identical(None, None, None);
    assert!(dt / paper > 3.0, "{dt} against {paper}");
}

/// The same with multi-rate steps (`src/multi_rate.rs`): the world carries its bond sub-steps
/// into its samples, and the bonds' loads are recomputed from the state at every step.
#[test]
fn a_multi_rate_pull_continues_bit_identically_at_its_longer_step() {
    let dt = continued_pulls_end_bit_identical(None, None, Some(4));
    let (settled, _) = bed::settled();
    let single = tangle::timestep::dt_for(
        &settled.model,
        &settled.staples.shapes,
        tangle::rigid::StapleModel::Flexible,
    );
    assert_eq!(settled.model.params.bond_substeps, 1);
    assert_eq!(dt, 4.0 * single);
}

/// With bond sub-steps the relaxations and the rods' insertion still step single-rate, so the
/// bed at the pull's start (its u/L = 0 snapshot) is the single-rate pull's, bit for bit, and
/// only the pull proper takes the longer step.
#[test]
fn bond_substeps_leave_the_bed_at_the_pull_s_start_bit_identical() {
    let (settled, _) = bed::settled();
    let start = |bond_substeps: Option<u32>| {
        let pull = Pull {
            bond_substeps,
            max_extension_ratio: 0.02,
            ..short_pull(vec![0.0])
        };
        let mut w = settled.clone();
        let mut at_rest = None;
        let rec = pull.run(&mut w, |u, w| {
            assert_eq!(u, 0.0);
            at_rest = Some((
                w.step,
                w.dt,
                w.particles.position.clone(),
                w.particles.velocity.clone(),
            ));
        });
        assert!(rec.failure.is_none());
        (at_rest.expect("the u/L = 0 snapshot"), w.dt)
    };
    let (single, single_dt) = start(None);
    let (multi, multi_dt) = start(Some(4));
    assert_eq!(single.0, multi.0, "same step at the pull's start");
    assert!(
        single.2 == multi.2 && single.3 == multi.3,
        "the beds differ"
    );
    assert_eq!(
        multi.1,
        4.0 * single.1,
        "the pull proper steps four times longer"
    );
    assert_eq!(multi_dt, 4.0 * single_dt);
}

/// `[pull] mean_contacts` is the model's `multi_rate_mean_contacts` for the pull alone: set
/// either way the multi-rate pull ends bit-identical, and it is not the pull without it.
#[test]
fn the_pull_s_mean_contacts_are_the_model_s_for_the_pull_alone() {
    let (settled, _) = bed::settled();
    let end = |on_pull: Option<bool>, on_model: bool| {
        let pull = Pull {
            bond_substeps: Some(4),
            mean_contacts: on_pull,
            max_extension_ratio: 0.03,
            ..short_pull(vec![])
        };
        let mut w = settled.clone();
        w.model.params.multi_rate_mean_contacts = on_model;
        let rec = pull.run(&mut w, |_, _| {});
        assert!(rec.failure.is_none());
        (w.particles.position, rec.force)
    };
    let on_pull = end(Some(true), false);
    assert!(on_pull == end(None, true), "the two settings differ");
    assert!(on_pull != end(None, false), "mean contacts changed nothing");
}

/// A pull of the small bed to u/L = 0.08 at ten times the quasi-static speed, sampled every
/// 0.01, with short relaxations and snapshots at `snapshots`.
fn short_pull(snapshots: Vec<f64>) -> Pull {
    Pull {
        container: bed::container(),
        relax: Settling {
            fraction: 1e-2,
            check_interval: 1000,
            checks: 3,
            max_time: 0.02,
        },
        inset: 4e-3,
        insert_time: 0.005,
        speed: 0.037,
        max_extension_ratio: 0.08,
        sample_every: 0.01,
        snapshots,
        ..Default::default()
    }
}

/// Runs the pull of the test above and its continuations; returns the pull's step, s.
fn continued_pulls_end_bit_identical(
    axial_shear: Option<f64>,
    inertia: Option<f64>,
    bond_substeps: Option<u32>,
) -> f64 {
    use tangle::stage::pull::{PullEvent, PullRecord};
    let (settled, _) = bed::settled();
    let pull = Pull {
        bond_axial_shear_scale: axial_shear,
        rotational_inertia_scale: inertia,
        bond_substeps,
        ..short_pull(vec![0.03, 0.05])
    };
    let run = |world: &mut tangle::World, rec: &mut PullRecord, keep: bool| {
        let mut samples = Vec::new();
        let mut snaps = Vec::new();
        let done = pull.run_resumable(world, rec, |event, w, r| {
            match event {
                PullEvent::Snapshot(u) => snaps.push((u, w.step)),
                PullEvent::Sample(_) if keep => samples.push((w.clone(), r.clone())),
                PullEvent::Sample(_) => {}
            }
            true
        });
        assert!(done && rec.failure.is_none());
        (samples, snaps)
    };
    let mut full = settled.clone();
    let mut full_rec = PullRecord::default();
    let (samples, full_snaps) = run(&mut full, &mut full_rec, true);
    assert_eq!(
        full_snaps.iter().map(|s| s.0).collect::<Vec<_>>(),
        vec![0.03, 0.05]
    );
    // Sample k is u/L = 0.01·k; k = 3 and 5 continue right after a snapshot (at this speed the
    // measured u/L of a sample falls short of the nominal one by the step rounding).
    for k in [0, 2, 3, 5, 6] {
        let (mut w, mut rec) = samples[k].clone();
        assert!(Pull::in_progress(&w));
        let (_, snaps) = run(&mut w, &mut rec, false);
        let later: Vec<_> = full_snaps
            .iter()
            .filter(|s| s.0 > 0.01 * k as f64 + 1e-9)
            .collect();
        assert_eq!(
            snaps.iter().collect::<Vec<_>>(),
            later,
            "snapshots after sample {k}"
        );
        assert_eq!(w.step, full.step, "from sample {k}");
        assert!(
            w.particles.position == full.particles.position
                && w.particles.velocity == full.particles.velocity,
            "from sample {k}: the state differs"
        );
        assert_eq!(
            rec.force, full_rec.force,
            "from sample {k}: the record differs"
        );
        assert_eq!(rec.max_force_sample, full_rec.max_force_sample);
        assert_eq!(w.dt, full.dt);
    }
    full.dt
}

/// A pull told to stop once the bundle has parted ends at the first sample where the rule of
/// `tangle::stage::parted` holds on the record so far, its record that of the full pull up to
/// there, bit for bit.
#[test]
fn a_parted_bundle_stops_the_pull_at_the_rule_s_sample() {
    use tangle::stage::parted::has_parted;
    let (settled, _) = bed::settled();
    let pull = short_pull(vec![]);
    let full = pull.run(&mut settled.clone(), |_, _| {});
    // A floor just under one of the recorded forces that a later stretch stays below.
    let weight = settled.staple_weight();
    let stretch = 0.02;
    let first_stop = |weights: f64| {
        (0..full.force.len()).find(|&k| {
            has_parted(
                &full.force[..=k],
                &full.extension_ratio[..=k],
                weights * weight,
                stretch,
            )
        })
    };
    let (weights, stop) = full
        .force
        .iter()
        .filter(|f| **f > 0.0)
        .find_map(|f| {
            let w = 0.999 * f / weight;
            first_stop(w)
                .filter(|&k| k + 1 < full.force.len())
                .map(|k| (w, k))
        })
        .unwrap_or_else(|| panic!("the force never falls for {stretch} u/L: {:?}", full.force));
    let stopped = Pull {
        parted_floor_weights: weights,
        parted_extension: stretch,
        ..pull.clone()
    }
    .run(&mut settled.clone(), |_, _| {});
    assert_eq!(stopped.force, full.force[..=stop]);
    assert_eq!(stopped.extension_ratio, full.extension_ratio[..=stop]);
}
