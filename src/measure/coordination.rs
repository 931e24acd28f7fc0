//! Coordination numbers of a binary mixture, with and without rattlers.
//!
//! Contacts are particle pairs with overlap > 0. ZL = 2 C_LL / N_L (the paper's partial
//! coordination number), ZS = 2 C_SS / N_S, Z = 2 C / N, and the mixed counts C_LS / N_L
//! (small neighbours per large particle) and C_LS / N_S.
//!
//! Rattler rule: a particle with fewer than `min_contacts` contacts (particle or wall; default
//! d + 1, the minimum for a frictionless particle to be held in equilibrium) carries no load; it
//! is removed and its contacts with it, and the test repeats until no particle is removed. The
//! `_nr` numbers count only contacts between remaining particles, over remaining particles.

use crate::engine::ContactRecord;
use crate::model::{ContactType, Kind};
use serde::Serialize;

#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Coordination {
    pub c_ll: usize,
    pub c_ls: usize,
    pub c_ss: usize,
    pub c_pw: usize,
    pub z: f64,
    pub zl: f64,
    pub zs: f64,
    /// Small neighbours per large particle, C_LS / N_L.
    pub z_ls: f64,
    /// Large neighbours per small particle, C_LS / N_S.
    pub z_sl: f64,
    pub rattlers: usize,
    pub rattlers_large: usize,
    pub z_nr: f64,
    pub zl_nr: f64,
    pub zs_nr: f64,
}

fn ratio(c: usize, n: usize, twice: bool) -> f64 {
    if n == 0 {
        return 0.0;
    }
    (if twice { 2 * c } else { c }) as f64 / n as f64
}

pub fn coordination(kinds: &[Kind], contacts: &[ContactRecord], min_contacts: u32) -> Coordination {
    let n = kinds.len();
    let n_l = kinds.iter().filter(|&&k| k == Kind::Large).count();
    let n_s = n - n_l;
    let pp: Vec<&ContactRecord> = contacts.iter().filter(|c| c.kind != ContactType::PW && c.overlap > 0.0).collect();
    let count = |t: ContactType| pp.iter().filter(|c| c.kind == t).count();
    let (c_ll, c_ls, c_ss) = (count(ContactType::LL), count(ContactType::LS), count(ContactType::SS));
    let c_pw = contacts.iter().filter(|c| c.kind == ContactType::PW && c.overlap > 0.0).count();

    // Recursive rattler removal.
    let mut deg = vec![0u32; n];
    for c in contacts.iter().filter(|c| c.overlap > 0.0) {
        deg[c.i] += 1;
        if c.kind != ContactType::PW {
            deg[c.j] += 1;
        }
    }
    let mut alive = vec![true; n];
    loop {
        let mut changed = false;
        for i in 0..n {
            if alive[i] && deg[i] < min_contacts {
                alive[i] = false;
                changed = true;
            }
        }
        if !changed {
            break;
        }
        deg.iter_mut().for_each(|d| *d = 0);
        for c in contacts.iter().filter(|c| c.overlap > 0.0) {
            if c.kind == ContactType::PW {
                if alive[c.i] {
                    deg[c.i] += 1;
                }
            } else if alive[c.i] && alive[c.j] {
                deg[c.i] += 1;
                deg[c.j] += 1;
            }
        }
    }
    let kept: Vec<&&ContactRecord> = pp.iter().filter(|c| alive[c.i] && alive[c.j]).collect();
    let n_nr = alive.iter().filter(|&&a| a).count();
    let nl_nr = (0..n).filter(|&i| alive[i] && kinds[i] == Kind::Large).count();
    let ns_nr = n_nr - nl_nr;
    let kc = |t: ContactType| kept.iter().filter(|c| c.kind == t).count();
    Coordination {
        c_ll,
        c_ls,
        c_ss,
        c_pw,
        z: ratio(pp.len(), n, true),
        zl: ratio(c_ll, n_l, true),
        zs: ratio(c_ss, n_s, true),
        z_ls: ratio(c_ls, n_l, false),
        z_sl: ratio(c_ls, n_s, false),
        rattlers: n - n_nr,
        rattlers_large: n_l - nl_nr,
        z_nr: ratio(kept.len(), n_nr, true),
        zl_nr: ratio(kc(ContactType::LL), nl_nr, true),
        zs_nr: ratio(kc(ContactType::SS), ns_nr, true),
    }
}
