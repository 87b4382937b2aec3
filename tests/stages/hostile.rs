//! Hostile but valid inputs: each either runs or fails with a message naming the problem — no
//! panic, no non-finite state handed on.

use tangle::geometry::StapleGeometry;
use tangle::scene::Container;
use tangle::stage::{ExplicitStaple, Pluviation, PluviationError, Pull, Settling, Vibration};
use tangle::{Model, World};

fn small_box() -> Container {
    Container {
        length: 20e-3,
        width: 14e-3,
        height: 30e-3,
    }
}

fn quick_settling() -> Settling {
    Settling {
        fraction: 2e-2,
        check_interval: 1000,
        checks: 2,
        max_time: 0.6,
    }
}

fn finite(w: &World) -> bool {
    let p = &w.particles;
    p.position
        .iter()
        .chain(&p.velocity)
        .all(|v| v.iter().all(|x| x.is_finite()))
}

fn pluviate(theta: f64, staples: usize) -> Result<World, PluviationError> {
    let stage = Pluviation {
        staples,
        staple: StapleGeometry {
            theta_deg: theta,
            ..Default::default()
        },
        container: small_box(),
        drop_top: 10e-3,
        seed: 3,
        settling: quick_settling(),
        ..Default::default()
    };
    let model = Model::new(tangle::ModelParams::default(), stage.staple).unwrap();
    let mut w = stage.build(model)?;
    stage.settle(&mut w)?;
    Ok(w)
}

#[test]
fn overlapping_hand_placed_staples_are_refused_by_name() {
    let s = ExplicitStaple {
        theta_deg: 90.0,
        position: [0.0, 0.0, 5e-3],
        orientation: [1.0, 0.0, 0.0, 0.0],
    };
    let stage = Pluviation {
        initial: vec![
            s,
            ExplicitStaple {
                position: [0.1e-3, 0.0, 5e-3],
                ..s
            },
        ],
        container: small_box(),
        ..Default::default()
    };
    let e = stage.build(Model::paper()).unwrap_err();
    println!("{e}");
    assert!(
        matches!(e, PluviationError::Overlap { a: 0, b: 1, .. }),
        "{e}"
    );
    assert!(e.to_string().contains("[[pluviation.initial]]"));
}

#[test]
fn extreme_angles_and_a_single_staple_run() {
    for (theta, n) in [(1.0, 2), (179.0, 2), (90.0, 1)] {
        match pluviate(theta, n) {
            Ok(w) => {
                assert!(finite(&w), "θ = {theta}: finite state");
                println!("θ = {theta}°, {n} staples: settled at t = {:.3} s", w.time);
            }
            Err(e) => panic!("θ = {theta}°, {n} staples should run: {e}"),
        }
    }
}

#[test]
fn zero_staples_is_bad_input() {
    let text = "[grid]\ntheta_deg = [90.0]\ncycles = [0]\nseeds = [1]\n[pluviation]\nstaples = 0\n";
    let mut spec: tangle::pipeline::PipelineSpec = toml::from_str(text).unwrap();
    let e = spec.normalise().unwrap_err();
    assert!(e.contains("staples = 0"), "{e}");
}

#[test]
fn violent_shaking_and_fast_rods_run_or_stop_cleanly() {
    let mut w = pluviate(90.0, 3).unwrap();
    // Γ = A(2πf)²/g ≈ 36 at 60 Hz: staples fly, the run must stay finite or stop by the watch.
    let vib = Vibration {
        frequency: 60.0,
        cycles: 1,
        ..Default::default()
    };
    let mut rec = tangle::stage::VibrationRecord::default();
    match vib.run(&mut w, &mut rec, &[], |_, _, _| true) {
        Ok(done) => {
            assert!(done);
            assert!(finite(&w));
            let top = rec.top.iter().cloned().fold(0.0, f64::max);
            println!(
                "Γ = {:.0}: ran; highest sphere top {:.1} mm above the bottom",
                rec.gamma,
                top * 1e3
            );
        }
        Err(f) => {
            println!("Γ = {:.0}: stopped cleanly: {f}", rec.gamma);
            assert!(f.to_string().contains("try a time step"), "{f}");
        }
    }
    // Rods at 1 m/s, ~300 times the quasi-static default.
    let pull = Pull {
        container: small_box(),
        relax: quick_settling(),
        inset: 3e-3,
        insert_time: 0.005,
        speed: 1.0,
        max_extension_ratio: 0.3,
        sample_every: 0.05,
        snapshots: vec![],
        ..Default::default()
    };
    let rec = pull.run(&mut w, |_, _| {});
    match &rec.failure {
        None => {
            assert!(finite(&w));
            assert!(rec.force.iter().all(|f| f.is_finite()));
            println!(
                "rods at 1 m/s: ran to u/L = {:.2}",
                rec.extension_ratio.last().unwrap()
            );
        }
        Some(f) => {
            println!("rods at 1 m/s: stopped cleanly: {f}");
            assert!(f.to_string().contains("try a time step"), "{f}");
        }
    }
}
