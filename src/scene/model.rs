//! From the scene's spec to the model's types: the contact model (force law, friction
//! table, viscous damping) and the 2D mass convention, as every stage and study builds them.

use super::{LawName, MassSpec, Scene, StiffnessRuleSpec};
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

    pub fn mass_convention(&self) -> MassConvention {
        match self.material.mass {
            MassSpec::Disk => MassConvention::Disk,
            MassSpec::Sphere => MassConvention::Sphere,
        }
    }
}
