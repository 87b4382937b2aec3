//! Where a step's wall time goes, phase by phase, when asked (`tangle bench speed --phases`): the
//! measure the speed work starts from. Off, it costs one branch per phase.

use std::time::Instant;

/// A phase of a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Kicks and drifts (spheres, or bodies and the placing of their spheres); a flexible
    /// step's closing half kick is booked to the gather that does it.
    Motion,
    /// The neighbour list's rebuild test and rebuilds.
    Neighbors,
    /// The bond pass (empty where the gather evaluates the bonds chunk by chunk).
    Bonds,
    /// The sphere-pair pass.
    Pairs,
    /// The per-sphere gather: gravity, drag, bonds, pairs and boundaries (and, flexible
    /// staples, the closing half kick).
    Gather,
    /// Boundary reactions and impulses.
    Reactions,
    /// Rigid staples: summing sphere loads into body loads.
    BodyLoads,
    /// The self-check (watch).
    Watch,
}

impl Phase {
    /// Every phase, in report order.
    pub const ALL: [Phase; 8] = [
        Phase::Motion,
        Phase::Neighbors,
        Phase::Bonds,
        Phase::Pairs,
        Phase::Gather,
        Phase::Reactions,
        Phase::BodyLoads,
        Phase::Watch,
    ];

    /// The phase's name in reports.
    pub fn name(self) -> &'static str {
        match self {
            Phase::Motion => "motion",
            Phase::Neighbors => "neighbours",
            Phase::Bonds => "bonds",
            Phase::Pairs => "pairs",
            Phase::Gather => "gather",
            Phase::Reactions => "reactions",
            Phase::BodyLoads => "body loads",
            Phase::Watch => "watch",
        }
    }
}

/// Wall seconds per phase, accumulated over the steps since the clock was made.
#[derive(Debug, Clone, Copy, Default)]
pub struct PhaseClock {
    seconds: [f64; Phase::ALL.len()],
    last: Option<Instant>,
}

impl PhaseClock {
    /// Marks now as the start of the next phase.
    pub fn mark(&mut self) {
        self.last = Some(Instant::now());
    }

    /// Books the time since the last mark to `phase` and marks now.
    pub fn lap(&mut self, phase: Phase) {
        let now = Instant::now();
        if let Some(t) = self.last {
            self.seconds[phase as usize] += (now - t).as_secs_f64();
        }
        self.last = Some(now);
    }

    /// Seconds booked to `phase`.
    pub fn seconds(&self, phase: Phase) -> f64 {
        self.seconds[phase as usize]
    }

    /// Seconds booked to all phases.
    pub fn total(&self) -> f64 {
        self.seconds.iter().sum()
    }

    /// One line: each phase's seconds and share of the total.
    pub fn report(&self) -> String {
        let total = self.total().max(f64::MIN_POSITIVE);
        Phase::ALL
            .iter()
            .filter(|&&p| self.seconds(p) > 0.0)
            .map(|&p| {
                format!(
                    "{} {:.3} s ({:.0} %)",
                    p.name(),
                    self.seconds(p),
                    100.0 * self.seconds(p) / total
                )
            })
            .collect::<Vec<_>>()
            .join(", ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn laps_are_booked_to_their_phase_and_the_shares_add_up() {
        let mut c = PhaseClock::default();
        c.lap(Phase::Pairs); // no mark yet: nothing booked
        assert_eq!(c.total(), 0.0);
        c.mark();
        std::thread::sleep(std::time::Duration::from_millis(20));
        c.lap(Phase::Pairs);
        std::thread::sleep(std::time::Duration::from_millis(5));
        c.lap(Phase::Gather);
        assert!(c.seconds(Phase::Pairs) >= 0.02 && c.seconds(Phase::Gather) >= 0.005);
        assert_eq!(c.seconds(Phase::Bonds), 0.0);
        assert!((c.total() - c.seconds(Phase::Pairs) - c.seconds(Phase::Gather)).abs() < 1e-12);
        let r = c.report();
        assert!(
            r.starts_with("pairs ") && r.contains("gather ") && !r.contains("bonds"),
            "{r}"
        );
    }
}
