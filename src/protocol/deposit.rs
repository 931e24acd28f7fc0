//! Deposition: the cloud falls under gravity, frictionless, until it rests: no more than
//! `deposit.max_floating_fraction` of the particles touch nothing, and the mean unbalanced force
//! ratio is below the scene's tolerance. The ratio alone is not enough: early in the fall the few
//! particles that have landed carry impact forces much larger than the weights of those still
//! falling, and the ratio can dip below the tolerance for a moment (seen in YADE with the same rule).
//!
//! With `deposit.settle_gravity_factor` the stage has three phases: the fall at the fall's factor
//! until the cloud has landed, the settling of the landed pile at the settle factor until the
//! criteria hold, and the same criteria again at the fall's factor (the state the compression
//! starts from is then an equilibrium under the same gravity as without the schedule). The
//! settling ends at the stage's own tolerance: a tighter one (0.01) moved ZL at alpha 9.5 P 70 %
//! by -0.07 [-0.12, -0.02] over 32 seeds, and by -0.04 even at the fall's gravity
//! (reference/methods/equivalence/settle_variants_a9.5.md).
//!
//! With `deposit.settle_method = "fire"` the landed pile comes to rest under FIRE instead of local
//! damping (`engine::fire`): the fall as before, then FIRE through the settling phases to the
//! stage's end.

use super::{run_until, Monitor};
use crate::dim::Dim;
use crate::engine::Simulation;
use crate::error::Result;
use crate::scene::{Scene, SettleMethod};

/// The cloud has landed once its kinetic energy has fallen below this fraction of its peak: the
/// fall's impacts are over and what remains is the compaction of the loose pile.
pub const LANDED_ENERGY_FRACTION: f64 = 0.1;

pub fn deposit<D: Dim>(sim: &mut Simulation<D>, s: &Scene, monitor: &dyn Monitor) -> Result<u64> {
    let g = sim.gravity;
    let fall = s.deposit_gravity();
    sim.gravity = g * fall;
    sim.overlap_high_water = 0.0;
    let settle = s.settle_gravity(sim.particles.mobile_mass());
    let steps = sim.with_skin(s.stage_skin(s.deposit.skin_fraction), |sim| match (settle, s.deposit.settle_method) {
        (None, SettleMethod::Damped) => until_settled(sim, s, "deposit", monitor),
        (settle, method) => scheduled(sim, s, g, settle, method, monitor),
    });
    sim.gravity = g;
    steps
}

/// Fall; settle at `settle` x `g` (when given); then the criteria again at the fall's gravity
/// (already set); the settling phases under `method`.
fn scheduled<D: Dim>(sim: &mut Simulation<D>, s: &Scene, g: D::Vec, settle: Option<f64>, method: SettleMethod, monitor: &dyn Monitor) -> Result<u64> {
    let fall_gravity = sim.gravity;
    let fall = fall(sim, s, monitor)?;
    let how = match super::fire_params(method) {
        None => "",
        Some(p) => {
            sim.start_fire(p)?;
            if p.damped {
                ", FIRE over local damping"
            } else {
                ", FIRE"
            }
        }
    };
    let settling = |sim: &mut Simulation<D>| -> Result<u64> {
        let mut steps = 0;
        if let Some(settle) = settle {
            sim.gravity = g * settle;
            steps += until_settled(sim, s, &format!("deposit (settle at {settle:.1} g{how})"), monitor)?;
            sim.gravity = fall_gravity;
        }
        let name = if settle.is_some() { format!("deposit (back at the fall's gravity{how})") } else { format!("deposit (settle{how})") };
        Ok(steps + until_settled(sim, s, &name, monitor)?)
    };
    let settled = settling(sim);
    // Local damping and the scene's step again, whatever the settling's outcome.
    sim.stop_fire();
    sim.gravity = fall_gravity;
    Ok(fall + settled?)
}

/// Step until the cloud has landed: its kinetic energy below [`LANDED_ENERGY_FRACTION`] of its peak.
fn fall<D: Dim>(sim: &mut Simulation<D>, s: &Scene, monitor: &dyn Monitor) -> Result<u64> {
    let mut peak = 0.0f64;
    run_until(
        sim,
        "deposit (fall)",
        s.deposit.max_steps,
        s.integration.check_interval,
        monitor,
        |sim| {
            let e = sim.particles.kinetic_energy();
            peak = peak.max(e);
            (
                e < LANDED_ENERGY_FRACTION * peak,
                format!("kinetic energy {e:.2e} J, {:.0}% of its peak (landed below {:.0}%)", 100.0 * e / peak.max(f64::MIN_POSITIVE), 100.0 * LANDED_ENERGY_FRACTION),
            )
        },
        "Raise deposit.max_steps",
    )
}

/// Step until the deposit's criteria hold (unbalanced ratio and floating fraction).
fn until_settled<D: Dim>(sim: &mut Simulation<D>, s: &Scene, name: &str, monitor: &dyn Monitor) -> Result<u64> {
    let tol = s.deposit.unbalanced_tolerance;
    let float_tol = s.deposit.max_floating_fraction;
    run_until(
        sim,
        name,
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
    )
}
