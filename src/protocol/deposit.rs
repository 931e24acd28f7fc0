//! Deposition: the cloud falls under gravity, frictionless, until the mean unbalanced force ratio
//! drops below the scene's tolerance (a dense, resting assembly).

use super::{run_until, Monitor};
use crate::dim::Dim;
use crate::engine::Simulation;
use crate::error::Result;
use crate::scene::Scene;

pub fn deposit<D: Dim>(sim: &mut Simulation<D>, s: &Scene, monitor: &dyn Monitor) -> Result<u64> {
    let tol = s.deposit.unbalanced_tolerance;
    run_until(
        sim,
        "deposit",
        s.deposit.max_steps,
        s.integration.check_interval,
        monitor,
        |sim| {
            let r = sim.unbalanced_ratio();
            (r < tol, format!("unbalanced ratio {r:.2e} (target < {tol:.0e}), v_max {:.2e} m/s", sim.max_speed()))
        },
        "Raise deposit.max_steps or deposit.unbalanced_tolerance",
    )
}
