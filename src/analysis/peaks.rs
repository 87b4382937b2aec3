//! Strength values of a force–extension curve: local peaks followed by a drop.
//!
//! Rule: the curve is either rising or falling. Rising, the candidate peak is the highest force
//! so far (only a strictly higher value replaces it, so a plateau counts once); when the force
//! falls below (1 − threshold) × candidate, the candidate is recorded as one strength value and
//! the curve is falling. Falling, the trough follows the force down; the first rise above the
//! trough starts a new rising phase from there. Wiggles smaller than the threshold never split a
//! peak; a rise at the end without a drop is not a peak; non-positive candidates are ignored. The
//! minimum of a peak is the lowest force between it and the next peak (or the end).

/// One detected peak and the minimum that follows it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peak {
    /// Sample index of the peak.
    pub index: usize,
    /// Peak force, N.
    pub force: f64,
    /// Lowest force after the drop, before the next peak starts, N.
    pub minimum: f64,
}

/// Peaks of `force` with a relative drop threshold (the paper: 0.1).
pub fn find_peaks(force: &[f64], threshold: f64) -> Vec<Peak> {
    let mut found: Vec<(usize, f64)> = Vec::new();
    let Some(&first) = force.first() else {
        return Vec::new();
    };
    let mut rising = true;
    let mut cand = (0usize, first);
    let mut trough = first;
    for (k, &f) in force.iter().enumerate().skip(1) {
        if rising {
            if f > cand.1 {
                cand = (k, f);
            } else if cand.1 > 0.0 && f < (1.0 - threshold) * cand.1 {
                found.push(cand);
                rising = false;
                trough = f;
            }
        } else if f < trough {
            trough = f;
        } else if f > trough {
            rising = true;
            cand = (k, f);
        }
    }
    found
        .iter()
        .enumerate()
        .map(|(n, &(index, value))| {
            let end = found.get(n + 1).map_or(force.len(), |p| p.0);
            let minimum = force[index + 1..end]
                .iter()
                .cloned()
                .fold(f64::INFINITY, f64::min);
            Peak {
                index,
                force: value,
                minimum,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn saw_tooth_gives_each_tooth() {
        // Rises to 1, 2, 3 with 50 % drops in between, and a final rise with no drop.
        let f = [0.0, 0.5, 1.0, 0.5, 1.0, 2.0, 1.0, 2.0, 3.0, 1.5, 2.0, 2.5];
        let p = find_peaks(&f, 0.1);
        assert_eq!(
            p.iter().map(|p| p.force).collect::<Vec<_>>(),
            vec![1.0, 2.0, 3.0]
        );
        assert_eq!(p.iter().map(|p| p.index).collect::<Vec<_>>(), vec![2, 5, 8]);
        assert_eq!(
            p.iter().map(|p| p.minimum).collect::<Vec<_>>(),
            vec![0.5, 1.0, 1.5]
        );
    }

    #[test]
    fn noise_below_threshold_and_plateaus_do_not_split_a_peak() {
        let f = [0.0, 1.0, 0.95, 1.0, 1.0, 0.97, 1.02, 0.5, 0.6];
        let p = find_peaks(&f, 0.1);
        assert_eq!(p.len(), 1);
        assert_eq!((p[0].index, p[0].force, p[0].minimum), (6, 1.02, 0.5));
    }

    #[test]
    fn monotonic_curve_has_no_peak() {
        let f: Vec<f64> = (0..50).map(|k| k as f64).collect();
        assert!(find_peaks(&f, 0.1).is_empty());
    }

    #[test]
    fn threshold_is_a_parameter() {
        let f = [0.0, 1.0, 0.85, 2.0, 0.0];
        assert_eq!(find_peaks(&f, 0.1).len(), 2);
        assert_eq!(find_peaks(&f, 0.2).len(), 1);
    }
}
