//! From the scene's spec to the model's types: the contact model (force law, friction
//! table, viscous damping), the 2D mass convention and the mixture's counts, as every stage and
//! study builds them.

use super::spec::{LawName, Scene, StiffnessRuleSpec};
use crate::error::{BimixError, Result};
use crate::mixture::{mean_measure_of, table1, CountRule, MixturePlan};
use crate::model::{ContactModel, FrictionTable, HertzMindlin, Law, MassConvention, StiffnessRule};

impl Scene {
    pub fn contact_model(&self) -> ContactModel {
        let m = &self.material;
        let rule = match m.stiffness_rule {
            StiffnessRuleSpec::Particle => StiffnessRule::Particle {
                kn: m.kn.value(),
                ks: m.ks.value(),
                wall_kn: m.wall_kn.value(),
                wall_ks: m.wall_ks.value(),
            },
            StiffnessRuleSpec::ContactModulus => {
                StiffnessRule::ContactModulus { ec: m.contact_modulus.value(), kn_ks_ratio: m.kn_ks_ratio }
            }
        };
        let law = match m.law {
            LawName::Linear => Law::Linear(rule),
            LawName::HertzMindlin => Law::HertzMindlin(HertzMindlin::from_material(m.young_modulus.value(), m.poisson_ratio)),
        };
        let f = &self.friction;
        ContactModel {
            law,
            friction: FrictionTable { ll: f.ll, ls: f.ls, ss: f.ss, wall: f.wall },
            viscous_ratio: self.damping.viscous_ratio,
        }
    }

    /// A stage's own Verlet skin (m) from its `skin_fraction` of the nominal small diameter
    /// (deposit.skin_fraction, compress.skin_fraction); 0 means none: the integration's.
    pub fn stage_skin(&self, fraction: f64) -> Option<f64> {
        (fraction > 0.0).then(|| fraction * self.mixture.d_small.value())
    }

    pub fn mass_convention(&self) -> MassConvention {
        self.material.mass
    }

    /// The mixture's counts from the count rule and the mass fraction P.
    pub fn mixture_plan(&self) -> Result<MixturePlan> {
        let s = self;
        let m = &s.mixture;
        let d = s.dim as i32;
        let ds = m.d_small.value();
        let dl = m.alpha * ds;
        let (a_s, a_l) = (mean_measure_of(m.distribution, s.dim, ds, m.deviation), mean_measure_of(m.distribution, s.dim, dl, m.deviation));
        let p = m.p_percent / 100.0;
        let b = s.box_.width.value();
        let n_total = if m.n_total > 0 {
            m.n_total as f64
        } else {
            match m.count_rule {
                CountRule::Table1 => {
                    let b_paper = table1::box_mm(m.alpha).expect("validated") * 1e-3;
                    table1::count(m.alpha, m.p_percent).expect("validated") * (b / b_paper).powi(2)
                }
                CountRule::Fill => {
                    let solid = m.fill_fraction * b.powi(d);
                    solid * (p / a_l + (1.0 - p) / a_s)
                }
            }
        };
        // Number fraction of large particles that gives mass fraction P in expectation.
        let f_large = if p <= 0.0 {
            0.0
        } else if p >= 1.0 {
            1.0
        } else {
            (p / a_l) / (p / a_l + (1.0 - p) / a_s)
        };
        let n = n_total.round() as usize;
        // A content whose expected large grains round to none cannot be built as asked (it used to
        // get one large grain, whatever P said: `--p 1e-320` built the same mixture as 0.5 %).
        if p > 0.0 && p < 1.0 && n > 1 && (n as f64 * f_large) < 0.5 {
            let one = 100.0 * a_l / (a_l + (n as f64 - 1.0) * a_s);
            let shown = if m.p_percent >= 1e-3 { format!("{}", m.p_percent) } else { format!("{:.3e}", m.p_percent) };
            return Err(BimixError::invalid(
                "mixture.p_percent",
                shown,
                &format!(
                    "is less than one large grain in this box of {n} particles ({:.2} expected): one large grain is {one:.3} % of the mass here; \
                     use 0, at least that, or a larger box.width",
                    n as f64 * f_large
                ),
            ));
        }
        let n_large = (n as f64 * f_large).round() as usize;
        let n_large = if p > 0.0 && n_large == 0 { 1 } else { n_large };
        let n_small = n - n_large.min(n);
        if n_small + n_large < 2 {
            return Err(BimixError::invalid(
                "mixture",
                format!("{n} particles"),
                "the box holds fewer than 2 particles; enlarge box.width or fill_fraction",
            ));
        }
        Ok(MixturePlan { n_small, n_large, d_small: ds, d_large: dl, deviation: m.deviation, shape: m.distribution, dim: s.dim })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_give_the_mass_fraction_in_expectation() {
        let mut s = Scene::default_for(2, 2.0, 50.0);
        s.box_.width = crate::scene::units::Quantity::new(100.0, "mm");
        let plan = s.mixture_plan().unwrap();
        // Table 1: 7796 particles at alpha 2, P 50, B 100 mm.
        assert_eq!(plan.n_small + plan.n_large, 7796);
        let sizes = plan.draw(3);
        let kinds: Vec<crate::model::Kind> = sizes.iter().map(|x| x.0).collect();
        let radii: Vec<f64> = sizes.iter().map(|x| x.1).collect();
        let p = crate::mixture::mass_percent::<crate::dim::D2>(&kinds, &radii);
        assert!((p - 50.0).abs() < 1.0, "realised P = {p}");
        for (k, r) in &sizes {
            let dn = if *k == crate::model::Kind::Large { 2e-3 } else { 1e-3 };
            assert!(2.0 * r >= 0.875 * dn - 1e-15 && 2.0 * r <= 1.125 * dn + 1e-15);
        }
    }
}
