//! Plain-text outputs of the scene runner: series and sphere states as CSV.
//!
//! (The checkpointed HDF5 states of the pipeline are a separate, later layer.) Files are written
//! to a temporary name and renamed, so an interrupted run never leaves a half-written file.

use crate::World;
use std::io::Write;
use std::path::Path;

fn write_atomic(path: &Path, body: &str) -> std::io::Result<()> {
    let tmp = path.with_extension("csv.tmp");
    {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(body.as_bytes())?;
        f.sync_all()?;
    }
    std::fs::rename(&tmp, path)
}

/// Writes CSV text (a record's, [`crate::stage::Record::csv`]) atomically.
pub fn write_csv(path: &Path, text: &str) -> std::io::Result<()> {
    write_atomic(path, text)
}

/// Writes one row per sphere: staple, radius, position, velocity, orientation, angular velocity (SI).
pub fn write_state_csv(path: &Path, world: &World) -> std::io::Result<()> {
    let p = &world.particles;
    let mut body = String::from(
        "staple,radius_m,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s,qw,qx,qy,qz,wx_rad_s,wy_rad_s,wz_rad_s\n",
    );
    for i in 0..p.len() {
        let (x, v, q, w) = (
            p.position[i],
            p.velocity[i],
            p.orientation[i],
            p.angular_velocity[i],
        );
        body.push_str(&format!(
            "{},{:.9e},{:.12e},{:.12e},{:.12e},{:.9e},{:.9e},{:.9e},{:.12e},{:.12e},{:.12e},{:.12e},{:.9e},{:.9e},{:.9e}\n",
            p.staple[i], p.radius[i], x.x, x.y, x.z, v.x, v.y, v.z, q.w, q.i, q.j, q.k, w.x, w.y, w.z
        ));
    }
    write_atomic(path, &body)
}
