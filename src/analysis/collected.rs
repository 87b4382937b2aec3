//! What the analysis accumulates over a run's chains before it writes tables and figures.

use super::figures::{BLUE, Curve, RED};
use std::collections::BTreeMap;

/// Row of the strength summary: statistics of the pooled strengths of one (θ, N).
pub(super) struct StrengthRow {
    pub(super) theta: String,
    pub(super) cycles: u64,
    pub(super) count: usize,
    pub(super) mean_ln: f64,
    pub(super) sd_ln: f64,
    pub(super) ln_el2: f64,
    pub(super) fits: Vec<super::fits::Fit>,
}

/// Tables and figures that `analyze_options` accumulates over the chains.
#[derive(Default)]
pub(super) struct Collected {
    pub(super) strengths: String,
    pub(super) entanglement: String,
    pub(super) rates: String,
    pub(super) chains: String,
    pub(super) chain_sizes: String,
    pub(super) pooled: BTreeMap<(String, u64), Vec<f64>>,
    pub(super) el2: BTreeMap<(String, u64), f64>,
    /// (θ, N) → ⟨T⟩ per seed, both nets, after vibration.
    pub(super) t_by_config: BTreeMap<(String, u64), Vec<[f64; 2]>>,
    /// (θ, N) → ⟨T⟩ per seed, both nets, at the pull's start (its u/L = 0 snapshot: the bed at
    /// rest after N cycles), where the pipeline keeps one.
    pub(super) t_at_rest: BTreeMap<(String, u64), Vec<[f64; 2]>>,
    pub(super) force_curves: BTreeMap<String, Vec<Curve>>,
    /// label → (θ, rows of (N, ⟨T⟩, formed, lost, net)).
    pub(super) t_vs_n: BTreeMap<String, (String, Vec<[f64; 5]>)>,
    /// label → (θ, rows of (u/L, ⟨T⟩)).
    pub(super) t_vs_u: BTreeMap<String, (String, Vec<(f64, f64)>)>,
    /// label → (θ, rows of (u/L, formed, lost)).
    pub(super) rates_vs_u: BTreeMap<String, (String, Vec<[f64; 3]>)>,
}

/// The paper's colour of a crown–leg angle (a palette index), if it has one.
pub(super) fn theta_color(theta: &str) -> Option<usize> {
    match theta {
        "90" => Some(BLUE),
        "20" => Some(RED),
        _ => None,
    }
}

/// The symmetric-log coordinate of a cycle count: log₁₀(1 + N), so N = 0 sits at 0.
pub(super) fn symlog(n: f64) -> f64 {
    n.signum() * n.abs().ln_1p() / std::f64::consts::LN_10
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn symlog_puts_zero_cycles_on_the_axis() {
        assert_eq!(symlog(0.0), 0.0);
        assert!((symlog(9.0) - 1.0).abs() < 1e-12);
        assert!((symlog(999.0) - 3.0).abs() < 1e-12);
    }
}
