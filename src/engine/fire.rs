//! FIRE, the fast inertial relaxation engine (Bitzek, Koskinen, Gähler, Moseler & Gumbsch,
//! Phys. Rev. Lett. 97, 170201, 2006): the standard way to bring a frictionless jammed packing to
//! its static equilibrium. Instead of local damping, the motion keeps its inertia while it runs
//! downhill (the power P = F . v is positive), is steered towards the force,
//! v <- (1 - a) v + a |v| F / |F| (norms over the whole system), and is stopped dead the step
//! P turns negative, when the time step and the mixing restart.
//!
//! The grains' masses differ (by alpha^2 in 2D, alpha^3 in 3D): FIRE runs in mass-weighted
//! coordinates sqrt(m) x, where |v|^2 = sum m v^2, |F|^2 = sum F^2 / m and the steering is along
//! the acceleration F / m. In plain coordinates the steering under gravity (F ~ m g) would move a
//! large grain alpha^2 times faster than a small one.
//!
//! One pass a step: the law of motion applies the mixing with the norms and the power of the step
//! before (FIRE's decision lags one step, against two global reductions a step in the textbook
//! form); the sums are reduced per chunk in a fixed order (the same bits on any thread count).
//! The time step adapts between `dt_min` and the scene's own step (FIRE's growth beyond it would
//! pass the leapfrog's stability limit: DEM contacts are already integrated near it).

use crate::error::{BimixError, Result};

/// FIRE's constants (Bitzek et al. 2006, Table I's values; the time step never exceeds the
/// scene's, see the module's comment).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FireParams {
    /// Steps of positive power before the step grows and the mixing decays.
    pub n_delay: u32,
    pub f_inc: f64,
    pub f_dec: f64,
    pub a_start: f64,
    pub f_a: f64,
    /// Smallest step, as a fraction of the scene's.
    pub dt_min_fraction: f64,
    /// Keep the scene's local damping on the velocity update under FIRE's mixing and restarts
    /// (not FIRE's textbook form: a variant measured against it).
    pub damped: bool,
}

impl Default for FireParams {
    fn default() -> Self {
        FireParams { n_delay: 5, f_inc: 1.1, f_dec: 0.5, a_start: 0.1, f_a: 0.99, dt_min_fraction: 0.02, damped: false }
    }
}

/// What the law of motion applies this step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FireMix {
    /// Start from rest (the power turned negative last step).
    pub freeze: bool,
    /// v <- keep v + steer F / m.
    pub keep: f64,
    pub steer: f64,
    /// Local damping on the update too ([`FireParams::damped`]).
    pub damped: bool,
}

/// The law of motion's sums over the mobile particles, this step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FireSums {
    /// F . v
    pub power: f64,
    /// sum m |v|^2
    pub vv: f64,
    /// sum |F|^2 / m
    pub ff: f64,
}

impl FireSums {
    pub fn add(self, o: FireSums) -> FireSums {
        FireSums { power: self.power + o.power, vv: self.vv + o.vv, ff: self.ff + o.ff }
    }
}

/// FIRE's state between steps.
#[derive(Clone, Debug)]
pub struct Fire {
    pub params: FireParams,
    a: f64,
    positive: u32,
    dt_max: f64,
    dt: f64,
    last: FireSums,
    freeze: bool,
    /// Steps at which the power turned negative (how often the motion was stopped).
    pub restarts: u64,
}

impl Fire {
    /// FIRE from rest at the scene's step `dt`.
    pub fn new(params: FireParams, dt: f64) -> Result<Fire> {
        let p = params;
        let bad = |field: &str, v: f64, want: &str| Err(BimixError::invalid(&format!("deposit.fire.{field}"), v, want));
        if !(p.f_inc > 1.0 && p.f_inc.is_finite()) {
            return bad("f_inc", p.f_inc, "a factor above 1");
        }
        if !(p.f_dec > 0.0 && p.f_dec < 1.0) {
            return bad("f_dec", p.f_dec, "a factor in (0, 1)");
        }
        if !(p.a_start > 0.0 && p.a_start < 1.0) {
            return bad("a_start", p.a_start, "a mixing in (0, 1)");
        }
        if !(p.f_a > 0.0 && p.f_a <= 1.0) {
            return bad("f_a", p.f_a, "a factor in (0, 1]");
        }
        if !(p.dt_min_fraction > 0.0 && p.dt_min_fraction <= 1.0) {
            return bad("dt_min_fraction", p.dt_min_fraction, "a fraction in (0, 1]");
        }
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(BimixError::invalid("integration.dt", dt, "a positive time step before FIRE starts"));
        }
        Ok(Fire { params, a: p.a_start, positive: 0, dt_max: dt, dt, last: FireSums::default(), freeze: true, restarts: 0 })
    }

    /// The step to take now.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The scene's step, restored when FIRE ends.
    pub fn dt_max(&self) -> f64 {
        self.dt_max
    }

    /// This step's mixing, from the last step's norms.
    pub fn mix(&self) -> FireMix {
        let steer = if self.last.ff > 0.0 { self.a * (self.last.vv / self.last.ff).sqrt() } else { 0.0 };
        FireMix { freeze: self.freeze, keep: 1.0 - self.a, steer, damped: self.params.damped }
    }

    /// FIRE's decision on the step just taken.
    pub fn update(&mut self, sums: FireSums) {
        let p = self.params;
        self.last = sums;
        if sums.power > 0.0 {
            self.freeze = false;
            self.positive += 1;
            if self.positive > p.n_delay {
                self.dt = (self.dt * p.f_inc).min(self.dt_max);
                self.a *= p.f_a;
            }
        } else {
            self.freeze = true;
            self.restarts += 1;
            self.positive = 0;
            self.dt = (self.dt * p.f_dec).max(p.dt_min_fraction * self.dt_max);
            self.a = p.a_start;
            // From rest: the first step's velocity is F dt / m, whose norm the mixing would
            // otherwise take from the stopped motion.
            self.last.vv = 0.0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn power_turning_negative_stops_the_motion_and_shrinks_the_step() {
        let mut f = Fire::new(FireParams::default(), 1.0).unwrap();
        assert!(f.mix().freeze, "FIRE starts from rest");
        for _ in 0..5 {
            f.update(FireSums { power: 1.0, vv: 4.0, ff: 1.0 });
        }
        assert_eq!((f.dt(), f.a), (1.0, 0.1), "no growth nor decay within n_delay steps");
        f.update(FireSums { power: 1.0, vv: 4.0, ff: 1.0 });
        assert_eq!(f.dt(), 1.0, "never beyond the scene's step");
        assert!((f.a - 0.099).abs() < 1e-15);
        let m = f.mix();
        assert!(!m.freeze && (m.keep - 0.901).abs() < 1e-15 && (m.steer - 0.099 * 2.0).abs() < 1e-15, "{m:?}");
        f.update(FireSums { power: -1.0, vv: 4.0, ff: 1.0 });
        assert_eq!((f.dt(), f.a, f.restarts), (0.5, 0.1, 1));
        let m = f.mix();
        assert!(m.freeze && m.steer == 0.0, "{m:?}");
        for _ in 0..40 {
            f.update(FireSums { power: -1.0, vv: 0.0, ff: 1.0 });
        }
        assert_eq!(f.dt(), 0.02, "the step's floor");
    }

    #[test]
    fn bad_constants_are_refused_by_name() {
        for (p, field) in [
            (FireParams { f_inc: 1.0, ..Default::default() }, "f_inc"),
            (FireParams { f_dec: 1.0, ..Default::default() }, "f_dec"),
            (FireParams { a_start: 0.0, ..Default::default() }, "a_start"),
            (FireParams { f_a: f64::NAN, ..Default::default() }, "f_a"),
            (FireParams { dt_min_fraction: 0.0, ..Default::default() }, "dt_min_fraction"),
        ] {
            let e = Fire::new(p, 1e-6).unwrap_err().to_string();
            assert!(e.contains(field), "{e}");
        }
    }
}
