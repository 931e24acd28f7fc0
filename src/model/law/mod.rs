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

mod contact;
mod hertz;
mod linear;
mod stiffness;

pub use hertz::{HertzMindlin, HertzNormal};
pub use contact::{ContactLaw, PairInput, PairOutput};
pub use linear::{LinearCoulomb, NormalOnly};
pub use stiffness::{PairNormal, StiffnessRule, WALL_RADIUS};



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

