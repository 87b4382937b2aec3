//! `tangle analyze DIR`: strength statistics, entanglement, rates and force chains of a run
//! folder, written as CSV tables and `summary.md` under `DIR/analysis/`.

use super::entanglement::{NetKind, mean_count, partners_with};
use super::figures::{BLUE, Curve, Plot, RED, save};
use super::fits::{Law, fit_all};
use super::force_chains::{chain_members, tensile_backbone_forces};
use super::peaks::PeakRule;
use super::rates::Rates;
use super::tracking::EntanglementTrack;
use crate::checkpoint::{Series, StateFile, read_state};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Relative drop that makes a local maximum a strength value (paper: 10 %).
pub const PEAK_DROP: f64 = super::peaks::DEFAULT_DROP;

/// Fraction of the load the force chain carries (paper: 75 %).
pub const CHAIN_FRACTION: f64 = 0.75;

fn files(dir: &Path, prefix: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|r| r.filter_map(|e| e.ok().map(|e| e.path())).collect())
        .unwrap_or_default();
    v.retain(|p| {
        p.file_name().is_some_and(|n| {
            let n = n.to_string_lossy();
            crate::pipeline::job::is_state_file(&n) && n.starts_with(prefix)
        })
    });
    v.sort();
    v
}

fn write(path: &Path, text: &str) -> anyhow::Result<()> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, text)?;
    std::fs::rename(&tmp, path)?;
    Ok(())
}

/// Units of an analysis column, from its name.
fn column_units(name: &str) -> &'static str {
    match name {
        n if n.ends_with("_N") => "N",
        n if n.ends_with("_deg") => "deg",
        "extension_ratio" | "r_squared" | "count" | "cycles" | "seed" | "staple" => "1",
        n if n.starts_with("mean_T") => "1",
        "formed_rate" | "lost_rate" | "net_rate" => "1/cycle (vibration) or 1/(u/L) (pull)",
        "rate_interval" | "at" => "cycles (vibration) or u/L (pull)",
        "param1" | "param2" => {
            "law-dependent: weibull k (1), λ (N); normal μ, σ (N); lognormal μ, σ of ln(F/N); exponential rate (1/N)"
        }
        _ => "1",
    }
}

/// Writes CSV tables into one HDF5 file, a group per table and a dataset per column (numbers as
/// float64, text columns as strings), each with a `units` attribute.
fn write_h5(path: &Path, tables: &[(&str, &str)]) -> anyhow::Result<()> {
    use hdf5::types::VarLenUnicode;
    let tmp = path.with_extension("h5.tmp");
    {
        let f = hdf5::File::create(&tmp)?;
        f.new_attr::<u32>()
            .create("schema_version")?
            .write_scalar(&crate::checkpoint::SCHEMA_VERSION)?;
        for (group, csv) in tables {
            let g = f.create_group(group)?;
            let mut lines = csv.lines();
            let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
            let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
            for (c, name) in header.iter().enumerate() {
                let cells: Vec<&str> = rows
                    .iter()
                    .map(|r| r.get(c).copied().unwrap_or(""))
                    .collect();
                let numbers: Option<Vec<f64>> =
                    cells.iter().map(|x| x.parse::<f64>().ok()).collect();
                let ds = match numbers {
                    Some(v) => g
                        .new_dataset_builder()
                        .with_data(&ndarray::Array1::from(v))
                        .create(*name)?,
                    None => {
                        let v: Vec<VarLenUnicode> = cells
                            .iter()
                            .map(|x| x.parse().unwrap_or_default())
                            .collect();
                        g.new_dataset_builder()
                            .with_data(&ndarray::Array1::from(v))
                            .create(*name)?
                    }
                };
                let u: VarLenUnicode = column_units(name).parse().unwrap_or_default();
                ds.new_attr::<VarLenUnicode>()
                    .create("units")?
                    .write_scalar(&u)?;
            }
        }
    }
    std::fs::rename(&tmp, path)?;
    Ok(())
}

/// How `tangle analyze` counts entanglement and strength.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnalysisOptions {
    /// Reciprocal engagement (the paper's) or one-way.
    pub reciprocal: bool,
    /// The nets whose ⟨T⟩ fills the `mean_T` column and the figures (both kinds are tabled).
    pub nets: NetKind,
    /// Relative drop of a force peak (paper: 0.1).
    pub peak_drop: f64,
    /// Absolute floor of a force peak, in staple weights m·g.
    pub floor_weights: f64,
}

impl Default for AnalysisOptions {
    fn default() -> Self {
        Self {
            reciprocal: true,
            nets: NetKind::default(),
            peak_drop: PEAK_DROP,
            floor_weights: super::peaks::FLOOR_STAPLE_WEIGHTS,
        }
    }
}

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
fn mean_t_both(s: &StateFile, o: &AnalysisOptions) -> [f64; 2] {
    let t = |k| mean_count(&partners_with(&s.world, k, o.reciprocal));
    [t(NetKind::HalfU), t(NetKind::PerLeg)]
}

fn pick(t: [f64; 2], kind: NetKind) -> f64 {
    match kind {
        NetKind::HalfU => t[0],
        NetKind::PerLeg => t[1],
    }
}

fn series<'a>(s: &'a StateFile, group: &str) -> Option<&'a Series> {
    s.series.iter().find(|x| x.group == group)
}

fn track_of(s: &StateFile, group: &str, progress: &str) -> Option<EntanglementTrack> {
    let g = series(s, group)?;
    EntanglementTrack::from_columns(|n| g.column(n).map(<[f64]>::to_vec), progress)
}

/// A state's staple weight m·g, N (the absolute floor of the peak rule is a few of them).
fn staple_weight(s: &StateFile) -> f64 {
    let w = &s.world;
    if w.staples.is_empty() {
        return 0.0;
    }
    let mass: f64 = w.staples.spheres(0).map(|i| w.particles.mass[i]).sum();
    mass * w.model.gravity.norm()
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

/// Row of the strength summary: statistics of the pooled strengths of one (θ, N).
struct StrengthRow {
    theta: String,
    cycles: u64,
    count: usize,
    mean_ln: f64,
    sd_ln: f64,
    ln_el2: f64,
    fits: Vec<super::fits::Fit>,
}

/// Tables and figures that `analyze_options` accumulates over the chains.
#[derive(Default)]
struct Collected {
    strengths: String,
    entanglement: String,
    rates: String,
    chains: String,
    chain_sizes: String,
    pooled: BTreeMap<(String, u64), Vec<f64>>,
    el2: BTreeMap<(String, u64), f64>,
    /// (θ, N) → ⟨T⟩ per seed, both nets, after vibration.
    t_by_config: BTreeMap<(String, u64), Vec<[f64; 2]>>,
    force_curves: BTreeMap<String, Vec<Curve>>,
    /// label → (θ, rows of (N, ⟨T⟩, formed, lost, net)).
    t_vs_n: BTreeMap<String, (String, Vec<[f64; 5]>)>,
    /// label → (θ, rows of (u/L, ⟨T⟩)).
    t_vs_u: BTreeMap<String, (String, Vec<(f64, f64)>)>,
    /// label → (θ, rows of (u/L, formed, lost)).
    rates_vs_u: BTreeMap<String, (String, Vec<[f64; 3]>)>,
}

/// The paper's colour of a crown–leg angle (a palette index), if it has one.
fn theta_color(theta: &str) -> Option<usize> {
    match theta {
        "90" => Some(BLUE),
        "20" => Some(RED),
        _ => None,
    }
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
        let rule = PeakRule {
            drop: o.peak_drop,
            floor_force: o.floor_weights * staple_weight(&s),
            ..PeakRule::default()
        };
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
            for pk in rule.find(force) {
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

/// The symmetric-log coordinate of a cycle count: log₁₀(1 + N), so N = 0 sits at 0.
fn symlog(n: f64) -> f64 {
    n.signum() * n.abs().ln_1p() / std::f64::consts::LN_10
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

fn cdf_figure(c: &Collected, row: &StrengthRow, figures: &Path) -> anyhow::Result<()> {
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

fn summary_text(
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
         midpoint).\n\n| θ (°) | N | seeds | ⟨T⟩ half-U | ⟨T⟩ per-leg |\n|---|---|---|---|---|\n",
        if o.reciprocal { "reciprocal" } else { "one-way" }
    ));
    for ((theta, n), ts) in &c.t_by_config {
        let m = ts.len() as f64;
        let (a, b) = ts.iter().fold((0.0, 0.0), |(a, b), t| (a + t[0], b + t[1]));
        writeln!(
            s,
            "| {theta} | {n} | {} | {:.3} | {:.3} |",
            ts.len(),
            a / m,
            b / m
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

fn figures_of(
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

    #[test]
    fn symlog_puts_zero_cycles_on_the_axis() {
        assert_eq!(symlog(0.0), 0.0);
        assert!((symlog(9.0) - 1.0).abs() < 1e-12);
        assert!((symlog(999.0) - 3.0).abs() < 1e-12);
    }
}
