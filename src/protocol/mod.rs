//! The protocol: the paper's stages as functions over a simulation.
//!
//! prepare = build (random cloud above the box) -> deposit (frictionless fall under gravity)
//! -> compress (servo on the top wall to the target stress, then equilibrium) -> measure.

pub mod build;
pub mod compress;
pub mod deposit;
pub mod load;
pub mod prepare;
pub mod shear;

use crate::dim::Dim;
use crate::engine::Simulation;
use crate::error::{BimixError, Result};
use serde::Serialize;

/// Where long runs report progress (a terminal bar in the CLI, nothing in tests).
pub trait Monitor: Sync {
    fn stage(&self, _name: &str) {}
    fn tick(&self, _step: u64, _message: &str) {}
    /// Polled at every convergence check: true stops the stage with `BimixError::Interrupted`.
    fn cancelled(&self) -> bool {
        false
    }
}

pub struct Silent;
impl Monitor for Silent {}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct StageReport {
    pub name: String,
    pub steps: u64,
    pub unbalanced_ratio: f64,
    pub stress_pa: f64,
}

/// Step until `done` holds at a check (every `interval` steps), at most `max_steps`. `done`
/// returns (finished, progress message). Not finishing is an error naming the stage.
pub fn run_until<D: Dim>(
    sim: &mut Simulation<D>,
    name: &str,
    max_steps: u64,
    interval: u64,
    monitor: &dyn Monitor,
    mut done: impl FnMut(&Simulation<D>) -> (bool, String),
    advice: &str,
) -> Result<u64> {
    monitor.stage(name);
    let start = sim.step;
    let mut last = String::new();
    while sim.step - start < max_steps {
        for _ in 1..interval {
            sim.step(false)?;
        }
        sim.step(true)?;
        let (ok, msg) = done(sim);
        monitor.tick(sim.step - start, &msg);
        if monitor.cancelled() {
            return Err(BimixError::Interrupted { stage: name.into(), step: sim.step });
        }
        if ok {
            return Ok(sim.step - start);
        }
        last = msg;
    }
    Err(BimixError::NotConverged { stage: name.into(), steps: max_steps, detail: last, advice: advice.into() })
}
