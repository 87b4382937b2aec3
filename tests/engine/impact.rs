//! Verification 3: head-on impact of two spheres — Hertz duration and restitution.
//!
//! Undamped Hertz impact at relative speed v: δ_max = (15·m*·v²/(16·E*·√R*))^{2/5} and
//! t_c = (δ_max/v)·2∫₀¹(1 − x^{5/2})^{-1/2}dx, the integral evaluated here by quadrature.

use crate::common::*;
use nalgebra::Vector3;
use tangle::contact::hertz;
use tangle::{Stepper, World};

fn duration_integral() -> f64 {
    // x = 1 − u² removes the end-point singularity; Simpson on u ∈ [0, 1].
    let f = |u: f64| {
        if u == 0.0 {
            return 2.0 / 2.5f64.sqrt();
        }
        2.0 * u / (1.0 - (1.0 - u * u).powf(2.5)).sqrt()
    };
    let n = 20_000;
    let h = 1.0 / n as f64;
    let mut s = f(0.0) + f(1.0);
    for k in 1..n {
        s += f(k as f64 * h) * if k % 2 == 1 { 4.0 } else { 2.0 };
    }
    2.0 * s * h / 3.0
}

/// Returns (contact duration s, restitution, max overlap m).
fn collide(restitution: f64, v: f64) -> (f64, f64, f64, f64) {
    let m = model(|p| {
        p.gravity = 0.0;
        p.restitution = restitution;
    });
    let r = 0.225e-3;
    let mass = 5.5e-7;
    let e_star = m.youngs_modulus / (2.0 * (1.0 - 0.09));
    let d_max = hertz::max_overlap(e_star, r / 2.0, mass / 2.0, v);
    let t_c = d_max / v * duration_integral();
    let dt = t_c / 2000.0;
    let mut w = World::new(m, dt, 0.05e-3);
    let gap = 1e-9;
    let a = w.add_sphere(
        Vector3::new(-r - gap / 2.0, 0.0, 0.0),
        Vector3::new(0.5 * v, 0.0, 0.0),
        r,
        mass,
    );
    let b = w.add_sphere(
        Vector3::new(r + gap / 2.0, 0.0, 0.0),
        Vector3::new(-0.5 * v, 0.0, 0.0),
        r,
        mass,
    );
    let mut s = Stepper::new(&w);
    let (mut t_in, mut t_out) = (None, None);
    let mut overlap_max: f64 = 0.0;
    for _ in 0..10_000 {
        let was = (w.particles.position[b] - w.particles.position[a]).norm() < 2.0 * r;
        s.step(&mut w);
        let dist = (w.particles.position[b] - w.particles.position[a]).norm();
        overlap_max = overlap_max.max(2.0 * r - dist);
        let now = dist < 2.0 * r;
        if now && !was {
            t_in = Some(w.time);
        }
        if was && !now {
            t_out = Some(w.time);
            break;
        }
    }
    let duration = t_out.unwrap() - t_in.unwrap();
    let v_out = w.particles.velocity[b].x - w.particles.velocity[a].x;
    (duration, v_out / v, overlap_max, t_c)
}

#[test]
fn undamped_impact_lasts_the_hertz_time_and_is_elastic() {
    for v in [0.05, 0.2, 1.0] {
        let (duration, e, overlap, t_c) = collide(1.0, v);
        let e_star = tangle::Model::paper().youngs_modulus / 1.82;
        let d_max = hertz::max_overlap(e_star, 0.1125e-3, 2.75e-7, v);
        println!(
            "v {v}: duration {duration:.5e} vs {t_c:.5e}, e {e:.6}, overlap {overlap:.4e} vs {d_max:.4e}"
        );
        // dt = t_c/2000: crossing times are resolved to ±dt, i.e. 1e-3 of t_c in all.
        assert!((duration / t_c - 1.0).abs() < 2e-3);
        assert!((e - 1.0).abs() < 1e-4, "restitution {e}");
        assert!((overlap / d_max - 1.0).abs() < 1e-2); // masses 5.5e-7 vs m* 2.75e-7 rounding
    }
}

#[test]
fn damped_impact_delivers_the_requested_restitution_at_any_speed() {
    for e_target in [0.3, 0.5, 0.8] {
        for v in [0.05, 0.5] {
            let (_, e, _, _) = collide(e_target, v);
            println!("e target {e_target}, v {v}: measured {e:.5}");
            // Time discretisation (2000 steps per contact) and the crossing detection limit this.
            assert!(
                (e - e_target).abs() < 2e-3,
                "target {e_target}, v {v}: measured {e}"
            );
        }
    }
}
