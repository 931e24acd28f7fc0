//! The readings: the mixtures they are measured on, the run readings (each a scene patch with
//! its scope), the count readings.

use crate::analysis::tables::{geometry, Scale};
use crate::scene::{units::Quantity, MassConvention, Scene};

/// A mixture the study sweeps over P: dimension, alpha, box (mm), circle clearance (DL).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mixture {
    pub dim: u32,
    pub alpha: f64,
    pub box_mm: f64,
    pub clearance: f64,
}

impl Mixture {
    pub(super) fn reduced(dim: u32, alpha: f64) -> Mixture {
        let (box_mm, clearance) = geometry(crate::quantity::Table::thresholds_of(dim), alpha, Scale::Reduced);
        Mixture { dim, alpha, box_mm, clearance }
    }
    pub(super) fn label(&self) -> String {
        format!("{}d_alpha{}_b{}", self.dim, self.alpha, self.box_mm)
    }
}

/// Which mixtures a run reading covers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Scope {
    /// 2D alpha 1, 2, 5 and 3D alpha 1, 1.4 in Tables 6-7's reduced boxes.
    All,
    /// 2D alpha 1 only: for the readings whose timestep is 32x (kN/m) or 39x (2D sphere mass) shorter.
    TwoDAlphaOne,
    /// alpha = 1 only, 2D and 3D (Z, and the alpha-1 thresholds): for readings too costly for all.
    AlphaOne,
    /// 2D alpha 1 and 2 in Table 1's boxes (50 and 100 mm).
    Table1Boxes,
}

impl Scope {
    pub fn mixtures(self) -> Vec<Mixture> {
        let all = vec![
            Mixture::reduced(2, 1.0),
            Mixture::reduced(2, 2.0),
            Mixture::reduced(2, 5.0),
            Mixture::reduced(3, 1.0),
            Mixture::reduced(3, 1.4),
        ];
        match self {
            Scope::All => all,
            Scope::TwoDAlphaOne => all.into_iter().filter(|m| m.dim == 2 && m.alpha == 1.0).collect(),
            Scope::AlphaOne => all.into_iter().filter(|m| m.alpha == 1.0).collect(),
            Scope::Table1Boxes => [1.0, 2.0]
                .iter()
                .map(|&a| Mixture { dim: 2, alpha: a, box_mm: geometry(crate::quantity::Table::Six, a, Scale::Paper).0, clearance: 4.0 })
                .collect(),
        }
    }
}

/// A reading that changes the scene: its own sweeps.
pub struct RunReading {
    pub name: &'static str,
    pub what: &'static str,
    pub scope: Scope,
    /// At most this many seeds (the costly readings), whatever --seeds says.
    pub seed_cap: Option<u64>,
    pub apply: fn(&mut Scene),
}

/// Every run reading, in report order (`--readings` picks among the names).
pub fn run_readings() -> Vec<RunReading> {
    fn r(name: &'static str, what: &'static str, scope: Scope, seed_cap: Option<u64>, apply: fn(&mut Scene)) -> RunReading {
        RunReading { name, what, scope, seed_cap, apply }
    }
    vec![
        r("default", "bimix's reading: N/m, frictionless preparation, uniform +-12.5 %, disk mass, reduced boxes", Scope::All, None, |_| {}),
        r("kn_x10", "every stiffness x10", Scope::All, None, |s| crate::studies::tradeoff::scale_stiffness(s, 10.0)),
        r("kn_x100", "every stiffness x100", Scope::AlphaOne, Some(2), |s| crate::studies::tradeoff::scale_stiffness(s, 100.0)),
        r("kn_per_mm", "Table 3's stiffness read as kN/m (x1000)", Scope::TwoDAlphaOne, Some(2), |s| {
            crate::studies::tradeoff::scale_stiffness(s, 1000.0)
        }),
        r("friction_servo", "Table 2 case 2 (f = 1) during the servo stage", Scope::All, None, |s| s.compress.friction_case = 2),
        r("friction_after", "Table 2 case 2 switched on after the frictionless servo, equilibrium again", Scope::All, None, |s| {
            s.compress.friction_case = 2;
            s.compress.friction_after_servo = true;
        }),
        r("size_sd", "12.5 % read as the standard deviation of the uniform sizes (half-width 21.65 %)", Scope::All, None, |s| {
            s.mixture.deviation = 0.125 * 3f64.sqrt()
        }),
        r("size_mass_uniform", "12.5 % as the bounds of a straight mass-passing curve (one reading of Fig. 2)", Scope::All, None, |s| {
            s.mixture.distribution = crate::scene::SizeShape::MassUniform
        }),
        r("size_normal", "12.5 % as the bounds of a normal of sd 6.25 % cut at +-2 sd", Scope::All, None, |s| {
            s.mixture.distribution = crate::scene::SizeShape::Normal
        }),
        r("mass_sphere", "2D mass of a sphere held in the plane instead of a unit-thickness disk", Scope::TwoDAlphaOne, Some(2), |s| {
            // The same per-metre contact forces on a mass 1/1500 of the disk's: a force chain's
            // release moves grains sqrt(1500) ~ 39 times faster (v ~ F / sqrt(k m)), so the guard's
            // speed bound is scaled with it (at 10 m/s it stopped P 0 seed 1 at 10.05 m/s; at
            // 1000 m/s the same case finishes, its fastest grain at 11.4 m/s, disk mass: 1.05 m/s).
            let r = 0.5 * s.mixture.d_small.value();
            let speedup = (MassConvention::Disk.mass_inertia(1.0, r).0 / MassConvention::Sphere.mass_inertia(1.0, r).0).sqrt();
            s.guard.max_speed = Quantity::new(s.guard.max_speed.value() * speedup, "m/s");
            s.material.mass = MassConvention::Sphere
        }),
        r("box_table1", "Table 1's boxes (alpha 1: 50 mm, alpha 2: 100 mm), circle 4 DL from the walls", Scope::Table1Boxes, None, |_| {}),
    ]
}

/// A reading of how a finished packing is counted.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Count {
    /// Overlap > 0 over the whole sample (the paper's definition, bimix's default).
    Overlap,
    /// Pairs whose surfaces are within this fraction of DS (PFC's contact objects).
    Gap(f64),
    /// Only the particles inside the measurement circle / sphere.
    Circle,
    /// Rattlers removed (fewer than d + 1 contacts, recursively).
    NoRattlers,
}

impl Count {
    pub fn all() -> Vec<Count> {
        vec![Count::Overlap, Count::Gap(0.001), Count::Gap(0.01), Count::Gap(0.05), Count::Gap(0.10), Count::Circle, Count::NoRattlers]
    }
    pub fn name(&self) -> String {
        match self {
            Count::Overlap => "overlap".into(),
            Count::Gap(g) => format!("gap {}% DS", g * 100.0),
            Count::Circle => "in circle".into(),
            Count::NoRattlers => "no rattlers".into(),
        }
    }
}

