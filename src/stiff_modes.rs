//! Stiff modes a quasi-static pull does not need (issue 19). The flexible step is bound by the
//! staple's stiffest bond mode, an axial–shear vibration of a few spheres: ω² ∝ k/m for the
//! axial and shear springs, and k/I for the rotations that shear couples to. Bending, which is
//! what lets hooks open, is left alone. Softening the axial and shear springs by s and raising
//! the spheres' rotational inertia by 1/s lowers that mode's frequency; neither alone does much
//! (the other then binds: springs at 0.1 alone raise the limit ×1.3, inertia ×10 alone 4 %),
//! together the limit rises ×3.3 at s = 0.1 and to the contact limit (×4.7) near s = 0.03, for
//! the paper's staple. What
//! that costs in accuracy is measured like every other knob (`docs/accuracy.md`).

use crate::bond::reduced;
use crate::timestep::dt_for;
use crate::world::World;

impl World {
    /// Sets the bonds' axial and shear springs to `axial_shear` times the paper's and the
    /// spheres' rotational inertia to `inertia` times a solid sphere's, for every bond and
    /// sphere (their dashpots follow at the model's damping ratio, as when bonds are made), and
    /// the time step to the model's fraction of the new critical step. Positions, velocities,
    /// rest states and angular momenta' directions are untouched: a body spinning at ω keeps ω,
    /// so with a larger inertia it carries more angular momentum (the switch happens on a bed at
    /// rest). Nothing changes if both factors are already the world's.
    pub fn set_stiff_modes(&mut self, axial_shear: f64, inertia: f64) {
        let params = &mut self.model.params;
        if params.bond_axial_shear_scale == axial_shear
            && params.rotational_inertia_scale == inertia
        {
            return;
        }
        let (k_ratio, i_ratio) = (
            axial_shear / params.bond_axial_shear_scale,
            inertia / params.rotational_inertia_scale,
        );
        params.bond_axial_shear_scale = axial_shear;
        params.rotational_inertia_scale = inertia;
        let p = &mut self.particles;
        for i in p.inertia.iter_mut() {
            *i *= i_ratio;
        }
        let ratio = self.model.params.bond_damping_ratio;
        for b in &mut self.bonds {
            b.stiffness.axial *= k_ratio;
            b.stiffness.shear *= k_ratio;
            let (i, j) = (b.i as usize, b.j as usize);
            b.damping = b.stiffness.damping(
                ratio,
                reduced(p.mass[i], p.mass[j]),
                reduced(p.inertia[i], p.inertia[j]),
            );
        }
        if !self.staples.shapes.is_empty() {
            self.dt = dt_for(&self.model, &self.staples.shapes, self.staple_model());
        }
        self.forces_current = false;
    }
}

#[cfg(test)]
mod tests {
    use crate::Model;
    use crate::model::ModelParams;
    use crate::stage::Pluviation;

    fn world(params: ModelParams) -> crate::World {
        Pluviation {
            staples: 3,
            ..Default::default()
        }
        .build(Model::new(params, Default::default()).unwrap())
        .unwrap()
    }

    #[test]
    fn switching_gives_the_bonds_and_spheres_built_with_those_factors() {
        let soft = ModelParams {
            bond_axial_shear_scale: 0.03,
            rotational_inertia_scale: 30.0,
            ..Default::default()
        };
        let built = world(soft);
        let mut switched = world(ModelParams::default());
        let before = switched.dt;
        switched.set_stiff_modes(0.03, 30.0);
        assert_eq!(switched.model.params, built.model.params);
        for (a, b) in switched.bonds.iter().zip(&built.bonds) {
            let close = |x: f64, y: f64| (x - y).abs() <= 1e-14 * y.abs();
            for (x, y) in [
                (a.stiffness.axial, b.stiffness.axial),
                (a.stiffness.shear, b.stiffness.shear),
                (a.damping.axial, b.damping.axial),
                (a.damping.torsion, b.damping.torsion),
            ] {
                assert!(close(x, y), "{x} against {y}");
            }
            assert_eq!(a.stiffness.bending, b.stiffness.bending);
        }
        for (x, y) in switched
            .particles
            .inertia
            .iter()
            .zip(&built.particles.inertia)
        {
            assert!((x - y).abs() <= 1e-14 * y, "{x} against {y}");
        }
        assert_eq!(switched.particles.position, built.particles.position);
        assert_eq!(switched.dt, built.dt);
        // The measured gain of the flexible step for the paper's staple (module docs).
        let gain = switched.dt / before;
        assert!(gain > 4.0 && gain < 5.0, "{gain}");
        // Back to the paper's wire, within round-off of where it started.
        switched.set_stiff_modes(1.0, 1.0);
        assert!((switched.dt / before - 1.0).abs() < 1e-12);
    }

    #[test]
    fn either_factor_alone_does_little() {
        for (k, i, lo, hi) in [
            (0.1, 1.0, 1.25, 1.4),
            (1.0, 10.0, 1.0, 1.1),
            (0.1, 10.0, 3.0, 3.6),
        ] {
            let mut w = world(ModelParams::default());
            let before = w.dt;
            w.set_stiff_modes(k, i);
            let gain = w.dt / before;
            assert!(gain > lo && gain < hi, "{k}, {i}: {gain}");
        }
    }
}
