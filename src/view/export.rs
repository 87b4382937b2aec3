//! Text exports OVITO reads: LAMMPS dump (`ITEM: ATOMS id mol type x y z radius …`) and
//! extended XYZ (`Properties=species:S:1:pos:R:3:radius:R:1:…`), with the analysis columns.

use super::fields::{StapleFields, per_sphere};
use crate::World;
use std::fmt::Write as _;

/// A text format OVITO reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// LAMMPS text dump; `mol` is the staple (OVITO: Molecule Identifier).
    LammpsDump,
    /// Extended XYZ; `molecule` is the staple.
    Extxyz,
}

impl Format {
    /// File extension.
    pub fn extension(self) -> &'static str {
        match self {
            Format::LammpsDump => "dump",
            Format::Extxyz => "extxyz",
        }
    }
}

fn bounds(world: &World) -> ([f64; 3], [f64; 3]) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for (x, r) in world.particles.position.iter().zip(&world.particles.radius) {
        for k in 0..3 {
            lo[k] = lo[k].min(x[k] - r);
            hi[k] = hi[k].max(x[k] + r);
        }
    }
    if !lo[0].is_finite() {
        return ([0.0; 3], [0.0; 3]);
    }
    (lo, hi)
}

/// The state as text in `format` (positions in m, velocities in m/s, forces in N).
pub fn export_state(world: &World, fields: &StapleFields, format: Format) -> String {
    let p = &world.particles;
    let t = per_sphere(world, &fields.entanglement);
    let f = per_sphere(world, &fields.backbone_force);
    let c = per_sphere(world, &fields.in_force_chain);
    let (lo, hi) = bounds(world);
    let mut s = String::with_capacity(p.len() * 160);
    match format {
        Format::LammpsDump => {
            let _ = writeln!(s, "ITEM: TIMESTEP\n{}", world.step);
            let _ = writeln!(s, "ITEM: TIME\n{:e}", world.time);
            let _ = writeln!(s, "ITEM: NUMBER OF ATOMS\n{}", p.len());
            let _ = writeln!(s, "ITEM: BOX BOUNDS ff ff ff");
            for k in 0..3 {
                let _ = writeln!(s, "{:e} {:e}", lo[k], hi[k]);
            }
            let _ = writeln!(
                s,
                "ITEM: ATOMS id mol type x y z radius vx vy vz entanglement backbone_force in_force_chain"
            );
            for i in 0..p.len() {
                let (x, v) = (p.position[i], p.velocity[i]);
                let _ = writeln!(
                    s,
                    "{} {} 1 {:e} {:e} {:e} {:e} {:e} {:e} {:e} {} {:e} {}",
                    i + 1,
                    p.staple[i] + 1,
                    x.x,
                    x.y,
                    x.z,
                    p.radius[i],
                    v.x,
                    v.y,
                    v.z,
                    t[i],
                    f[i],
                    c[i]
                );
            }
        }
        Format::Extxyz => {
            let _ = writeln!(s, "{}", p.len());
            let _ = writeln!(
                s,
                "Lattice=\"{:e} 0 0 0 {:e} 0 0 0 {:e}\" Origin=\"{:e} {:e} {:e}\" pbc=\"F F F\" Time={:e} Properties=species:S:1:pos:R:3:radius:R:1:molecule:I:1:velo:R:3:entanglement:R:1:backbone_force:R:1:in_force_chain:I:1",
                hi[0] - lo[0],
                hi[1] - lo[1],
                hi[2] - lo[2],
                lo[0],
                lo[1],
                lo[2],
                world.time
            );
            for i in 0..p.len() {
                let (x, v) = (p.position[i], p.velocity[i]);
                let _ = writeln!(
                    s,
                    "Fe {:e} {:e} {:e} {:e} {} {:e} {:e} {:e} {} {:e} {}",
                    x.x,
                    x.y,
                    x.z,
                    p.radius[i],
                    p.staple[i] + 1,
                    v.x,
                    v.y,
                    v.z,
                    t[i],
                    f[i],
                    c[i]
                );
            }
        }
    }
    s
}
