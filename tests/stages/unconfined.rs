//! Unconfined vibration (the paper's last experiment): the side walls go, the bottom vibrates,
//! the bundle spreads on the floor; a run stopped at a cycle and continued from that state and
//! record ends bit-identical to one run straight through.

use crate::bed;
use tangle::World;
use tangle::boundary::BoundaryRole;
use tangle::rigid::StapleModel;
use tangle::stage::unconfined::{footprint_area, spread_radius};
use tangle::stage::{
    Record, Series, StageContext, Unconfined, UnconfinedRecord, Vibration, VibrationRecord, drive,
};

/// The shared bed after two cycles of the confined vibration (rigid staples): a vibrated bundle
/// at a whole cycle, the box moving, as the pipeline hands it on.
fn vibrated() -> World {
    let (settled, _) = bed::settled();
    let mut w = settled.clone();
    let vib = Vibration {
        cycles: 2,
        staple_model: StapleModel::Rigid,
        ..Default::default()
    };
    vib.run(&mut w, &mut VibrationRecord::default(), &[], |_, _, _| true)
        .unwrap();
    w
}

fn stage(cycles: u64) -> Unconfined {
    Unconfined {
        cycles,
        samples_per_cycle: 10,
        staple_model: StapleModel::Rigid,
        ..Default::default()
    }
}

/// Runs `stage` on `world` (continuing `resume`), returning the states and records handed out
/// at `stops`, and the final record.
fn run(
    stage: &Unconfined,
    world: &mut World,
    resume: Option<Series>,
    stops: Vec<f64>,
) -> (Vec<(f64, World, Series)>, Series) {
    let mut out = Vec::new();
    let mut ctx = StageContext::default()
        .resuming(resume)
        .with_stops(stops, |at, w, s| {
            out.push((at, w.clone(), s.cloned().unwrap_or_default()));
            Ok(())
        });
    let series = drive(stage, world, &mut ctx).expect("the unconfined vibration runs");
    drop(ctx);
    (out, series)
}

#[test]
fn the_walls_go_the_bottom_vibrates_and_the_bundle_spreads() {
    let mut w = vibrated();
    let (stops, series) = run(&stage(6), &mut w, None, vec![0.0, 6.0]);
    assert_eq!(stops.len(), 2);
    for b in w
        .boundaries
        .iter()
        .filter(|b| b.role == BoundaryRole::SideWall)
    {
        assert!(!b.active, "side wall {} still there", b.name);
    }
    // The floor's fence stands where the walls were, four times as far out.
    let fence: Vec<_> = w
        .boundaries
        .iter()
        .filter(|b| b.name.starts_with("fence_"))
        .collect();
    assert_eq!(fence.len(), 4);
    assert_eq!(w.boundary_force.len(), w.boundaries.len());
    for f in fence {
        let tangle::boundary::Shape::Plane(p) = f.shape else {
            panic!("{} is not a plane", f.name)
        };
        let wall = w
            .boundaries
            .iter()
            .find(|b| f.name == format!("fence_{}", b.name));
        let tangle::boundary::Shape::Plane(q) = wall.unwrap().shape else {
            panic!()
        };
        assert!(f.active);
        assert!((p.point - 4.0 * q.point).norm() < 1e-15, "{}", f.name);
    }
    assert!(Unconfined::in_progress(&w));
    let rec = UnconfinedRecord::from_series(&series);
    assert_eq!(
        rec.vibration.cycle.len(),
        60,
        "10 samples a cycle for 6 cycles"
    );
    assert_eq!(rec.footprint_area.len(), 60);
    assert_eq!(rec.spread_radius.len(), 60);
    // The bottom follows A·sin(2πf(t − t₀)) with the stage's own A = 2 mm.
    let t0 = stops[0].1.time;
    for (t, z) in rec.vibration.time.iter().zip(&rec.vibration.container_z) {
        let expected = 2e-3 * (2.0 * std::f64::consts::PI * 20.0 * (t - t0)).sin();
        assert!(
            (z - expected).abs() < 1e-9,
            "{z} against {expected} at {t} s"
        );
    }
    let (r0, r6) = (spread_radius(&stops[0].1), spread_radius(&stops[1].1));
    let (a0, a6) = (footprint_area(&stops[0].1), footprint_area(&stops[1].1));
    println!(
        "spread radius {:.2} -> {:.2} mm, footprint {:.0} -> {:.0} mm² after 6 cycles",
        r0 * 1e3,
        r6 * 1e3,
        a0 * 1e6,
        a6 * 1e6
    );
    // Freed from the walls (24 x 20 mm), the bundle spreads.
    assert!(r6 > r0, "spread radius {r0} -> {r6}");
    assert!(a6 > a0, "footprint {a0} -> {a6}");
    // The entanglement record is the vibration's, every cycle from the walls' removal.
    assert_eq!(
        rec.vibration.entanglement.at.len(),
        7,
        "{:?}",
        rec.vibration.entanglement.at
    );
}

#[test]
fn a_run_continued_from_a_stop_ends_bit_identical() {
    let start = vibrated();
    let mut straight = start.clone();
    let (_, whole) = run(&stage(4), &mut straight, None, vec![]);
    let mut first = start;
    let (mut stops, _) = run(&stage(4), &mut first, None, vec![2.0]);
    let (_, mut w, partial) = stops.pop().unwrap();
    let (_, continued) = run(&stage(4), &mut w, Some(partial), vec![]);
    assert_eq!(w.time.to_bits(), straight.time.to_bits());
    for i in 0..w.particles.len() {
        assert_eq!(
            w.particles.position[i], straight.particles.position[i],
            "sphere {i}"
        );
    }
    // Bit for bit (the rates' first entries are NaN, which `==` never equals).
    let bits = |s: &Series| -> Vec<(String, Vec<u64>)> {
        s.columns
            .iter()
            .map(|(n, _, v)| (n.clone(), v.iter().map(|x| x.to_bits()).collect()))
            .collect()
    };
    assert_eq!(bits(&continued), bits(&whole), "records differ");
}
