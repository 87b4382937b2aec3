//! Claims 6–9 of the reproduction report (⟨T⟩ during the pull, rates, force chains, unconfined
//! vibration); the first five and the shared rules are in `claims.rs`.

use super::claims::{
    Claim, Verdict, above, below, common_cycles, finite, paired, pending, pm, short_of_paper,
    vibrated_end,
};
use super::reproduction::RunData;
use crate::model_study::{difference_ci95, mean_ci95, paired_difference_ci95};
use std::fmt::Write as _;

/// Per-seed (formed, lost) per staple per cycle of angle θ over the vibration record's window
/// between the last two kept N.
fn vibration_rates(run: &RunData, theta: f64) -> (Vec<f64>, Vec<f64>, (u64, u64)) {
    let (mut f, mut l, mut window) = (Vec::new(), Vec::new(), (0, 0));
    for v in run.vibrations.iter().filter(|v| v.theta == theta) {
        let [.., a, b] = v.kept[..] else { continue };
        let r = v.track.rates_over(a as f64, b as f64);
        if r.formed.is_finite() {
            f.push(r.formed);
            l.push(r.lost);
            window = (a, b);
        }
    }
    (f, l, window)
}

/// Claim 7: at steady state entanglement and disentanglement balance and stay active; θ = 90°
/// slightly more active; during the pull θ = 20° rates are higher late in the pull.
pub fn rates(run: &RunData) -> Claim {
    const TITLE: &str = "At steady state entanglement and disentanglement balance, both active";
    const PAPER: &str = "Fig. 11a: the net rate falls to zero at steady state (from about 3,000 cycles) as the balance of entanglement and disentanglement rates that both remain significant; slightly higher activity in θ = 90° bundles. Fig. 11b (N = 5,000, during the pull): both rates remain high at steady state, and are much higher for θ = 20° for u/L ~ 1 to 2.5.";
    let ns = common_cycles(run);
    let has = |th: f64| {
        run.vibrations
            .iter()
            .any(|v| v.theta == th && v.kept.len() >= 2)
    };
    if !(has(20.0) && has(90.0)) {
        return pending(7, TITLE, PAPER, "vibration records of both angles");
    }
    let mut m = String::from(
        "Vibration: rates per staple per cycle over the window between the last two kept N (half-U nets, every cycle).\n\n| θ | window | formed | lost | net (formed − lost) |\n|---|---|---|---|---|\n",
    );
    let mut ok = Vec::new();
    let mut activity = Vec::new();
    for th in [20.0, 90.0] {
        let (f, l, (a, b)) = vibration_rates(run, th);
        let net = paired_difference_ci95(&f, &l);
        let fm = mean_ci95(&f);
        let _ = writeln!(
            m,
            "| {th}° | N = {a}–{b} | {} | {} | {} |",
            pm(fm),
            pm(mean_ci95(&l)),
            pm(net)
        );
        let balanced = net.0.is_finite() && (net.0.abs() <= net.1 || net.0.abs() < 0.1 * fm.0);
        ok.push(balanced && above(fm));
        activity.push(
            f.iter()
                .zip(&l)
                .map(|(x, y)| 0.5 * (x + y))
                .collect::<Vec<f64>>(),
        );
    }
    let more90 = difference_ci95(&activity[1], &activity[0]);
    let _ = writeln!(
        m,
        "\nActivity ½(formed + lost) per cycle, θ = 90° − θ = 20°: {} (Welch; the paper: slightly above 0).",
        pm(more90)
    );
    // The pull's part needs a vibrated N with at least 2 seeds of each angle.
    let late20 = match ns.last() {
        Some(&last) if last > 0 => {
            let pull_activity = |th: f64| -> Vec<f64> {
                finite(
                    run.pulls_at(th, last)
                        .iter()
                        .map(|p| {
                            let r = p.track.rates_over(0.5 * p.reach(), p.reach());
                            0.5 * (r.formed + r.lost)
                        })
                        .collect(),
                )
            };
            let (p20, p90) = (pull_activity(20.0), pull_activity(90.0));
            let pull_diff = difference_ci95(&p20, &p90);
            let reach = run
                .pulls
                .iter()
                .map(|p| p.reach())
                .fold(f64::INFINITY, f64::min);
            let _ = writeln!(
                m,
                "\nDuring the pull from N = {last}, over the second half of the pull (u/L {:.2}–{:.2}; the paper's u/L ~ 1–2.5 of a pull to 3), ½(formed + lost) per unit u/L: θ = 20° {}, θ = 90° {}, difference {} (the paper: θ = 20° much higher).",
                0.5 * reach,
                reach,
                pm(mean_ci95(&p20)),
                pm(mean_ci95(&p90)),
                pm(pull_diff)
            );
            Some(pull_diff.0 > 0.0)
        }
        _ => None,
    };
    let k = ok.iter().filter(|b| **b).count();
    let verdict = if k == 2 && more90.0 > 0.0 && late20 == Some(true) {
        Verdict::Reproduced
    } else if k > 0 {
        Verdict::Partly
    } else {
        Verdict::Not
    };
    let reason = format!(
        "balanced (net within its interval of 0, or under 10 % of the formed rate) and active (formed rate resolved above 0) for {k} of 2 angles; θ = 90° more active in vibration: {}; θ = 20° more active late in the pull: {}",
        more90.0 > 0.0,
        late20.map_or(
            "pending (needs pulls of at least 2 seeds of both angles at a vibrated N)".to_string(),
            |b| b.to_string()
        )
    );
    Claim {
        number: 7,
        title: TITLE,
        paper: PAPER,
        measured: m,
        verdict,
        reason,
    }
}

/// Per-seed force-chain fraction at the largest force of angle θ after N cycles, by seed.
fn chain_fraction(run: &RunData, theta: f64, n: u64) -> Vec<(u64, f64)> {
    run.pulls_at(theta, n)
        .iter()
        .filter(|p| p.chain_fraction.is_finite())
        .map(|p| (p.seed, p.chain_fraction))
        .collect()
}

/// Per-seed neck [load ratio, depth] of angle θ after N cycles, means over the pull's
/// snapshots that have a neck, by seed.
fn neck(run: &RunData, theta: f64, n: u64, k: usize) -> Vec<(u64, f64)> {
    run.pulls_at(theta, n)
        .iter()
        .filter_map(|p| {
            let v = finite(p.neck.iter().map(|x| x.1[k]).collect());
            (!v.is_empty()).then(|| (p.seed, v.iter().sum::<f64>() / v.len() as f64))
        })
        .collect()
}

/// Claim 8: force chains more homogeneous for θ = 90° at N = 0, denser after vibration; the
/// θ = 20° neck carries more load.
pub fn force_chains(run: &RunData) -> Claim {
    const TITLE: &str = "Force chains: more homogeneous for θ = 90° at N = 0, denser after vibration, the θ = 20° neck carries more";
    const PAPER: &str = "Fig. 9: without vibration the tensile forces of θ = 90° bundles are distributed more homogeneously than in θ = 20° bundles (shorter chains, earlier localisation); after 5,000 cycles the networks of force chains are denser, and in θ = 20° bundles the staples of the neck carry more force than the rest, so the neck is stable and propagates.";
    let Some(last) = vibrated_end(run) else {
        return pending(
            8,
            TITLE,
            PAPER,
            "pulls of at least 2 seeds of both angles at N = 0 and at a vibrated N",
        );
    };
    let vals = |v: &[(u64, f64)]| v.iter().map(|x| x.1).collect::<Vec<f64>>();
    let mut m = String::from(
        "Fraction of the staples in the force chain that carries 75 % of the summed backbone tension, at the pull's largest force.\n\n| θ | N = 0 | N = ",
    );
    let _ = writeln!(m, "{last} | vibrated − N = 0 (paired) |\n|---|---|---|---|");
    let mut denser = Vec::new();
    for th in [20.0, 90.0] {
        let (a, b) = (chain_fraction(run, th, last), chain_fraction(run, th, 0));
        let (x, y) = paired(&a, &b);
        let d = paired_difference_ci95(&x, &y);
        let _ = writeln!(
            m,
            "| {th}° | {} | {} | {} |",
            pm(mean_ci95(&vals(&b))),
            pm(mean_ci95(&vals(&a))),
            pm(d)
        );
        denser.push(d.0 > 0.0);
    }
    let homog = difference_ci95(
        &vals(&chain_fraction(run, 90.0, 0)),
        &vals(&chain_fraction(run, 20.0, 0)),
    );
    let _ = writeln!(
        m,
        "\nAt N = 0, θ = 90° − θ = 20°: {} (Welch; a larger fraction is a more homogeneous load).",
        pm(homog)
    );
    let _ = writeln!(
        m,
        "\nThe neck (`src/analysis/neck.rs`): of {} planes across the middle {:.0} % of the gap between the rod sets, the one the fewest staples cross, at each pull snapshot after the rods moved. Load ratio: mean backbone tension of the staples crossing it over that of all the others (1: no extra load); depth: its count over the median plane's (1: no neck). Means over the snapshots, then over seeds.\n\n| θ | N | neck load ratio | neck depth |\n|---|---|---|---|",
        super::neck::NECK_PLANES,
        100.0 * (1.0 - 2.0 * super::neck::NECK_MARGIN)
    );
    for th in [20.0, 90.0] {
        for n in [0, last] {
            let _ = writeln!(
                m,
                "| {th}° | {n} | {} | {} |",
                pm(mean_ci95(&vals(&neck(run, th, n, 0)))),
                pm(mean_ci95(&vals(&neck(run, th, n, 1))))
            );
        }
    }
    let neck20 = mean_ci95(&vals(&neck(run, 20.0, last, 0)));
    let neck90 = mean_ci95(&vals(&neck(run, 90.0, last, 0)));
    let neck_loaded = above((neck20.0 - 1.0, neck20.1)) && neck20.0 > neck90.0;
    let parts = [homog.0 > 0.0, denser[0] && denser[1], neck_loaded];
    let k = parts.iter().filter(|b| **b).count();
    let verdict = match k {
        3 => Verdict::Reproduced,
        0 => Verdict::Not,
        _ => Verdict::Partly,
    };
    let reason = format!(
        "θ = 90° more homogeneous at N = 0: {}; denser after vibration for both angles: {} (means); θ = 20° neck load ratio at N = {last} resolved above 1 and above θ = 90°'s: {}{}",
        parts[0],
        parts[1],
        parts[2],
        short_of_paper(last)
    );
    Claim {
        number: 8,
        title: TITLE,
        paper: PAPER,
        measured: m,
        verdict,
        reason,
    }
}

/// Claim 9: without side walls, vibration disentangles: ⟨T⟩ falls and the bundle spreads.
pub fn unconfined(run: &RunData) -> Claim {
    const TITLE: &str = "Without side walls, vibration disentangles";
    const PAPER: &str = "Fig. 12 (experiments, 1,000 θ = 90° staples vibrated 36,000 cycles, then on a plate without walls at 20 Hz and 2 mm): the staples at the sides separate, and the bundle melts into a thin layer on the floor: disentanglement outpaces entanglement.";
    let chains: Vec<_> = run
        .unconfined
        .iter()
        .filter(|u| u.points.len() >= 2)
        .collect();
    if chains.is_empty() {
        return pending(
            9,
            TITLE,
            PAPER,
            "an unconfined vibration ([unconfined] in the pipeline) with at least two kept states",
        );
    }
    let mut m = String::from(
        "| θ | seed | from N | unconfined cycles | ⟨T⟩ half-U | ⟨T⟩ per-leg | footprint (mm²) | spread radius (mm) |\n|---|---|---|---|---|---|---|---|\n",
    );
    let (mut dt, mut dt_leg, mut grow) = (Vec::new(), Vec::new(), Vec::new());
    for u in &chains {
        for p in &u.points {
            let _ = writeln!(
                m,
                "| {}° | {} | {} | {} | {:.3} | {:.3} | {:.0} | {:.2} |",
                u.theta,
                u.seed,
                u.from_cycles,
                p.cycles,
                p.t[0],
                p.t[1],
                p.footprint_m2 * 1e6,
                p.spread_m * 1e3
            );
        }
        let (a, b) = (u.points[0], *u.points.last().unwrap());
        dt.push(b.t[0] - a.t[0]);
        dt_leg.push(b.t[1] - a.t[1]);
        grow.push(b.footprint_m2 / a.footprint_m2 - 1.0);
    }
    let (t, tl, g) = (mean_ci95(&dt), mean_ci95(&dt_leg), mean_ci95(&grow));
    let _ = writeln!(
        m,
        "\nFrom the bed just freed to the last kept state, over {} chains: ⟨T⟩ change {} (half-U), {} (per-leg); footprint growth {} (fraction).",
        chains.len(),
        pm(t),
        pm(tl),
        pm(g)
    );
    let verdict = if below(t) && above(g) {
        Verdict::Reproduced
    } else if t.0 < 0.0 && g.0 > 0.0 {
        Verdict::Partly
    } else {
        Verdict::Not
    };
    let reason = format!(
        "⟨T⟩ falls: {} (resolved: {}); the bundle spreads: {} (resolved: {})",
        t.0 < 0.0,
        below(t),
        g.0 > 0.0,
        above(g)
    );
    Claim {
        number: 9,
        title: TITLE,
        paper: PAPER,
        measured: m,
        verdict,
        reason,
    }
}

/// Fraction of rises between consecutive means of ⟨T⟩ over windows of `width` u/L of the
/// pull's record (pooled over the pulls given), and the paired rise from the first to the last
/// snapshot.
fn pull_rise(pulls: &[&super::reproduction::PullData], width: f64) -> (f64, (f64, f64)) {
    let (mut ups, mut steps) = (0usize, 0usize);
    for p in pulls {
        let windows = (p.reach() / width).floor() as usize;
        let mean = |w: usize| p.mean_tracked_t_between(w as f64 * width, (w + 1) as f64 * width);
        for w in 1..windows {
            steps += 1;
            ups += (mean(w) > mean(w - 1)) as usize;
        }
    }
    let (a, b): (Vec<f64>, Vec<f64>) = pulls
        .iter()
        .filter_map(|p| Some((p.snapshots.last()?.1[0], p.t_at(0.0)?[0])))
        .unzip();
    (
        ups as f64 / steps.max(1) as f64,
        paired_difference_ci95(&a, &b),
    )
}

/// Claim 6: during the pull, ⟨T⟩ of non-vibrated bundles rises monotonically; vibrated bundles
/// converge to ~2.7 per staple for both θ.
pub fn entanglement_during_pull(run: &RunData) -> Claim {
    const TITLE: &str = "During the pull ⟨T⟩ rises (N = 0) or converges to ~2.7 (vibrated)";
    const PAPER: &str = "Fig. 10d: for non-vibrated bundles ⟨T⟩ starts low and increases monotonically with deformation; for N = 5,000 the trend is non-monotonic but ⟨T⟩ converges to about 2.7 entanglements per staple for both θ = 20° and θ = 90°.";
    let Some(last) = vibrated_end(run) else {
        return pending(
            6,
            TITLE,
            PAPER,
            "pulls of at least 2 seeds of both angles at N = 0 and at a vibrated N",
        );
    };
    let mut m = String::from(
        "| θ | N = 0: rising 0.2 u/L windows | N = 0: ⟨T⟩ end − start (paired) | vibrated: ⟨T⟩ at the end, half-U | per-leg |\n|---|---|---|---|---|\n",
    );
    let mut rise_ok = Vec::new();
    let mut ends = Vec::new();
    for th in [20.0, 90.0] {
        let (frac, d) = pull_rise(&run.pulls_at(th, 0), 0.2);
        let end = |k: usize| {
            finite(
                run.pulls_at(th, last)
                    .iter()
                    .filter_map(|p| Some(p.snapshots.last()?.1[k]))
                    .collect(),
            )
        };
        let _ = writeln!(
            m,
            "| {th}° | {:.0} % | {} | {} | {} |",
            100.0 * frac,
            pm(d),
            pm(mean_ci95(&end(0))),
            pm(mean_ci95(&end(1)))
        );
        rise_ok.push(above(d) && frac >= 0.75);
        ends.push(end(0));
    }
    let reach = run
        .pulls
        .iter()
        .map(|p| p.reach())
        .fold(f64::INFINITY, f64::min);
    let conv = difference_ci95(&ends[0], &ends[1]);
    let _ = writeln!(
        m,
        "\nVibrated (N = {last}) at the end of the pull (u/L = {reach:.2}): θ = 20° − θ = 90° = {} (Welch; the paper: both ≈ 2.7).",
        pm(conv)
    );
    let converge = conv.1.is_finite() && conv.0.abs() <= conv.1;
    let k = rise_ok.iter().filter(|r| **r).count();
    let verdict = if k == 2 && converge {
        Verdict::Reproduced
    } else if k > 0 || converge {
        Verdict::Partly
    } else {
        Verdict::Not
    };
    let reason = format!(
        "N = 0 rises (resolved, and in at least 75 % of consecutive 0.2 u/L windows) for {k} of 2 angles; vibrated bundles end at a common ⟨T⟩ (interval of the difference includes 0): {converge}{}",
        short_of_paper(last)
    );
    Claim {
        number: 6,
        title: TITLE,
        paper: PAPER,
        measured: m,
        verdict,
        reason,
    }
}
