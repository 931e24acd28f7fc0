//! One row of crosscheck_runs.csv, the cross-check's record of every run.

use crate::record::Summary;
use serde::{Deserialize, Serialize};

/// One row of crosscheck_runs.csv: one case in one code.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Row {
    pub case: usize,
    pub p_percent: f64,
    pub seed: u64,
    pub code: crate::code::Code,
    pub porosity: f64,
    pub porosity_bulk: f64,
    pub zl: f64,
    pub zs: f64,
    pub z: f64,
    pub stress_top_pa: f64,
    pub steps: u64,
    pub wall_seconds: f64,
    pub particle_steps_per_second: f64,
    pub version: String,
}

crate::packing_fields!(Row);

impl Row {
    pub fn of(case: usize, s: &Summary) -> Row {
        Row {
            case,
            p_percent: s.p_percent,
            seed: s.seed,
            code: s.code,
            porosity: s.porosity,
            porosity_bulk: s.porosity_bulk,
            zl: s.zl,
            zs: s.zs,
            z: s.z,
            stress_top_pa: s.stress_top_pa,
            steps: s.steps,
            wall_seconds: s.wall_seconds,
            particle_steps_per_second: s.particle_steps_per_second,
            version: s.version.clone(),
        }
    }
}
