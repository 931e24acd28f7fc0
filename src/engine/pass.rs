//! The step's one pass over the particles: for each particle, its contact forces from its own
//! neighbour row and wall candidates, then its law of motion, written into the next state.
//!
//! Fusing the force loop with the integration removes the per-pair force slots and the gather
//! that read them back (half of a step's time before); reading positions and velocities from
//! the current state while writing the next one lets every particle be advanced as soon as its
//! force is known, in any order, on any number of threads. Particles are split into fixed
//! chunks whatever the thread count; per-chunk maxima are merged order-independently, so a run
//! gives the same bits on 1, 2 or 16 threads.

use crate::dim::{Dim, Linear};
use crate::engine::batch::{normal_batch, LANES};
use crate::engine::forces::{pair_contact, wall_contact, OverlapPeak};
use crate::engine::integrate::{advance_one, MotionStats};
use crate::engine::neighbour::NeighbourList;
use crate::engine::state::Particles;
use crate::engine::walls::Wall;
use crate::model::{ContactLaw, ContactModel};
use rayon::prelude::*;

/// Particles per task: small enough to balance two threads on 10^3 particles, large enough that
/// a task's bookkeeping is noise.
const CHUNK: usize = 256;

/// The next state, written by the pass (swapped in by the caller).
#[derive(Clone, Debug, Default)]
pub struct NextState<D: Dim> {
    pub pos: Vec<D::Vec>,
    pub vel: Vec<D::Vec>,
    pub spin: Vec<D::Spin>,
}

/// Per-contact outputs kept for measurement: wall forces (the walls' totals and the servo read
/// them), which particles touched anything, and (on measuring passes) each pair's force
/// magnitude, in its smaller member's row.
#[derive(Clone, Debug, Default)]
pub struct ContactOutputs<D: Dim> {
    pub wall_force: Vec<D::Vec>,
    pub touching: Vec<bool>,
    pub pair_force_mag: Vec<f64>,
}

pub struct PassSettings<D: Dim> {
    pub gravity: D::Vec,
    pub alpha: f64,
    pub dt: f64,
    /// Move the particles (false: forces only, e.g. to measure a state read from a file).
    pub advance: bool,
    /// Record pair force magnitudes (for the unbalanced force ratio).
    pub record: bool,
    /// Let the frictionless, dashpot-free law run in lanes (`engine::batch`); false forces the
    /// scalar path (the two give the same bits: tests compare them).
    pub lanes: bool,
}

pub struct PassResult {
    pub motion: MotionStats,
    pub pair_peak: OverlapPeak,
    pub wall_peak: OverlapPeak,
}

/// The mutable slices one chunk of particles owns.
struct Chunk<'a, D: Dim> {
    first: usize,
    len: usize,
    next_pos: &'a mut [D::Vec],
    next_vel: &'a mut [D::Vec],
    next_spin: &'a mut [D::Spin],
    touching: &'a mut [bool],
    unbalanced: &'a mut [f64],
    shear: &'a mut [D::Vec],
    mags: &'a mut [f64],
    wall_force: &'a mut [D::Vec],
    wall_shear: &'a mut [D::Vec],
}

/// Split `v` into consecutive pieces of the given lengths (empty pieces for an empty `v`).
fn pieces<'a, T>(mut v: &'a mut [T], lens: impl Iterator<Item = usize>) -> Vec<&'a mut [T]> {
    let mut out = vec![];
    for l in lens {
        let l = l.min(v.len());
        let (a, b) = std::mem::take(&mut v).split_at_mut(l);
        out.push(a);
        v = b;
    }
    out
}

/// Run the pass with contact law `L`. `unbalanced`, when given (len n), receives each mobile
/// particle's |resultant| before damping.
#[allow(clippy::too_many_arguments)]
pub fn run<D: Dim, L: ContactLaw<D>>(
    law: &L,
    p: &Particles<D>,
    nl: &mut NeighbourList<D>,
    walls: &[Wall<D>],
    model: &ContactModel,
    set: &PassSettings<D>,
    next: &mut NextState<D>,
    out: &mut ContactOutputs<D>,
    unbalanced: Option<&mut Vec<f64>>,
) -> PassResult {
    let n = p.len();
    let rotations = L::TANGENTIAL;
    let need_v = law.needs_velocity(model.viscous_ratio);
    if set.advance {
        next.pos.resize(n, D::Vec::ZERO);
        next.vel.resize(n, D::Vec::ZERO);
        next.spin.resize(n, D::Spin::ZERO);
    }
    out.touching.resize(n, false);
    out.wall_force.resize(nl.wall_pairs.len(), D::Vec::ZERO);
    if set.record {
        out.pair_force_mag.resize(nl.nbr.len(), 0.0);
    }
    if L::TANGENTIAL {
        nl.shear.resize(nl.nbr.len(), D::Vec::ZERO);
        nl.wall_shear.resize(nl.wall_pairs.len(), D::Vec::ZERO);
    }
    let mut ub_store = Vec::new();
    let ub: &mut Vec<f64> = match unbalanced {
        Some(v) => {
            v.resize(n, 0.0);
            v
        }
        None => &mut ub_store,
    };

    // Chunk boundaries: particles [c*CHUNK, ...), their row entries and wall candidates.
    let n_chunks = n.div_ceil(CHUNK);
    let bound = |c: usize| (c * CHUNK).min(n);
    let NeighbourList { start, nbr, shear, wall_pairs, wall_shear, wall_start, ref_pos, .. } = nl;
    let (start, nbr, wall_pairs, wall_start, ref_pos) = (&*start, &*nbr, &*wall_pairs, &*wall_start, &*ref_pos);
    let part_lens = || (0..n_chunks).map(|c| bound(c + 1) - bound(c));
    let row_lens = || (0..n_chunks).map(|c| (start[bound(c + 1)] - start[bound(c)]) as usize);
    let wall_lens = || (0..n_chunks).map(|c| (wall_start[bound(c + 1)] - wall_start[bound(c)]) as usize);
    let mut np = pieces(&mut next.pos, part_lens()).into_iter();
    let mut nv = pieces(&mut next.vel, part_lens()).into_iter();
    let mut ns = pieces(&mut next.spin, part_lens()).into_iter();
    let mut to = pieces(&mut out.touching, part_lens()).into_iter();
    let mut u = pieces(ub, part_lens()).into_iter();
    let mut sh = pieces(shear, row_lens()).into_iter();
    let mut mg = pieces(&mut out.pair_force_mag, row_lens()).into_iter();
    let mut wf = pieces(&mut out.wall_force, wall_lens()).into_iter();
    let mut ws = pieces(wall_shear, wall_lens()).into_iter();
    let mut chunks: Vec<Chunk<'_, D>> = Vec::with_capacity(n_chunks);
    for c in 0..n_chunks {
        chunks.push(Chunk {
            first: bound(c),
            len: bound(c + 1) - bound(c),
            next_pos: np.next().unwrap_or_default(),
            next_vel: nv.next().unwrap_or_default(),
            next_spin: ns.next().unwrap_or_default(),
            touching: to.next().unwrap_or_default(),
            unbalanced: u.next().unwrap_or_default(),
            shear: sh.next().unwrap_or_default(),
            mags: mg.next().unwrap_or_default(),
            wall_force: wf.next().unwrap_or_default(),
            wall_shear: ws.next().unwrap_or_default(),
        });
    }

    let (mass, inv_mass, inv_inertia) = (&p.mass, &p.inv_mass, &p.inv_inertia);
    let lanes = set.lanes && !L::TANGENTIAL && model.viscous_ratio == 0.0;
    let process = |ch: Chunk<'_, D>| -> PassResult {
        let mut motion = MotionStats::default();
        let (mut pair_peak, mut wall_peak) = (OverlapPeak::default(), OverlapPeak::default());
        let e0 = start[ch.first] as usize;
        let k0 = wall_start[ch.first] as usize;
        let mut no_spring = D::Vec::ZERO;
        for m in 0..ch.len {
            let i = ch.first + m;
            let mut f = set.gravity * mass[i];
            let mut t = D::Spin::ZERO;
            let mut touching = false;
            // Non-touching candidates add exact zeros, as the force slots of the two-pass engine
            // did: the sum (and so every bit of the trajectory) is the same as before the fusion.
            if lanes {
                let (xi, ri) = (p.pos[i], p.radius[i]);
                let row = start[i] as usize..start[i + 1] as usize;
                let mut e = row.start;
                while e < row.end {
                    let len = (row.end - e).min(LANES);
                    let b = normal_batch::<D>(xi, ri, &model.stiffness, &nbr[e..e + len], &p.pos, &p.radius);
                    for l in 0..len {
                        let j = nbr[e + l] as usize;
                        let mut fi = D::Vec::ZERO;
                        for k in 0..D::D {
                            *fi.comp_mut(k) = b.f[k][l];
                        }
                        if b.touching[l] {
                            if b.overlap[l] > pair_peak.ratio * b.r_min[l] {
                                pair_peak = OverlapPeak::max(pair_peak, OverlapPeak { ratio: b.overlap[l] / b.r_min[l], i: i.min(j), j: i.max(j) });
                            }
                            touching |= fi != D::Vec::ZERO;
                        }
                        if set.record && j > i {
                            ch.mags[e + l - e0] = fi.norm();
                        }
                        f += fi;
                    }
                    e += len;
                }
            } else {
                for e in start[i] as usize..start[i + 1] as usize {
                    let j = nbr[e] as usize;
                    let spring = if L::TANGENTIAL { &mut ch.shear[e - e0] } else { &mut no_spring };
                    let (fi, ti) = match pair_contact(law, p, model, need_v, i, j, spring, set.dt) {
                        Some(c) => {
                            if c.beats(pair_peak.ratio) {
                                pair_peak = OverlapPeak::max(pair_peak, OverlapPeak { ratio: c.ratio(), i: i.min(j), j: i.max(j) });
                            }
                            touching |= c.force != D::Vec::ZERO;
                            (c.force, c.torque)
                        }
                        None => (D::Vec::ZERO, D::Spin::ZERO),
                    };
                    if set.record && j > i {
                        ch.mags[e - e0] = fi.norm();
                    }
                    f += fi;
                    if rotations {
                        t += ti;
                    }
                }
            }
            for k in wall_start[i] as usize..wall_start[i + 1] as usize {
                let w = wall_pairs[k].1 as usize;
                let spring = if L::TANGENTIAL { &mut ch.wall_shear[k - k0] } else { &mut no_spring };
                let (fw, tw) = match wall_contact(law, p, &walls[w], model, need_v, i, spring, set.dt) {
                    Some(c) => {
                        if c.beats(wall_peak.ratio) {
                            wall_peak = OverlapPeak::max(wall_peak, OverlapPeak { ratio: c.ratio(), i, j: w });
                        }
                        touching |= c.force != D::Vec::ZERO;
                        (c.force, c.torque)
                    }
                    None => (D::Vec::ZERO, D::Spin::ZERO),
                };
                ch.wall_force[k - k0] = fw;
                f += fw;
                if rotations {
                    t += tw;
                }
            }
            ch.touching[m] = touching;
            if !ch.unbalanced.is_empty() {
                ch.unbalanced[m] = if inv_mass[i] > 0.0 { f.norm() } else { 0.0 };
            }
            if set.advance {
                let (mut x, mut v, mut w) = (p.pos[i], p.vel[i], p.spin[i]);
                advance_one::<D>(&mut x, &mut v, &mut w, f, t, inv_mass[i], inv_inertia[i], set, rotations, ref_pos[i], i, &mut motion);
                ch.next_pos[m] = x;
                ch.next_vel[m] = v;
                ch.next_spin[m] = w;
            }
        }
        PassResult { motion, pair_peak, wall_peak }
    };
    let merge = |a: PassResult, b: PassResult| PassResult {
        motion: MotionStats::merge(a.motion, b.motion),
        pair_peak: OverlapPeak::max(a.pair_peak, b.pair_peak),
        wall_peak: OverlapPeak::max(a.wall_peak, b.wall_peak),
    };
    let empty = || PassResult { motion: MotionStats::default(), pair_peak: OverlapPeak::default(), wall_peak: OverlapPeak::default() };
    let r = chunks.into_par_iter().with_max_len(1).map(process).reduce(empty, merge);
    PassResult { motion: r.motion.finish(), ..r }
}
