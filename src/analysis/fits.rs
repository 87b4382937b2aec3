//! Least-squares fits of the Weibull, normal, log-normal and exponential CDFs to an empirical CDF.
//!
//! The empirical CDF of n values uses the plotting positions p_i = (i + ½)/n of the sorted values.
//! Each law's parameters minimise Σ (F(x_i) − p_i)² (Nelder–Mead in log-parameters where a
//! parameter must be positive); R² = 1 − SS_res/SS_tot against the p_i names the best fit.

use statrs::distribution::{ContinuousCDF, Exp, LogNormal, Normal, Weibull};

/// The four candidate laws.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Law {
    /// F = 1 − exp(−(x/λ)^k); parameters (k, λ).
    Weibull,
    /// Parameters (μ, σ).
    Normal,
    /// ln x normal; parameters (μ, σ) of ln x.
    LogNormal,
    /// F = 1 − exp(−r·x); parameter (r).
    Exponential,
}

impl Law {
    /// All laws in report order.
    pub const ALL: [Law; 4] = [Law::Weibull, Law::Normal, Law::LogNormal, Law::Exponential];

    /// Lower-case name.
    pub fn name(&self) -> &'static str {
        match self {
            Law::Weibull => "weibull",
            Law::Normal => "normal",
            Law::LogNormal => "lognormal",
            Law::Exponential => "exponential",
        }
    }

    /// Names of the parameters, in `Fit::params` order.
    pub fn param_names(&self) -> &'static [&'static str] {
        match self {
            Law::Weibull => &["shape_k", "scale_lambda"],
            Law::Normal | Law::LogNormal => &["mu", "sigma"],
            Law::Exponential => &["rate"],
        }
    }

    /// CDF at `x` for natural parameters `p` (NaN for invalid parameters).
    pub fn cdf(&self, p: &[f64], x: f64) -> f64 {
        match self {
            Law::Weibull => Weibull::new(p[0], p[1]).map_or(f64::NAN, |d| d.cdf(x)),
            Law::Normal => Normal::new(p[0], p[1]).map_or(f64::NAN, |d| d.cdf(x)),
            Law::LogNormal => LogNormal::new(p[0], p[1]).map_or(f64::NAN, |d| d.cdf(x)),
            Law::Exponential => Exp::new(p[0]).map_or(f64::NAN, |d| d.cdf(x)),
        }
    }

    /// Inverse CDF (for synthetic samples).
    pub fn quantile(&self, p: &[f64], q: f64) -> f64 {
        match self {
            Law::Weibull => Weibull::new(p[0], p[1]).map_or(f64::NAN, |d| d.inverse_cdf(q)),
            Law::Normal => Normal::new(p[0], p[1]).map_or(f64::NAN, |d| d.inverse_cdf(q)),
            Law::LogNormal => LogNormal::new(p[0], p[1]).map_or(f64::NAN, |d| d.inverse_cdf(q)),
            Law::Exponential => Exp::new(p[0]).map_or(f64::NAN, |d| d.inverse_cdf(q)),
        }
    }

    fn to_natural(self, u: &[f64]) -> Vec<f64> {
        match self {
            Law::Weibull => vec![u[0].exp(), u[1].exp()],
            Law::Normal | Law::LogNormal => vec![u[0], u[1].exp()],
            Law::Exponential => vec![u[0].exp()],
        }
    }

    fn start(&self, x: &[f64]) -> Vec<f64> {
        let n = x.len() as f64;
        let mean = x.iter().sum::<f64>() / n;
        let sd = (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n)
            .sqrt()
            .max(1e-12 * mean.abs().max(1e-300));
        match self {
            Law::Weibull => {
                let k = (1.2 * mean / sd).clamp(0.2, 50.0);
                vec![k.ln(), mean.max(1e-300).ln()]
            }
            Law::Normal => vec![mean, sd.ln()],
            Law::LogNormal => {
                let l: Vec<f64> = x.iter().map(|v| v.max(1e-300).ln()).collect();
                let m = l.iter().sum::<f64>() / n;
                let s = (l.iter().map(|v| (v - m).powi(2)).sum::<f64>() / n)
                    .sqrt()
                    .max(1e-9);
                vec![m, s.ln()]
            }
            Law::Exponential => vec![(1.0 / mean.max(1e-300)).ln()],
        }
    }
}

/// One fitted law.
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    /// The law.
    pub law: Law,
    /// Natural parameters (see [`Law::param_names`]).
    pub params: Vec<f64>,
    /// Coefficient of determination against the empirical CDF.
    pub r_squared: f64,
}

/// Sorted values and their plotting positions (i + ½)/n.
pub fn empirical_cdf(values: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let mut x = values.to_vec();
    x.sort_by(f64::total_cmp);
    let n = x.len() as f64;
    let p = (0..x.len()).map(|i| (i as f64 + 0.5) / n).collect();
    (x, p)
}

/// Minimises `f` from `start` with the Nelder–Mead simplex.
pub fn nelder_mead(
    f: &dyn Fn(&[f64]) -> f64,
    start: &[f64],
    step: f64,
    iterations: usize,
) -> Vec<f64> {
    let d = start.len();
    let mut simplex: Vec<Vec<f64>> = vec![start.to_vec()];
    for k in 0..d {
        let mut v = start.to_vec();
        v[k] += step;
        simplex.push(v);
    }
    let mut values: Vec<f64> = simplex.iter().map(|v| f(v)).collect();
    for _ in 0..iterations {
        let mut order: Vec<usize> = (0..=d).collect();
        order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
        simplex = order.iter().map(|&k| simplex[k].clone()).collect();
        values = order.iter().map(|&k| values[k]).collect();
        if (values[d] - values[0]).abs() <= 1e-15 * values[0].abs().max(1e-30) {
            break;
        }
        let centroid: Vec<f64> = (0..d)
            .map(|j| simplex[..d].iter().map(|v| v[j]).sum::<f64>() / d as f64)
            .collect();
        let along = |t: f64| -> Vec<f64> {
            (0..d)
                .map(|j| centroid[j] + t * (simplex[d][j] - centroid[j]))
                .collect()
        };
        let reflected = along(-1.0);
        let fr = f(&reflected);
        if fr < values[0] {
            let expanded = along(-2.0);
            let fe = f(&expanded);
            if fe < fr {
                simplex[d] = expanded;
                values[d] = fe;
            } else {
                simplex[d] = reflected;
                values[d] = fr;
            }
        } else if fr < values[d - 1] {
            simplex[d] = reflected;
            values[d] = fr;
        } else {
            let contracted = if fr < values[d] {
                along(-0.5)
            } else {
                along(0.5)
            };
            let fc = f(&contracted);
            if fc < values[d].min(fr) {
                simplex[d] = contracted;
                values[d] = fc;
            } else {
                for k in 1..=d {
                    simplex[k] = (0..d)
                        .map(|j| simplex[0][j] + 0.5 * (simplex[k][j] - simplex[0][j]))
                        .collect();
                    values[k] = f(&simplex[k]);
                }
            }
        }
    }
    let best = (0..=d)
        .min_by(|&a, &b| values[a].total_cmp(&values[b]))
        .expect("non-empty");
    simplex[best].clone()
}

/// Fits `law` to `values` (at least two).
pub fn fit(law: Law, values: &[f64]) -> Fit {
    let (x, p) = empirical_cdf(values);
    let sse = |u: &[f64]| -> f64 {
        let nat = law.to_natural(u);
        let s: f64 = x
            .iter()
            .zip(&p)
            .map(|(xi, pi)| (law.cdf(&nat, *xi) - pi).powi(2))
            .sum();
        if s.is_finite() { s } else { f64::MAX }
    };
    let mut u = law.start(&x);
    for _ in 0..3 {
        u = nelder_mead(&sse, &u, 0.1, 4000);
    }
    let mean_p = p.iter().sum::<f64>() / p.len() as f64;
    let ss_tot: f64 = p.iter().map(|v| (v - mean_p).powi(2)).sum();
    Fit {
        law,
        params: law.to_natural(&u),
        r_squared: 1.0 - sse(&u) / ss_tot,
    }
}

/// All four fits, best first: highest R², and among fits tied within 1e-9 (the exponential is
/// the Weibull with k = 1) the one with fewer parameters.
pub fn fit_all(values: &[f64]) -> Vec<Fit> {
    let mut fits: Vec<Fit> = Law::ALL.iter().map(|&l| fit(l, values)).collect();
    fits.sort_by(|a, b| b.r_squared.total_cmp(&a.r_squared));
    let top = fits[0].r_squared;
    if let Some(k) = (0..fits.len())
        .filter(|&k| fits[k].r_squared >= top - 1e-9)
        .min_by_key(|&k| fits[k].params.len())
    {
        let best = fits.remove(k);
        fits.insert(0, best);
    }
    fits
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(law: Law, p: &[f64], n: usize) -> Vec<f64> {
        (0..n)
            .map(|i| law.quantile(p, (i as f64 + 0.5) / n as f64))
            .collect()
    }

    #[test]
    fn each_law_recovers_its_parameters_and_wins() {
        let cases: [(Law, Vec<f64>); 4] = [
            (Law::Weibull, vec![2.5, 3e-3]),
            (Law::Normal, vec![5e-3, 1e-3]),
            (Law::LogNormal, vec![-6.0, 0.6]),
            (Law::Exponential, vec![400.0]),
        ];
        for (law, truth) in cases {
            let x = sample(law, &truth, 2000);
            let fits = fit_all(&x);
            assert_eq!(fits[0].law, law, "{law:?} should fit itself best: {fits:?}");
            let own = fits.iter().find(|f| f.law == law).unwrap();
            for (a, b) in own.params.iter().zip(&truth) {
                assert!(
                    (a / b - 1.0).abs() < 1e-3,
                    "{law:?}: {:?} vs {truth:?}",
                    own.params
                );
            }
            assert!(own.r_squared > 0.999999);
        }
    }

    #[test]
    fn nelder_mead_finds_a_quadratic_minimum() {
        let f = |u: &[f64]| (u[0] - 1.5).powi(2) + 10.0 * (u[1] + 0.5).powi(2);
        let m = nelder_mead(&f, &[0.0, 0.0], 0.5, 2000);
        assert!((m[0] - 1.5).abs() < 1e-6 && (m[1] + 0.5).abs() < 1e-6);
    }
}
