//! Pipeline files (`pipelines/*.toml`): raw TOML → validated spec.
//!
//! ```toml
//! name = "quick"                    # default: the file stem
//! [grid]
//! theta_deg = [20.0, 90.0]          # crown–leg angles
//! cycles = [0, 1, 2]                # vibration cycle counts N at which to pull
//! seeds = [1, 2]                    # realisations
//! "pluviation.staple.leg_length" = [4e-3, 5.78e-3]   # optional: any scalar of the tables below
//! [model]       # tangle::ModelParams
//! [pluviation]  # tangle::stage::Pluviation (θ and seed come from the grid)
//! [vibration]   # tangle::stage::Vibration (cycles = the grid's largest N)
//! [pull]        # tangle::stage::Pull (container = the pluviation's)
//! [unconfined]  # optional: super::unconfined_spec::UnconfinedSpec (the paper's last experiment)
//! [checkpoint]  # every_cycles, every_seconds
//! [slurm]       # tangle::pipeline::slurm::SlurmResources (optional)
//! ```

use crate::ModelParams;
use crate::scene::file::SceneFile;
use crate::stage::{Pluviation, Pull, Vibration};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The parameter grid: θ, N and seed, and any further scalar key of the stage tables as an axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "toml::Table", into = "toml::Table")]
pub struct Grid {
    /// Crown–leg angles θ, degrees.
    pub theta_deg: Vec<f64>,
    /// Vibration cycle counts N at which the state is kept and pulled.
    pub cycles: Vec<u64>,
    /// Realisation seeds.
    pub seeds: Vec<u64>,
    /// Further axes, ordered by key: a dotted key of `[model]`, `[pluviation]`,
    /// `[vibration]` or `[pull]` (e.g. `"pluviation.staple.leg_length"`) and its values.
    pub axes: Vec<GridAxis>,
}

/// One further grid axis: a dotted key of the stage tables and the values it takes.
#[derive(Debug, Clone, PartialEq)]
pub struct GridAxis {
    /// Dotted key, e.g. `pluviation.staple.leg_length`.
    pub key: String,
    /// Its values (TOML scalars), duplicates removed, in the order written.
    pub values: Vec<toml::Value>,
}

/// Tables whose keys may be grid axes: the ones that determine the physics.
pub const AXIS_TABLES: [&str; 4] = ["model", "pluviation", "vibration", "pull"];

/// Keys that cannot be axes because the grid or the pipeline sets them.
const DERIVED_KEYS: [&str; 4] = [
    "pluviation.staple.theta_deg",
    "pluviation.seed",
    "vibration.cycles",
    "pull.container",
];

impl GridAxis {
    /// The axis name in folder names: the key's last part (`leg_length`).
    pub fn short_name(&self) -> &str {
        self.key.rsplit('.').next().unwrap_or(&self.key)
    }
}

/// A grid value as it appears in folder names and labels (`0.004`, `rigid`, `100`).
pub fn value_label(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

fn numbers<T: serde::de::DeserializeOwned>(
    t: &mut toml::Table,
    key: &str,
) -> Result<Vec<T>, String> {
    let v = t
        .remove(key)
        .ok_or_else(|| format!("[grid] {key} is missing: list at least one value"))?;
    v.try_into()
        .map_err(|e| format!("[grid] {key}: {}", e.to_string().trim()))
}

impl TryFrom<toml::Table> for Grid {
    type Error = String;

    fn try_from(mut t: toml::Table) -> Result<Self, String> {
        let theta_deg = numbers(&mut t, "theta_deg")?;
        let cycles = numbers(&mut t, "cycles")?;
        let seeds = numbers(&mut t, "seeds")?;
        let mut axes = Vec::new();
        for (key, v) in t {
            let table = key.split('.').next().unwrap_or_default();
            if !key.contains('.') || !AXIS_TABLES.contains(&table) {
                return Err(format!(
                    "[grid] unknown key `{key}`: the grid takes theta_deg, cycles, seeds and dotted keys of [{}] written in quotes, e.g. \"pluviation.staple.leg_length\" = [4e-3, 5.78e-3]",
                    AXIS_TABLES.join("], [")
                ));
            }
            if DERIVED_KEYS
                .iter()
                .any(|d| key == *d || key.starts_with(&format!("{d}.")))
            {
                return Err(format!(
                    "[grid] \"{key}\" cannot be an axis: the pipeline sets it (use theta_deg, seeds or cycles)"
                ));
            }
            let toml::Value::Array(list) = v else {
                return Err(format!("[grid] \"{key}\" must be a list of values"));
            };
            let mut values: Vec<toml::Value> = Vec::new();
            for x in list {
                if matches!(x, toml::Value::Array(_) | toml::Value::Table(_)) {
                    return Err(format!(
                        "[grid] \"{key}\": axis values must be scalars (numbers, strings or booleans)"
                    ));
                }
                if !values.contains(&x) {
                    values.push(x);
                }
            }
            if values.is_empty() {
                return Err(format!("[grid] \"{key}\" must list at least one value"));
            }
            axes.push(GridAxis { key, values });
        }
        Ok(Grid {
            theta_deg,
            cycles,
            seeds,
            axes,
        })
    }
}

impl From<Grid> for toml::Table {
    fn from(g: Grid) -> Self {
        let mut t = toml::Table::new();
        let list = |v: Vec<toml::Value>| toml::Value::Array(v);
        t.insert(
            "theta_deg".into(),
            list(g.theta_deg.into_iter().map(toml::Value::Float).collect()),
        );
        t.insert(
            "cycles".into(),
            list(
                g.cycles
                    .into_iter()
                    .map(|n| toml::Value::Integer(n as i64))
                    .collect(),
            ),
        );
        t.insert(
            "seeds".into(),
            list(
                g.seeds
                    .into_iter()
                    .map(|n| toml::Value::Integer(n as i64))
                    .collect(),
            ),
        );
        for a in g.axes {
            t.insert(a.key, list(a.values));
        }
        t
    }
}

/// How often a vibration run writes an intermediate checkpoint.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CheckpointPolicy {
    /// Every this many cycles.
    pub every_cycles: u64,
    /// Or when this much wall time has passed since the last one (checked at cycle ends), s.
    pub every_seconds: f64,
}

impl Default for CheckpointPolicy {
    fn default() -> Self {
        Self {
            every_cycles: 10,
            every_seconds: 300.0,
        }
    }
}

/// A pipeline file as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PipelineSpec {
    /// Name; default output folder `runs/<name>/`.
    #[serde(default)]
    pub name: String,
    /// The grid.
    pub grid: Grid,
    /// Physical parameters.
    #[serde(default)]
    pub model: ModelParams,
    /// Pluviation parameters.
    #[serde(default)]
    pub pluviation: Pluviation,
    /// Vibration parameters.
    #[serde(default)]
    pub vibration: Vibration,
    /// Pull parameters.
    #[serde(default)]
    pub pull: Pull,
    /// The unconfined vibration after the confined one (the paper's last experiment), if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unconfined: Option<super::unconfined_spec::UnconfinedSpec>,
    /// Intermediate checkpoints.
    #[serde(default)]
    pub checkpoint: CheckpointPolicy,
    /// Resources for `tangle slurm` (estimated from the scene where absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slurm: Option<SlurmResources>,
}

/// Per-stage resources from a pipeline file's `[slurm]` table (each overrides the estimate of
/// [`super::slurm::estimate`]).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SlurmResources {
    /// Partition (`--partition`).
    pub partition: Option<String>,
    /// Account (`--account`).
    pub account: Option<String>,
    /// Time limit of each pluviation task, SLURM syntax (e.g. "2:00:00").
    pub time_pluviation: Option<String>,
    /// Time limit of each vibration task (the task requeues itself at the limit and resumes).
    pub time_vibration: Option<String>,
    /// Time limit of each pull task.
    pub time_pull: Option<String>,
    /// Memory per task, SLURM syntax (e.g. "2G").
    pub mem: Option<String>,
    /// CPUs per task (the step loop uses all of them).
    pub cpus_per_task: Option<u32>,
    /// Seconds before the time limit at which SLURM sends SIGTERM (default 300).
    pub signal_margin_s: Option<u32>,
}

/// A pipeline file that cannot be used (bad input: exit code 2).
#[derive(Debug, thiserror::Error)]
#[error("{path}: {message}")]
pub struct PipelineError {
    /// The file.
    pub path: String,
    /// What is wrong, naming the key and the allowed range.
    pub message: String,
}

impl PipelineSpec {
    /// Reads and validates a pipeline file.
    pub fn load(path: &Path) -> Result<Self, PipelineError> {
        let err = |message: String| PipelineError {
            path: path.display().to_string(),
            message,
        };
        let text = std::fs::read_to_string(path).map_err(|e| err(format!("cannot read: {e}")))?;
        let mut spec = Self::parse(&text).map_err(err)?;
        if spec.name.is_empty() {
            spec.name = path
                .file_stem()
                .map_or("pipeline".into(), |s| s.to_string_lossy().into_owned());
        }
        spec.normalise().map_err(err)?;
        Ok(spec)
    }

    /// Parses a pipeline file's text (not yet normalised), refusing the keys the pipeline sets
    /// itself rather than overwriting them.
    pub fn parse(text: &str) -> Result<Self, String> {
        let raw: toml::Table = text.parse().map_err(|e: toml::de::Error| e.to_string())?;
        for (table, key, fix) in [
            (
                "vibration",
                "cycles",
                "the vibration runs to the largest of [grid] cycles",
            ),
            (
                "pull",
                "container",
                "the pull uses the pluviation's: set [pluviation] container",
            ),
        ] {
            if raw.get(table).and_then(|t| t.get(key)).is_some() {
                return Err(format!(
                    "[{table}] {key} cannot be set in a pipeline file: {fix}"
                ));
            }
        }
        if raw
            .get("unconfined")
            .and_then(|t| t.get("stage"))
            .and_then(|t| t.get("cycles"))
            .is_some()
        {
            return Err(
                "[unconfined.stage] cycles cannot be set in a pipeline file: the unconfined vibration runs to the largest of [unconfined] keep".into(),
            );
        }
        toml::from_str(text).map_err(|e| e.to_string())
    }

    /// Sorts the grid, derives the dependent fields and range-checks everything.
    pub fn normalise(&mut self) -> Result<(), String> {
        let g = &mut self.grid;
        if g.theta_deg.is_empty() || g.cycles.is_empty() || g.seeds.is_empty() {
            return Err(
                "[grid] theta_deg, cycles and seeds must each list at least one value".into(),
            );
        }
        for &t in &g.theta_deg {
            if !(0.0..=180.0).contains(&t) {
                return Err(format!(
                    "[grid] theta_deg = {t} is outside the allowed range [0, 180] degrees"
                ));
            }
        }
        g.cycles.sort_unstable();
        g.cycles.dedup();
        g.seeds.sort_unstable();
        g.seeds.dedup();
        g.theta_deg.sort_by(f64::total_cmp);
        g.theta_deg.dedup();
        if self.pluviation.staples == 0 && self.pluviation.initial.is_empty() {
            return Err(
                "[pluviation] staples = 0: at least one staple is needed (allowed: >= 1)".into(),
            );
        }
        if !(self.checkpoint.every_seconds >= 0.0) {
            return Err(format!(
                "[checkpoint] every_seconds = {} must be >= 0 (inf: only every_cycles and stops)",
                self.checkpoint.every_seconds
            ));
        }
        if self.checkpoint.every_cycles == 0 {
            return Err("[checkpoint] every_cycles must be >= 1".into());
        }
        self.vibration.cycles = *g.cycles.last().expect("non-empty");
        if let Some(u) = &mut self.unconfined {
            u.normalise(&g.cycles, &g.theta_deg)?;
        }
        self.pull.container = self.pluviation.container;
        for point in self.grid_points() {
            let scene = self.scene_at(&point)?;
            let at = if point.is_empty() {
                String::new()
            } else {
                format!(" (at grid point {})", point_label(&point))
            };
            scene.validate().map_err(|e| format!("{e}{at}"))?;
            if scene.pluviation.staples == 0 && scene.pluviation.initial.is_empty() {
                return Err(format!(
                    "[pluviation] staples = 0{at}: at least one staple is needed (allowed: >= 1)"
                ));
            }
        }
        Ok(())
    }

    /// The stage tables of this file, without the grid's further axes applied.
    pub fn scene(&self) -> SceneFile {
        SceneFile {
            model: self.model,
            pluviation: self.pluviation.clone(),
            vibration: self.vibration,
            pull: self.pull.clone(),
        }
    }

    /// Every combination of the further axes' values, first axis (by key) slowest (one empty point
    /// when the grid has none).
    pub fn grid_points(&self) -> Vec<GridPoint> {
        let mut points: Vec<GridPoint> = vec![Vec::new()];
        for a in &self.grid.axes {
            points = points
                .into_iter()
                .flat_map(|p| {
                    a.values.iter().map(move |v| {
                        let mut q = p.clone();
                        q.push((a.key.clone(), v.clone()));
                        q
                    })
                })
                .collect();
        }
        points
    }

    /// The stage tables with a grid point's values set (the pull's container follows the
    /// pluviation's, as everywhere).
    pub fn scene_at(&self, point: &GridPoint) -> Result<SceneFile, String> {
        let mut scene = self.scene();
        for (key, value) in point {
            scene = scene
                .with_value(key, value)
                .map_err(|e| format!("[grid] {e}"))?;
        }
        scene.pull.container = scene.pluviation.container;
        scene.vibration.cycles = self.vibration.cycles;
        Ok(scene)
    }
}

/// Values of the further grid axes at one grid point: (dotted key, value), in axis order.
pub type GridPoint = Vec<(String, toml::Value)>;

/// `key=value` pairs of a grid point, comma-separated, for messages and tables.
pub fn point_label(point: &GridPoint) -> String {
    point
        .iter()
        .map(|(k, v)| format!("{k}={}", value_label(v)))
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<PipelineSpec, String> {
        let mut s = PipelineSpec::parse(text)?;
        s.normalise()?;
        Ok(s)
    }

    #[test]
    fn keys_the_pipeline_sets_are_refused_not_overwritten() {
        let grid = "[grid]\ntheta_deg = [90.0]\ncycles = [0, 5]\nseeds = [1]\n";
        let e = parse(&format!("{grid}[vibration]\ncycles = 3\n")).unwrap_err();
        assert!(
            e.contains("[vibration] cycles") && e.contains("[grid] cycles"),
            "{e}"
        );
        let e = parse(&format!(
            "{grid}[pull]\ncontainer = {{ length = 0.02, width = 0.01, height = 0.03 }}\n"
        ))
        .unwrap_err();
        assert!(
            e.contains("[pull] container") && e.contains("[pluviation] container"),
            "{e}"
        );
        assert_eq!(parse(grid).unwrap().vibration.cycles, 5);
    }

    #[test]
    fn every_shipped_pipeline_loads() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("pipelines");
        let mut n = 0;
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "toml") {
                PipelineSpec::load(&p).unwrap_or_else(|e| panic!("{e}"));
                n += 1;
            }
        }
        assert!(n >= 10, "{n} pipelines");
    }

    #[test]
    fn grid_is_sorted_and_max_cycles_drives_vibration() {
        let s = parse("[grid]\ntheta_deg = [90.0, 20.0]\ncycles = [5, 0, 2, 2]\nseeds = [3, 1]\n")
            .unwrap();
        assert_eq!(s.grid.cycles, vec![0, 2, 5]);
        assert_eq!(s.grid.theta_deg, vec![20.0, 90.0]);
        assert_eq!(s.vibration.cycles, 5);
    }

    #[test]
    fn bad_values_name_key_and_range() {
        let e = parse("[grid]\ntheta_deg = [200.0]\ncycles = [0]\nseeds = [1]\n").unwrap_err();
        assert!(e.contains("theta_deg") && e.contains("[0, 180]"), "{e}");
        let e = parse(
            "[grid]\ntheta_deg = [90.0]\ncycles = [0]\nseeds = [1]\n[pluviation]\nstaples = -4\n",
        )
        .unwrap_err();
        assert!(e.contains("staples"), "{e}");
        let e =
            parse("[grid]\ntheta_deg = [90.0]\ncycles = [0]\nseeds = [1]\n[pull]\nspeeed = 1.0\n")
                .unwrap_err();
        assert!(e.contains("speeed"), "{e}");
    }
}
