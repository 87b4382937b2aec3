//! Vibration: the container follows A·sin(2πft), and at the default (20 Hz, Γ ≈ 4) no staple
//! leaves the container (none rises above the rim; the walls keep them in x and y).

use crate::bed;
use tangle::stage::Vibration;

#[test]
fn container_moves_with_prescribed_amplitude_and_frequency_and_keeps_the_staples() {
    let (settled, _) = bed::settled();
    let mut w = settled.clone();
    let vib = Vibration {
        cycles: 3,
        samples_per_cycle: 40,
        ..Default::default()
    };
    let mut stops = Vec::new();
    let mut rec = tangle::stage::VibrationRecord::default();
    let done = vib
        .run(&mut w, &mut rec, &[1, 3], |k, w, _| {
            stops.push((k, w.time));
            true
        })
        .unwrap();
    assert!(done, "not interrupted");
    println!(
        "Γ = {:.2}, {:.0} steps per cycle",
        rec.gamma, rec.steps_per_cycle
    );
    assert!((rec.gamma - 4.02).abs() < 0.01);
    assert_eq!(stops.iter().map(|s| s.0).collect::<Vec<_>>(), vec![1, 3]);
    let t0 = settled.time;
    for (k, t) in &stops {
        assert!(
            (t - t0 - *k as f64 / 20.0).abs() <= w.dt,
            "cycle {k} ends at t0 + k/f"
        );
    }
    let zmax = rec.container_z.iter().cloned().fold(f64::MIN, f64::max);
    let zmin = rec.container_z.iter().cloned().fold(f64::MAX, f64::min);
    assert!(
        (zmax - 2.5e-3).abs() < 2e-5 && (zmin + 2.5e-3).abs() < 2e-5,
        "{zmin} {zmax}"
    );
    for (t, z) in rec.time.iter().zip(&rec.container_z) {
        let expected = 2.5e-3 * (2.0 * std::f64::consts::PI * 20.0 * (t - t0)).sin();
        assert!((z - expected).abs() < 1e-9);
    }
    // The staples move (the bed is shaken) but all stay in the moving container.
    let peak_ke = rec.kinetic_per_staple.iter().cloned().fold(0.0, f64::max);
    assert!(peak_ke > 1e-8, "staples must move: {peak_ke:e}");
    let c = bed::container();
    let highest = rec.top.iter().cloned().fold(0.0, f64::max);
    println!(
        "highest sphere top during vibration: {:.2} mm above the bottom (rim {:.0} mm)",
        highest * 1e3,
        c.height * 1e3
    );
    assert!(highest < c.height, "a staple rose above the rim");
    let p = &w.particles;
    let bottom = w
        .boundaries
        .iter()
        .find(|b| b.name == "bottom")
        .unwrap()
        .motion
        .offset(w.time);
    for i in 0..p.len() {
        let x = p.position[i] - bottom;
        assert!(
            c.contains(&x, p.radius[i]),
            "sphere {i} left the container: {x:?}"
        );
    }
}
