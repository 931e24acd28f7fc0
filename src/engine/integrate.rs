//! Law of motion: given a particle's total force (gravity and contacts, from the pass), apply PFC's
//! local non-viscous damping and advance with central differences (leapfrog, PFC's scheme):
//! v(t + dt/2) = v(t - dt/2) + F_d(t) / m dt,  x(t + dt) = x(t) + v(t + dt/2) dt.
//!
//! The damping sign is taken on the velocity at time t, estimated as v(t - dt/2) + F/m dt/2 (as
//! YADE's NewtonIntegrator does): free fall then runs at exactly (1 - alpha) g from the first step,
//! and bimix and YADE follow the same trajectory from the same cloud (tests/crosscheck.rs).

use crate::dim::{Dim, Linear};
use crate::engine::pass::PassSettings;
use rayon::prelude::*;

/// What the integration pass saw, reduced deterministically (max is order-independent).
#[derive(Clone, Copy, Debug, Default)]
pub struct MotionStats {
    /// Largest displacement since the last neighbour rebuild.
    pub max_disp: f64,
    pub max_speed: f64,
    pub fastest: usize,
    /// First particle (lowest index) whose state became non-finite.
    pub non_finite: Option<usize>,
}

impl MotionStats {
    /// Displacement and speed are accumulated squared; this takes the roots.
    pub fn finish(self) -> Self {
        MotionStats { max_disp: self.max_disp.sqrt(), max_speed: self.max_speed.sqrt(), ..self }
    }

    pub fn merge(a: Self, b: Self) -> Self {
        let (max_speed, fastest) = if b.max_speed > a.max_speed || (b.max_speed == a.max_speed && b.fastest < a.fastest) {
            (b.max_speed, b.fastest)
        } else {
            (a.max_speed, a.fastest)
        };
        MotionStats {
            max_disp: a.max_disp.max(b.max_disp),
            max_speed,
            fastest,
            non_finite: match (a.non_finite, b.non_finite) {
                (Some(x), Some(y)) => Some(x.min(y)),
                (x, y) => x.or(y),
            },
        }
    }
}

/// PFC local damping: each component of the force is reduced by alpha |F| against the velocity.
#[inline]
pub fn local_damping<V: Linear>(f: V, v: V, alpha: f64) -> V {
    if alpha == 0.0 {
        return f;
    }
    // sign(v) without branches: velocity signs flip unpredictably in a settling packing.
    f.map2(v, |fk, vk| {
        let s = (vk > 0.0) as i32 as f64 - (vk < 0.0) as i32 as f64;
        fk - alpha * fk.abs() * s
    })
}

/// One particle's leapfrog step under its total force `f` (and torque `t`), with local damping;
/// records its displacement since the last neighbour rebuild (`ref_pos`), speed and finiteness.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn advance_one<D: Dim>(
    x: &mut D::Vec,
    v: &mut D::Vec,
    w: &mut D::Spin,
    f: D::Vec,
    t: D::Spin,
    inv_mass: f64,
    inv_inertia: f64,
    set: &PassSettings<D>,
    rotations: bool,
    ref_pos: D::Vec,
    i: usize,
    st: &mut MotionStats,
) {
    let (dt, alpha) = (set.dt, set.alpha);
    if inv_mass > 0.0 {
        let v_now = *v + f * (0.5 * inv_mass * dt);
        *v += local_damping(f, v_now, alpha) * (inv_mass * dt);
        *x += *v * dt;
    }
    if rotations && inv_inertia > 0.0 {
        let w_now = *w + t * (0.5 * inv_inertia * dt);
        *w += local_damping(t, w_now, alpha) * (inv_inertia * dt);
    }
    let disp = (*x - ref_pos).norm_sq();
    let speed = v.norm_sq();
    if !(x.all_finite() && v.all_finite()) && st.non_finite.is_none() {
        st.non_finite = Some(i);
    }
    st.max_disp = st.max_disp.max(disp);
    if speed > st.max_speed {
        st.max_speed = speed;
        st.fastest = i;
    }
}

/// Sum in fixed-size chunks added in order: the same bits for any thread count.
pub fn ordered_sum(v: &[f64]) -> f64 {
    const CH: usize = 4096;
    let parts: Vec<f64> = v.par_chunks(CH).map(|c| c.iter().sum::<f64>()).collect();
    parts.iter().sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn local_damping_opposes_velocity_per_component() {
        let f = glam::DVec2::new(10.0, -10.0);
        let v = glam::DVec2::new(1.0, 1.0);
        let d = local_damping(f, v, 0.7);
        assert!((d.x - 3.0).abs() < 1e-12 && (d.y + 17.0).abs() < 1e-12, "{d}");
        assert_eq!(local_damping(f, glam::DVec2::ZERO, 0.7), f);
    }
}
