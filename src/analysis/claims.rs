//! The paper's nine claims on its simulations (section III), each judged on the measurements of
//! a run folder ([`super::reproduction::RunData`]) by a rule written beside it: what the paper
//! states, tangle's seed-level figures with 95 % intervals, and a verdict. A claim whose data is
//! not there yet is `Pending`, never guessed. Claims 6–9 are in `claims_more.rs`.

use super::reproduction::RunData;
pub(super) use super::reproduction_rest::{rest_cycles, t_rest};
use crate::model_study::{difference_ci95, mean_ci95, paired_difference_ci95};
use std::fmt::Write as _;

/// How a claim fared.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Every part of the claim holds, resolved by the seeds' intervals where it is a difference.
    Reproduced,
    /// Some parts hold, or all hold in the means but not all are resolved.
    Partly,
    /// The measurements contradict it.
    Not,
    /// The runs it needs are not in yet.
    Pending,
}

impl Verdict {
    /// The word in the report.
    pub fn text(self) -> &'static str {
        match self {
            Verdict::Reproduced => "reproduced",
            Verdict::Partly => "partly",
            Verdict::Not => "not reproduced",
            Verdict::Pending => "pending (runs not finished)",
        }
    }
}

/// One claim as the report shows it.
#[derive(Debug, Clone)]
pub struct Claim {
    /// Its number in the list (1–9).
    pub number: u8,
    /// Short title.
    pub title: &'static str,
    /// The paper's statement and number.
    pub paper: &'static str,
    /// tangle's measurements (Markdown).
    pub measured: String,
    /// The verdict.
    pub verdict: Verdict,
    /// Why that verdict (the rule and what decided it).
    pub reason: String,
}

/// Mean ± 95 % half-width, or what is missing.
pub fn pm((m, h): (f64, f64)) -> String {
    if !m.is_finite() {
        "–".into()
    } else if !h.is_finite() {
        format!("{m:.3} (1 seed)")
    } else {
        format!("{m:.3} ± {h:.3}")
    }
}

/// Whether an interval lies above zero.
pub(super) fn above((m, h): (f64, f64)) -> bool {
    m.is_finite() && h.is_finite() && m - h > 0.0
}

/// Whether an interval lies below zero.
pub(super) fn below((m, h): (f64, f64)) -> bool {
    above((-m, h))
}

pub(super) fn finite(v: Vec<f64>) -> Vec<f64> {
    v.into_iter().filter(|x| x.is_finite()).collect()
}

/// Per-seed ⟨ln F_s⟩ of angle θ after N cycles.
pub(super) fn ln_f(run: &RunData, theta: f64, n: u64) -> Vec<f64> {
    finite(run.pulls_at(theta, n).iter().map(|p| p.mean_ln()).collect())
}

/// Values of `a` and `b` paired by seed (seeds in both only).
pub(super) fn paired(a: &[(u64, f64)], b: &[(u64, f64)]) -> (Vec<f64>, Vec<f64>) {
    a.iter()
        .filter_map(|(s, x)| b.iter().find(|(t, _)| t == s).map(|(_, y)| (*x, *y)))
        .unzip()
}

pub(super) fn values(v: &[(u64, f64)]) -> Vec<f64> {
    v.iter().map(|x| x.1).collect()
}

/// The two angles of the study, (20°, 90°), if the run has pulls of both.
pub(super) fn angles(run: &RunData) -> Option<(f64, f64)> {
    let t = run.thetas();
    (t.contains(&20.0) && t.contains(&90.0)).then_some((20.0, 90.0))
}

/// The N with pulls of at least 2 seeds of each angle, ascending: one seed has no interval,
/// and a claim judged on it would be decided by that bundle alone.
pub(super) fn common_cycles(run: &RunData) -> Vec<u64> {
    run.cycles_of(90.0)
        .into_iter()
        .filter(|&n| {
            [20.0, 90.0]
                .iter()
                .all(|&th| run.pulls_at(th, n).len() >= 2)
        })
        .collect()
}

/// The largest N with pulls of at least 2 seeds of both angles, if the run also has them at
/// N = 0.
pub(super) fn vibrated_end(run: &RunData) -> Option<u64> {
    let ns = common_cycles(run);
    match (ns.first(), ns.last()) {
        (Some(&0), Some(&l)) if l > 0 && angles(run).is_some() => Some(l),
        _ => None,
    }
}

/// What a verdict judged after `last` cycles, short of the paper's 5,000, adds to its reason.
pub(super) fn short_of_paper(last: u64) -> String {
    if last >= 5000 {
        return String::new();
    }
    format!(
        "; judged at N = {last}, the largest N pulled so far (the paper's: 5,000), so larger N may change it"
    )
}

pub(super) fn pending(number: u8, title: &'static str, paper: &'static str, what: &str) -> Claim {
    Claim {
        number,
        title,
        paper,
        measured: String::new(),
        verdict: Verdict::Pending,
        reason: format!("needs {what}"),
    }
}

/// Claim 1: at N = 0, θ = 90° bundles are stronger than θ = 20°.
pub fn strength_at_rest(run: &RunData) -> Claim {
    const TITLE: &str = "Without vibration, θ = 90° bundles are stronger than θ = 20°";
    const PAPER: &str = "With N = 0 the θ = 90° bundles are the strongest: about four times the θ = 20° bundles in the experiments (Fig. 2a), and stronger in the DEM (Fig. 6b, c; Fig. 8 at small N).";
    let (a20, a90) = (ln_f(run, 20.0, 0), ln_f(run, 90.0, 0));
    if angles(run).is_none() || a20.len() < 2 || a90.len() < 2 {
        return pending(
            1,
            TITLE,
            PAPER,
            "pulls at N = 0 of both angles, at least 2 seeds each",
        );
    }
    let d = difference_ci95(&a90, &a20);
    let mut m = String::from("| θ | pulls | ⟨ln F_s⟩ (F in N), mean ± 95 % |\n|---|---|---|\n");
    let _ = writeln!(m, "| 20° | {} | {} |", a20.len(), pm(mean_ci95(&a20)));
    let _ = writeln!(m, "| 90° | {} | {} |", a90.len(), pm(mean_ci95(&a90)));
    let _ = writeln!(
        m,
        "\n⟨ln F_s90⟩ − ⟨ln F_s20⟩ = {} (Welch), a strength ratio of ×{:.2} (experiments: ×4, ln 4 = 1.39).",
        pm(d),
        d.0.exp()
    );
    let verdict = if above(d) {
        Verdict::Reproduced
    } else if d.0 > 0.0 {
        Verdict::Partly
    } else {
        Verdict::Not
    };
    let reason = match verdict {
        Verdict::Reproduced => {
            "θ = 90° is stronger and the 95 % interval of the difference over seeds excludes zero"
                .into()
        }
        Verdict::Partly => {
            "θ = 90° is stronger in the mean, but the 95 % interval of the difference includes zero"
                .into()
        }
        _ => "θ = 20° is as strong or stronger at N = 0".into(),
    };
    Claim {
        number: 1,
        title: TITLE,
        paper: PAPER,
        measured: m,
        verdict,
        reason,
    }
}

/// The smallest kept N from which every later mean lies within the last N's interval.
fn saturation(ns: &[u64], means: &[(f64, f64)]) -> Option<u64> {
    let (last, h) = *means.last()?;
    if !h.is_finite() {
        return None;
    }
    (0..ns.len())
        .find(|&k| means[k..].iter().all(|(m, _)| (m - last).abs() <= h))
        .map(|k| ns[k])
}

/// Claim 2: with vibration θ = 20° overtakes θ = 90°, and both saturate.
pub fn crossover(run: &RunData) -> Claim {
    const TITLE: &str = "With vibration θ = 20° overtakes θ = 90°; both saturate";
    const PAPER: &str = "DEM (Fig. 8): θ = 20° bundles get stronger than θ = 90° from about N ~ 100 cycles, both reach a steady strength at about N ~ 300; experiments (Fig. 4): crossover between N = 10 and 100, saturation with ⟨ln F_s20⟩ ≈ ⟨ln F_s90⟩ + 2.";
    let ns = common_cycles(run);
    if angles(run).is_none() || ns.len() < 3 || ns[0] != 0 {
        return pending(
            2,
            TITLE,
            PAPER,
            "pulls of at least 2 seeds of both angles at N = 0 and at two vibrated N",
        );
    }
    let mut m = String::from(
        "| N | ⟨ln F_s⟩ θ = 20° | ⟨ln F_s⟩ θ = 90° | 20° − 90° (Welch) |\n|---|---|---|---|\n",
    );
    let mut diffs = Vec::new();
    let (mut m20, mut m90) = (Vec::new(), Vec::new());
    for &n in &ns {
        let (a, b) = (ln_f(run, 20.0, n), ln_f(run, 90.0, n));
        let d = difference_ci95(&a, &b);
        m20.push(mean_ci95(&a));
        m90.push(mean_ci95(&b));
        let _ = writeln!(
            m,
            "| {n} | {} | {} | {} |",
            pm(*m20.last().unwrap()),
            pm(*m90.last().unwrap()),
            pm(d)
        );
        diffs.push(d);
    }
    let cross = (0..ns.len()).find(|&k| diffs[k..].iter().all(|d| d.0 > 0.0));
    let (s20, s90) = (saturation(&ns, &m20), saturation(&ns, &m90));
    let last = *diffs.last().unwrap();
    let show = |n: Option<u64>| n.map_or("not within the grid".to_string(), |n| format!("N = {n}"));
    let _ = writeln!(
        m,
        "\nCrossover (from where θ = 20° stays stronger in the mean): {}. Saturation (the first N from which every later mean lies within the largest N's interval): θ = 20° {}, θ = 90° {}. At the largest N, ⟨ln F_s20⟩ − ⟨ln F_s90⟩ = {} (experiments: ≈ 2).",
        cross.map_or("none".to_string(), |k| format!("N = {}", ns[k])),
        show(s20),
        show(s90),
        pm(last)
    );
    let first = diffs[0];
    let verdict = if below(first) && above(last) {
        Verdict::Reproduced
    } else if first.0 < 0.0 && last.0 > 0.0 {
        Verdict::Partly
    } else {
        Verdict::Not
    };
    let reason = match verdict {
        Verdict::Reproduced => {
            "θ = 20° is weaker at N = 0 and stronger at the largest N, both resolved".to_string()
        }
        Verdict::Partly => {
            "the signs cross as in the paper, but not both ends are resolved by the seeds".into()
        }
        _ => format!(
            "the difference does not change sign from N = 0 ({}) to the largest N ({})",
            pm(first),
            pm(last)
        ),
    };
    Claim {
        number: 2,
        title: TITLE,
        paper: PAPER,
        measured: m,
        verdict,
        reason,
    }
}

/// Claim 3: log-normal is the best of the four fits at N = 0 and at the largest N, θ = 90°.
pub fn lognormal_best(run: &RunData) -> Claim {
    const TITLE: &str = "Log-normal fits the strengths best";
    const PAPER: &str = "Fig. 7: for θ = 90° bundles at N = 0 and N = 5,000, the log-normal distribution gives the best R² of Weibull, normal, log-normal and exponential fits to the CDF of the peak forces (pooled over the three realisations).";
    let ns = run.cycles_of(90.0);
    let ends: Vec<u64> = match (ns.first(), ns.last()) {
        (Some(&0), Some(&l)) if l > 0 => vec![0, l],
        _ => return pending(3, TITLE, PAPER, "θ = 90° pulls at N = 0 and a vibrated N"),
    };
    let mut m = String::from(
        "| N | peaks | Weibull R² | normal R² | log-normal R² | exponential R² | best |\n|---|---|---|---|---|---|---|\n",
    );
    let mut best_is_lognormal = Vec::new();
    for &n in &ends {
        // The paper pools three realisations: one seed's peaks are one bundle's, not the law.
        if run.pulls_at(90.0, n).len() < 2 {
            return pending(
                3,
                TITLE,
                PAPER,
                &format!(
                    "θ = 90° pulls of at least 2 seeds at N = 0 and at N = {}",
                    ends[1]
                ),
            );
        }
        let pooled = run.pooled_strengths(90.0, n);
        if pooled.len() < 3 {
            return pending(3, TITLE, PAPER, "at least 3 peaks at each end");
        }
        let fits = super::fits::fit_all(&pooled);
        let r2 = |law: super::fits::Law| {
            fits.iter()
                .find(|f| f.law == law)
                .map_or(f64::NAN, |f| f.r_squared)
        };
        use super::fits::Law::*;
        let _ = writeln!(
            m,
            "| {n} | {} | {:.4} | {:.4} | {:.4} | {:.4} | {} |",
            pooled.len(),
            r2(Weibull),
            r2(Normal),
            r2(LogNormal),
            r2(Exponential),
            fits[0].law.name()
        );
        best_is_lognormal.push(fits[0].law == LogNormal);
    }
    let k = best_is_lognormal.iter().filter(|b| **b).count();
    let verdict = match k {
        2 => Verdict::Reproduced,
        1 => Verdict::Partly,
        _ => Verdict::Not,
    };
    Claim {
        number: 3,
        title: TITLE,
        paper: PAPER,
        measured: m,
        verdict,
        reason: format!(
            "log-normal is the best fit at {k} of the 2 ends (N = 0 and N = {}, the largest N pulled so far)",
            ends[1]
        ),
    }
}

/// ⟨T⟩ at rest per N: table rows and, per angle, the per-N (mean, half-width) of net `k`.
fn t_table(run: &RunData, ns: &[u64]) -> (String, [Vec<(f64, f64)>; 4]) {
    let mut m = String::from(
        "| N | ⟨T⟩ 20°, half-U | ⟨T⟩ 90°, half-U | ⟨T⟩ 20°, per-leg | ⟨T⟩ 90°, per-leg |\n|---|---|---|---|---|\n",
    );
    let mut cols: [Vec<(f64, f64)>; 4] = Default::default();
    for &n in ns {
        let cells = [(20.0, 0), (90.0, 0), (20.0, 1), (90.0, 1)]
            .map(|(th, k)| mean_ci95(&values(&t_rest(run, th, n, k))));
        for (c, v) in cols.iter_mut().zip(cells) {
            c.push(v);
        }
        let _ = writeln!(
            m,
            "| {n} | {} | {} | {} | {} |",
            pm(cells[0]),
            pm(cells[1]),
            pm(cells[2]),
            pm(cells[3])
        );
    }
    (m, cols)
}

/// The interval (N_a, N_b) of consecutive N over which ⟨T⟩ rises fastest per decade of 1 + N.
fn steepest(ns: &[u64], t: &[(f64, f64)]) -> Option<(u64, u64)> {
    let lg = |n: u64| ((1 + n) as f64).log10();
    (1..ns.len())
        .filter(|&k| t[k].0.is_finite() && t[k - 1].0.is_finite())
        .max_by(|&a, &b| {
            let s = |k: usize| (t[k].0 - t[k - 1].0) / (lg(ns[k]) - lg(ns[k - 1]));
            s(a).total_cmp(&s(b))
        })
        .map(|k| (ns[k - 1], ns[k]))
}

/// Claim 4: ⟨T⟩ rises with N, most sensitive for N ~ 100–1,000; T20 < T90 throughout.
pub fn entanglement_vs_cycles(run: &RunData) -> Claim {
    const TITLE: &str = "⟨T⟩ rises with N, fastest for N ~ 100–1,000; θ = 20° below θ = 90°";
    const PAPER: &str = "Fig. 10c: the average entanglement ⟨T⟩ increases with the applied cycles, the system being most sensitive in the N = 100 to 1,000 range; θ = 20° bundles are consistently below θ = 90°.";
    let ns = rest_cycles(run);
    if ns.len() < 3 || ns[0] != 0 || ns.last() < Some(&MIN_LARGEST_CYCLES) {
        return pending(
            4,
            TITLE,
            PAPER,
            "u/L = 0 snapshots of at least 2 seeds of each angle at N = 0 and at two vibrated N, up to N ≥ 1,000 (the range the paper finds most sensitive ends there)",
        );
    }
    let (mut m, cols) = t_table(run, &ns);
    m.insert_str(0, "⟨T⟩ at rest: the bed after N cycles, let settle, rods in, side walls just removed (the pull's u/L = 0 snapshot), both net definitions, mean ± 95 % over seeds.\n\n");
    let last = *ns.last().unwrap();
    let mut rises = Vec::new();
    for (th, name) in [(20.0, "20°"), (90.0, "90°")] {
        let (a, b) = paired(&t_rest(run, th, last, 0), &t_rest(run, th, 0, 0));
        let d = paired_difference_ci95(&a, &b);
        let steep = steepest(&ns, &cols[if th == 20.0 { 0 } else { 1 }]);
        let in_range = steep.is_some_and(|(a, b)| a >= 100 && b <= 1000);
        let _ = writeln!(
            m,
            "\nθ = {name}: ⟨T⟩(N = {last}) − ⟨T⟩(0) = {} (half-U, paired by seed); steepest rise per decade of 1 + N between N = {}.",
            pm(d),
            steep.map_or("–".into(), |(a, b)| format!("{a} and {b}"))
        );
        rises.push((above(d), in_range));
    }
    let below_everywhere =
        (0..ns.len()).all(|k| cols[0][k].0 < cols[1][k].0 && cols[2][k].0 < cols[3][k].0);
    let _ = writeln!(
        m,
        "\nT20 < T90 at every N, both nets: {}.",
        if below_everywhere { "yes" } else { "no" }
    );
    let all_rise = rises.iter().all(|r| r.0);
    let verdict = if all_rise && rises.iter().all(|r| r.1) && below_everywhere {
        Verdict::Reproduced
    } else if rises.iter().any(|r| r.0) {
        Verdict::Partly
    } else {
        Verdict::Not
    };
    let reason = format!(
        "rise resolved for {} of 2 angles; steepest between 100 and 1,000 for {} of 2; T20 < T90 throughout: {}",
        rises.iter().filter(|r| r.0).count(),
        rises.iter().filter(|r| r.1).count(),
        below_everywhere
    );
    Claim {
        number: 4,
        title: TITLE,
        paper: PAPER,
        measured: m,
        verdict,
        reason,
    }
}

/// The largest N needed before claims 4 and 5 are judged: claim 4's sensitive range ends at
/// 1,000 cycles, claim 5's growth is the paper's at 5,000, and by its claim 2 ⟨T⟩ saturates
/// from N ~ 300, so a growth over fewer cycles would be judged early.
const MIN_LARGEST_CYCLES: u64 = 1000;

/// Claim 5: at the largest N, ⟨T⟩ grew ×6 (θ = 20°) and ×2.6 (θ = 90°) over N = 0.
pub fn entanglement_growth(run: &RunData) -> Claim {
    const TITLE: &str = "Growth of ⟨T⟩ from N = 0 to the largest N: ×6 (20°), ×2.6 (90°)";
    const PAPER: &str = "Applying N = 5,000 cycles increases the average entanglement by a factor of 6 for θ = 20° bundles and ~2.6 for θ = 90° bundles.";
    let ns = rest_cycles(run);
    let Some(&last) = ns
        .last()
        .filter(|&&l| ns[0] == 0 && l >= MIN_LARGEST_CYCLES)
    else {
        return pending(
            5,
            TITLE,
            PAPER,
            "u/L = 0 snapshots of at least 2 seeds of each angle at N = 0 and at N ≥ 1,000 (the paper's growth is at 5,000 cycles, its ⟨T⟩ saturated from ~300)",
        );
    };
    let mut m = format!(
        "| θ | net | ⟨T⟩(0) | ⟨T⟩(N = {last}) | ratio of means | paper |\n|---|---|---|---|---|---|\n"
    );
    let mut ratio = [[f64::NAN; 2]; 2];
    for (i, (th, paper)) in [(20.0, 6.0), (90.0, 2.6)].into_iter().enumerate() {
        for (k, net) in ["half-U", "per-leg"].into_iter().enumerate() {
            let (a, b) = (
                mean_ci95(&values(&t_rest(run, th, 0, k))),
                mean_ci95(&values(&t_rest(run, th, last, k))),
            );
            ratio[i][k] = b.0 / a.0;
            let _ = writeln!(
                m,
                "| {th}° | {net} | {} | {} | ×{:.2} | ×{paper} |",
                pm(a),
                pm(b),
                ratio[i][k]
            );
        }
    }
    if ratio.iter().flatten().any(|r| !r.is_finite()) {
        return pending(5, TITLE, PAPER, "⟨T⟩ at rest of both angles at both ends");
    }
    let near = |r: f64, p: f64| r / p > 1.0 / 1.5 && r / p < 1.5;
    let numbers = near(ratio[0][0], 6.0) && near(ratio[1][0], 2.6);
    let order = ratio[0][0] > ratio[1][0] && ratio[1][0] > 1.0;
    let verdict = if numbers && order {
        Verdict::Reproduced
    } else if order {
        Verdict::Partly
    } else {
        Verdict::Not
    };
    let reason = format!(
        "half-U ratios ×{:.2} (20°) and ×{:.2} (90°): θ = 20° the more sensitive: {order}; both within a factor 1.5 of the paper's: {numbers} (per-leg: ×{:.2}, ×{:.2})",
        ratio[0][0], ratio[1][0], ratio[0][1], ratio[1][1]
    );
    Claim {
        number: 5,
        title: TITLE,
        paper: PAPER,
        measured: m,
        verdict,
        reason,
    }
}
