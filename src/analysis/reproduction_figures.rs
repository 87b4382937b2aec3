//! The figures of the reproduction report, each named after the paper's figure it mirrors
//! (`fig4_8_strength_vs_N`, `fig6_…`, `fig7_…`, `fig9_…`, `fig10c_…`, `fig10d_…`, `fig11a_…`,
//! `fig11b_…`, `fig12_…`), as PNG and SVG beside `docs/reproduction.md`.

use super::collected::symlog;
use super::figures::{BLUE, Curve, Plot, RED, save};
use super::reproduction::RunData;
use crate::model_study::mean_ci95;
use std::path::Path;

fn color(theta: f64) -> Option<usize> {
    if theta == 90.0 {
        Some(BLUE)
    } else if theta == 20.0 {
        Some(RED)
    } else {
        None
    }
}

/// Mean over seeds, and 95 % half-width, of the values `at(n)` per N of `ns`: points for a
/// figure (the non-finite values left out, an N without any too).
fn points_per_n(ns: Vec<u64>, at: impl Fn(u64) -> Vec<f64>) -> (Vec<(f64, f64)>, Vec<f64>) {
    ns.into_iter()
        .filter_map(|n| {
            let v: Vec<f64> = at(n).into_iter().filter(|x| x.is_finite()).collect();
            let (m, h) = mean_ci95(&v);
            m.is_finite()
                .then_some(((symlog(n as f64), m), if h.is_finite() { h } else { 0.0 }))
        })
        .unzip()
}

/// [`points_per_n`] of `f` over the finished pulls of angle θ.
fn per_n(
    run: &RunData,
    theta: f64,
    f: impl Fn(&super::reproduction::PullData) -> f64,
) -> (Vec<(f64, f64)>, Vec<f64>) {
    points_per_n(run.cycles_of(theta), |n| {
        run.pulls_at(theta, n).iter().map(|p| f(p)).collect()
    })
}

/// [`points_per_n`] of ⟨T⟩ at rest (net `k`) of angle θ, from every rest snapshot (pull
/// finished or not).
fn rest_per_n(run: &RunData, theta: f64, k: usize) -> (Vec<(f64, f64)>, Vec<f64>) {
    points_per_n(run.rest_cycles_of(theta), |n| {
        super::claims::t_rest(run, theta, n, k)
            .into_iter()
            .map(|r| r.1)
            .collect()
    })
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
pub(super) fn figures(run: &RunData, dir: &Path) -> anyhow::Result<Vec<(String, String)>> {
    let mut out = Vec::new();
    let thetas = run.thetas();
    let last = |th: f64| run.cycles_of(th).last().copied().unwrap_or(0);
    // N = 0 and the largest N, once each while N = 0 is the only one.
    let ends = |th: f64| {
        let mut v = vec![0, last(th)];
        v.dedup();
        v
    };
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
        let curves = ends(th)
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
            match last(th) {
                0 => format!(
                    "Force against u/L, θ = {th}°, N = 0 (no vibrated pull yet), as the paper's Fig. 6b."
                ),
                n => format!(
                    "Force against u/L, θ = {th}°, N = 0 and N = {n}, as the paper's Fig. 6b, c."
                ),
            },
            plot(
                &format!("Force-extension, θ = {th}°"),
                "u/L",
                "F (mN)",
                curves,
            ),
        )?;
    }
    // Fig. 7: CDF of the pooled strengths of θ = 90° with the four fits.
    for n in ends(90.0) {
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
            let (points, error) = rest_per_n(run, th, k);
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
        for n in ends(th) {
            let points = windows(&run.pulls_at(th, n), 0.05, |p, a, b| {
                p.mean_tracked_t_between(a, b)
            });
            curves.push(curve(format!("θ = {th}°, N = {n}"), points, n == 0, th));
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
            curves.push(curve(format!("θ = {th}°, {what}"), points, pick == 0, th));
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
            curves.push(curve(format!("θ = {th}°, {what}"), points, pick == 0, th));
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

/// The paper's Fig. 9: the 75 % force chain of the pulls from N = 0 and the largest N of each
/// angle, at u/L = 0.8 (during the pull, as the paper shows them) or else at the pull's end,
/// of the lowest seed whose states this machine has: rendered from the state (`tools/render.py`
/// through the Python that `make pyenv` builds), or else copied from the renderings `tangle
/// analyze` made of seed 1 (`analysis/figures/snapshots`). None where neither is at hand.
pub(super) fn force_chain_snapshots(
    run: &RunData,
    dir: &Path,
) -> anyhow::Result<Vec<(String, String)>> {
    let mut out = Vec::new();
    let snapshots = run.dir.join("analysis/figures/snapshots");
    for th in run.thetas() {
        let mut ends = vec![0, run.cycles_of(th).last().copied().unwrap_or(0)];
        ends.dedup();
        for n in ends {
            let name = format!("fig9_force_chain_theta{th}_N{n}");
            let png = dir.join(format!("{name}.png"));
            if let Some((seed, when)) = render_fig9(run, th, n, &png) {
                out.push((name, format!("The 75 % force chain {when}, θ = {th}°, N = {n}, seed {seed} (`tools/render.py`, as the paper's Fig. 9).")));
                continue;
            }
            let stem = format!("theta{th:05.1}_seed1_pull_N{n:06}");
            let Some((from, when)) = [
                (format!("{stem}_u0.800_force_chain.png"), "at u/L = 0.8"),
                (format!("{stem}_force_chain.png"), "at the end of the pull"),
            ]
            .into_iter()
            .map(|(f, w)| (snapshots.join(f), w))
            .find(|(f, _)| f.is_file()) else {
                continue;
            };
            std::fs::copy(&from, &png)?;
            out.push((name, format!("The 75 % force chain {when}, θ = {th}°, N = {n}, seed 1 (rendered by `tangle render`, as the paper's Fig. 9).")));
        }
    }
    Ok(out)
}

/// Renders Fig. 9's panel for (θ, N) from the lowest seed whose finished pull's state is in the
/// run folder; returns (seed, when in the pull), or None (no state here, or no renderer: said
/// on stderr).
fn render_fig9(run: &RunData, th: f64, n: u64, png: &Path) -> Option<(u64, &'static str)> {
    for p in run.pulls_at(th, n) {
        let chain = run.dir.join(format!("theta{th:05.1}_seed{}", p.seed));
        let found = [
            (format!("pull_N{n:06}_u0.800.h5"), "at u/L = 0.8"),
            (format!("pull_N{n:06}.h5"), "at the end of the pull"),
        ]
        .into_iter()
        .map(|(f, w)| (chain.join(f), w))
        .find(|(f, _)| f.is_file());
        let Some((state, when)) = found else {
            continue;
        };
        // VTK's built-in font has no θ or degree sign.
        let title = format!(
            "theta = {th} deg, N = {n}, seed {}: force chain {when}",
            p.seed
        );
        return match crate::view::render::render_force_chain(&state, &title, png) {
            Ok(()) => Some((p.seed, when)),
            Err(e) => {
                eprintln!("tangle: Fig. 9 for θ = {th}°, N = {n} not rendered: {e}");
                None
            }
        };
    }
    None
}

/// A line of angle `th`'s colour.
fn curve(label: String, points: Vec<(f64, f64)>, markers: bool, th: f64) -> Curve {
    Curve {
        label,
        points,
        markers,
        color: color(th),
        ..Curve::default()
    }
}
