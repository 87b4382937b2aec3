//! `tangle compare`: two tiny runs of one grid, flexible and rigid staples until the pull,
//! compared state by state and paired by seed.

use crate::common::{input, run_states, tangle, temp_dir};
use std::path::Path;
use tangle::analysis::compare::{BED_STAGES, PULL_STAGE, PairedRow, measure_run, paired_rows};
use tangle::analysis::report::AnalysisOptions;

fn ok(o: &std::process::Output) -> String {
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(o.status.success(), "{text}");
    text
}

/// The value a pluviation stored of its own record's scalar `name`.
fn stored_scalar(state: &Path, name: &str) -> f64 {
    let s = tangle::checkpoint::read_state(state).unwrap();
    s.series
        .iter()
        .find(|g| g.group == "pluviation")
        .and_then(|g| g.column(name))
        .unwrap()[0]
}

#[test]
fn two_runs_of_one_grid_compare_paired_by_seed() {
    let root = temp_dir("compare");
    let (flexible, rigid) = (root.join("flexible"), root.join("rigid"));
    ok(&run_states(
        &input("good/tiny_paired_flexible.toml"),
        &flexible,
    ));
    ok(&run_states(&input("good/tiny_paired_rigid.toml"), &rigid));

    let out = root.join("compare");
    let text = ok(&tangle()
        .arg("compare")
        .arg(&flexible)
        .arg(&rigid)
        .args([
            "--reference-label",
            "flexible",
            "--other-label",
            "rigid",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap());
    assert!(
        text.contains("## After pluviation") && text.contains("## Pull"),
        "{text}"
    );
    let md = std::fs::read_to_string(out.join("compare.md")).unwrap();
    assert!(
        md.contains("| flexible | rigid | rigid − flexible, paired |"),
        "{md}"
    );

    // The bed as the comparison measures it is the bed the pluviation recorded: its height
    // and packing, and ⟨T⟩ as `tangle entangle` counts it.
    let csv = std::fs::read_to_string(out.join("compare.csv")).unwrap();
    let value = |run: &str, seed: u64, n: u64, stage: &str, name: &str| -> f64 {
        let head = format!("{run},90,{seed},{n},{stage},{name},");
        let line = csv
            .lines()
            .find(|l| l.starts_with(&head))
            .unwrap_or_else(|| panic!("no {head} in\n{csv}"));
        line[head.len()..].parse().unwrap()
    };
    let crown = tangle::Model::paper().reference_staple.crown_length;
    for (run, dir) in [("flexible", &flexible), ("rigid", &rigid)] {
        for seed in [1, 2] {
            let state = dir.join(format!("theta090.0_seed{seed}/pluviation.h5"));
            let h = value(run, seed, 0, BED_STAGES[0], "bed_height_crowns") * crown;
            let stored = stored_scalar(&state, "final_bed_height");
            assert!(
                (h - stored).abs() <= 1e-6 * stored,
                "{run} {seed}: {h} against {stored}"
            );
            let phi = value(run, seed, 0, BED_STAGES[0], "packing_fraction");
            let stored = stored_scalar(&state, "packing_fraction");
            assert!(
                (phi - stored).abs() <= 1e-6 * stored,
                "{run} {seed}: {phi} against {stored}"
            );
            let e = ok(&tangle().arg("entangle").arg(&state).output().unwrap());
            let t: f64 = e.lines().last().unwrap()["mean T: ".len()..]
                .parse()
                .unwrap();
            let mine = value(run, seed, 0, BED_STAGES[0], "mean_T_half_u");
            assert!((mine - t).abs() < 1e-6, "{run} {seed}: {mine} against {t}");
            // The pull's start after each N and the pull itself are measured too.
            for n in [0, 1] {
                assert!(value(run, seed, n, BED_STAGES[1], "sphere_contacts_per_staple") >= 0.0);
                let pull = dir.join(format!("theta090.0_seed{seed}/pull_N{n:06}.h5"));
                let s = tangle::checkpoint::read_state(&pull).unwrap();
                let force = s.series.iter().find(|g| g.group == "pull").unwrap();
                // From the second sample on: the first is an instant, not an interval mean.
                let max = force
                    .column("force")
                    .unwrap()
                    .iter()
                    .skip(1)
                    .copied()
                    .fold(0.0, f64::max);
                let mine = value(run, seed, n, PULL_STAGE, "max_force_mN");
                assert!(
                    (mine - 1e3 * max).abs() <= 1e-6 * mine.abs().max(1e-12),
                    "{mine} {max}"
                );
            }
        }
    }

    // The analysis tables ⟨T⟩ at rest from the same snapshots: its mean over the two seeds is
    // the mean of the comparison's values at the pull's start.
    let summary = std::fs::read_to_string(flexible.join("analysis/summary.md")).unwrap();
    for n in [0, 1] {
        let row = summary
            .lines()
            .find(|l| l.starts_with(&format!("| 90 | {n} | 2 |")))
            .unwrap_or_else(|| panic!("no N = {n} row in\n{summary}"));
        let cells: Vec<&str> = row.split('|').map(str::trim).collect();
        assert_eq!(cells[6], "2", "{row}");
        let at_rest: f64 = cells[7].parse().unwrap();
        let mean = (1..=2)
            .map(|seed| value("flexible", seed, n, BED_STAGES[1], "mean_T_half_u"))
            .sum::<f64>()
            / 2.0;
        assert!((at_rest - mean).abs() < 1e-3, "{row}: {mean}");
    }

    // A run against itself differs by nothing, pair by pair (a single pair, where one seed's
    // pull found no strength value and ⟨ln F_s⟩ is NaN, has no interval); against the other
    // model every (θ, N) has its two pairs but there.
    let o = AnalysisOptions::default();
    let a = measure_run(&flexible, &o).unwrap();
    let itself = paired_rows(&a, &a);
    assert!(!itself.is_empty());
    let single = |r: &PairedRow| {
        r.pairs == 1 && r.observable == "mean_ln_strength" && r.paired.1.is_infinite()
    };
    assert!(
        itself
            .iter()
            .all(|r| r.paired.0 == 0.0 && (r.paired.1 == 0.0 || single(r))),
        "{itself:?}"
    );
    let rows = paired_rows(&a, &measure_run(&rigid, &o).unwrap());
    assert!(rows.iter().all(|r| r.pairs == 2 || single(r)), "{rows:?}");
    for stage in [BED_STAGES[0], BED_STAGES[1], PULL_STAGE] {
        assert!(rows.iter().any(|r| r.stage == stage), "{stage}: {rows:?}");
    }

    // A folder that is not there: exit 2, named, nothing written.
    let missing = root.join("nowhere");
    let o = tangle()
        .arg("compare")
        .arg(&flexible)
        .arg(&missing)
        .args(["--out"])
        .arg(root.join("not-written"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("nowhere"));
    assert!(!root.join("not-written").exists());
    let _ = std::fs::remove_dir_all(&root);
}
