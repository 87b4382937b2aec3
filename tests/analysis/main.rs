//! Entanglement from nets on hand-built pairs of staples.

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use tangle::analysis::entanglement::partners;
use tangle::stage::{ExplicitStaple, Pluviation};

use tangle::scene::hooked_pair::{self, crown_offset};

fn quat(q: UnitQuaternion<f64>) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

fn world(staples: Vec<ExplicitStaple>) -> tangle::World {
    Pluviation {
        initial: staples,
        ..Default::default()
    }
    .build(tangle::Model::paper())
    .unwrap()
}

fn upright_over_flat(a_x: f64) -> tangle::World {
    world(hooked_pair::upright_over_flat(a_x))
}

fn counts(w: &tangle::World, reciprocal: bool) -> Vec<usize> {
    partners(w, reciprocal).iter().map(|p| p.len()).collect()
}

#[test]
fn hooked_pair_counts_one_each() {
    let w = upright_over_flat(-3.0e-3);
    assert_eq!(counts(&w, true), vec![1, 1]);
}

#[test]
fn pair_apart_counts_nothing() {
    let w = upright_over_flat(-25e-3);
    assert_eq!(counts(&w, true), vec![0, 0]);
    assert_eq!(counts(&w, false), vec![0, 0]);
}

#[test]
fn one_sided_crossing_counts_only_one_way() {
    // A's left leg pierces B's U at x = 3.1 mm, but B's crown (x = 0) is outside A's U.
    let w = upright_over_flat(9.27e-3);
    assert_eq!(counts(&w, true), vec![0, 0], "reciprocal");
    assert_eq!(
        counts(&w, false),
        vec![0, 1],
        "one-way: A's backbone crosses B's net only"
    );
}

#[test]
fn crowns_through_the_middle_of_each_others_u_count_one_each() {
    // A: flat in z = 0, crown along x at y = 0, legs towards −y. B: in the plane x = 0.3 mm, crown
    // vertical at y = −2.9 mm, legs towards +y. Each crown passes 0.3 mm from the other's
    // bisector, i.e. through the middle of the U, where a net that left the middle open would fail.
    let yc = crown_offset();
    let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[
        Vector3::z(),
        -Vector3::y(),
        Vector3::x(),
    ]));
    let qb = UnitQuaternion::from_rotation_matrix(&r);
    let w = world(vec![
        ExplicitStaple {
            theta_deg: 90.0,
            position: [0.0, -yc, 10e-3],
            orientation: [1.0, 0.0, 0.0, 0.0],
        },
        ExplicitStaple {
            theta_deg: 90.0,
            position: [0.3e-3, -2.9e-3 + yc, 10.3e-3],
            orientation: quat(qb),
        },
    ]);
    // No sphere of one staple may overlap the other (the configuration is physical).
    let p = &w.particles.position;
    let min = (0..54)
        .flat_map(|i| (54..108).map(move |j| (i, j)))
        .map(|(i, j)| (p[i] - p[j]).norm())
        .fold(f64::MAX, f64::min);
    assert!(min > 0.45e-3, "staples overlap: {min}");
    assert_eq!(counts(&w, true), vec![1, 1]);
}
