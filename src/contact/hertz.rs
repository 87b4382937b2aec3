//! Hertz normal force between elastic spheres.
//!
//! F = (4/3)·E*·sqrt(R*)·δ^{3/2} = k_n·δ with the secant stiffness k_n = (4/3)·E*·a and the
//! contact radius a = sqrt(R*·δ). Energy U = (8/15)·E*·sqrt(R*)·δ^{5/2}.

/// Secant stiffness k_n = (4/3)·E*·a, N/m, for effective modulus `e_star` (Pa) and contact radius `a` (m).
pub fn secant_stiffness(e_star: f64, a: f64) -> f64 {
    4.0 / 3.0 * e_star * a
}

/// Tangent stiffness dF/dδ = 2·E*·a, N/m.
pub fn tangent_stiffness(e_star: f64, a: f64) -> f64 {
    2.0 * e_star * a
}

/// Elastic energy (8/15)·E*·sqrt(R*)·δ^{5/2}, J.
pub fn energy(e_star: f64, r_star: f64, overlap: f64) -> f64 {
    8.0 / 15.0 * e_star * r_star.sqrt() * overlap.powf(2.5)
}

/// Largest overlap of an undamped head-on impact at relative speed `v` (m/s), m:
/// δ_max = (15·m*·v² / (16·E*·sqrt(R*)))^{2/5}.
pub fn max_overlap(e_star: f64, r_star: f64, m_star: f64, v: f64) -> f64 {
    (15.0 * m_star * v * v / (16.0 * e_star * r_star.sqrt())).powf(0.4)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn force_is_minus_energy_gradient() {
        let (e, r): (f64, f64) = (1e8, 1e-4);
        let d: f64 = 2e-6;
        let h = 1e-10;
        let f = secant_stiffness(e, (r * d).sqrt()) * d;
        let fd = (energy(e, r, d + h) - energy(e, r, d - h)) / (2.0 * h);
        assert!((f / fd - 1.0).abs() < 1e-6);
        let kt = tangent_stiffness(e, (r * d).sqrt());
        let f2 = secant_stiffness(e, (r * (d + h)).sqrt()) * (d + h);
        let f1 = secant_stiffness(e, (r * (d - h)).sqrt()) * (d - h);
        assert!((kt / ((f2 - f1) / (2.0 * h)) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn max_overlap_balances_kinetic_energy() {
        let (e, r, m, v): (f64, f64, f64, f64) = (1e8, 1e-4, 1e-7, 0.3);
        let d = max_overlap(e, r, m, v);
        assert!((energy(e, r, d) / (0.5 * m * v * v) - 1.0).abs() < 1e-12);
    }
}
