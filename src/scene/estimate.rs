//! What a scene will cost before anything is built: the deposition's gravity, its timestep,
//! the cloud's height and fall, a relative cost for schedulers.

use super::spec::{GravityFactor, Scene};
use crate::mixture::MixturePlan;

/// The typical (near-largest) impact speed of a deposition at 1 g under local damping 0.7, as
/// measured in the legacy protocol's deposits: their largest overlap at any step, through
/// v = overlap sqrt(k / m_heaviest), is 0.1-0.26 m/s in 2D at alpha 2, 5, 9.5 and in 3D at alpha 1.4
/// (reference/methods/README.md, "Where the steps go"). It scales with sqrt of the damped gravity.
const IMPACT_SPEED_AT_1G: f64 = 0.2;


impl Scene {
    /// The timestep fraction of the frictionless preparation: integration.preparation_dt_fraction,
    /// or integration.dt_fraction where that is 0.
    pub fn preparation_dt_fraction(&self) -> f64 {
        let f = self.integration.preparation_dt_fraction;
        if f > 0.0 {
            f
        } else {
            self.integration.dt_fraction
        }
    }

    /// The deposition's gravity factor. "auto": the estimated impact overlap of the heaviest
    /// particle on a small one, delta_1 = v sqrt(m_heaviest / k_pair) / r_small at 1 g (v the
    /// measured typical impact speed, scaled with sqrt of the damped gravity), grows as
    /// sqrt(factor); the factor is (impact_overlap / delta_1)^2, kept within [1, max_gravity_factor].
    /// So stiff, light grains (3D) fall fast, and heavy large disks on soft contacts (2D, alpha 5
    /// and 9.5) fall as before.
    pub fn deposit_gravity(&self) -> f64 {
        match self.deposit.gravity_factor {
            GravityFactor::Fixed(g) => g,
            GravityFactor::Auto => {
                let m = &self.mixture;
                let ds = m.d_small.value();
                let d_heavy = if m.p_percent > 0.0 { m.alpha * ds } else { ds };
                let mass = self.mass_convention().mass_inertia(self.material.density.value(), 0.5 * d_heavy).0;
                // The pair's stiffness at the target overlap (a linear law's at any).
                let k = self.contact_model().law.stiffness(0.5 * d_heavy, 0.5 * ds, self.deposit.impact_overlap * 0.5 * ds).0;
                let damped = (1.0 - self.damping.local) * self.integration.gravity.value();
                let v = IMPACT_SPEED_AT_1G * (damped / (0.3 * 9.81)).sqrt();
                let delta1 = v * (mass / k).sqrt() / (0.5 * ds);
                if !(delta1 > 0.0 && delta1.is_finite()) {
                    return 1.0;
                }
                (self.deposit.impact_overlap / delta1).powi(2).clamp(1.0, self.deposit.max_gravity_factor)
            }
        }
    }

    /// The settle factor (`deposit.settle_gravity_factor`) for a pile of total mass `pile_mass`
    /// (kg; per unit thickness in 2D), or None where the schedule is off: a fixed factor as given,
    /// "auto" the largest at which the pile's weight is settle_load_fraction of the target load
    /// (the bottom wall, frictionless side walls, carries all of it), at most max_gravity_factor.
    /// Off where that does not exceed the fall's factor.
    pub fn settle_gravity(&self, pile_mass: f64) -> Option<f64> {
        let g = match self.deposit.settle_gravity_factor {
            GravityFactor::Fixed(g) => g,
            GravityFactor::Auto => {
                // The top wall's area: B in 2D (per unit thickness), B^2 in 3D.
                let load = self.compress.target_stress.value() * self.box_.width.value().powi(self.dim as i32 - 1);
                let weight = pile_mass * self.integration.gravity.value();
                (self.deposit.settle_load_fraction * load / weight).min(self.deposit.max_gravity_factor)
            }
        };
        (g.is_finite() && g > self.deposit_gravity()).then_some(g)
    }

    /// Before anything is built: the timestep the engine will take (its critical estimate for
    /// the smallest grain present, times the preparation's fraction), the height of the generated
    /// cloud (its solid measure spread over the column at box.generation_fraction) and the steps
    /// its fall takes at the damped deposition gravity.
    pub(crate) fn fall_estimate(&self, plan: &MixturePlan) -> (f64, f64, u64) {
        let m = &self.mixture;
        let conv = self.mass_convention();
        let law = self.contact_model().law;
        let d_min = if plan.n_small > 0 { plan.d_small } else { plan.d_large } * (1.0 - m.deviation);
        let d_max = if plan.n_large > 0 { plan.d_large } else { plan.d_small } * (1.0 + m.deviation);
        let (r_min, r_max) = (0.5 * d_min, 0.5 * d_max);
        let mass = conv.mass_inertia(self.material.density.value(), r_min).0;
        let dt = self.preparation_dt_fraction() * crate::engine::timestep::particle_critical(mass, r_min, r_max, &law, true, self.guard.max_overlap_fraction);
        let d = self.dim as i32;
        let cloud_height = (plan.n_small as f64 * crate::mixture::mean_measure_of(m.distribution, self.dim, plan.d_small, m.deviation)
            + plan.n_large as f64 * crate::mixture::mean_measure_of(m.distribution, self.dim, plan.d_large, m.deviation))
            / (self.box_.generation_fraction * self.box_.width.value().powi(d - 1));
        // (Gravity is positive here: check_fields refuses anything below 0.01 m/s^2.)
        let steps = self.free_fall_steps(cloud_height, dt);
        (dt, cloud_height, steps)
    }

    /// A relative cost of preparing this scene, particles x the cloud's fall in steps: what a
    /// scheduler needs to start the longest cases first (not a time; 0 for a scene that does
    /// not validate).
    pub fn estimated_cost(&self) -> f64 {
        let Ok(plan) = self.mixture_plan() else { return 0.0 };
        let (_, _, steps) = self.fall_estimate(&plan);
        (plan.n_small + plan.n_large) as f64 * steps as f64
    }

    /// Steps the top of the generated cloud (height `cloud_height`) takes to fall to the bottom at
    /// the damped acceleration (1 - local damping) x deposition gravity: the reference against which
    /// the deposition's cost is read (a stage can end no earlier than its last grain has landed).
    pub fn free_fall_steps(&self, cloud_height: f64, dt: f64) -> u64 {
        let a = (1.0 - self.damping.local) * self.integration.gravity.value() * self.deposit_gravity();
        if !(a > 0.0 && dt > 0.0) {
            return 0;
        }
        ((2.0 * cloud_height / a).sqrt() / dt).ceil() as u64
    }
}
