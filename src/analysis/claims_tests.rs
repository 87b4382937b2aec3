//! The claims' rules on made-up runs: data shaped as the paper describes is judged reproduced,
//! the same data with the effect reversed is judged not, and missing data is pending.

use super::claims::{self, Verdict};
use super::claims_more;
use super::reproduction::{PullData, RunData, UnconfinedData, UnconfinedPoint, VibrationData};
use super::tracking::EntanglementTrack;

const NS: [u64; 5] = [0, 10, 100, 300, 1000];

/// A pull whose strengths have ⟨ln F⟩ = `ln_f` exactly, ⟨T⟩ at rest `t0`, and a tracked ⟨T⟩
/// rising linearly by `rise` over u/L 0–1.
fn pull(theta: f64, seed: u64, cycles: u64, ln_f: f64, t0: f64, rise: f64) -> PullData {
    let f = ln_f.exp();
    let at: Vec<f64> = (0..=20).map(|k| k as f64 * 0.05).collect();
    let mean_t: Vec<f64> = at.iter().map(|u| t0 + rise * u).collect();
    let n = at.len();
    PullData {
        theta,
        seed,
        cycles,
        strengths: vec![f * 0.1f64.exp(), f * (-0.1f64).exp()],
        strength_at: vec![0.2, 0.6],
        el2: 1.0,
        ratio: at.clone(),
        force: vec![f; n],
        track: EntanglementTrack {
            interval: 0.05,
            at,
            mean_t,
            formed: vec![0.5; n],
            lost: vec![0.5; n],
            last: Vec::new(),
        },
        snapshots: vec![(0.0, [t0, t0 + 0.1]), (1.0, [t0 + rise, t0 + rise + 0.1])],
        neck: Vec::new(),
        chain_fraction: 0.3,
        max_force: f,
        speed: 0.0035,
    }
}

/// A run of both angles, 3 seeds, the N above: strength and ⟨T⟩ as functions of (θ, N),
/// with a small seed-to-seed scatter.
fn run(strength: impl Fn(f64, u64) -> f64, t: impl Fn(f64, u64) -> f64) -> RunData {
    let mut r = RunData::default();
    for theta in [20.0, 90.0] {
        for seed in 1..=3 {
            let jitter = 0.02 * seed as f64;
            for n in NS {
                r.pulls.push(pull(
                    theta,
                    seed,
                    n,
                    strength(theta, n) + jitter,
                    t(theta, n) + jitter,
                    0.5,
                ));
            }
        }
    }
    r.rests = super::reproduction_rest::with_pull_rests(Vec::new(), &r.pulls);
    r
}

/// Paper-shaped: θ = 90° stronger and more entangled at N = 0, θ = 20° overtakes by N = 100;
/// ⟨T⟩ rises fastest between 100 and 1,000, θ = 20° below θ = 90° throughout.
fn paper_like() -> RunData {
    run(
        |th, n| {
            let lg = ((1 + n) as f64).log10();
            if th == 90.0 {
                -5.0 + 0.3 * lg
            } else {
                -6.0 + 1.0 * lg
            }
        },
        |th, n| {
            let base = if th == 90.0 { 2.0 } else { 0.5 };
            let gain = if th == 90.0 { 3.2 } else { 2.5 };
            // A step between N = 100 and 1,000.
            base * if n >= 1000 {
                gain
            } else if n >= 300 {
                1.0 + 0.6 * (gain - 1.0)
            } else {
                1.0 + 0.02 * n as f64 / 100.0
            }
        },
    )
}

#[test]
fn paper_shaped_data_is_judged_reproduced() {
    let r = paper_like();
    assert_eq!(claims::strength_at_rest(&r).verdict, Verdict::Reproduced);
    assert_eq!(claims::crossover(&r).verdict, Verdict::Reproduced);
    let c4 = claims::entanglement_vs_cycles(&r);
    assert_eq!(c4.verdict, Verdict::Reproduced, "{}", c4.reason);
    // Growth ×2.5 (20°) against ×3.2 (90°): θ = 20° is not the more sensitive here.
    assert_eq!(claims::entanglement_growth(&r).verdict, Verdict::Not);
}

#[test]
fn entanglement_at_rest_is_judged_without_the_vibrated_pulls() {
    // Only the N = 0 pulls finished; the vibrated beds' rest snapshots are all there is of them.
    let mut r = paper_like();
    r.pulls.retain(|p| p.cycles == 0);
    assert_eq!(claims::strength_at_rest(&r).verdict, Verdict::Reproduced);
    assert_eq!(claims::crossover(&r).verdict, Verdict::Pending);
    let c4 = claims::entanglement_vs_cycles(&r);
    assert_eq!(c4.verdict, Verdict::Reproduced, "{}", c4.reason);
    assert_eq!(claims::entanglement_growth(&r).verdict, Verdict::Not);
    // Up to N = 300 only, neither is judged (the sensitive range ends at 1,000 cycles, the
    // growth is the paper's at 5,000).
    let mut early = r.clone();
    early.rests.retain(|x| x.cycles <= 300);
    assert_eq!(
        claims::entanglement_vs_cycles(&early).verdict,
        Verdict::Pending
    );
    assert_eq!(
        claims::entanglement_growth(&early).verdict,
        Verdict::Pending
    );
    // One seed of θ = 90° beyond N = 300 leaves no interval there: not judged either.
    let mut one = r.clone();
    one.rests
        .retain(|x| x.cycles <= 300 || x.theta == 20.0 || x.seed == 1);
    assert_eq!(
        claims::entanglement_vs_cycles(&one).verdict,
        Verdict::Pending
    );
    assert_eq!(claims::entanglement_growth(&one).verdict, Verdict::Pending);
    // Without the rests of one angle beyond N = 0, neither is judged.
    r.rests.retain(|x| x.theta == 90.0 || x.cycles == 0);
    assert_eq!(claims::entanglement_vs_cycles(&r).verdict, Verdict::Pending);
    assert_eq!(claims::entanglement_growth(&r).verdict, Verdict::Pending);
}

#[test]
fn reversed_data_is_judged_not_reproduced() {
    // The angles swapped: θ = 20° stronger at N = 0 and weaker later.
    let r = run(
        |th, n| {
            let lg = ((1 + n) as f64).log10();
            if th == 20.0 {
                -5.0 + 0.3 * lg
            } else {
                -6.0 + 1.0 * lg
            }
        },
        |th, _| if th == 20.0 { 2.0 } else { 1.0 },
    );
    assert_eq!(claims::strength_at_rest(&r).verdict, Verdict::Not);
    assert_eq!(claims::crossover(&r).verdict, Verdict::Not);
    assert_eq!(claims::entanglement_vs_cycles(&r).verdict, Verdict::Not);
}

#[test]
fn missing_runs_are_pending_not_guessed() {
    let empty = RunData::default();
    for c in [
        claims::strength_at_rest(&empty),
        claims::crossover(&empty),
        claims::lognormal_best(&empty),
        claims::entanglement_vs_cycles(&empty),
        claims::entanglement_growth(&empty),
        claims_more::entanglement_during_pull(&empty),
        claims_more::rates(&empty),
        claims_more::force_chains(&empty),
        claims_more::unconfined(&empty),
    ] {
        assert_eq!(c.verdict, Verdict::Pending, "claim {}", c.number);
    }
}

#[test]
fn growth_matching_the_paper_and_a_rising_pull_are_reproduced() {
    let r = run(
        |_, _| -5.0,
        |th, n| {
            let gain = if th == 20.0 { 6.0 } else { 2.6 };
            if n == 1000 { gain } else { 1.0 }
        },
    );
    let c5 = claims::entanglement_growth(&r);
    assert_eq!(c5.verdict, Verdict::Reproduced, "{}", c5.reason);
    // Every pull rises by 0.5 over u/L 0–1 (N = 0 rises; the vibrated ones end apart: 6.5
    // against 3.1), so the pull claim holds only in part.
    let c6 = claims_more::entanglement_during_pull(&r);
    assert_eq!(c6.verdict, Verdict::Partly, "{}", c6.reason);
    // Judged at N = 1,000, short of the paper's 5,000: the reason says so.
    assert!(c6.reason.ends_with("judged at N = 1000, the largest N pulled so far (the paper's: 5,000), so larger N may change it"), "{}", c6.reason);
    let c8 = claims_more::force_chains(&r);
    assert!(c8.reason.contains("judged at N = 1000"), "{}", c8.reason);
    assert_eq!(claims::short_of_paper(5000), "");
}

#[test]
fn steady_rates_balance_and_an_unconfined_bundle_that_spreads_disentangles() {
    let mut r = paper_like();
    for theta in [20.0, 90.0] {
        for seed in 1..=3u64 {
            let mut track = EntanglementTrack::every(1.0);
            for k in 0..=1000 {
                track.at.push(k as f64);
                track.mean_t.push(3.0);
                let a = if theta == 90.0 { 0.06 } else { 0.05 } + 0.001 * seed as f64;
                track.formed.push(if k == 0 { f64::NAN } else { a });
                track.lost.push(if k == 0 { f64::NAN } else { a });
            }
            r.vibrations.push(VibrationData {
                theta,
                seed,
                kept: NS.to_vec(),
                track,
            });
        }
    }
    let c7 = claims_more::rates(&r);
    // Balanced and active for both, θ = 90° more active; the pulls' rates are equal (0.5 per
    // 0.05 u/L for both angles), so θ = 20° is not more active late in the pull.
    assert_eq!(c7.verdict, Verdict::Partly, "{}", c7.reason);
    assert!(
        c7.reason.ends_with("late in the pull: false"),
        "{}",
        c7.reason
    );
    // With one seed of θ = 20° at every vibrated N, no pull decides anything: the claims on
    // vibrated pulls wait, and claim 7 is judged on its vibration records alone.
    let mut one = r.clone();
    one.pulls
        .retain(|p| p.cycles == 0 || p.theta == 90.0 || p.seed == 1);
    for c in [
        claims::crossover(&one),
        claims_more::entanglement_during_pull(&one),
        claims_more::force_chains(&one),
    ] {
        assert_eq!(
            c.verdict,
            Verdict::Pending,
            "claim {}: {}",
            c.number,
            c.reason
        );
        assert!(c.reason.contains("at least 2 seeds"), "{}", c.reason);
    }
    let c7 = claims_more::rates(&one);
    assert_eq!(c7.verdict, Verdict::Partly, "{}", c7.reason);
    assert!(c7.reason.ends_with("late in the pull: pending (needs pulls of at least 2 seeds of both angles at a vibrated N)"), "{}", c7.reason);
    for seed in 1..=3u64 {
        let p = |cycles, t, footprint| UnconfinedPoint {
            cycles,
            t: [t, t],
            footprint_m2: footprint,
            spread_m: 0.0,
        };
        let s = seed as f64 * 0.01;
        r.unconfined.push(UnconfinedData {
            theta: 90.0,
            seed,
            from_cycles: 1000,
            points: vec![p(0, 3.0, 6e-4), p(100, 1.5 + s, 1.2e-3 + s * 1e-4)],
        });
    }
    assert_eq!(claims_more::unconfined(&r).verdict, Verdict::Reproduced);
    for u in &mut r.unconfined {
        u.points.reverse();
    }
    assert_eq!(claims_more::unconfined(&r).verdict, Verdict::Not);
}

#[test]
fn force_chains_and_a_loaded_neck_are_judged_on_each_part() {
    let mut r = paper_like();
    let last = *NS.last().unwrap();
    let shape = |r: &mut RunData, neck20: f64| {
        for p in &mut r.pulls {
            let s = 0.01 * p.seed as f64;
            let vibrated = if p.cycles == last { 0.1 } else { 0.0 };
            p.chain_fraction = if p.theta == 90.0 { 0.4 } else { 0.3 } + vibrated + s;
            let ratio = if p.theta == 20.0 && p.cycles == last {
                neck20
            } else {
                1.3
            };
            p.neck = vec![(0.4, [ratio + s, 0.5]), (0.8, [ratio - s, f64::NAN])];
        }
    };
    shape(&mut r, 2.0);
    let c8 = claims_more::force_chains(&r);
    assert_eq!(c8.verdict, Verdict::Reproduced, "{}", c8.reason);
    assert!(
        c8.measured.contains("| 20° | 1000 | 2.000"),
        "{}",
        c8.measured
    );
    // A θ = 20° neck no more loaded than the rest leaves the other two parts.
    shape(&mut r, 0.9);
    let c8 = claims_more::force_chains(&r);
    assert_eq!(c8.verdict, Verdict::Partly, "{}", c8.reason);
    assert!(
        c8.reason.contains("θ = 90°'s: false; judged"),
        "{}",
        c8.reason
    );
}

#[test]
fn one_seed_s_peaks_do_not_decide_the_strength_law() {
    let mut r = RunData::default();
    for n in [0, 1000] {
        let mut p = pull(90.0, 1, n, -3.5, 3.0, 0.5);
        p.strengths = (1..=12).map(|k| (-4.0 + 0.1 * k as f64).exp()).collect();
        r.pulls.push(p);
    }
    let c = claims::lognormal_best(&r);
    assert_eq!(c.verdict, Verdict::Pending, "{}", c.reason);
    assert!(c.reason.contains("2 seeds"), "{}", c.reason);
    // A second seed at each end lets the fits speak.
    for n in [0, 1000] {
        let mut p = pull(90.0, 2, n, -3.5, 3.0, 0.5);
        p.strengths = (1..=12).map(|k| (-4.05 + 0.1 * k as f64).exp()).collect();
        r.pulls.push(p);
    }
    assert_ne!(claims::lognormal_best(&r).verdict, Verdict::Pending);
}
