//! Physical quantities with explicit units in scene files.
//!
//! A scene writes `kn = "1.5e7 N/m"` or `target_stress = "100 kPa"`; the text is kept for
//! round-tripping (so `bimix scene` prints what the user wrote) and the SI value is used by the
//! engine. A bare number is read as SI. Each field knows its dimension, so `"100 mm"` for a
//! stiffness is refused with a message naming the units it accepts.

use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;
use std::marker::PhantomData;

/// The physical dimension of a quantity, with its accepted units and their SI factors.
pub trait UnitKind: Copy + Default + fmt::Debug + PartialEq {
    const WHAT: &'static str;
    const SI: &'static str;
    const UNITS: &'static [(&'static str, f64)];
}

macro_rules! unit_kind {
    ($name:ident, $what:expr, $si:expr, [$(($u:expr, $f:expr)),* $(,)?]) => {
        #[derive(Clone, Copy, Debug, Default, PartialEq)]
        pub struct $name;
        impl UnitKind for $name {
            const WHAT: &'static str = $what;
            const SI: &'static str = $si;
            const UNITS: &'static [(&'static str, f64)] = &[$(($u, $f)),*];
        }
    };
}

unit_kind!(Length, "length", "m", [("m", 1.0), ("mm", 1e-3), ("cm", 1e-2), ("um", 1e-6)]);
unit_kind!(Stiffness, "stiffness", "N/m", [("N/m", 1.0), ("kN/m", 1e3), ("MN/m", 1e6), ("N/mm", 1e3)]);
unit_kind!(Pressure, "pressure", "Pa", [("Pa", 1.0), ("kPa", 1e3), ("MPa", 1e6), ("GPa", 1e9)]);
unit_kind!(Density, "density", "kg/m^3", [("kg/m^3", 1.0), ("kg/m3", 1.0), ("g/cm^3", 1e3), ("g/cm3", 1e3)]);
unit_kind!(Velocity, "velocity", "m/s", [("m/s", 1.0), ("mm/s", 1e-3)]);
unit_kind!(Acceleration, "acceleration", "m/s^2", [("m/s^2", 1.0), ("m/s2", 1.0)]);

/// A value of dimension `U`: SI value plus the text it was written as.
#[derive(Clone, Debug, PartialEq)]
pub struct Quantity<U: UnitKind> {
    si: f64,
    text: String,
    _u: PhantomData<U>,
}

impl<U: UnitKind> Quantity<U> {
    /// A quantity given in unit `unit` (must be one of `U::UNITS`).
    pub fn new(value: f64, unit: &str) -> Self {
        let f = U::UNITS
            .iter()
            .find(|(u, _)| *u == unit)
            .unwrap_or_else(|| panic!("unit {unit} is not a {} unit", U::WHAT))
            .1;
        Quantity { si: value * f, text: format!("{} {}", fmt_num(value), unit), _u: PhantomData }
    }
    pub fn si(v: f64) -> Self {
        Quantity { si: v, text: format!("{} {}", fmt_num(v), U::SI), _u: PhantomData }
    }
    pub fn value(&self) -> f64 {
        self.si
    }
    pub fn text(&self) -> &str {
        &self.text
    }
    pub fn parse(s: &str) -> Result<Self, String> {
        let t = s.trim();
        // "1e7" has an 'e' but no unit; a unit never starts with a bare 'e' here.
        let split = t.find(|c: char| c.is_ascii_alphabetic() && c != 'e' && c != 'E');
        let (num, unit) = match split {
            Some(k) => (t[..k].trim(), t[k..].trim()),
            None => (t, ""),
        };
        let v: f64 = num
            .parse()
            .map_err(|_| format!("`{s}` is not a number followed by a {} unit", U::WHAT))?;
        if !v.is_finite() {
            return Err(format!("`{s}` is not finite"));
        }
        let f = if unit.is_empty() {
            1.0
        } else {
            U::UNITS.iter().find(|(u, _)| *u == unit).map(|x| x.1).ok_or_else(|| {
                let names: Vec<&str> = U::UNITS.iter().map(|x| x.0).collect();
                format!("unit `{unit}` is not a {} unit (use one of {})", U::WHAT, names.join(", "))
            })?
        };
        Ok(Quantity { si: v * f, text: if unit.is_empty() { format!("{} {}", fmt_num(v), U::SI) } else { t.to_string() }, _u: PhantomData })
    }
}

fn fmt_num(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

impl<U: UnitKind> fmt::Display for Quantity<U> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.text)
    }
}

impl<U: UnitKind> Serialize for Quantity<U> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.text)
    }
}

impl<'de, U: UnitKind> Deserialize<'de> for Quantity<U> {
    fn deserialize<De: Deserializer<'de>>(d: De) -> Result<Self, De::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Raw {
            Num(f64),
            Text(String),
        }
        match Raw::deserialize(d)? {
            Raw::Num(v) => Ok(Quantity::si(v)),
            Raw::Text(s) => Quantity::parse(&s).map_err(serde::de::Error::custom),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_units_and_bare_numbers() {
        assert_eq!(Quantity::<Stiffness>::parse("1.5e7 N/m").unwrap().value(), 1.5e7);
        assert_eq!(Quantity::<Stiffness>::parse("1.5e7 kN/m").unwrap().value(), 1.5e10);
        assert_eq!(Quantity::<Pressure>::parse("100 kPa").unwrap().value(), 1e5);
        assert_eq!(Quantity::<Length>::parse("1e-3").unwrap().value(), 1e-3);
        assert!((Quantity::<Length>::parse("40mm").unwrap().value() - 0.04).abs() < 1e-15);
    }

    #[test]
    fn refuses_wrong_dimension_with_the_accepted_units() {
        let e = Quantity::<Stiffness>::parse("100 mm").unwrap_err();
        assert!(e.contains("not a stiffness unit") && e.contains("N/m"), "{e}");
        assert!(Quantity::<Length>::parse("abc").is_err());
    }
}
