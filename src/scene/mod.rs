//! The scene: every parameter of a run, with units, as one TOML document.
//!
//! `bimix scene` prints the defaults for a case; `bimix prepare --scene FILE` reads one back and
//! command-line flags override it. Validation names the field and the value it refuses.

mod model;
pub mod patch;
pub mod units;
mod validate;

pub use validate::MAX_PARTICLES;

use crate::error::{BimixError, Result};
use crate::mixture::table1;
use serde::{Deserialize, Serialize};
use units::*;

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// 2 (disks) or 3 (spheres).
    pub dim: u32,
    /// Seed of the random streams (sizes, positions).
    pub seed: u64,
    pub mixture: MixtureSpec,
    #[serde(rename = "box")]
    pub box_: BoxSpec,
    pub material: MaterialSpec,
    /// Friction coefficients during preparation (the paper: frictionless).
    pub friction: FrictionSpec,
    pub damping: DampingSpec,
    pub integration: IntegrationSpec,
    pub deposit: DepositSpec,
    pub compress: CompressSpec,
    pub measure: MeasureSpec,
    pub guard: GuardSpec,
    /// The direct shear stage (defaults in scene files written before it existed).
    #[serde(default)]
    pub shear: ShearSpec,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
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
    pub fill_fraction: f64,
    /// Override the total count (0 = use the count rule).
    #[serde(default)]
    pub n_total: usize,
}

#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum SizeShape {
    #[default]
    Uniform,
    MassUniform,
    Normal,
}

#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum CountRule {
    Table1,
    Fill,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BoxSpec {
    /// Width B of the square (2D) / cubic (3D) box; the sample fills about B high.
    pub width: Quantity<Length>,
    /// Solid fraction of the random cloud generated above the bottom (sets its height).
    pub generation_fraction: f64,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    pub density: Quantity<Density>,
    /// The contact force law: "linear" (PFC's linear model, the paper's; kn/ks from the stiffness
    /// rule) or "hertz_mindlin" (3D only: Hertz normal force, Mindlin no-slip tangential stiffness
    /// from young_modulus and poisson_ratio). ("linear" in scene files written before it existed.)
    #[serde(default)]
    pub law: LawName,
    /// "particle": kn, ks are particle stiffnesses combined in series (PFC2D, Table 3).
    /// "contact_modulus": kn = 4 Ec R_min, ks = kn / kn_ks_ratio (the paper's PFC3D rule).
    pub stiffness_rule: StiffnessRuleSpec,
    pub kn: Quantity<Stiffness>,
    pub ks: Quantity<Stiffness>,
    pub contact_modulus: Quantity<Pressure>,
    pub kn_ks_ratio: f64,
    pub wall_kn: Quantity<Stiffness>,
    pub wall_ks: Quantity<Stiffness>,
    /// Young's modulus of particles and walls (hertz_mindlin only).
    #[serde(default = "young_modulus")]
    pub young_modulus: Quantity<Pressure>,
    /// Poisson's ratio of particles and walls (hertz_mindlin only).
    #[serde(default = "poisson_ratio")]
    pub poisson_ratio: f64,
    /// 2D only: "disk" (unit-thickness disk: m = rho pi r^2, I = m r^2/2; PFC2D) or "sphere"
    /// (sphere held in the plane: m = 4/3 rho pi r^3, I = 2/5 m r^2).
    pub mass: MassSpec,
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
fn young_modulus() -> Quantity<Pressure> {
    Quantity::new(70.0, "GPa")
}
fn poisson_ratio() -> f64 {
    0.25
}

#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum StiffnessRuleSpec {
    Particle,
    ContactModulus,
}

#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum MassSpec {
    Disk,
    Sphere,
}

#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FrictionSpec {
    pub ll: f64,
    pub ls: f64,
    pub ss: f64,
    pub wall: f64,
}

#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DampingSpec {
    /// PFC local non-viscous damping coefficient (Table 3: 0.7).
    pub local: f64,
    /// Viscous contact damping as a fraction of critical (0 = off).
    pub viscous_ratio: f64,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct IntegrationSpec {
    /// Timestep as a fraction of the critical estimate sqrt(m_min / k_max).
    pub dt_fraction: f64,
    pub gravity: Quantity<Acceleration>,
    /// Verlet skin as a fraction of the nominal small diameter.
    pub skin_fraction: f64,
    /// Steps between convergence checks and progress updates.
    pub check_interval: u64,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DepositSpec {
    /// Settled when the mean unbalanced force ratio falls below this ...
    pub unbalanced_tolerance: f64,
    /// ... and at most this fraction of the particles touches nothing. 2D default 0.3: the stage
    /// ends once the pile has formed, while small disks still rattle in the large disks' pores
    /// (they land under the servo, which re-equilibrates to 1e-3): the same prepared state as 0.01
    /// over 32 paired seeds at alpha 9.5 in 0.54x the steps, 0.70x at alpha 5. 3D default 0.01:
    /// there 0.3 saved no deposit steps and cost 7 % more compression steps (README, "Where the
    /// steps go"). (Defaults to 0 in scene files written before it existed.)
    #[serde(default)]
    pub max_floating_fraction: f64,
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
    #[serde(default = "max_gravity_factor")]
    pub max_gravity_factor: f64,
}

/// Serde default of the fields that were absent (= 1) in files written before them.
pub(crate) fn one() -> f64 {
    1.0
}
fn impact_overlap() -> f64 {
    0.05
}
fn max_gravity_factor() -> f64 {
    64.0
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

/// The typical (near-largest) impact speed of a deposition at 1 g under local damping 0.7, as
/// measured in the legacy protocol's deposits: their largest overlap at any step, through
/// v = overlap sqrt(k / m_heaviest), is 0.1-0.26 m/s in 2D at alpha 2, 5, 9.5 and in 3D at alpha 1.4
/// (README, "Where the steps go"). It scales with sqrt of the damped gravity.
const IMPACT_SPEED_AT_1G: f64 = 0.2;

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CompressSpec {
    pub target_stress: Quantity<Pressure>,
    /// PFC servo relaxation factor: v = g (sigma0 - sigma), g = gain A / (sum k_wall dt).
    pub servo_gain: f64,
    pub max_wall_speed: Quantity<Velocity>,
    /// Equilibrium: |sigma - sigma0| / sigma0 below this ...
    pub stress_tolerance: f64,
    /// ... and the mean unbalanced force ratio below this.
    pub unbalanced_tolerance: f64,
    pub max_steps: u64,
    /// PFC's density scaling for this quasi-static stage: inertial masses x this (weights
    /// unchanged), timestep x sqrt(this); 1 = off. (1 in scene files written before it existed.)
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
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MeasureSpec {
    /// Distance of the measurement circle / sphere from every wall, in nominal large diameters
    /// (paper: 4).
    pub clearance_large_diameters: f64,
    /// A particle with fewer particle-or-wall contacts than this is a rattler (removed recursively);
    /// 0 means d + 1.
    pub rattler_min_contacts: u32,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ShearSpec {
    /// Speed of the lower half (paper: 0.005 m/s).
    pub speed: Quantity<Velocity>,
    /// Shear displacement run by default, as a fraction of the box side B.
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

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GuardSpec {
    /// Refuse a run whose timestep exceeds this multiple of the critical estimate.
    pub max_dt_fraction: f64,
    /// Stop when an overlap exceeds this fraction of the smaller radius.
    pub max_overlap_fraction: f64,
    /// Stop when a particle moves faster than this (energy blow-up).
    pub max_speed: Quantity<Velocity>,
}

impl Scene {
    /// The paper's protocol for a case, with this project's defaults for what the paper leaves open.
    pub fn default_for(dim: u32, alpha: f64, p_percent: f64) -> Scene {
        let three = dim == 3;
        let dmax = alpha.max(1.0) * 1.0e-3 * 1.125;
        // 2D: Table 1's box where the paper gives one; 3D: the smallest whole mm with B/Dmax >= 8.
        let width_mm = if three {
            (8.0 * dmax * 1e3).ceil()
        } else {
            table1::box_mm(alpha).unwrap_or_else(|| (44.0 * dmax * 1e3).ceil())
        };
        let table1_ok = !three && table1::box_mm(alpha).is_some();
        Scene {
            dim,
            seed: 1,
            mixture: MixtureSpec {
                alpha,
                p_percent,
                d_small: Quantity::new(1.0, "mm"),
                deviation: 0.125,
                distribution: SizeShape::Uniform,
                count_rule: if table1_ok { CountRule::Table1 } else { CountRule::Fill },
                fill_fraction: if three { 0.62 } else { 0.88 },
                n_total: 0,
            },
            box_: BoxSpec {
                width: Quantity::new(width_mm, "mm"),
                generation_fraction: if three { 0.25 } else { 0.40 },
            },
            material: MaterialSpec {
                density: Quantity::new(2650.0, "kg/m^3"),
                law: LawName::Linear,
                stiffness_rule: if three {
                    StiffnessRuleSpec::ContactModulus
                } else {
                    StiffnessRuleSpec::Particle
                },
                // Table 3 prints 1.5e7 under a kN/m header; the number is read as N/m (README).
                kn: Quantity::new(1.5e7, "N/m"),
                ks: Quantity::new(1.5e7, "N/m"),
                contact_modulus: Quantity::new(1e7, "Pa"),
                kn_ks_ratio: 1.0,
                wall_kn: Quantity::new(1.3e9, "N/m"),
                wall_ks: Quantity::new(1.3e9, "N/m"),
                young_modulus: young_modulus(),
                poisson_ratio: poisson_ratio(),
                mass: if three { MassSpec::Sphere } else { MassSpec::Disk },
            },
            friction: FrictionSpec { ll: 0.0, ls: 0.0, ss: 0.0, wall: 0.0 },
            damping: DampingSpec { local: 0.7, viscous_ratio: 0.0 },
            integration: IntegrationSpec {
                dt_fraction: 0.5,
                gravity: Quantity::new(9.81, "m/s^2"),
                skin_fraction: 0.1,
                check_interval: 100,
            },
            // The compression stage re-equilibrates to 1e-3 anyway: a deposit is done once the pile has
            // formed (ratio 0.1, 1 % of the grains between contacts); the equivalence study shows the
            // prepared state does not move (README, "Where the steps go").
            deposit: DepositSpec {
                unbalanced_tolerance: 0.1,
                max_floating_fraction: if three { 0.01 } else { 0.3 },
                max_steps: 2_000_000,
                gravity_factor: GravityFactor::Auto,
                impact_overlap: impact_overlap(),
                max_gravity_factor: max_gravity_factor(),
            },
            compress: CompressSpec {
                target_stress: Quantity::new(100.0, "kPa"),
                servo_gain: 0.5,
                // 0.2 m/s halves the compression's steps but overshoots force chains: at alpha 9.5,
                // P 70 % (reduced box) 2 of 16 seeds then passed the 35 % overlap guard, which none
                // did at 0.05 (README, "Where the steps go").
                max_wall_speed: Quantity::new(0.05, "m/s"),
                stress_tolerance: 0.01,
                unbalanced_tolerance: 1e-3,
                max_steps: 2_000_000,
                density_scale: 1.0,
                friction_case: 0,
                friction_after_servo: false,
            },
            measure: MeasureSpec {
                clearance_large_diameters: if three { 2.0 } else { 4.0 },
                rattler_min_contacts: 0,
            },
            guard: GuardSpec {
                max_dt_fraction: 1.0,
                // The paper's stiffness is soft for 100 kPa on unit-thickness disks (kn / (sigma d)
                // = 150): static force chains reach 20 % of a small radius at alpha 5, P 80 %,
                // and during shear at alpha 2 (both measured). 35 % leaves them be and still
                // stops a runaway, which grows past it within a few steps.
                max_overlap_fraction: 0.35,
                max_speed: Quantity::new(10.0, "m/s"),
            },
            shear: ShearSpec::default(),
        }
    }

    pub fn from_toml(text: &str) -> Result<Scene> {
        let de = toml::Deserializer::parse(text).map_err(|e| BimixError::SceneParse(e.to_string()))?;
        let scene: Scene = serde_path_to_error::deserialize(de).map_err(|e| {
            let mut path = e.path().to_string();
            let inner = e.into_inner();
            let message = inner.message().to_string();
            // A key missing inside a section: name it in full (`shear.displacement_fraction`).
            if let Some(key) = message.strip_prefix("missing field `").and_then(|m| m.strip_suffix('`')) {
                path = if path == "." || path.is_empty() { key.to_string() } else { format!("{path}.{key}") };
                return BimixError::SceneParse(format!("field `{path}` is missing"));
            }
            let at = inner.span().map(|r| format!(" (byte {} of the file)", r.start)).unwrap_or_default();
            BimixError::SceneParse(format!("field `{path}`: {message}{at}"))
        })?;
        scene.validate()?;
        Ok(scene)
    }

    /// The scene as TOML, each field preceded by a comment saying what it is.
    pub fn to_toml(&self) -> String {
        let raw = toml::to_string_pretty(self).expect("a scene always serialises");
        let mut out = String::from("# bimix scene: every parameter of a run. Quantities carry units (\"1.5e7 N/m\");\n# a bare number is SI. See README, \"Scene files\".\n");
        let mut section = String::new();
        for line in raw.lines() {
            let t = line.trim();
            if t.starts_with('[') {
                section = t.trim_matches(|c| c == '[' || c == ']').to_string();
            } else if let Some((key, _)) = t.split_once(" = ") {
                let path = if section.is_empty() { key.to_string() } else { format!("{section}.{key}") };
                if let Some((_, doc)) = FIELD_DOCS.iter().find(|(k, _)| *k == path) {
                    out.push_str(&format!("# {doc}\n"));
                }
            }
            out.push_str(line);
            out.push('\n');
        }
        out
    }

    /// Apply the `prepare` flags on top of this scene. `kn` replaces the stiffness rule by a
    /// particle stiffness (ks follows it unless the scene set a different ks).
    pub fn override_with(&mut self, o: &Overrides) {
        if let Some(a) = o.alpha {
            self.mixture.alpha = a;
        }
        if let Some(p) = o.p_percent {
            self.mixture.p_percent = p;
        }
        if let Some(b) = o.box_mm {
            self.box_.width = Quantity::new(b, "mm");
        }
        if let Some(k) = o.kn {
            let ks_followed = self.material.ks == self.material.kn;
            self.material.kn = Quantity::new(k, "N/m");
            if ks_followed || self.material.stiffness_rule == StiffnessRuleSpec::ContactModulus {
                self.material.ks = Quantity::new(k, "N/m");
            }
            self.material.stiffness_rule = StiffnessRuleSpec::Particle;
        }
        if let Some(s) = o.seed {
            self.seed = s;
        }
    }
}

impl Scene {
    /// The deposition's gravity factor. "auto": the estimated impact overlap of the heaviest
    /// particle on a small one, delta_1 = v sqrt(m_heaviest / k_pair) / r_small at 1 g (v the
    /// measured typical impact speed, scaled with sqrt of the damped gravity), grows as
    /// sqrt(factor); the factor is (impact_overlap / delta_1)^2, kept within [1, max_gravity_factor].
    /// So stiff, light grains (3D) fall fast, and heavy large disks on soft contacts (2D, alpha 5
    /// and 9.5) fall as before.
    pub fn deposit_gravity(&self) -> f64 {
        match self.deposit.gravity_factor {
            GravityFactor::Fixed(g) => g,
            GravityFactor::Auto => {
                let m = &self.mixture;
                let ds = m.d_small.value();
                let d_heavy = if m.p_percent > 0.0 { m.alpha * ds } else { ds };
                let mass = self.mass_convention().mass_inertia(self.material.density.value(), 0.5 * d_heavy).0;
                // The pair's stiffness at the target overlap (a linear law's at any).
                let k = self.contact_model().law.stiffness(0.5 * d_heavy, 0.5 * ds, self.deposit.impact_overlap * 0.5 * ds).0;
                let damped = (1.0 - self.damping.local) * self.integration.gravity.value();
                let v = IMPACT_SPEED_AT_1G * (damped / (0.3 * 9.81)).sqrt();
                let delta1 = v * (mass / k).sqrt() / (0.5 * ds);
                if !(delta1 > 0.0 && delta1.is_finite()) {
                    return 1.0;
                }
                (self.deposit.impact_overlap / delta1).powi(2).clamp(1.0, self.deposit.max_gravity_factor)
            }
        }
    }
}

/// One line of documentation per scene field, printed above it by [`Scene::to_toml`].
const FIELD_DOCS: &[(&str, &str)] = &[
    ("dim", "2 (disks in the xy plane, gravity -y) or 3 (spheres, gravity -z)"),
    ("seed", "seed of the random streams (sizes: stream 0, positions: stream 1; ChaCha8)"),
    ("mixture.alpha", "size ratio DL/DS"),
    ("mixture.p_percent", "content of large particles by mass, percent"),
    ("mixture.d_small", "nominal small diameter DS"),
    ("mixture.deviation", "diameters in D (1 +- deviation); paper: 12.5%"),
    ("mixture.distribution", "shape inside D (1 +- deviation): uniform (in D), mass_uniform (mass-passing curve linear in D), normal (sd = deviation / 2, cut at +-2 sd)"),
    ("mixture.count_rule", "\"table1\": Table 1's counts scaled by box area (2D, alpha 1/2/5/9.5); \"fill\": solid = fill_fraction x B^d"),
    ("mixture.fill_fraction", "solid measure / B^d for the fill rule"),
    ("mixture.n_total", "total count override (0 = use the count rule)"),
    ("box.width", "box side B (square in 2D, cube in 3D)"),
    ("box.generation_fraction", "solid fraction of the random cloud generated above the bottom"),
    ("material.density", "particle density (Table 3: 2650 kg/m^3)"),
    ("material.law", "contact force law: \"linear\" (PFC's linear model, the paper's) or \"hertz_mindlin\" (3D: Hertz normal, Mindlin no-slip tangential, from young_modulus, poisson_ratio)"),
    ("material.stiffness_rule", "\"particle\": kn, ks per particle in series (PFC2D); \"contact_modulus\": kn = 4 Ec R_min (PFC3D)"),
    ("material.kn", "particle normal stiffness; Table 3 prints 1.5e7 under kN/m, read as N/m (README)"),
    ("material.ks", "particle shear stiffness"),
    ("material.contact_modulus", "Ec of the contact_modulus rule (paper 3D: 1e7 Pa)"),
    ("material.kn_ks_ratio", "kn/ks of the contact_modulus rule (paper: 1)"),
    ("material.wall_kn", "wall normal stiffness (Table 3: 1.3e9), in series with the particle's"),
    ("material.wall_ks", "wall shear stiffness"),
    ("material.young_modulus", "hertz_mindlin: Young's modulus of particles and walls (default glass-like 70 GPa)"),
    ("material.poisson_ratio", "hertz_mindlin: Poisson's ratio of particles and walls"),
    ("material.mass", "2D: \"disk\" (unit thickness, PFC2D) or \"sphere\" (sphere held in the plane)"),
    ("friction.ll", "friction coefficient of large-large contacts during preparation (paper: 0)"),
    ("friction.ls", "friction coefficient of large-small contacts during preparation (paper: 0)"),
    ("friction.ss", "friction coefficient of small-small contacts during preparation (paper: 0)"),
    ("friction.wall", "friction coefficient of particle-wall contacts (Table 3: 0)"),
    ("damping.local", "PFC local non-viscous damping (Table 3: 0.7)"),
    ("damping.viscous_ratio", "viscous contact damping, fraction of critical (0 = off); hertz_mindlin: beta of gamma = 2 sqrt(5/6) beta sqrt(m* S) (LIGGGHTS' form, beta = -ln e / sqrt(ln^2 e + pi^2))"),
    ("integration.dt_fraction", "timestep / sqrt(m_min/k_max)"),
    ("integration.gravity", "gravitational acceleration (-y in 2D, -z in 3D); the deposition multiplies it by deposit.gravity_factor"),
    ("integration.skin_fraction", "Verlet skin / DS"),
    ("integration.check_interval", "steps between convergence checks"),
    ("deposit.unbalanced_tolerance", "deposition ends when the mean unbalanced force ratio is below this"),
    ("deposit.max_floating_fraction", "... and at most this fraction of particles touches nothing (still falling, or rattling in a pore: they land under the servo)"),
    ("deposit.max_steps", "step budget of the deposition; past it the stage stops with what it reached"),
    ("deposit.gravity_factor", "gravity during deposition / integration.gravity, or \"auto\": the same rigid-grain fall in 1/sqrt(factor) of the steps, impacts sqrt(factor) deeper"),
    ("deposit.impact_overlap", "\"auto\": the largest factor whose estimated impact overlap (fraction of the small radius) stays at this"),
    ("deposit.max_gravity_factor", "\"auto\": never more than this"),
    ("compress.target_stress", "stress the top-wall servo holds (paper: 100 kPa)"),
    ("compress.servo_gain", "fraction of the stress error the servo closes per step"),
    ("compress.max_wall_speed", "servo speed limit"),
    ("compress.stress_tolerance", "equilibrium: |sigma - target| / target below this"),
    ("compress.unbalanced_tolerance", "equilibrium: mean unbalanced force ratio below this"),
    ("compress.max_steps", "step budget of the compression; past it the stage stops with what it reached"),
    ("compress.density_scale", "PFC density scaling in this quasi-static stage: inertial masses x this, timestep x sqrt(this)"),
    ("compress.friction_case", "friction in the preparation: 0 = none (the paper), 1-4 = Table 2's case"),
    ("compress.friction_after_servo", "with friction_case > 0: false = friction during the servo stage, true = after a frictionless servo to equilibrium, then equilibrium again"),
    ("measure.clearance_large_diameters", "measurement circle/sphere kept this many DL from every wall (paper: 4)"),
    ("measure.rattler_min_contacts", "particles with fewer contacts are rattlers (0 = d + 1)"),
    ("guard.max_dt_fraction", "refuse dt above this multiple of the critical estimate"),
    ("guard.max_overlap_fraction", "stop when an overlap exceeds this fraction of the smaller radius"),
    ("guard.max_speed", "stop when a particle moves faster (energy blow-up)"),
    ("shear.speed", "speed of the lower half of the shear box (paper: 0.005 m/s)"),
    ("shear.displacement_fraction", "shear displacement run by default, fraction of B (--displacement-mm overrides)"),
    ("shear.split_fraction", "height of the shear plane, fraction of the sample height"),
    ("shear.record_every", "displacement between rows of shear.csv (forces averaged over it)"),
    ("shear.max_inertial_number", "warn above this inertial number (v/H) d sqrt(rho/sigma): not quasi-static"),
];

fn bad(field: &str, value: impl ToString, why: &str) -> BimixError {
    BimixError::invalid(field, value, why)
}

/// One case as the CLI flags or the Python keywords give it: a scene from a file (`base`) with
/// some of these replaced, or, without a file, the defaults of (dim, alpha, P).
#[derive(Clone, Debug, Default)]
pub struct CaseOptions {
    pub dim: Option<u32>,
    pub alpha: Option<f64>,
    pub p_percent: Option<f64>,
    pub box_mm: Option<f64>,
    pub kn: Option<f64>,
    pub seed: Option<u64>,
}

impl Scene {
    /// The scene of a case, validated. `prefix` is how the caller spells option names in errors
    /// ("--" for the CLI's `--alpha`, "" for Python's `alpha=`).
    pub fn for_case(base: Option<Scene>, c: &CaseOptions, prefix: &str) -> Result<Scene> {
        let name = |f: &str| format!("{prefix}{f}");
        let mut s = match base {
            Some(s) => {
                if let Some(d) = c.dim {
                    if d != s.dim {
                        return Err(bad(&name("dim"), d, &format!("the scene file says dim = {}", s.dim)));
                    }
                }
                s
            }
            None => {
                let dim = c.dim.ok_or_else(|| bad(&name("dim"), "(missing)", "give dim 2 or 3, or a scene"))?;
                if dim != 2 && dim != 3 {
                    return Err(bad(&name("dim"), dim, "must be 2 or 3"));
                }
                let alpha = c.alpha.ok_or_else(|| bad(&name("alpha"), "(missing)", "give the size ratio DL/DS"))?;
                let p = c.p_percent.ok_or_else(|| bad(&name("p"), "(missing)", "give P, the large content by mass in percent"))?;
                if !(alpha.is_finite() && alpha >= 1.0) {
                    return Err(bad(&name("alpha"), alpha, "the size ratio DL/DS must be >= 1"));
                }
                Scene::default_for(dim, alpha, p)
            }
        };
        s.override_with(&Overrides { alpha: c.alpha, p_percent: c.p_percent, box_mm: c.box_mm, kn: c.kn, seed: c.seed });
        s.validate().map_err(|e| match e {
            // A field the caller set by an option: name the option as they wrote it.
            BimixError::Invalid { field, value, why } => {
                let given = [
                    ("mixture.alpha", "alpha", c.alpha.is_some()),
                    ("mixture.p_percent", "p", c.p_percent.is_some()),
                    ("box.width", "box-mm", c.box_mm.is_some()),
                    ("material.kn", "kn", c.kn.is_some()),
                ];
                let option = if prefix.is_empty() { |o: &str| o.replace('-', "_") } else { |o: &str| o.to_string() };
                match given.iter().find(|(f, _, set)| *set && *f == field) {
                    Some((f, o, _)) => BimixError::Invalid { field: format!("{prefix}{} ({f})", option(o)), value, why },
                    None => BimixError::Invalid { field, value, why },
                }
            }
            e => e,
        })?;
        Ok(s)
    }
}

/// Command-line overrides of a scene.
#[derive(Clone, Debug, Default)]
pub struct Overrides {
    pub alpha: Option<f64>,
    pub p_percent: Option<f64>,
    pub box_mm: Option<f64>,
    pub kn: Option<f64>,
    pub seed: Option<u64>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_field_bimix_scene_prints_has_its_documentation() {
        for (d, a) in [(2, 2.0), (3, 1.4)] {
            let text = Scene::default_for(d, a, 50.0).to_toml();
            let mut documented = false;
            for line in text.lines() {
                if line.starts_with('#') {
                    documented = true;
                } else if line.contains(" = ") {
                    assert!(documented, "{d}D: `{line}` is printed without its documentation");
                    documented = false;
                } else {
                    documented = false;
                }
            }
        }
    }

    #[test]
    fn default_scene_round_trips_through_toml() {
        for (d, a) in [(2, 2.0), (3, 1.4), (2, 9.5)] {
            let s = Scene::default_for(d, a, 50.0);
            s.validate().unwrap();
            let back = Scene::from_toml(&s.to_toml()).unwrap();
            assert_eq!(s, back);
        }
    }

    #[test]
    fn bad_values_name_the_field() {
        let mut s = Scene::default_for(2, 2.0, 50.0);
        s.mixture.p_percent = 120.0;
        let e = s.validate().unwrap_err().to_string();
        assert!(e.contains("mixture.p_percent") && e.contains("120"), "{e}");
        let t = Scene::default_for(2, 2.0, 50.0).to_toml().replace("kn = \"1.5e7 N/m\"", "kn = \"1.5e7 m\"");
        let e = Scene::from_toml(&t).unwrap_err().to_string();
        assert!(e.contains("material.kn") && e.contains("stiffness"), "{e}");
        let t = Scene::default_for(2, 2.0, 50.0).to_toml().replace("alpha = 2.0", "alpha = 0.5");
        let e = Scene::from_toml(&t).unwrap_err().to_string();
        assert!(e.contains("mixture.alpha") && e.contains("0.5"), "{e}");
    }

    #[test]
    fn auto_gravity_keeps_the_estimated_impact_overlap_at_its_target() {
        let g = |d: u32, a: f64| Scene::default_for(d, a, 50.0).deposit_gravity();
        // 2D at the N/m stiffness: heavy large disks on soft contacts fall at 1 g from alpha 5 on.
        assert!((g(2, 1.0) - 56.0).abs() < 2.0, "{}", g(2, 1.0));
        assert!((g(2, 2.0) - 14.1).abs() < 1.0, "{}", g(2, 2.0));
        assert!((g(2, 5.0) - 2.25).abs() < 0.2, "{}", g(2, 5.0));
        assert_eq!(g(2, 9.5), 1.0);
        // 3D (kn = 4 Ec R, light spheres): the cap.
        assert_eq!(g(3, 1.4), 64.0);
        assert!(g(3, 2.0) > 20.0 && g(3, 2.0) < 40.0, "{}", g(3, 2.0));
        // A stiffer material allows more: kn x 100 lifts the 2D alpha 9.5 factor to 100 / 6.3^2 x 25.
        let mut s = Scene::default_for(2, 9.5, 50.0);
        s.override_with(&Overrides { kn: Some(1.5e9), ..Default::default() });
        assert!((s.deposit_gravity() - 62.8).abs() < 2.0, "{}", s.deposit_gravity());
        // A fixed factor is taken as given.
        s.deposit.gravity_factor = GravityFactor::Fixed(3.0);
        assert_eq!(s.deposit_gravity(), 3.0);
        let back = Scene::from_toml(&s.to_toml()).unwrap();
        assert_eq!(back.deposit.gravity_factor, GravityFactor::Fixed(3.0));
        assert_eq!(Scene::from_toml(&Scene::default_for(2, 2.0, 50.0).to_toml()).unwrap().deposit.gravity_factor, GravityFactor::Auto);
    }

    #[test]
    fn kn_flag_switches_3d_rule_to_particle_stiffness() {
        let mut s = Scene::default_for(3, 1.4, 50.0);
        s.override_with(&Overrides { kn: Some(2e4), ..Default::default() });
        assert_eq!(s.material.stiffness_rule, StiffnessRuleSpec::Particle);
        assert_eq!(s.material.kn.value(), 2e4);
        assert_eq!(s.material.ks.value(), 2e4);
    }
}
