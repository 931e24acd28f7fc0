//! What an export folder's `export.json` holds: every number a peer driver needs, in SI.

use crate::code::{Code, Peer};
use crate::dim::{Dim, Linear};
use crate::engine::Simulation;
use crate::error::{BimixError, Result};
use crate::model::{Law, StiffnessRule};
use crate::scene::{MassConvention, Scene};
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct WallSpec {
    pub name: String,
    pub axis: usize,
    pub sign: f64,
    pub position: f64,
    /// A bounded wall's extent along each axis, absolute (the wall's own axis: its position; null:
    /// no end that way); absent for an infinite plane.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bounds: Option<Vec<[Option<f64>; 2]>>,
    /// Velocity along x (the shear box's lower half moves; 0 otherwise).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub velocity_x: f64,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// Everything a peer driver needs, in SI.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ExportSpec {
    pub format: String,
    pub code: Code,
    pub dim: u32,
    pub n_particles: usize,
    pub seed: u64,
    pub alpha: f64,
    pub p_percent: f64,
    /// "disk" (m = rho pi r^2, I = m r^2 / 2) or "sphere" (m = 4/3 rho pi r^3, I = 2/5 m r^2).
    pub mass: MassConvention,
    pub density: f64,
    /// Magnitude; gravity points along -y (2D) or -z (3D).
    pub gravity: f64,
    pub dt: f64,
    pub local_damping: f64,
    pub viscous_ratio: f64,
    /// Contact (series) normal and shear stiffness between two particles, and particle-wall.
    pub pair_kn: f64,
    pub pair_ks: f64,
    pub wall_kn: f64,
    pub wall_ks: f64,
    pub friction_ll: f64,
    pub friction_ls: f64,
    pub friction_ss: f64,
    pub friction_wall: f64,
    pub box_width: f64,
    pub walls: Vec<WallSpec>,
    pub top_wall: usize,
    pub target_stress: f64,
    /// Area the top wall loads (B per unit thickness in 2D, B^2 in 3D).
    pub top_area: f64,
    pub servo_gain: f64,
    pub max_wall_speed: f64,
    /// Gap left between the pile and the lid when compression starts.
    pub lid_gap: f64,
    pub check_interval: u64,
    pub deposit_unbalanced_tolerance: f64,
    pub deposit_max_floating_fraction: f64,
    pub deposit_max_steps: u64,
    /// Gravity during deposition / `gravity` (scene deposit.gravity_factor; 1 in older exports).
    #[serde(default = "crate::scene::one")]
    pub deposit_gravity_factor: f64,
    /// Gravity while the landed pile settles / `gravity` (scene deposit.settle_gravity_factor as
    /// resolved for this cloud; 0 = off, as in older exports).
    #[serde(default)]
    pub deposit_settle_gravity_factor: f64,
    /// The fall ends (the settling starts) when the kinetic energy is below this fraction of its peak.
    #[serde(default)]
    pub deposit_landed_energy_fraction: f64,
    pub compress_stress_tolerance: f64,
    pub compress_unbalanced_tolerance: f64,
    pub compress_max_steps: u64,
    /// Inertial masses (and inertias) x this during the compression, weights unchanged (scene
    /// compress.density_scale, PFC's density scaling: the drivers scale the masses and divide the
    /// stage's gravity by it); 1 = off, as in older exports.
    #[serde(default = "crate::scene::one")]
    pub compress_density_scale: f64,
    /// The compression's timestep: dt x sqrt(compress_density_scale) (0 in older exports: dt).
    #[serde(default)]
    pub compress_dt: f64,
    pub skin: f64,
    /// A prepared (compressed) assembly: the drivers skip deposition and start the servo with the
    /// lid where `prepare` left it (a released compressed packing would spring apart first).
    #[serde(default)]
    pub prepared: bool,
    /// A direct shear test of the prepared assembly (`bimix export --from DIR --shear-case K`):
    /// the split box is in `walls`, the case's friction in `friction_*`, the shear's step in `dt`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shear: Option<ShearExport>,
}

/// The shear stage of an export, as `protocol::shear` runs it (SI).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ShearExport {
    /// Table 2 case.
    pub case: u32,
    /// Height of the shear plane (the split) above the bottom.
    pub split: f64,
    /// Lower-half speed along +x.
    pub speed: f64,
    pub displacement: f64,
    /// Length of the flanges that close the gaps at the split.
    pub flange: f64,
    /// Steps a row of shear.csv averages, and steps of the whole test.
    pub steps_per_row: u64,
    pub steps: u64,
    /// Sample height when the test starts (the top wall's position), and as `prepare` measured it, mm.
    pub height: f64,
    pub sample_height_mm: f64,
    /// Solid area (2D) or volume (3D) of the particles, for the bulk porosity.
    pub solid: f64,
    pub inertial_number: f64,
    pub max_inertial_number: f64,
}

impl ExportSpec {
    /// Every friction of the scene is 0 (the preparation protocol's contacts).
    pub fn frictionless(&self) -> bool {
        [self.friction_ll, self.friction_ls, self.friction_ss, self.friction_wall].iter().all(|&m| m == 0.0)
    }

    pub fn of<D: Dim>(s: &Scene, sim: &Simulation<D>, code: Peer) -> Result<Self> {
        let (pair_kn, pair_ks, wall_kn, wall_ks) = match sim.model.law {
            Law::Linear(rule @ StiffnessRule::Particle { .. }) => {
                let (kn, ks) = rule.pair(1.0, 1.0);
                let (wn, ws) = rule.wall(1.0);
                (kn, ks, wn, ws)
            }
            Law::HertzMindlin(_) => {
                return Err(BimixError::invalid(
                    "material.law",
                    "hertz_mindlin",
                    "the peer drivers run the paper's linear law (yade_scripts/, liggghts_inputs/); export a \"linear\" scene",
                ))
            }
            Law::Linear(StiffnessRule::ContactModulus { .. }) => {
                return Err(BimixError::invalid(
                    "material.stiffness_rule",
                    "contact_modulus",
                    "the peers take one stiffness per contact type (LIGGGHTS hooke/stiffness); export with a \
                     particle stiffness instead (--kn K, e.g. 4e4 N/m matches 4 Ec R at R = 0.5 mm)",
                ))
            }
        };
        Ok(ExportSpec {
            format: "bimix-export-1".into(),
            code: code.code(),
            dim: s.dim,
            n_particles: sim.particles.len(),
            seed: s.seed,
            alpha: s.mixture.alpha,
            p_percent: s.mixture.p_percent,
            mass: s.material.mass,
            density: s.material.density.value(),
            gravity: s.integration.gravity.value(),
            dt: sim.dt,
            local_damping: s.damping.local,
            viscous_ratio: s.damping.viscous_ratio,
            pair_kn,
            pair_ks,
            wall_kn,
            wall_ks,
            friction_ll: s.friction.ll,
            friction_ls: s.friction.ls,
            friction_ss: s.friction.ss,
            friction_wall: s.friction.wall,
            box_width: s.box_.width.value(),
            walls: sim
                .walls
                .iter()
                .map(|w| WallSpec {
                    name: w.name.clone(),
                    axis: w.axis,
                    sign: w.sign,
                    position: w.position(),
                    bounds: w.bounds.map(|b| {
                        (0..D::D)
                            .map(|k| if k == w.axis { [Some(w.position()); 2] } else { [b[k].0, b[k].1].map(|e| Some(w.origin.comp(k) + e).filter(|x| x.is_finite())) })
                            .collect()
                    }),
                    velocity_x: w.velocity.comp(0),
                })
                .collect(),
            top_wall: crate::protocol::build::TOP,
            target_stress: s.compress.target_stress.value(),
            top_area: crate::protocol::compress::top_area(s.box_.width.value(), D::D),
            servo_gain: s.compress.servo_gain,
            max_wall_speed: s.compress.max_wall_speed.value(),
            lid_gap: 0.05 * s.mixture.d_small.value(),
            check_interval: s.integration.check_interval,
            deposit_unbalanced_tolerance: s.deposit.unbalanced_tolerance,
            deposit_max_floating_fraction: s.deposit.max_floating_fraction,
            deposit_max_steps: s.deposit.max_steps,
            deposit_gravity_factor: s.deposit_gravity(),
            deposit_settle_gravity_factor: s.settle_gravity(sim.particles.mobile_mass()).unwrap_or(0.0),
            deposit_landed_energy_fraction: crate::protocol::deposit::LANDED_ENERGY_FRACTION,
            compress_stress_tolerance: s.compress.stress_tolerance,
            compress_unbalanced_tolerance: s.compress.unbalanced_tolerance,
            compress_max_steps: s.compress.max_steps,
            compress_density_scale: s.compress.density_scale,
            // The critical timestep scales as sqrt(mass) (every mass scaled alike).
            compress_dt: sim.dt * s.compress.density_scale.sqrt(),
            skin: sim.neighbours().skin(),
            prepared: false,
            shear: None,
        })
    }
}
