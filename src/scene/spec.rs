//! The scene's sections and fields: what each means, its unit, what older files default it to.
//! Each field's doc comment is also what `bimix scene` prints above it (`DocumentedFields`; the
//! derive refuses an undocumented field): the one place a field is documented.

use super::units::*;
use documented::DocumentedFields;
use serde::{Deserialize, Serialize};

pub use crate::mixture::{CountRule, SizeShape};
pub use crate::model::MassConvention;

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, DocumentedFields)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// 2 (disks in the xy plane, gravity -y) or 3 (spheres, gravity -z).
    pub dim: u32,
    /// Seed of the random streams (sizes: stream 0, positions: stream 1; ChaCha8).
    pub seed: u64,
    /// The binary mixture: size ratio, large content, sizes, how many.
    pub mixture: MixtureSpec,
    /// The box and the cloud generated in it.
    #[serde(rename = "box")]
    pub box_: BoxSpec,
    /// Particles and walls: density, contact law and its stiffness, mass convention.
    pub material: MaterialSpec,
    /// Friction coefficients during preparation (the paper: frictionless).
    pub friction: FrictionSpec,
    /// Damping: PFC local damping and viscous contact damping.
    pub damping: DampingSpec,
    /// Time integration: timestep, gravity, neighbour skin, check interval.
    pub integration: IntegrationSpec,
    /// Stage 1, gravity deposition: when it ends, how fast it falls.
    pub deposit: DepositSpec,
    /// Stage 2, servo compression to the target stress and equilibrium.
    pub compress: CompressSpec,
    /// Measurement: the circle (sphere) and rattlers.
    pub measure: MeasureSpec,
    /// The stability guard: when a run is stopped as out of its domain.
    pub guard: GuardSpec,
    /// The direct shear stage (defaults in scene files written before it existed).
    #[serde(default)]
    pub shear: ShearSpec,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, DocumentedFields)]
#[serde(deny_unknown_fields)]
pub struct MixtureSpec {
    /// Size ratio DL / DS.
    pub alpha: f64,
    /// Content of large particles by mass, percent.
    pub p_percent: f64,
    /// Nominal small diameter DS.
    pub d_small: Quantity<Length>,
    /// Half-width of the diameter distribution, as a fraction of the nominal (paper: 12.5%).
    pub deviation: f64,
    /// Shape of the diameters inside D (1 +- deviation): "uniform" (in D), "mass_uniform" (the
    /// mass-passing curve linear in D) or "normal" (sd = deviation / 2, cut at +-2 sd).
    /// ("uniform" in scene files written before it existed.)
    #[serde(default)]
    pub distribution: SizeShape,
    /// How the particle count is chosen: "table1" (Table 1's counts, scaled by box area/volume and
    /// interpolated in P; only for the paper's alpha in 2D) or "fill" (total solid measure =
    /// fill_fraction x box measure B^d).
    pub count_rule: CountRule,
    /// Solid measure / B^d for the fill rule.
    pub fill_fraction: f64,
    /// Override the total count (0 = use the count rule).
    #[serde(default)]
    pub n_total: usize,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, DocumentedFields)]
#[serde(deny_unknown_fields)]
pub struct BoxSpec {
    /// Width B of the square (2D) / cubic (3D) box; the sample fills about B high.
    pub width: Quantity<Length>,
    /// Solid fraction of the random cloud generated above the bottom (sets its height).
    pub generation_fraction: f64,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, DocumentedFields)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    /// Particle density (Table 3: 2650 kg/m^3).
    pub density: Quantity<Density>,
    /// The contact force law: "linear" (PFC's linear model, the paper's; kn/ks from the stiffness
    /// rule) or "hertz_mindlin" (3D only: Hertz normal force, Mindlin no-slip tangential stiffness
    /// from young_modulus and poisson_ratio). ("linear" in scene files written before it existed.)
    #[serde(default)]
    pub law: LawName,
    /// "particle": kn, ks are particle stiffnesses combined in series (PFC2D, Table 3).
    /// "contact_modulus": kn = 4 Ec R_min, ks = kn / kn_ks_ratio (the paper's PFC3D rule).
    pub stiffness_rule: StiffnessRuleSpec,
    /// Particle normal stiffness; Table 3 prints 1.5e7 under kN/m, read as N/m (reference/paper/README.md).
    pub kn: Quantity<Stiffness>,
    /// Particle shear stiffness.
    pub ks: Quantity<Stiffness>,
    /// Ec of the contact_modulus rule (paper 3D: 1e7 Pa).
    pub contact_modulus: Quantity<Pressure>,
    /// kn / ks of the contact_modulus rule (paper: 1).
    pub kn_ks_ratio: f64,
    /// Wall normal stiffness (Table 3: 1.3e9), in series with the particle's.
    pub wall_kn: Quantity<Stiffness>,
    /// Wall shear stiffness.
    pub wall_ks: Quantity<Stiffness>,
    /// Young's modulus of particles and walls (hertz_mindlin only; default glass-like 70 GPa).
    #[serde(default = "young_modulus")]
    pub young_modulus: Quantity<Pressure>,
    /// Poisson's ratio of particles and walls (hertz_mindlin only).
    #[serde(default = "poisson_ratio")]
    pub poisson_ratio: f64,
    /// 2D only: "disk" (unit-thickness disk: m = rho pi r^2, I = m r^2/2; PFC2D) or "sphere"
    /// (sphere held in the plane: m = 4/3 rho pi r^3, I = 2/5 m r^2).
    pub mass: MassConvention,
}

#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum LawName {
    #[default]
    Linear,
    HertzMindlin,
}

impl LawName {
    pub fn name(self) -> &'static str {
        match self {
            LawName::Linear => "linear",
            LawName::HertzMindlin => "hertz_mindlin",
        }
    }
}

/// Glass-like (the paper has no Hertz reading): what a hertz_mindlin scene gets unless it says.
pub(super) fn young_modulus() -> Quantity<Pressure> {
    Quantity::new(70.0, "GPa")
}
pub(super) fn poisson_ratio() -> f64 {
    0.25
}

#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum StiffnessRuleSpec {
    Particle,
    ContactModulus,
}

#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, DocumentedFields)]
#[serde(deny_unknown_fields)]
pub struct FrictionSpec {
    /// Friction coefficient of large-large contacts during preparation (paper: 0).
    pub ll: f64,
    /// Friction coefficient of large-small contacts during preparation (paper: 0).
    pub ls: f64,
    /// Friction coefficient of small-small contacts during preparation (paper: 0).
    pub ss: f64,
    /// Friction coefficient of particle-wall contacts (Table 3: 0).
    pub wall: f64,
}

#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, DocumentedFields)]
#[serde(deny_unknown_fields)]
pub struct DampingSpec {
    /// PFC local non-viscous damping coefficient (Table 3: 0.7).
    pub local: f64,
    /// Viscous contact damping as a fraction of critical (0 = off); hertz_mindlin: beta of
    /// gamma = 2 sqrt(5/6) beta sqrt(m* S) (LIGGGHTS' form, beta = -ln e / sqrt(ln^2 e + pi^2)).
    pub viscous_ratio: f64,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, DocumentedFields)]
#[serde(deny_unknown_fields)]
pub struct IntegrationSpec {
    /// Timestep as a fraction of the critical estimate sqrt(m_min / k_max): the shear test's, and
    /// the preparation's wherever it has friction.
    pub dt_fraction: f64,
    /// Timestep of the frictionless preparation (the deposit, and the compression when
    /// compress.friction_case is 0), fraction of the same estimate; 0: dt_fraction. 2D default
    /// 0.8; 3D 0.5 (a sphere's many contacts make faster modes than the estimate sees). These stages
    /// end at a static equilibrium that the step does not set, so they may take a longer one than
    /// the frictional shear, whose peak angle moves with it (reference/methods/README.md,
    /// "Defaults, and why"). (0 in scene files written before it existed.)
    #[serde(default)]
    pub preparation_dt_fraction: f64,
    /// Gravitational acceleration (-y in 2D, -z in 3D); the deposition multiplies it by deposit.gravity_factor.
    pub gravity: Quantity<Acceleration>,
    /// Verlet skin as a fraction of the nominal small diameter.
    pub skin_fraction: f64,
    /// Steps between convergence checks and progress updates.
    pub check_interval: u64,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, DocumentedFields)]
#[serde(deny_unknown_fields)]
pub struct DepositSpec {
    /// Settled when the mean unbalanced force ratio falls below this ...
    pub unbalanced_tolerance: f64,
    /// ... and at most this fraction of the particles touches nothing. 2D default 0.3: the stage
    /// ends once the pile has formed, while small disks may still rattle in the large disks'
    /// pores (they land under the servo, which re-equilibrates to 1e-3); 3D default 0.01. Why
    /// these values: reference/methods/README.md. (0 in scene files written before it existed.)
    #[serde(default)]
    pub max_floating_fraction: f64,
    /// Step budget of the deposition; past it the stage stops with what it reached.
    pub max_steps: u64,
    /// Gravity during deposition as a multiple of integration.gravity: a number, or "auto". The
    /// fall of near-rigid grains under local damping is the same motion on a time scale
    /// 1/sqrt(factor), so the stage takes 1/sqrt(factor) of the steps while the grains stay rigid;
    /// impact overlaps grow as sqrt(factor), so "auto" takes the largest factor (at most
    /// max_gravity_factor, at least 1) whose estimated impact overlap stays at impact_overlap
    /// ([`Scene::deposit_gravity`]). Gravity is back to integration.gravity for the compression.
    /// (1 in scene files written before it existed.)
    #[serde(default)]
    pub gravity_factor: GravityFactor,
    /// Impact overlap, fraction of the small radius, that "auto" aims at.
    #[serde(default = "impact_overlap")]
    pub impact_overlap: f64,
    /// "auto": never more than this.
    #[serde(default = "max_gravity_factor")]
    pub max_gravity_factor: f64,
    /// Gravity while the landed pile settles, as a multiple of integration.gravity: 0 (off: the
    /// fall's factor throughout), a number, or "auto". Once the cloud has landed (its kinetic
    /// energy below a tenth of its peak) the loose pile compacts by short falls through the gaps
    /// between its grains: at alpha 5 and 9.5, where the fall's factor is 1, most of a deposit's
    /// steps. Those falls are short, so their impacts stay small at a larger factor; "auto" takes
    /// the largest (at most max_gravity_factor) at which the pile's weight stays within
    /// settle_load_fraction of the compression's target load, so that the compression, not the
    /// settling, sets the packing's stress history. The settling ends at the stage's criteria, then
    /// the stage returns to the fall's factor and ends at the same criteria there. Off where it
    /// would not exceed the fall's factor.
    /// (0 in scene files written before it existed.)
    #[serde(default = "settle_off")]
    pub settle_gravity_factor: GravityFactor,
    /// Verlet skin during the deposition, fraction of the nominal small diameter (0: the
    /// integration's skin_fraction throughout). A speed knob only (the lists hold every touching
    /// pair at any skin: the same bits): the fall and the settling move fast and rebuild the lists
    /// every ~15-40 steps at 0.2 DS, so a wider skin pays there, and the compression returns to
    /// integration.skin_fraction, which suits its slow motion (reference/methods/bench/protocol.md).
    /// (0 in scene files written before it existed.)
    #[serde(default)]
    pub skin_fraction: f64,
    /// "auto" settle factor: the pile's weight at most this fraction of target stress x top area.
    #[serde(default = "settle_load_fraction")]
    pub settle_load_fraction: f64,
    /// How the landed pile is brought to rest: "damped" (local damping, PFC's, as in the fall)
    /// "fire" (FIRE, `engine::fire`, from the landing to the stage's end) or "fire_damped" (FIRE's
    /// mixing and restarts over the local damping). ("damped" in scene files written before it
    /// existed.)
    #[serde(default)]
    pub settle_method: SettleMethod,
}

/// `deposit.settle_method`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SettleMethod {
    #[default]
    Damped,
    Fire,
    FireDamped,
}

/// Serde default of the fields that were absent (= 1) in files written before them.
pub(crate) fn one() -> f64 {
    1.0
}
pub(super) fn impact_overlap() -> f64 {
    0.05
}
pub(super) fn max_gravity_factor() -> f64 {
    64.0
}
pub(super) fn settle_off() -> GravityFactor {
    GravityFactor::Fixed(0.0)
}
pub(super) fn settle_load_fraction() -> f64 {
    0.5
}

/// `deposit.gravity_factor`: a fixed multiple, or chosen from the scene's stiffness and masses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GravityFactor {
    Auto,
    Fixed(f64),
}

impl Default for GravityFactor {
    fn default() -> Self {
        GravityFactor::Fixed(1.0)
    }
}

impl Serialize for GravityFactor {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        match self {
            GravityFactor::Auto => s.serialize_str("auto"),
            GravityFactor::Fixed(v) => s.serialize_f64(*v),
        }
    }
}

impl<'de> Deserialize<'de> for GravityFactor {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Raw {
            Number(f64),
            Int(i64),
            Text(String),
        }
        match Raw::deserialize(d)? {
            Raw::Number(v) => Ok(GravityFactor::Fixed(v)),
            Raw::Int(v) => Ok(GravityFactor::Fixed(v as f64)),
            Raw::Text(t) if t == "auto" => Ok(GravityFactor::Auto),
            Raw::Text(t) => Err(serde::de::Error::custom(format!("`{t}`: expected a number or \"auto\""))),
        }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, DocumentedFields)]
#[serde(deny_unknown_fields)]
pub struct CompressSpec {
    /// Stress the top-wall servo holds (paper: 100 kPa).
    pub target_stress: Quantity<Pressure>,
    /// PFC servo relaxation factor: v = g (sigma0 - sigma), g = gain A / (sum k_wall dt).
    pub servo_gain: f64,
    /// Servo speed limit.
    pub max_wall_speed: Quantity<Velocity>,
    /// Equilibrium: |sigma - sigma0| / sigma0 below this ...
    pub stress_tolerance: f64,
    /// ... and the mean unbalanced force ratio below this.
    pub unbalanced_tolerance: f64,
    /// Step budget of the compression; past it the stage stops with what it reached.
    pub max_steps: u64,
    /// PFC's density scaling for this quasi-static stage: inertial masses x this (weights
    /// unchanged), timestep x sqrt(this), both undone after it; 1 = off. The servo's lid moves at
    /// max_wall_speed in time, so a longer step covers its travel in fewer steps; the packing it
    /// reaches is a static equilibrium, which masses do not enter. The peer drivers scale their
    /// masses and timestep alike. (1 in scene files written before it existed.)
    #[serde(default = "one")]
    pub density_scale: f64,
    /// Friction in the preparation: 0 = none (the paper: frictionless until the shear), 1-4 =
    /// Table 2's case (0 in scene files written before it existed).
    #[serde(default)]
    pub friction_case: u32,
    /// With friction_case > 0: false = friction during the whole servo stage; true = a
    /// frictionless servo to equilibrium, then friction on and the servo to equilibrium again.
    #[serde(default)]
    pub friction_after_servo: bool,
    /// How the frictionless servo stage comes to rest: "damped" (local damping), "fire" or
    /// "fire_damped" (as `deposit.settle_method`); a stage with friction always runs damped.
    /// ("damped" in scene files written before it existed.)
    #[serde(default)]
    pub settle_method: SettleMethod,
    /// Verlet skin during the compression, fraction of the nominal small diameter (0: the
    /// integration's skin_fraction). A speed knob only, as deposit.skin_fraction (the same bits):
    /// the density-scaled step moves particles 4x as far per step as the plain one, which
    /// rebuilt the lists every ~25 steps at 0.2 DS (reference/methods/bench/protocol.md).
    /// (0 in scene files written before it existed.)
    #[serde(default)]
    pub skin_fraction: f64,
}


#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, DocumentedFields)]
#[serde(deny_unknown_fields)]
pub struct MeasureSpec {
    /// Distance of the measurement circle / sphere from every wall, in nominal large diameters
    /// (paper: 4).
    pub clearance_large_diameters: f64,
    /// A particle with fewer particle-or-wall contacts than this is a rattler (removed recursively);
    /// 0 means d + 1.
    pub rattler_min_contacts: u32,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, DocumentedFields)]
#[serde(deny_unknown_fields)]
pub struct ShearSpec {
    /// Speed of the lower half (paper: 0.005 m/s).
    pub speed: Quantity<Velocity>,
    /// Shear displacement run by default, as a fraction of the box side B (--displacement-mm overrides).
    pub displacement_fraction: f64,
    /// Height of the shear plane as a fraction of the sample height (the box's split: 0.5).
    pub split_fraction: f64,
    /// Displacement between rows of shear.csv (wall forces averaged over it).
    pub record_every: Quantity<Length>,
    /// Warn when the inertial number (v/H) d sqrt(rho/sigma) exceeds this (quasi-static: 1e-3).
    pub max_inertial_number: f64,
}

impl Default for ShearSpec {
    fn default() -> Self {
        ShearSpec {
            speed: Quantity::new(0.005, "m/s"),
            displacement_fraction: 0.06,
            split_fraction: 0.5,
            record_every: Quantity::new(0.01, "mm"),
            max_inertial_number: 1e-3,
        }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, DocumentedFields)]
#[serde(deny_unknown_fields)]
pub struct GuardSpec {
    /// Refuse a run whose timestep exceeds this multiple of the critical estimate.
    pub max_dt_fraction: f64,
    /// Stop when an overlap exceeds this fraction of the smaller radius.
    pub max_overlap_fraction: f64,
    /// Stop when a particle moves faster than this (energy blow-up).
    pub max_speed: Quantity<Velocity>,
}

