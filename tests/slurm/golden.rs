//! The generated submit.sh, task.sbatch and manifests, byte for byte, for fixed options (chunked
//! arrays included). After a deliberate change: `TANGLE_BLESS=1 cargo test --release --test slurm`.

use std::path::{Path, PathBuf};
use tangle::pipeline::PipelineSpec;
use tangle::pipeline::slurm::{SlurmOptions, SlurmResources, export, slurm_time};

fn golden_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/slurm")
}

fn check(name: &str, text: &str) {
    let path = golden_dir().join(name);
    if std::env::var_os("TANGLE_BLESS").is_some() {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, text).unwrap();
        return;
    }
    let want = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (bless with TANGLE_BLESS=1)", path.display()));
    if want != text {
        let line = want
            .lines()
            .zip(text.lines())
            .position(|(a, b)| a != b)
            .map_or(want.lines().count().min(text.lines().count()), |l| l);
        panic!(
            "{name} differs from {} at line {}:\n  golden:    {:?}\n  generated: {:?}",
            path.display(),
            line + 1,
            want.lines().nth(line),
            text.lines().nth(line)
        );
    }
}

fn spec() -> PipelineSpec {
    PipelineSpec::load(&crate::common::input("good/tiny_long.toml")).unwrap()
}

#[test]
fn generated_scripts_match_the_golden_files() {
    let opts = SlurmOptions {
        dir: Some("/scratch/runs/tiny-long/slurm".into()),
        resources: SlurmResources {
            partition: Some("compute".into()),
            account: Some("granular".into()),
            time_vibration: Some("2-00:00:00".into()),
            ..Default::default()
        },
        sbatch_args: vec!["--qos=long".into()],
        // Two chains in arrays of one: two chunks per stage, chunk paired with chunk.
        max_array_size: 1,
        max_running: Some(4),
        name: None,
        tangle: "/opt/tangle/bin/tangle".into(),
    };
    let e = export(&spec(), Path::new("/scratch/runs/tiny-long"), &opts).unwrap();
    check("submit.sh", &e.submit);
    check("task.sbatch", &e.template);
    for (stage, text) in &e.manifests {
        check(&format!("manifests/{stage}.txt"), text);
    }
    assert_eq!(
        e.arrays
            .iter()
            .map(|a| a.stage.as_str())
            .collect::<Vec<_>>(),
        ["pluviation", "vibration", "pull_N0", "pull_N6"]
    );
    assert_eq!(
        e.arrays[1].time, "2-00:00:00",
        "command line beats the estimate"
    );
}

#[test]
fn structure_of_the_dag() {
    let opts = SlurmOptions {
        max_array_size: 1001,
        tangle: "/bin/tangle".into(),
        ..Default::default()
    };
    let e = export(&spec(), Path::new("/out"), &opts).unwrap();
    let s = &e.submit;
    // Every dependent array waits index by index and dies with its failed predecessor.
    assert!(
        s.contains(r#"VIBRATION_0=$(submit vibration 0-00:11:00 0 0 2 "aftercorr:$PLUVIATION_0")"#),
        "{s}"
    );
    assert!(
        s.contains(r#"PULL_N6_0=$(submit pull_N6 0-00:11:00 0 0 2 "aftercorr:$VIBRATION_0")"#),
        "{s}"
    );
    assert!(s.contains("--kill-on-invalid-dep=yes"));
    assert!(s.contains("--signal=B:TERM@300 --requeue"));
    assert!(s.contains("--job-name=tangle-tiny-long"));
    assert!(s.contains("scancel -n tangle-tiny-long"));
    assert!(s.contains("--dependency=afterany:$VIBRATION_0:$PULL_N0_0:$PULL_N6_0"));
    let vib = &e.manifests.iter().find(|m| m.0 == "vibration").unwrap().1;
    assert_eq!(
        vib,
        "theta090.0_seed1/vibration\ntheta090.0_seed2/vibration\n"
    );
    assert!(e.template.contains("--only \"$job\""));
    assert!(e.template.contains("scontrol requeue"));
}

#[test]
fn time_limits_grow_with_the_work_and_stop_at_the_cap() {
    assert_eq!(slurm_time(59.0), "0-00:01:00");
    assert_eq!(slurm_time(3601.0), "0-01:01:00");
    assert_eq!(slurm_time(2.0 * 86400.0), "2-00:00:00");
    let mut big = spec();
    big.pluviation.staples = 1000;
    big.vibration.cycles = 5000;
    big.vibration.frequency = 20.0;
    let (_, vib, _, mem) = tangle::pipeline::slurm::estimate(&big).unwrap();
    assert_eq!(
        vib, "2-00:00:00",
        "the paper's vibration is capped and requeues"
    );
    let mb: f64 = mem.trim_end_matches('M').parse().unwrap();
    assert!(mb > 900.0 && mb < 2000.0, "{mem}");
    let (pl, _, _, small) = tangle::pipeline::slurm::estimate(&spec()).unwrap();
    assert_eq!(small, "514M");
    assert!(pl.starts_with("0-00:1"), "{pl}");
}

#[test]
fn time_limits_follow_the_largest_grid_point() {
    let text = std::fs::read_to_string(crate::common::input("good/tiny_long.toml")).unwrap();
    let one = PipelineSpec::parse(&text.replace("staples = 3", "staples = 1000")).unwrap();
    let axis = PipelineSpec::parse(&text.replace(
        "seeds = [1, 2]",
        "seeds = [1, 2]\n\"pluviation.staples\" = [3, 1000]",
    ))
    .unwrap();
    assert_eq!(
        tangle::pipeline::slurm::estimate(&axis).unwrap(),
        tangle::pipeline::slurm::estimate(&one).unwrap(),
        "a staple-count axis is estimated at its largest value"
    );
    assert_ne!(
        tangle::pipeline::slurm::estimate(&axis).unwrap(),
        tangle::pipeline::slurm::estimate(&spec()).unwrap()
    );
}

#[test]
fn rigid_stages_are_estimated_at_the_rigid_rate() {
    use tangle::pipeline::slurm::{
        ASSUMED_RIGID_SPHERE_STEPS_PER_SECOND, ASSUMED_SPHERE_STEPS_PER_SECOND, TIME_FLOOR_S,
    };
    use tangle::rigid::StapleModel;
    let seconds = |t: &str| {
        let (days, hms) = t.split_once('-').unwrap();
        let f: Vec<f64> = hms.split(':').map(|x| x.parse().unwrap()).collect();
        days.parse::<f64>().unwrap() * 86400.0 + f[0] * 3600.0 + f[1] * 60.0 + f[2]
    };
    let mut spec = spec();
    spec.pluviation.staples = 1000;
    spec.vibration.cycles = 20;
    spec.vibration.frequency = 20.0;
    let (_, flexible, _, _) = tangle::pipeline::slurm::estimate(&spec).unwrap();
    spec.vibration.staple_model = StapleModel::Rigid;
    let (_, rigid, _, _) = tangle::pipeline::slurm::estimate(&spec).unwrap();
    let model = tangle::Model::new(spec.model, spec.pluviation.staple).unwrap();
    let shape = spec.pluviation.staple.build().unwrap();
    let l = tangle::timestep::limits(&model, &[shape], tangle::timestep::DEFAULT_REFERENCE_SPEED);
    let expected = (l.critical() / l.contact)
        * (ASSUMED_SPHERE_STEPS_PER_SECOND / ASSUMED_RIGID_SPHERE_STEPS_PER_SECOND);
    let ratio = (seconds(&rigid) - TIME_FLOOR_S) / (seconds(&flexible) - TIME_FLOOR_S);
    println!("vibration limits: flexible {flexible}, rigid {rigid}");
    // Whole minutes of rounding on an hours-long limit.
    assert!(
        (ratio / expected - 1.0).abs() < 0.02,
        "{ratio} vs {expected}"
    );
}
