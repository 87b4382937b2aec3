//! The `load_change` criterion of adaptive staples: a staple is switched by the change of its
//! loads since it was frozen, not by their size.
//!
//! In a deep bed the lower staples carry the weight of those above, enough to bend them past
//! half a wire diameter before anything moves (`make bench-pull`: 605 of 1,000 staples flexible
//! under the `load` criterion). A staple frozen in the shape that load gave it is in equilibrium
//! under the same load, so its rigidity errs only in its response to a change: that change is
//! what this criterion measures, cut by cut, as the deflection the difference of the internal
//! moments would cause ([`super::cut_deflection`]). The reference of a rigid staple is kept in
//! its body's frame, so turning with the bed does not count as a change of load.

use super::{Adaptive, cut_deflection, cut_moments, stored_deflection};
use crate::particles::{Particles, Staples};
use nalgebra::Vector3;
use rayon::prelude::*;

/// `v` cut into the slots of each staple's spheres (staples hold consecutive spheres in order).
fn per_staple<'a, T>(staples: &Staples, mut v: &'a mut [T]) -> Vec<&'a mut [T]> {
    let mut at = 0;
    (0..staples.len())
        .map(|k| {
            let r = staples.spheres(k);
            let (_, rest) = std::mem::take(&mut v).split_at_mut(r.start - at);
            let (mine, rest) = rest.split_at_mut(r.len());
            v = rest;
            at = r.end;
            mine
        })
        .collect()
}

impl Adaptive {
    /// [`Adaptive::assess`] under `load_change`: every staple's cut moments into
    /// [`Adaptive::moments`], and as its deflection the largest a cut's change of moment since
    /// the staple's reference would cause (0 before the first check has set them).
    pub(super) fn assess_change(
        &mut self,
        staples: &Staples,
        p: &Particles,
        (force, torque): (&[Vector3<f64>], &[Vector3<f64>]),
        bond_energy: impl Fn(usize) -> f64 + Sync,
    ) {
        let (stiffness, arm) = (self.wire_stiffness, self.lengths.1);
        let Self {
            flexible,
            reference,
            bodies,
            moments,
            deflection,
            ..
        } = self;
        moments.resize(p.len(), Vector3::zeros());
        let (flexible, reference, orientation) = (&*flexible, &*reference, &bodies.orientation);
        per_staple(staples, moments)
            .into_par_iter()
            .enumerate()
            .with_min_len(16)
            .map(|(k, out)| {
                let r = staples.spheres(k);
                let x = &p.position[r.clone()];
                let masses = (&p.mass[r.clone()], &p.inertia[r.clone()]);
                cut_moments(x, masses, (&force[r.clone()], &torque[r.clone()]), out);
                let change = if reference.is_empty() {
                    0.0
                } else {
                    let base = &reference[r];
                    (0..out.len().saturating_sub(1))
                        .map(|j| {
                            let then = if flexible[k] {
                                base[j]
                            } else {
                                orientation[k] * base[j]
                            };
                            cut_deflection(&(out[j] - then), x, j, stiffness, arm)
                        })
                        .fold(0.0, f64::max)
                };
                let stored = if flexible[k] {
                    stored_deflection(bond_energy(k), stiffness.0, arm)
                } else {
                    0.0
                };
                (change, stored)
            })
            .collect_into_vec(deflection);
    }

    /// [`Adaptive::switch`] under `load_change`. The first check only takes every staple's
    /// reference. Then a rigid staple whose load has changed by more than `flexible_above`
    /// turns flexible, its quiet stretch starting from its load now; a flexible one stays
    /// quiet while its load keeps within `rigid_below` of the stretch's start (a larger change
    /// starts the stretch again) and after `quiet_checks` such checks is frozen as it is, its
    /// present load its reference.
    pub(super) fn switch_on_change(&mut self, staples: &Staples, p: &mut Particles) -> usize {
        let d = self.lengths.0;
        let (up, down) = (self.params.flexible_above * d, self.params.rigid_below * d);
        if self.reference.is_empty() {
            self.reference.clone_from(&self.moments);
            for k in 0..staples.len() {
                if !self.flexible[k] {
                    self.reference_to_body_frame(staples, k);
                }
            }
            return 0;
        }
        let mut switches = 0;
        for k in 0..staples.len() {
            let change = self.deflection[k].0;
            let r = staples.spheres(k);
            if self.flexible[k] {
                if change < down {
                    self.quiet[k] += 1;
                } else {
                    self.quiet[k] = 0;
                    self.reference[r.clone()].copy_from_slice(&self.moments[r.clone()]);
                }
                if self.quiet[k] >= self.params.quiet_checks {
                    self.freeze(staples, p, k);
                    switches += 1;
                    self.reference[r.clone()].copy_from_slice(&self.moments[r]);
                    self.reference_to_body_frame(staples, k);
                }
            } else if change > up {
                self.release(staples, p, k);
                switches += 1;
                self.reference[r.clone()].copy_from_slice(&self.moments[r]);
            }
        }
        switches
    }

    /// Staple `k`'s reference moments from the world's frame into its body's.
    fn reference_to_body_frame(&mut self, staples: &Staples, k: usize) {
        let q = self.bodies.orientation[k];
        for m in &mut self.reference[staples.spheres(k)] {
            *m = q.inverse_transform_vector(m);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::per_staple;
    use crate::particles::Staples;

    #[test]
    fn per_staple_slices_are_each_staples_own_spheres() {
        // Staples of 2, 3 and 1 spheres after one sphere of no staple.
        let staples = Staples {
            first_sphere: vec![1, 3, 6, 7],
            ..Staples::default()
        };
        let mut v: Vec<u32> = (0..8).collect();
        let slices = per_staple(&staples, &mut v);
        let seen: Vec<Vec<u32>> = slices.into_iter().map(|s| s.to_vec()).collect();
        assert_eq!(seen, vec![vec![1, 2], vec![3, 4, 5], vec![6]]);
    }
}
