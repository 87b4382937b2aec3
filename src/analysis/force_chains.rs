//! Force chains (paper Fig. 9): the staples that together carry 75 % of the load.
//!
//! Measure (the paper's tensile chains, [`tensile_backbone_forces`]): the tension a staple's
//! backbone carries is the largest tensile axial spring force k_r·(|r| − r₀) over its bonds
//! (compressed bonds and dashpots carry no tension). The pull computes it at the sample of the
//! largest bundle force; the analysis also at each pull snapshot. [`backbone_forces`], the
//! largest bond force magnitude (springs and dashpots, any direction), is kept for the viewer.
//! The chain is the smallest set of staples whose measures add up to at least `fraction` of the
//! total: the staples sorted by force, taken from the top. Rigid staples have no bond forces;
//! theirs is the internal force of the rigid body at each cut (its component along the
//! backbone, for tension).

use crate::World;
use nalgebra::Vector3;

/// Per-staple backbone tension, N: the largest tensile axial spring force of its bonds (0 for
/// a staple in compression or without bonds).
pub fn tensile_backbone_forces(world: &World) -> Vec<f64> {
    if let Some(bodies) = &world.rigid {
        return rigid_cut_forces(world, bodies, |cut, axis| cut.dot(axis).max(0.0));
    }
    let p = &world.particles;
    let mut f = vec![0.0; world.staples.len()];
    for b in &world.bonds {
        let (i, j) = (b.i as usize, b.j as usize);
        let stretch = (p.position[j] - p.position[i]).norm() - b.rest_length;
        let k = p.staple[i] as usize;
        f[k] = f64::max(f[k], b.stiffness.axial * stretch);
    }
    f
}

/// Per-staple backbone force, N (0 for a staple without bonds).
pub fn backbone_forces(world: &World) -> Vec<f64> {
    if let Some(bodies) = &world.rigid {
        return rigid_cut_forces(world, bodies, |cut, _| cut.norm());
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
/// transmits there; the largest `measure(cut force, unit axis from the sphere before the cut
/// to the one after)` over the cuts is the staple's measure, as for bonds. The cut force is
/// what the part after the cut exerts on the part before, so its component along the axis is
/// the tension.
fn rigid_cut_forces(
    world: &World,
    bodies: &crate::rigid::RigidBodies,
    measure: impl Fn(&Vector3<f64>, &Vector3<f64>) -> f64,
) -> Vec<f64> {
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
            let mut cut = Vector3::zeros();
            let mut largest = 0.0f64;
            for i in r.clone().take(r.len().saturating_sub(1)) {
                let d = p.position[i] - c;
                let a = a_centre + alpha.cross(&d) + omega.cross(&omega.cross(&d));
                // Minus: the spheres before the cut are held by −(f − m·a) from beyond it.
                cut += world.force[i] - p.mass[i] * a;
                let axis = (p.position[i + 1] - p.position[i]).normalize();
                largest = largest.max(measure(&(-cut), &axis));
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
        let (w, n) = loaded_rigid_rod(load, back);
        (backbone_forces(&w)[0], n)
    }

    /// [`pulled_rigid_rod`]'s world.
    fn loaded_rigid_rod(load: f64, back: f64) -> (World, usize) {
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
        (w, n)
    }

    #[test]
    fn rigid_rod_tension_is_the_load_and_compression_carries_none() {
        let (w, _) = loaded_rigid_rod(1e-3, 1e-3);
        let t = tensile_backbone_forces(&w)[0];
        assert!((t - 1e-3).abs() < 1e-15, "{t:e}");
        let (w, _) = loaded_rigid_rod(-1e-3, -1e-3);
        assert_eq!(tensile_backbone_forces(&w)[0], 0.0);
        assert!((backbone_forces(&w)[0] - 1e-3).abs() < 1e-15);
    }

    #[test]
    fn a_straight_staple_stretched_end_to_end_carries_the_same_tension_in_every_bond() {
        // A flexible straight staple stretched uniformly by ε: every bond carries k_r·s·ε, the
        // force that pulling its ends with F = k_r·s·ε holds in equilibrium.
        let geometry = StapleGeometry {
            theta_deg: 180.0,
            ..Default::default()
        };
        let mut w = World::new(
            Model::new(ModelParams::default(), geometry).unwrap(),
            1e-7,
            1e-4,
        );
        let shape = geometry.build().unwrap();
        w.add_staple(
            &shape,
            &Placement::at_rest(Vector3::zeros(), UnitQuaternion::identity()),
        );
        let x0 = w.particles.position[0];
        let eps = 1e-3;
        for x in w.particles.position.iter_mut() {
            *x = x0 + (*x - x0) * (1.0 + eps);
        }
        let want = w.bonds[0].stiffness.axial * w.bonds[0].rest_length * eps;
        let p = &w.particles;
        for b in &w.bonds {
            let f = b.stiffness.axial
                * ((p.position[b.j as usize] - p.position[b.i as usize]).norm() - b.rest_length);
            assert!((f - want).abs() < 1e-9 * want, "{f:e} vs {want:e}");
        }
        let t = tensile_backbone_forces(&w)[0];
        assert!((t - want).abs() < 1e-9 * want);
        // Squeezed instead: no tension anywhere.
        for x in w.particles.position.iter_mut() {
            *x = x0 + (*x - x0) * (1.0 - 2.0 * eps) / (1.0 + eps);
        }
        assert_eq!(tensile_backbone_forces(&w)[0], 0.0);
    }

    #[test]
    fn a_chain_that_reaches_exactly_the_fraction_stops_there() {
        // 3 of 4 is exactly 75 %: the second staple is not needed.
        assert_eq!(
            chain_members(&[3.0, 1.0, 0.0], 0.75),
            vec![true, false, false]
        );
        assert_eq!(
            chain_members(&[1.0, 1.0, 1.0, 1.0], 0.75),
            vec![true, true, true, false]
        );
        // Just below: the next carrier joins.
        assert_eq!(
            chain_members(&[2.999, 1.0, 0.001], 0.75),
            vec![true, true, false]
        );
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
