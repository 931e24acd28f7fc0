//! The method choices the chart compares: each a family, a label and one change to the default
//! scene, and the converged reference they are measured against.

use crate::scene::{units::Quantity, MassConvention, Scene};

/// One method choice: a family (what is varied), a label, and the change to the default scene.
pub struct Variant {
    pub family: &'static str,
    pub label: String,
    pub threads: usize,
    pub apply: Box<dyn Fn(&mut Scene) + Sync>,
}

fn variant(family: &'static str, label: impl Into<String>, apply: impl Fn(&mut Scene) + Sync + 'static) -> Variant {
    Variant { family, label: label.into(), threads: 1, apply: Box::new(apply) }
}

/// Step limits are safety bounds on simulated time, not method choices: a choice that shrinks the
/// timestep by `f` gets `f` times the steps (and `extra` for tighter tolerances).
fn more_steps(s: &mut Scene, f: f64) {
    let f = f.max(1.0);
    s.deposit.max_steps = (s.deposit.max_steps as f64 * f).ceil() as u64;
    s.compress.max_steps = (s.compress.max_steps as f64 * f).ceil() as u64;
}

/// Every stiffness x `f` (particles, walls, the 3D contact modulus), with sqrt(f) times the step budget.
pub fn scale_stiffness(s: &mut Scene, f: f64) {
    more_steps(s, f.sqrt());
    s.scale_stiffness(f);
}

/// The reference: small timestep, tight equilibrium.
pub fn reference(s: &mut Scene) {
    more_steps(s, 3.0 * s.integration.dt_fraction / 0.05);
    s.integration.dt_fraction = 0.05;
    s.integration.preparation_dt_fraction = 0.0;
    s.deposit.unbalanced_tolerance *= 0.1;
    s.compress.unbalanced_tolerance *= 0.1;
    s.compress.stress_tolerance *= 0.1;
}

/// The families of the grid (`--families` picks among these), in grid order.
pub fn families(base: &Scene) -> Vec<&'static str> {
    let mut out: Vec<&'static str> = vec![];
    for v in grid(base) {
        if v.family != "default" && !out.contains(&v.family) {
            out.push(v.family);
        }
    }
    out
}

/// Opt-in: the paper's Table 1 box (100 mm at alpha 2: 6x the disks, ~10 min per sheared seed here)
/// runs only when named in `families`; box readings belong to the deviations study.
pub const TABLE1_BOX: &str = "table 1 box";

/// The grid. `families` empty = all but the opt-in Table 1 box (only when the case has one).
pub fn variants(base: &Scene, families: &[String]) -> Vec<Variant> {
    let mut v = grid(base);
    if families.is_empty() {
        v.retain(|x| x.family != TABLE1_BOX);
    } else {
        v.retain(|x| x.family == "default" || families.iter().any(|f| f == x.family));
    }
    v
}

/// Every variant, the opt-in ones included.
fn grid(base: &Scene) -> Vec<Variant> {
    let mut v = vec![variant("default", "default", |_| {})];
    v.push(variant("protocol", "legacy protocol (bimix 0.1)", |s| {
        more_steps(s, 3.0);
        crate::studies::equivalence::legacy(s)
    }));
    for g in [1.0, 4.0, 64.0] {
        v.push(variant("gravity", format!("deposit gravity x{g}"), move |s| {
            more_steps(s, 1.0 + (s.deposit_gravity() / g).sqrt());
            s.deposit.gravity_factor = crate::scene::GravityFactor::Fixed(g)
        }));
    }
    for w in [0.0125, 0.2] {
        v.push(variant("wall speed", format!("servo wall speed {w} m/s"), move |s| {
            more_steps(s, s.compress.max_wall_speed.value() / w);
            s.compress.max_wall_speed = Quantity::new(w, "m/s")
        }));
    }
    // The default scales by 16: the family runs without it (x1, the paper's PFC default) and at x4.
    for d in [1.0, 4.0] {
        v.push(variant("density scale", format!("compress density x{d}"), move |s| {
            more_steps(s, (s.compress.density_scale / d).sqrt());
            s.compress.density_scale = d
        }));
    }
    for f in [0.1, 0.3, 0.8] {
        v.push(variant("timestep", format!("dt {f}"), move |s| {
            more_steps(s, s.integration.dt_fraction / f);
            s.integration.dt_fraction = f;
            // The whole run at this step, the preparation too.
            s.integration.preparation_dt_fraction = 0.0;
        }));
    }
    v.push(variant("tolerance", "tolerances x4", |s| {
        s.deposit.unbalanced_tolerance *= 4.0;
        s.compress.unbalanced_tolerance *= 4.0;
        s.compress.stress_tolerance *= 4.0;
    }));
    v.push(variant("tolerance", "tolerances x0.1", |s| {
        more_steps(s, 3.0);
        s.deposit.unbalanced_tolerance *= 0.1;
        s.compress.unbalanced_tolerance *= 0.1;
        s.compress.stress_tolerance *= 0.1;
    }));
    v.push(variant("stiffness", "kn x10", |s| scale_stiffness(s, 10.0)));
    v.push(variant("stiffness", "kn x100", |s| scale_stiffness(s, 100.0)));
    v.push(variant("stiffness", "kn x1000 (kN/m)", |s| scale_stiffness(s, 1000.0)));
    v.push(variant("damping", "local 0.5", |s| s.damping.local = 0.5));
    v.push(variant("damping", "local 0.9", |s| s.damping.local = 0.9));
    // With contact dashpots the wall force answers the wall's own speed (F = k d + c v), a loop
    // the PFC servo rule does not know: gain x 2 beta / dt_fraction ~ 1 at the default gain, and
    // the servo rings (the watch stops it). Both are on the chart: the default gain, and 0.2.
    v.push(variant("damping", "viscous 0.3 + local 0.1", |s| {
        s.damping.local = 0.1;
        s.damping.viscous_ratio = 0.3;
    }));
    v.push(variant("damping", "viscous 0.3 + local 0.1, servo gain 0.2", |s| {
        s.damping.local = 0.1;
        s.damping.viscous_ratio = 0.3;
        s.compress.servo_gain = 0.2;
    }));
    for k in [0.05, 0.3, 0.6] {
        v.push(variant("skin", format!("skin {k} d"), move |s| s.integration.skin_fraction = k));
    }
    let b = base.box_.width.value() * 1e3;
    for f in [0.83, 1.67] {
        let mm = (b * f).round();
        v.push(variant("box", format!("B {mm} mm"), move |s| s.box_.width = Quantity::new(mm, "mm")));
    }
    if base.dim == 2 {
        if let Some(mm) = crate::mixture::table1::box_mm(base.mixture.alpha) {
            if (mm - b).abs() > 0.5 {
                v.push(variant(TABLE1_BOX, format!("B {mm} mm (Table 1)"), move |s| s.box_.width = Quantity::new(mm, "mm")));
            }
        }
        v.push(variant("mass", "sphere-in-plane mass", |s| s.material.mass = MassConvention::Sphere));
    } else {
        v.push(variant("mass", "disk-like mass", |s| s.material.mass = MassConvention::Disk));
    }
    let mut two = variant("threads", "2 threads", |_| {});
    two.threads = 2;
    v.push(two);
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_variant_is_one_valid_change_of_the_default() {
        let base = Scene::for_case(None, &crate::scene::CaseOptions { dim: Some(2), alpha: Some(2.0), p_percent: Some(50.0), box_mm: Some(24.0), kn: None, seed: None }, "--").unwrap();
        let vs = variants(&base, &[]);
        assert!(vs.len() >= 20);
        let mut seen = std::collections::HashSet::new();
        for v in &vs {
            assert!(seen.insert(v.label.clone()), "duplicate label {}", v.label);
            let mut s = base.clone();
            (v.apply)(&mut s);
            if v.family != "default" && v.family != "threads" {
                assert_ne!(s.to_toml(), base.to_toml(), "{} changes nothing", v.label);
            }
            s.validate().unwrap_or_else(|e| panic!("{}: {e}", v.label));
        }
        let only: Vec<_> = variants(&base, &["skin".into()]).into_iter().map(|v| v.family).collect();
        assert_eq!(only, ["default", "skin", "skin", "skin"]);
    }
}
