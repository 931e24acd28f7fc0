//! Contact force laws, one small plug-in each behind [`ContactLaw`].
//!
//! The engine calls a law once per touching pair (and per touching particle-wall pair) with the
//! contact geometry and kinematics; the law returns the force on body `i` and updates the
//! tangential history it owns. A law declares whether it needs tangential history and spins at all
//! (`TANGENTIAL`): the frictionless preparation stage uses [`NormalOnly`], so it stores no shear
//! springs and integrates no rotations ("model no more than the scene needs").

use crate::dim::{Dim, Linear};

/// Geometry and kinematics of one contact, seen from body `i`.
#[derive(Clone, Copy, Debug)]
pub struct PairInput<D: Dim> {
    /// Unit normal from i towards j (for a wall: from the particle into the wall).
    pub n: D::Vec,
    /// Overlap, > 0 when touching.
    pub overlap: f64,
    pub kn: f64,
    pub ks: f64,
    pub mu: f64,
    /// Velocity of j's contact point relative to i's (only filled when the law needs it).
    pub dv: D::Vec,
    /// Reduced mass m_i m_j / (m_i + m_j) (for viscous damping).
    pub m_eff: f64,
    /// Viscous damping ratio (fraction of critical).
    pub beta: f64,
}

/// What a law returns: the force on i (j receives the opposite), split in normal magnitude and
/// the tangential vector (for torques and output).
#[derive(Clone, Copy, Debug, Default)]
pub struct PairOutput<D: Dim> {
    pub fn_mag: f64,
    pub fs: D::Vec,
}

impl<D: Dim> PairOutput<D> {
    /// Total force on body i.
    #[inline]
    pub fn force_on_i(&self, n: D::Vec) -> D::Vec {
        self.fs - n * self.fn_mag
    }
}

pub trait ContactLaw<D: Dim>: Sync + Send {
    /// Needs tangential springs (contact history) and particle spins.
    const TANGENTIAL: bool;
    /// Needs relative velocities (viscous damping or shear).
    fn needs_velocity(&self, beta: f64) -> bool {
        Self::TANGENTIAL || beta > 0.0
    }
    /// Force on i; `shear` is the contact's tangential spring (force on i), updated in place.
    fn force(&self, c: &PairInput<D>, shear: &mut D::Vec, dt: f64) -> PairOutput<D>;
}

/// Linear normal spring (plus optional viscous dashpot), no tension, no tangential force.
#[derive(Clone, Copy, Debug, Default)]
pub struct NormalOnly;

#[inline]
fn normal_force<D: Dim>(c: &PairInput<D>) -> f64 {
    let mut f = c.kn * c.overlap;
    if c.beta > 0.0 {
        // dv . n < 0 when approaching: the dashpot adds repulsion then, and pulls when separating.
        let cn = 2.0 * c.beta * (c.m_eff * c.kn).sqrt();
        f -= cn * D::dot(c.dv, c.n);
    }
    f.max(0.0) // no tension
}

impl<D: Dim> ContactLaw<D> for NormalOnly {
    const TANGENTIAL: bool = false;
    #[inline]
    fn force(&self, c: &PairInput<D>, _shear: &mut D::Vec, _dt: f64) -> PairOutput<D> {
        PairOutput { fn_mag: normal_force::<D>(c), fs: D::Vec::ZERO }
    }
}

/// PFC's linear model: normal spring, incremental shear spring rotated with the contact normal,
/// Coulomb cap |Fs| <= mu Fn, optional viscous damping on both.
#[derive(Clone, Copy, Debug, Default)]
pub struct LinearCoulomb;

impl<D: Dim> ContactLaw<D> for LinearCoulomb {
    const TANGENTIAL: bool = true;
    #[inline]
    fn force(&self, c: &PairInput<D>, shear: &mut D::Vec, dt: f64) -> PairOutput<D> {
        let fn_mag = normal_force::<D>(c);
        // Rotate the stored spring into the current tangent plane, keeping its magnitude.
        let old = *shear;
        let old_mag = old.norm();
        let mut s = old - c.n * D::dot(old, c.n);
        let m = s.norm();
        if m > 0.0 {
            s = s * (old_mag / m);
        }
        let vt = c.dv - c.n * D::dot(c.dv, c.n);
        // j's contact point moving relative to i drags i along: spring force on i grows along vt.
        s += vt * (c.ks * dt);
        let cap = c.mu * fn_mag;
        let sm = s.norm();
        let sliding = sm > cap;
        if sliding {
            s = if sm > 0.0 { s * (cap / sm) } else { s };
        }
        *shear = s;
        let mut fs = s;
        if c.beta > 0.0 && !sliding {
            let ct = 2.0 * c.beta * (c.m_eff * c.ks).sqrt();
            fs += vt * ct;
            let fm = fs.norm();
            if fm > cap && fm > 0.0 {
                fs = fs * (cap / fm);
            }
        }
        PairOutput { fn_mag, fs }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dim::D2;
    use glam::DVec2;

    fn input(dv: DVec2, mu: f64) -> PairInput<D2> {
        PairInput { n: DVec2::X, overlap: 1e-5, kn: 1e6, ks: 1e6, mu, dv, m_eff: 1.0, beta: 0.0 }
    }

    #[test]
    fn normal_spring_no_tension() {
        let mut s = DVec2::ZERO;
        let o = NormalOnly.force(&input(DVec2::ZERO, 0.0), &mut s, 1e-6);
        assert_eq!(o.fn_mag, 10.0);
        assert_eq!(o.force_on_i(DVec2::X), DVec2::new(-10.0, 0.0));
        let mut c = input(DVec2::new(5.0, 0.0), 0.0);
        c.beta = 1.0;
        let o = NormalOnly.force(&c, &mut s, 1e-6);
        assert_eq!(o.fn_mag, 0.0, "a separating dashpot must not pull");
    }

    #[test]
    fn shear_spring_accumulates_then_caps_at_coulomb() {
        let mut s = DVec2::ZERO;
        let c = input(DVec2::new(0.0, 1.0), 0.5);
        let o = LinearCoulomb.force(&c, &mut s, 1e-6);
        assert!((o.fs.y - 1.0).abs() < 1e-12);
        for _ in 0..100 {
            LinearCoulomb.force(&c, &mut s, 1e-6);
        }
        assert!((s.length() - 5.0).abs() < 1e-12, "capped at mu Fn = 5 N, got {s}");
    }
}
