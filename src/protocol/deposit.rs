//! Deposition: the cloud falls under gravity, frictionless, until it rests: no more than
//! `deposit.max_floating_fraction` of the particles touch nothing, and the mean unbalanced force
//! ratio is below the scene's tolerance. The ratio alone is not enough: early in the fall the few
//! particles that have landed carry impact forces much larger than the weights of those still
//! falling, and the ratio can dip below the tolerance for a moment (seen in YADE with the same rule).

use super::{run_until, Monitor};
use crate::dim::Dim;
use crate::engine::Simulation;
use crate::error::Result;
use crate::scene::Scene;

pub fn deposit<D: Dim>(sim: &mut Simulation<D>, s: &Scene, monitor: &dyn Monitor) -> Result<u64> {
    let tol = s.deposit.unbalanced_tolerance;
    let float_tol = s.deposit.max_floating_fraction;
    let g = sim.gravity;
    sim.gravity = g * s.deposit_gravity();
    sim.overlap_high_water = 0.0;
    let steps = run_until(
        sim,
        "deposit",
        s.deposit.max_steps,
        s.integration.check_interval,
        monitor,
        |sim| {
            let r = sim.unbalanced_ratio();
            let fl = sim.floating_fraction();
            (
                r < tol && fl <= float_tol,
                if r.is_finite() {
                    format!("unbalanced ratio {r:.2e} (target < {tol:.0e}), floating {:.1}%, v_max {:.2e} m/s", 100.0 * fl, sim.max_speed())
                } else {
                    // No contact force yet (the cloud is still falling): the ratio has no value.
                    format!("no contact yet (unbalanced ratio undefined, target < {tol:.0e}), floating {:.1}%, v_max {:.2e} m/s", 100.0 * fl, sim.max_speed())
                },
            )
        },
        "Raise deposit.max_steps or deposit.unbalanced_tolerance",
    );
    sim.gravity = g;
    steps
}
