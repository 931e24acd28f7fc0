//! The paper's equations and tables (reference/paper/*.toml), for side-by-side comparison.
//!
//! Eqs. 1-2 (dPS = phi2 - phi1, dPL = phi3 - phi4) live with the shear analysis; Eqs. 3-6 here.
//! The superscripts of Eqs. 4-6 were lost in the text; they are restored from the values the
//! paper quotes, and the tests in this module check each against those values.

use crate::error::{BimixError, Result};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// Eq. 3 (Yu and Standish 1987): PLm = (1 - 1/alpha^2) / (1 + n0), a fraction.
pub fn eq3_plm(alpha: f64, n0: f64) -> f64 {
    (1.0 - 1.0 / (alpha * alpha)) / (1.0 + n0)
}

/// Eq. 4: PLm = 0.719 (1 - 1/alpha^2) (Eq. 3 with n0 = 0.39), a fraction.
pub fn eq4_plm(alpha: f64) -> f64 {
    0.719 * (1.0 - 1.0 / (alpha * alpha))
}

/// Eq. 5: PL = 0.70 - 0.292 / alpha^1.007, a fraction.
pub fn eq5_pl(alpha: f64) -> f64 {
    0.70 - 0.292 / alpha.powf(1.007)
}

/// Eq. 6: PS = 0.40 - 0.195 / alpha^1.242, a fraction.
pub fn eq6_ps(alpha: f64) -> f64 {
    0.40 - 0.195 / alpha.powf(1.242)
}

/// Where the reference tables live: `$BIMIX_REFERENCE`, else `reference/` next to the crate.
pub fn reference_dir() -> PathBuf {
    std::env::var_os("BIMIX_REFERENCE")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("reference"))
}

/// The paper's tables, compiled in, for a bimix installed without its source tree (pip).
const TABLES: [(&str, &str); 7] = [
    ("table1.toml", include_str!("../reference/paper/table1.toml")),
    ("table2.toml", include_str!("../reference/paper/table2.toml")),
    ("table3.toml", include_str!("../reference/paper/table3.toml")),
    ("table4.toml", include_str!("../reference/paper/table4.toml")),
    ("table5.toml", include_str!("../reference/paper/table5.toml")),
    ("table6.toml", include_str!("../reference/paper/table6.toml")),
    ("table7.toml", include_str!("../reference/paper/table7.toml")),
];

fn load<T: for<'de> Deserialize<'de>>(name: &str) -> Result<T> {
    let path = reference_dir().join("paper").join(name);
    let embedded = TABLES.iter().find(|(n, _)| *n == name).map(|(_, t)| t.to_string());
    let text = match (path.is_file(), embedded) {
        (false, Some(t)) if std::env::var_os("BIMIX_REFERENCE").is_none() => t,
        _ => std::fs::read_to_string(&path).map_err(|e| BimixError::io(&path, e))?,
    };
    toml::from_str(&text).map_err(|e| BimixError::Input { what: path.display().to_string(), detail: e.to_string() })
}

#[derive(Clone, Debug, Deserialize)]
pub struct Table6 {
    pub alpha: Vec<f64>,
    pub plm_zl2: Vec<f64>,
    pub plm_eq4: Vec<f64>,
    pub psm_zl1: Vec<f64>,
}

#[derive(Clone, Debug, Deserialize)]
pub struct Table7 {
    pub alpha: Vec<f64>,
    pub p_zl3: Vec<f64>,
    pub pl_eq5: Vec<f64>,
    pub p_zl15: Vec<f64>,
    pub ps_eq6: Vec<f64>,
}

#[derive(Clone, Debug, Deserialize)]
pub struct Table1Row {
    pub alpha: f64,
    pub box_mm: f64,
    pub b_over_dmax: f64,
    pub n_total: Vec<u32>,
}

#[derive(Clone, Debug, Deserialize)]
pub struct Table1 {
    pub row: Vec<Table1Row>,
    pub p_percent: Vec<f64>,
}

pub fn table1() -> Result<Table1> {
    load("table1.toml")
}
pub fn table6() -> Result<Table6> {
    load("table6.toml")
}
pub fn table7() -> Result<Table7> {
    load("table7.toml")
}

/// The paper's value of a Table 6-7 reading at `alpha` (% of P), the one lookup every table, study
/// and report uses: Table 6's PLm, PSm and Eq. 4 columns in 2D, Table 7's PL and PS columns in 3D,
/// Eqs. 5-6 for the fits. None where the paper gives none (an alpha it did not run, or a reading
/// of Tables 4-5, whose values are in their own files).
pub fn threshold(reading: crate::quantity::Reading, alpha: f64) -> Result<Option<f64>> {
    use crate::quantity::{Reading, Side};
    Ok(match reading {
        Reading::ZlCrossing { side, dim: 2 } => {
            let t = table6()?;
            lookup(&t.alpha, if side == Side::Large { &t.plm_zl2 } else { &t.psm_zl1 }, alpha)
        }
        Reading::ZlCrossing { side, .. } => {
            let t = table7()?;
            lookup(&t.alpha, if side == Side::Large { &t.p_zl3 } else { &t.p_zl15 }, alpha)
        }
        Reading::MinPorosity => {
            let t = table6()?;
            lookup(&t.alpha, &t.plm_eq4, alpha)
        }
        Reading::Fit(Side::Large) => Some(100.0 * eq5_pl(alpha)),
        Reading::Fit(Side::Small) => Some(100.0 * eq6_ps(alpha)),
        Reading::RangeMidpoint(_) | Reading::Range(_) | Reading::PhiMax { .. } => None,
    })
}

/// The paper's value in a table column for `alpha`, if tabulated.
pub fn lookup(alphas: &[f64], values: &[f64], alpha: f64) -> Option<f64> {
    alphas.iter().position(|&a| (a - alpha).abs() < 1e-9).map(|k| values[k])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mixture::table1 as t1;

    #[test]
    fn equations_reproduce_the_values_the_text_quotes() {
        // "PS = 20.5% and PL = 40.8% for alpha = 1.0"
        assert!((100.0 * eq6_ps(1.0) - 20.5).abs() < 0.05);
        assert!((100.0 * eq5_pl(1.0) - 40.8).abs() < 0.05);
        // Eq. 4's plateau "approximately 72%", and PLm = 0 at alpha = 1.
        assert!((100.0 * eq4_plm(1e6) - 71.9).abs() < 0.05);
        assert_eq!(eq4_plm(1.0), 0.0);
        assert!((eq3_plm(3.0, 0.39) - eq4_plm(3.0)).abs() < 1e-3);
    }

    #[test]
    fn table7_equation_columns_are_eqs_5_and_6_rounded() {
        let t = table7().unwrap();
        for (k, &a) in t.alpha.iter().enumerate() {
            assert_eq!((100.0 * eq5_pl(a)).round(), t.pl_eq5[k], "Eq. 5 at alpha {a}");
            assert_eq!((100.0 * eq6_ps(a)).round(), t.ps_eq6[k], "Eq. 6 at alpha {a}");
        }
    }

    #[test]
    fn table6_eq4_column_matches_eq4_except_two_recorded_misprints() {
        let t = table6().unwrap();
        let ours: Vec<f64> = t.alpha.iter().map(|&a| 100.0 * eq4_plm(a)).collect();
        // alpha = 1, 2: agree to rounding.
        assert!((ours[0] - t.plm_eq4[0]).abs() < 0.5 && (ours[1] - t.plm_eq4[1]).abs() < 0.5);
        // alpha = 5, 9.5: the table is 0.5 points below Eq. 4 (69.0 vs 68.5, 71.1 vs 70.6);
        // documented in reference/paper/table6.toml.
        assert!((ours[2] - 69.02).abs() < 0.01 && t.plm_eq4[2] == 68.5);
        assert!((ours[3] - 71.10).abs() < 0.01 && t.plm_eq4[3] == 70.6);
    }

    #[test]
    fn table1_reference_file_matches_the_compiled_table() {
        let t = table1().unwrap();
        assert_eq!(t.row.len(), t1::ALPHAS.len());
        for (k, row) in t.row.iter().enumerate() {
            assert_eq!(row.alpha, t1::ALPHAS[k]);
            assert_eq!(row.box_mm, t1::BOX_MM[k]);
            assert_eq!(row.n_total, t1::COUNTS[k].to_vec());
            // B/Dmax as printed = B / (1.125 alpha mm), truncated.
            assert_eq!((row.box_mm / (1.125 * row.alpha)).floor(), row.b_over_dmax);
        }
    }
}
