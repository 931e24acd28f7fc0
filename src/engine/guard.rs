//! The stability guard: stops a run that has left the method's domain of validity, saying what,
//! where and what to change, rather than letting it write garbage.

use crate::engine::frictionless::OverlapPeak;
use crate::engine::integrate::MotionStats;
use crate::error::{BimixError, Instability, Result};

/// Which timestep field a stage's instability points to.
const LOWER_DT: &str = "lower integration.preparation_dt_fraction (the frictionless deposit and compression) or integration.dt_fraction (the shear)";

#[derive(Clone, Copy, Debug)]
pub struct Guard {
    pub max_dt_fraction: f64,
    pub max_overlap_fraction: f64,
    pub max_speed: f64,
}

impl Default for Guard {
    fn default() -> Self {
        Guard { max_dt_fraction: 1.0, max_overlap_fraction: 0.35, max_speed: 10.0 }
    }
}

impl Guard {
    /// Refuse a timestep past the stability estimate before anything runs.
    pub fn check_timestep(&self, dt: f64, dt_crit: f64) -> Result<()> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(BimixError::invalid("dt", dt, "the timestep must be a positive number"));
        }
        if dt > self.max_dt_fraction * dt_crit {
            return Err(BimixError::Unstable {
                step: 0,
                particle: None,
                cause: Instability::Timestep,
                what: format!(
                    "timestep {dt:.3e} s is {:.2} x the critical estimate sqrt(m_min/k_max) = {dt_crit:.3e} s \
                     (limit {} x)",
                    dt / dt_crit,
                    self.max_dt_fraction
                ),
                advice: format!(
                    "Lower integration.preparation_dt_fraction (the frictionless deposit and compression; {} is the tested default) or \
                     integration.dt_fraction (the shear and any stage with friction; {}), or soften the stiffness",
                    crate::engine::timestep::DEFAULT_PREPARATION_DT_FRACTION,
                    crate::engine::timestep::DEFAULT_DT_FRACTION
                ),
            });
        }
        Ok(())
    }

    pub fn check_step(&self, step: u64, overlap: OverlapPeak, wall_overlap: OverlapPeak, motion: MotionStats) -> Result<()> {
        if let Some(i) = motion.non_finite {
            return Err(BimixError::Unstable {
                step,
                particle: Some(i),
                cause: Instability::NonFinite,
                what: "position or velocity became non-finite (NaN/inf)".into(),
                advice: format!("The integration diverged: {LOWER_DT}"),
            });
        }
        if overlap.ratio > self.max_overlap_fraction {
            return Err(BimixError::Unstable {
                step,
                particle: Some(overlap.i),
                cause: Instability::Overlap,
                what: format!(
                    "overlap of particles {} and {} is {:.1}% of the smaller radius (limit {:.1}%)",
                    overlap.i,
                    overlap.j,
                    100.0 * overlap.ratio,
                    100.0 * self.max_overlap_fraction
                ),
                advice: "The stiffness is too soft for the applied stress or the timestep too large: raise \
                         material.kn (or contact_modulus), lower integration.preparation_dt_fraction \
                         (deposit, compression) or integration.dt_fraction (shear), or raise guard.max_overlap_fraction if large overlaps are intended"
                    .into(),
            });
        }
        if wall_overlap.ratio > self.max_overlap_fraction {
            return Err(BimixError::Unstable {
                step,
                particle: Some(wall_overlap.i),
                cause: Instability::WallOverlap,
                what: format!(
                    "particle {} overlaps wall {} by {:.1}% of its radius (limit {:.1}%)",
                    wall_overlap.i,
                    wall_overlap.j,
                    100.0 * wall_overlap.ratio,
                    100.0 * self.max_overlap_fraction
                ),
                advice: "The wall stiffness is too soft for the stress, or the servo too fast: raise material.wall_kn \
                         or lower compress.servo_gain / compress.max_wall_speed"
                    .into(),
            });
        }
        if motion.max_speed > self.max_speed {
            return Err(BimixError::Unstable {
                step,
                particle: Some(motion.fastest),
                cause: Instability::Speed,
                what: format!(
                    "speed {:.3e} m/s exceeds guard.max_speed = {} m/s (kinetic energy blow-up)",
                    motion.max_speed, self.max_speed
                ),
                advice: format!("{LOWER_DT}; if such speeds are physical, raise guard.max_speed"),
            });
        }
        Ok(())
    }
}
