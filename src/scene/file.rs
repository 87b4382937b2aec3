//! Scene files: one TOML document describing a pluviate → vibrate → pull run.
//!
//! ```toml
//! [model]        # tangle::ModelParams, all optional
//! [pluviation]   # tangle::stage::Pluviation (staples, staple, initial, container, …)
//! [vibration]    # tangle::stage::Vibration (amplitude, frequency, cycles, …)
//! [pull]         # tangle::stage::Pull (rods_per_end, rod_diameter, speed, …)
//! ```
//! Every table and key is optional and unknown keys are errors. The pull's container is taken from
//! the pluviation's.

use crate::ModelParams;
use crate::stage::{Pluviation, Pull, Vibration};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A parsed scene file.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SceneFile {
    /// Physical parameters.
    pub model: ModelParams,
    /// Pluviation stage.
    pub pluviation: Pluviation,
    /// Vibration stage (cycles = 0 skips it).
    pub vibration: Vibration,
    /// Tensile pull stage.
    pub pull: Pull,
}

/// A scene file that could not be used.
#[derive(Debug, thiserror::Error)]
pub enum SceneFileError {
    /// The file could not be read.
    #[error("{path}: cannot read: {source}")]
    Read {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// The TOML is malformed or has an unknown key or a wrong type (the message names it).
    #[error("{path}: {message}")]
    Parse {
        /// The file.
        path: String,
        /// The parser's message, with line and key.
        message: String,
    },
    /// A value is out of range.
    #[error("{path}: {message}")]
    Range {
        /// The file.
        path: String,
        /// Which key and what range.
        message: String,
    },
}

impl SceneFile {
    /// Reads and validates a scene file.
    pub fn load(path: &Path) -> Result<Self, SceneFileError> {
        let p = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| SceneFileError::Read {
            path: p.clone(),
            source,
        })?;
        let mut scene: SceneFile = toml::from_str(&text).map_err(|e| SceneFileError::Parse {
            path: p.clone(),
            message: e.to_string(),
        })?;
        let sets_container = text
            .parse::<toml::Table>()
            .ok()
            .and_then(|t| t.get("pull").and_then(|p| p.get("container")).cloned())
            .is_some();
        if sets_container {
            return Err(SceneFileError::Range {
                path: p,
                message: "[pull] container cannot be set: the pull uses the pluviation's; set [pluviation] container".into(),
            });
        }
        scene.pull.container = scene.pluviation.container;
        scene
            .validate()
            .map_err(|message| SceneFileError::Range { path: p, message })?;
        Ok(scene)
    }

    /// This scene with the scalar at dotted `key` (e.g. `pluviation.staple.leg_length`) set to
    /// `value`: what a grid axis does to each of its chains. The key must name an existing
    /// scalar of these tables (one left at its default counts), and the value must have its type.
    pub fn with_value(&self, key: &str, value: &toml::Value) -> Result<SceneFile, String> {
        let mut root = toml::Value::try_from(self).map_err(|e| format!("{key}: {e}"))?;
        let parts: Vec<&str> = key.split('.').collect();
        let defaults = toml::Value::try_from(SceneFile::default()).map_err(|e| e.to_string())?;
        let mut node = &mut root;
        let mut default = Some(&defaults);
        for (k, part) in parts.iter().enumerate() {
            let last = k + 1 == parts.len();
            default = default.and_then(|d| d.get(part));
            let table = node
                .as_table_mut()
                .ok_or_else(|| format!("\"{key}\": `{}` is not a table", parts[..k].join(".")))?;
            if last {
                if let Some(old) = table.get(*part).or(default) {
                    if matches!(old, toml::Value::Table(_) | toml::Value::Array(_)) {
                        return Err(format!(
                            "\"{key}\" is a table or list, not a scalar: name one of its keys"
                        ));
                    }
                }
                table.insert((*part).to_string(), value.clone());
                break;
            }
            node = table
                .entry((*part).to_string())
                .or_insert_with(|| toml::Value::Table(Default::default()));
        }
        root.try_into::<SceneFile>()
            .map_err(|e| format!("\"{key}\" = {value}: {}", e.to_string().trim()))
    }

    /// Range checks that serde cannot express.
    pub fn validate(&self) -> Result<(), String> {
        self.model.validate().map_err(|e| format!("[model] {e}"))?;
        self.pluviation
            .staple
            .validate()
            .map_err(|e| format!("[pluviation.staple] {e}"))?;
        let pos = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(format!("{name} = {v} must be a positive number"))
            }
        };
        let c = &self.pluviation.container;
        pos("[pluviation.container] length", c.length)?;
        pos("[pluviation.container] width", c.width)?;
        pos("[pluviation.container] height", c.height)?;
        pos(
            "[pluviation.settling] max_time",
            self.pluviation.settling.max_time,
        )?;
        pos("[vibration] frequency", self.vibration.frequency)?;
        if !(self.vibration.amplitude.is_finite() && self.vibration.amplitude >= 0.0) {
            return Err(format!(
                "[vibration] amplitude = {} must be >= 0 m",
                self.vibration.amplitude
            ));
        }
        pos("[pull] rod_diameter", self.pull.rod_diameter)?;
        pos("[pull] max_extension_ratio", self.pull.max_extension_ratio)?;
        pos("[pull] sample_every", self.pull.sample_every)?;
        for (name, v) in [
            ("[vibration] track_every", self.vibration.track_every),
            ("[pull] track_every", self.pull.track_every),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!(
                    "{name} = {v} must be >= 0 (0 turns the entanglement record off)"
                ));
            }
        }
        let stiff = [
            self.pull.bond_axial_shear_scale,
            self.pull.rotational_inertia_scale,
        ];
        if stiff.iter().any(Option::is_some) {
            if self.pull.staple_model == crate::rigid::StapleModel::Rigid {
                return Err(
                    "[pull] bond_axial_shear_scale and rotational_inertia_scale soften \
                            bonds that a rigid pull does not have: remove them or make the pull \
                            flexible"
                        .into(),
                );
            }
            crate::ModelParams {
                bond_axial_shear_scale: stiff[0].unwrap_or(self.model.bond_axial_shear_scale),
                rotational_inertia_scale: stiff[1].unwrap_or(self.model.rotational_inertia_scale),
                ..self.model
            }
            .validate()
            .map_err(|e| format!("[pull] {e}"))?;
        }
        if let Some(n) = self.pull.bond_substeps {
            if self.pull.staple_model == crate::rigid::StapleModel::Rigid {
                return Err(
                    "[pull] bond_substeps sub-steps bonds that a rigid pull does not have: \
                     remove it or make the pull flexible"
                        .into(),
                );
            }
            crate::ModelParams {
                bond_substeps: n,
                ..self.model
            }
            .validate()
            .map_err(|e| format!("[pull] {e}"))?;
        }
        if self.pull.mean_contacts.is_some()
            && self.pull.bond_substeps.unwrap_or(self.model.bond_substeps) < 2
        {
            return Err(
                "[pull] mean_contacts acts on the multi-rate step only: set [pull] \
                 bond_substeps = 2 or more, or remove mean_contacts"
                    .into(),
            );
        }
        if let Some(a) = &self.pull.adaptive {
            if self.pull.staple_model == crate::rigid::StapleModel::Rigid {
                return Err(
                    "[pull] adaptive staples start flexible and turn rigid where they may: \
                     remove `adaptive` or make the pull flexible"
                        .into(),
                );
            }
            let n = self.pull.bond_substeps.unwrap_or(self.model.bond_substeps);
            if n < 2 {
                return Err(format!(
                    "[pull] adaptive staples step multi-rate, but bond_substeps = {n}: set \
                     [pull] bond_substeps = 5 (2 or more; 5 makes the rigid staples' contact step)"
                ));
            }
            a.validate().map_err(|e| format!("[pull] adaptive: {e}"))?;
        }
        if !(self.pull.parted_floor_weights.is_finite() && self.pull.parted_floor_weights >= 0.0) {
            return Err(format!(
                "[pull] parted_floor_weights = {} must be >= 0 staple weights (0 pulls to the end)",
                self.pull.parted_floor_weights
            ));
        }
        pos("[pull] parted_extension", self.pull.parted_extension)?;
        if self.pull.rods_per_end == 0 {
            return Err("[pull] rods_per_end must be at least 1".into());
        }
        if !(self.pull.inset > 0.0 && self.pull.inset < 0.5 * c.length) {
            return Err(format!(
                "[pull] inset = {} must lie in (0, container length / 2)",
                self.pull.inset
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load_str(text: &str) -> Result<SceneFile, SceneFileError> {
        let dir = std::env::temp_dir().join(format!("tangle-scene-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(format!("s{}.toml", text.len()));
        std::fs::write(&path, text).unwrap();
        SceneFile::load(&path)
    }

    #[test]
    fn empty_file_gives_the_paper_defaults() {
        let s = load_str("").unwrap();
        assert_eq!(s.pluviation.staples, 1000);
        assert_eq!(s.vibration.amplitude, 2.5e-3);
    }

    #[test]
    fn unknown_key_is_named() {
        let e = load_str("[vibration]\nfrequncy = 20.0\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("frequncy"), "{e}");
    }

    #[test]
    fn out_of_range_value_is_named() {
        let e = load_str("[vibration]\nfrequency = -1.0\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("[vibration] frequency"), "{e}");
    }
}
