//! The report's checks of the protocol's shortcuts: the same beds pulled another way (at
//! another speed: the quasi-static check; with adaptive staples) or vibrated another way (with
//! flexible staples: issue 22's question), paired with the main run's pulls by (θ, seed, N)
//! and set against the main run's seed noise.

use super::claims::pm;
use super::reproduction::{PullData, RunData};
use super::reproduction_rest::t_rest;
use crate::model_study::{paired_difference_ci95, sample_sd};
use crate::pipeline::PipelineSpec;
use std::fmt::Write as _;

/// How `other` treats the main run's beds, in words: its vibration's staple model, its pull's
/// speed relative to the main run's (from the runs' pulls, `speed_factor`) and its pull's
/// staple model, where they differ.
pub fn check_label(main: &PipelineSpec, other: &PipelineSpec, speed_factor: f64) -> String {
    let mut parts = Vec::new();
    let model = |m: crate::rigid::StapleModel| format!("{m:?}").to_lowercase();
    if other.vibration.staple_model != main.vibration.staple_model {
        parts.push(format!("{} vibration", model(other.vibration.staple_model)));
    }
    if speed_factor.is_finite() && (speed_factor - 1.0).abs() > 1e-6 {
        parts.push(format!("speed ×{speed_factor:.2}"));
    }
    let (a, b) = (&main.pull, &other.pull);
    let substeps =
        |p: &crate::stage::Pull, m: &crate::ModelParams| p.bond_substeps.unwrap_or(m.bond_substeps);
    if let Some(ad) = &b.adaptive {
        parts.push(format!(
            "adaptive staples (flexible above {} d, rigid below {} d)",
            ad.flexible_above, ad.rigid_below
        ));
    } else if b.staple_model != a.staple_model {
        parts.push(format!("{} pull", model(b.staple_model)));
    }
    let (na, nb) = (substeps(a, &main.model), substeps(b, &other.model));
    if nb != na {
        parts.push(format!("{nb} bond sub-steps"));
    }
    if parts.is_empty() {
        "the same pull".into()
    } else {
        parts.join(", ")
    }
}

/// The standard deviation over the main run's seeds of `f` (NaN under 2 finite values).
fn seed_sd(pulls: &[&PullData], f: &dyn Fn(&PullData) -> f64) -> f64 {
    sample_sd(&pulls.iter().map(|p| f(p)).collect::<Vec<_>>())
}

/// The checks: each labelled run paired with the main run by (θ, seed, N), over the u/L both
/// reached; a row's verdict is "yes" where the paired changes of ⟨ln F_s⟩ and ⟨T⟩ lie below
/// the seed noise (the peak count's change is shown beside them), provisional on 2 seeds.
pub fn checks_section(main: &RunData, runs: &[(String, RunData)]) -> String {
    let mut s = String::from("## Checks of the protocol: pull speed, staple models\n\n");
    if runs.is_empty() {
        s.push_str("Pending: no pulls of the same beds at other speeds or with other staples yet (`pipelines/reproduce_speed_half.toml`, `reproduce_speed_double.toml`, `reproduce_adaptive.toml`, `reproduce_flexible_vibration.toml`).\n\n");
        return s;
    }
    s.push_str("The same beds treated another way, paired with the main run's pulls by (θ, seed, N) over the u/L both reached: pulled at other speeds (the quasi-static check: if the default is quasi-static, halving or doubling it changes nothing beyond chance), pulled with adaptive staples (issue 19's shortcut: if it changes nothing beyond chance, the grid may pull that way), vibrated with flexible staples (issue 22: if it changes nothing beyond chance, the rigid vibration the grid uses is safe). Seed noise: the standard deviation over the seeds of the main run's value at that (θ, N), over the same u/L (none with one seed); a row is below the noise when the paired changes of ⟨ln F_s⟩ and ⟨T⟩ both are, in the mean (the number of peaks over the same u/L is shown beside them); provisional where the noise is of 2 seeds, which one more seed can move several-fold.\n\n| pulled with | θ | N | pairs | up to u/L | Δ⟨ln F_s⟩ (paired) | seed noise of ⟨ln F_s⟩ | Δ⟨T⟩ during the pull (paired) | seed noise of ⟨T⟩ | Δ peaks (paired) | seed noise of peaks | below the noise |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (label, r) in runs {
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
                let col = |f: &dyn Fn(&PullData) -> f64| -> (Vec<f64>, Vec<f64>) {
                    pairs.iter().map(|(a, b)| (f(b), f(a))).unzip()
                };
                let lnf = |p: &PullData| p.mean_ln_until(until);
                let t = |p: &PullData| p.mean_tracked_t_until(until);
                let peaks = |p: &PullData| p.peaks_until(until);
                let paired = |f: &dyn Fn(&PullData) -> f64| {
                    let (o, m) = col(f);
                    paired_difference_ci95(&o, &m)
                };
                let (dl, dt, dp) = (paired(&lnf), paired(&t), paired(&peaks));
                // The noise is over every seed of the default at (θ, N), paired or not; one
                // seed has none to judge by.
                let (nl, nt, np) = (
                    seed_sd(&mine, &lnf),
                    seed_sd(&mine, &t),
                    seed_sd(&mine, &peaks),
                );
                // The peak count is shown, not judged: the issues' rules are on ⟨ln F_s⟩ and
                // ⟨T⟩, and over a short common stretch the count varies by a peak or two.
                let below =
                    (!nl.is_nan() && !nt.is_nan()).then(|| dl.0.abs() < nl && dt.0.abs() < nt);
                let verdict = verdict(below, mine.len());
                let noise = |x: f64| {
                    if x.is_nan() {
                        "–".to_string()
                    } else {
                        format!("{x:.3}")
                    }
                };
                let _ = writeln!(
                    s,
                    "| {label} | {th}° | {n} | {} | {until:.2} | {} | {} | {} | {} | {} | {} | {verdict} |",
                    pairs.len(),
                    pm(dl),
                    noise(nl),
                    pm(dt),
                    noise(nt),
                    pm(dp),
                    noise(np),
                );
            }
        }
    }
    s.push('\n');
    s
}

/// The beds at rest (each pull's u/L = 0 snapshot, finished pull or not) of the checks that
/// vibrate another way, paired with the main run's by (θ, seed, N > 0): ⟨T⟩ of both nets
/// against the main run's seed noise at that (θ, N). Empty without such rests.
pub fn rest_checks_section(main: &RunData, runs: &[(String, RunData)]) -> String {
    let mut rows = String::new();
    for (label, r) in runs {
        let mut thetas: Vec<f64> = r.rests.iter().map(|x| x.theta).collect();
        thetas.sort_by(f64::total_cmp);
        thetas.dedup();
        for th in thetas {
            for n in r.rest_cycles_of(th).into_iter().filter(|&n| n > 0) {
                let mut cells = Vec::new();
                let mut below = Some(true);
                let mut pairs = 0;
                for k in 0..2 {
                    let (mine, theirs) = (t_rest(main, th, n, k), t_rest(r, th, n, k));
                    let (o, m): (Vec<f64>, Vec<f64>) = theirs
                        .iter()
                        .filter_map(|(seed, t)| Some((*t, mine.iter().find(|m| m.0 == *seed)?.1)))
                        .unzip();
                    pairs = o.len();
                    let d = paired_difference_ci95(&o, &m);
                    let noise = sample_sd(&mine.iter().map(|m| m.1).collect::<Vec<_>>());
                    below = match below {
                        Some(b) if !noise.is_nan() => Some(b && d.0.abs() < noise),
                        _ => None,
                    };
                    cells.push(pm(d));
                    cells.push(if noise.is_nan() {
                        "–".into()
                    } else {
                        format!("{noise:.3}")
                    });
                }
                if pairs == 0 {
                    continue;
                }
                let verdict = verdict(below, t_rest(main, th, n, 0).len());
                let _ = writeln!(
                    rows,
                    "| {label} | {th}° | {n} | {pairs} | {} | {verdict} |",
                    cells.join(" | ")
                );
            }
        }
    }
    if rows.is_empty() {
        return rows;
    }
    format!(
        "The beds at rest after N cycles vibrated another way, before any pull (each pull's u/L = 0 snapshot, the pull finished or not: `CHAIN/pull_NX@rest` jobs), paired with the main run's by (θ, seed, N): issue 22's question whether the rigid vibration changes ⟨T⟩. Seed noise: the standard deviation over the main run's seeds at that (θ, N).\n\n| vibrated with | θ | N | pairs | Δ⟨T⟩ half-U (paired) | seed noise | Δ⟨T⟩ per-leg (paired) | seed noise | below the noise |\n|---|---|---|---|---|---|---|---|---|\n{rows}\n"
    )
}

/// A row's verdict from whether its paired changes lie below the seed noise (None: no noise),
/// provisional where that noise is of 2 seeds only: one more seed can move it several-fold
/// (the adaptive check at θ = 90°, N = 100 went from 0.044 to 0.54 with the third).
fn verdict(below: Option<bool>, seeds: usize) -> &'static str {
    match (below, seeds) {
        (None, _) => "undecided (the default has under 2 seeds here)",
        (Some(true), 2) => "yes (provisional: the noise of 2 seeds)",
        (Some(false), 2) => "no (provisional: the noise of 2 seeds)",
        (Some(true), _) => "yes",
        (Some(false), _) => "no",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::tracking::EntanglementTrack;

    /// A θ = 90°, N = 0 pull of `seed` whose strengths average ln F = `ln_f` and whose
    /// tracked ⟨T⟩ is `t` throughout, to u/L = 1.
    fn pull(seed: u64, ln_f: f64, t: f64) -> PullData {
        let mut track = EntanglementTrack::every(0.5);
        track.at = vec![0.0, 0.5, 1.0];
        track.mean_t = vec![t; 3];
        PullData {
            theta: 90.0,
            seed,
            strengths: vec![ln_f.exp(); 2],
            strength_at: vec![0.3, 0.6],
            ratio: vec![0.0, 1.0],
            track,
            ..PullData::default()
        }
    }

    fn run(speed: f64, pulls: Vec<PullData>) -> RunData {
        RunData {
            pulls,
            pull_speed: speed,
            ..RunData::default()
        }
    }

    #[test]
    fn a_check_sets_the_paired_change_against_the_seed_noise() {
        // Seeds of the default 1 apart in ⟨ln F_s⟩ and 0.5 in ⟨T⟩.
        let main = run(
            1.0,
            vec![pull(1, -4.0, 2.0), pull(2, -3.0, 2.5), pull(3, -5.0, 1.5)],
        );
        let near = run(2.0, vec![pull(1, -3.9, 2.05), pull(2, -2.9, 2.55)]);
        let s = checks_section(&main, &[("speed ×2.00".into(), near)]);
        assert!(
            s.contains("| speed ×2.00 | 90° | 0 | 2 | 1.00 | 0.100 ± 0.000 | 1.000 |"),
            "{s}"
        );
        assert!(s.trim_end().ends_with("| yes |"), "{s}");
        // A change as large as the seeds' spread is not quasi-static.
        let far = run(2.0, vec![pull(1, -2.5, 2.0), pull(2, -1.5, 2.5)]);
        assert!(
            checks_section(&main, &[("x".into(), far)])
                .trim_end()
                .ends_with("| no |")
        );
        // The peak count's change is shown beside them, with its own seed noise.
        let with_peaks = |seed, ln_f: f64, t, k: usize| PullData {
            strengths: vec![ln_f.exp(); k],
            strength_at: (0..k).map(|i| 0.1 * (i + 1) as f64).collect(),
            ..pull(seed, ln_f, t)
        };
        let main = run(
            1.0,
            vec![
                with_peaks(1, -4.0, 2.0, 2),
                with_peaks(2, -3.0, 2.5, 3),
                with_peaks(3, -5.0, 1.5, 4),
            ],
        );
        let more = run(
            2.0,
            vec![with_peaks(1, -3.9, 2.05, 5), with_peaks(2, -2.9, 2.55, 6)],
        );
        let s = checks_section(&main, &[("x".into(), more)]);
        assert!(s.contains("| 3.000 ± 0.000 | 1.000 | yes |"), "{s}");
        // Two seeds of the default give a noise, but a provisional one.
        let two = run(1.0, vec![pull(1, -4.0, 2.0), pull(2, -3.0, 2.5)]);
        let near = run(2.0, vec![pull(1, -3.9, 2.05)]);
        let s = checks_section(&two, &[("x".into(), near)]);
        assert!(
            s.contains("| yes (provisional: the noise of 2 seeds) |"),
            "{s}"
        );
        // One seed of the default has no noise to judge by.
        let one = run(1.0, vec![pull(1, -4.0, 2.0)]);
        let near = run(2.0, vec![pull(1, -3.9, 2.05)]);
        let s = checks_section(&one, &[("x".into(), near)]);
        assert!(s.contains("| – |") && s.contains("undecided"), "{s}");
    }

    /// ⟨T⟩ at rest [half-U, per-leg] of θ = 90° after `n` cycles, by seed.
    fn rests(n: u64, t: &[(u64, [f64; 2])]) -> RunData {
        let rests = t
            .iter()
            .map(|&(seed, t)| crate::analysis::reproduction::RestData {
                theta: 90.0,
                seed,
                cycles: n,
                t,
            })
            .collect();
        RunData {
            rests,
            ..RunData::default()
        }
    }

    #[test]
    fn a_bed_vibrated_another_way_is_paired_at_rest_against_the_seed_noise() {
        // Seeds of the default 1 apart in both nets (sd 1).
        let main = rests(10, &[(1, [2.0, 1.0]), (2, [3.0, 2.0]), (3, [4.0, 3.0])]);
        let near = rests(10, &[(1, [2.2, 1.1]), (2, [3.2, 2.1])]);
        let s = rest_checks_section(&main, &[("flexible vibration".into(), near)]);
        assert!(
            s.contains("| flexible vibration | 90° | 10 | 2 | 0.200 ± 0.000 | 1.000 | 0.100 ± 0.000 | 1.000 | yes |"),
            "{s}"
        );
        // A change beyond the noise in one net is not safe.
        let far = rests(10, &[(1, [2.2, 2.5]), (2, [3.2, 3.5])]);
        let s = rest_checks_section(&main, &[("x".into(), far)]);
        assert!(s.contains("| no |"), "{s}");
        // N = 0 is the same bed (the vibration has not begun), and no rests is no section.
        let at0 = rests(0, &[(1, [9.0, 9.0])]);
        assert_eq!(rest_checks_section(&main, &[("x".into(), at0)]), "");
        // Seeds the main run lacks pair with nothing.
        let other = rests(10, &[(7, [1.0, 1.0])]);
        assert_eq!(rest_checks_section(&main, &[("x".into(), other)]), "");
    }

    #[test]
    fn a_check_is_labelled_by_what_it_changes() {
        let spec = |pull: &str| {
            PipelineSpec::parse(&format!(
                "[grid]\ntheta_deg = [90.0]\ncycles = [0]\nseeds = [1]\n[pull]\n{pull}\n"
            ))
            .unwrap()
        };
        let main = spec("max_extension_ratio = 1.6");
        assert_eq!(check_label(&main, &main, 1.0), "the same pull");
        assert_eq!(check_label(&main, &main, 2.0), "speed ×2.00");
        let adaptive = spec(
            "bond_substeps = 5\nmean_contacts = true\nadaptive = { flexible_above = 0.5, rigid_below = 0.25 }",
        );
        assert_eq!(
            check_label(&main, &adaptive, 1.0),
            "adaptive staples (flexible above 0.5 d, rigid below 0.25 d), 5 bond sub-steps"
        );
        let mut vibrated = main.clone();
        vibrated.vibration.staple_model = crate::rigid::StapleModel::Rigid;
        assert_eq!(check_label(&vibrated, &main, 1.0), "flexible vibration");
    }
}
