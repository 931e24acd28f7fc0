//! Law of motion: gather contact forces per particle (fixed CSR order), add gravity, apply PFC's
//! local non-viscous damping, and advance with central differences (leapfrog, PFC's scheme):
//! v(t + dt/2) = v(t - dt/2) + F_d(t) / m dt,  x(t + dt) = x(t) + v(t + dt/2) dt.
//!
//! The damping sign is taken on the velocity at time t, estimated as v(t - dt/2) + F/m dt/2 (as
//! YADE's NewtonIntegrator does): free fall then runs at exactly (1 - alpha) g from the first step,
//! and bimix and YADE follow the same trajectory from the same cloud (tests/crosscheck.rs).

use crate::dim::{Dim, Linear};
use crate::engine::fire::{FireMix, FireSums};
use crate::engine::forces::Slots;
use crate::engine::neighbour::{NeighbourList, SECOND};
use crate::engine::state::Particles;
use rayon::prelude::*;

/// Factor of a gather entry's slot, by its SECOND bit.
const SIGN: [f64; 2] = [1.0, -1.0];

/// What the integration pass saw, reduced deterministically (max is order-independent).
#[derive(Clone, Copy, Debug, Default)]
pub struct MotionStats {
    /// Largest displacement since the last neighbour rebuild.
    pub max_disp: f64,
    pub max_speed: f64,
    pub fastest: usize,
    /// First particle (lowest index) whose state became non-finite.
    pub non_finite: Option<usize>,
    /// FIRE's sums (zero without FIRE).
    pub fire: FireSums,
}

impl MotionStats {
    fn merge(a: Self, b: Self) -> Self {
        let (max_speed, fastest) = if b.max_speed > a.max_speed || (b.max_speed == a.max_speed && b.fastest < a.fastest) {
            (b.max_speed, b.fastest)
        } else {
            (a.max_speed, a.fastest)
        };
        MotionStats {
            max_disp: a.max_disp.max(b.max_disp),
            max_speed,
            fastest,
            non_finite: match (a.non_finite, b.non_finite) {
                (Some(x), Some(y)) => Some(x.min(y)),
                (x, y) => x.or(y),
            },
            fire: a.fire.add(b.fire),
        }
    }
}

/// PFC local damping: each component of the force is reduced by alpha |F| against the velocity.
#[inline]
pub fn local_damping<V: Linear>(f: V, v: V, alpha: f64) -> V {
    if alpha == 0.0 {
        return f;
    }
    // sign(v) as a select of +-1 (copysign) or 0, without branches: velocity signs flip
    // unpredictably in a settling packing. (A NaN velocity gives +-1, not 0: the guard stops
    // such a step anyway.)
    f.map2(v, |fk, vk| {
        let s = if vk == 0.0 { 0.0 } else { 1.0f64.copysign(vk) };
        fk - alpha * fk.abs() * s
    })
}

pub struct Step<'a, D: Dim> {
    pub nl: &'a NeighbourList<D>,
    pub slots: &'a Slots<D>,
    pub gravity: D::Vec,
    pub alpha: f64,
    pub dt: f64,
    /// Integrate rotations (only when the law produces torques).
    pub rotations: bool,
    /// FIRE's mixing in place of local damping ([`crate::engine::fire`]; frictionless stages).
    pub fire: Option<FireMix>,
}

/// One leapfrog step for every particle. When `unbalanced` is given, it receives |F| (undamped
/// resultant incl. gravity) per particle for the equilibrium criterion.
pub fn advance<D: Dim>(p: &mut Particles<D>, s: &Step<'_, D>, unbalanced: Option<&mut Vec<f64>>) -> MotionStats {
    let n = p.len();
    assert_eq!(s.nl.n_particles, n, "neighbour lists built for another particle count");
    // The gather list indexes these slots unchecked: they must be this list's.
    let slots = s.nl.pairs.len() + s.nl.wall_pairs.len();
    assert!(s.slots.f.len() == slots && s.slots.pairs().len() == s.nl.pairs.len(), "force slots of another list");
    if s.rotations {
        assert!(s.slots.t.len() == slots, "torque slots of another list");
    }
    if s.fire.is_some() {
        assert!(!s.rotations, "FIRE relaxes frictionless stages only (no spins)");
        return match unbalanced {
            Some(ub) => {
                ub.resize(n, 0.0);
                advance_in::<D, false, true, true>(p, s, ub)
            }
            None => advance_in::<D, false, false, true>(p, s, &mut []),
        };
    }
    match (unbalanced, s.rotations) {
        (Some(ub), false) => {
            ub.resize(n, 0.0);
            advance_in::<D, false, true, false>(p, s, ub)
        }
        (Some(ub), true) => {
            ub.resize(n, 0.0);
            advance_in::<D, true, true, false>(p, s, ub)
        }
        (None, false) => advance_in::<D, false, false, false>(p, s, &mut []),
        (None, true) => advance_in::<D, true, false, false>(p, s, &mut []),
    }
}

/// What every chunk of the law-of-motion pass reads (the per-particle arrays it does not write).
struct MotionInputs<'a, D: Dim> {
    nl: &'a NeighbourList<D>,
    mass: &'a [f64],
    inv_mass: &'a [f64],
    inv_inertia: &'a [f64],
    slot_f: &'a [D::Vec],
    slot_t: &'a [(D::Spin, D::Spin)],
    gravity: D::Vec,
    alpha: f64,
    dt: f64,
    fire: FireMix,
}

/// The chunks' stats in one: FIRE's sums added in chunk order (the same bits on any thread
/// count); without FIRE the maxima need no order.
fn reduce_stats<I: IndexedParallelIterator<Item = MotionStats>>(chunks: I, ordered: bool) -> MotionStats {
    if ordered {
        chunks.collect::<Vec<_>>().into_iter().fold(MotionStats::default(), MotionStats::merge)
    } else {
        chunks.reduce(MotionStats::default, MotionStats::merge)
    }
}

/// The pass for one combination of rotations (ROT), unbalanced-force output (UB) and FIRE, so
/// that no test is made per particle.
fn advance_in<D: Dim, const ROT: bool, const UB: bool, const FIRE: bool>(p: &mut Particles<D>, s: &Step<'_, D>, ub: &mut [f64]) -> MotionStats {
    let Particles { pos, vel, spin, mass, inv_mass, inv_inertia, .. } = p;
    let inputs = MotionInputs {
        nl: s.nl,
        mass,
        inv_mass,
        inv_inertia,
        slot_f: &s.slots.f,
        slot_t: &s.slots.t,
        gravity: s.gravity,
        alpha: s.alpha,
        dt: s.dt,
        fire: s.fire.unwrap_or(FireMix { freeze: false, keep: 1.0, steer: 0.0, damped: false }),
    };
    let inputs = &inputs;
    let stats = if UB {
        let chunks = pos
            .par_chunks_mut(CH)
            .zip(vel.par_chunks_mut(CH))
            .zip(spin.par_chunks_mut(CH))
            .zip(ub.par_chunks_mut(CH))
            .enumerate()
            .map(|(c, (((xs, vs), ws), us))| advance_chunk::<D, ROT, UB, FIRE>(inputs, c, xs, vs, ws, us));
        reduce_stats(chunks, FIRE)
    } else {
        let chunks = pos
            .par_chunks_mut(CH)
            .zip(vel.par_chunks_mut(CH))
            .zip(spin.par_chunks_mut(CH))
            .enumerate()
            .map(|(c, ((xs, vs), ws))| advance_chunk::<D, ROT, UB, FIRE>(inputs, c, xs, vs, ws, &mut []));
        reduce_stats(chunks, FIRE)
    };
    MotionStats { max_disp: stats.max_disp.sqrt(), max_speed: stats.max_speed.sqrt(), ..stats }
}

/// Particles per chunk of the law-of-motion pass.
const CH: usize = 512;

crate::engine::hot::hot_loop! {
    /// Chunk `c` of the law-of-motion pass (particles c x CH ..): gather, damp, advance.
    fn advance_chunk<D: Dim, const ROT: bool, const UB: bool, const FIRE: bool>(
        inputs: &MotionInputs<'_, D>,
        c: usize,
        xs: &mut [D::Vec],
        vs: &mut [D::Vec],
        ws: &mut [D::Spin],
        us: &mut [f64],
    ) -> MotionStats {
        let MotionInputs { nl, mass, inv_mass, inv_inertia, slot_f: sf, slot_t: st, gravity, alpha, dt, fire } = *inputs;
        let mut sums = FireSums::default();
        // The chunk's slices of every per-particle array, all of its length: indexing them by m
        // needs no bounds check.
        let (base, len) = (c * CH, xs.len());
        let range = base..base + len;
        let (masses, ims, iis, refs) = (&mass[range.clone()], &inv_mass[range.clone()], &inv_inertia[range.clone()], &nl.ref_pos[range]);
        let starts = &nl.gather_start[base..=base + len];
        let (vs, ws, us) = (&mut vs[..len], &mut ws[..if ROT { len } else { 0 }], &mut us[..if UB { len } else { 0 }]);
        for m in 0..len {
            // Gather in the list's order: pairs (a, i), a < i, where i receives -F, then i's own
            // pairs, then its walls. Adding F x (-1) is subtracting F, bit for bit, without a branch.
            let mut f = gravity * masses[m];
            let mut t = D::Spin::ZERO;
            // SAFETY: the rebuild makes the gather ranges lie inside `gather` and its entries
            // index pairs.len() + wall_pairs.len() slots, which is the slots' length (asserted in
            // `advance`).
            let entries = unsafe { nl.gather.get_unchecked(starts[m] as usize..starts[m + 1] as usize) };
            for &e in entries {
                let second = e >> 31;
                let k = (e & !SECOND) as usize;
                f += unsafe { *sf.get_unchecked(k) } * SIGN[second as usize];
                if ROT {
                    let tk = unsafe { st.get_unchecked(k) };
                    t += if second != 0 { tk.1 } else { tk.0 };
                }
            }
            let im = ims[m];
            if UB {
                us[m] = if im > 0.0 { f.norm() } else { 0.0 };
            }
            let (x, v) = (&mut xs[m], &mut vs[m]);
            if FIRE && im > 0.0 {
                // FIRE: undamped, steered towards the force, from rest after a negative power.
                let v0 = if fire.freeze { D::Vec::ZERO } else { *v };
                // With `fire.damped`, local damping on the update as without FIRE.
                let fd = if fire.damped { local_damping(f, v0 + f * (0.5 * im * dt), alpha) } else { f };
                let vn = (v0 + fd * (im * dt)) * fire.keep + f * (fire.steer * im);
                *v = vn;
                *x += vn * dt;
                sums.power += D::dot(f, vn);
                sums.vv += masses[m] * vn.norm_sq();
                sums.ff += f.norm_sq() * im;
            } else if im > 0.0 {
                let v_now = *v + f * (0.5 * im * dt);
                *v += local_damping(f, v_now, alpha) * (im * dt);
                *x += *v * dt;
            }
            if ROT && iis[m] > 0.0 {
                let w = &mut ws[m];
                let w_now = *w + t * (0.5 * iis[m] * dt);
                *w += local_damping(t, w_now, alpha) * (iis[m] * dt);
            }
        }
        MotionStats { fire: sums, ..motion_stats::<D>(base, xs, vs, refs) }
    }
}

/// Lanes of [`motion_stats`]' maxima.
const STAT_LANES: usize = 4;

/// The law-of-motion chunk's reductions, in a pass of their own over the chunk just advanced (its
/// state is in L1): apart from the gather's dependency chains, four lanes of independent maxima.
/// The same values as one running max (a max does not depend on the order; the fastest particle
/// is the first one at the largest speed, as [`MotionStats::merge`] breaks ties).
#[inline(always)]
fn motion_stats<D: Dim>(base: usize, xs: &[D::Vec], vs: &[D::Vec], refs: &[D::Vec]) -> MotionStats {
    let len = xs.len();
    let (xs, vs, refs) = (&xs[..len], &vs[..len], &refs[..len]);
    let (mut max_disp, mut max_speed, mut fastest, mut sum) = ([0.0f64; STAT_LANES], [0.0f64; STAT_LANES], [0usize; STAT_LANES], [0.0f64; STAT_LANES]);
    // Particle m goes to lane m % STAT_LANES: whole blocks first, then the rest.
    let mut lane = |m: usize, l: usize| {
        let disp = (xs[m] - refs[m]).norm_sq();
        let speed = vs[m].norm_sq();
        // A non-finite coordinate or velocity makes one of the two squares, and so the sum of
        // the lane, non-finite (the terms are never negative).
        sum[l] += disp + speed;
        max_disp[l] = max_disp[l].max(disp);
        if speed > max_speed[l] {
            max_speed[l] = speed;
            fastest[l] = base + m;
        }
    };
    let blocks = len / STAT_LANES * STAT_LANES;
    for b in (0..blocks).step_by(STAT_LANES) {
        for l in 0..STAT_LANES {
            lane(b + l, l);
        }
    }
    for m in blocks..len {
        lane(m, m - blocks);
    }
    let mut stats = MotionStats::default();
    for l in 0..STAT_LANES {
        let lane = MotionStats { max_disp: max_disp[l], max_speed: max_speed[l], fastest: fastest[l], non_finite: None, fire: FireSums::default() };
        stats = MotionStats::merge(stats, lane);
    }
    if !sum.iter().all(|s| s.is_finite()) {
        // Rare (a blow-up, which the guard stops): find the first such particle.
        stats.non_finite = (0..len).find(|&m| !((xs[m] - refs[m]).norm_sq() + vs[m].norm_sq()).is_finite()).map(|m| base + m);
    }
    stats
}

/// Sum in fixed-size chunks added in order: the same bits for any thread count.
pub fn ordered_sum(v: &[f64]) -> f64 {
    const CH: usize = 4096;
    let parts: Vec<f64> = v.par_chunks(CH).map(|c| c.iter().sum::<f64>()).collect();
    parts.iter().sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn local_damping_opposes_velocity_per_component() {
        let f = glam::DVec2::new(10.0, -10.0);
        let v = glam::DVec2::new(1.0, 1.0);
        let d = local_damping(f, v, 0.7);
        assert!((d.x - 3.0).abs() < 1e-12 && (d.y + 17.0).abs() < 1e-12, "{d}");
        assert_eq!(local_damping(f, glam::DVec2::ZERO, 0.7), f);
    }
}
