//! Particle kinds, masses and friction per contact type; the contact model that bundles them
//! with the force law.

use crate::dim::Dim;
use crate::model::law::Law;
use serde::{Deserialize, Serialize};

/// Small or large: the two populations of a binary mixture.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[repr(u8)]
pub enum Kind {
    Small = 0,
    Large = 1,
}

impl Kind {
    pub fn name(self) -> &'static str {
        match self {
            Kind::Small => "small",
            Kind::Large => "large",
        }
    }
}

/// The contact types whose friction Table 2 sets separately (spelled LL, LS, SS, PW in files).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ContactType {
    SS,
    LS,
    LL,
    /// Particle-wall.
    PW,
}

impl ContactType {
    pub fn of(a: Kind, b: Kind) -> ContactType {
        match (a, b) {
            (Kind::Small, Kind::Small) => ContactType::SS,
            (Kind::Large, Kind::Large) => ContactType::LL,
            _ => ContactType::LS,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            ContactType::SS => "SS",
            ContactType::LS => "LS",
            ContactType::LL => "LL",
            ContactType::PW => "PW",
        }
    }
}

/// Friction coefficient per contact type; Table 2's cases are four such tables.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrictionTable {
    pub ll: f64,
    pub ls: f64,
    pub ss: f64,
    pub wall: f64,
}

impl FrictionTable {
    pub const FRICTIONLESS: FrictionTable = FrictionTable { ll: 0.0, ls: 0.0, ss: 0.0, wall: 0.0 };

    /// Table 2's friction case 1-4 (contact friction = the smaller particle coefficient, as
    /// PFC takes it; walls frictionless, Table 3); None for any other case number.
    pub fn table2(case: u32) -> Option<FrictionTable> {
        let (ll, ls, ss) = match case {
            1 => (0.5, 0.5, 1.0),
            2 => (1.0, 1.0, 1.0),
            3 => (1.0, 0.5, 0.5),
            4 => (0.5, 0.5, 0.5),
            _ => return None,
        };
        Some(FrictionTable { ll, ls, ss, wall: 0.0 })
    }
    #[inline]
    pub fn get(&self, t: ContactType) -> f64 {
        match t {
            ContactType::SS => self.ss,
            ContactType::LS => self.ls,
            ContactType::LL => self.ll,
            ContactType::PW => self.wall,
        }
    }
    /// A frictionless table lets the engine drop tangential springs and spins altogether.
    pub fn is_frictionless(&self) -> bool {
        self.ll == 0.0 && self.ls == 0.0 && self.ss == 0.0 && self.wall == 0.0
    }
}

/// Mass and rotational inertia of a particle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MassConvention {
    /// A disk of unit thickness (1 m): m = rho pi r^2, I = m r^2 / 2 (PFC2D; LIGGGHTS in 2D).
    Disk,
    /// A sphere (in 2D held in the plane): m = 4/3 rho pi r^3, I = 2/5 m r^2.
    Sphere,
}

impl MassConvention {
    pub fn mass_inertia(self, density: f64, r: f64) -> (f64, f64) {
        use std::f64::consts::PI;
        match self {
            MassConvention::Disk => {
                let m = density * PI * r * r;
                (m, 0.5 * m * r * r)
            }
            MassConvention::Sphere => {
                let m = density * 4.0 / 3.0 * PI * r * r * r;
                (m, 0.4 * m * r * r)
            }
        }
    }
    /// The convention a dimension implies unless told otherwise.
    pub fn natural<D: Dim>() -> Self {
        if D::D == 2 {
            MassConvention::Disk
        } else {
            MassConvention::Sphere
        }
    }
}

/// Everything the contact laws need to know about materials.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactModel {
    /// The force law and its stiffness parameters.
    pub law: Law,
    pub friction: FrictionTable,
    /// Viscous contact damping as a fraction of critical: c = 2 beta sqrt(m* k).
    pub viscous_ratio: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn disk_mass_is_unit_thickness() {
        let (m, i) = MassConvention::Disk.mass_inertia(2650.0, 0.5e-3);
        assert!((m - 2650.0 * std::f64::consts::PI * 0.25e-6).abs() < 1e-15);
        assert!((i - 0.5 * m * 0.25e-6).abs() < 1e-20);
    }
}
