//! Contact force passes: one force slot per candidate pair and per particle-wall candidate, in one
//! array (pairs first, then walls: the gather list indexes both), computed in parallel; the
//! integrator gathers them per particle in a fixed order.

use crate::dim::{Dim, Linear};
use crate::engine::frictionless::frictionless_chunk;
use crate::engine::frictionless::OverlapPeak;
use crate::engine::neighbour::NeighbourList;
use crate::engine::state::Particles;
use crate::engine::walls::Wall;
use crate::model::{ContactLaw, ContactModel, ContactType, PairInput, PairNormal, StiffnessRule, WALL_RADIUS};
use rayon::prelude::*;

/// Force slots, one per candidate: the force on i, and (only for laws with torques) the torques
/// on i and on j. Kept as separate arrays so a frictionless step moves half the bytes. The pair
/// candidates' slots come first, then the wall candidates'.
#[derive(Clone, Debug, Default)]
pub struct Slots<D: Dim> {
    pub f: Vec<D::Vec>,
    pub t: Vec<(D::Spin, D::Spin)>,
    n_pairs: usize,
}

/// One pass's share of the slots (the pairs' or the walls'); `t` is empty for laws without torques.
pub struct SlotsMut<'a, D: Dim> {
    pub f: &'a mut [D::Vec],
    pub t: &'a mut [(D::Spin, D::Spin)],
}

impl<D: Dim> Slots<D> {
    /// One slot per candidate; torque slots only for laws with torques.
    pub fn fit(&mut self, n_pairs: usize, n_walls: usize, torques: bool) {
        let len = n_pairs + n_walls;
        self.f.resize(len, D::Vec::ZERO);
        if torques {
            self.t.resize(len, (D::Spin::ZERO, D::Spin::ZERO));
        } else {
            self.t.clear();
        }
        self.n_pairs = n_pairs;
    }
    pub fn pairs(&self) -> &[D::Vec] {
        &self.f[..self.n_pairs]
    }
    pub fn walls(&self) -> &[D::Vec] {
        &self.f[self.n_pairs..]
    }
    /// The pairs' slots and the walls' slots, to be filled by their passes.
    pub fn split_mut(&mut self) -> (SlotsMut<'_, D>, SlotsMut<'_, D>) {
        let (fp, fw) = self.f.split_at_mut(self.n_pairs);
        let (tp, tw) = if self.t.is_empty() { (&mut [][..], &mut [][..]) } else { self.t.split_at_mut(self.n_pairs) };
        (SlotsMut { f: fp, t: tp }, SlotsMut { f: fw, t: tw })
    }
}

const CHUNK: usize = 1024;
/// Wall candidates are a few per boundary particle: up to 4 chunks are one task, so that a box's
/// walls do not pay for a fork-join of their own each step.
const WALL_CHUNKS_PER_TASK: usize = 4;

/// The pair candidates of a neighbour list and their tangential springs (borrowed apart from the
/// wall candidates, so that the two passes can run side by side).
/// Made only by [`NeighbourList::candidates`] (fields private to the engine): `pair_forces`
/// indexes particles by these pairs unchecked, trusting that the rebuild made them.
pub struct PairCandidates<'a, D: Dim> {
    pub(super) pairs: &'a [(u32, u32)],
    pub(super) shear: &'a mut Vec<D::Vec>,
    /// Particle count the pair indices were built for.
    pub(super) n_particles: usize,
}

/// The wall candidates (particle, wall) and their tangential springs.
pub struct WallCandidates<'a, D: Dim> {
    pub(super) pairs: &'a [(u32, u32)],
    pub(super) shear: &'a mut Vec<D::Vec>,
}

impl<D: Dim> NeighbourList<D> {
    /// The pair and the wall candidates as two disjoint borrows.
    pub fn candidates(&mut self) -> (PairCandidates<'_, D>, WallCandidates<'_, D>) {
        (
            PairCandidates { pairs: &self.pairs, shear: &mut self.shear, n_particles: self.n_particles },
            WallCandidates { pairs: &self.wall_pairs, shear: &mut self.wall_shear },
        )
    }
}

/// Particle-particle forces for all candidate pairs.
pub fn pair_forces<D: Dim, L: ContactLaw<D>>(
    law: &L,
    p: &Particles<D>,
    nl: PairCandidates<'_, D>,
    model: &ContactModel,
    dt: f64,
    mut out: SlotsMut<'_, D>,
) -> OverlapPeak {
    let np = nl.pairs.len();
    // Both paths index particles by these pairs (the frictionless one unchecked, positions and
    // radii): the pairs are below n_particles (the rebuild's invariant), so one check here.
    assert!(nl.n_particles == p.len() && p.radius.len() == p.len(), "neighbour lists built for another particle count");
    assert!(out.f.len() == np && out.t.len() == if L::TANGENTIAL { np } else { 0 }, "pair slots of another length");
    let need_v = law.needs_velocity(model.viscous_ratio);
    if let (Some(rule), false) = (law.linear_normal_only(), need_v) {
        return frictionless_pair_forces(p, nl.pairs, &rule, out.f);
    }
    let pairs = nl.pairs;
    let compute = |k: usize, shear: &mut D::Vec, f: &mut D::Vec, t: &mut (D::Spin, D::Spin), peak: &mut OverlapPeak| {
        let (i, j) = (pairs[k].0 as usize, pairs[k].1 as usize);
        let (ri, rj) = (p.radius[i], p.radius[j]);
        let dx = p.pos[j] - p.pos[i];
        let d2 = dx.norm_sq();
        let reach = ri + rj;
        if d2 >= reach * reach {
            *f = D::Vec::ZERO;
            if L::TANGENTIAL {
                *t = (D::Spin::ZERO, D::Spin::ZERO);
                *shear = D::Vec::ZERO; // contact lost: the spring is released
            }
            return;
        }
        let d = d2.sqrt();
        let n = dx * (1.0 / d);
        let overlap = reach - d;
        let r_min = ri.min(rj);
        if overlap > peak.ratio * r_min {
            *peak = OverlapPeak { ratio: overlap / r_min, i, j };
        }
        let mu = if L::TANGENTIAL { model.friction.get(ContactType::of(p.kind[i], p.kind[j])) } else { 0.0 };
        let (ai, aj) = (ri - 0.5 * overlap, rj - 0.5 * overlap);
        let dv = if need_v {
            let vi = p.vel[i] + if L::TANGENTIAL { D::spin_cross(p.spin[i], n * ai) } else { D::Vec::ZERO };
            let vj = p.vel[j] - if L::TANGENTIAL { D::spin_cross(p.spin[j], n * aj) } else { D::Vec::ZERO };
            vj - vi
        } else {
            D::Vec::ZERO
        };
        // The reduced mass costs a division: only the dashpot needs it.
        let m_eff = if model.viscous_ratio > 0.0 { effective_mass(p.inv_mass[i], p.inv_mass[j]) } else { 0.0 };
        let c = PairInput { n, overlap, ri, rj, mu, dv, m_eff, beta: model.viscous_ratio };
        let o = law.force(&c, shear, dt);
        *f = o.force_on_i(n);
        if L::TANGENTIAL {
            let tq = D::torque(n, o.fs);
            *t = (tq * ai, tq * aj);
        }
    };
    if L::TANGENTIAL {
        nl.shear.resize(np, D::Vec::ZERO);
    }
    over_slots::<D, L>(&mut out, nl.shear, 1, compute)
}

/// The one parallel driver of both passes: `compute(k, shear, force, torques, peak)` for every
/// slot k, in fixed chunks (candidate order inside each), the peaks reduced deterministically.
/// A law without torques gets scratch shear and torque cells (its slots hold forces only).
/// `min_chunks`: chunks per task at the least (the walls' few candidates share a task).
fn over_slots<D: Dim, L: ContactLaw<D>>(
    out: &mut SlotsMut<'_, D>,
    shear: &mut [D::Vec],
    min_chunks: usize,
    compute: impl Fn(usize, &mut D::Vec, &mut D::Vec, &mut (D::Spin, D::Spin), &mut OverlapPeak) + Sync,
) -> OverlapPeak {
    let compute = &compute;
    if L::TANGENTIAL {
        out.f
            .par_chunks_mut(CHUNK)
            .zip(out.t.par_chunks_mut(CHUNK))
            .zip(shear.par_chunks_mut(CHUNK))
            .enumerate()
            .with_min_len(min_chunks)
            .map(|(c, ((fs, ts), shears))| slots_chunk_with_torques(compute, c * CHUNK, fs, ts, shears))
            .reduce(OverlapPeak::default, OverlapPeak::max)
    } else {
        out.f
            .par_chunks_mut(CHUNK)
            .enumerate()
            .with_min_len(min_chunks)
            .map(|(c, fs)| slots_chunk(compute, c * CHUNK, fs))
            .reduce(OverlapPeak::default, OverlapPeak::max)
    }
}

crate::engine::hot::hot_loop! {
    /// One chunk of slots from `first` on, for a law with torques and tangential springs.
    fn slots_chunk_with_torques<V, S, F>(compute: &F, first: usize, fs: &mut [V], ts: &mut [(S, S)], shears: &mut [V]) -> OverlapPeak
    where
        F: Fn(usize, &mut V, &mut V, &mut (S, S), &mut OverlapPeak),
    {
        let mut peak = OverlapPeak::default();
        for m in 0..fs.len() {
            compute(first + m, &mut shears[m], &mut fs[m], &mut ts[m], &mut peak);
        }
        peak
    }
}

crate::engine::hot::hot_loop! {
    /// One chunk of force-only slots from `first` on (scratch shear and torque cells).
    fn slots_chunk<V: Linear, S: Linear, F>(compute: &F, first: usize, fs: &mut [V]) -> OverlapPeak
    where
        F: Fn(usize, &mut V, &mut V, &mut (S, S), &mut OverlapPeak),
    {
        let mut peak = OverlapPeak::default();
        let (mut sh, mut t) = (V::ZERO, (S::ZERO, S::ZERO));
        for (m, f) in fs.iter_mut().enumerate() {
            compute(first + m, &mut sh, f, &mut t, &mut peak);
        }
        peak
    }
}

/// The frictionless linear stages' pair loop (normal spring, no dashpot: deposition and compression,
/// nearly every step of a preparation): [`crate::model::NormalOnly`]'s arithmetic written out, with
/// the stiffness rule decided once per pass instead of per pair and without bounds checks, so the
/// loop is short enough to keep in flight. Same operations in the same order as the generic path:
/// the same bits (tests/invariance.rs compares them).
/// Only `pair_forces` calls it, after asserting the lists were built for `p`.
fn frictionless_pair_forces<D: Dim>(p: &Particles<D>, pairs: &[(u32, u32)], rule: &StiffnessRule, out: &mut [D::Vec]) -> OverlapPeak {
    let normal = rule.pair_normal();
    let (pos, radius) = (&p.pos[..], &p.radius[..]);
    out.par_chunks_mut(CHUNK)
        .zip(pairs.par_chunks(CHUNK))
        .map(|(fs, ps)| frictionless_pairs::<D>(pos, radius, normal, ps, fs))
        .reduce(OverlapPeak::default, OverlapPeak::max)
}

/// The frictionless linear law on the pairs `ps` (slots `fs`), on this thread: the hand-vectorised
/// kernels where the CPU has AVX2 (the same bits as the generic chunk: engine::pair_avx2's test),
/// the generic chunk elsewhere. The pairs' indices must be below `pos.len()` and `radius.len()`
/// (lists built for these particles: asserted by `pair_forces`).
fn frictionless_pairs<D: Dim>(pos: &[D::Vec], radius: &[f64], normal: PairNormal, ps: &[(u32, u32)], fs: &mut [D::Vec]) -> OverlapPeak {
    #[cfg(target_arch = "x86_64")]
    if crate::engine::pair_avx2::available() {
        use crate::engine::pair_avx2::{frictionless_chunk_disks, frictionless_chunk_spheres};
        // SAFETY: AVX2 is there (checked above); the pair indices are below the particle count
        // (this function's contract).
        if let (Some(pos), Some(fs)) = (D::as_spheres(pos), D::as_spheres_mut(fs)) {
            return unsafe { frictionless_chunk_spheres(pos, radius, normal, ps, fs) };
        }
        if let (Some(pos), Some(fs)) = (D::as_disks(pos), D::as_disks_mut(fs)) {
            return unsafe { frictionless_chunk_disks(pos, radius, normal, ps, fs) };
        }
    }
    frictionless_chunk::<D>(pos, radius, normal, ps, fs)
}

/// The frictionless linear stages' wall loop, as [`frictionless_pair_forces`] is the pairs': the
/// generic path's arithmetic for [`crate::model::NormalOnly`] without its closure and law call,
/// the same operations in the same order (the same bits).
fn frictionless_wall_forces<D: Dim>(p: &Particles<D>, wp: &[(u32, u32)], walls: &[Wall<D>], rule: &StiffnessRule, out: &mut [D::Vec]) -> OverlapPeak {
    let (pos, radius) = (&p.pos[..], &p.radius[..]);
    out.par_chunks_mut(CHUNK)
        .zip(wp.par_chunks(CHUNK))
        .with_min_len(WALL_CHUNKS_PER_TASK)
        .map(|(fs, ps)| frictionless_wall_chunk::<D>(pos, radius, walls, rule, ps, fs))
        .reduce(OverlapPeak::default, OverlapPeak::max)
}

crate::engine::hot::hot_loop! {
    /// One chunk of [`frictionless_wall_forces`].
    fn frictionless_wall_chunk<D: Dim>(pos: &[D::Vec], radius: &[f64], walls: &[Wall<D>], rule: &StiffnessRule, ps: &[(u32, u32)], fs: &mut [D::Vec]) -> OverlapPeak {
        let mut peak = OverlapPeak::default();
        for (f, &(i, w)) in fs.iter_mut().zip(ps) {
            let (i, w) = (i as usize, w as usize);
            let r = radius[i];
            let Some((normal, overlap, _)) = walls[w].touch(pos[i], r) else {
                *f = D::Vec::ZERO;
                continue;
            };
            if overlap / r > peak.ratio {
                peak = OverlapPeak { ratio: overlap / r, i, j: w };
            }
            // NormalOnly against a wall: fn = max(kn overlap, 0) with the wall's stiffness; the
            // force on the particle is 0 - n fn, n from the particle into the wall.
            let n = -normal;
            let (kn, _) = rule.contact(r, WALL_RADIUS);
            let fn_mag = (kn * overlap).max(0.0);
            *f = D::Vec::ZERO - n * fn_mag;
        }
        peak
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

/// Particle-wall forces for all wall candidates; then each wall's total force and contact
/// stiffness, summed in candidate order (deterministic). `j` in the peak is the wall index.
pub fn wall_forces<D: Dim, L: ContactLaw<D>>(
    law: &L,
    p: &Particles<D>,
    nl: WallCandidates<'_, D>,
    walls: &mut [Wall<D>],
    model: &ContactModel,
    dt: f64,
    mut out: SlotsMut<'_, D>,
) -> OverlapPeak {
    let nw = nl.pairs.len();
    assert!(out.f.len() == nw && out.t.len() == if L::TANGENTIAL { nw } else { 0 }, "wall slots of another length");
    if L::TANGENTIAL {
        nl.shear.resize(nw, D::Vec::ZERO);
    }
    let need_v = law.needs_velocity(model.viscous_ratio);
    let mu = model.friction.get(ContactType::PW);
    let wp = nl.pairs;
    let walls_ro: &[Wall<D>] = walls;
    let compute = |k: usize, shear: &mut D::Vec, f: &mut D::Vec, t: &mut (D::Spin, D::Spin), peak: &mut OverlapPeak| {
        let (i, w) = (wp[k].0 as usize, wp[k].1 as usize);
        let wall = &walls_ro[w];
        let r = p.radius[i];
        let Some((normal, overlap, lever)) = wall.touch(p.pos[i], r) else {
            *f = D::Vec::ZERO;
            if L::TANGENTIAL {
                *t = (D::Spin::ZERO, D::Spin::ZERO);
                *shear = D::Vec::ZERO;
            }
            return;
        };
        if overlap / r > peak.ratio {
            *peak = OverlapPeak { ratio: overlap / r, i, j: w };
        }
        let n = -normal; // from the particle into the wall
        let a = lever; // lever arm to the contact point on the wall
        let dv = if need_v {
            let vi = p.vel[i] + if L::TANGENTIAL { D::spin_cross(p.spin[i], n * a) } else { D::Vec::ZERO };
            wall.velocity - vi
        } else {
            D::Vec::ZERO
        };
        let m_eff = if p.inv_mass[i] > 0.0 { 1.0 / p.inv_mass[i] } else { 0.0 };
        let c = PairInput { n, overlap, ri: r, rj: WALL_RADIUS, mu, dv, m_eff, beta: model.viscous_ratio };
        let o = law.force(&c, shear, dt);
        *f = o.force_on_i(n);
        if L::TANGENTIAL {
            *t = (D::torque(n, o.fs) * a, D::Spin::ZERO);
        }
    };
    let peak = match (law.linear_normal_only(), need_v) {
        (Some(rule), false) => frictionless_wall_forces(p, wp, walls_ro, &rule, out.f),
        _ => over_slots::<D, L>(&mut out, nl.shear, WALL_CHUNKS_PER_TASK, compute),
    };
    for w in walls.iter_mut() {
        w.force = D::Vec::ZERO;
        w.stiffness_sum = 0.0;
        w.contacts = 0;
    }
    let needs_overlap = model.law.stiffness_needs_overlap();
    for (k, &(i, w)) in wp.iter().enumerate() {
        let f = out.f[k];
        if f != D::Vec::ZERO {
            let wall = &mut walls[w as usize];
            wall.force -= f;
            // The servo's gain divides by the walls' tangent stiffness.
            let r = p.radius[i as usize];
            let overlap = if needs_overlap { wall.touch(p.pos[i as usize], r).map_or(0.0, |t| t.1) } else { 0.0 };
            wall.stiffness_sum += model.law.stiffness(r, WALL_RADIUS, overlap).0;
            wall.contacts += 1;
        }
    }
    peak
}
