//! A grid axis beyond θ, N and seed (`pluviation.staple.leg_length`): job identity, the stored
//! states, the SLURM export and the analysis follow it with no code of their own.

use crate::common::{input, run, tangle, temp_dir};

const CHAINS: [(&str, f64); 2] = [
    ("theta090.0_seed1_leg_length0.003", 3.0e-3),
    ("theta090.0_seed1_leg_length0.00578", 5.78e-3),
];

/// The leg length a stored state was made with, from its resolved configuration.
fn stored_leg_length(path: &std::path::Path) -> f64 {
    let meta = tangle::checkpoint::read_meta(path).unwrap();
    let config: serde_json::Value = serde_json::from_str(&meta.config).unwrap();
    config["pluviation"]["staple"]["leg_length"]
        .as_f64()
        .unwrap()
}

#[test]
fn a_leg_length_grid_runs_end_to_end_with_slurm_export_and_analysis() {
    let pipeline = input("good/tiny_leg_grid.toml");
    let jobs = tangle().arg("jobs").arg(&pipeline).output().unwrap();
    assert!(jobs.status.success());
    let ids = String::from_utf8_lossy(&jobs.stdout).to_string();
    for (chain, _) in CHAINS {
        for stage in ["pluviation", "vibration", "pull_N0"] {
            assert!(
                ids.contains(&format!("{chain}/{stage}")),
                "{chain}/{stage} in\n{ids}"
            );
        }
    }

    let out = temp_dir("leg-grid");
    let o = run(&pipeline, &out);
    assert!(
        o.status.success(),
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    let mut spheres = Vec::new();
    for (chain, leg) in CHAINS {
        let pull = out.join(chain).join("pull_N000000.h5");
        assert_eq!(stored_leg_length(&pull), leg, "{}", pull.display());
        spheres.push(
            tangle::checkpoint::read_state(&pull)
                .unwrap()
                .world
                .particles
                .len(),
        );
        let summary = out
            .join("analysis")
            .join(format!("pluviation.staple.leg_length={leg}"))
            .join("summary.md");
        assert!(summary.exists(), "{} missing", summary.display());
    }
    // Shorter legs, fewer spheres per staple: the axis reached the geometry.
    assert!(spheres[0] < spheres[1], "spheres {spheres:?}");
    let index = std::fs::read_to_string(out.join("analysis/summary.md")).unwrap();
    assert!(
        index.contains("leg_length=0.003") && index.contains("leg_length=0.00578"),
        "{index}"
    );

    // A rerun finds every stage of both grid points done.
    let again = run(&pipeline, &out);
    assert!(String::from_utf8_lossy(&again.stdout).contains("nothing to do"));

    let slurm = tangle()
        .arg("slurm")
        .arg(&pipeline)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        slurm.status.success(),
        "{}",
        String::from_utf8_lossy(&slurm.stderr)
    );
    let manifest = std::fs::read_to_string(out.join("slurm/manifests/pull_N0.txt")).unwrap();
    let lines: Vec<&str> = manifest.lines().collect();
    assert_eq!(
        lines,
        CHAINS.map(|(c, _)| format!("{c}/pull_N0")),
        "the pull array holds one task per grid point, in chain order"
    );
}

#[test]
fn a_bad_grid_axis_is_named_with_its_fix() {
    let dir = temp_dir("leg-grid-bad");
    let base = std::fs::read_to_string(input("good/tiny_leg_grid.toml")).unwrap();
    for (from, to, expect) in [
        (
            "\"pluviation.staple.leg_length\"",
            "\"pluviation.staple.leg_lenght\"",
            "leg_lenght",
        ),
        (
            "\"pluviation.staple.leg_length\" = [3.0e-3, 5.78e-3]",
            "\"pluviation.staple.leg_length\" = [-1.0]",
            "leg_length",
        ),
        (
            "\"pluviation.staple.leg_length\"",
            "\"pluviation.seed\"",
            "theta_deg, seeds or cycles",
        ),
        (
            "\"pluviation.staple.leg_length\"",
            "\"slurm.mem\"",
            "dotted keys of",
        ),
        (
            "\"pluviation.staple.leg_length\"",
            "\"pluviation.container\"",
            "not a scalar",
        ),
    ] {
        let path = dir.join("bad.toml");
        std::fs::write(&path, base.replace(from, to)).unwrap();
        let o = run(&path, &dir.join("out"));
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        assert_eq!(o.status.code(), Some(2), "{to}: {err}");
        assert!(
            err.contains("bad.toml") && err.contains(expect),
            "{to}: {err}"
        );
    }
    assert!(!dir.join("out").exists() || std::fs::read_dir(dir.join("out")).unwrap().count() == 0);
}
