//! One contact at a time: the geometry of a particle-particle or particle-wall contact seen from
//! one body, handed to the stage's contact law. The pass (`engine::pass`) calls these for every
//! row entry; `Simulation::contacts` calls them to report the current contacts.
//!
//! A pair is always evaluated from the side of the body that owns the row (`own`), with the
//! normal from it to `other`; the other body's evaluation of the same pair is the same
//! arithmetic on negated vectors, so the two forces (and springs) are exact negatives.

use crate::dim::{Dim, Linear};
use crate::engine::state::Particles;
use crate::engine::walls::Wall;
use crate::model::{ContactLaw, ContactModel, ContactType, PairInput};

/// The largest overlap seen, relative to the smaller radius, with where it happened.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct OverlapPeak {
    pub ratio: f64,
    pub i: usize,
    pub j: usize,
}

impl OverlapPeak {
    /// Deterministic max: larger ratio wins, ties go to the smaller pair.
    pub fn max(a: Self, b: Self) -> Self {
        if b.ratio > a.ratio || (b.ratio == a.ratio && (b.i, b.j) < (a.i, a.j)) {
            b
        } else {
            a
        }
    }
}

/// What a touching contact gives the body that owns it.
#[derive(Clone, Copy, Debug)]
pub struct ContactForce<D: Dim> {
    pub force: D::Vec,
    pub torque: D::Spin,
    /// Unit normal from the owner towards the other body (a wall: into the wall).
    pub n: D::Vec,
    pub overlap: f64,
    /// The smaller radius (the particle's for a wall): overlaps are judged against it.
    pub r_min: f64,
}

impl<D: Dim> ContactForce<D> {
    /// Whether this contact's overlap / r_min exceeds `ratio` (no division on the hot path).
    #[inline(always)]
    pub fn beats(&self, ratio: f64) -> bool {
        self.overlap > ratio * self.r_min
    }
    pub fn ratio(&self) -> f64 {
        self.overlap / self.r_min
    }
}

#[inline]
fn effective_mass(inv_a: f64, inv_b: f64) -> f64 {
    let s = inv_a + inv_b;
    if s > 0.0 {
        1.0 / s
    } else {
        0.0
    }
}

/// The contact of `own` with `other` (positions `pos`, the state's radii, kinds, masses and
/// half-step velocities); `shear` is this side's tangential spring, updated by the law, and
/// released when the pair no longer touches. None when the pair does not touch.
#[inline(always)]
pub fn pair_contact<D: Dim, L: ContactLaw<D>>(
    law: &L,
    p: &Particles<D>,
    model: &ContactModel,
    need_v: bool,
    own: usize,
    other: usize,
    shear: &mut D::Vec,
    dt: f64,
) -> Option<ContactForce<D>> {
    let (ri, rj) = (p.radius[own], p.radius[other]);
    let dx = p.pos[other] - p.pos[own];
    let d2 = dx.norm_sq();
    let reach = ri + rj;
    if d2 >= reach * reach {
        if L::TANGENTIAL {
            *shear = D::Vec::ZERO; // contact lost: the spring is released
        }
        return None;
    }
    let d = d2.sqrt();
    let n = dx * (1.0 / d);
    let overlap = reach - d;
    let r_min = ri.min(rj);
    let (kn, ks) = model.stiffness.pair(ri, rj);
    let mu = if L::TANGENTIAL { model.friction.get(ContactType::of(p.kind[own], p.kind[other])) } else { 0.0 };
    let (ai, aj) = (ri - 0.5 * overlap, rj - 0.5 * overlap);
    let dv = if need_v {
        let vi = p.vel[own] + if L::TANGENTIAL { D::spin_cross(p.spin[own], n * ai) } else { D::Vec::ZERO };
        let vj = p.vel[other] - if L::TANGENTIAL { D::spin_cross(p.spin[other], n * aj) } else { D::Vec::ZERO };
        vj - vi
    } else {
        D::Vec::ZERO
    };
    // The reduced mass costs a division: only the dashpot needs it.
    let m_eff = if model.viscous_ratio > 0.0 { effective_mass(p.inv_mass[own], p.inv_mass[other]) } else { 0.0 };
    let c = PairInput { n, overlap, kn, ks, mu, dv, m_eff, beta: model.viscous_ratio };
    let o = law.force(&c, shear, dt);
    let torque = if L::TANGENTIAL { D::torque(n, o.fs) * ai } else { D::Spin::ZERO };
    Some(ContactForce { force: o.force_on_i(n), torque, n, overlap, r_min })
}

/// The contact of particle `i` with `wall`; `shear` as for [`pair_contact`].
#[inline(always)]
pub fn wall_contact<D: Dim, L: ContactLaw<D>>(
    law: &L,
    p: &Particles<D>,
    wall: &Wall<D>,
    model: &ContactModel,
    need_v: bool,
    i: usize,
    shear: &mut D::Vec,
    dt: f64,
) -> Option<ContactForce<D>> {
    let r = p.radius[i];
    let Some((normal, overlap, lever)) = wall.touch(p.pos[i], r) else {
        if L::TANGENTIAL {
            *shear = D::Vec::ZERO;
        }
        return None;
    };
    let n = -normal; // from the particle into the wall
    let (kn, ks) = model.stiffness.wall(r);
    let a = lever; // lever arm to the contact point on the wall
    let dv = if need_v {
        let vi = p.vel[i] + if L::TANGENTIAL { D::spin_cross(p.spin[i], n * a) } else { D::Vec::ZERO };
        wall.velocity - vi
    } else {
        D::Vec::ZERO
    };
    let m_eff = if p.inv_mass[i] > 0.0 { 1.0 / p.inv_mass[i] } else { 0.0 };
    let mu = model.friction.get(ContactType::PW);
    let c = PairInput { n, overlap, kn, ks, mu, dv, m_eff, beta: model.viscous_ratio };
    let o = law.force(&c, shear, dt);
    let torque = if L::TANGENTIAL { D::torque(n, o.fs) * a } else { D::Spin::ZERO };
    Some(ContactForce { force: o.force_on_i(n), torque, n, overlap, r_min: r })
}
