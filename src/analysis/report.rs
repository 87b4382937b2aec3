//! `tangle analyze DIR`: strength statistics, entanglement, rates and force chains of a run
//! folder, written as CSV tables and `summary.md` under `DIR/analysis/`.

use super::collected::{Collected, StrengthRow, theta_color};
use super::entanglement::{NetKind, mean_count, partners_with};
use super::figures::Curve;
use super::fits::fit_all;
use super::force_chains::{chain_members, tensile_backbone_forces};
use super::peaks::PeakRule;
use super::rates::Rates;
use super::summary::{cdf_figure, figures_of, summary_text};
use super::tables::{files, write, write_h5};
use super::tracking::EntanglementTrack;
use crate::checkpoint::{Series, StateFile, read_state};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Relative drop that makes a local maximum a strength value (paper: 10 %).
pub const PEAK_DROP: f64 = super::peaks::DEFAULT_DROP;

/// Fraction of the load the force chain carries (paper: 75 %).
pub const CHAIN_FRACTION: f64 = 0.75;

pub use super::options::AnalysisOptions;

/// Analyses every chain folder under `dir` with the default options; returns `summary.md`'s path.
pub fn analyze(dir: &Path) -> anyhow::Result<PathBuf> {
    analyze_with(dir, true)
}

/// [`analyze`] with a choice of reciprocal (paper) or one-way entanglement counting.
pub fn analyze_with(dir: &Path, reciprocal: bool) -> anyhow::Result<PathBuf> {
    analyze_options(
        dir,
        &AnalysisOptions {
            reciprocal,
            ..AnalysisOptions::default()
        },
    )
}

/// ⟨T⟩ with both net kinds: [half-U, per-leg].
pub(super) fn mean_t_both(s: &StateFile, o: &AnalysisOptions) -> [f64; 2] {
    let t = |k| mean_count(&partners_with(&s.world, k, o.reciprocal));
    [t(NetKind::HalfU), t(NetKind::PerLeg)]
}

fn pick(t: [f64; 2], kind: NetKind) -> f64 {
    match kind {
        NetKind::HalfU => t[0],
        NetKind::PerLeg => t[1],
    }
}

pub(super) fn series<'a>(s: &'a StateFile, group: &str) -> Option<&'a Series> {
    s.series.iter().find(|x| x.group == group)
}

fn track_of(s: &StateFile, group: &str, progress: &str) -> Option<EntanglementTrack> {
    let g = series(s, group)?;
    EntanglementTrack::from_columns(|n| g.column(n).map(<[f64]>::to_vec), progress)
}

/// The strength rule of `o` for a pull stored in `s` (its floor in that state's staple weights).
pub(super) fn peak_rule(s: &StateFile, o: &AnalysisOptions) -> PeakRule {
    peak_rule_for_weight(o, s.world.staple_weight())
}

/// The strength rule of `o` for staples of weight `staple_weight`, N.
pub(super) fn peak_rule_for_weight(o: &AnalysisOptions, staple_weight: f64) -> PeakRule {
    PeakRule {
        drop: o.peak_drop,
        floor_force: o.floor_weights * staple_weight,
        ..PeakRule::default()
    }
}

/// Rates of `track` over (`prev`, `to`]; NaN without a record or a previous stored state.
fn window_rates(track: Option<&EntanglementTrack>, prev: Option<f64>, to: f64) -> Rates {
    match (track, prev) {
        (Some(tr), Some(p)) => tr.rates_over(p, to),
        _ => Rates::UNDEFINED,
    }
}

fn rate_cells(r: &Rates, interval: f64) -> String {
    format!("{interval},{:.6},{:.6},{:.6}", r.formed, r.lost, r.net)
}

/// Vibration states of one chain: ⟨T⟩ (both nets) against N and the fixed-interval rates.
fn vibration_rows(chain: &Path, o: &AnalysisOptions, c: &mut Collected) -> anyhow::Result<()> {
    let mut prev: Option<f64> = None;
    let mut last: Option<StateFile> = None;
    for f in files(chain, "vibration_N") {
        let s = read_state(&f)?;
        let t = mean_t_both(&s, o);
        let (theta, seed, n) = (format!("{}", s.meta.theta_deg), s.meta.seed, s.meta.cycles);
        let track = track_of(&s, "vibration", "cycle");
        let interval = track.as_ref().map_or(f64::NAN, |t| t.interval);
        let r = window_rates(track.as_ref(), prev, n as f64);
        writeln!(
            c.entanglement,
            "{theta},{seed},vibration,{n},0,{:.6},{:.6},{:.6},{}",
            pick(t, o.nets),
            t[0],
            t[1],
            rate_cells(&r, interval)
        )?;
        c.t_by_config.entry((theta.clone(), n)).or_default().push(t);
        c.t_vs_n
            .entry(format!("θ = {theta}°, seed {seed}"))
            .or_insert_with(|| (theta.clone(), Vec::new()))
            .1
            .push([n as f64, pick(t, o.nets), r.formed, r.lost, r.net]);
        prev = Some(n as f64);
        last = Some(s);
    }
    // Every fixed-interval record of the chain: the longest vibration history it stored.
    if let Some(s) = last
        && let Some(track) = track_of(&s, "vibration", "cycle")
    {
        write_track(&mut c.rates, &s, "vibration", s.meta.cycles, &track)?;
    }
    Ok(())
}

fn write_track(
    out: &mut String,
    s: &StateFile,
    kind: &str,
    cycles: u64,
    track: &EntanglementTrack,
) -> anyhow::Result<()> {
    for k in 0..track.at.len() {
        let scale = 1.0 / track.gap(k);
        writeln!(
            out,
            "{},{},{kind},{cycles},{:.6},{},{:.6},{:.6},{:.6},{:.6}",
            s.meta.theta_deg,
            s.meta.seed,
            track.at[k],
            track.interval,
            track.mean_t[k],
            track.formed[k] * scale,
            track.lost[k] * scale,
            (track.formed[k] - track.lost[k]) * scale
        )?;
    }
    Ok(())
}

/// Force chains of one state: a row per staple and one chain-size row.
fn chain_rows(
    c: &mut Collected,
    key: (&str, u64, u64),
    at: &str,
    ratio: f64,
    tension: &[f64],
) -> anyhow::Result<()> {
    let (theta, seed, n) = key;
    let members = chain_members(tension, CHAIN_FRACTION);
    for (k, (f, m)) in tension.iter().zip(&members).enumerate() {
        writeln!(
            c.chains,
            "{theta},{seed},{n},{at},{ratio:.4},{k},{f:.6e},{}",
            *m as u8
        )?;
    }
    let size = members.iter().filter(|m| **m).count();
    let total: f64 = tension.iter().sum();
    writeln!(
        c.chain_sizes,
        "{theta},{seed},{n},{at},{ratio:.4},{size},{},{total:.6e}",
        tension.len()
    )?;
    Ok(())
}

/// Pulls of one chain: strengths, force curves, force chains, ⟨T⟩ and rates against u/L.
fn pull_rows(chain: &Path, o: &AnalysisOptions, c: &mut Collected) -> anyhow::Result<()> {
    for f in files(chain, "pull_N") {
        let name = f.file_name().unwrap().to_string_lossy().into_owned();
        if name.contains("_u") {
            continue;
        }
        let s = read_state(&f)?;
        let (theta, n, seed) = (format!("{}", s.meta.theta_deg), s.meta.cycles, s.meta.seed);
        let key = (theta.clone(), n);
        let w = &s.world;
        c.el2.insert(
            key.clone(),
            w.model.youngs_modulus * w.model.reference_staple.crown_length.powi(2),
        );
        let rule = peak_rule(&s, o);
        // A pull without a strength value still has its row (0 peaks), so it is seen.
        c.pooled.entry(key.clone()).or_default();
        if let Some(g) = series(&s, "pull") {
            let force = g.column("force").unwrap_or(&[]);
            let ratio = g.column("extension_ratio").unwrap_or(&[]);
            c.force_curves
                .entry(theta.clone())
                .or_default()
                .push(Curve {
                    label: format!("N = {n}, seed {seed}"),
                    points: ratio.iter().copied().zip(force.iter().copied()).collect(),
                    color: theta_color(&theta),
                    ..Curve::default()
                });
            for pk in rule.find_in_pull(force) {
                writeln!(
                    c.strengths,
                    "{theta},{n},{seed},{},{:.6},{:.6e},{:.6e}",
                    pk.index,
                    ratio.get(pk.index).copied().unwrap_or(f64::NAN),
                    pk.force,
                    pk.minimum
                )?;
                c.pooled.entry(key.clone()).or_default().push(pk.force);
            }
            if let (Some(tension), Some(&at)) = (
                g.column("tension_at_max_force"),
                g.column("max_force_sample").and_then(|v| v.first()),
            ) && !tension.is_empty()
            {
                let u = ratio.get(at as usize).copied().unwrap_or(f64::NAN);
                chain_rows(c, (&theta, seed, n), "max_force", u, tension)?;
            }
        }
        if let Some(track) = track_of(&s, "pull", "extension_ratio") {
            write_track(&mut c.rates, &s, "pull", n, &track)?;
            let rows = (0..track.at.len())
                .filter(|&k| track.formed[k].is_finite())
                .map(|k| {
                    [
                        track.at[k],
                        track.formed[k] / track.gap(k),
                        track.lost[k] / track.gap(k),
                    ]
                })
                .collect();
            c.rates_vs_u.insert(
                format!("θ = {theta}°, N = {n}, seed {seed}"),
                (theta.clone(), rows),
            );
        }
        // Pull snapshots of this N, in the order of u/L: ⟨T⟩, rates over the tracked record
        // since the previous snapshot, and force chains.
        let stem = name.trim_end_matches(".h5").to_string();
        let mut snaps = files(chain, &format!("{stem}_u"))
            .iter()
            .map(|p| read_state(p))
            .collect::<Result<Vec<_>, _>>()?;
        snaps.sort_by(|a, b| a.meta.extension_ratio.total_cmp(&b.meta.extension_ratio));
        let track = track_of(&s, "pull", "extension_ratio");
        let mut prev: Option<f64> = None;
        for snap in &snaps {
            let t = mean_t_both(snap, o);
            let u = snap.meta.extension_ratio;
            if u == 0.0 {
                c.t_at_rest.entry(key.clone()).or_default().push(t);
            }
            let interval = track.as_ref().map_or(f64::NAN, |t| t.interval);
            let r = window_rates(track.as_ref(), prev, u);
            writeln!(
                c.entanglement,
                "{theta},{seed},pull,{n},{u:.4},{:.6},{:.6},{:.6},{}",
                pick(t, o.nets),
                t[0],
                t[1],
                rate_cells(&r, interval)
            )?;
            c.t_vs_u
                .entry(format!("θ = {theta}°, N = {n}, seed {seed}"))
                .or_insert_with(|| (theta.clone(), Vec::new()))
                .1
                .push((u, pick(t, o.nets)));
            chain_rows(
                c,
                (&theta, seed, n),
                "snapshot",
                u,
                &tensile_backbone_forces(&snap.world),
            )?;
            prev = Some(u);
        }
    }
    Ok(())
}

/// Moments of ln F and the fits of the pooled strengths, per (θ, N).
fn strength_rows(c: &Collected) -> Vec<StrengthRow> {
    c.pooled
        .iter()
        .map(|((theta, n), values)| {
            let (mean, sd) = log_moments(values);
            StrengthRow {
                theta: theta.clone(),
                cycles: *n,
                count: values.len(),
                mean_ln: mean,
                sd_ln: sd,
                ln_el2: c.el2[&(theta.clone(), *n)].ln(),
                fits: if values.len() >= 3 {
                    fit_all(values)
                } else {
                    Vec::new()
                },
            }
        })
        .collect()
}

/// Mean and (population) standard deviation of ln F over the positive strengths `values` (N):
/// the paper's ⟨ln F_s⟩ and σ. ⟨ln(F_s/E·l²)⟩ is the mean minus ln(E·l²).
pub fn log_moments(values: &[f64]) -> (f64, f64) {
    let logs: Vec<f64> = values
        .iter()
        .filter(|v| **v > 0.0)
        .map(|v| v.ln())
        .collect();
    let m = logs.len().max(1) as f64;
    let mean = logs.iter().sum::<f64>() / m;
    let sd = (logs.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / m).sqrt();
    (mean, sd)
}

/// The further grid axes' values of a chain folder (`key=value`, axis order), as its stored
/// configuration records them; empty for a grid of θ, N and seed only.
fn stored_point(chain: &Path) -> anyhow::Result<String> {
    let Some(state) = files(chain, "").into_iter().next() else {
        return Ok(String::new());
    };
    let meta = crate::checkpoint::read_meta(&state)?;
    let config: serde_json::Value = serde_json::from_str(&meta.config)
        .map_err(|e| anyhow::anyhow!("{}: stored configuration: {e}", state.display()))?;
    let Some(point) = config.get("point").and_then(|p| p.as_object()) else {
        return Ok(String::new());
    };
    Ok(point
        .iter()
        .map(|(k, v)| format!("{k}={}", v.as_str().map_or(v.to_string(), str::to_string)))
        .collect::<Vec<_>>()
        .join(","))
}

/// Analyses every chain folder under `dir` into `dir/analysis/`; returns `summary.md`'s path.
/// A grid with further axes (beyond θ, N and seed) is analysed once per combination of their
/// values, into `dir/analysis/<key=value,…>/`, with an index in `dir/analysis/summary.md`.
pub fn analyze_options(dir: &Path, o: &AnalysisOptions) -> anyhow::Result<PathBuf> {
    let out = dir.join("analysis");
    let chains = crate::pipeline::job::chain_dirs(dir)?;
    anyhow::ensure!(
        !chains.is_empty(),
        "{}: no theta*_seed* job folders to analyse",
        dir.display()
    );
    let mut groups: std::collections::BTreeMap<String, Vec<PathBuf>> = Default::default();
    for c in chains {
        groups.entry(stored_point(&c)?).or_default().push(c);
    }
    if groups.len() == 1 && groups.contains_key("") {
        return analyze_chains(&groups[""], &out, o);
    }
    std::fs::create_dir_all(&out)?;
    let mut index = String::from(
        "# Analysis by grid point\n\nThe grid has axes beyond θ, N and seed; each combination of their values is analysed on its own:\n\n",
    );
    for (point, chains) in &groups {
        let name = if point.is_empty() {
            "base"
        } else {
            point.as_str()
        };
        analyze_chains(chains, &out.join(name), o)?;
        index.push_str(&format!(
            "- [{name}]({name}/summary.md): {} chains\n",
            chains.len()
        ));
    }
    let path = out.join("summary.md");
    write(&path, &index)?;
    Ok(path)
}

/// Analyses the chain folders `chains` into `out`; returns `summary.md`'s path.
fn analyze_chains(chains: &[PathBuf], out: &Path, o: &AnalysisOptions) -> anyhow::Result<PathBuf> {
    let out = out.to_path_buf();
    std::fs::create_dir_all(&out)?;
    let mut c = Collected {
        strengths: "theta_deg,cycles,seed,peak_index,extension_ratio,strength_N,minimum_N\n".into(),
        entanglement: "theta_deg,seed,kind,cycles,extension_ratio,mean_T,mean_T_half_u,mean_T_per_leg,rate_interval,formed_rate,lost_rate,net_rate\n".into(),
        rates: "theta_deg,seed,kind,cycles,at,rate_interval,mean_T,formed_rate,lost_rate,net_rate\n".into(),
        chains: "theta_deg,seed,cycles,at,extension_ratio,staple,tension_N,in_force_chain\n".into(),
        chain_sizes: "theta_deg,seed,cycles,at,extension_ratio,chain_staples,staples,total_tension_N\n".into(),
        ..Collected::default()
    };
    for chain in chains {
        vibration_rows(chain, o, &mut c)?;
        pull_rows(chain, o, &mut c)?;
    }
    let figures = out.join("figures");
    std::fs::create_dir_all(&figures)?;
    let rows = strength_rows(&c);
    let fits_csv = fits_table(&rows)?;
    for row in &rows {
        cdf_figure(&c, row, &figures)?;
    }
    let summary = summary_text(&c, &rows, o)?;
    figures_of(&c, &rows, o, &figures)?;
    write_h5(
        &out.join("analysis.h5"),
        &[
            ("strengths", &c.strengths),
            ("fits", &fits_csv),
            ("entanglement", &c.entanglement),
            ("rates", &c.rates),
            ("force_chains", &c.chains),
            ("force_chain_sizes", &c.chain_sizes),
        ],
    )?;
    write(&out.join("strengths.csv"), &c.strengths)?;
    write(&out.join("fits.csv"), &fits_csv)?;
    write(&out.join("entanglement.csv"), &c.entanglement)?;
    write(&out.join("rates.csv"), &c.rates)?;
    write(&out.join("force_chains.csv"), &c.chains)?;
    write(&out.join("force_chain_sizes.csv"), &c.chain_sizes)?;
    let path = out.join("summary.md");
    write(&path, &summary)?;
    Ok(path)
}

fn fits_table(rows: &[StrengthRow]) -> anyhow::Result<String> {
    let mut csv = String::from("theta_deg,cycles,count,law,param1,param2,r_squared,best\n");
    for row in rows {
        for (k, fit) in row.fits.iter().enumerate() {
            writeln!(
                csv,
                "{},{},{},{},{:.6e},{},{:.6},{}",
                row.theta,
                row.cycles,
                row.count,
                fit.law.name(),
                fit.params[0],
                fit.params
                    .get(1)
                    .map_or("nan".to_string(), |p| format!("{p:.6e}")),
                fit.r_squared,
                (k == 0) as u8
            )?;
        }
    }
    Ok(csv)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normalised_log_strength_of_known_values() {
        // F = e¹·E·l² and e³·E·l² (E·l² = 2.5 N): ⟨ln(F/E·l²)⟩ = 2, σ = 1.
        let el2 = 2.5f64;
        let values = [1f64.exp() * el2, 3f64.exp() * el2];
        let (mean, sd) = log_moments(&values);
        assert!((mean - el2.ln() - 2.0).abs() < 1e-12, "{mean}");
        assert!((sd - 1.0).abs() < 1e-12, "{sd}");
        // Non-positive values (no strength) are left out, not turned into −∞.
        let (m2, _) = log_moments(&[values[0], values[1], 0.0, -1.0]);
        assert_eq!(m2, mean);
    }
}
