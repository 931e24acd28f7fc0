//! Scene validation: every field in its range, then the bounds the fields imply together.

use super::spec::*;
use crate::error::{BimixError, Result};
use crate::mixture::{table1, MixturePlan};

/// A refusal naming the field, its value and why.
pub(super) fn bad(field: &str, value: impl ToString, why: &str) -> BimixError {
    BimixError::invalid(field, value, why)
}

/// The most particles a scene may ask for. The engine holds ~230 bytes per disk and ~400 per
/// sphere (reference/methods/bench/scaling_t1: 227 and 395-415), the contact and output buffers
/// about as much again: 10^7 spheres are ~8 GB, a third of this project's 24 GiB machines.
pub const MAX_PARTICLES: usize = 10_000_000;

/// Engine bytes per particle (measured, `bimix bench --scaling`: the largest figure of the study),
/// doubled for contacts and outputs.
fn bytes_per_particle(dim: u32) -> f64 {
    2.0 * if dim == 2 { 227.0 } else { 415.0 }
}

/// Physical ranges of the lengths (SI): a grain from 1 um to 1 m, a box up to 100 m.
const D_SMALL_RANGE: (f64, f64) = (1e-6, 1.0);
const MAX_BOX: f64 = 100.0;
/// Box side in small diameters: the placement grid holds (B / DS)^(d-1) columns.
const MAX_BOX_OVER_DS_2D: f64 = 1e5;
const MAX_BOX_OVER_DS_3D: f64 = 2e3;
/// Step limits beyond this are not limits (10^10 steps of 10^3 particles: ~12 days here).
/// A number as a person would write it: 1e308, not 309 digits.
pub(crate) fn number(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-4..1e6).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        v.to_string()
    }
}

pub const MAX_STEPS: u64 = 10_000_000_000;
/// Rows per shear test.
const MAX_SHEAR_ROWS: f64 = 1e6;

impl Scene {
    /// Check every value a run depends on; the error names the field and the value. Two passes:
    /// each field on its own (finite, in range), then what the fields imply together (particle
    /// count and memory, timestep against the step limits, records per shear test), so that
    /// nothing that reaches an allocation or a loop is unbounded.
    pub fn validate(&self) -> Result<()> {
        self.check_fields()?;
        self.check_bounds()
    }

    fn check_fields(&self) -> Result<()> {
        fn pos(field: &str, v: f64) -> Result<()> {
            if v.is_finite() && v > 0.0 { Ok(()) } else { Err(bad(field, number(v), "must be a positive number")) }
        }
        fn frac(field: &str, v: f64, lo: f64, hi: f64) -> Result<()> {
            if v.is_finite() && v >= lo && v <= hi {
                Ok(())
            } else {
                Err(bad(field, number(v), &format!("must lie in [{}, {}]", number(lo), number(hi))))
            }
        }
        if self.dim != 2 && self.dim != 3 {
            return Err(bad("dim", self.dim, "must be 2 (disks) or 3 (spheres)"));
        }
        let m = &self.mixture;
        if !(m.alpha.is_finite() && m.alpha >= 1.0) {
            return Err(bad("mixture.alpha", m.alpha, "the size ratio DL/DS must be a number >= 1"));
        }
        frac("mixture.p_percent", m.p_percent, 0.0, 100.0)?;
        pos("mixture.d_small", m.d_small.value())?;
        frac("mixture.deviation", m.deviation, 0.0, 0.5)?;
        frac("mixture.fill_fraction", m.fill_fraction, 0.05, 1.0)?;
        if m.count_rule == CountRule::Table1 && (self.dim != 2 || table1::box_mm(m.alpha).is_none()) {
            return Err(bad(
                "mixture.count_rule",
                "table1",
                "Table 1 gives counts for 2D and alpha in {1, 2, 5, 9.5} only; use \"fill\"",
            ));
        }
        if !(D_SMALL_RANGE.0..=D_SMALL_RANGE.1).contains(&m.d_small.value()) {
            return Err(bad("mixture.d_small", m.d_small.text(), "must lie between 1 um and 1 m"));
        }
        if m.alpha > 100.0 {
            return Err(bad("mixture.alpha", m.alpha, "must be at most 100 (one large particle would hold 10^4 small ones in 2D)"));
        }
        let dmax = m.alpha * m.d_small.value() * (1.0 + m.deviation);
        pos("box.width", self.box_.width.value())?;
        if self.box_.width.value() < 3.0 * dmax {
            return Err(bad(
                "box.width",
                self.box_.width.text(),
                &format!("is less than 3 large diameters ({:.3} mm); the box cannot hold a sample", 3e3 * dmax),
            ));
        }
        frac("box.generation_fraction", self.box_.generation_fraction, 0.01, 0.5)?;
        let mt = &self.material;
        frac("material.density", mt.density.value(), 1.0, 1e5)?;
        pos("material.kn", mt.kn.value())?;
        pos("material.ks", mt.ks.value())?;
        pos("material.contact_modulus", mt.contact_modulus.value())?;
        pos("material.kn_ks_ratio", mt.kn_ks_ratio)?;
        pos("material.wall_kn", mt.wall_kn.value())?;
        pos("material.wall_ks", mt.wall_ks.value())?;
        pos("material.young_modulus", mt.young_modulus.value())?;
        if !(mt.poisson_ratio > -1.0 && mt.poisson_ratio < 0.5) {
            return Err(bad("material.poisson_ratio", mt.poisson_ratio, "must lie in (-1, 0.5)"));
        }
        if mt.law == LawName::HertzMindlin && self.dim == 2 {
            return Err(bad(
                "material.law",
                "hertz_mindlin",
                "Hertz's law is the contact of two spheres; disks (a cylinder's line contact) have no Hertz law: use dim = 3, or \"linear\"",
            ));
        }
        if self.dim == 3 && mt.mass == MassConvention::Disk {
            return Err(bad("material.mass", "disk", "3D particles are spheres; use \"sphere\""));
        }
        for (f, v) in [
            ("friction.ll", self.friction.ll),
            ("friction.ls", self.friction.ls),
            ("friction.ss", self.friction.ss),
            ("friction.wall", self.friction.wall),
        ] {
            frac(f, v, 0.0, 10.0)?;
        }
        frac("damping.local", self.damping.local, 0.0, 0.99)?;
        frac("damping.viscous_ratio", self.damping.viscous_ratio, 0.0, 1.0)?;
        pos("integration.dt_fraction", self.integration.dt_fraction)?;
        // 0 means "as integration.dt_fraction".
        if self.integration.preparation_dt_fraction != 0.0 {
            pos("integration.preparation_dt_fraction", self.integration.preparation_dt_fraction)?;
        }
        frac("integration.skin_fraction", self.integration.skin_fraction, 0.0, 2.0)?;
        // The deposition is by gravity: without it nothing ever lands.
        if !(self.integration.gravity.value().is_finite() && self.integration.gravity.value() >= 0.01 && self.integration.gravity.value() <= 1e4) {
            return Err(bad("integration.gravity", self.integration.gravity.text(), "must lie in [0.01, 1e4] m/s^2: the deposition is by gravity"));
        }
        if self.integration.check_interval == 0 {
            return Err(bad("integration.check_interval", 0, "must be at least 1"));
        }
        frac("deposit.unbalanced_tolerance", self.deposit.unbalanced_tolerance, 1e-12, 1.0)?;
        frac("deposit.max_floating_fraction", self.deposit.max_floating_fraction, 0.0, 0.5)?;
        if let GravityFactor::Fixed(g) = self.deposit.gravity_factor {
            frac("deposit.gravity_factor", g, 1e-3, 1e4)?;
        }
        frac("deposit.impact_overlap", self.deposit.impact_overlap, 1e-6, 1.0)?;
        frac("deposit.max_gravity_factor", self.deposit.max_gravity_factor, 1.0, 1e4)?;
        if let GravityFactor::Fixed(g) = self.deposit.settle_gravity_factor {
            if !(g == 0.0 || (g.is_finite() && (1.0..=1e4).contains(&g))) {
                return Err(bad("deposit.settle_gravity_factor", number(g), "must be 0 (off), \"auto\" or lie in [1, 10000]"));
            }
        }
        if self.deposit.skin_fraction != 0.0 {
            frac("deposit.skin_fraction", self.deposit.skin_fraction, 1e-3, 2.0)?;
        }
        frac("deposit.settle_load_fraction", self.deposit.settle_load_fraction, 1e-3, 10.0)?;
        if self.compress.skin_fraction != 0.0 {
            frac("compress.skin_fraction", self.compress.skin_fraction, 1e-3, 2.0)?;
        }
        pos("compress.target_stress", self.compress.target_stress.value())?;
        // The servo multiplies the stress error by about (1 - gain) per step: 2 or more diverges.
        if !(self.compress.servo_gain > 0.0 && self.compress.servo_gain < 2.0) {
            return Err(bad(
                "compress.servo_gain",
                self.compress.servo_gain,
                "must be in (0, 2): the servo multiplies the stress error by about 1 - gain each step, so 2 or more oscillates with growing amplitude",
            ));
        }
        pos("compress.max_wall_speed", self.compress.max_wall_speed.value())?;
        frac("compress.stress_tolerance", self.compress.stress_tolerance, 1e-12, 0.5)?;
        frac("compress.unbalanced_tolerance", self.compress.unbalanced_tolerance, 1e-12, 1.0)?;
        frac("compress.density_scale", self.compress.density_scale, 1.0, 1e8)?;
        if self.compress.friction_case != 0 && crate::model::FrictionTable::table2(self.compress.friction_case).is_none() {
            return Err(BimixError::invalid("compress.friction_case", self.compress.friction_case, "0 (frictionless, the paper) or Table 2's case 1, 2, 3 or 4"));
        }
        if self.compress.friction_after_servo && self.compress.friction_case == 0 {
            return Err(BimixError::invalid("compress.friction_after_servo", true, "needs compress.friction_case 1-4 (there is no friction to switch on)"));
        }
        frac("measure.clearance_large_diameters", self.measure.clearance_large_diameters, 0.0, 100.0)?;
        // Refuse before the run a circle that cannot fit (the sample is about as high as wide; the
        // exact check with the final height follows the compression).
        let dl = self.mixture.alpha * self.mixture.d_small.value();
        let radius = 0.5 * self.box_.width.value() - self.measure.clearance_large_diameters * dl;
        if radius < dl {
            return Err(bad(
                "measure.clearance_large_diameters",
                self.measure.clearance_large_diameters,
                &format!(
                    "leaves no measurement circle in a {:.1} mm box (radius {:.2} mm < DL = {:.2} mm: a smaller circle \
                     measures a particle, not a packing): B must be at least {:.1} mm, or lower the clearance",
                    self.box_.width.value() * 1e3,
                    radius * 1e3,
                    dl * 1e3,
                    (2.0 * self.measure.clearance_large_diameters + 2.0) * dl * 1e3
                ),
            ));
        }
        // Central differences on one spring are stable up to 2 sqrt(m/k): a guard above it guards nothing.
        frac("guard.max_dt_fraction", self.guard.max_dt_fraction, 1e-6, 2.0)?;
        let fractions = [
            ("integration.dt_fraction", self.integration.dt_fraction, crate::engine::timestep::DEFAULT_DT_FRACTION),
            ("integration.preparation_dt_fraction", self.integration.preparation_dt_fraction, crate::engine::timestep::DEFAULT_PREPARATION_DT_FRACTION),
        ];
        for (field, value, default) in fractions {
            if value > self.guard.max_dt_fraction {
                return Err(bad(
                    field,
                    value,
                    &format!(
                        "is past the stability limit (guard.max_dt_fraction = {} x the critical estimate \
                         sqrt(m_min/k_max)); {default} is the tested default",
                        self.guard.max_dt_fraction,
                    ),
                ));
            }
        }
        frac("guard.max_overlap_fraction", self.guard.max_overlap_fraction, 1e-6, 1.0)?;
        pos("guard.max_speed", self.guard.max_speed.value())?;
        pos("shear.speed", self.shear.speed.value())?;
        frac("shear.displacement_fraction", self.shear.displacement_fraction, 1e-6, 0.5)?;
        frac("shear.split_fraction", self.shear.split_fraction, 0.05, 0.95)?;
        pos("shear.record_every", self.shear.record_every.value())?;
        frac("shear.max_inertial_number", self.shear.max_inertial_number, 1e-9, 1.0)?;
        Ok(())
    }

    fn check_bounds(&self) -> Result<()> {
        let m = &self.mixture;
        let ds = m.d_small.value();
        let b = self.box_.width.value();
        if b > MAX_BOX {
            return Err(bad("box.width", self.box_.width.text(), "must be at most 100 m"));
        }
        let ratio_max = if self.dim == 2 { MAX_BOX_OVER_DS_2D } else { MAX_BOX_OVER_DS_3D };
        if b / ds > ratio_max {
            return Err(bad(
                "box.width",
                self.box_.width.text(),
                &format!("is {:.3e} small diameters wide; at most {ratio_max:.0e} in {}D (lower box.width or raise mixture.d_small)", b / ds, self.dim),
            ));
        }
        if m.n_total > MAX_PARTICLES {
            return Err(self.too_many("mixture.n_total", m.n_total as f64));
        }
        let plan = self.mixture_plan()?;
        let n = plan.n_small + plan.n_large;
        if n > MAX_PARTICLES {
            return Err(self.too_many("box.width", n as f64));
        }
        for (field, v) in [("deposit.max_steps", self.deposit.max_steps), ("compress.max_steps", self.compress.max_steps)] {
            if v == 0 || v > MAX_STEPS {
                return Err(bad(field, v, "must lie in [1, 1e10]"));
            }
            if self.integration.check_interval > v {
                return Err(bad(
                    "integration.check_interval",
                    self.integration.check_interval,
                    &format!("is more than {field} = {v}: no convergence check could happen before the limit"),
                ));
            }
        }
        self.check_timestep(&plan)?;
        let v_guard = self.guard.max_speed.value();
        for (field, q) in [("compress.max_wall_speed", &self.compress.max_wall_speed), ("shear.speed", &self.shear.speed)] {
            if q.value() > v_guard {
                return Err(bad(field, q.text(), &format!("is faster than guard.max_speed = {}, which stops any particle that fast", self.guard.max_speed.text())));
            }
        }
        let travel = self.shear.displacement_fraction * b;
        let every = self.shear.record_every.value();
        if every > travel / 10.0 || travel / every > MAX_SHEAR_ROWS {
            return Err(bad(
                "shear.record_every",
                self.shear.record_every.text(),
                &format!(
                    "gives {:.3e} rows over the shear displacement of {:.3} mm (shear.displacement_fraction x box.width); \
                     between 10 and 1e6 rows make a curve",
                    travel / every,
                    travel * 1e3
                ),
            ));
        }
        let most = self.dim + 1;
        if self.measure.rattler_min_contacts > most {
            return Err(bad(
                "measure.rattler_min_contacts",
                self.measure.rattler_min_contacts,
                &format!("must be at most d + 1 = {most}: a particle with d + 1 contacts can be in equilibrium, so a higher bar calls stable particles rattlers"),
            ));
        }
        Ok(())
    }

    fn too_many(&self, field: &str, n: f64) -> BimixError {
        bad(
            field,
            if field == "mixture.n_total" { self.mixture.n_total.to_string() } else { self.box_.width.text().to_string() },
            &format!(
                "asks for {n:.3e} particles, more than the limit of {MAX_PARTICLES:.0e} (the run would need about {:.1} GB); \
                 lower box.width, mixture.fill_fraction or mixture.n_total",
                n * bytes_per_particle(self.dim) / 1e9
            ),
        )
    }

    /// The timestep the engine will take (its critical estimate for the smallest grain present,
    /// times integration.dt_fraction) against the step limit: the cloud's fall at the damped
    /// deposition gravity must fit in deposit.max_steps, or no deposit can finish.
    fn check_timestep(&self, plan: &MixturePlan) -> Result<()> {
        let law = self.contact_model().law;
        let (dt, _, steps) = self.fall_estimate(plan);
        // The fields that set the pair and the wall stiffness.
        let ((field, value), (wall_field, wall_value)) = match (self.material.law, self.material.stiffness_rule) {
            (LawName::HertzMindlin, _) => {
                let e = ("material.young_modulus", self.material.young_modulus.text());
                (e, e)
            }
            (LawName::Linear, StiffnessRuleSpec::Particle) => (("material.kn", self.material.kn.text()), ("material.wall_kn", self.material.wall_kn.text())),
            (LawName::Linear, StiffnessRuleSpec::ContactModulus) => {
                let ec = ("material.contact_modulus", self.material.contact_modulus.text());
                (ec, ec)
            }
        };
        // Too soft: a typical contact carries about the target stress over a grain's section (per
        // metre of thickness in 2D); if even that overlap is past the guard, no compression can end.
        let r = 0.5 * plan.d_small;
        let force = self.compress.target_stress.value() * plan.d_small.powi(self.dim as i32 - 1);
        let guard = self.guard.max_overlap_fraction;
        for (which, rj, field, value) in [("particle-particle", r, field, value), ("particle-wall", crate::model::WALL_RADIUS, wall_field, wall_value)] {
            let overlap = law.overlap_under(r, rj, force) / r;
            if overlap >= guard {
                return Err(bad(
                    field,
                    value,
                    &format!(
                        "is too soft for compress.target_stress = {}: a typical {which} contact would overlap by {:.3e} of a small \
                         radius, past guard.max_overlap_fraction = {guard}; raise the stiffness or lower the stress",
                        self.compress.target_stress.text(),
                        overlap
                    ),
                ));
            }
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(bad(field, value, "leaves no positive timestep (sqrt(m/k) underflows): lower it"));
        }
        if steps > self.deposit.max_steps {
            return Err(bad(
                field,
                value,
                &format!(
                    "gives a timestep of {dt:.2e} s (the preparation's timestep fraction x sqrt(m/k) of the smallest grain); the cloud's fall alone \
                     would take {steps:.3e} steps, more than deposit.max_steps = {}: lower the stiffness (or raise the density) or raise deposit.max_steps",
                    self.deposit.max_steps
                ),
            ));
        }
        Ok(())
    }
}
