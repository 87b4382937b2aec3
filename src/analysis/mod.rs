//! Analysis of stored states and force curves (paper sections II–III): strength statistics,
//! entanglement from nets, entanglement rates and force chains.

pub mod bed;
pub mod claims;
pub mod claims_more;
#[cfg(test)]
mod claims_tests;
mod collected;
pub mod commands;
pub mod compare;
pub mod entanglement;
pub mod figures;
pub mod fits;
pub mod force_chains;
pub mod json_float;
pub mod neck;
pub mod options;
pub mod peaks;
pub mod rates;
pub mod report;
pub mod reproduction;
pub mod reproduction_checks;
pub mod reproduction_digest;
pub mod reproduction_digest_upgrade;
pub mod reproduction_figures;
pub mod reproduction_progress;
pub mod reproduction_report;
pub mod reproduction_rest;
mod summary;
mod tables;
pub mod tracking;
