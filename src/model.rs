//! Model parameters (what a user sets) and the resolved model (what the force laws use).

use crate::bond::BondStiffness;
use crate::contact::{ContactLaw, ContactMaterial};
use crate::geometry::StapleGeometry;
use crate::units;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Default safety fraction of the critical step (`time_step_fraction`): 0.25 gives 6.8e-7 s for
/// the paper's staple, close to the paper's 2e-5·sqrt(l/g) = 7.1e-7 s.
pub const DEFAULT_SAFETY: f64 = 0.25;

/// Most bond sub-steps per contact step (`bond_substeps`): past the contact cap (about 4.7 for
/// the paper's staple at the shipped rigid fraction) more only shorten the bonds' own step.
pub const MAX_BOND_SUBSTEPS: u32 = 16;

/// User-level physical parameters, SI units. Defaults are the paper's (section III).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ModelParams {
    /// Wire density, kg/m³ (steel, 7850).
    pub density: f64,
    /// Dimensionless stiffness E·l²/(m·g) that fixes E (paper: 1e8).
    pub stiffness_ratio: f64,
    /// Gravitational acceleration magnitude, m/s² (9.81, along −z).
    pub gravity: f64,
    /// Poisson ratio ν (paper: 0.3).
    pub poisson_ratio: f64,
    /// Coulomb friction μ of every contact (paper: 0.3).
    pub friction: f64,
    /// Normal restitution e of every contact (not in the paper; 0.5 chosen here).
    pub restitution: f64,
    /// Tangential damping as a multiple of the normal damping coefficient (1).
    pub tangential_damping_ratio: f64,
    /// Bond damping as a fraction of the critical damping of a two-sphere mode (0.1).
    pub bond_damping_ratio: f64,
    /// Time step as a fraction of the computed critical step (0.25; above 1 is unstable). Left
    /// out of the stored configuration at its default so older runs keep their identity.
    #[serde(skip_serializing_if = "is_default_time_step_fraction")]
    pub time_step_fraction: f64,
    /// Time step of rigid staples as a fraction of their own (contact-only) critical step;
    /// unset: `time_step_fraction`. Rigid staples have no bond modes to resolve, so they may
    /// afford a larger fraction (measured in `docs/accuracy/`). Left out when unset.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rigid_time_step_fraction: Option<f64>,
    /// Factor on the bonds' axial and shear springs (1: the paper's wire). A stiff mode a
    /// quasi-static pull does not need: with `rotational_inertia_scale` it raises the bond
    /// limit of the step (`src/stiff_modes.rs`). Left out of the stored configuration at 1.
    #[serde(skip_serializing_if = "is_one")]
    pub bond_axial_shear_scale: f64,
    /// Factor on the spheres' rotational inertia 0.4·m·r² (1: solid spheres). Left out of the
    /// stored configuration at 1.
    #[serde(skip_serializing_if = "is_one")]
    pub rotational_inertia_scale: f64,
    /// Bond sub-steps per contact step of flexible staples (1: every force on every step).
    /// Above 1 the contacts, walls and rods act on a step `bond_substeps` times longer (capped
    /// at the rigid staples' contact step) while each staple's bonds take that many steps of
    /// their own inside it (`src/multi_rate.rs`). Left out of the stored configuration at 1.
    #[serde(skip_serializing_if = "is_one_step")]
    pub bond_substeps: u32,
    /// With `bond_substeps` > 1: contacts, walls and rods see each sphere's mean velocity and
    /// spin over the step instead of those at its end (an experiment on the multi-rate
    /// step's bias, not shipped; `src/multi_rate.rs`). Left out of the stored configuration
    /// when false.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub multi_rate_mean_contacts: bool,
}

fn is_default_time_step_fraction(f: &f64) -> bool {
    *f == DEFAULT_SAFETY
}

fn is_one(f: &f64) -> bool {
    *f == 1.0
}

fn is_one_step(n: &u32) -> bool {
    *n == 1
}

impl Default for ModelParams {
    fn default() -> Self {
        Self {
            density: units::STEEL_DENSITY,
            stiffness_ratio: units::PAPER_STIFFNESS_RATIO,
            gravity: units::STANDARD_GRAVITY,
            poisson_ratio: units::STEEL_POISSON_RATIO,
            friction: units::PAPER_FRICTION,
            restitution: 0.5,
            tangential_damping_ratio: 1.0,
            bond_damping_ratio: 0.1,
            time_step_fraction: DEFAULT_SAFETY,
            rigid_time_step_fraction: None,
            bond_axial_shear_scale: 1.0,
            rotational_inertia_scale: 1.0,
            bond_substeps: 1,
            multi_rate_mean_contacts: false,
        }
    }
}

/// An out-of-range model parameter.
#[derive(Debug, thiserror::Error, PartialEq)]
#[error("model parameter `{field}` = {value} is out of range: {allowed}")]
pub struct ModelError {
    /// Parameter name as in the input file.
    pub field: &'static str,
    /// The value given.
    pub value: f64,
    /// The allowed range, in words.
    pub allowed: &'static str,
}

impl ModelParams {
    /// The fraction of the critical step that staples on `staple_model` step at.
    pub fn time_step_fraction_for(&self, staple_model: crate::rigid::StapleModel) -> f64 {
        match staple_model {
            crate::rigid::StapleModel::Rigid => self
                .rigid_time_step_fraction
                .unwrap_or(self.time_step_fraction),
            crate::rigid::StapleModel::Flexible => self.time_step_fraction,
        }
    }

    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), ModelError> {
        let rigid = self.time_step_fraction_for(crate::rigid::StapleModel::Rigid);
        let checks: [(&'static str, f64, bool, &'static str); 13] = [
            (
                "rigid_time_step_fraction",
                rigid,
                rigid > 0.0 && rigid <= 4.0,
                "(0, 4] (rigid staples are unstable above about 1.5)",
            ),
            (
                "time_step_fraction",
                self.time_step_fraction,
                self.time_step_fraction > 0.0 && self.time_step_fraction <= 4.0,
                "(0, 4] (the step is unstable above about 1; 0.25 is the default)",
            ),
            ("density", self.density, self.density > 0.0, "> 0 kg/m³"),
            (
                "stiffness_ratio",
                self.stiffness_ratio,
                self.stiffness_ratio > 0.0,
                "> 0",
            ),
            ("gravity", self.gravity, self.gravity >= 0.0, ">= 0 m/s²"),
            (
                "poisson_ratio",
                self.poisson_ratio,
                self.poisson_ratio > -1.0 && self.poisson_ratio < 0.5,
                "(-1, 0.5)",
            ),
            ("friction", self.friction, self.friction >= 0.0, ">= 0"),
            (
                "restitution",
                self.restitution,
                self.restitution > 0.0 && self.restitution <= 1.0,
                "(0, 1]",
            ),
            (
                "tangential_damping_ratio",
                self.tangential_damping_ratio,
                self.tangential_damping_ratio >= 0.0,
                ">= 0",
            ),
            (
                "bond_damping_ratio",
                self.bond_damping_ratio,
                self.bond_damping_ratio >= 0.0,
                ">= 0",
            ),
            (
                "bond_axial_shear_scale",
                self.bond_axial_shear_scale,
                self.bond_axial_shear_scale > 0.0 && self.bond_axial_shear_scale <= 1.0,
                "(0, 1] (1 is the paper's wire)",
            ),
            (
                "rotational_inertia_scale",
                self.rotational_inertia_scale,
                self.rotational_inertia_scale >= 1.0 && self.rotational_inertia_scale <= 1e4,
                "[1, 1e4] (1 is a solid sphere)",
            ),
            (
                "bond_substeps",
                self.bond_substeps as f64,
                (1..=MAX_BOND_SUBSTEPS).contains(&self.bond_substeps),
                "1 to 16 (1: no sub-stepping)",
            ),
        ];
        for (field, value, ok, allowed) in checks {
            if !(value.is_finite() && ok) {
                return Err(ModelError {
                    field,
                    value,
                    allowed,
                });
            }
        }
        Ok(())
    }
}

/// The resolved model shared by every force evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Model {
    /// The parameters it was resolved from.
    pub params: ModelParams,
    /// Reference staple geometry that fixes the mass scale m in E·l²/(m·g).
    pub reference_staple: StapleGeometry,
    /// Young's modulus E, Pa.
    pub youngs_modulus: f64,
    /// Shear modulus G, Pa.
    pub shear_modulus: f64,
    /// Gravity vector, m/s².
    pub gravity: Vector3<f64>,
    /// Contact material of staples, walls and rods.
    pub material: ContactMaterial,
    /// Contact law with its solved damping coefficient.
    pub contact_law: ContactLaw,
}

impl Model {
    /// Resolves `params` for staples shaped like `reference` (E from the scaling ratio).
    pub fn new(params: ModelParams, reference: StapleGeometry) -> Result<Self, ModelError> {
        params.validate()?;
        let mass = reference.wire_mass(params.density);
        let youngs_modulus = units::scaled_youngs_modulus(
            params.stiffness_ratio,
            mass,
            units::STANDARD_GRAVITY,
            reference.crown_length,
        );
        let material = ContactMaterial {
            youngs_modulus,
            poisson_ratio: params.poisson_ratio,
            friction: params.friction,
            restitution: params.restitution,
            tangential_damping_ratio: params.tangential_damping_ratio,
            tangential_stiffness: None,
        };
        Ok(Self {
            params,
            reference_staple: reference,
            youngs_modulus,
            shear_modulus: units::shear_modulus(youngs_modulus, params.poisson_ratio),
            gravity: Vector3::new(0.0, 0.0, -params.gravity),
            material,
            contact_law: ContactLaw::new(&material),
        })
    }

    /// The paper's model for the default staple.
    pub fn paper() -> Self {
        Self::new(ModelParams::default(), StapleGeometry::default()).expect("defaults are valid")
    }

    /// Bond springs for a wire of diameter `d` with spheres `s` apart (m).
    pub fn bond_stiffness(&self, d: f64, s: f64) -> BondStiffness {
        let mut k = BondStiffness::for_wire(self.youngs_modulus, self.shear_modulus, d, s);
        k.axial *= self.params.bond_axial_shear_scale;
        k.shear *= self.params.bond_axial_shear_scale;
        k
    }

    /// Rotational inertia of a sphere of `mass` (kg) and `radius` (m), kg·m²: a solid
    /// sphere's 0.4·m·r² times `rotational_inertia_scale`.
    pub fn sphere_inertia(&self, mass: f64, radius: f64) -> f64 {
        0.4 * mass * radius * radius * self.params.rotational_inertia_scale
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_modulus_is_about_0_19_gpa() {
        let m = Model::paper();
        // m = 7850·π(0.45e-3)²/4·23.83e-3 ≈ 2.98e-5 kg → E = 1e8·m·g/l² ≈ 1.94e8 Pa.
        assert!(
            (m.youngs_modulus / 1.94e8 - 1.0).abs() < 0.01,
            "{}",
            m.youngs_modulus
        );
    }

    #[test]
    fn out_of_range_parameter_is_named() {
        let p = ModelParams {
            restitution: 1.5,
            ..Default::default()
        };
        let e = Model::new(p, StapleGeometry::default()).unwrap_err();
        assert_eq!(e.field, "restitution");
    }
}
