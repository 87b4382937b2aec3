//! The analysis' summary (`summary.md`) and figures, from what it collected.

use super::collected::{Collected, StrengthRow, symlog, theta_color};
use super::figures::{Curve, Plot, save};
use super::fits::Law;
use super::options::AnalysisOptions;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

pub(super) fn cdf_figure(c: &Collected, row: &StrengthRow, figures: &Path) -> anyhow::Result<()> {
    if row.fits.is_empty() {
        return Ok(());
    }
    let values = &c.pooled[&(row.theta.clone(), row.cycles)];
    let (x, p) = super::fits::empirical_cdf(values);
    let mut curves = vec![Curve {
        label: "empirical".into(),
        points: x.iter().copied().zip(p.iter().copied()).collect(),
        markers: true,
        ..Curve::default()
    }];
    let (lo, hi) = (x[0], x[x.len() - 1]);
    for fit in &row.fits {
        let pts = (0..=100)
            .map(|k| lo + (hi - lo) * k as f64 / 100.0)
            .map(|v| (v, fit.law.cdf(&fit.params, v)))
            .collect();
        curves.push(Curve {
            label: format!("{} (R² = {:.3})", fit.law.name(), fit.r_squared),
            points: pts,
            ..Curve::default()
        });
    }
    save(
        &Plot {
            title: format!("CDF of strengths, θ = {}°, N = {}", row.theta, row.cycles),
            x_label: "peak force F_s (N)".into(),
            y_label: "cumulative probability P(F_s)".into(),
            curves,
            y_range: Some((0.0, 1.0)),
        },
        &figures.join(format!("cdf_theta{}_N{}", row.theta, row.cycles)),
    )
}

pub(super) fn summary_text(
    c: &Collected,
    rows: &[StrengthRow],
    o: &AnalysisOptions,
) -> anyhow::Result<String> {
    let mut s = format!(
        "# tangle analysis\n\n## Strength\n\nStrength values: force peaks followed by a drop of more than \
         {:.0} %, re-armed only after a rise of that fraction from the trough, and at least 5 % of the \
         curve's maximum and {} staple weights (`src/analysis/peaks.rs`); forces are means over each \
         sampling interval. Pooled over seeds per configuration, F_s in N. ⟨ln F_s⟩ and σ are the \
         moments of ln F_s; μ_LN and σ_LN are the log-normal least-squares fit to the CDF; E·l² \
         normalises. R² of each law against the empirical CDF (the best in bold).\n\n\
         | θ (°) | N | peaks | ⟨ln F_s⟩ | σ(ln F_s) | ⟨ln(F_s/E·l²)⟩ | μ_LN | σ_LN | R² log-normal | R² Weibull | R² normal | R² exponential |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|\n",
        100.0 * o.peak_drop,
        o.floor_weights
    );
    for row in rows {
        if row.count == 0 {
            writeln!(
                s,
                "| {} | {} | 0 | — | — | — | — | — | — | — | — | — |",
                row.theta, row.cycles
            )?;
            continue;
        }
        let best = row.fits.first().map(|f| f.law);
        let r2 = |law: Law| {
            row.fits
                .iter()
                .find(|f| f.law == law)
                .map_or("—".to_string(), |f| {
                    if Some(law) == best {
                        format!("**{:.4}**", f.r_squared)
                    } else {
                        format!("{:.4}", f.r_squared)
                    }
                })
        };
        let ln = row.fits.iter().find(|f| f.law == Law::LogNormal);
        let (mu, sigma) = ln.map_or(("—".into(), "—".into()), |f| {
            (format!("{:.4}", f.params[0]), format!("{:.4}", f.params[1]))
        });
        writeln!(
            s,
            "| {} | {} | {} | {:.4} | {:.4} | {:.4} | {mu} | {sigma} | {} | {} | {} | {} |",
            row.theta,
            row.cycles,
            row.count,
            row.mean_ln,
            row.sd_ln,
            row.mean_ln - row.ln_el2,
            r2(Law::LogNormal),
            r2(Law::Weibull),
            r2(Law::Normal),
            r2(Law::Exponential)
        )?;
    }
    if rows.is_empty() {
        s.push_str("| — | — | 0 | — | — | — | — | — | — | — | — | — |\n");
    }
    s.push_str(&format!(
        "\n## Entanglement after vibration\n\n⟨T⟩ per staple ({} engagement), mean over seeds, with both \
         net definitions (`src/analysis/entanglement.rs`): half-U (the U split at the crown's midpoint, \
         closed at each tip's depth) and per-leg (closed by the line from the tip to the crown's \
         midpoint). The stored vibration state at a whole cycle is the bed in motion (the box \
         moves up at full speed; at Γ ≈ 4 the bed is in the air); where the pull keeps a snapshot \
         at u/L = 0 (`[pull] snapshots = [0.0, …]`), the last columns are the bed at rest after \
         the N cycles, relaxed with the rods in, as the paper counts it.\n\n\
         | θ (°) | N | seeds | ⟨T⟩ half-U | ⟨T⟩ per-leg | at rest: seeds | half-U | per-leg |\n\
         |---|---|---|---|---|---|---|---|\n",
        if o.reciprocal { "reciprocal" } else { "one-way" }
    ));
    let means = |ts: &[[f64; 2]]| {
        let m = ts.len() as f64;
        let (a, b) = ts.iter().fold((0.0, 0.0), |(a, b), t| (a + t[0], b + t[1]));
        (ts.len(), a / m, b / m)
    };
    for (key, ts) in &c.t_by_config {
        let (k, a, b) = means(ts);
        let rest = match c.t_at_rest.get(key) {
            Some(r) => {
                let (k, a, b) = means(r);
                format!("{k} | {a:.3} | {b:.3}")
            }
            None => "0 | — | —".into(),
        };
        writeln!(
            s,
            "| {} | {} | {k} | {a:.3} | {b:.3} | {rest} |",
            key.0, key.1
        )?;
    }
    s.push_str(
        "\nTables: `strengths.csv` (every peak and its minimum), `fits.csv` (Weibull k, λ; normal μ, σ; \
         log-normal μ, σ; exponential rate; R²), `entanglement.csv` (⟨T⟩ at each stored state with both nets, \
         and the rates over the fixed-interval record since the previous stored state: NaN where undefined), \
         `rates.csv` (every fixed-interval record of the stages: per cycle, or per unit u/L), \
         `force_chains.csv` (per staple: backbone tension at the pull's force maximum and at each snapshot, \
         and membership of the 75 % chain), `force_chain_sizes.csv`. Figures (PNG and SVG) in `figures/`: \
         force–extension curves, strength CDFs with the four fits, strength against N, ⟨T⟩ against N and u/L, \
         and the rates against N and u/L. N axes are log₁₀(1 + N), so N = 0 is on them.\n",
    );
    Ok(s)
}

pub(super) fn figures_of(
    c: &Collected,
    rows: &[StrengthRow],
    o: &AnalysisOptions,
    figures: &Path,
) -> anyhow::Result<()> {
    for (theta, curves) in &c.force_curves {
        save(
            &Plot {
                title: format!("Force–extension, θ = {theta}°"),
                x_label: "normalised extension u/L".into(),
                y_label: "bundle force F (N)".into(),
                curves: curves.clone(),
                y_range: None,
            },
            &figures.join(format!("force_extension_theta{theta}")),
        )?;
    }
    let mut by_theta: BTreeMap<&str, (Vec<(f64, f64)>, Vec<f64>)> = BTreeMap::new();
    for row in rows.iter().filter(|r| r.count > 0) {
        let e = by_theta.entry(&row.theta).or_default();
        e.0.push((symlog(row.cycles as f64), row.mean_ln - row.ln_el2));
        e.1.push(row.sd_ln);
    }
    let curves = by_theta
        .into_iter()
        .map(|(theta, (pts, sd))| Curve {
            label: format!("θ = {theta}°"),
            points: pts,
            markers: true,
            error: Some(sd),
            color: theta_color(theta),
        })
        .collect();
    let n_axis = "vibration cycles, log₁₀(1 + N)";
    save(
        &Plot {
            title: "Strength against vibration: moments of ln F_s (mean ± σ)".into(),
            x_label: n_axis.into(),
            y_label: "⟨ln(F_s / E·l²)⟩".into(),
            curves,
            y_range: None,
        },
        &figures.join("strength_vs_N"),
    )?;
    let by_n = |f: fn(&[f64; 5]) -> f64, name: &str| -> Vec<Curve> {
        c.t_vs_n
            .iter()
            .map(|(k, (theta, rows))| Curve {
                label: if name.is_empty() {
                    k.clone()
                } else {
                    format!("{name}, {k}")
                },
                points: rows
                    .iter()
                    .filter(|r| f(r).is_finite())
                    .map(|r| (symlog(r[0]), f(r)))
                    .collect(),
                markers: true,
                color: theta_color(theta),
                ..Curve::default()
            })
            .collect()
    };
    save(
        &Plot {
            title: format!("Entanglement against vibration ({} nets)", o.nets.name()),
            x_label: n_axis.into(),
            y_label: "⟨T⟩ (entanglements per staple)".into(),
            curves: by_n(|r| r[1], ""),
            y_range: None,
        },
        &figures.join("entanglement_vs_N"),
    )?;
    let mut rate_curves = by_n(|r| r[2], "formed");
    rate_curves.extend(by_n(|r| r[3], "lost"));
    save(
        &Plot {
            title: "Entanglement rates against vibration (fixed-interval record)".into(),
            x_label: n_axis.into(),
            y_label: "rate (per staple per cycle)".into(),
            curves: rate_curves,
            y_range: None,
        },
        &figures.join("rates_vs_N"),
    )?;
    let curves = c
        .t_vs_u
        .iter()
        .map(|(k, (theta, pts))| Curve {
            label: k.clone(),
            points: pts.clone(),
            markers: true,
            color: theta_color(theta),
            ..Curve::default()
        })
        .collect();
    save(
        &Plot {
            title: "Entanglement during the pull".into(),
            x_label: "normalised extension u/L".into(),
            y_label: "⟨T⟩ (entanglements per staple)".into(),
            curves,
            y_range: None,
        },
        &figures.join("entanglement_vs_uL"),
    )?;
    let mut curves = Vec::new();
    for (k, (theta, pts)) in &c.rates_vs_u {
        for (name, col) in [("formed", 1), ("lost", 2)] {
            curves.push(Curve {
                label: format!("{name}, {k}"),
                points: pts.iter().map(|r| (r[0], r[col])).collect(),
                markers: col == 2,
                color: theta_color(theta),
                ..Curve::default()
            });
        }
    }
    save(
        &Plot {
            title: "Entanglement rates during the pull (fixed-interval record)".into(),
            x_label: "normalised extension u/L".into(),
            y_label: "rate (per staple per unit u/L)".into(),
            curves,
            y_range: None,
        },
        &figures.join("rates_vs_uL"),
    )
}
