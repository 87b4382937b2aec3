//! `tangle analyze DIR`: strength statistics, entanglement, rates and force chains of a run
//! folder, written as CSV tables and `summary.md` under `DIR/analysis/`.

use super::entanglement::partners;
use super::figures::{Curve, Plot, save};
use super::fits::fit_all;
use super::force_chains::{backbone_forces, chain_members};
use super::peaks::find_peaks;
use super::rates::rates;
use crate::checkpoint::read_state;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Relative drop that makes a local maximum a strength value (paper: 10 %).
pub const PEAK_DROP: f64 = 0.1;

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
        "extension_ratio" | "mean_T" | "r_squared" | "count" | "cycles" | "seed" | "staple" => "1",
        "formed_rate" | "lost_rate" | "net_rate" => "1/cycle (vibration) or 1/(u/L) (pull)",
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

/// Analyses every chain folder under `dir` with reciprocal engagement; returns `summary.md`'s path.
pub fn analyze(dir: &Path) -> anyhow::Result<PathBuf> {
    analyze_with(dir, true)
}

/// [`analyze`] with a choice of reciprocal (paper) or one-way entanglement counting.
pub fn analyze_with(dir: &Path, reciprocal: bool) -> anyhow::Result<PathBuf> {
    let out = dir.join("analysis");
    std::fs::create_dir_all(&out)?;
    let chains = crate::pipeline::job::chain_dirs(dir)?;
    anyhow::ensure!(
        !chains.is_empty(),
        "{}: no theta*_seed* job folders to analyse",
        dir.display()
    );

    let mut strengths =
        String::from("theta_deg,cycles,seed,peak_index,extension_ratio,strength_N,minimum_N\n");
    let mut pooled: BTreeMap<(String, u64), Vec<f64>> = BTreeMap::new();
    let mut norm: BTreeMap<(String, u64), f64> = BTreeMap::new();
    let mut ent = String::from(
        "theta_deg,seed,kind,cycles,extension_ratio,mean_T,formed_rate,lost_rate,net_rate\n",
    );
    let mut chains_csv =
        String::from("theta_deg,seed,cycles,staple,backbone_force_N,in_force_chain\n");
    // (θ) → force curves; (θ, seed) → ⟨T⟩ and rates against N; (θ, N, seed) → ⟨T⟩ against u/L.
    let mut force_curves: BTreeMap<String, Vec<Curve>> = BTreeMap::new();
    type Rows = Vec<(f64, f64, f64, f64, f64)>;
    let mut t_vs_n: BTreeMap<String, Rows> = BTreeMap::new();
    let mut t_vs_u: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
    for chain in &chains {
        // Vibration states: ⟨T⟩ against N and the rates per cycle.
        let mut prev: Option<(f64, Vec<Vec<u32>>)> = None;
        for f in files(chain, "vibration_N") {
            let s = read_state(&f)?;
            let p = partners(&s.world, reciprocal);
            let t = p.iter().map(|l| l.len()).sum::<usize>() as f64 / p.len().max(1) as f64;
            let n = s.meta.cycles as f64;
            let r = prev
                .as_ref()
                .map(|(n0, p0)| rates(p0, &p, n - n0))
                .unwrap_or_default();
            writeln!(
                ent,
                "{},{},vibration,{},0,{t:.6},{:.6},{:.6},{:.6}",
                s.meta.theta_deg, s.meta.seed, s.meta.cycles, r.formed, r.lost, r.net
            )?;
            t_vs_n
                .entry(format!("θ = {}°, seed {}", s.meta.theta_deg, s.meta.seed))
                .or_default()
                .push((n, t, r.formed, r.lost, r.net));
            prev = Some((n, p));
        }
        for f in files(chain, "pull_N") {
            let name = f.file_name().unwrap().to_string_lossy().into_owned();
            if name.contains("_u") {
                continue;
            }
            let s = read_state(&f)?;
            let (theta, n, seed) = (s.meta.theta_deg, s.meta.cycles, s.meta.seed);
            let key = (format!("{theta}"), n);
            let el2 =
                s.world.model.youngs_modulus * s.world.model.reference_staple.crown_length.powi(2);
            norm.insert(key.clone(), el2);
            if let Some(series) = s.series.iter().find(|x| x.group == "pull") {
                let force = series.column("force").unwrap_or(&[]);
                let ratio = series.column("extension_ratio").unwrap_or(&[]);
                force_curves
                    .entry(format!("{theta}"))
                    .or_default()
                    .push(Curve {
                        label: format!("N = {n}, seed {seed}"),
                        points: ratio.iter().copied().zip(force.iter().copied()).collect(),
                        markers: false,
                        error: None,
                    });
                for pk in find_peaks(force, PEAK_DROP) {
                    writeln!(
                        strengths,
                        "{theta},{n},{seed},{},{:.6},{:.6e},{:.6e}",
                        pk.index,
                        ratio.get(pk.index).copied().unwrap_or(f64::NAN),
                        pk.force,
                        pk.minimum
                    )?;
                    pooled.entry(key.clone()).or_default().push(pk.force);
                }
            }
            let forces = backbone_forces(&s.world);
            for (k, (f, m)) in forces
                .iter()
                .zip(chain_members(&forces, CHAIN_FRACTION))
                .enumerate()
            {
                writeln!(chains_csv, "{theta},{seed},{n},{k},{f:.6e},{}", m as u8)?;
            }
            // Pull snapshots of this N: ⟨T⟩ against u/L and the rates per unit u/L.
            let mut prev: Option<(f64, Vec<Vec<u32>>)> = None;
            let stem = name.trim_end_matches(".h5").to_string();
            for snap in files(chain, &format!("{stem}_u")) {
                let s = read_state(&snap)?;
                let p = partners(&s.world, reciprocal);
                let t = p.iter().map(|l| l.len()).sum::<usize>() as f64 / p.len().max(1) as f64;
                let u = s.meta.extension_ratio;
                let r = prev
                    .as_ref()
                    .map(|(u0, p0)| rates(p0, &p, u - u0))
                    .unwrap_or_default();
                writeln!(
                    ent,
                    "{theta},{seed},pull,{n},{u:.4},{t:.6},{:.6},{:.6},{:.6}",
                    r.formed, r.lost, r.net
                )?;
                t_vs_u
                    .entry(format!("θ = {theta}°, N = {n}, seed {seed}"))
                    .or_default()
                    .push((u, t));
                prev = Some((u, p));
            }
        }
    }

    let mut fits_csv = String::from("theta_deg,cycles,count,law,param1,param2,r_squared,best\n");
    let mut summary = String::from(
        "# tangle analysis\n\nStrength values: force peaks followed by a drop of more than 10 % \
         (`src/analysis/peaks.rs`), pooled over seeds per configuration. F_s in N; E·l² normalises.\n\n\
         | θ (°) | N | peaks | ⟨ln F_s⟩ | σ(ln F_s) | ⟨ln(F_s/E·l²)⟩ | best fit | R² |\n|---|---|---|---|---|---|---|---|\n",
    );
    let figures = out.join("figures");
    std::fs::create_dir_all(&figures)?;
    type StrengthPoints = (Vec<(f64, f64)>, Vec<f64>);
    let mut strength_pts: BTreeMap<String, StrengthPoints> = BTreeMap::new();
    for ((theta, n), values) in &pooled {
        let logs: Vec<f64> = values
            .iter()
            .filter(|v| **v > 0.0)
            .map(|v| v.ln())
            .collect();
        let mean = logs.iter().sum::<f64>() / logs.len().max(1) as f64;
        let sd = (logs.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / logs.len().max(1) as f64)
            .sqrt();
        let el2 = norm[&(theta.clone(), *n)];
        let (best, r2) = if values.len() >= 3 {
            let fits = fit_all(values);
            for (k, fit) in fits.iter().enumerate() {
                writeln!(
                    fits_csv,
                    "{theta},{n},{},{},{:.6e},{},{:.6},{}",
                    values.len(),
                    fit.law.name(),
                    fit.params[0],
                    fit.params
                        .get(1)
                        .map_or("nan".to_string(), |p| format!("{p:.6e}")),
                    fit.r_squared,
                    (k == 0) as u8
                )?;
            }
            let (x, p) = super::fits::empirical_cdf(values);
            let mut curves = vec![Curve {
                label: "empirical".into(),
                points: x.iter().copied().zip(p.iter().copied()).collect(),
                markers: true,
                error: None,
            }];
            let (lo, hi) = (x[0], x[x.len() - 1]);
            for fit in &fits {
                let pts = (0..=100)
                    .map(|k| lo + (hi - lo) * k as f64 / 100.0)
                    .map(|v| (v, fit.law.cdf(&fit.params, v)))
                    .collect();
                curves.push(Curve {
                    label: format!("{} (R² = {:.3})", fit.law.name(), fit.r_squared),
                    points: pts,
                    markers: false,
                    error: None,
                });
            }
            save(
                &Plot {
                    title: format!("CDF of strengths, θ = {theta}°, N = {n}"),
                    x_label: "peak force F_s (N)".into(),
                    y_label: "cumulative probability".into(),
                    curves,
                },
                &figures.join(format!("cdf_theta{theta}_N{n}")),
            )?;
            (
                fits[0].law.name().to_string(),
                format!("{:.4}", fits[0].r_squared),
            )
        } else {
            ("(fewer than 3 peaks)".into(), "—".into())
        };
        writeln!(
            summary,
            "| {theta} | {n} | {} | {mean:.4} | {sd:.4} | {:.4} | {best} | {r2} |",
            values.len(),
            mean - el2.ln()
        )?;
        let e = strength_pts.entry(theta.clone()).or_default();
        e.0.push((*n as f64, mean - el2.ln()));
        e.1.push(sd);
    }
    if pooled.is_empty() {
        summary.push_str("| — | — | 0 | — | — | — | no force peaks yet | — |\n");
    }
    summary.push_str(
        "\nTables: `strengths.csv` (every peak and its minimum), `fits.csv` (Weibull k, λ; normal μ, σ; \
         log-normal μ, σ; exponential rate; R²), `entanglement.csv` (⟨T⟩ — reciprocal engagement unless `--one-way` — and \
         entanglement/disentanglement/net rates per cycle or per unit u/L), `force_chains.csv` (per staple: \
         largest bond force and membership of the 75 % chain at the end of each pull). Figures (PNG and SVG) in \
         `figures/`: force–extension curves, strength CDFs with the four fits, strength against N, ⟨T⟩ against N \
         and u/L, and the rates.\n",
    );
    for (theta, curves) in force_curves {
        let plot = Plot {
            title: format!("Force–extension, θ = {theta}°"),
            x_label: "normalised extension u/L".into(),
            y_label: "bundle force F (N)".into(),
            curves,
        };
        save(
            &plot,
            &figures.join(format!("force_extension_theta{theta}")),
        )?;
    }
    let curves = strength_pts
        .into_iter()
        .map(|(theta, (pts, sd))| Curve {
            label: format!("θ = {theta}°"),
            points: pts,
            markers: true,
            error: Some(sd),
        })
        .collect();
    save(
        &Plot {
            title: "Strength against vibration (mean ± σ)".into(),
            x_label: "vibration cycles N".into(),
            y_label: "⟨ln(F_s / E·l²)⟩".into(),
            curves,
        },
        &figures.join("strength_vs_N"),
    )?;
    let pick = |f: fn(&(f64, f64, f64, f64, f64)) -> f64| -> Vec<Curve> {
        t_vs_n
            .iter()
            .map(|(k, rows)| Curve {
                label: k.clone(),
                points: rows.iter().map(|r| (r.0, f(r))).collect(),
                markers: true,
                error: None,
            })
            .collect()
    };
    save(
        &Plot {
            title: "Entanglement against vibration".into(),
            x_label: "vibration cycles N".into(),
            y_label: "⟨T⟩ (entanglements per staple)".into(),
            curves: pick(|r| r.1),
        },
        &figures.join("entanglement_vs_N"),
    )?;
    let mut rate_curves = Vec::new();
    for (name, f) in [
        (
            "formed",
            (|r: &(f64, f64, f64, f64, f64)| r.2) as fn(&_) -> f64,
        ),
        ("lost", |r| r.3),
        ("net", |r| r.4),
    ] {
        for mut c in pick(f) {
            c.label = format!("{name}, {}", c.label);
            c.points.retain(|p| p.0 > 0.0);
            rate_curves.push(c);
        }
    }
    save(
        &Plot {
            title: "Entanglement rates against vibration".into(),
            x_label: "vibration cycles N".into(),
            y_label: "rate (per staple per cycle)".into(),
            curves: rate_curves,
        },
        &figures.join("rates_vs_N"),
    )?;
    let curves = t_vs_u
        .into_iter()
        .map(|(k, pts)| Curve {
            label: k,
            points: pts,
            markers: true,
            error: None,
        })
        .collect();
    save(
        &Plot {
            title: "Entanglement during the pull".into(),
            x_label: "normalised extension u/L".into(),
            y_label: "⟨T⟩ (entanglements per staple)".into(),
            curves,
        },
        &figures.join("entanglement_vs_uL"),
    )?;
    write_h5(
        &out.join("analysis.h5"),
        &[
            ("strengths", &strengths),
            ("fits", &fits_csv),
            ("entanglement", &ent),
            ("force_chains", &chains_csv),
        ],
    )?;
    write(&out.join("strengths.csv"), &strengths)?;
    write(&out.join("fits.csv"), &fits_csv)?;
    write(&out.join("entanglement.csv"), &ent)?;
    write(&out.join("force_chains.csv"), &chains_csv)?;
    let path = out.join("summary.md");
    write(&path, &summary)?;
    Ok(path)
}
