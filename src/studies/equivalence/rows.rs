//! What the equivalence study is asked (its options) and what it records: a row per run
//! (runs.csv) and per comparison (equivalence.csv).

use super::cases::Case;
use super::protocol::Protocol;
use crate::quantity::Quantity;
use crate::stats::Verdict;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

pub struct Options {
    pub cases: Vec<Case>,
    pub baseline: Protocol,
    pub candidates: Vec<Protocol>,
    pub seeds: u64,
    pub jobs: usize,
    pub out: PathBuf,
}

/// One run of the study (runs.csv).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RunRow {
    pub case: String,
    pub protocol: String,
    pub seed: u64,
    /// Empty when the run finished; else the method's message.
    pub failed: String,
    pub porosity: f64,
    pub zl: f64,
    pub z: f64,
    pub steps: u64,
    pub steps_deposit: u64,
    pub steps_compress: u64,
    pub steps_free_fall: u64,
    pub deposit_max_overlap_fraction: f64,
    pub wall_seconds: f64,
}

crate::packing_fields!(RunRow);

/// One comparison (equivalence.csv): a case, a candidate, a quantity.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct EquivRow {
    pub case: String,
    pub baseline: String,
    pub candidate: String,
    pub quantity: Quantity,
    /// Seeds where both runs finished.
    pub pairs: usize,
    pub failed_baseline: usize,
    pub failed_candidate: usize,
    pub baseline_mean: f64,
    pub baseline_sd: f64,
    pub candidate_mean: f64,
    pub candidate_sd: f64,
    pub diff: f64,
    pub ci90_lo: f64,
    pub ci90_hi: f64,
    pub margin: f64,
    pub verdict: Verdict,
    pub seeds_to_decide: Option<usize>,
    /// Mean steps and wall time, candidate / baseline, over the paired seeds.
    pub steps_ratio: f64,
    pub deposit_steps_ratio: f64,
    pub wall_ratio: f64,
    pub candidate_steps: f64,
    pub candidate_deposit_over_free_fall: f64,
    pub candidate_deposit_max_overlap: f64,
}
