//! `tangle compare REFERENCE OTHER`: two run folders of one grid compared state by state,
//! paired by (θ, seed, N). Runs that differ only in a model choice (rigid against flexible
//! staples, issue 22) start every chain from the same column, so the per-seed differences
//! share the seeds' spread and their interval is far tighter than that of two independent
//! sets (which the tables give too, Welch, for comparison).

use super::bed::bed_structure;
use super::entanglement::{NetKind, mean_count, partners_with};
use super::options::AnalysisOptions;
use super::report::{log_moments, mean_t_both, peak_rule, series};
use super::tables::files;
use crate::checkpoint::{StateFile, read_state};
use crate::model_study::{difference_ci95, mean_ci95, paired_difference_ci95};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// Where in the protocol a bed is measured: as pluviated (`pluviation.h5`, N = 0), and at
/// the pull's start after N cycles (the snapshot at u/L = 0, `pull_N<N>_u0.000.h5`: the bed
/// let relax after the vibration, the rods inserted and relaxed, the side walls just removed,
/// the paper's state before its pull). The stored vibration states are not used: at a whole
/// cycle the box moves up at full speed and the bed is in the air.
pub const BED_STAGES: [&str; 2] = ["after pluviation", "at the pull's start"];

/// Measured values of the finished pulls (`pull_N<N>.h5`).
pub const PULL_STAGE: &str = "pull";

/// The bed's observables: CSV key, and name in the tables.
pub const BED_OBSERVABLES: [(&str, &str); 6] = [
    ("bed_height_crowns", "bed height H_95 (crown lengths)"),
    ("packing_fraction", "packing fraction"),
    ("sphere_contacts_per_staple", "sphere contacts per staple"),
    ("staples_touched_per_staple", "staples touched per staple"),
    ("mean_T_half_u", "⟨T⟩, half-U nets"),
    ("mean_T_per_leg", "⟨T⟩, per-leg nets"),
];

/// The pull's observables: CSV key, and name in the tables.
pub const PULL_OBSERVABLES: [(&str, &str); 4] = [
    ("mean_ln_strength", "⟨ln F_s⟩ (F in N)"),
    ("peaks", "peaks per pull"),
    ("max_force_mN", "largest force (mN)"),
    ("end_mean_T_half_u", "⟨T⟩ at the end, half-U nets"),
];

/// (θ as stored, seed, N).
pub type StateKey = (String, u64, u64);

/// Every value of a run folder: (θ, seed, N) → (stage, observable) → value.
pub type Measured = BTreeMap<StateKey, BTreeMap<(&'static str, &'static str), f64>>;

/// The box floor of a stored state's pluviation, m², from its stored configuration.
fn floor_area(s: &StateFile, path: &Path) -> anyhow::Result<f64> {
    match crate::pipeline::job::stored_container(&s.meta.config) {
        Some(c) if c.length > 0.0 && c.width > 0.0 => Ok(c.length * c.width),
        _ => anyhow::bail!(
            "{}: the stored configuration has no pluviation.container length and width",
            path.display()
        ),
    }
}

fn key(s: &StateFile) -> StateKey {
    (format!("{}", s.meta.theta_deg), s.meta.seed, s.meta.cycles)
}

/// The bed observables of the state in `path` into `out` under `stage`.
fn measure_bed(
    path: &Path,
    stage: &'static str,
    o: &AnalysisOptions,
    out: &mut Measured,
) -> anyhow::Result<()> {
    let s = read_state(path)?;
    let bed = bed_structure(&s.world, floor_area(&s, path)?);
    let crown = s.world.model.reference_staple.crown_length;
    let [half_u, per_leg] = mean_t_both(&s, o);
    let values = [
        bed.height_m / crown,
        bed.packing_fraction,
        bed.sphere_contacts_per_staple,
        bed.staples_touched_per_staple,
        half_u,
        per_leg,
    ];
    let v = out.entry(key(&s)).or_default();
    for ((name, _), x) in BED_OBSERVABLES.iter().zip(values) {
        v.insert((stage, name), x);
    }
    Ok(())
}

/// The pull observables of the finished pull in `path` into `out`.
fn measure_pull(path: &Path, o: &AnalysisOptions, out: &mut Measured) -> anyhow::Result<()> {
    let s = read_state(path)?;
    let Some(force) = series(&s, "pull").and_then(|g| g.column("force")) else {
        anyhow::bail!("{}: a pull state without its force series", path.display());
    };
    let strengths: Vec<f64> = peak_rule(&s, o)
        .find_in_pull(force)
        .iter()
        .map(|p| p.force)
        .collect();
    let mean_ln = if strengths.is_empty() {
        f64::NAN
    } else {
        log_moments(&strengths).0
    };
    let end = mean_count(&partners_with(&s.world, NetKind::HalfU, o.reciprocal));
    let values = [
        mean_ln,
        strengths.len() as f64,
        1e3 * super::peaks::pull_max_force(force),
        end,
    ];
    let v = out.entry(key(&s)).or_default();
    for ((name, _), x) in PULL_OBSERVABLES.iter().zip(values) {
        v.insert((PULL_STAGE, name), x);
    }
    Ok(())
}

/// Measures the pluviated beds, the beds at each pull's start and the finished pulls under
/// the run folder `dir` (what is not there yet is left out).
pub fn measure_run(dir: &Path, o: &AnalysisOptions) -> anyhow::Result<Measured> {
    let chains = crate::pipeline::job::chain_dirs(dir)
        .map_err(|e| anyhow::anyhow!("{}: {e}", dir.display()))?;
    anyhow::ensure!(
        !chains.is_empty(),
        "{}: no theta*_seed* job folders to compare (is it a run folder?)",
        dir.display()
    );
    let mut out = Measured::new();
    for chain in &chains {
        for f in files(chain, "pluviation") {
            measure_bed(&f, BED_STAGES[0], o, &mut out)?;
        }
        for f in files(chain, "pull_N") {
            let name = f
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            if name.ends_with("_u0.000.h5") {
                measure_bed(&f, BED_STAGES[1], o, &mut out)?;
            } else if !name.contains("_u") {
                measure_pull(&f, o, &mut out)?;
            }
        }
    }
    Ok(out)
}

/// Every (stage, observable) in table order.
fn all_observables() -> Vec<(&'static str, &'static str, &'static str)> {
    let mut v: Vec<_> = BED_STAGES
        .iter()
        .flat_map(|st| BED_OBSERVABLES.iter().map(move |(k, t)| (*st, *k, *t)))
        .collect();
    v.extend(PULL_OBSERVABLES.iter().map(|(k, t)| (PULL_STAGE, *k, *t)));
    v
}

/// Long-format CSV rows (`run,theta_deg,seed,cycles,stage,observable,value`) of `m`.
pub fn csv_rows(label: &str, m: &Measured) -> String {
    let mut s = String::new();
    for ((theta, seed, n), values) in m {
        for (stage, name, _) in all_observables() {
            if let Some(v) = values.get(&(stage, name)) {
                let _ = writeln!(s, "{label},{theta},{seed},{n},{stage},{name},{v:.6e}");
            }
        }
    }
    s
}

/// One row of the paired tables: an observable at one (θ, N) over the seeds both runs have.
#[derive(Debug, Clone, PartialEq)]
pub struct PairedRow {
    /// θ, degrees, as stored.
    pub theta: String,
    /// Vibration cycles N.
    pub cycles: u64,
    /// Where it was measured ([`BED_STAGES`] or [`PULL_STAGE`]).
    pub stage: &'static str,
    /// CSV key of the observable.
    pub observable: &'static str,
    /// Seeds paired.
    pub pairs: usize,
    /// Mean and 95 % half-width of the reference run over those seeds.
    pub reference: (f64, f64),
    /// Mean and 95 % half-width of the other run.
    pub other: (f64, f64),
    /// Other − reference paired by seed: mean and 95 % half-width.
    pub paired: (f64, f64),
    /// Other − reference as independent sets (Welch): mean and 95 % half-width.
    pub welch: (f64, f64),
}

impl PairedRow {
    /// Whether the paired interval excludes zero.
    pub fn resolved(&self) -> bool {
        self.paired.0.abs() > self.paired.1
    }

    /// The difference against the seed noise of a grid with this many seeds: the reference's
    /// 95 % half-width over them (the paper's grid has 3 seeds, as the paired studies do).
    pub fn against_noise(&self) -> Noise {
        if self.pairs < 2 {
            return Noise::OneSeed;
        }
        let (d, h) = self.paired;
        let noise = self.reference.1;
        if d.abs() + h < noise {
            Noise::Below
        } else if d.abs() - h > noise {
            Noise::Above
        } else {
            Noise::Undecided
        }
    }
}

/// A paired difference set against the seed noise.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Noise {
    /// Its whole 95 % interval lies inside the noise: the choice does not matter here.
    Below,
    /// Its whole interval lies beyond the noise: the choice changes the result.
    Above,
    /// The interval straddles the noise: more seeds would tell.
    Undecided,
    /// A single pair: a difference, with neither interval nor noise to judge it by.
    OneSeed,
}

impl Noise {
    /// As the tables write it.
    pub fn text(self) -> &'static str {
        match self {
            Noise::Below => "below",
            Noise::Above => "**above**",
            Noise::Undecided => "undecided",
            Noise::OneSeed => "— (1 seed)",
        }
    }
}

/// Paired rows for every (θ, N, observable) both runs measured for at least one seed (a single
/// pair has its difference and infinite half-widths: no interval).
pub fn paired_rows(reference: &Measured, other: &Measured) -> Vec<PairedRow> {
    let mut configs: Vec<(String, u64)> =
        reference.keys().map(|(t, _, n)| (t.clone(), *n)).collect();
    configs.sort_by(|a, b| {
        a.0.parse::<f64>()
            .unwrap_or(f64::NAN)
            .total_cmp(&b.0.parse::<f64>().unwrap_or(f64::NAN))
            .then(a.1.cmp(&b.1))
    });
    configs.dedup();
    let mut rows = Vec::new();
    for (stage, name, _) in all_observables() {
        for (theta, n) in &configs {
            let (mut a, mut b) = (Vec::new(), Vec::new());
            for ((t, seed, m), values) in reference {
                if t != theta || m != n {
                    continue;
                }
                let pair = other
                    .get(&(t.clone(), *seed, *m))
                    .and_then(|o| o.get(&(stage, name)));
                if let (Some(x), Some(y)) = (values.get(&(stage, name)), pair)
                    && x.is_finite()
                    && y.is_finite()
                {
                    a.push(*x);
                    b.push(*y);
                }
            }
            if a.is_empty() {
                continue;
            }
            rows.push(PairedRow {
                theta: theta.clone(),
                cycles: *n,
                stage,
                observable: name,
                pairs: a.len(),
                reference: mean_ci95(&a),
                other: mean_ci95(&b),
                paired: paired_difference_ci95(&b, &a),
                welch: difference_ci95(&b, &a),
            });
        }
    }
    rows
}

/// The paired rows as Markdown: one table per observable, a row per (θ, N).
pub fn paired_markdown(rows: &[PairedRow], reference: &str, other: &str) -> String {
    let mut s = String::new();
    let mut last_stage = "";
    for (stage, name, title) in all_observables() {
        let mine: Vec<&PairedRow> = rows
            .iter()
            .filter(|r| r.stage == stage && r.observable == name)
            .collect();
        if mine.is_empty() {
            continue;
        }
        if stage != last_stage {
            let _ = write!(s, "## {}\n\n", capitalised(stage));
            last_stage = stage;
        }
        let _ = write!(
            s,
            "### {title}\n\n| θ (°) | N | seeds | {reference} | {other} | {other} − {reference}, paired | relative | Welch | against the seed noise |\n|---|---|---|---|---|---|---|---|---|\n"
        );
        for r in mine {
            let pm = |(m, h): (f64, f64)| {
                if h.is_finite() {
                    format!("{m:.4} ± {h:.4}")
                } else {
                    format!("{m:.4}")
                }
            };
            let rel = if r.reference.0 != 0.0 {
                format!("{:+.1} %", 100.0 * r.paired.0 / r.reference.0.abs())
            } else {
                "—".into()
            };
            let paired = if !r.paired.1.is_finite() {
                format!("{:+.4}", r.paired.0)
            } else if r.resolved() {
                format!("**{:+.4} ± {:.4}**", r.paired.0, r.paired.1)
            } else {
                format!("{:+.4} ± {:.4}", r.paired.0, r.paired.1)
            };
            let welch = if r.welch.1.is_finite() {
                format!("{:+.4} ± {:.4}", r.welch.0, r.welch.1)
            } else {
                "—".to_string()
            };
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {paired} | {rel} | {welch} | {} |",
                r.theta,
                r.cycles,
                r.pairs,
                pm(r.reference),
                pm(r.other),
                r.against_noise().text()
            );
        }
        s.push('\n');
    }
    s
}

fn capitalised(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map(|f| f.to_uppercase().chain(c).collect())
        .unwrap_or_default()
}

/// Measures both run folders, writes `<out>/compare.csv` (every value, long format) and
/// `<out>/compare.md` (the paired tables), and returns the Markdown.
pub fn compare_runs(
    runs: [(&Path, &str); 2],
    out: &Path,
    o: &AnalysisOptions,
) -> anyhow::Result<String> {
    let [(a_dir, a), (b_dir, b)] = runs;
    anyhow::ensure!(
        a != b,
        "the two runs need different labels (both are \"{a}\")"
    );
    let (ma, mb) = (measure_run(a_dir, o)?, measure_run(b_dir, o)?);
    let rows = paired_rows(&ma, &mb);
    anyhow::ensure!(
        !rows.is_empty(),
        "{} and {}: no (θ, seed, N) stored in both",
        a_dir.display(),
        b_dir.display()
    );
    std::fs::create_dir_all(out).map_err(|e| anyhow::anyhow!("{}: {e}", out.display()))?;
    let csv = format!(
        "run,theta_deg,seed,cycles,stage,observable,value\n{}{}",
        csv_rows(a, &ma),
        csv_rows(b, &mb)
    );
    super::tables::write(&out.join("compare.csv"), &csv)?;
    let md = format!(
        "`{a}`: {}; `{b}`: {}. Mean ± 95 % half-width over the seeds both runs stored \
         (Student's t); {b} − {a} paired by seed (bold where its interval excludes zero), its \
         size relative to {a}, and the same difference as two independent sets (Welch). \
         The beds as pluviated and at each pull's start (`pull_N<N>_u0.000.h5`: relaxed after \
         N cycles, rods in, side walls removed); {} entanglement.\n\n{}",
        a_dir.display(),
        b_dir.display(),
        if o.reciprocal {
            "reciprocal"
        } else {
            "one-way"
        },
        paired_markdown(&rows, a, b)
    );
    super::tables::write(&out.join("compare.md"), &md)?;
    Ok(md)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(values: &[(u64, u64, f64)]) -> Measured {
        let mut m = Measured::new();
        for &(seed, n, v) in values {
            m.entry(("90".into(), seed, n))
                .or_default()
                .insert((BED_STAGES[1], "mean_T_half_u"), v);
        }
        m
    }

    #[test]
    fn pairs_by_seed_and_skips_what_one_run_lacks() {
        // Seeds spread widely but the other run is 0.1 higher on each: the paired interval is
        // zero wide and resolved, the Welch one is not. Seed 4 exists in the reference only
        // and does not enter; N = 10 has a single pair: its row has no interval.
        let a = run(&[
            (1, 0, 1.0),
            (2, 0, 2.0),
            (3, 0, 3.0),
            (4, 0, 9.0),
            (1, 10, 5.0),
        ]);
        let b = run(&[(1, 0, 1.1), (2, 0, 2.1), (3, 0, 3.1), (1, 10, 5.0)]);
        let rows = paired_rows(&a, &b);
        assert_eq!(rows.len(), 2);
        let r = &rows[0];
        assert_eq!((r.theta.as_str(), r.cycles, r.pairs), ("90", 0, 3));
        assert_eq!((r.stage, r.observable), (BED_STAGES[1], "mean_T_half_u"));
        assert!((r.paired.0 - 0.1).abs() < 1e-12 && r.paired.1 < 1e-12);
        assert!(r.resolved());
        assert!((r.welch.0 - 0.1).abs() < 1e-12 && r.welch.1 > 1.0);
        assert!(r.welch.0.abs() <= r.welch.1);
        let md = paired_markdown(&rows, "flexible", "rigid");
        assert!(
            md.contains(
                "| 90 | 0 | 3 | 2.0000 ± 2.4841 | 2.1000 ± 2.4841 | **+0.1000 ± 0.0000** | +5.0 % | +0.1000 ± 2.2670 | below |"
            ),
            "{md}"
        );
        // Against the seed noise (the reference's half-width, 2.48 here).
        let with = |paired| PairedRow {
            paired,
            ..r.clone()
        };
        assert_eq!(with((1.0, 1.0)).against_noise(), Noise::Below);
        assert_eq!(with((-4.0, 1.0)).against_noise(), Noise::Above);
        assert_eq!(with((2.0, 1.0)).against_noise(), Noise::Undecided);
        let one = &rows[1];
        assert_eq!((one.cycles, one.pairs, one.paired.0), (10, 1, 0.0));
        assert!(!one.resolved());
        assert_eq!(one.against_noise(), Noise::OneSeed);
        assert!(
            md.contains("| 90 | 10 | 1 | 5.0000 | 5.0000 | +0.0000 | +0.0 % | — | — (1 seed) |"),
            "{md}"
        );
        let csv = csv_rows("rigid", &b);
        assert_eq!(csv.lines().count(), 4);
        assert!(
            csv.starts_with("rigid,90,1,0,at the pull's start,mean_T_half_u,1.100000e0\n"),
            "{csv}"
        );
        assert!(
            md.starts_with("## At the pull's start\n\n### ⟨T⟩, half-U nets\n"),
            "{md}"
        );
    }
}
