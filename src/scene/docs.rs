//! The field documentation, in one place, and the TOML printer that puts it above each field
//! (`bimix scene`; a test checks that every printed field has its line).

use super::Scene;

impl Scene {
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
}

/// One line of documentation per scene field, printed above it by [`Scene::to_toml`].
pub(super) const FIELD_DOCS: &[(&str, &str)] = &[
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

