//! Verifications 1 and 2: cantilever deflection, axial stretch and torsion of a straight chain.
//!
//! Closed form of the discrete chain (derived in docs/verification.md): n bonds of length s,
//! sphere 0 clamped, tip load F transverse. Bond shear force is F everywhere, the bending moment
//! in bond b is F·s·(n − b + ½), and the Timoshenko shear strain is (Δw − s·θ̄) = F/k_s, giving
//! w_tip = F·L³/(3EI) − F·L·s²/(12EI) + F·L/(GA) with L = n·s.
//! Axial: Δ = n·F/k_r = F·L/(EA). Torsion: φ = n·T/k_t = T·L/(GJ).

use crate::common::*;
use nalgebra::Vector3;
use std::f64::consts::PI;

const BONDS: usize = 20;
const S: f64 = 0.45e-3;

fn relax(w: &mut tangle::World, steps: u64) {
    let mut stepper = tangle::Stepper::new(w);
    stepper.run(w, steps);
}

fn section() -> (f64, f64, f64) {
    let d: f64 = 0.45e-3;
    (
        PI * d * d / 4.0,
        PI * d.powi(4) / 64.0,
        PI * d.powi(4) / 32.0,
    )
}

fn clamped_chain() -> tangle::World {
    let m = model(|p| {
        p.gravity = 0.0;
        p.bond_damping_ratio = 0.2;
    });
    let dt = default_dt(&m);
    let mut w = chain_world(m, BONDS, S, dt);
    w.particles.frozen[0] = true;
    // Dynamic relaxation: a drag near the first bending mode's frequency (≈ 800 rad/s).
    w.drag = 1500.0;
    w
}

#[test]
fn cantilever_tip_deflection_matches_discrete_timoshenko_closed_form() {
    let mut w = clamped_chain();
    let (e, g) = (w.model.youngs_modulus, w.model.shear_modulus);
    let (a, i, _) = section();
    let l = BONDS as f64 * S;
    let f = 1.0e-5; // tip deflection ≈ 1e-3·L: linear regime
    w.particles.external_force[BONDS] = Vector3::new(0.0, 0.0, -f);
    relax(&mut w, 150_000);
    assert!(max_speed(&w) < 1e-7, "not at rest: {}", max_speed(&w));
    let tip = -(w.particles.position[BONDS].z);
    let discrete = f * l.powi(3) / (3.0 * e * i) - f * l * S * S / (12.0 * e * i) + f * l / (g * a);
    let euler_bernoulli = f * l.powi(3) / (3.0 * e * i);
    let rel = (tip / discrete - 1.0).abs();
    println!(
        "cantilever: tip {tip:.6e} m, discrete closed form {discrete:.6e}, EB {euler_bernoulli:.6e}, rel err {rel:.2e}"
    );
    // Geometric nonlinearity at w/L ~ 1e-3 is O(1e-6); the bending law's small-angle gradient is
    // O(θ) ~ 1e-3 of the bending part at most. 2e-4 resolves the 1.2e-3 shear + discreteness
    // correction, so this checks more than Euler–Bernoulli would.
    assert!(rel < 2e-4, "relative error {rel:e}");
    assert!((tip / euler_bernoulli - 1.0).abs() < 3e-3);
}

#[test]
fn axial_stretch_matches_fl_over_ea() {
    let mut w = clamped_chain();
    let e = w.model.youngs_modulus;
    let (a, _, _) = section();
    let l = BONDS as f64 * S;
    let f = 1.0e-2;
    w.particles.external_force[BONDS] = Vector3::new(f, 0.0, 0.0);
    relax(&mut w, 60_000);
    let stretch = w.particles.position[BONDS].x - l;
    let expected = f * l / (e * a);
    let rel = (stretch / expected - 1.0).abs();
    println!("axial: stretch {stretch:.6e} m, FL/EA {expected:.6e}, rel err {rel:.2e}");
    assert!(rel < 1e-4, "relative error {rel:e}");
}

#[test]
fn torsion_matches_tl_over_gj() {
    let mut w = clamped_chain();
    let g = w.model.shear_modulus;
    let (_, _, j) = section();
    let l = BONDS as f64 * S;
    let t = 1.0e-7; // twist ≈ 2e-3 rad
    w.particles.external_torque[BONDS] = Vector3::new(t, 0.0, 0.0);
    relax(&mut w, 150_000);
    let q = w.particles.orientation[BONDS];
    let twist = q.scaled_axis().x;
    let expected = t * l / (g * j);
    let rel = (twist / expected - 1.0).abs();
    println!("torsion: twist {twist:.6e} rad, TL/GJ {expected:.6e}, rel err {rel:.2e}");
    assert!(rel < 1e-4, "relative error {rel:e}");
    // A pure twist bends nothing.
    assert!(w.particles.position[BONDS].yz().norm() < 1e-12);
}
