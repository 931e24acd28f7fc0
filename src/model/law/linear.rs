//! PFC's linear contact model: constant normal and shear springs, no tension, Coulomb slider,
//! optional viscous dashpots (c = 2 beta sqrt(m* k)).

use super::contact::{coulomb_spring, ContactLaw, PairInput, PairOutput};
use super::stiffness::StiffnessRule;
use crate::dim::{Dim, Linear};


/// Linear normal spring (plus optional viscous dashpot), no tension, no tangential force.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NormalOnly(pub StiffnessRule);

#[inline]
fn normal_force<D: Dim>(c: &PairInput<D>, kn: f64) -> f64 {
    let mut f = kn * c.overlap;
    if c.beta > 0.0 {
        // dv . n < 0 when approaching: the dashpot adds repulsion then, and pulls when separating.
        let cn = 2.0 * c.beta * (c.m_eff * kn).sqrt();
        f -= cn * D::dot(c.dv, c.n);
    }
    f.max(0.0) // no tension
}

impl<D: Dim> ContactLaw<D> for NormalOnly {
    const TANGENTIAL: bool = false;
    #[inline]
    fn force(&self, c: &PairInput<D>, _shear: &mut D::Vec, _dt: f64) -> PairOutput<D> {
        let (kn, _) = self.0.contact(c.ri, c.rj);
        PairOutput { fn_mag: normal_force::<D>(c, kn), fs: D::Vec::ZERO }
    }
    fn linear_normal_only(&self) -> Option<StiffnessRule> {
        Some(self.0)
    }
}

/// PFC's linear model: normal spring, incremental shear spring rotated with the contact normal,
/// Coulomb cap |Fs| <= mu Fn, optional viscous damping on both.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearCoulomb(pub StiffnessRule);

impl<D: Dim> ContactLaw<D> for LinearCoulomb {
    const TANGENTIAL: bool = true;
    #[inline]
    fn force(&self, c: &PairInput<D>, shear: &mut D::Vec, dt: f64) -> PairOutput<D> {
        let (kn, ks) = self.0.contact(c.ri, c.rj);
        let fn_mag = normal_force::<D>(c, kn);
        let ct = if c.beta > 0.0 { 2.0 * c.beta * (c.m_eff * ks).sqrt() } else { 0.0 };
        let fs = coulomb_spring(c, shear, dt, ks, c.mu * fn_mag, ct);
        PairOutput { fn_mag, fs }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dim::D2;
    use glam::DVec2;

    const RULE: StiffnessRule = StiffnessRule::Particle { kn: 2e6, ks: 2e6, wall_kn: 1e9, wall_ks: 1e9 };

    fn input(dv: DVec2, mu: f64) -> PairInput<D2> {
        PairInput { n: DVec2::X, overlap: 1e-5, ri: 1e-3, rj: 1e-3, mu, dv, m_eff: 1.0, beta: 0.0 }
    }

    #[test]
    fn normal_spring_no_tension() {
        let mut s = DVec2::ZERO;
        let o = NormalOnly(RULE).force(&input(DVec2::ZERO, 0.0), &mut s, 1e-6);
        assert_eq!(o.fn_mag, 10.0);
        assert_eq!(o.force_on_i(DVec2::X), DVec2::new(-10.0, 0.0));
        let mut c = input(DVec2::new(5.0, 0.0), 0.0);
        c.beta = 1.0;
        let o = NormalOnly(RULE).force(&c, &mut s, 1e-6);
        assert_eq!(o.fn_mag, 0.0, "a separating dashpot must not pull");
    }

    #[test]
    fn shear_spring_accumulates_then_caps_at_coulomb() {
        let mut s = DVec2::ZERO;
        let c = input(DVec2::new(0.0, 1.0), 0.5);
        let o = LinearCoulomb(RULE).force(&c, &mut s, 1e-6);
        assert!((o.fs.y - 1.0).abs() < 1e-12);
        for _ in 0..100 {
            LinearCoulomb(RULE).force(&c, &mut s, 1e-6);
        }
        assert!((s.length() - 5.0).abs() < 1e-12, "capped at mu Fn = 5 N, got {s}");
    }

    #[test]
    fn series_stiffness_and_modulus_rule() {
        let r = StiffnessRule::Particle { kn: 1.5e7, ks: 1.5e7, wall_kn: 1.3e9, wall_ks: 1.3e9 };
        assert_eq!(r.pair(1.0, 2.0).0, 7.5e6);
        let (kw, _) = r.wall(1.0);
        assert!((kw - 1.5e7 * 1.3e9 / (1.5e7 + 1.3e9)).abs() < 1e-6);
        assert_eq!(r.contact(1.0, super::super::stiffness::WALL_RADIUS), r.wall(1.0));
        let m = StiffnessRule::ContactModulus { ec: 1e7, kn_ks_ratio: 1.0 };
        assert_eq!(m.pair(0.5e-3, 0.7e-3), (4.0 * 1e7 * 0.5e-3, 4.0 * 1e7 * 0.5e-3));
    }
}
