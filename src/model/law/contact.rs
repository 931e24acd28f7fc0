//! The contact-law interface every law implements (LAMMPS' pair styles, one plug-in each): what a
//! law is given about one contact, what it returns, and the Coulomb shear spring the frictional
//! laws share.

use super::stiffness::StiffnessRule;
use crate::dim::{Dim, Linear};

/// Geometry and kinematics of one contact, seen from body `i`.
#[derive(Clone, Copy, Debug)]
pub struct PairInput<D: Dim> {
    /// Unit normal from i towards j (for a wall: from the particle into the wall).
    pub n: D::Vec,
    /// Overlap, > 0 when touching.
    pub overlap: f64,
    /// Radii of the two bodies; `rj` is [`WALL_RADIUS`] for a wall.
    pub ri: f64,
    pub rj: f64,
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
    /// The stiffness rule when this law is the frictionless linear spring: the engine then runs
    /// its specialised pair loop (the same arithmetic, decided once per pass).
    fn linear_normal_only(&self) -> Option<StiffnessRule> {
        None
    }
}

/// The shear spring shared by the frictional laws: rotate the stored spring into the current
/// tangent plane (keeping its magnitude), add `ks dt` times the tangential relative velocity
/// (j's contact point moving relative to i drags i along), cap at `cap` = mu Fn; then a dashpot
/// `ct` (0 = none) while sticking, the total capped again. Returns the tangential force on i.
#[inline]
pub(crate) fn coulomb_spring<D: Dim>(c: &PairInput<D>, shear: &mut D::Vec, dt: f64, ks: f64, cap: f64, ct: f64) -> D::Vec {
    let old = *shear;
    let old_mag = old.norm();
    let mut s = old - c.n * D::dot(old, c.n);
    let m = s.norm();
    if m > 0.0 {
        s = s * (old_mag / m);
    }
    let vt = c.dv - c.n * D::dot(c.dv, c.n);
    s += vt * (ks * dt);
    let sm = s.norm();
    let sliding = sm > cap;
    if sliding {
        s = if sm > 0.0 { s * (cap / sm) } else { s };
    }
    *shear = s;
    let mut fs = s;
    if c.beta > 0.0 && !sliding {
        fs += vt * ct;
        let fm = fs.norm();
        if fm > cap && fm > 0.0 {
            fs = fs * (cap / fm);
        }
    }
    fs
}
