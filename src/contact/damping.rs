//! Viscoelastic normal damping whose coefficient of restitution is exact.
//!
//! The damping force is −η_n·v_n with η_n = α·sqrt(m*·k_n), k_n = (4/3)·E*·a the Hertz secant
//! stiffness. Because η_n ∝ δ^{1/4}, the scaled equation of a head-on impact,
//! x'' = −x^{3/2} − α·x^{1/4}·x', x(0) = 0, x'(0) = 1, contains no velocity, so the restitution
//! e(α) = −x'(τ_out) depends on α alone (the form of Tsuji et al. 1992). Instead of a fitted
//! polynomial, tangle integrates that equation and inverts e(α) by bisection, so the restitution
//! a user asks for is the one the contact delivers (up to the time-stepping error).

/// Restitution e(α) of the scaled impact equation, by classical RK4.
pub fn restitution_for_alpha(alpha: f64) -> f64 {
    let rhs = |x: f64, v: f64| -> f64 {
        let xp = x.max(0.0);
        -xp * xp.sqrt() - alpha * xp.sqrt().sqrt() * v
    };
    let h = 2.0e-4;
    let (mut x, mut v) = (0.0_f64, 1.0_f64);
    // The undamped collision lasts 2·1.4716 ≈ 2.94 scaled time units; damping shortens it.
    for _ in 0..200_000 {
        let (k1x, k1v) = (v, rhs(x, v));
        let (k2x, k2v) = (v + 0.5 * h * k1v, rhs(x + 0.5 * h * k1x, v + 0.5 * h * k1v));
        let (k3x, k3v) = (v + 0.5 * h * k2v, rhs(x + 0.5 * h * k2x, v + 0.5 * h * k2v));
        let (k4x, k4v) = (v + h * k3v, rhs(x + h * k3x, v + h * k3v));
        let xn = x + h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
        let vn = v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        if xn <= 0.0 && vn < 0.0 {
            // Interpolate the exit velocity to the crossing of x = 0.
            let frac = x / (x - xn);
            return -(v + frac * (vn - v));
        }
        x = xn;
        v = vn;
    }
    0.0
}

/// The damping coefficient α that gives restitution `e` (1 → 0, smaller e → larger α).
///
/// # Panics
/// If `e` is outside (0, 1]; materials are validated before they reach here.
pub fn alpha_for_restitution(e: f64) -> f64 {
    assert!(
        e > 0.0 && e <= 1.0,
        "restitution must lie in (0, 1], got {e}"
    );
    if e >= 1.0 {
        return 0.0;
    }
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    while restitution_for_alpha(hi) > e {
        hi *= 2.0;
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if restitution_for_alpha(mid) > e {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-12 {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// Tsuji, Tanaka & Ishida (1992) polynomial fit α(e), the form LAMMPS's `damping tsuji` uses.
/// Kept for cross-checks against that code; tangle itself uses [`alpha_for_restitution`].
pub fn tsuji_alpha(e: f64) -> f64 {
    let c = [1.2728, -4.2783, 11.087, -22.348, 27.467, -18.022, 4.8218];
    c.iter().rev().fold(0.0, |acc, ci| acc * e + ci)
}

/// Normal damping coefficient η_n = α·sqrt(m*·k_n), kg/s.
pub fn normal_coefficient(alpha: f64, m_star: f64, k_n: f64) -> f64 {
    alpha * (m_star * k_n).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn undamped_impact_is_elastic() {
        assert!((restitution_for_alpha(0.0) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn inversion_round_trips() {
        for e in [0.1, 0.3, 0.5, 0.8, 0.95] {
            let a = alpha_for_restitution(e);
            assert!((restitution_for_alpha(a) - e).abs() < 1e-9, "e = {e}");
        }
    }

    #[test]
    fn tsuji_fit_undershoots_the_damping_it_was_fitted_for() {
        // Tsuji's polynomial is a fit; for e = 0.5 it gives α ≈ 0.341 where the exact inversion
        // needs ≈ 0.482, so codes using it deliver e ≈ 0.62 (LAMMPS measured: see tests/engine/lammps.rs).
        let exact = alpha_for_restitution(0.5);
        assert!((exact - 0.4818).abs() < 1e-3, "{exact}");
        assert!((restitution_for_alpha(tsuji_alpha(0.5)) - 0.616).abs() < 2e-3);
    }
}
