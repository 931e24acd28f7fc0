//! The scene: every parameter of a run, with units, as one TOML document.
//!
//! `bimix scene` prints the defaults for a case; `bimix prepare --scene FILE` reads one back and
//! command-line flags override it. Validation names the field and the value it refuses.

mod case;
mod defaults;
mod docs;
mod estimate;
mod model;
pub mod patch;
mod spec;
pub mod units;
mod validate;

pub use case::CaseOptions;
pub(crate) use spec::one;
pub use spec::*;

pub use validate::MAX_PARTICLES;

use crate::error::{BimixError, Result};


impl Scene {
    pub fn from_toml(text: &str) -> Result<Scene> {
        let de = toml::Deserializer::parse(text).map_err(|e| BimixError::SceneParse(e.to_string()))?;
        let scene: Scene = serde_path_to_error::deserialize(de).map_err(|e| {
            let mut path = e.path().to_string();
            let inner = e.into_inner();
            let message = inner.message().to_string();
            // A key missing inside a section: name it in full (`shear.displacement_fraction`).
            if let Some(key) = message.strip_prefix("missing field `").and_then(|m| m.strip_suffix('`')) {
                path = if path == "." || path.is_empty() { key.to_string() } else { format!("{path}.{key}") };
                return BimixError::SceneParse(format!("field `{path}` is missing"));
            }
            let at = inner.span().map(|r| format!(" (byte {} of the file)", r.start)).unwrap_or_default();
            BimixError::SceneParse(format!("field `{path}`: {message}{at}"))
        })?;
        scene.validate()?;
        Ok(scene)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_field_bimix_scene_prints_has_its_documentation() {
        for (d, a) in [(2, 2.0), (3, 1.4)] {
            let text = Scene::default_for(d, a, 50.0).to_toml();
            let mut documented = false;
            for line in text.lines() {
                if line.starts_with('#') {
                    documented = true;
                } else if line.contains(" = ") {
                    assert!(documented, "{d}D: `{line}` is printed without its documentation");
                    documented = false;
                } else {
                    documented = false;
                }
            }
        }
    }

    #[test]
    fn default_scene_round_trips_through_toml() {
        for (d, a) in [(2, 2.0), (3, 1.4), (2, 9.5)] {
            let s = Scene::default_for(d, a, 50.0);
            s.validate().unwrap();
            let back = Scene::from_toml(&s.to_toml()).unwrap();
            assert_eq!(s, back);
        }
    }

    #[test]
    fn bad_values_name_the_field() {
        let mut s = Scene::default_for(2, 2.0, 50.0);
        s.mixture.p_percent = 120.0;
        let e = s.validate().unwrap_err().to_string();
        assert!(e.contains("mixture.p_percent") && e.contains("120"), "{e}");
        let t = Scene::default_for(2, 2.0, 50.0).to_toml().replace("kn = \"1.5e7 N/m\"", "kn = \"1.5e7 m\"");
        let e = Scene::from_toml(&t).unwrap_err().to_string();
        assert!(e.contains("material.kn") && e.contains("stiffness"), "{e}");
        let t = Scene::default_for(2, 2.0, 50.0).to_toml().replace("alpha = 2.0", "alpha = 0.5");
        let e = Scene::from_toml(&t).unwrap_err().to_string();
        assert!(e.contains("mixture.alpha") && e.contains("0.5"), "{e}");
    }

    #[test]
    fn auto_gravity_keeps_the_estimated_impact_overlap_at_its_target() {
        let g = |d: u32, a: f64| Scene::default_for(d, a, 50.0).deposit_gravity();
        // 2D at the N/m stiffness: heavy large disks on soft contacts fall at 1 g from alpha 5 on.
        assert!((g(2, 1.0) - 56.0).abs() < 2.0, "{}", g(2, 1.0));
        assert!((g(2, 2.0) - 14.1).abs() < 1.0, "{}", g(2, 2.0));
        assert!((g(2, 5.0) - 2.25).abs() < 0.2, "{}", g(2, 5.0));
        assert_eq!(g(2, 9.5), 1.0);
        // 3D (kn = 4 Ec R, light spheres): the cap.
        assert_eq!(g(3, 1.4), 64.0);
        assert!(g(3, 2.0) > 20.0 && g(3, 2.0) < 40.0, "{}", g(3, 2.0));
        // A stiffer material allows more: kn x 100 lifts the 2D alpha 9.5 factor to 100 / 6.3^2 x 25.
        let mut s = Scene::default_for(2, 9.5, 50.0);
        s.override_with(&CaseOptions { kn: Some(1.5e9), ..Default::default() });
        assert!((s.deposit_gravity() - 62.8).abs() < 2.0, "{}", s.deposit_gravity());
        // A fixed factor is taken as given.
        s.deposit.gravity_factor = GravityFactor::Fixed(3.0);
        assert_eq!(s.deposit_gravity(), 3.0);
        let back = Scene::from_toml(&s.to_toml()).unwrap();
        assert_eq!(back.deposit.gravity_factor, GravityFactor::Fixed(3.0));
        assert_eq!(Scene::from_toml(&Scene::default_for(2, 2.0, 50.0).to_toml()).unwrap().deposit.gravity_factor, GravityFactor::Auto);
    }

    #[test]
    fn the_settle_factor_reads_off_auto_or_a_number_and_refuses_what_is_neither() {
        let mut s = Scene::default_for(2, 9.5, 10.0);
        assert_eq!(s.deposit.settle_gravity_factor, GravityFactor::Auto, "auto by default");
        s.deposit.settle_gravity_factor = GravityFactor::Fixed(0.0);
        // A file written before the field existed: off.
        let old: String = s.to_toml().lines().filter(|l| !l.starts_with("settle_")).map(|l| format!("{l}\n")).collect();
        assert_eq!(Scene::from_toml(&old).unwrap().deposit.settle_gravity_factor, GravityFactor::Fixed(0.0));
        let auto = s.to_toml().replace("settle_gravity_factor = 0.0", "settle_gravity_factor = \"auto\"");
        let auto = Scene::from_toml(&auto).unwrap();
        assert_eq!(auto.deposit.settle_gravity_factor, GravityFactor::Auto);
        // Half of 100 kPa x 0.25 m over the weight of 40 kg (per unit thickness) at 9.81 m/s^2.
        assert!((auto.settle_gravity(40.0).unwrap() - 0.5 * 1e5 * 0.25 / (40.0 * 9.81)).abs() < 1e-9);
        // Capped at max_gravity_factor; off where not above the fall's factor (1 here).
        assert_eq!(auto.settle_gravity(1e-3), Some(64.0));
        assert_eq!(auto.settle_gravity(1e4), None);
        for bad in ["0.5", "-1", "\"fast\""] {
            let e = Scene::from_toml(&s.to_toml().replace("settle_gravity_factor = 0.0", &format!("settle_gravity_factor = {bad}"))).and_then(|s| s.validate().map(|_| s));
            let e = e.unwrap_err().to_string();
            assert!(e.contains("settle_gravity_factor"), "{bad}: {e}");
        }
    }

    #[test]
    fn kn_flag_switches_3d_rule_to_particle_stiffness() {
        let mut s = Scene::default_for(3, 1.4, 50.0);
        s.override_with(&CaseOptions { kn: Some(2e4), ..Default::default() });
        assert_eq!(s.material.stiffness_rule, StiffnessRuleSpec::Particle);
        assert_eq!(s.material.kn.value(), 2e4);
        assert_eq!(s.material.ks.value(), 2e4);
    }
}
