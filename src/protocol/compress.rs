//! Compression: the top wall, driven by the PFC servo, loads the sample to the target stress; the
//! stage ends at equilibrium: |sigma - sigma0| / sigma0 and the mean unbalanced force ratio both
//! below their tolerances at the same check.

use super::build::TOP;
use super::{run_until, Monitor};
use crate::dim::{Dim, Linear};
use crate::engine::{Servo, Simulation};
use crate::model::FrictionTable;
use crate::error::{BimixError, Result};
use crate::scene::Scene;

/// Area the top wall loads: B in 2D (per unit thickness, 1 m), B^2 in 3D.
pub fn top_area(width: f64, dim: usize) -> f64 {
    width.powi(dim as i32 - 1)
}

/// What the compression did: its steps, and whether its density scaling gave way to density 1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Compressed {
    pub steps: u64,
    pub density_fallback: bool,
}

pub fn compress<D: Dim>(sim: &mut Simulation<D>, s: &Scene, monitor: &dyn Monitor) -> Result<Compressed> {
    // The stage's own Verlet skin (a speed knob: the same bits), the scene's again after it.
    sim.with_skin(s.stage_skin(s.compress.skin_fraction), |sim| compress_with_skin(sim, s, monitor))
}

fn compress_with_skin<D: Dim>(sim: &mut Simulation<D>, s: &Scene, monitor: &dyn Monitor) -> Result<Compressed> {
    let width = s.box_.width.value();
    let v = D::D - 1;
    // Bring the lid down to just above the pile before the servo takes over (no contact is made).
    let top = sim.pile_top();
    let gap = 0.05 * s.mixture.d_small.value();
    *sim.walls[TOP].origin.comp_mut(v) = top + gap;
    let area = top_area(width, D::D);
    let target = s.compress.target_stress.value();
    sim.servo = Some(Servo {
        wall: TOP,
        target,
        area,
        gain: s.compress.servo_gain,
        v_max: s.compress.max_wall_speed.value(),
    });
    if s.compress.density_scale != 1.0 {
        // Density scaling carries more momentum into a force chain as it forms: where the soft
        // paper stiffness already leaves static overlaps near the guard's limit (2D alpha 9.5 at
        // P 90 %, Table 1's box: 27-29 % at density 1 and 4), the scaled servo can overshoot past
        // it. Then the stage runs again from its start without the scaling (the protocol it
        // replaced), counting the steps of both attempts, and says so.
        let start = sim.clone();
        match servo_stage(sim, s, s.compress.density_scale, monitor) {
            Err(BimixError::Unstable { cause: crate::error::Instability::Overlap, what, .. }) => {
                let spent = sim.step - start.step;
                *sim = start;
                sim.step += spent;
                monitor.stage(&format!("compress again without density scaling (x{} passed the overlap guard: {what})", s.compress.density_scale));
                return servo_stage(sim, s, 1.0, monitor).map(|n| Compressed { steps: spent + n, density_fallback: true });
            }
            other => return other.map(|steps| Compressed { steps, density_fallback: false }),
        }
    }
    servo_stage(sim, s, 1.0, monitor).map(|steps| Compressed { steps, density_fallback: false })
}

/// The servo stage with the inertial masses x `density_scale` (1: none).
fn servo_stage<D: Dim>(sim: &mut Simulation<D>, s: &Scene, density_scale: f64, monitor: &dyn Monitor) -> Result<u64> {
    let area = top_area(s.box_.width.value(), D::D);
    // Density scaling: heavier inertia, longer stable timestep; both undone after the stage.
    let scaled = density_scale != 1.0;
    let (dt, saved) = (sim.dt, scaled.then(|| sim.particles.scale_inertia(density_scale)));
    if scaled {
        sim.set_timestep_fraction(s.preparation_dt_fraction())?;
    }
    // Table 2's friction, if the scene asks for it (the paper's preparation is frictionless):
    // for the whole servo stage, or switched on once the frictionless servo has reached
    // equilibrium, followed by a second equilibrium under friction.
    // Case 0 (and only it, the scene's validation refuses others) has no table: frictionless.
    let friction = FrictionTable::table2(s.compress.friction_case);
    // Friction brings the tangential mode into the timestep estimate (engine::timestep).
    if let (Some(f), false) = (friction, s.compress.friction_after_servo) {
        sim.model.friction = f;
        sim.set_timestep_fraction(s.integration.dt_fraction)?;
    }
    // FIRE for the frictionless servo stage (`compress.settle_method`); never under friction.
    let under_friction = friction.is_some() && !s.compress.friction_after_servo;
    let fire = if under_friction { None } else { super::fire_params(s.compress.settle_method) };
    let name = if fire.is_some() { "compress (FIRE)" } else { "compress" };
    if let Some(p) = fire {
        sim.start_fire(p)?;
    }
    let mut steps = servo_to_equilibrium(sim, s, area, name, monitor);
    sim.stop_fire();
    if let (Some(f), true, Ok(first)) = (friction, s.compress.friction_after_servo, &steps) {
        let first = *first;
        sim.model.friction = f;
        sim.set_timestep_fraction(s.integration.dt_fraction)?;
        steps = servo_to_equilibrium(sim, s, area, "compress (friction on)", monitor).map(|n| first + n);
    }
    if let Some(saved) = saved {
        sim.particles.restore_inertia(saved);
        if friction.is_some() {
            sim.set_timestep_fraction(s.integration.dt_fraction)?;
        } else {
            sim.dt = dt;
        }
    }
    steps
}

/// The servo holds the top wall until stress and unbalanced ratio are both within tolerance.
fn servo_to_equilibrium<D: Dim>(sim: &mut Simulation<D>, s: &Scene, area: f64, name: &str, monitor: &dyn Monitor) -> Result<u64> {
    let target = s.compress.target_stress.value();
    let (st, ut) = (s.compress.stress_tolerance, s.compress.unbalanced_tolerance);
    run_until(
        sim,
        name,
        s.compress.max_steps,
        s.integration.check_interval,
        monitor,
        |sim| {
            let stress = sim.walls[TOP].normal_stress(area);
            let err = (stress - target).abs() / target;
            let r = sim.unbalanced_ratio();
            (
                err < st && r < ut,
                format!("stress {:.1} kPa (target {:.1}), unbalanced ratio {r:.2e} (target < {ut:.0e})", stress / 1e3, target / 1e3),
            )
        },
        "Raise compress.max_steps, or loosen compress.stress_tolerance / unbalanced_tolerance",
    )
}
