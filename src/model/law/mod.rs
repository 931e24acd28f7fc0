//! Contact force laws, one small plug-in each behind [`ContactLaw`] (as LAMMPS pair styles).
//!
//! The scene names the law (`material.law`); [`Law`] holds its parameters and answers what the
//! rest of the code asks of any law (stiffness for the timestep and the servo, stored energy, the
//! overlap a force causes). The engine runs one monomorphised law per stage ([`with_law!`]): it
//! hands the law a contact's geometry and kinematics ([`PairInput`]) and the law computes its own
//! stiffness from the two radii and the overlap, returns the force on body `i` and updates the
//! tangential history it owns. A law declares whether it needs tangential history and spins at
//! all (`TANGENTIAL`): the frictionless preparation runs the normal-only form of its law, which
//! stores no shear springs and integrates no rotations ("model no more than the scene needs").
//!
//! A new law: a file here with its parameters, a [`ContactLaw`] impl (normal-only and
//! frictional forms), a [`Law`] variant, one arm in [`with_law!`], and its name in the scene.

mod hertz;
mod linear;

pub use hertz::{HertzMindlin, HertzNormal};
pub use linear::{LinearCoulomb, NormalOnly, StiffnessRule};

use crate::dim::{Dim, Linear};

/// The radius a wall is given in a contact: a flat wall is a sphere of infinite radius, so the
/// reduced radius r1 r2 / (r1 + r2) of a particle-wall contact is the particle's.
pub const WALL_RADIUS: f64 = f64::INFINITY;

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

/// The scene's contact law with its parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Law {
    /// PFC's linear model: normal and shear springs from a [`StiffnessRule`], Coulomb slider.
    Linear(StiffnessRule),
    /// Hertz's normal force and Mindlin's no-slip tangential stiffness (spheres).
    HertzMindlin(HertzMindlin),
}

impl Law {
    /// The name the scene gives it (`material.law`).
    pub fn name(&self) -> &'static str {
        match self {
            Law::Linear(_) => "linear",
            Law::HertzMindlin(_) => "hertz_mindlin",
        }
    }

    /// Tangent normal and tangential stiffness (dF/d overlap) of a contact between radii `ri`
    /// and `rj` ([`WALL_RADIUS`] for a wall) at `overlap` (the linear law ignores it).
    #[inline]
    pub fn stiffness(&self, ri: f64, rj: f64, overlap: f64) -> (f64, f64) {
        match self {
            Law::Linear(rule) => rule.contact(ri, rj),
            Law::HertzMindlin(h) => h.stiffness(ri, rj, overlap),
        }
    }

    /// Whether [`Law::stiffness`] depends on the overlap (callers may then skip computing it).
    pub fn stiffness_needs_overlap(&self) -> bool {
        !matches!(self, Law::Linear(_))
    }

    /// Elastic energy stored in the normal spring at `overlap`.
    pub fn normal_energy(&self, ri: f64, rj: f64, overlap: f64) -> f64 {
        match self {
            Law::Linear(rule) => 0.5 * rule.contact(ri, rj).0 * overlap * overlap,
            Law::HertzMindlin(h) => h.normal_energy(ri, rj, overlap),
        }
    }

    /// The overlap at which the elastic normal force is `force`.
    pub fn overlap_under(&self, ri: f64, rj: f64, force: f64) -> f64 {
        match self {
            Law::Linear(rule) => force / rule.contact(ri, rj).0,
            Law::HertzMindlin(h) => h.overlap_under(ri, rj, force),
        }
    }
}

/// Run `$body` with `$law` bound to the stage's force law: the scene's law, in its normal-only
/// form when the friction table is zero. Each arm is monomorphised: no dispatch per pair.
#[macro_export]
macro_rules! with_law {
    ($law_spec:expr, $tangential:expr, |$law:ident| $body:expr) => {
        match ($law_spec, $tangential) {
            ($crate::model::Law::Linear(rule), false) => {
                let $law = &$crate::model::NormalOnly(rule);
                $body
            }
            ($crate::model::Law::Linear(rule), true) => {
                let $law = &$crate::model::LinearCoulomb(rule);
                $body
            }
            ($crate::model::Law::HertzMindlin(h), false) => {
                let $law = &$crate::model::HertzNormal(h);
                $body
            }
            ($crate::model::Law::HertzMindlin(h), true) => {
                let $law = &h;
                $body
            }
        }
    };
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
