//! Writing one state file (atomically), and the types a state file holds.

use super::{CheckpointError, SCHEMA_VERSION};
use crate::bond::BondStiffness;
use crate::world::{ContactStore, WALL_SLOTS, World};
use hdf5::types::VarLenUnicode;
use hdf5::{Group, H5Type};
use nalgebra::{UnitQuaternion, Vector3};
use ndarray::{Array1, Array2};
use std::path::Path;

/// What a state file says about where it stands in the protocol.
#[derive(Debug, Clone, PartialEq)]
pub struct StateMeta {
    /// Stage that produced it: `pluviation`, `vibration`, `vibration_checkpoint`, `pull`, `pull_snapshot`.
    pub stage: String,
    /// Crown–leg angle of the job, degrees.
    pub theta_deg: f64,
    /// Realisation seed of the job.
    pub seed: u64,
    /// Vibration cycles applied to this state.
    pub cycles: u64,
    /// Normalised pull extension u/L (0 outside the pull).
    pub extension_ratio: f64,
    /// The job's resolved configuration (JSON).
    pub config: String,
    /// Hash of the configuration that determines this stage's result.
    pub config_hash: String,
}

/// Value of the `kind` attribute that marks a root group as a stage's series.
pub const SERIES_KIND: &str = "series";

/// Series groups of files written before groups were marked.
pub(super) const LEGACY_SERIES: [&str; 3] = ["pluviation", "vibration", "pull"];

/// A named group of 1-D series with units: a stage's record ([`crate::stage::Record`]).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Series {
    /// Group name: the stage's (`pluviation`, `vibration`, `pull`, …).
    pub group: String,
    /// (dataset name, units, values).
    pub columns: Vec<(String, String, Vec<f64>)>,
}

impl Series {
    /// The column called `name`, if present.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.columns
            .iter()
            .find(|c| c.0 == name)
            .map(|c| c.2.as_slice())
    }
}

/// Everything read back from a state file.
#[derive(Debug, Clone)]
pub struct StateFile {
    /// The world, ready to step on bit-identically.
    pub world: World,
    /// Where it stands.
    pub meta: StateMeta,
    /// Its series.
    pub series: Vec<Series>,
}

/// The contact history as stored: only the pairs that carry one (nonzero tangential spring).
/// The live store also lists pairs within the neighbour skin that do not touch (their spring is
/// zero: it is reset when a contact opens), and which of those it lists depends on when the
/// neighbour list was last rebuilt; a resumed run rebuilds at once and takes the history from
/// these pairs. So the stored state is the same whenever the run was interrupted.
fn canonical_contacts(c: &ContactStore) -> ContactStore {
    let n = c.first.len().saturating_sub(1);
    let mut out = ContactStore {
        first: Vec::with_capacity(n + 1),
        partner: Vec::new(),
        shear: Vec::new(),
    };
    out.first.push(0);
    for i in 0..n {
        for k in c.first[i] as usize..c.first[i + 1] as usize {
            if c.shear[k] != Vector3::zeros() {
                out.partner.push(c.partner[k]);
                out.shear.push(c.shear[k]);
            }
        }
        out.first.push(out.partner.len() as u32);
    }
    out
}

pub(super) fn h5err(path: &Path) -> impl Fn(hdf5::Error) -> CheckpointError + '_ {
    move |e| CheckpointError::Hdf5 {
        path: path.display().to_string(),
        message: tidy(&e.to_string()),
    }
}

/// HDF5's message for a failed operation cut to what a user can act on: its first clause, and
/// for a failed system call the operating system's cause with a hint (the raw message also
/// carries buffer addresses, byte counts and a time stamp over several lines).
fn tidy(message: &str) -> String {
    let head = message
        .split(": time = ")
        .next()
        .unwrap_or(message)
        .lines()
        .next()
        .unwrap_or("")
        .trim();
    let errno = |key: &str| {
        let rest = &message[message.find(key)? + key.len()..];
        Some(rest[..rest.find([',', '\''])?].trim().to_string())
    };
    let (Some(code), Some(cause)) = (errno("errno = "), errno("error message = '")) else {
        return head.to_string();
    };
    let hint = match code.as_str() {
        "28" => " (the disk is full: free space, or choose another --out)",
        "122" => " (over the disk quota: free space, or choose another --out)",
        "30" => " (the file system is read-only)",
        "27" => " (over the file size limit: see `ulimit -f`)",
        "13" => " (no permission to write there)",
        _ => "",
    };
    format!("{head}: {cause}, errno {code}{hint}")
}

fn vls(s: &str) -> VarLenUnicode {
    s.parse().expect("strings without NUL")
}

fn attr_str(loc: &hdf5::Location, name: &str, value: &str) -> hdf5::Result<()> {
    loc.new_attr::<VarLenUnicode>()
        .create(name)?
        .write_scalar(&vls(value))
}

fn attr_num<T: H5Type>(loc: &hdf5::Location, name: &str, value: T) -> hdf5::Result<()> {
    loc.new_attr::<T>().create(name)?.write_scalar(&value)
}

/// A dataset builder that checksums its data (Fletcher-32, verified by HDF5 on every read, so a
/// damaged file is refused instead of read as garbage numbers); a checksum needs a chunked
/// layout, one chunk for the whole dataset. Empty datasets cannot be chunked and carry none.
fn checked(g: &Group, shape: &[usize]) -> hdf5::DatasetBuilder {
    let mut b = g.new_dataset_builder();
    if shape.iter().all(|&n| n > 0) {
        b = b.chunk(shape.to_vec()).fletcher32();
    }
    b
}

fn ds1<T: H5Type + Clone>(g: &Group, name: &str, data: &[T], units: &str) -> hdf5::Result<()> {
    let arr = Array1::from_iter(data.iter().cloned());
    let ds = checked(g, &[data.len()]).with_data(&arr).create(name)?;
    attr_str(&ds, "units", units)
}

fn ds2(
    g: &Group,
    name: &str,
    rows: usize,
    cols: usize,
    flat: Vec<f64>,
    units: &str,
) -> hdf5::Result<()> {
    let arr = Array2::from_shape_vec((rows, cols), flat).expect("shape matches");
    let ds = checked(g, &[rows, cols]).with_data(&arr).create(name)?;
    attr_str(&ds, "units", units)
}

fn vec3s(g: &Group, name: &str, v: &[Vector3<f64>], units: &str) -> hdf5::Result<()> {
    ds2(
        g,
        name,
        v.len(),
        3,
        v.iter().flat_map(|x| [x.x, x.y, x.z]).collect(),
        units,
    )
}

fn quats(g: &Group, name: &str, q: &[UnitQuaternion<f64>]) -> hdf5::Result<()> {
    ds2(
        g,
        name,
        q.len(),
        4,
        q.iter().flat_map(|q| [q.w, q.i, q.j, q.k]).collect(),
        "1",
    )
}

/// Writes `world` with `meta` and `series` to `path` atomically (temporary file, sync, rename).
/// A state with NaN or infinite values is refused and nothing is written.
pub fn write_state(
    path: &Path,
    world: &World,
    meta: &StateMeta,
    series: &[Series],
) -> Result<(), CheckpointError> {
    // An unstable run must never be saved (the engine's watch usually stops it first).
    if let Some((i, what)) = crate::watch::first_non_finite(world) {
        return Err(CheckpointError::Invalid {
            path: path.display().to_string(),
            message: format!(
                "refusing to write a non-finite state: {what} of sphere {i} (staple {}) at step {}, t = {} s; \
                 the run became unstable — try a smaller time step",
                world.particles.staple[i], world.step, world.time
            ),
        });
    }
    write_atomically(path, None, world, meta, series)
}

/// Writes a checkpoint to `path` as [`write_state`] does, first moving the checkpoint it replaces
/// to [`previous_checkpoint`]`(path)`: should the newest one be found damaged, a run resumes
/// from the one before. A kill between the two renames leaves only the previous one, which is
/// what a resume then uses.
pub fn write_checkpoint(
    path: &Path,
    world: &World,
    meta: &StateMeta,
    series: &[Series],
) -> Result<(), CheckpointError> {
    write_atomically(path, Some(&previous_checkpoint(path)), world, meta, series)
}

/// Where [`write_checkpoint`] keeps the checkpoint before the newest: `<stem>checkpoint.h5` →
/// `<stem>previous_checkpoint.h5`.
pub fn previous_checkpoint(path: &Path) -> std::path::PathBuf {
    let name = path
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    let stem = name.strip_suffix("checkpoint.h5").unwrap_or(&name);
    path.with_file_name(format!("{stem}previous_checkpoint.h5"))
}

/// The temporary file a state is written to before its rename.
fn temporary(path: &Path) -> std::path::PathBuf {
    path.with_extension("h5.tmp")
}

fn write_atomically(
    path: &Path,
    keep_previous: Option<&Path>,
    world: &World,
    meta: &StateMeta,
    series: &[Series],
) -> Result<(), CheckpointError> {
    let tmp = temporary(path);
    let _ = std::fs::remove_file(&tmp);
    let io = |source| CheckpointError::Io {
        path: path.display().to_string(),
        source,
    };
    let written = write_file(&tmp, world, meta, series)
        .map_err(h5err(path))
        .and_then(|()| {
            std::fs::File::open(&tmp)
                .and_then(|f| f.sync_all())
                .map_err(io)
        });
    if let Err(e) = written {
        // A full disk or a quota is where writes fail: give back the space of the partial file.
        let _ = std::fs::remove_file(&tmp);
        return Err(e);
    }
    if let Some(prev) = keep_previous.filter(|_| path.exists()) {
        std::fs::rename(path, prev).map_err(io)?;
    }
    std::fs::rename(&tmp, path).map_err(io)?;
    if let Some(dir) = path.parent() {
        // Make the renames themselves durable.
        let _ = std::fs::File::open(dir).and_then(|d| d.sync_all());
    }
    Ok(())
}

/// Writes the state a numerical failure left behind, NaN and all, for diagnosis: same layout as a
/// checkpoint plus a root attribute `failure` (the message). Never a checkpoint: runs do not
/// resume from it and its name (`failure_<stage>.h5`) matches no stage output.
pub fn write_diagnostic(
    path: &Path,
    world: &World,
    meta: &StateMeta,
    failure: &str,
) -> Result<(), CheckpointError> {
    let tmp = temporary(path);
    let _ = std::fs::remove_file(&tmp);
    (|| -> hdf5::Result<()> {
        write_file(&tmp, world, meta, &[])?;
        let f = hdf5::File::open_rw(&tmp)?;
        let text: hdf5::types::VarLenUnicode = failure
            .parse()
            .map_err(|e: hdf5::types::StringError| hdf5::Error::from(e.to_string().as_str()))?;
        f.new_attr::<hdf5::types::VarLenUnicode>()
            .create("failure")?
            .write_scalar(&text)?;
        Ok(())
    })()
    .map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        h5err(path)(e)
    })?;
    std::fs::rename(&tmp, path).map_err(|source| CheckpointError::Io {
        path: path.display().to_string(),
        source,
    })
}

/// The datasets of rigid bodies (a rigid world's `rigid/`, an adaptive one's `adaptive/`).
fn write_bodies(g: &Group, r: &crate::rigid::RigidBodies) -> hdf5::Result<()> {
    vec3s(g, "position", &r.position, "m")?;
    quats(g, "orientation", &r.orientation)?;
    vec3s(g, "velocity", &r.velocity, "m/s")?;
    vec3s(g, "angular_momentum", &r.angular_momentum, "kg m^2/s")?;
    ds1(g, "mass", &r.mass, "kg")?;
    vec3s(g, "principal_inertia", &r.principal_inertia, "kg m^2")?;
    let frozen: Vec<u8> = r.frozen.iter().map(|&b| b as u8).collect();
    ds1(g, "frozen", &frozen, "1")?;
    vec3s(g, "sphere_offset", &r.offset, "m")?;
    quats(g, "sphere_orientation", &r.sphere_orientation)?;
    if r.loads.len() == r.len() {
        let (force, torque): (Vec<_>, Vec<_>) = r.loads.iter().copied().unzip();
        vec3s(g, "force", &force, "N")?;
        vec3s(g, "torque", &torque, "N m")?;
    }
    Ok(())
}

fn write_file(path: &Path, w: &World, meta: &StateMeta, series: &[Series]) -> hdf5::Result<()> {
    // The 1.10 object formats checksum the file's metadata (superblock, object headers), as the
    // datasets' Fletcher-32 filters checksum the data: damage anywhere is refused on reading.
    let f = hdf5::File::with_options()
        .with_fapl(|p| p.libver_v110())
        .create(path)?;
    attr_num(&f, "schema_version", SCHEMA_VERSION)?;
    attr_str(&f, "stage", &meta.stage)?;
    attr_num(&f, "theta_deg", meta.theta_deg)?;
    attr_num(&f, "seed", meta.seed)?;
    attr_num(&f, "cycles", meta.cycles)?;
    attr_num(&f, "extension_ratio", meta.extension_ratio)?;
    attr_num(&f, "step", w.step)?;
    attr_num(&f, "time", w.time)?;
    attr_num(&f, "dt", w.dt)?;
    attr_num(&f, "skin", w.skin)?;
    attr_num(&f, "drag", w.drag)?;
    attr_num(&f, "max_bond_strain", w.max_bond_strain)?;
    attr_num(&f, "forces_current", w.forces_current as u8)?;
    attr_str(&f, "config", &meta.config)?;
    attr_str(&f, "config_hash", &meta.config_hash)?;
    attr_str(
        &f,
        "model",
        &serde_json::to_string(&w.model).expect("model serialises"),
    )?;

    let p = &w.particles;
    let g = f.create_group("particles")?;
    vec3s(&g, "position", &p.position, "m")?;
    vec3s(&g, "velocity", &p.velocity, "m/s")?;
    quats(&g, "orientation", &p.orientation)?;
    vec3s(&g, "angular_velocity", &p.angular_velocity, "rad/s")?;
    ds1(&g, "radius", &p.radius, "m")?;
    ds1(&g, "mass", &p.mass, "kg")?;
    ds1(&g, "inertia", &p.inertia, "kg m^2")?;
    ds1(&g, "staple", &p.staple, "1")?;
    ds1(&g, "id", &(0..p.len() as u32).collect::<Vec<_>>(), "1")?;
    ds1(
        &g,
        "frozen",
        &p.frozen.iter().map(|&b| b as u8).collect::<Vec<_>>(),
        "1",
    )?;
    vec3s(&g, "external_force", &p.external_force, "N")?;
    vec3s(&g, "external_torque", &p.external_torque, "N m")?;
    vec3s(&g, "force", &w.force, "N")?;
    vec3s(&g, "torque", &w.torque, "N m")?;

    let g = f.create_group("staples")?;
    ds1(&g, "first_sphere", &w.staples.first_sphere, "1")?;
    ds1(&g, "shape", &w.staples.shape, "1")?;
    attr_str(
        &g,
        "shapes",
        &serde_json::to_string(&w.staples.shapes).expect("shapes serialise"),
    )?;

    let b = &w.bonds;
    let g = f.create_group("bonds")?;
    ds1(&g, "i", &b.iter().map(|b| b.i).collect::<Vec<_>>(), "1")?;
    ds1(&g, "j", &b.iter().map(|b| b.j).collect::<Vec<_>>(), "1")?;
    ds1(
        &g,
        "rest_length",
        &b.iter().map(|b| b.rest_length).collect::<Vec<_>>(),
        "m",
    )?;
    vec3s(
        &g,
        "rest_dir_i",
        &b.iter().map(|b| b.rest_dir_i).collect::<Vec<_>>(),
        "1",
    )?;
    vec3s(
        &g,
        "rest_dir_j",
        &b.iter().map(|b| b.rest_dir_j).collect::<Vec<_>>(),
        "1",
    )?;
    quats(
        &g,
        "rest_relative",
        &b.iter().map(|b| b.rest_relative).collect::<Vec<_>>(),
    )?;
    let k4 = |k: &BondStiffness| [k.axial, k.shear, k.bending, k.torsion];
    ds2(
        &g,
        "stiffness",
        b.len(),
        4,
        b.iter().flat_map(|b| k4(&b.stiffness)).collect(),
        "N/m N/m N m/rad N m/rad",
    )?;
    ds2(
        &g,
        "damping",
        b.len(),
        4,
        b.iter().flat_map(|b| k4(&b.damping)).collect(),
        "kg/s kg/s N m s/rad N m s/rad",
    )?;

    let c = canonical_contacts(&w.contacts);
    let g = f.create_group("contacts")?;
    ds1(&g, "first", &c.first, "1")?;
    ds1(&g, "partner", &c.partner, "1")?;
    vec3s(&g, "shear", &c.shear, "m")?;

    let g = f.create_group("walls")?;
    let n = p.len();
    let slots: Vec<u32> = w
        .wall_contacts
        .iter()
        .flat_map(|s| s.iter().map(|x| x.boundary))
        .collect();
    let arr = Array2::from_shape_vec((n, WALL_SLOTS), slots).expect("shape");
    let ds = checked(&g, &[n, WALL_SLOTS])
        .with_data(&arr)
        .create("slot_boundary")?;
    attr_str(&ds, "units", "1")?;
    let shear: Vec<Vector3<f64>> = w
        .wall_contacts
        .iter()
        .flat_map(|s| s.iter().map(|x| x.shear))
        .collect();
    vec3s(&g, "slot_shear", &shear, "m")?;

    let g = f.create_group("boundaries")?;
    attr_str(
        &g,
        "definition",
        &serde_json::to_string(&w.boundaries).expect("boundaries serialise"),
    )?;
    // Marks `definition` as carrying each boundary's role (older states are read by name).
    attr_num(&g, "roles", 1u8)?;
    vec3s(&g, "force", &w.boundary_force, "N")?;
    let names: Vec<VarLenUnicode> = w.boundaries.iter().map(|b| vls(&b.name)).collect();
    // Variable-length strings take no filter, so no checksum.
    g.new_dataset_builder()
        .with_data(&Array1::from(names))
        .create("name")?;

    if let Some(r) = &w.rigid {
        write_bodies(&f.create_group("rigid")?, r)?;
    }
    if let Some(a) = &w.adaptive {
        let g = f.create_group("adaptive")?;
        write_bodies(&g, &a.bodies)?;
        let flexible: Vec<u8> = a.flexible.iter().map(|&b| b as u8).collect();
        ds1(&g, "flexible", &flexible, "1")?;
        ds1(&g, "quiet", &a.quiet, "checks")?;
        let p = &a.params;
        attr_num(&g, "flexible_above", p.flexible_above)?;
        attr_num(&g, "rigid_below", p.rigid_below)?;
        attr_num(&g, "quiet_checks", p.quiet_checks)?;
        attr_num(&g, "check_every", p.check_every)?;
        attr_num(&g, "bending_stiffness", a.wire_stiffness.0)?;
        attr_num(&g, "torsional_stiffness", a.wire_stiffness.1)?;
        attr_num(&g, "wire_diameter", a.lengths.0)?;
        attr_num(&g, "lever_arm", a.lengths.1)?;
        attr_num(&g, "since_check", a.since_check)?;
        attr_num(&g, "to_flexible", a.to_flexible)?;
        attr_num(&g, "to_rigid", a.to_rigid)?;
        attr_num(&g, "kinetic_energy_dropped", a.kinetic_energy_dropped)?;
        // Written only where it differs from the default, so older files read the same.
        if p.criterion == crate::adaptive::Criterion::LoadChange {
            attr_str(&g, "criterion", "load_change")?;
        }
        if !a.reference.is_empty() {
            vec3s(&g, "reference_moment", &a.reference, "N m")?;
        }
    }

    for s in series {
        let g = f.create_group(&s.group)?;
        // Marks the group as a stage record, so a reader keeps any stage's series.
        attr_str(&g, "kind", SERIES_KIND)?;
        for (name, units, values) in &s.columns {
            ds1(&g, name, values, units)?;
        }
    }
    // Last: a reader that finds this knows everything above was written.
    attr_num(&f, "complete", 1u8)?;
    f.flush()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::tidy;

    #[test]
    fn a_failed_write_says_the_cause_and_not_the_buffer_address() {
        let raw = "H5Fflush(): unable to flush file's cached information: file write failed: time = Fri Dec 18 11:43:35 2026\n, filename = '/x/a.h5.tmp', file descriptor = 3, errno = 28, error message = 'No space left on device', buf = 0x7f8f, total write size = 2656";
        assert_eq!(
            tidy(raw),
            "H5Fflush(): unable to flush file's cached information: file write failed: No space left on device, errno 28 (the disk is full: free space, or choose another --out)"
        );
    }

    #[test]
    fn other_messages_keep_their_first_line() {
        assert_eq!(
            tidy("H5Fopen(): unable to open file\nmore"),
            "H5Fopen(): unable to open file"
        );
    }
}
