//! Work the stepper skips must not change the result: boundaries a staple's bounding sphere
//! cannot reach, and neighbour rebuilds (the skin only changes how often they happen).

use crate::conservation::box_scene;
use nalgebra::Vector3;
use tangle::boundary::{Boundary, Motion, Plane, Shape};
use tangle::rigid::StapleModel;
use tangle::{Stepper, World};

fn thrown(model: StapleModel) -> World {
    let mut w = box_scene(tangle::Model::paper(), 6, 11);
    w.particles.velocity.iter_mut().for_each(|v| v.z -= 1.5);
    w.set_staple_model(model);
    w
}

fn bits(w: &World) -> Vec<u64> {
    let p = &w.particles;
    p.position
        .iter()
        .chain(&p.velocity)
        .chain(&p.angular_velocity)
        .chain(&w.boundary_force)
        .flat_map(|v| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>())
        .collect()
}

#[test]
fn boundary_culling_changes_nothing() {
    for model in [StapleModel::Flexible, StapleModel::Rigid] {
        let culled = thrown(model);
        // Past 64 boundaries the stepper tests every sphere against every boundary; inactive
        // extras exert nothing, so the two runs must agree to the bit.
        let mut every = culled.clone();
        for k in 0..60 {
            let mut b = Boundary::new(
                format!("spare_{k}"),
                Shape::Plane(Plane {
                    point: Vector3::new(0.0, 0.0, 1.0),
                    normal: -Vector3::z(),
                }),
                Motion::Fixed,
            );
            b.active = false;
            every.add_boundary(b);
        }
        let (mut a, mut b) = (culled, every);
        let (mut sa, mut sb) = (Stepper::new(&a), Stepper::new(&b));
        let mut hits = 0;
        for _ in 0..400 {
            sa.run(&mut a, 20);
            sb.run(&mut b, 20);
            hits += a.boundary_force.iter().any(|f| f.norm() > 0.0) as usize;
            let n = bits(&a).len();
            assert!(
                bits(&a)[..] == bits(&b)[..n],
                "{model:?}: culling changed the state"
            );
        }
        println!("{model:?}: boundaries pushed at {hits}/400 checks");
        assert!(hits > 0, "the scene must touch the walls");
    }
}

#[test]
fn the_skin_changes_the_cost_not_the_result() {
    for model in [StapleModel::Flexible, StapleModel::Rigid] {
        let mut thin = thrown(model);
        let mut thick = thin.clone();
        thin.skin = 0.05e-3;
        thick.skin = 0.4e-3;
        let (mut st, mut sk) = (Stepper::new(&thin), Stepper::new(&thick));
        st.run(&mut thin, 8000);
        sk.run(&mut thick, 8000);
        println!(
            "{model:?}: {} rebuilds at skin 0.05 mm, {} at 0.4 mm",
            st.neighbors.rebuilds, sk.neighbors.rebuilds
        );
        assert!(st.neighbors.rebuilds > 2 * sk.neighbors.rebuilds);
        assert!(bits(&thin) == bits(&thick), "{model:?}");
    }
}

/// Positions, velocities, spins and orientations, bit for bit.
fn full_bits(w: &World) -> Vec<u64> {
    let p = &w.particles;
    let q = p.orientation.iter().flat_map(|q| q.coords.iter().copied());
    bits(w).into_iter().chain(q.map(f64::to_bits)).collect()
}

#[test]
fn rigid_runs_place_spheres_only_when_someone_looks() {
    // Inside `run` a rigid step leaves the spheres' final velocities and orientations for the
    // end of the run (or the next watch check); `step` places them every time.
    let mut lazy = thrown(StapleModel::Rigid);
    let mut eager = lazy.clone();
    let (mut sl, mut se) = (Stepper::new(&lazy), Stepper::new(&eager));
    let mut pushed = 0;
    for chunk in [1u64, 7, 300, 2000, 1, 2000] {
        sl.run(&mut lazy, chunk);
        for _ in 0..chunk {
            se.step(&mut eager);
            pushed += eager.boundary_force.iter().any(|f| f.norm() > 0.0) as u64;
        }
        assert!(
            full_bits(&lazy) == full_bits(&eager),
            "after a run of {chunk}"
        );
    }
    assert!(pushed > 0, "the staples must reach the walls");
}

#[test]
fn the_per_body_rebuild_test_never_rebuilds_later_than_the_per_sphere_one() {
    // Staples bent a little by flexible steps before they are frozen, so the spheres are off
    // the straight backbone and the bound has to cover that too.
    let mut w = thrown(StapleModel::Flexible);
    let mut s = Stepper::new(&w);
    s.run(&mut w, 3000);
    w.set_staple_model(StapleModel::Rigid);
    let bent = w
        .rigid
        .as_ref()
        .unwrap()
        .bounds
        .iter()
        .map(|b| b.off_backbone);
    let bent = bent.fold(0.0, f64::max);
    println!("largest sphere distance off the backbone: {bent:.3e} m");
    assert!(bent > 1e-12, "the staples should have been frozen bent");

    let mut list = tangle::neighbor::NeighborList::default();
    let mut store = w.contacts.clone();
    list.rebuild(&w.particles, w.skin, &mut store, w.rigid.as_ref());
    // Arbitrary rigid motions: a shift up to 0.3 mm and a turn up to 0.08 rad per body.
    let mut seed = 0x9e3779b97f4a7c15u64;
    let mut uniform = move || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    for trial in 0..20 {
        let mut moved = w.clone();
        let bodies = moved.rigid.as_mut().unwrap();
        for k in 0..bodies.len() {
            let shift = Vector3::new(uniform(), uniform(), uniform()) * 0.3e-3;
            let turn = Vector3::new(uniform(), uniform(), uniform()) * (0.08 / 3f64.sqrt());
            bodies.position[k] += shift;
            bodies.orientation[k] =
                nalgebra::UnitQuaternion::from_scaled_axis(turn) * bodies.orientation[k];
        }
        bodies.place_spheres(&mut moved.particles, tangle::rigid::SphereUpdate::Full);
        // The smallest skin each test still accepts, found on a 0.1 % grid.
        let threshold = |list: &mut tangle::neighbor::NeighborList, by_body: bool| {
            let bodies = by_body.then(|| moved.rigid.as_ref().unwrap());
            (1..=4000)
                .map(|k| k as f64 * 1e-6)
                .find(|&skin| {
                    !list.needs_rebuild(&moved.particles.position, &moved.staples, skin, bodies)
                })
                .expect("a skin of 4 mm holds any of these motions")
        };
        let (sphere, body) = (threshold(&mut list, false), threshold(&mut list, true));
        assert!(
            body >= sphere,
            "trial {trial}: the body test accepts {body:e} m, the spheres need {sphere:e} m"
        );
        // Tight: the vertices are exact for spheres on the backbone, so the bound exceeds the
        // true displacement by at most the bent staples' 2·sin(φ/2)·δ for each of the two
        // staples (φ ≤ 0.08 rad here), plus the 1 µm grid.
        let slack = 2.0 * (2.0 * (0.04f64).sin() * bent) + 1e-6;
        assert!(
            body <= sphere * 1.001 + slack,
            "trial {trial}: bound {body:e} m is loose against {sphere:e} m"
        );
        if trial < 3 {
            println!("trial {trial}: spheres need {sphere:.3e} m, the bodies {body:.3e} m");
        }
    }
}
