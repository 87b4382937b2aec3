//! Reading a state file back: the meta data alone (to probe a file cheaply) or the whole world,
//! checked against the schema, ready to step on bit-identically.

use super::state::{LEGACY_SERIES, SERIES_KIND, Series, StateFile, StateMeta, h5err};
use super::{CheckpointError, SCHEMA_VERSION};
use crate::bond::{Bond, BondStiffness};
use crate::boundary::Boundary;
use crate::geometry::StapleShape;
use crate::model::Model;
use crate::world::{ContactStore, Particles, Staples, WALL_SLOTS, WallSlot, World};
use hdf5::types::VarLenUnicode;
use hdf5::{Group, H5Type};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use ndarray::Array2;
use std::path::Path;

fn read_vec3(g: &Group, name: &str) -> hdf5::Result<Vec<Vector3<f64>>> {
    let a = g.dataset(name)?.read_2d::<f64>()?;
    Ok(a.rows()
        .into_iter()
        .map(|r| Vector3::new(r[0], r[1], r[2]))
        .collect())
}

fn read_quat(g: &Group, name: &str) -> hdf5::Result<Vec<UnitQuaternion<f64>>> {
    let a = g.dataset(name)?.read_2d::<f64>()?;
    // Stored normalised; wrap without renormalising so the bits round-trip.
    Ok(a.rows()
        .into_iter()
        .map(|r| UnitQuaternion::new_unchecked(Quaternion::new(r[0], r[1], r[2], r[3])))
        .collect())
}

fn read_1<T: H5Type>(g: &Group, name: &str) -> hdf5::Result<Vec<T>> {
    g.dataset(name)?.read_raw::<T>()
}

/// Rigid bodies as [`super::state`] writes them (their bounds are set by the caller).
fn read_bodies(g: &Group) -> hdf5::Result<crate::rigid::RigidBodies> {
    let frozen: Vec<u8> = read_1(g, "frozen")?;
    let mut r = crate::rigid::RigidBodies {
        position: read_vec3(g, "position")?,
        orientation: read_quat(g, "orientation")?,
        velocity: read_vec3(g, "velocity")?,
        angular_momentum: read_vec3(g, "angular_momentum")?,
        mass: read_1(g, "mass")?,
        principal_inertia: read_vec3(g, "principal_inertia")?,
        frozen: frozen.iter().map(|&b| b != 0).collect(),
        offset: read_vec3(g, "sphere_offset")?,
        sphere_orientation: read_quat(g, "sphere_orientation")?,
        loads: Vec::new(),
        bounds: Vec::new(),
    };
    // Body loads are stored since the segment contact path; older states sum them from the
    // spheres when stepping resumes.
    if g.link_exists("force") && g.link_exists("torque") {
        let (f, t) = (read_vec3(g, "force")?, read_vec3(g, "torque")?);
        if f.len() == r.len() && t.len() == r.len() {
            r.loads = f.into_iter().zip(t).collect();
        }
    }
    Ok(r)
}

fn read_attr_str(loc: &hdf5::Location, name: &str) -> hdf5::Result<String> {
    Ok(loc
        .attr(name)?
        .read_scalar::<VarLenUnicode>()?
        .as_str()
        .to_string())
}

/// Opens a state file, rejecting incomplete files and other schema versions.
fn open_checked(path: &Path) -> Result<hdf5::File, CheckpointError> {
    let invalid = |message: String| CheckpointError::Invalid {
        path: path.display().to_string(),
        message,
    };
    let f = hdf5::File::open(path).map_err(h5err(path))?;
    let complete = f
        .attr("complete")
        .and_then(|a| a.read_scalar::<u8>())
        .unwrap_or(0);
    if complete != 1 {
        return Err(invalid(
            "incomplete state file (no `complete` attribute): it was being written when the run stopped".into(),
        ));
    }
    let version = f
        .attr("schema_version")
        .and_then(|a| a.read_scalar::<u32>())
        .map_err(h5err(path))?;
    if version != SCHEMA_VERSION {
        return Err(invalid(format!(
            "schema_version {version}, this tangle reads {SCHEMA_VERSION}: rerun the stage with this version or use the tangle that wrote it"
        )));
    }
    Ok(f)
}

fn read_meta_from(f: &hdf5::File) -> hdf5::Result<StateMeta> {
    Ok(StateMeta {
        stage: read_attr_str(f, "stage")?,
        theta_deg: f.attr("theta_deg")?.read_scalar()?,
        seed: f.attr("seed")?.read_scalar()?,
        cycles: f.attr("cycles")?.read_scalar()?,
        extension_ratio: f.attr("extension_ratio")?.read_scalar()?,
        config: read_attr_str(f, "config")?,
        config_hash: read_attr_str(f, "config_hash")?,
    })
}

/// Reads a state file, rejecting incomplete files and other schema versions.
pub fn read_state(path: &Path) -> Result<StateFile, CheckpointError> {
    let invalid = |message: String| CheckpointError::Invalid {
        path: path.display().to_string(),
        message,
    };
    let f = open_checked(path)?;
    read_body(&f)
        .map_err(h5err(path))
        .and_then(|r| r.map_err(invalid))
}

type Body = Result<StateFile, String>;

fn read_body(f: &hdf5::File) -> hdf5::Result<Body> {
    let num = |name: &str| -> hdf5::Result<f64> { f.attr(name)?.read_scalar::<f64>() };
    let int = |name: &str| -> hdf5::Result<u64> { f.attr(name)?.read_scalar::<u64>() };
    let model: Model = match serde_json::from_str(&read_attr_str(f, "model")?) {
        Ok(m) => m,
        Err(e) => return Ok(Err(format!("attribute `model` does not parse: {e}"))),
    };
    let meta = read_meta_from(f)?;
    let g = f.group("particles")?;
    let frozen: Vec<u8> = read_1(&g, "frozen")?;
    let particles = Particles {
        position: read_vec3(&g, "position")?,
        velocity: read_vec3(&g, "velocity")?,
        orientation: read_quat(&g, "orientation")?,
        angular_velocity: read_vec3(&g, "angular_velocity")?,
        radius: read_1(&g, "radius")?,
        mass: read_1(&g, "mass")?,
        inertia: read_1(&g, "inertia")?,
        staple: read_1(&g, "staple")?,
        frozen: frozen.iter().map(|&b| b != 0).collect(),
        external_force: read_vec3(&g, "external_force")?,
        external_torque: read_vec3(&g, "external_torque")?,
    };
    let force = read_vec3(&g, "force")?;
    let torque = read_vec3(&g, "torque")?;
    let n = particles.len();

    let g = f.group("staples")?;
    let shapes: Vec<StapleShape> = match serde_json::from_str(&read_attr_str(&g, "shapes")?) {
        Ok(s) => s,
        Err(e) => {
            return Ok(Err(format!(
                "attribute `staples.shapes` does not parse: {e}"
            )));
        }
    };
    let staples = Staples {
        first_sphere: read_1(&g, "first_sphere")?,
        shape: read_1(&g, "shape")?,
        shapes,
    };

    let g = f.group("bonds")?;
    let (bi, bj): (Vec<u32>, Vec<u32>) = (read_1(&g, "i")?, read_1(&g, "j")?);
    let rest: Vec<f64> = read_1(&g, "rest_length")?;
    let (di, dj) = (read_vec3(&g, "rest_dir_i")?, read_vec3(&g, "rest_dir_j")?);
    let rel = read_quat(&g, "rest_relative")?;
    let k = g.dataset("stiffness")?.read_2d::<f64>()?;
    let c = g.dataset("damping")?.read_2d::<f64>()?;
    let k4 = |a: &Array2<f64>, r: usize| BondStiffness {
        axial: a[[r, 0]],
        shear: a[[r, 1]],
        bending: a[[r, 2]],
        torsion: a[[r, 3]],
    };
    let bonds: Vec<Bond> = (0..bi.len())
        .map(|r| Bond {
            i: bi[r],
            j: bj[r],
            rest_length: rest[r],
            rest_dir_i: di[r],
            rest_dir_j: dj[r],
            rest_relative: rel[r],
            stiffness: k4(&k, r),
            damping: k4(&c, r),
        })
        .collect();

    let g = f.group("contacts")?;
    let contacts = ContactStore {
        first: read_1(&g, "first")?,
        partner: read_1(&g, "partner")?,
        shear: read_vec3(&g, "shear")?,
    };

    let g = f.group("walls")?;
    let slot_b = g.dataset("slot_boundary")?.read_2d::<u32>()?;
    let slot_s = read_vec3(&g, "slot_shear")?;
    if slot_b.nrows() != n || slot_s.len() != n * WALL_SLOTS {
        return Ok(Err("walls/slot_* do not match the sphere count".into()));
    }
    let wall_contacts = (0..n)
        .map(|i| {
            std::array::from_fn(|s| WallSlot {
                boundary: slot_b[[i, s]],
                shear: slot_s[i * WALL_SLOTS + s],
            })
        })
        .collect();

    let g = f.group("boundaries")?;
    let mut boundaries: Vec<Boundary> =
        match serde_json::from_str(&read_attr_str(&g, "definition")?) {
            Ok(b) => b,
            Err(e) => {
                return Ok(Err(format!(
                    "attribute `boundaries.definition` does not parse: {e}"
                )));
            }
        };
    // States written before boundaries carried roles: the names the stages gave them then.
    if !g.attr_names()?.iter().any(|a| a == "roles") {
        for b in &mut boundaries {
            b.role = crate::boundary::BoundaryRole::of_legacy_name(&b.name);
        }
    }
    let boundary_force = read_vec3(&g, "force")?;

    let bodies_fit = |r: &crate::rigid::RigidBodies| {
        r.len() == staples.len() && r.offset.len() == n && r.sphere_orientation.len() == n
    };
    let rigid = if f.link_exists("rigid") {
        let r = read_bodies(&f.group("rigid")?)?;
        if !bodies_fit(&r) {
            return Ok(Err(
                "rigid/* do not match the staple and sphere counts".into()
            ));
        }
        Some(r)
    } else {
        None
    };
    let adaptive = if f.link_exists("adaptive") {
        let g = f.group("adaptive")?;
        let bodies = read_bodies(&g)?;
        let flexible: Vec<u8> = read_1(&g, "flexible")?;
        let quiet: Vec<u32> = read_1(&g, "quiet")?;
        if !bodies_fit(&bodies) || flexible.len() != staples.len() || quiet.len() != staples.len() {
            return Ok(Err(
                "adaptive/* do not match the staple and sphere counts".into()
            ));
        }
        let reference = if g.link_exists("reference_moment") {
            read_vec3(&g, "reference_moment")?
        } else {
            Vec::new()
        };
        if !reference.is_empty() && reference.len() != n {
            return Ok(Err(
                "adaptive/reference_moment does not match the sphere count".into(),
            ));
        }
        let criterion = if g.attr_names()?.iter().any(|a| a == "criterion") {
            match read_attr_str(&g, "criterion")?.as_str() {
                "load_change" => crate::adaptive::Criterion::LoadChange,
                "load" => crate::adaptive::Criterion::Load,
                other => {
                    return Ok(Err(format!(
                        "adaptive.criterion = {other:?} is neither load nor load_change"
                    )));
                }
            }
        } else {
            crate::adaptive::Criterion::Load
        };
        let num = |name: &str| -> hdf5::Result<f64> { g.attr(name)?.read_scalar::<f64>() };
        let count = |name: &str| -> hdf5::Result<u64> { g.attr(name)?.read_scalar::<u64>() };
        let small = |name: &str| -> hdf5::Result<u32> { g.attr(name)?.read_scalar::<u32>() };
        Some(crate::adaptive::Adaptive {
            params: crate::adaptive::AdaptiveParams {
                flexible_above: num("flexible_above")?,
                rigid_below: num("rigid_below")?,
                quiet_checks: small("quiet_checks")?,
                check_every: small("check_every")?,
                criterion,
            },
            bodies,
            flexible: flexible.iter().map(|&b| b != 0).collect(),
            quiet,
            wire_stiffness: (num("bending_stiffness")?, num("torsional_stiffness")?),
            lengths: (num("wire_diameter")?, num("lever_arm")?),
            since_check: small("since_check")?,
            to_flexible: count("to_flexible")?,
            to_rigid: count("to_rigid")?,
            kinetic_energy_dropped: num("kinetic_energy_dropped")?,
            deflection: Vec::new(),
            reference,
            moments: Vec::new(),
        })
    } else {
        None
    };

    let mut series = Vec::new();
    for group in f.member_names()? {
        let Ok(g) = f.group(&group) else { continue };
        let marked = g
            .attr("kind")
            .and_then(|a| a.read_scalar::<VarLenUnicode>())
            .is_ok_and(|k| k.as_str() == SERIES_KIND);
        if marked || LEGACY_SERIES.contains(&group.as_str()) {
            let mut s = Series {
                group,
                columns: Vec::new(),
            };
            for name in g.member_names()? {
                let ds = g.dataset(&name)?;
                let units = ds
                    .attr("units")
                    .and_then(|a| a.read_scalar::<VarLenUnicode>())
                    .map(|u| u.as_str().to_string())
                    .unwrap_or_default();
                s.columns.push((name, units, ds.read_raw::<f64>()?));
            }
            series.push(s);
        }
    }
    if particles.velocity.len() != n
        || particles.radius.len() != n
        || force.len() != n
        || staples.first_sphere.last().copied().unwrap_or(0) as usize != n
    {
        return Ok(Err("particle datasets have inconsistent lengths".into()));
    }
    let rigid = rigid.map(|mut r| {
        r.set_bounds(&staples, &particles.radius);
        r
    });
    let world = World {
        model,
        particles,
        staples,
        bonds,
        boundaries,
        contacts,
        wall_contacts,
        boundary_force,
        force,
        torque,
        forces_current: f.attr("forces_current")?.read_scalar::<u8>()? != 0,
        dt: num("dt")?,
        skin: num("skin")?,
        drag: num("drag")?,
        time: num("time")?,
        step: int("step")?,
        max_bond_strain: num("max_bond_strain")?,
        rigid,
        adaptive,
    };
    Ok(Ok(StateFile {
        world,
        meta,
        series,
    }))
}

/// Reads only the root attributes of a state file (cheap validity and identity check).
pub fn read_meta(path: &Path) -> Result<StateMeta, CheckpointError> {
    let f = open_checked(path)?;
    read_meta_from(&f).map_err(h5err(path))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::checkpoint::state::write_state;

    fn test_meta() -> StateMeta {
        StateMeta {
            stage: "pluviation".into(),
            theta_deg: 90.0,
            seed: 1,
            cycles: 0,
            extension_ratio: 0.0,
            config: "{}".into(),
            config_hash: "0".into(),
        }
    }

    #[test]
    fn non_finite_state_is_refused_and_nothing_is_written() {
        let mut w = World::new(Model::paper(), 1e-7, 1e-4);
        w.add_sphere(
            Vector3::new(0.0, 0.0, 1e-3),
            Vector3::zeros(),
            2.25e-4,
            5e-7,
        );
        w.particles.velocity[0].x = f64::NAN;
        let dir = std::env::temp_dir().join(format!("tangle-nan-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("bad.h5");
        let meta = test_meta();
        let e = write_state(&path, &w, &meta, &[]).unwrap_err().to_string();
        assert!(e.contains("non-finite") && e.contains("sphere 0"), "{e}");
        assert!(!path.exists() && !path.with_extension("h5.tmp").exists());
    }

    #[test]
    fn state_round_trips_bit_for_bit() {
        round_trip(crate::rigid::StapleModel::Flexible);
    }

    #[test]
    fn rigid_state_round_trips_bit_for_bit() {
        round_trip(crate::rigid::StapleModel::Rigid);
    }

    #[test]
    fn adaptive_state_round_trips_and_steps_on_bit_for_bit() {
        adaptive_round_trip(crate::adaptive::Criterion::Load);
    }

    #[test]
    fn adaptive_state_of_the_load_change_criterion_round_trips_and_steps_on_bit_for_bit() {
        adaptive_round_trip(crate::adaptive::Criterion::LoadChange);
    }

    fn adaptive_round_trip(criterion: crate::adaptive::Criterion) {
        // Two staples, one flexible and one rigid, falling and spinning; stored mid-way
        // between checks, so the counters matter too.
        let mut w = World::new(Model::paper(), 1e-7, 1e-4);
        let shape = crate::geometry::StapleGeometry::default().build().unwrap();
        for x in [-10e-3, 10e-3] {
            w.add_staple(
                &shape,
                &crate::world::Placement {
                    position: Vector3::new(x, 0.0, 5e-3),
                    orientation: UnitQuaternion::from_scaled_axis(Vector3::new(0.3, 0.2, x)),
                    velocity: Vector3::new(0.1, 0.0, -0.2),
                    angular_velocity: Vector3::new(1.0, 2.0, 3.0),
                },
            );
        }
        let params = crate::adaptive::AdaptiveParams {
            criterion,
            ..Default::default()
        };
        w.make_adaptive(params, 5).unwrap();
        w.adaptive.as_mut().unwrap().flexible[1] = true;
        crate::Stepper::new(&w).run(&mut w, 57);
        let dir = std::env::temp_dir().join(format!(
            "tangle-rt-adaptive-{criterion:?}-{}",
            std::process::id()
        ));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("rt.h5");
        write_state(&path, &w, &test_meta(), &[]).unwrap();
        let mut a = w.clone();
        let mut b = read_state(&path).unwrap().world;
        let (x, y) = (a.adaptive.as_ref().unwrap(), b.adaptive.as_ref().unwrap());
        assert_eq!(x.bodies, y.bodies);
        assert_eq!(
            (&x.flexible, &x.quiet, x.since_check),
            (&y.flexible, &y.quiet, y.since_check)
        );
        assert_eq!(
            (x.params, x.wire_stiffness, x.lengths),
            (y.params, y.wire_stiffness, y.lengths)
        );
        assert_eq!(x.since_check, 7);
        assert_eq!(x.reference, y.reference);
        let referenced = criterion == crate::adaptive::Criterion::LoadChange;
        assert_eq!(
            !x.reference.is_empty(),
            referenced,
            "references only with load_change"
        );
        crate::Stepper::new(&a).run(&mut a, 200);
        crate::Stepper::new(&b).run(&mut b, 200);
        assert_eq!(
            a.particles, b.particles,
            "a reloaded state steps on bit-identically"
        );
        assert_eq!(a.adaptive.unwrap().flexible, b.adaptive.unwrap().flexible);
        let _ = std::fs::remove_dir_all(&dir);
    }

    fn round_trip(model: crate::rigid::StapleModel) {
        let mut w = World::new(Model::paper(), 1e-7, 1e-4);
        let shape = crate::geometry::StapleGeometry::default().build().unwrap();
        let q = UnitQuaternion::from_scaled_axis(Vector3::new(0.3, 0.2, -0.1));
        w.add_staple(
            &shape,
            &crate::world::Placement {
                position: Vector3::new(0.0, 0.0, 5e-3),
                orientation: q,
                velocity: Vector3::new(0.1, 0.0, -0.2),
                angular_velocity: Vector3::new(1.0, 2.0, 3.0),
            },
        );
        let mut s = crate::Stepper::new(&w);
        s.run(&mut w, 50);
        w.set_staple_model(model);
        crate::Stepper::new(&w).run(&mut w, 50);
        let dir = std::env::temp_dir().join(format!("tangle-rt-{model:?}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("rt.h5");
        let meta = test_meta();
        write_state(&path, &w, &meta, &[]).unwrap();
        let back = read_state(&path).unwrap();
        let mut a = w.clone();
        let mut b = back.world;
        assert_eq!(b.step, a.step);
        assert_eq!(b.rigid, a.rigid);
        assert_eq!(b.staple_model(), model);
        crate::Stepper::new(&a).run(&mut a, 100);
        crate::Stepper::new(&b).run(&mut b, 100);
        let bits = |w: &World| {
            w.particles
                .position
                .iter()
                .chain(&w.particles.velocity)
                .flat_map(|v| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>())
                .collect::<Vec<_>>()
        };
        assert!(
            bits(&a) == bits(&b),
            "a reloaded state steps on bit-identically"
        );
    }
}
