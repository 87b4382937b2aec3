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
