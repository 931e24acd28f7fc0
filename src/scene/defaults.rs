//! The paper's protocol for a case, with this project's defaults for what the paper leaves open.

use super::spec::*;
use super::units::Quantity;
use crate::mixture::table1;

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
                // Table 3 prints 1.5e7 under a kN/m header; the number is read as N/m (reference/paper/README.md).
                kn: Quantity::new(1.5e7, "N/m"),
                ks: Quantity::new(1.5e7, "N/m"),
                contact_modulus: Quantity::new(1e7, "Pa"),
                kn_ks_ratio: 1.0,
                wall_kn: Quantity::new(1.3e9, "N/m"),
                wall_ks: Quantity::new(1.3e9, "N/m"),
                young_modulus: young_modulus(),
                poisson_ratio: poisson_ratio(),
                mass: if three { MassConvention::Sphere } else { MassConvention::Disk },
            },
            friction: FrictionSpec { ll: 0.0, ls: 0.0, ss: 0.0, wall: 0.0 },
            damping: DampingSpec { local: 0.7, viscous_ratio: 0.0 },
            integration: IntegrationSpec {
                dt_fraction: crate::engine::timestep::DEFAULT_DT_FRACTION,
                // 3D keeps the shear's 0.5: at 0.8 a one-size 3D packing (3D alpha 2, P 0 %, seed 1,
                // the report's box) never reached the compression's 1e-3 (stuck at 6.6e-3 after
                // 2,000,000 steps): its many contacts per sphere put its fastest mode past the
                // leapfrog bound, which the one-contact estimate does not see.
                preparation_dt_fraction: if three { crate::engine::timestep::DEFAULT_DT_FRACTION } else { crate::engine::timestep::DEFAULT_PREPARATION_DT_FRACTION },
                gravity: Quantity::new(9.81, "m/s^2"),
                skin_fraction: 0.2,
                check_interval: 100,
            },
            // The compression stage re-equilibrates to 1e-3 anyway: a deposit is done once the pile has
            // formed (ratio 0.1, 1 % of the grains between contacts); the equivalence study shows the
            // prepared state does not move (reference/methods/README.md, "Where the steps go").
            deposit: DepositSpec {
                unbalanced_tolerance: 0.1,
                max_floating_fraction: if three { 0.01 } else { 0.3 },
                max_steps: 2_000_000,
                gravity_factor: GravityFactor::Auto,
                impact_overlap: impact_overlap(),
                max_gravity_factor: max_gravity_factor(),
                settle_gravity_factor: GravityFactor::Auto,
                skin_fraction: 0.5,
                settle_load_fraction: settle_load_fraction(),
                settle_method: SettleMethod::Damped,
            },
            compress: CompressSpec {
                target_stress: Quantity::new(100.0, "kPa"),
                servo_gain: 0.5,
                // 0.2 m/s halves the compression's steps but overshoots force chains: at alpha 9.5,
                // P 70 % (reduced box) 2 of 16 seeds then passed the 35 % overlap guard, which none
                // did at 0.05 (reference/methods/README.md, "Where the steps go").
                max_wall_speed: Quantity::new(0.05, "m/s"),
                stress_tolerance: 0.01,
                unbalanced_tolerance: 1e-3,
                max_steps: 2_000_000,
                // PFC's density scaling of this quasi-static stage: x16 takes 0.38-0.40 of the
                // compression's steps in 2D, 0.68-0.74 in 3D, every porosity, ZL and Z within the
                // equivalence margins over 32 paired seeds (reference/methods/equivalence/compress_32seeds/).
                density_scale: 16.0,
                friction_case: 0,
                friction_after_servo: false,
                settle_method: SettleMethod::Damped,
                // 2D: 0.5 DS rebuilds 2.5-3x less under the density-scaled step, the same bits, whole
                // preparations x0.93-0.94 (2D alpha 2 B 100 mm, alpha 9.5 B 133 mm); 3D keeps the
                // integration's 0.2 DS, where the wider shell's pairs cost what the rebuilds save
                // (x1.06 at 0.5, x0.91-0.99 at 0.3: reference/methods/bench/protocol.md).
                skin_fraction: if three { 0.0 } else { 0.5 },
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

}
