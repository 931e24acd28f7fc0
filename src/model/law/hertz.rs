//! Hertz's normal force with Mindlin's no-slip tangential stiffness, for spheres of one elastic
//! material (walls are half-spaces of the same material), as LIGGGHTS' `hertz` with
//! `tangential history` and PFC's Hertz-Mindlin model:
//!
//! - contact radius a = sqrt(R* delta), R* = r1 r2 / (r1 + r2) (a wall: R* = r);
//! - normal: Fn = 4/3 E* sqrt(R*) delta^(3/2), tangent stiffness Sn = 2 E* a;
//! - tangential: incremental spring of stiffness St = 8 G* a (as PFC's model: each step adds
//!   St dt v_t to the stored force), Coulomb cap mu Fn;
//! - damping (optional, `viscous_ratio` = beta): gamma = 2 sqrt(5/6) beta sqrt(m* S) on both,
//!   the form LIGGGHTS uses with beta = -ln e / sqrt(ln^2 e + pi^2) from a restitution e. It
//!   makes the restitution independent of the impact speed (tests/contact_laws.rs);
//! - E* = E / (2 (1 - nu^2)), G* = E / (4 (2 - nu)(1 + nu)) for two bodies of one material.

use super::contact::{coulomb_spring, ContactLaw, PairInput, PairOutput};
use super::stiffness::WALL_RADIUS;
use crate::dim::{Dim, Linear};

/// Hertz-Mindlin parameters, as the reduced moduli of a contact between two bodies of one material.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HertzMindlin {
    /// E* = E / (2 (1 - nu^2)).
    pub e_star: f64,
    /// G* = E / (4 (2 - nu)(1 + nu)).
    pub g_star: f64,
}

/// 2 sqrt(5/6): the factor of Tsuji's damping in LIGGGHTS' Hertz model.
const DAMPING_FACTOR: f64 = 1.825_741_858_350_553_8;

impl HertzMindlin {
    /// From Young's modulus `young` (Pa) and Poisson's ratio `poisson` of the one material.
    pub fn from_material(young: f64, poisson: f64) -> Self {
        HertzMindlin {
            e_star: young / (2.0 * (1.0 - poisson * poisson)),
            g_star: young / (4.0 * (2.0 - poisson) * (1.0 + poisson)),
        }
    }

    #[inline]
    fn reduced_radius(ri: f64, rj: f64) -> f64 {
        if rj == WALL_RADIUS {
            ri
        } else {
            ri * rj / (ri + rj)
        }
    }

    /// Tangent normal stiffness 2 E* a and Mindlin's tangential 8 G* a at `overlap`.
    #[inline]
    pub fn stiffness(&self, ri: f64, rj: f64, overlap: f64) -> (f64, f64) {
        let a = (Self::reduced_radius(ri, rj) * overlap.max(0.0)).sqrt();
        (2.0 * self.e_star * a, 8.0 * self.g_star * a)
    }

    /// 8/15 E* sqrt(R*) delta^(5/2) = 2/5 Fn delta.
    pub fn normal_energy(&self, ri: f64, rj: f64, overlap: f64) -> f64 {
        let d = overlap.max(0.0);
        8.0 / 15.0 * self.e_star * Self::reduced_radius(ri, rj).sqrt() * d * d * d.sqrt()
    }

    /// delta = (3 F / (4 E* sqrt(R*)))^(2/3).
    pub fn overlap_under(&self, ri: f64, rj: f64, force: f64) -> f64 {
        (3.0 * force / (4.0 * self.e_star * Self::reduced_radius(ri, rj).sqrt())).powf(2.0 / 3.0)
    }

    /// Elastic and damped normal force (no tension) and the tangential stiffness at this contact.
    #[inline]
    fn normal<D: Dim>(&self, c: &PairInput<D>) -> (f64, f64) {
        let (sn, st) = self.stiffness(c.ri, c.rj, c.overlap);
        let mut f = 2.0 / 3.0 * sn * c.overlap;
        if c.beta > 0.0 {
            f -= DAMPING_FACTOR * c.beta * (c.m_eff * sn).sqrt() * D::dot(c.dv, c.n);
        }
        (f.max(0.0), st)
    }
}

/// Hertz's normal force alone (the frictionless stages).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HertzNormal(pub HertzMindlin);

impl<D: Dim> ContactLaw<D> for HertzNormal {
    const TANGENTIAL: bool = false;
    #[inline]
    fn force(&self, c: &PairInput<D>, _shear: &mut D::Vec, _dt: f64) -> PairOutput<D> {
        PairOutput { fn_mag: self.0.normal(c).0, fs: D::Vec::ZERO }
    }
}

impl<D: Dim> ContactLaw<D> for HertzMindlin {
    const TANGENTIAL: bool = true;
    #[inline]
    fn force(&self, c: &PairInput<D>, shear: &mut D::Vec, dt: f64) -> PairOutput<D> {
        let (fn_mag, st) = self.normal(c);
        let ct = if c.beta > 0.0 { DAMPING_FACTOR * c.beta * (c.m_eff * st).sqrt() } else { 0.0 };
        let fs = coulomb_spring(c, shear, dt, st, c.mu * fn_mag, ct);
        PairOutput { fn_mag, fs }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dim::D3;
    use glam::DVec3;

    const R: f64 = 0.5e-3;

    fn input(overlap: f64, dv: DVec3, mu: f64) -> PairInput<D3> {
        PairInput { n: DVec3::X, overlap, ri: R, rj: R, mu, dv, m_eff: 1e-6, beta: 0.0 }
    }

    #[test]
    fn normal_force_is_hertz_and_its_derivative_the_stiffness() {
        let h = HertzMindlin::from_material(7e10, 0.25);
        assert!((h.e_star - 7e10 / (2.0 * 0.9375)).abs() < 1.0);
        let d: f64 = 1e-6;
        let f = |d: f64| ContactLaw::<D3>::force(&HertzNormal(h), &input(d, DVec3::ZERO, 0.0), &mut DVec3::default(), 1e-8).fn_mag;
        let exact = 4.0 / 3.0 * h.e_star * (0.5 * R).sqrt() * d.powf(1.5);
        assert!((f(d) / exact - 1.0).abs() < 1e-12, "{} vs {exact}", f(d));
        // Tangent stiffness = dF/d delta (central difference).
        let num = (f(d * 1.001) - f(d * 0.999)) / (0.002 * d);
        assert!((h.stiffness(R, R, d).0 / num - 1.0).abs() < 1e-6);
        // The energy is the integral of the force; the overlap under a force inverts it.
        let e = h.normal_energy(R, R, d);
        assert!((e / (0.4 * exact * d) - 1.0).abs() < 1e-12);
        assert!((h.overlap_under(R, R, exact) / d - 1.0).abs() < 1e-12);
        // A wall is a sphere of infinite radius: R* = r.
        assert!((h.stiffness(R, WALL_RADIUS, d).0 / h.stiffness(R, R, d).0 - 2f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn mindlin_spring_is_8_g_a_then_slides_at_mu_fn() {
        let h = HertzMindlin::from_material(7e10, 0.25);
        let d = 1e-6;
        let dt = 1e-9;
        let mut s = DVec3::ZERO;
        let c = input(d, DVec3::new(0.0, 1e-2, 0.0), 0.5);
        let o = h.force(&c, &mut s, dt);
        let kt = 8.0 * h.g_star * (0.5 * R * d).sqrt();
        assert!((o.fs.y / (kt * 1e-2 * dt) - 1.0).abs() < 1e-12, "{}", o.fs.y);
        for _ in 0..100_000 {
            h.force(&c, &mut s, dt);
        }
        assert!((s.length() / (0.5 * o.fn_mag) - 1.0).abs() < 1e-12, "capped at mu Fn");
    }
}
