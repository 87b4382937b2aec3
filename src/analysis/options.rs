//! How `tangle analyze` counts: the net definition, reciprocal or one-way engagement, and the
//! peak rule's drop and floor.

use super::entanglement::NetKind;

/// How `tangle analyze` counts entanglement and strength.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnalysisOptions {
    /// Reciprocal engagement (the paper's) or one-way.
    pub reciprocal: bool,
    /// The nets whose ⟨T⟩ fills the `mean_T` column and the figures (both kinds are tabled).
    pub nets: NetKind,
    /// Relative drop of a force peak (paper: 0.1).
    pub peak_drop: f64,
    /// Absolute floor of a force peak, in staple weights m·g.
    pub floor_weights: f64,
}

impl Default for AnalysisOptions {
    fn default() -> Self {
        Self {
            reciprocal: true,
            nets: NetKind::default(),
            peak_drop: super::peaks::DEFAULT_DROP,
            floor_weights: super::peaks::FLOOR_STAPLE_WEIGHTS,
        }
    }
}
