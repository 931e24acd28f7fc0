//! One case from CLI flags or Python keywords on top of a scene file or the defaults.

use super::spec::{Scene, StiffnessRuleSpec};
use super::validate::bad;
use super::units::Quantity;
use crate::error::{BimixError, Result};

impl Scene {
    /// Apply a case's options on top of this scene (`dim` is the scene's own: [`Scene::for_case`]
    /// checks it). `kn` replaces the stiffness rule by a particle stiffness (ks follows it unless
    /// the scene set a different ks).
    pub fn override_with(&mut self, o: &CaseOptions) {
        if let Some(a) = o.alpha {
            self.mixture.alpha = a;
        }
        if let Some(p) = o.p_percent {
            self.mixture.p_percent = p;
        }
        if let Some(b) = o.box_mm {
            self.box_.width = Quantity::new(b, "mm");
        }
        if let Some(k) = o.kn {
            let ks_followed = self.material.ks == self.material.kn;
            self.material.kn = Quantity::new(k, "N/m");
            if ks_followed || self.material.stiffness_rule == StiffnessRuleSpec::ContactModulus {
                self.material.ks = Quantity::new(k, "N/m");
            }
            self.material.stiffness_rule = StiffnessRuleSpec::Particle;
        }
        if let Some(s) = o.seed {
            self.seed = s;
        }
    }
}

/// One case as the CLI flags, the Python keywords, the cross-check or the gate give it: a scene
/// from a file (`base`) with some of these replaced, or, without a file, the defaults of (dim,
/// alpha, P). The one set of case options: a new option is a field here, read in
/// [`Scene::override_with`].
#[derive(Clone, Debug, Default)]
pub struct CaseOptions {
    pub dim: Option<u32>,
    pub alpha: Option<f64>,
    pub p_percent: Option<f64>,
    pub box_mm: Option<f64>,
    pub kn: Option<f64>,
    pub seed: Option<u64>,
}

impl Scene {
    /// The scene of a case, validated. `prefix` is how the caller spells option names in errors
    /// ("--" for the CLI's `--alpha`, "" for Python's `alpha=`).
    pub fn for_case(base: Option<Scene>, c: &CaseOptions, prefix: &str) -> Result<Scene> {
        Self::for_case_with(base, c, prefix, &[])
    }

    /// [`Scene::for_case`] with `patch` (`--set field=value`) applied before anything is
    /// validated: a change the defaults need (a clearance for a small box) is not refused for
    /// the default it replaces.
    pub fn for_case_with(base: Option<Scene>, c: &CaseOptions, prefix: &str, patch: &[super::patch::Assignment]) -> Result<Scene> {
        let name = |f: &str| format!("{prefix}{f}");
        let mut s = match base {
            Some(s) => {
                if let Some(d) = c.dim {
                    if d != s.dim {
                        return Err(bad(&name("dim"), d, &format!("the scene file says dim = {}", s.dim)));
                    }
                }
                s
            }
            None => {
                let dim = c.dim.ok_or_else(|| bad(&name("dim"), "(missing)", "give dim 2 or 3, or a scene"))?;
                if dim != 2 && dim != 3 {
                    return Err(bad(&name("dim"), dim, "must be 2 or 3"));
                }
                let alpha = c.alpha.ok_or_else(|| bad(&name("alpha"), "(missing)", "give the size ratio DL/DS"))?;
                let p = c.p_percent.ok_or_else(|| bad(&name("p"), "(missing)", "give P, the large content by mass in percent"))?;
                if !(alpha.is_finite() && alpha >= 1.0) {
                    return Err(bad(&name("alpha"), alpha, "the size ratio DL/DS must be >= 1"));
                }
                Scene::default_for(dim, alpha, p)
            }
        };
        s.override_with(c);
        if !patch.is_empty() {
            s = s.patched(patch)?;
        }
        s.validate().map_err(|e| match e {
            // A field the caller set by an option: name the option as they wrote it.
            BimixError::Invalid { field, value, why } => {
                let given = [
                    ("mixture.alpha", "alpha", c.alpha.is_some()),
                    ("mixture.p_percent", "p", c.p_percent.is_some()),
                    ("box.width", "box-mm", c.box_mm.is_some()),
                    ("material.kn", "kn", c.kn.is_some()),
                ];
                let option = if prefix.is_empty() { |o: &str| o.replace('-', "_") } else { |o: &str| o.to_string() };
                match given.iter().find(|(f, _, set)| *set && *f == field) {
                    Some((f, o, _)) => BimixError::Invalid { field: format!("{prefix}{} ({f})", option(o)), value, why },
                    None => BimixError::Invalid { field, value, why },
                }
            }
            e => e,
        })?;
        Ok(s)
    }
}

impl Scene {
    /// Every stiffness (particle and wall, normal and tangential, and the 3D contact modulus)
    /// times `f`: the stiffness axis of the studies (Table 3 read as N/m is 1, as kN/m 1000).
    pub fn scale_stiffness(&mut self, f: f64) {
        let m = &mut self.material;
        for q in [&mut m.kn, &mut m.ks, &mut m.wall_kn, &mut m.wall_ks] {
            *q = Quantity::new(q.value() * f, "N/m");
        }
        m.contact_modulus = Quantity::new(m.contact_modulus.value() * f, "Pa");
    }
}

