//! What a viewer shows beside a state: the per-staple analysis values (entanglement T, backbone
//! tension, membership of the 75 % force chain) broadcast to spheres, and the boundaries as
//! drawable geometry (walls as quadrilaterals, rods as segments with a radius).
//!
//! Written to `<state>.view.h5` beside `<state>.h5`, atomically; the state file itself is never
//! touched (it is the checkpoint).

use crate::World;
use crate::analysis::entanglement::partners;
use crate::analysis::force_chains::{chain_members, tensile_backbone_forces};
use crate::boundary::Shape;
use nalgebra::Vector3;
use std::path::{Path, PathBuf};

/// Fraction of the total backbone force carried by the force chain (paper: 75 %).
pub const CHAIN_FRACTION: f64 = 0.75;

/// Per-staple analysis values of one state.
#[derive(Debug, Clone, PartialEq)]
pub struct StapleFields {
    /// Staples each staple is entangled with (reciprocal engagement of the nets).
    pub entanglement: Vec<f64>,
    /// Backbone tension: the largest tensile axial bond force along the staple, N (as the
    /// analysis' force chains, [`tensile_backbone_forces`]).
    pub backbone_force: Vec<f64>,
    /// 1 if the staple belongs to the smallest set carrying 75 % of the summed backbone force.
    pub in_force_chain: Vec<u8>,
}

impl StapleFields {
    /// Computes the fields of `world` (reciprocal entanglement as in the paper unless not).
    pub fn compute(world: &World, reciprocal: bool) -> Self {
        let entanglement = partners(world, reciprocal)
            .iter()
            .map(|p| p.len() as f64)
            .collect();
        let backbone_force = tensile_backbone_forces(world);
        let in_force_chain = chain_members(&backbone_force, CHAIN_FRACTION)
            .into_iter()
            .map(u8::from)
            .collect();
        Self {
            entanglement,
            backbone_force,
            in_force_chain,
        }
    }
}

/// Broadcasts a per-staple value to each sphere of its staple.
pub fn per_sphere<T: Copy>(world: &World, per_staple: &[T]) -> Vec<T> {
    let mut out = Vec::with_capacity(world.particles.len());
    for (k, v) in per_staple.iter().enumerate().take(world.staples.len()) {
        out.extend(std::iter::repeat_n(*v, world.staples.spheres(k).len()));
    }
    out
}

/// The boundaries of a state as drawable geometry, inside a box around the scene.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BoundaryGeometry {
    /// Corners of each active wall, four per wall, counter-clockwise seen from the spheres' side, m.
    pub wall_corners: Vec<[f64; 3]>,
    /// Names of the walls.
    pub wall_names: Vec<String>,
    /// End points of each active rod's axis, two per rod (bottom, top), m.
    pub rod_ends: Vec<[f64; 3]>,
    /// Radius of each rod now, m (twice per rod: one per end point).
    pub rod_radius: Vec<f64>,
    /// Names of the rods.
    pub rod_names: Vec<String>,
}

impl BoundaryGeometry {
    /// The active boundaries of `world` at its current time, clipped to the box around the
    /// spheres (padded by 2 mm) stretched along each wall's normal to reach the wall: walls are
    /// drawn as high as the bed, not as the container.
    pub fn of(world: &World) -> Self {
        let t = world.time;
        let mut lo = Vector3::repeat(f64::INFINITY);
        let mut hi = Vector3::repeat(f64::NEG_INFINITY);
        for (x, r) in world.particles.position.iter().zip(&world.particles.radius) {
            lo = lo.inf(&(x - Vector3::repeat(*r)));
            hi = hi.sup(&(x + Vector3::repeat(*r)));
        }
        if !lo.x.is_finite() {
            return Self::default();
        }
        for b in world.boundaries.iter().filter(|b| b.active) {
            let (p, n) = match b.shape {
                Shape::Plane(p) => (p.point, p.normal),
                Shape::Cylinder(c) => (c.point, Vector3::new(1.0, 1.0, 0.0)),
            };
            let p = p + b.motion.offset(t);
            for k in 0..3 {
                if n[k].abs() > 1e-12 {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
            }
        }
        let pad = Vector3::repeat(2e-3);
        let (lo, hi) = (lo - pad, hi + pad);
        let centre = 0.5 * (lo + hi);
        let half = 0.5 * (hi - lo);
        let mut g = Self::default();
        for b in world.boundaries.iter().filter(|b| b.active) {
            let off = b.motion.offset(t);
            match b.shape {
                Shape::Plane(p) => {
                    let n = p.normal.normalize();
                    // Two tangents; for axis-aligned walls they span the box exactly.
                    let helper = if n.x.abs() < 0.9 {
                        Vector3::x()
                    } else {
                        Vector3::y()
                    };
                    let u = n.cross(&helper).normalize();
                    let v = n.cross(&u);
                    let (su, sv) = (half.dot(&u.abs()), half.dot(&v.abs()));
                    let p0 = p.point + off;
                    // The box centre projected onto the plane.
                    let c = centre - n * (centre - p0).dot(&n);
                    for (a, bb) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                        let x = c + u * (a * su) + v * (bb * sv);
                        g.wall_corners.push([x.x, x.y, x.z]);
                    }
                    g.wall_names.push(b.name.clone());
                }
                Shape::Cylinder(cy) => {
                    let a = cy.axis.normalize();
                    let p0 = cy.point + off;
                    // From the floor (the lowest sphere bottom, unpadded) to above the bed.
                    let lo_a = (lo + pad - p0).dot(&a).min((hi - p0).dot(&a));
                    let hi_a = (hi - p0).dot(&a).max((lo + pad - p0).dot(&a));
                    for e in [p0 + a * lo_a, p0 + a * hi_a] {
                        g.rod_ends.push([e.x, e.y, e.z]);
                    }
                    let r = cy.radius_at(t);
                    g.rod_radius.extend([r, r]);
                    g.rod_names.push(b.name.clone());
                }
            }
        }
        g
    }

    /// Number of walls.
    pub fn walls(&self) -> usize {
        self.wall_names.len()
    }

    /// Number of rods.
    pub fn rods(&self) -> usize {
        self.rod_names.len()
    }
}

/// The view file beside a state file: `pull_N000002.h5` → `pull_N000002.view.h5`.
pub fn view_path(state: &Path) -> PathBuf {
    state.with_extension("view.h5")
}

fn flat(v: &[[f64; 3]]) -> ndarray::Array2<f64> {
    ndarray::Array2::from_shape_fn((v.len(), 3), |(i, k)| v[i][k])
}

/// Writes `fields` (broadcast to spheres) and the boundary geometry of `world` to `path`
/// (written as `<path>.tmp`, then renamed).
pub fn write_view(
    path: &Path,
    world: &World,
    fields: &StapleFields,
    geometry: &BoundaryGeometry,
) -> hdf5::Result<()> {
    let tmp = path.with_extension("h5.tmp");
    {
        let f = hdf5::File::create(&tmp)?;
        let p = f.create_group("particles")?;
        p.new_dataset_builder()
            .with_data(&per_sphere(world, &fields.entanglement))
            .create("entanglement")?;
        p.new_dataset_builder()
            .with_data(&per_sphere(world, &fields.backbone_force))
            .create("backbone_force")?;
        p.new_dataset_builder()
            .with_data(&per_sphere(world, &fields.in_force_chain))
            .create("in_force_chain")?;
        let w = f.create_group("walls")?;
        w.new_dataset_builder()
            .with_data(&flat(&geometry.wall_corners))
            .create("corners")?;
        let quads: Vec<u32> = (0..4 * geometry.walls() as u32).collect();
        w.new_dataset_builder()
            .with_data(&quads)
            .create("connectivity")?;
        let r = f.create_group("rods")?;
        r.new_dataset_builder()
            .with_data(&flat(&geometry.rod_ends))
            .create("ends")?;
        r.new_dataset_builder()
            .with_data(&geometry.rod_radius)
            .create("radius")?;
        let segs: Vec<u32> = (0..2 * geometry.rods() as u32).collect();
        r.new_dataset_builder()
            .with_data(&segs)
            .create("connectivity")?;
        f.new_attr::<f64>()
            .create("time")?
            .write_scalar(&world.time)?;
    }
    std::fs::rename(&tmp, path).map_err(|e| hdf5::Error::from(e.to_string().as_str()))
}
