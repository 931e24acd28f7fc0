//! Scene patches: `field.path = value` assignments applied to a scene through its TOML form, so
//! that a study (or a user on the command line) can name any change by the dotted field the scene
//! file shows (`deposit.gravity_factor=16`, `compress.max_wall_speed="0.2 m/s"`).

use super::spec::Scene;
use crate::error::{BimixError, Result};

/// One assignment, as written: `path=value` (value in TOML syntax; a bare word is a string).
#[derive(Clone, Debug, PartialEq)]
pub struct Assignment {
    pub path: String,
    pub value: String,
}

impl Assignment {
    pub fn parse(text: &str) -> Result<Assignment> {
        let (path, value) = text.split_once('=').ok_or_else(|| {
            BimixError::invalid("patch", text, "write field.path=value, e.g. deposit.gravity_factor=16")
        })?;
        Ok(Assignment { path: path.trim().to_string(), value: value.trim().to_string() })
    }
}

/// Parse a comma-free list of assignments separated by `;` (commas occur inside values).
pub fn parse_list(text: &str) -> Result<Vec<Assignment>> {
    text.split(';').map(str::trim).filter(|t| !t.is_empty()).map(Assignment::parse).collect()
}

fn value_of(text: &str, old: &toml::Value) -> toml::Value {
    let parsed = toml::from_str::<toml::Table>(&format!("v = {text}")).ok().and_then(|mut t| t.remove("v"));
    match (parsed, old) {
        // An integer where the scene has a float is that float (gravity_factor=16).
        (Some(toml::Value::Integer(i)), toml::Value::Float(_)) => toml::Value::Float(i as f64),
        (Some(v), _) => v,
        (None, _) => toml::Value::String(text.trim_matches('"').to_string()),
    }
}

impl Scene {
    /// This scene with `assignments` applied, validated. An unknown field is refused by name.
    pub fn patched(&self, assignments: &[Assignment]) -> Result<Scene> {
        let mut table: toml::Table = toml::from_str(&self.to_toml()).expect("a scene's own TOML parses");
        for a in assignments {
            let mut parts: Vec<&str> = a.path.split('.').collect();
            let last = parts.pop().unwrap_or_default();
            let mut t = &mut table;
            for p in &parts {
                t = match t.get_mut(*p) {
                    Some(toml::Value::Table(inner)) => inner,
                    _ => return Err(BimixError::invalid(&a.path, &a.value, &format!("the scene has no section `{p}`"))),
                };
            }
            let old = t
                .get(last)
                .ok_or_else(|| BimixError::invalid(&a.path, &a.value, "the scene has no such field (see `bimix scene`)"))?
                .clone();
            if old.is_table() {
                return Err(BimixError::invalid(&a.path, &a.value, "is a section; name one of its fields"));
            }
            t.insert(last.to_string(), value_of(&a.value, &old));
        }
        let text = toml::to_string(&table).expect("a table serialises");
        Scene::from_toml(&text)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn patches_set_numbers_quantities_and_refuse_unknown_fields() {
        let s = Scene::default_for(2, 2.0, 50.0);
        let p = s
            .patched(&parse_list("deposit.gravity_factor=16; compress.max_wall_speed=\"0.2 m/s\"; seed=7").unwrap())
            .unwrap();
        assert_eq!(p.deposit_gravity(), 16.0);
        assert_eq!(p.compress.max_wall_speed.value(), 0.2);
        assert_eq!(p.seed, 7);
        let mut back = p.clone();
        back.deposit.gravity_factor = s.deposit.gravity_factor;
        back.compress.max_wall_speed = s.compress.max_wall_speed.clone();
        back.seed = s.seed;
        assert_eq!(back, s, "nothing else changed");
        let e = s.patched(&parse_list("deposit.gravity_factr=2").unwrap()).unwrap_err().to_string();
        assert!(e.contains("deposit.gravity_factr"), "{e}");
        let e = s.patched(&parse_list("deposit.gravity_factor=-1").unwrap()).unwrap_err().to_string();
        assert!(e.contains("deposit.gravity_factor") && e.contains("-1"), "{e}");
        assert!(Assignment::parse("no_equals_sign").is_err());
    }
}
