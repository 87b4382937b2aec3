//! Verification 7: determinism across thread counts and symmetry under swapping roles.

use crate::conservation::box_scene;
use nalgebra::Vector3;
use tangle::Stepper;
use tangle::contact::{ContactKinematics, ContactLaw, ContactMaterial, PairEffective};
use tangle::rigid::StapleModel;

/// Runs the scene; also returns how many chunks ended with pair and with wall contacts.
fn run_with_threads(threads: usize, model: StapleModel) -> (tangle::World, usize, usize) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        // Rigid staples keep bouncing (no bond damping), so more of them are needed for
        // pair contacts to be open at the chunk ends.
        let staples = if model == StapleModel::Rigid { 12 } else { 6 };
        let mut w = box_scene(tangle::Model::paper(), staples, 11);
        // Thrown down so that staples hit the floor and each other within the run.
        w.particles.velocity.iter_mut().for_each(|v| v.z -= 1.5);
        w.set_staple_model(model);
        let mut s = Stepper::new(&w);
        let (mut pairs, mut walls) = (0, 0);
        for _ in 0..30 {
            s.run(&mut w, 1000);
            pairs += w.contacts.shear.iter().any(|x| x.norm() > 0.0) as usize;
            walls += w
                .wall_contacts
                .iter()
                .flatten()
                .any(|x| x.boundary != u32::MAX) as usize;
        }
        (w, pairs, walls)
    })
}

#[test]
fn states_are_bit_identical_for_1_2_and_3_threads() {
    bit_identical_across_threads(StapleModel::Flexible);
}

#[test]
fn rigid_states_are_bit_identical_for_1_2_and_3_threads() {
    bit_identical_across_threads(StapleModel::Rigid);
}

fn bit_identical_across_threads(model: StapleModel) {
    let (a, pairs, walls) = run_with_threads(1, model);
    println!(
        "determinism scene ({model:?}): pair contacts in {pairs}/30 chunks, wall contacts in {walls}/30"
    );
    assert!(
        pairs > 0 && walls > 0,
        "the scene must exercise both kinds of contact"
    );
    for threads in [2, 3] {
        let (b, _, _) = run_with_threads(threads, model);
        assert!(
            state_bits(&a) == state_bits(&b),
            "{threads} threads differ from 1"
        );
    }
}

/// The bits of every sphere's motion, the pair histories and the boundary reactions.
pub fn state_bits(w: &tangle::World) -> Vec<u64> {
    let p = &w.particles;
    let vectors = p
        .position
        .iter()
        .chain(&p.velocity)
        .chain(&p.angular_velocity)
        .chain(&w.contacts.shear)
        .chain(&w.boundary_force);
    vectors
        .flat_map(|v| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>())
        .chain(
            p.orientation
                .iter()
                .flat_map(|q| q.coords.iter().map(|x| x.to_bits()).collect::<Vec<_>>()),
        )
        .collect()
}

#[test]
fn swapping_contact_roles_flips_the_force() {
    let m = ContactMaterial::paper_default(1.94e8);
    let law = ContactLaw::new(&m);
    let eff = PairEffective::sphere_sphere(&m, 2.25e-4, 5.5e-7, &m, 2.25e-4, 5.5e-7);
    let n = Vector3::new(0.3, -0.5, 0.8).normalize();
    let v = Vector3::new(0.1, 0.2, -0.3);
    let (mut s1, mut s2) = (
        Vector3::new(1e-8, 2e-8, 0.0),
        Vector3::new(-1e-8, -2e-8, 0.0),
    );
    for step in 0..50 {
        let overlap = 1e-6 + 1e-8 * step as f64;
        let a = law.evaluate(
            &eff,
            &ContactKinematics {
                overlap,
                normal: n,
                relative_velocity: v,
            },
            &mut s1,
            1e-7,
        );
        let b = law.evaluate(
            &eff,
            &ContactKinematics {
                overlap,
                normal: -n,
                relative_velocity: -v,
            },
            &mut s2,
            1e-7,
        );
        assert!((a.force + b.force).norm() <= 1e-14 * a.force.norm());
        assert!((s1 + s2).norm() <= 1e-14 * s1.norm());
    }
}
