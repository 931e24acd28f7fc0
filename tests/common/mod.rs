//! Small hand-built scenes for the analytical tests, and helpers the integration tests share.
#![allow(dead_code)]

use bimix::dim::Dim;
use bimix::engine::{Particles, Simulation, Wall};
use bimix::model::{ContactModel, FrictionTable, Kind, Law, MassConvention, StiffnessRule};

pub const RHO: f64 = 2650.0;

pub fn model(kn: f64, mu: f64, beta: f64) -> ContactModel {
    ContactModel {
        law: Law::Linear(StiffnessRule::Particle { kn, ks: kn, wall_kn: kn, wall_ks: kn }),
        friction: FrictionTable { ll: mu, ls: mu, ss: mu, wall: mu },
        viscous_ratio: beta,
    }
}

pub fn sim<D: Dim>(balls: &[(f64, D::Vec)], walls: Vec<Wall<D>>, model: ContactModel) -> Simulation<D> {
    let mut p = Particles::<D>::new();
    for &(r, x) in balls {
        p.push(Kind::Small, r, x, RHO, MassConvention::natural::<D>());
    }
    Simulation::new(p, walls, model, 0.1 * balls[0].0)
}

/// Every file under `dir`, recursively (a missing folder: none).
pub fn walk(dir: &std::path::Path) -> Vec<std::path::PathBuf> {
    let mut out = vec![];
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push(p);
        }
    }
    out
}
