//! `tangle reproduce`: `docs/reproduction.md`, its CSV tables and its figures, regenerated from
//! the stored runs in minutes: the nine claims ([`super::claims`], [`super::claims_more`]), the
//! quasi-static check of the pull speed and the finite-size check.

use super::claims::{Claim, Verdict, pm};
use super::collected::symlog;
use super::figures::{BLUE, Curve, Plot, RED, save};
use super::reproduction::{RunData, gather};
use super::tables::write;
use crate::model_study::{mean_ci95, paired_difference_ci95};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The run folders a report reads.
#[derive(Debug, Clone, Default)]
pub struct ReportInputs {
    /// The reproduction grid's run folder.
    pub main: PathBuf,
    /// Runs of the same beds pulled at other speeds (the quasi-static check).
    pub speeds: Vec<PathBuf>,
    /// Runs of other bundle sizes (the finite-size check).
    pub sizes: Vec<PathBuf>,
}

/// Every claim, in the order.
pub fn all_claims(run: &RunData) -> Vec<Claim> {
    use super::{claims as a, claims_more as b};
    vec![
        a::strength_at_rest(run),
        a::crossover(run),
        a::lognormal_best(run),
        a::entanglement_vs_cycles(run),
        a::entanglement_growth(run),
        a::entanglement_during_pull(run),
        b::rates(run),
        b::force_chains(run),
        b::unconfined(run),
    ]
}

fn color(theta: f64) -> Option<usize> {
    if theta == 90.0 {
        Some(BLUE)
    } else if theta == 20.0 {
        Some(RED)
    } else {
        None
    }
}

/// The per-pull table (`pulls.csv`).
fn pulls_csv(run: &RunData) -> String {
    let mut s = String::from(
        "theta_deg,seed,cycles,reach_extension_ratio,peaks,mean_ln_strength_N,max_force_N,mean_T_rest_half_u,mean_T_rest_per_leg,mean_T_end_half_u,mean_T_end_per_leg,force_chain_fraction\n",
    );
    for p in &run.pulls {
        let rest = p.t_at(0.0).unwrap_or([f64::NAN; 2]);
        let end = p.snapshots.last().map_or([f64::NAN; 2], |s| s.1);
        let _ = writeln!(
            s,
            "{},{},{},{:.4},{},{:.6},{:.6e},{:.4},{:.4},{:.4},{:.4},{:.4}",
            p.theta,
            p.seed,
            p.cycles,
            p.reach(),
            p.strengths.len(),
            p.mean_ln(),
            p.max_force,
            rest[0],
            rest[1],
            end[0],
            end[1],
            p.chain_fraction
        );
    }
    s
}

/// Mean over seeds, and 95 % half-width, of `f` per N of angle θ: points for a figure.
fn per_n(
    run: &RunData,
    theta: f64,
    f: impl Fn(&super::reproduction::PullData) -> f64,
) -> (Vec<(f64, f64)>, Vec<f64>) {
    run.cycles_of(theta)
        .into_iter()
        .filter_map(|n| {
            let v: Vec<f64> = run
                .pulls_at(theta, n)
                .iter()
                .map(|p| f(p))
                .filter(|x| x.is_finite())
                .collect();
            let (m, h) = mean_ci95(&v);
            m.is_finite()
                .then_some(((symlog(n as f64), m), if h.is_finite() { h } else { 0.0 }))
        })
        .unzip()
}

fn plot(title: &str, x: &str, y: &str, curves: Vec<Curve>) -> Plot {
    Plot {
        title: title.into(),
        x_label: x.into(),
        y_label: y.into(),
        curves,
        y_range: None,
    }
}

/// Mean of the tracked ⟨T⟩ or of the rates over windows of `w` u/L, over the pulls given.
fn windows(
    pulls: &[&super::reproduction::PullData],
    w: f64,
    value: impl Fn(&super::reproduction::PullData, f64, f64) -> f64,
) -> Vec<(f64, f64)> {
    let reach = pulls
        .iter()
        .map(|p| p.reach())
        .fold(f64::INFINITY, f64::min);
    if !reach.is_finite() {
        return Vec::new();
    }
    (0..(reach / w).floor() as usize)
        .filter_map(|k| {
            let (a, b) = (k as f64 * w, (k + 1) as f64 * w);
            let v: Vec<f64> = pulls
                .iter()
                .map(|p| value(p, a, b))
                .filter(|x| x.is_finite())
                .collect();
            (!v.is_empty()).then(|| (0.5 * (a + b), v.iter().sum::<f64>() / v.len() as f64))
        })
        .collect()
}

/// The figures that mirror the paper's, into `dir`; returns their names and captions.
fn figures(run: &RunData, dir: &Path) -> anyhow::Result<Vec<(String, String)>> {
    let mut out = Vec::new();
    let thetas = run.thetas();
    let last = |th: f64| run.cycles_of(th).last().copied().unwrap_or(0);
    let mut save_as = |name: &str, caption: String, p: Plot| -> anyhow::Result<()> {
        save(&p, &dir.join(name))?;
        out.push((name.to_string(), caption));
        Ok(())
    };
    // Figs. 4 and 8: ⟨ln(F_s/E·l²)⟩ against N.
    let curves = thetas
        .iter()
        .map(|&th| {
            let (points, error) = per_n(run, th, |p| p.mean_ln() - p.el2.ln());
            Curve {
                label: format!("θ = {th}°"),
                points,
                markers: true,
                error: Some(error),
                color: color(th),
            }
        })
        .collect();
    save_as(
        "fig4_8_strength_vs_N",
        "⟨ln(F_s/E·l²)⟩ against N (mean over seeds ± 95 %), as the paper's Figs. 4 and 8.".into(),
        plot(
            "Strength against vibration",
            "log10(1 + N)",
            "<ln(F_s / E l^2)>",
            curves,
        ),
    )?;
    // Fig. 6: force against extension, N = 0 and the largest N, seed of the first pull.
    for &th in &thetas {
        let curves = [0, last(th)]
            .iter()
            .filter_map(|&n| {
                let p = run.pulls_at(th, n).into_iter().next()?;
                Some(Curve {
                    label: format!("N = {n}, seed {}", p.seed),
                    points: p
                        .ratio
                        .iter()
                        .copied()
                        .zip(p.force.iter().map(|f| 1e3 * f))
                        .collect(),
                    ..Curve::default()
                })
            })
            .collect();
        save_as(
            &format!("fig6_force_extension_theta{th}"),
            format!(
                "Force against u/L, θ = {th}°, N = 0 and N = {}, as the paper's Fig. 6b, c.",
                last(th)
            ),
            plot(
                &format!("Force-extension, θ = {th}°"),
                "u/L",
                "F (mN)",
                curves,
            ),
        )?;
    }
    // Fig. 7: CDF of the pooled strengths of θ = 90° with the four fits.
    for n in [0, last(90.0)] {
        let pooled = run.pooled_strengths(90.0, n);
        if pooled.len() < 3 {
            continue;
        }
        let (x, y) = super::fits::empirical_cdf(&pooled);
        let mut curves = vec![Curve {
            label: format!("{} peaks", pooled.len()),
            points: x
                .iter()
                .copied()
                .map(|v| v * 1e3)
                .zip(y.iter().copied())
                .collect(),
            markers: true,
            ..Curve::default()
        }];
        for f in super::fits::fit_all(&pooled) {
            curves.push(Curve {
                label: format!("{} R² = {:.3}", f.law.name(), f.r_squared),
                points: x
                    .iter()
                    .map(|&v| (v * 1e3, f.law.cdf(&f.params, v)))
                    .collect(),
                ..Curve::default()
            });
        }
        let mut p = plot(
            &format!("CDF of strength, θ = 90°, N = {n}"),
            "F_s (mN)",
            "CDF",
            curves,
        );
        p.y_range = Some((0.0, 1.0));
        save_as(
            &format!("fig7_cdf_theta90_N{n}"),
            format!(
                "CDF of the peak forces of θ = 90° at N = {n}, pooled over seeds, with the four fits (paper Fig. 7)."
            ),
            p,
        )?;
    }
    // Fig. 10c: ⟨T⟩ at rest against N, both nets.
    let mut curves = Vec::new();
    for &th in &thetas {
        for (k, net) in ["half-U", "per-leg"].into_iter().enumerate() {
            let (points, error) = per_n(run, th, |p| p.t_at(0.0).map_or(f64::NAN, |t| t[k]));
            curves.push(Curve {
                label: format!("θ = {th}°, {net}"),
                points,
                markers: k == 0,
                error: Some(error),
                color: color(th),
            });
        }
    }
    save_as("fig10c_T_vs_N", "⟨T⟩ at rest (u/L = 0 snapshot) against N, both net definitions (markers: half-U; line: per-leg), as the paper's Fig. 10c.".into(),
        plot("Entanglement against vibration", "log10(1 + N)", "<T>", curves))?;
    // Fig. 10d: tracked ⟨T⟩ against u/L, N = 0 and the largest N.
    let mut curves = Vec::new();
    for &th in &thetas {
        for n in [0, last(th)] {
            let points = windows(&run.pulls_at(th, n), 0.05, |p, a, b| {
                p.mean_tracked_t_between(a, b)
            });
            curves.push(Curve {
                label: format!("θ = {th}°, N = {n}"),
                points,
                markers: n == 0,
                color: color(th),
                ..Curve::default()
            });
        }
    }
    save_as("fig10d_T_vs_u", "⟨T⟩ (half-U, the pull's record every 0.05 u/L) against u/L, mean over seeds, N = 0 (markers) and the largest N (line), as the paper's Fig. 10d.".into(),
        plot("Entanglement during the pull", "u/L", "<T>", curves))?;
    // Fig. 11a: rates against N (windows between kept N), Fig. 11b: against u/L.
    let mut curves = Vec::new();
    for &th in &thetas {
        let vibs: Vec<_> = run.vibrations.iter().filter(|v| v.theta == th).collect();
        let kept = vibs.first().map(|v| v.kept.clone()).unwrap_or_default();
        for (what, pick) in [("formed", 0usize), ("lost", 1), ("net", 2)] {
            let points = kept
                .windows(2)
                .filter_map(|w| {
                    let v: Vec<f64> = vibs
                        .iter()
                        .map(|x| {
                            let r = x.track.rates_over(w[0] as f64, w[1] as f64);
                            [r.formed, r.lost, r.net][pick]
                        })
                        .filter(|x| x.is_finite())
                        .collect();
                    (!v.is_empty())
                        .then(|| (symlog(w[1] as f64), v.iter().sum::<f64>() / v.len() as f64))
                })
                .collect();
            curves.push(Curve {
                label: format!("θ = {th}°, {what}"),
                points,
                markers: pick == 0,
                color: color(th),
                ..Curve::default()
            });
        }
    }
    save_as("fig11a_rates_vs_N", "Entanglements formed, lost and net per staple per cycle, over the windows between kept N (plotted at the window's end), mean over seeds, as the paper's Fig. 11a.".into(),
        plot("Entanglement rates against vibration", "log10(1 + N)", "per staple per cycle", curves))?;
    let mut curves = Vec::new();
    for &th in &thetas {
        for (what, pick) in [("formed", 0usize), ("lost", 1)] {
            let points = windows(&run.pulls_at(th, last(th)), 0.2, |p, a, b| {
                let r = p.track.rates_over(a, b);
                if pick == 0 { r.formed } else { r.lost }
            });
            curves.push(Curve {
                label: format!("θ = {th}°, {what}"),
                points,
                markers: pick == 0,
                color: color(th),
                ..Curve::default()
            });
        }
    }
    save_as("fig11b_rates_vs_u", "Entanglements formed and lost per staple per unit u/L during the pull from the largest N, over 0.2 u/L windows, mean over seeds, as the paper's Fig. 11b.".into(),
        plot("Entanglement rates during the pull", "u/L", "per staple per unit u/L", curves))?;
    // Fig. 12: the unconfined vibration.
    if !run.unconfined.is_empty() {
        let mut curves = Vec::new();
        for u in &run.unconfined {
            let a0 = u.points.first().map_or(1.0, |p| p.footprint_m2);
            curves.push(Curve {
                label: format!("⟨T⟩ half-U, seed {}", u.seed),
                points: u
                    .points
                    .iter()
                    .map(|p| (symlog(p.cycles as f64), p.t[0]))
                    .collect(),
                markers: true,
                ..Curve::default()
            });
            curves.push(Curve {
                label: format!("footprint / initial, seed {}", u.seed),
                points: u
                    .points
                    .iter()
                    .map(|p| (symlog(p.cycles as f64), p.footprint_m2 / a0))
                    .collect(),
                ..Curve::default()
            });
        }
        save_as("fig12_unconfined", "The unconfined vibration: ⟨T⟩ (markers) and the footprint over its initial value (lines) against the unconfined cycles, as the paper's Fig. 12.".into(),
            plot("Unconfined vibration", "log10(1 + K)", "<T>, footprint ratio", curves))?;
    }
    Ok(out)
}

/// The quasi-static check: each speed run paired with the main run by (θ, seed, N), over the
/// u/L both reached.
fn speed_section(main: &RunData, runs: &[RunData]) -> String {
    let mut s = String::from("## Quasi-static check of the pull\n\n");
    if runs.is_empty() {
        s.push_str("Pending: no pulls at other speeds yet (`pipelines/reproduce_speed_half.toml`, `reproduce_speed_double.toml`).\n\n");
        return s;
    }
    s.push_str("The same beds (the main run's vibration states) pulled at other speeds, paired with the main run's pulls by (θ, seed, N) over the u/L both reached. Seed noise: the standard deviation over seeds of the main run's value at that (θ, N).\n\n| speed / default | θ | N | pairs | up to u/L | Δ⟨ln F_s⟩ (paired) | seed noise of ⟨ln F_s⟩ | Δ⟨T⟩ during the pull (paired) | seed noise of ⟨T⟩ | below the noise |\n|---|---|---|---|---|---|---|---|---|---|\n");
    for r in runs {
        let factor = if main.pull_speed > 0.0 {
            r.pull_speed / main.pull_speed
        } else {
            f64::NAN
        };
        for th in r.thetas() {
            for n in r.cycles_of(th) {
                let (mine, theirs) = (main.pulls_at(th, n), r.pulls_at(th, n));
                let pairs: Vec<_> = theirs
                    .iter()
                    .filter_map(|p| Some((mine.iter().find(|m| m.seed == p.seed)?, *p)))
                    .collect();
                if pairs.is_empty() {
                    continue;
                }
                let until = pairs
                    .iter()
                    .map(|(a, b)| a.reach().min(b.reach()))
                    .fold(f64::INFINITY, f64::min);
                let col =
                    |f: &dyn Fn(&super::reproduction::PullData) -> f64| -> (Vec<f64>, Vec<f64>) {
                        pairs.iter().map(|(a, b)| (f(b), f(a))).unzip()
                    };
                let (lf_o, lf_m) = col(&|p| p.mean_ln_until(until));
                let (t_o, t_m) = col(&|p| p.mean_tracked_t_until(until));
                let sd = |v: &[f64]| {
                    let (m, _) = mean_ci95(v);
                    let k = v.len().max(2) as f64 - 1.0;
                    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / k).sqrt()
                };
                let (dl, dt) = (
                    paired_difference_ci95(&lf_o, &lf_m),
                    paired_difference_ci95(&t_o, &t_m),
                );
                let (nl, nt) = (sd(&lf_m), sd(&t_m));
                let ok = dl.0.abs() < nl && dt.0.abs() < nt;
                let _ = writeln!(
                    s,
                    "| ×{factor:.2} | {th}° | {n} | {} | {until:.2} | {} | {nl:.3} | {} | {nt:.3} | {} |",
                    pairs.len(),
                    pm(dl),
                    pm(dt),
                    if ok { "yes" } else { "no" }
                );
            }
        }
    }
    s.push('\n');
    s
}

/// Pulls shorter than this (u/L) give no strength in the finite-size table: the 1,000-staple
/// runs only insert the rods, for ⟨T⟩ at rest.
const MIN_STRENGTH_REACH: f64 = 0.2;

/// The finite-size check: beds as pluviated and ⟨ln F_s⟩, ⟨T⟩ at rest at N = 0 per bundle size.
fn size_section(main: &RunData, runs: &[RunData]) -> String {
    let mut s = String::from("## Finite-size check\n\n");
    let mut all: Vec<&RunData> = runs.iter().collect();
    all.push(main);
    all.sort_by_key(|r| r.beds.first().map_or(0, |b| b.staples));
    if runs.is_empty() {
        s.push_str(
            "Pending: only the main run's size is in (`pipelines/reproduce_size*.toml`).\n\n",
        );
    }
    let until = all
        .iter()
        .flat_map(|r| r.pulls_at(90.0, 0).into_iter().chain(r.pulls_at(20.0, 0)))
        .map(|p| p.reach())
        .filter(|&u| u >= MIN_STRENGTH_REACH)
        .fold(f64::INFINITY, f64::min);
    let _ = writeln!(
        s,
        "Beds as pluviated, and the pulls at N = 0 compared over the u/L all of them reached ({until:.2}); mean ± 95 % over seeds.\n\n| staples | θ | beds | H_95 (crowns) | packing | ⟨T⟩ half-U as pluviated | ⟨T⟩ per-leg | pulls | ⟨ln F_s⟩ to u/L {until:.2} | ⟨T⟩ at rest, half-U |\n|---|---|---|---|---|---|---|---|---|---|"
    );
    for r in all {
        let staples = r.beds.first().map_or(0, |b| b.staples);
        for th in [20.0, 90.0] {
            let beds: Vec<_> = r.beds.iter().filter(|b| b.theta == th).collect();
            if beds.is_empty() {
                continue;
            }
            let col = |f: &dyn Fn(&super::reproduction::BedData) -> f64| {
                pm(mean_ci95(&beds.iter().map(|b| f(b)).collect::<Vec<_>>()))
            };
            let pulls = r.pulls_at(th, 0);
            let lf: Vec<f64> = pulls
                .iter()
                .filter(|p| p.reach() >= MIN_STRENGTH_REACH)
                .map(|p| p.mean_ln_until(until))
                .filter(|x| x.is_finite())
                .collect();
            let tr: Vec<f64> = pulls
                .iter()
                .filter_map(|p| p.t_at(0.0).map(|t| t[0]))
                .collect();
            let _ = writeln!(
                s,
                "| {staples} | {th}° | {} | {} | {} | {} | {} | {} | {} | {} |",
                beds.len(),
                col(&|b| b.height_crowns),
                col(&|b| b.packing),
                col(&|b| b.t[0]),
                col(&|b| b.t[1]),
                pulls.len(),
                pm(mean_ci95(&lf)),
                pm(mean_ci95(&tr))
            );
        }
    }
    s.push('\n');
    s
}

/// Writes the report to `md` (e.g. `docs/reproduction.md`) and its tables and figures to the
/// folder beside it of the same stem (`docs/reproduction/`); returns the verdicts.
pub fn write_report(inputs: &ReportInputs, md: &Path) -> anyhow::Result<Vec<(u8, Verdict)>> {
    let main = gather(&inputs.main)?;
    let speeds = inputs
        .speeds
        .iter()
        .filter(|d| d.is_dir())
        .map(|d| gather(d))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let sizes = inputs
        .sizes
        .iter()
        .filter(|d| d.is_dir())
        .map(|d| gather(d))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let dir = md.with_extension("");
    std::fs::create_dir_all(&dir)?;
    let rel = dir
        .file_name()
        .map_or("reproduction".into(), |n| n.to_string_lossy().into_owned());
    let claims = all_claims(&main);
    let figs = figures(&main, &dir)?;
    let staples = main.beds.first().map_or(0, |b| b.staples);
    let mut s = String::from(
        "# Reproduction of the paper's simulations\n\nGenerated by `make reproduce` (`tangle reproduce`) from the stored runs; do not edit by hand. Each section sets one of the paper's claims (section III) beside tangle's measurement: means over seeds with 95 % intervals (Student's t; differences between angles Welch, between N of one chain paired by seed), a verdict by the rule stated, and why.\n\n",
    );
    let _ = writeln!(
        s,
        "**Scale.** {} staples per bundle in `{}` ({} beds, {} finished pulls); the paper's bundles have 1,000 staples. Pulls to u/L = {:.2}. Why this scale, and its cost: `pipelines/reproduce.toml`. Wall time of the jobs so far (the chains' `clock.csv`): {:.1} h on this machine.\n",
        staples,
        main.dir.display(),
        main.beds.len(),
        main.pulls.len(),
        main.pulls.iter().map(|p| p.reach()).fold(0.0, f64::max),
        main.wall_s / 3600.0
    );
    s.push_str("| claim | verdict |\n|---|---|\n");
    for c in &claims {
        let _ = writeln!(s, "| {}. {} | {} |", c.number, c.title, c.verdict.text());
    }
    s.push('\n');
    let mut verdicts = String::from("claim,title,verdict\n");
    for c in &claims {
        let _ = writeln!(
            s,
            "## {}. {}\n\n**Paper.** {}\n\n**tangle.**\n\n{}\n**Verdict: {}.** {}.\n",
            c.number,
            c.title,
            c.paper,
            if c.measured.is_empty() {
                "No data yet.\n".into()
            } else {
                c.measured.clone()
            },
            c.verdict.text(),
            c.reason
        );
        let _ = writeln!(
            verdicts,
            "{},\"{}\",{}",
            c.number,
            c.title,
            c.verdict.text()
        );
    }
    s.push_str(&speed_section(&main, &speeds));
    s.push_str(&size_section(&main, &sizes));
    s.push_str("## Figures\n\n");
    for (name, caption) in &figs {
        let _ = writeln!(
            s,
            "- [`{name}.png`]({rel}/{name}.png) ({rel}/{name}.svg): {caption}"
        );
    }
    s.push_str("\nThe force-chain snapshots of the paper's Fig. 9 are rendered by `tangle analyze` into the run folder's `analysis/figures/snapshots/`.\n\nTables: `pulls.csv` (one row per pull), `verdicts.csv`.\n");
    write(&dir.join("pulls.csv"), &pulls_csv(&main))?;
    write(&dir.join("verdicts.csv"), &verdicts)?;
    write(md, &s)?;
    Ok(claims.iter().map(|c| (c.number, c.verdict)).collect())
}
