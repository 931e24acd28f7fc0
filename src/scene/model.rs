//! From the scene's spec to the model's types: the contact model (stiffness rule, friction
//! table, viscous damping) and the 2D mass convention, as every stage and study builds them.

use super::{MassSpec, Scene, StiffnessRuleSpec};
use crate::model::{ContactModel, FrictionTable, MassConvention, StiffnessRule};

impl Scene {
    pub fn contact_model(&self) -> ContactModel {
        let m = &self.material;
        let stiffness = match m.stiffness_rule {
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
        let f = &self.friction;
        ContactModel {
            stiffness,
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
