//! Where a step's time goes, when asked (`Simulation::timing`): the neighbour rebuilds, the
//! contact force passes (engines 2-3), the law of motion with the walls and the guard (engines
//! 4-6). Off by default: the clock is read four times a step only when a benchmark asks for it.

use serde::Serialize;
use std::time::Instant;

#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct StepTimes {
    pub steps: u64,
    pub rebuilds: u64,
    pub rebuild_s: f64,
    pub forces_s: f64,
    pub motion_s: f64,
}

impl StepTimes {
    /// What was spent since `earlier` (a copy taken then).
    pub fn since(&self, earlier: &StepTimes) -> StepTimes {
        StepTimes {
            steps: self.steps - earlier.steps,
            rebuilds: self.rebuilds - earlier.rebuilds,
            rebuild_s: self.rebuild_s - earlier.rebuild_s,
            forces_s: self.forces_s - earlier.forces_s,
            motion_s: self.motion_s - earlier.motion_s,
        }
    }

    /// Seconds from `t` to now, added to `field`; returns now (the next phase's start).
    pub(crate) fn lap(field: &mut f64, t: Instant) -> Instant {
        let now = Instant::now();
        *field += (now - t).as_secs_f64();
        now
    }
}
