//! Force chains (paper Fig. 9): the staples that together carry 75 % of the load.
//!
//! Measure: the force a staple's backbone carries is the largest bond force magnitude |F| along
//! its bonds in the given state (bond springs and dashpots, the load it transmits from one end
//! of its backbone to the other). The chain is the smallest set of staples whose measures add up
//! to at least `fraction` of the total: the staples sorted by force, taken from the top.

use crate::World;

/// Per-staple backbone force, N (0 for a staple without bonds).
pub fn backbone_forces(world: &World) -> Vec<f64> {
    let mut f = vec![0.0; world.staples.len()];
    for b in &world.bonds {
        let k = world.particles.staple[b.i as usize] as usize;
        let load = b
            .force(&world.particles.bond_kinematics(b.i as usize, b.j as usize))
            .force_j
            .norm();
        f[k] = f64::max(f[k], load);
    }
    f
}

/// Membership of the smallest set carrying `fraction` of the summed force.
pub fn chain_members(forces: &[f64], fraction: f64) -> Vec<bool> {
    let total: f64 = forces.iter().sum();
    let mut order: Vec<usize> = (0..forces.len()).collect();
    order.sort_by(|&a, &b| forces[b].total_cmp(&forces[a]).then(a.cmp(&b)));
    let mut member = vec![false; forces.len()];
    let mut acc = 0.0;
    for k in order {
        if total <= 0.0 || acc >= fraction * total {
            break;
        }
        member[k] = true;
        acc += forces[k];
    }
    member
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn toy_load_picks_the_top_carriers() {
        // Total 10: 4 + 3 = 7 < 7.5, so the 2 is needed as well.
        let f = [1.0, 4.0, 0.0, 3.0, 2.0];
        assert_eq!(
            chain_members(&f, 0.75),
            vec![false, true, false, true, true]
        );
        assert_eq!(chain_members(&[0.0, 0.0], 0.75), vec![false, false]);
    }
}
