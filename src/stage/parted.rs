//! When a pulled bundle has parted: the force on the rods has stayed below a floor for a stretch
//! of u/L after having reached it. From there on the rods drag two separate heaps and the pull
//! has nothing left to measure (issue 19), so a pull may stop ([`crate::stage::Pull`]'s
//! `parted_floor_weights`). The rule reads only the recorded force, so a pull continued from a
//! checkpoint stops at the same sample.

/// Whether the pull recorded in `force` (N) at `ratio` (u/L, the same length) has parted: some
/// sample reached `floor` (N) and every sample in the last `stretch` of u/L after the last such
/// one stayed below it.
pub fn has_parted(force: &[f64], ratio: &[f64], floor: f64, stretch: f64) -> bool {
    let Some(loaded) = force.iter().rposition(|&f| f >= floor) else {
        return false;
    };
    let last = ratio.len() - 1;
    last > loaded && ratio[last] - ratio[loaded] >= stretch
}

#[cfg(test)]
mod tests {
    use super::has_parted;

    #[test]
    fn parted_only_after_a_loaded_bundle_stays_below_the_floor() {
        let ratio: Vec<f64> = (0..8).map(|k| 0.125 * k as f64).collect();
        // Never loaded: the slack before the rods bite is not a parted bundle.
        assert!(!has_parted(&[0.0, 0.1, 0.2, 0.1], &ratio[..4], 1.0, 0.25));
        // Loaded at u/L = 0.25, below the floor since: parted once 0.25 has passed.
        let f = [0.0, 0.5, 2.0, 0.5, 0.4, 0.3, 0.2, 0.1];
        assert!(!has_parted(&f[..4], &ratio[..4], 1.0, 0.25));
        assert!(has_parted(&f[..5], &ratio[..5], 1.0, 0.25));
        // A rise back to the floor starts the stretch again.
        let g = [0.0, 2.0, 0.5, 0.5, 1.0, 0.5, 0.5, 0.5];
        assert!(!has_parted(&g[..6], &ratio[..6], 1.0, 0.25));
        assert!(has_parted(&g, &ratio, 1.0, 0.25));
    }
}
