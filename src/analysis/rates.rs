//! Entanglement and disentanglement rates between consecutive states (paper Fig. 11).

/// Bundle-averaged changes between two states.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Rates {
    /// Entanglements formed per staple per unit of the progress variable.
    pub formed: f64,
    /// Entanglements lost per staple per unit.
    pub lost: f64,
    /// Net change (formed − lost) per staple per unit.
    pub net: f64,
}

impl Rates {
    /// Rates that are not defined (no interval to count over): NaN throughout.
    pub const UNDEFINED: Rates = Rates {
        formed: f64::NAN,
        lost: f64::NAN,
        net: f64::NAN,
    };
}

/// Partners in `after` but not `before` (formed) and in `before` but not `after` (lost),
/// summed over staples; lists ascending per staple.
pub fn changes(before: &[Vec<u32>], after: &[Vec<u32>]) -> (usize, usize) {
    let (mut formed, mut lost) = (0, 0);
    for (b, a) in before.iter().zip(after) {
        formed += a.iter().filter(|j| b.binary_search(j).is_err()).count();
        lost += b.iter().filter(|j| a.binary_search(j).is_err()).count();
    }
    (formed, lost)
}

/// Rates from partner lists `before` → `after` (ascending lists per staple) over `delta`
/// (cycles for vibration, u/L for the pull).
pub fn rates(before: &[Vec<u32>], after: &[Vec<u32>], delta: f64) -> Rates {
    let n = before.len().min(after.len()).max(1) as f64;
    let (formed, lost) = changes(before, after);
    let scale = 1.0 / (n * delta);
    Rates {
        formed: formed as f64 * scale,
        lost: lost as f64 * scale,
        net: (formed as f64 - lost as f64) * scale,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_built_pair_of_states() {
        // Staple 0 loses 1 and gains 2; staple 1 loses 0; staple 2 gains 0; over 2 cycles.
        let before = vec![vec![1], vec![0], vec![]];
        let after = vec![vec![2], vec![], vec![0]];
        let r = rates(&before, &after, 2.0);
        assert!((r.formed - 2.0 / 6.0).abs() < 1e-12);
        assert!((r.lost - 2.0 / 6.0).abs() < 1e-12);
        assert_eq!(r.net, 0.0);
    }
}
