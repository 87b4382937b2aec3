//! Entanglement tracked inside a stage at a fixed interval (paper Fig. 11).
//!
//! Rates counted between the states a grid happens to store fall as 1/ΔN: a partner lost and
//! found again between two stored states counts nothing. So the vibration and the pull compute
//! every staple's partner list at a fixed interval of their progress variable (cycles, or u/L)
//! and record, per interval, ⟨T⟩ and the partners formed and lost per staple. The rates at any
//! stored state are then means over those fixed intervals, whatever the grid.
//!
//! The record travels in the stage's series (columns `entanglement_*`, see
//! `data-schema/README.md`), with the last partner lists as a CSR (offsets and partner
//! indices, integers stored exactly as float64) so a resumed stage continues the count.

use super::entanglement::{NetKind, mean_count, partners_with};
use super::rates::{Rates, changes};
use crate::World;

/// Nets the stages track with (the analysis default), counted reciprocally (the paper's).
pub const TRACKED_NETS: NetKind = NetKind::HalfU;

/// The fixed-interval entanglement record of one stage.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct EntanglementTrack {
    /// Interval between records, in the progress variable (cycles or u/L); 0: not tracked.
    #[serde(with = "super::json_float")]
    pub interval: f64,
    /// Progress at each record (multiples of `interval`).
    #[serde(with = "super::json_float")]
    pub at: Vec<f64>,
    /// ⟨T⟩ at each record.
    #[serde(with = "super::json_float")]
    pub mean_t: Vec<f64>,
    /// Partners formed per staple since the previous record (NaN for the first).
    #[serde(with = "super::json_float")]
    pub formed: Vec<f64>,
    /// Partners lost per staple since the previous record (NaN for the first).
    #[serde(with = "super::json_float")]
    pub lost: Vec<f64>,
    /// Every staple's partner list at the last record, ascending.
    pub last: Vec<Vec<u32>>,
}

impl EntanglementTrack {
    /// An empty record at `interval`.
    pub fn every(interval: f64) -> Self {
        Self {
            interval,
            ..Self::default()
        }
    }

    /// The progress of the next record, or `None` if not tracking.
    pub fn next_at(&self) -> Option<f64> {
        if self.interval <= 0.0 {
            return None;
        }
        Some(match self.at.last() {
            Some(&a) => ((a / self.interval + 1e-6).floor() + 1.0) * self.interval,
            None => 0.0,
        })
    }

    /// Records the partner lists `lists` (ascending per staple) taken at progress `at`.
    pub fn push(&mut self, at: f64, lists: Vec<Vec<u32>>) {
        let n = lists.len().max(1) as f64;
        let (formed, lost) = if self.at.is_empty() || self.last.len() != lists.len() {
            (f64::NAN, f64::NAN)
        } else {
            let (f, l) = changes(&self.last, &lists);
            (f as f64 / n, l as f64 / n)
        };
        self.at.push(at);
        self.mean_t.push(mean_count(&lists));
        self.formed.push(formed);
        self.lost.push(lost);
        self.last = lists;
    }

    /// Records `world`'s partners at progress `now` if a record is due: the first record, or
    /// `now` within `slack` of or past the next multiple of the interval. The record is placed
    /// at the multiple if `now` is within `slack` of one, else at `now` (a stage sampled more
    /// coarsely than the interval, or resumed from a state stored before tracking existed);
    /// rates divide by the actual gap between records. Calling it again at the same `now`
    /// records nothing, so a resumed stage repeats no record.
    pub fn observe(&mut self, world: &World, now: f64, slack: f64) {
        if let Some(at) = self.due_at(now, slack) {
            self.push(at, partners_with(world, TRACKED_NETS, true));
        }
    }

    /// Where a record taken at `now` goes, if one is due ([`EntanglementTrack::observe`]).
    pub fn due_at(&self, now: f64, slack: f64) -> Option<f64> {
        let next = self.next_at()?;
        if !self.at.is_empty() && now + slack < next {
            return None;
        }
        let multiple = ((now + slack) / self.interval).floor() * self.interval;
        Some(if (now - multiple).abs() <= slack {
            multiple
        } else {
            now
        })
    }

    /// Progress between record `k` and the one before it (NaN for the first).
    pub fn gap(&self, k: usize) -> f64 {
        if k == 0 || k >= self.at.len() {
            f64::NAN
        } else {
            self.at[k] - self.at[k - 1]
        }
    }

    /// Rates per unit progress over the records in (`from`, `to`]: their formed and lost
    /// counts summed and divided by the progress they span. NaN where no record with a
    /// defined change lies in the window.
    pub fn rates_over(&self, from: f64, to: f64) -> Rates {
        let eps = 1e-9 * self.interval.max(1e-300);
        let (mut formed, mut lost, mut span) = (0.0, 0.0, 0.0);
        for k in 0..self.at.len() {
            if self.at[k] > from + eps && self.at[k] <= to + eps && self.formed[k].is_finite() {
                formed += self.formed[k];
                lost += self.lost[k];
                span += self.gap(k);
            }
        }
        if !(span > 0.0) {
            return Rates::UNDEFINED;
        }
        let scale = 1.0 / span;
        Rates {
            formed: formed * scale,
            lost: lost * scale,
            net: (formed - lost) * scale,
        }
    }

    /// The record as named float64 columns (prefix `entanglement_`), `progress` naming the
    /// progress variable (`cycle` or `extension_ratio`).
    pub fn columns(&self, progress: &str) -> Vec<(String, String, Vec<f64>)> {
        let mut offsets = Vec::with_capacity(self.last.len() + 1);
        let mut index = Vec::new();
        offsets.push(0.0);
        for l in &self.last {
            index.extend(l.iter().map(|&j| j as f64));
            offsets.push(index.len() as f64);
        }
        let c = |name: &str, units: &str, v: Vec<f64>| {
            (format!("entanglement_{name}"), units.to_string(), v)
        };
        vec![
            c("interval", "1", vec![self.interval]),
            c(progress, "1", self.at.clone()),
            c("mean_T", "1", self.mean_t.clone()),
            c("formed", "1", self.formed.clone()),
            c("lost", "1", self.lost.clone()),
            c("last_offsets", "1", offsets),
            c("last_partners", "1", index),
        ]
    }

    /// Reads a record written by [`EntanglementTrack::columns`]; `None` if the columns are
    /// absent (a state written before tracking existed) or inconsistent.
    pub fn from_columns(column: impl Fn(&str) -> Option<Vec<f64>>, progress: &str) -> Option<Self> {
        let get = |name: &str| column(&format!("entanglement_{name}"));
        let interval = *get("interval")?.first()?;
        let at = get(progress)?;
        let (mean_t, formed, lost) = (get("mean_T")?, get("formed")?, get("lost")?);
        if mean_t.len() != at.len() || formed.len() != at.len() || lost.len() != at.len() {
            return None;
        }
        let (offsets, index) = (get("last_offsets")?, get("last_partners")?);
        let mut last = Vec::with_capacity(offsets.len().saturating_sub(1));
        for w in offsets.windows(2) {
            let (a, b) = (w[0] as usize, w[1] as usize);
            last.push(index.get(a..b)?.iter().map(|&j| j as u32).collect());
        }
        Some(Self {
            interval,
            at,
            mean_t,
            formed,
            lost,
            last,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Three staples; staple 0 and 1 are partners at even cycles and apart at odd ones,
    /// staple 2 gains 0 at cycle 5 for good.
    fn lists_at(cycle: u64) -> Vec<Vec<u32>> {
        let mut l = vec![vec![], vec![], vec![]];
        if cycle % 2 == 0 {
            l[0].push(1);
            l[1].push(0);
        }
        if cycle >= 5 {
            l[0].push(2);
            l[0].sort();
            l[2].push(0);
        }
        l
    }

    #[test]
    fn rates_do_not_depend_on_which_states_are_stored() {
        let mut track = EntanglementTrack::every(1.0);
        for n in 0..=40 {
            track.push(n as f64, lists_at(n));
        }
        // States stored every 10 cycles: each window's rate counts every cycle's changes, 2
        // partner entries (of 3 staples) formed or lost per cycle, plus the 2 formed at cycle 5.
        for window in 0..4 {
            let (a, b) = (10.0 * window as f64, 10.0 * (window + 1) as f64);
            let r = track.rates_over(a, b);
            let want_formed = (5.0 * 2.0 + if window == 0 { 2.0 } else { 0.0 }) / 3.0 / 10.0;
            assert!((r.formed - want_formed).abs() < 1e-12, "{window}: {r:?}");
            assert!((r.lost - 10.0 / 3.0 / 10.0).abs() < 1e-12);
        }
        // What counting between stored states every 10 cycles would give instead: between
        // cycles 10 and 20 nothing changed.
        let between = super::super::rates::rates(&lists_at(10), &lists_at(20), 10.0);
        assert_eq!(between.formed, 0.0);
    }

    #[test]
    fn the_first_record_and_an_empty_window_are_not_defined() {
        let mut track = EntanglementTrack::every(0.5);
        assert_eq!(track.next_at(), Some(0.0));
        track.push(0.0, lists_at(0));
        assert!(track.formed[0].is_nan());
        assert!(track.rates_over(-1.0, 0.0).formed.is_nan());
        assert_eq!(track.next_at(), Some(0.5));
        track.push(0.5, lists_at(1));
        let r = track.rates_over(0.0, 0.5);
        assert!((r.lost - 2.0 / 3.0 / 0.5).abs() < 1e-12 && r.formed == 0.0);
        assert!(EntanglementTrack::every(0.0).next_at().is_none());
    }

    #[test]
    fn records_land_on_multiples_and_never_twice() {
        let mut track = EntanglementTrack::every(1.0);
        // A resumed stage that starts mid-interval starts its record where it stands.
        assert_eq!(track.due_at(3.7, 1e-6), Some(3.7));
        track.push(3.7, lists_at(0));
        assert_eq!(track.due_at(3.9, 1e-6), None);
        // Within the slack of a multiple: on the multiple; asked again there: nothing.
        assert_eq!(track.due_at(4.0 - 1e-7, 1e-6), Some(4.0));
        track.push(4.0, lists_at(1));
        assert_eq!(track.due_at(4.0, 1e-6), None);
        // Sampled more coarsely than the interval: at the sample, and the rate divides by the
        // true gap (2.5), not by the interval.
        assert_eq!(track.due_at(6.5, 1e-6), Some(6.5));
        track.push(6.5, lists_at(0));
        assert_eq!(track.gap(2), 2.5);
        let r = track.rates_over(4.0, 6.5);
        assert!((r.formed - 2.0 / 3.0 / 2.5).abs() < 1e-12, "{r:?}");
        // The partial first interval (3.7 → 4) counts over its own 0.3.
        let r = track.rates_over(3.7, 4.0);
        assert!((r.lost - 2.0 / 3.0 / 0.3).abs() < 1e-9, "{r:?}");
    }

    #[test]
    fn the_record_round_trips_through_its_columns() {
        let mut track = EntanglementTrack::every(1.0);
        for n in 0..7 {
            track.push(n as f64, lists_at(n));
        }
        let cols = track.columns("cycle");
        let back = EntanglementTrack::from_columns(
            |name| cols.iter().find(|c| c.0 == name).map(|c| c.2.clone()),
            "cycle",
        )
        .unwrap();
        // NaN ≠ NaN: compare the defined parts and the NaN positions.
        assert_eq!(back.last, track.last);
        assert_eq!(back.at, track.at);
        assert_eq!(back.mean_t, track.mean_t);
        assert_eq!(back.interval, track.interval);
        assert!(back.formed[0].is_nan() && back.formed[1..] == track.formed[1..]);
        assert!(back.lost[0].is_nan() && back.lost[1..] == track.lost[1..]);
        assert!(EntanglementTrack::from_columns(|_| None, "cycle").is_none());
    }
}
