//! `tangle analyze DIR`: strength statistics, entanglement, rates and force chains of a run
//! folder, written as CSV tables and `summary.md` under `DIR/analysis/`.

use super::entanglement::partners;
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
        p.extension().is_some_and(|e| e == "h5")
            && p.file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with(prefix))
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

/// Analyses every chain folder under `dir`; returns the path of `summary.md`.
pub fn analyze(dir: &Path) -> anyhow::Result<PathBuf> {
    let out = dir.join("analysis");
    std::fs::create_dir_all(&out)?;
    let mut chains: Vec<PathBuf> = std::fs::read_dir(dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.is_dir()
                && p.file_name()
                    .is_some_and(|n| n.to_string_lossy().starts_with("theta"))
        })
        .collect();
    chains.sort();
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
    for chain in &chains {
        // Vibration states: ⟨T⟩ against N and the rates per cycle.
        let mut prev: Option<(f64, Vec<Vec<u32>>)> = None;
        for f in files(chain, "vibration_N") {
            let s = read_state(&f)?;
            let p = partners(&s.world, true);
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
                let p = partners(&s.world, true);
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
                        .map_or(String::new(), |p| format!("{p:.6e}")),
                    fit.r_squared,
                    (k == 0) as u8
                )?;
            }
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
    }
    if pooled.is_empty() {
        summary.push_str("| — | — | 0 | — | — | — | no force peaks yet | — |\n");
    }
    summary.push_str(
        "\nTables: `strengths.csv` (every peak and its minimum), `fits.csv` (Weibull k, λ; normal μ, σ; \
         log-normal μ, σ; exponential rate; R²), `entanglement.csv` (⟨T⟩ with reciprocal engagement, and \
         entanglement/disentanglement/net rates per cycle or per unit u/L), `force_chains.csv` (per staple: \
         largest bond force and membership of the 75 % chain at the end of each pull).\n",
    );
    write(&out.join("strengths.csv"), &strengths)?;
    write(&out.join("fits.csv"), &fits_csv)?;
    write(&out.join("entanglement.csv"), &ent)?;
    write(&out.join("force_chains.csv"), &chains_csv)?;
    let path = out.join("summary.md");
    write(&path, &summary)?;
    Ok(path)
}
