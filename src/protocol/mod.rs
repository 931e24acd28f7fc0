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

/// A rayon pool of `threads` workers (0 = one per core); `field` names the option in errors.
pub fn thread_pool(threads: usize, field: &str) -> Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().map_err(|e| BimixError::invalid(field, threads, &e.to_string()))
}

/// Run independent `tasks` (cases, tests, peer runs) `jobs` at a time, one task per worker, with
/// a progress bar drawn from `template` (indicatif); results come back in the order of `tasks`.
pub fn run_jobs<T: Sync, R: Send>(tasks: &[T], jobs: usize, template: &str, f: impl Fn(&T) -> R + Sync) -> Result<Vec<R>> {
    use indicatif::{ProgressBar, ProgressStyle};
    use rayon::prelude::*;
    let bar = ProgressBar::new(tasks.len() as u64);
    bar.set_style(ProgressStyle::with_template(template).expect("a valid progress template"));
    let pool = thread_pool(jobs.max(1), "--jobs")?;
    let out = pool.install(|| {
        tasks
            .par_iter()
            .with_max_len(1)
            .map(|t| {
                let r = f(t);
                bar.inc(1);
                r
            })
            .collect()
    });
    bar.finish_and_clear();
    Ok(out)
}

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
