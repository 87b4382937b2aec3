//! `tangle reproduce`: `docs/reproduction.md`, its CSV tables and its figures, regenerated from
//! the stored runs in minutes: the nine claims ([`super::claims`], [`super::claims_more`]), the
//! checks of the protocol (pull speed, staple models) and the finite-size check.

use super::claims::{Claim, Verdict, pm};
use super::reproduction::RunData;
use super::reproduction_digest::{Gathered, Source, gather};
use super::tables::write;
use crate::model_study::mean_ci95;
use std::fmt::Write as _;
use std::path::Path;

/// The runs a report reads.
#[derive(Debug, Clone)]
pub struct ReportInputs {
    /// The reproduction grid.
    pub main: Source,
    /// Runs of the same beds treated another way: pulled at other speeds (the quasi-static
    /// check) or with adaptive staples, vibrated flexible ([`super::reproduction_checks`]).
    pub checks: Vec<Source>,
    /// Runs of other bundle sizes (the finite-size check).
    pub sizes: Vec<Source>,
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
        b::entanglement_during_pull(run),
        b::rates(run),
        b::force_chains(run),
        b::unconfined(run),
    ]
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

/// What the reader must know before the verdicts: where the protocol departs from the paper's.
const CAVEATS: &str = "**Where the protocol departs from the paper's.** (1) The vibration runs rigid staples (77x cheaper per cycle at 100 staples); the paired study of issue 22 ([`accuracy/rigid_vs_flexible.md`](accuracy/rigid_vs_flexible.md)) found that rigid vibration leaves θ = 20° beds less entangled at rest than flexible vibration from the same bed, beyond the seed noise (⟨T⟩ 0.13 lower after 10 cycles over 3 seeds, 0.46 after 100 in the first seed, whose pull is then 2.4× weaker: ⟨ln F_s⟩ −0.87), so the vibrated states here carry that model error, largest where the paper's claims on θ = 20° rest (hence `pipelines/paper.toml` vibrates flexible staples); the checks below measure it on this run's own beds, vibrated with flexible staples instead and paired by (θ, seed, N). Pluviation and pulls are flexible, the paper's model. (2) The vibration is at 20 Hz (Γ ≈ 4), not the experiments' 30 Hz (why: [pipeline.md](pipeline.md)); the paper's DEM frequency is not stated. (3) The bed is smaller and lower than the paper's (see the finite-size check), and the pull shorter in u/L (the rods start closer). (4) ⟨T⟩ \"at rest\" is counted on the pull's u/L = 0 snapshot (the bed settled, rods in, side walls just removed); the vibration's own record counts the bed in motion, and serves only the rates.\n\n";

/// Writes the report to `md` (e.g. `docs/reproduction.md`) and its tables and figures to the
/// folder beside it of the same stem (`docs/reproduction/`); returns the verdicts.
pub fn write_report(inputs: &ReportInputs, md: &Path) -> anyhow::Result<Vec<(u8, Verdict)>> {
    let dir = md.with_extension("");
    std::fs::create_dir_all(&dir)?;
    let digests = dir.join("digests");
    let mut stale = Vec::new();
    let mut sources = [0usize; 2];
    let mut progress = Vec::new();
    let mut measure = |src: &Source| -> anyhow::Result<RunData> {
        let g: Gathered = gather(src, &digests)?;
        sources[0] += g.from_states;
        sources[1] += g.from_digests;
        stale.extend(g.stale);
        let mut kinds = g.progress;
        if inputs.checks.iter().any(|s| s.spec.name == src.spec.name) {
            // A check's beds are the main run's, linked in: its own cost is its pulls, and its
            // vibrations where it vibrates another way.
            let own_vibration =
                src.spec.vibration.staple_model != inputs.main.spec.vibration.staple_model;
            kinds
                .retain(|k| k.kind.starts_with("pull") || (own_vibration && k.kind == "vibration"));
        }
        progress.push((src.spec.name.clone(), kinds));
        Ok(g.run)
    };
    let main = measure(&inputs.main)?;
    let has_any = |r: &RunData| !r.beds.is_empty() || !r.pulls.is_empty();
    let mut checks = Vec::new();
    // The checks that vibrate the beds another way, whose beds at rest differ from the main
    // run's before any pull.
    let mut rest_checks = Vec::new();
    for src in &inputs.checks {
        let r = measure(src)?;
        if has_any(&r) {
            // A check with no finished pull yet (beds at rest only) has no speed to compare.
            let factor = if main.pull_speed > 0.0 && r.pull_speed > 0.0 {
                r.pull_speed / main.pull_speed
            } else {
                f64::NAN
            };
            let label =
                super::reproduction_checks::check_label(&inputs.main.spec, &src.spec, factor);
            if src.spec.vibration.staple_model != inputs.main.spec.vibration.staple_model {
                rest_checks.push((label.clone(), r.clone()));
            }
            checks.push((label, r));
        }
    }
    let mut sizes = Vec::new();
    for src in &inputs.sizes {
        sizes.push(measure(src)?);
    }
    sizes.retain(has_any);
    for s in &stale {
        eprintln!("skipped, made by another configuration or analysis: {s}");
    }
    let rel = dir
        .file_name()
        .map_or("reproduction".into(), |n| n.to_string_lossy().into_owned());
    let claims = all_claims(&main);
    let mut figs = super::reproduction_figures::figures(&main, &dir)?;
    figs.extend(super::reproduction_figures::force_chain_snapshots(
        &main, &dir,
    )?);
    let staples = main.beds.first().map_or(0, |b| b.staples);
    let mut s = String::from(
        "# Reproduction of the paper's simulations\n\nGenerated by `make reproduce` (`tangle reproduce`) from the stored runs; do not edit by hand. Each section sets one of the paper's claims (section III) beside tangle's measurement: means over seeds with 95 % intervals (Student's t; differences between angles Welch, between N of one chain paired by seed), a verdict by the rule stated, and why.\n\n",
    );
    let _ = writeln!(
        s,
        "**Scale.** {} staples per bundle in `{}` (pluviated beds: {}, finished pulls: {}); the paper's bundles have 1,000 staples. {} Why this scale, and its cost: `pipelines/reproduce.toml`. Wall time of the jobs so far (the chains' `clock.csv`): {:.1} h on this machine.\n",
        staples,
        main.dir.display(),
        main.beds.len(),
        main.pulls.len(),
        match main.pulls.iter().map(|p| p.reach()).reduce(f64::max) {
            Some(u) => format!("Pulls to u/L = {u:.2}."),
            None => "No pull has finished yet.".into(),
        },
        main.wall_s / 3600.0
    );
    let _ = writeln!(
        s,
        "**Sources.** {} jobs measured on the states in the run folders, {} taken from the digests in [`{rel}/digests/`]({rel}/digests/) (what an earlier machine measured on states this one no longer has: runs are deterministic, so a rerun would store the same states; each digest item carries its states' configuration hash and is dropped when the pipeline changes).\n",
        sources[0], sources[1]
    );
    s.push_str(CAVEATS);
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
    s.push_str(&super::reproduction_checks::checks_section(&main, &checks));
    s.push_str(&super::reproduction_checks::rest_checks_section(
        &main,
        &rest_checks,
    ));
    s.push_str(&size_section(&main, &sizes));
    s.push_str(&super::reproduction_progress::progress_section(&progress));
    s.push_str("## Figures\n\n");
    for (name, caption) in &figs {
        let svg = if dir.join(format!("{name}.svg")).is_file() {
            format!(" ([svg]({rel}/{name}.svg))")
        } else {
            String::new()
        };
        let _ = writeln!(s, "- [`{name}.png`]({rel}/{name}.png){svg}: {caption}");
    }
    s.push_str("\nTables: `pulls.csv` (one row per pull), `rests.csv` (⟨T⟩ at rest, one row per chain and N, finished pulls or not), `verdicts.csv`.\n");
    write(&dir.join("pulls.csv"), &pulls_csv(&main))?;
    write(
        &dir.join("rests.csv"),
        &super::reproduction_rest::rests_csv(&main.rests),
    )?;
    write(&dir.join("verdicts.csv"), &verdicts)?;
    write(md, &s)?;
    Ok(claims.iter().map(|c| (c.number, c.verdict)).collect())
}
