//! The segment contact path of rigid staples against the sphere path it replaces: the same
//! sphere pairs, histories and sphere loads bit for bit, the same body loads to round-off, on
//! beds of θ = 20° and 90° staples settled, vibrating and pierced by a rod.

use crate::common::*;
use crate::conservation::{Lcg, box_walls};
use nalgebra::{UnitQuaternion, Vector3};
use tangle::boundary::{Boundary, Cylinder, Motion, Shape};
use tangle::rigid::StapleModel;
use tangle::step::RigidPath;
use tangle::{Placement, Stepper, World};

/// `staples` staples of one θ dropped in a 15 mm square box (a rod through its middle when
/// `rod`), rigid, stepped by the segment path until they lie in a heap.
fn bed(theta: f64, staples: usize, seed: u64, rod: bool) -> World {
    let m = tangle::Model::paper();
    let mut w = World::new(m, default_dt(&m), 0.1e-3);
    let mut rng = Lcg(seed);
    for k in 0..staples {
        let q = UnitQuaternion::from_scaled_axis(
            Vector3::new(rng.next(), rng.next(), rng.next()) * 3.0,
        );
        let pos = Vector3::new(rng.next() * 3e-3, rng.next() * 3e-3, 6e-3 + 3e-3 * k as f64);
        w.add_staple(
            &staple(theta),
            &Placement {
                position: pos,
                orientation: q,
                velocity: Vector3::new(0.0, 0.0, -1.0),
                angular_velocity: Vector3::new(rng.next(), rng.next(), rng.next()) * 20.0,
            },
        );
    }
    box_walls(&mut w, 7.5e-3);
    if rod {
        w.add_boundary(Boundary::new(
            "rod",
            Shape::Cylinder(Cylinder::vertical(0.0, 0.0, 0.5e-3)),
            Motion::Fixed,
        ));
    }
    w.set_staple_model(StapleModel::Rigid);
    // Settled under a viscous drag (dynamic relaxation), then free again.
    w.drag = 8.0;
    let mut s = Stepper::new(&w);
    s.run(&mut w, 120_000);
    w.drag = 0.0;
    s.run(&mut w, 5_000);
    w
}

/// The container (floor and walls) vibrating vertically from now on, A = 2.5 mm, 20 Hz.
fn shake(w: &mut World) {
    let motion = Motion::Sinusoid {
        axis: Vector3::z(),
        amplitude: 2.5e-3,
        frequency: 20.0,
        start_time: w.time,
    };
    for b in w.boundaries.iter_mut().filter(|b| b.name != "rod") {
        b.motion = motion;
    }
}

/// One force evaluation of `w` by each path, from fresh steppers: every per-sphere output
/// and all contact history agree bit for bit, the body loads and reactions to round-off.
/// Returns the touching sphere pairs and boundary contacts.
fn paths_agree(w: &World, what: &str) -> (usize, usize) {
    let (mut a, mut b) = (w.clone(), w.clone());
    Stepper::with_rigid_path(&a, RigidPath::Spheres).compute_forces(&mut a);
    Stepper::with_rigid_path(&b, RigidPath::Segments).compute_forces(&mut b);
    assert_eq!(
        a.contacts, b.contacts,
        "{what}: sphere-pair lists or histories differ"
    );
    assert_eq!(
        a.wall_contacts, b.wall_contacts,
        "{what}: boundary histories differ"
    );
    assert_eq!(a.particles, b.particles, "{what}: placed spheres differ");
    assert!(a.force == b.force, "{what}: sphere forces differ");
    assert!(a.torque == b.torque, "{what}: sphere torques differ");
    // The sphere path's body loads are the sums of its sphere loads.
    let mut sums = Vec::new();
    let ra = a.rigid.as_ref().unwrap();
    ra.loads(&a.staples, &a.particles, &a.force, &a.torque, &mut sums);
    assert_eq!(
        sums, ra.loads,
        "{what}: the sphere path's loads are not its spheres' sums"
    );
    let rb = b.rigid.as_ref().unwrap();
    let weight = ra.mass[0] * 9.81;
    let arm = 12.27e-3;
    let (mut df, mut dt) = (0.0f64, 0.0f64);
    for ((fa, ta), (fb, tb)) in ra.loads.iter().zip(&rb.loads) {
        df = df.max((fa - fb).norm());
        dt = dt.max((ta - tb).norm());
    }
    let largest = ra.loads.iter().map(|l| l.0.norm()).fold(0.0, f64::max);
    println!(
        "{what}: body force differs by {:.1e} of the weight (largest load {:.1} weights), torque by {:.1e} weight·crown",
        df / weight,
        largest / weight,
        dt / (weight * arm)
    );
    assert!(
        df <= 1e-12 * largest.max(weight),
        "{what}: body forces differ by {df:e} N"
    );
    assert!(
        dt <= 1e-12 * largest.max(weight) * arm,
        "{what}: body torques differ by {dt:e} N m"
    );
    for (fa, fb) in a.boundary_force.iter().zip(&b.boundary_force) {
        assert!(
            (fa - fb).norm() <= 1e-12 * fa.norm().max(weight),
            "{what}: reactions differ"
        );
    }
    // One step under drag from the same state: the spheres' loads (drag at the evaluation's
    // velocities) are again the same bits, though the bodies' kicks differ at round-off.
    let (mut a, mut b) = (w.clone(), w.clone());
    a.drag = 5.0;
    b.drag = 5.0;
    Stepper::with_rigid_path(&a, RigidPath::Spheres).step(&mut a);
    Stepper::with_rigid_path(&b, RigidPath::Segments).step(&mut b);
    assert_eq!(
        a.particles.position, b.particles.position,
        "{what}: drifts differ"
    );
    assert!(
        a.force == b.force && a.torque == b.torque,
        "{what}: loads under drag differ"
    );
    let touching = a
        .contacts
        .partner
        .iter()
        .enumerate()
        .filter(|&(k, _)| a.contacts.shear[k] != Vector3::zeros())
        .count();
    let walls = a
        .wall_contacts
        .iter()
        .flatten()
        .filter(|s| s.boundary != u32::MAX)
        .count();
    (touching, walls)
}

fn settled_and_vibrating(theta: f64, rod: bool) {
    let mut w = bed(theta, 40, 3 + theta as u64, rod);
    let (pairs, walls) = paths_agree(&w, &format!("θ = {theta}°, settled"));
    assert!(
        pairs > 40 && walls > 40,
        "too few contacts to test: {pairs} pairs, {walls} walls"
    );
    shake(&mut w);
    let mut s = Stepper::new(&w);
    for k in 0..3 {
        s.run(&mut w, 2_500);
        paths_agree(
            &w,
            &format!("θ = {theta}°, vibrating, {} steps", 2_500 * (k + 1)),
        );
    }
}

#[test]
fn segment_path_agrees_with_sphere_path_theta_90() {
    settled_and_vibrating(90.0, false);
}

#[test]
fn segment_path_agrees_with_sphere_path_theta_20() {
    settled_and_vibrating(20.0, false);
}

#[test]
fn segment_path_agrees_with_sphere_path_around_a_rod() {
    settled_and_vibrating(90.0, true);
}

#[test]
fn segment_path_resumes_bit_identically_from_its_loads() {
    // A stepper made anew at a state (as after a checkpoint) continues exactly as the one
    // that stepped there: it kicks with the stored body loads.
    let mut w = bed(20.0, 30, 5, false);
    shake(&mut w);
    let mut again = w.clone();
    let mut s = Stepper::new(&w);
    s.run(&mut w, 700);
    s.run(&mut w, 700);
    Stepper::new(&again).run(&mut again, 700);
    Stepper::new(&again).run(&mut again, 700);
    assert_eq!(w.particles, again.particles);
    assert_eq!(w.rigid, again.rigid);
    assert!(w.force == again.force && w.boundary_force == again.boundary_force);
    assert_eq!(w.wall_contacts, again.wall_contacts);
    // The lists were rebuilt at other steps, so they hold other pairs that do not touch;
    // the touching ones and their histories are the same.
    assert_eq!(touching(&w), touching(&again));
    assert!(!touching(&w).is_empty());
}

/// The touching sphere pairs (first, second, tangential history).
fn touching(w: &World) -> Vec<(usize, u32, Vector3<f64>)> {
    let c = &w.contacts;
    (0..w.particles.len())
        .flat_map(|i| {
            (c.first[i] as usize..c.first[i + 1] as usize)
                .filter(|&k| c.shear[k] != Vector3::zeros())
                .map(move |k| (i, c.partner[k], c.shear[k]))
        })
        .collect()
}

/// The same comparison on stored states (a 1,000-staple bed, say), by hand:
/// `TANGLE_STATES=a.h5,b.h5 cargo test --release --test engine stored_state -- --ignored`.
#[test]
#[ignore]
fn stored_state_paths_agree() {
    let states =
        std::env::var("TANGLE_STATES").expect("set TANGLE_STATES to comma-separated state files");
    for path in states.split(',') {
        let mut w = tangle::checkpoint::read_state(std::path::Path::new(path))
            .unwrap()
            .world;
        let (p, wl) = paths_agree(&w, path);
        println!("{path}: {p} touching pairs, {wl} wall contacts");
        shake(&mut w);
        Stepper::new(&w).run(&mut w, 2000);
        let (p, wl) = paths_agree(&w, path);
        println!("{path} vibrating 2000 steps: {p} touching pairs, {wl} wall contacts");
    }
}

#[test]
fn segment_path_is_bit_identical_for_1_2_and_3_threads() {
    // Enough bodies and pairs that every pass of the segment path splits into several tasks.
    // A settled bed whose container starts to vibrate: contacts open and close.
    let mut start = bed(20.0, 40, 17, false);
    shake(&mut start);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut w = start.clone();
            let mut s = Stepper::new(&w);
            s.run(&mut w, 500);
            w
        })
    };
    let one = run(1);
    let n = touching(&one).len();
    assert!(n > 40, "too few contacts to test: {n}");
    for threads in [2, 3] {
        let other = run(threads);
        assert_eq!(
            one.particles, other.particles,
            "{threads} threads: spheres differ"
        );
        assert_eq!(one.rigid, other.rigid, "{threads} threads: bodies differ");
        assert_eq!(
            one.contacts, other.contacts,
            "{threads} threads: contacts differ"
        );
        assert_eq!(one.wall_contacts, other.wall_contacts);
        assert!(one.force == other.force && one.boundary_force == other.boundary_force);
    }
}

#[test]
fn every_sphere_list_the_segment_path_builds_is_the_sphere_paths() {
    // At each rebuild of a stepper that keeps going (lists rebuilt when its own tests say so,
    // the segment list reused or not), the sphere-pair list is exactly what the sphere path's
    // cell list finds at the same positions: every pair within r_i + r_j + skin.
    let mut w = bed(20.0, 40, 23, false);
    shake(&mut w);
    // One staple thrown across the bed: it outruns the segment list's margin while the rest
    // still rebuild the sphere list from it.
    let b = w.rigid.as_mut().unwrap();
    let top = (0..b.len())
        .max_by(|&x, &y| b.position[x].z.total_cmp(&b.position[y].z))
        .unwrap();
    b.velocity[top] = Vector3::new(-3.0, 1.0, -0.5);
    let mut s = Stepper::new(&w);
    let (mut checked, mut reused) = (0, 0);
    for _ in 0..3_000 {
        let (lists, segments) = (s.neighbors.rebuilds, s.segments.segment_builds);
        s.step(&mut w);
        if s.neighbors.rebuilds == lists {
            continue;
        }
        let mut c = w.clone();
        tangle::neighbor::NeighborList::default().rebuild(
            &c.particles,
            c.skin,
            &mut c.contacts,
            c.rigid.as_ref(),
        );
        assert_eq!(
            c.contacts.first, w.contacts.first,
            "rebuild {checked}: rows differ"
        );
        assert_eq!(
            c.contacts.partner, w.contacts.partner,
            "rebuild {checked}: pairs differ"
        );
        checked += 1;
        reused += (s.segments.segment_builds == segments) as usize;
    }
    println!("{checked} sphere-list rebuilds checked, {reused} from a reused segment list");
    assert!(
        checked > 20 && reused > 10,
        "{checked} rebuilds, {reused} reused"
    );
}
