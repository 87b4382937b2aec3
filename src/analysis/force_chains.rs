//! Force chains (paper Fig. 9): the staples that together carry 75 % of the load.
//!
//! Measure: the force a staple's backbone carries is the largest bond force magnitude |F| along
//! its bonds in the given state (bond springs and dashpots, the load it transmits from one end
//! of its backbone to the other). The chain is the smallest set of staples whose measures add up
//! to at least `fraction` of the total: the staples sorted by force, taken from the top. Rigid
//! staples have no bond forces; theirs is the internal force of the rigid body at each cut.

use crate::World;

/// Per-staple backbone force, N (0 for a staple without bonds).
pub fn backbone_forces(world: &World) -> Vec<f64> {
    if let Some(bodies) = &world.rigid {
        return rigid_backbone_forces(world, bodies);
    }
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

/// Backbone forces of rigid staples, whose bonds carry nothing: the internal force across each
/// cut between consecutive spheres, Σ over the spheres before the cut of (f_i − m_i·a_i), with
/// f_i the sphere's load of the last evaluation and a_i its rigid-body acceleration
/// A + α × d + ω × (ω × d). A staple is a chain, so this is the exact force a rigid body
/// transmits there; the largest over the cuts is the staple's measure, as for bonds.
fn rigid_backbone_forces(world: &World, bodies: &crate::rigid::RigidBodies) -> Vec<f64> {
    use crate::rigid::rotation::inverse_inertia_times;
    let p = &world.particles;
    let mut loads = Vec::new();
    bodies.loads(&world.staples, p, &world.force, &world.torque, &mut loads);
    (0..world.staples.len())
        .map(|k| {
            let (c, q, l, inertia) = (
                bodies.position[k],
                &bodies.orientation[k],
                &bodies.angular_momentum[k],
                &bodies.principal_inertia[k],
            );
            let (force, torque) = loads[k];
            let omega = inverse_inertia_times(q, inertia, l);
            // Euler's equation in the world frame: I·α = τ − ω × L.
            let alpha = inverse_inertia_times(q, inertia, &(torque - omega.cross(l)));
            let a_centre = force / bodies.mass[k];
            let r = world.staples.spheres(k);
            let mut cut = nalgebra::Vector3::zeros();
            let mut largest = 0.0f64;
            for i in r.clone().take(r.len().saturating_sub(1)) {
                let d = p.position[i] - c;
                let a = a_centre + alpha.cross(&d) + omega.cross(&omega.cross(&d));
                cut += world.force[i] - p.mass[i] * a;
                largest = largest.max(cut.norm());
            }
            largest
        })
        .collect()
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
    use crate::geometry::StapleGeometry;
    use crate::rigid::StapleModel;
    use crate::{Model, ModelParams, Placement};
    use nalgebra::{UnitQuaternion, Vector3};

    /// A straight rigid staple (θ = 180°) in free space with `load` on its last sphere and
    /// `-back` on its first; returns the backbone force and the sphere count.
    fn pulled_rigid_rod(load: f64, back: f64) -> (f64, usize) {
        let geometry = StapleGeometry {
            theta_deg: 180.0,
            ..Default::default()
        };
        let params = ModelParams {
            gravity: 0.0,
            ..Default::default()
        };
        let mut w = World::new(Model::new(params, geometry).unwrap(), 1e-7, 1e-4);
        let shape = geometry.build().unwrap();
        let at = Placement::at_rest(
            Vector3::zeros(),
            UnitQuaternion::from_euler_angles(0.3, 0.2, 0.1),
        );
        w.add_staple(&shape, &at);
        let n = w.particles.len();
        let axis = (w.particles.position[n - 1] - w.particles.position[0]).normalize();
        w.particles.external_force[n - 1] = axis * load;
        w.particles.external_force[0] = -axis * back;
        w.set_staple_model(StapleModel::Rigid);
        crate::Stepper::new(&w).compute_forces(&mut w);
        (backbone_forces(&w)[0], n)
    }

    #[test]
    fn rigid_rod_in_tension_carries_the_load_through_every_cut() {
        let (f, _) = pulled_rigid_rod(1e-3, 1e-3);
        assert!((f - 1e-3).abs() < 1e-15, "{f:e}");
    }

    #[test]
    fn rigid_rod_pulled_at_one_end_carries_what_accelerates_the_rest() {
        // Only the last sphere is pulled: the cut before it passes the force that accelerates
        // the other n − 1 spheres, F·(n − 1)/n.
        let (f, n) = pulled_rigid_rod(1e-3, 0.0);
        let want = 1e-3 * (n - 1) as f64 / n as f64;
        assert!((f - want).abs() < 1e-12 * want, "{f:e} vs {want:e}");
    }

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
