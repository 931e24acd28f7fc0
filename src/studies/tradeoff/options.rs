//! What the tradeoff study is asked (its options and default case) and what it answers (a row per
//! variant over its seeds).

use super::variants::families;
use crate::code::Peer;
use crate::error::{BimixError, Result};
use crate::scene::{CaseOptions, Scene};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// One row of tradeoff.csv: a variant (or the reference, or a peer code) over its seeds.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct TradeoffRow {
    pub family: String,
    pub label: String,
    pub seeds: usize,
    pub threads: usize,
    /// Mean wall time of one run (preparation, plus the shear test when asked for), s.
    pub wall_seconds: f64,
    pub steps: f64,
    pub porosity: f64,
    pub porosity_sd: f64,
    pub zl: f64,
    pub zl_sd: f64,
    pub phi_max_deg: f64,
    pub phi_max_sd: f64,
    pub err_porosity: f64,
    pub err_porosity_se: f64,
    pub err_zl: f64,
    pub err_zl_se: f64,
    pub err_phi: f64,
    pub err_phi_se: f64,
    /// On the time-error Pareto front of ZL (no other row is both faster and more accurate).
    pub pareto_zl: bool,
    pub pareto_porosity: bool,
    pub failed: String,
}

pub struct TradeoffOptions {
    pub base: Scene,
    pub seeds: u64,
    pub families: Vec<String>,
    pub shear_case: Option<u32>,
    pub peers: Vec<Peer>,
    /// One-thread runs at a time (each on its own core).
    pub jobs: usize,
    pub out: PathBuf,
}

/// The case the chart runs unless a scene is given: 2D alpha 2, P 50 %, B 40 mm (reduced Table 6's box).
pub fn default_case() -> CaseOptions {
    CaseOptions { dim: Some(2), alpha: Some(2.0), p_percent: Some(50.0), box_mm: Some(40.0), kn: None, seed: None }
}

impl TradeoffOptions {
    /// Refuse a family the base scene does not have, or a shear case Table 2 does not have, before anything runs.
    pub fn check(&self) -> Result<()> {
        let known = families(&self.base);
        for f in &self.families {
            if !known.contains(&f.as_str()) {
                return Err(BimixError::invalid("--families", f, &format!("one of {}", known.join(", "))));
            }
        }
        if let Some(c) = self.shear_case {
            crate::protocol::shear::table2_case(c)?;
        }
        Ok(())
    }
}
