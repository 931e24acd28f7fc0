//! The study's cases: the three, or any written as its label.


use crate::error::{BimixError, Result};
use crate::scene::{units::Quantity, Scene};

/// A case of the study: a label and its scene (seed 1; the study sets the seeds).
#[derive(Clone, Debug)]
pub struct Case {
    pub label: String,
    pub scene: Scene,
}

/// The three cases: 2D alpha 2 P 50 % in Table 6's reduced 40 mm box, 2D alpha 9.5 P 70 %
/// in its reduced 64 mm box, 3D alpha 1.4 P 50 % in Table 7's reduced 13 mm box.
pub fn standard_cases() -> Vec<Case> {
    use crate::analysis::tables::{geometry, Scale};
    use crate::quantity::Table;
    let case = |label: &str, table: Table, alpha: f64, p: f64| {
        let mut s = Scene::default_for(table.dim(), alpha, p);
        let (b, clearance) = geometry(table, alpha, Scale::Reduced);
        s.box_.width = Quantity::new(b, "mm");
        s.measure.clearance_large_diameters = clearance;
        Case { label: label.into(), scene: s }
    };
    vec![case("2d_a2_p50_b40", Table::Six, 2.0, 50.0), case("2d_a9.5_p70_b64", Table::Six, 9.5, 70.0), case("3d_a1.4_p50_b13", Table::Seven, 1.4, 50.0)]
}

/// Any other case, written as its label `{dim}d_a{alpha}_p{P}_b{box mm}`: the default scene of that
/// mixture in that box (e.g. the regression gate's `2d_a2_p30_b24`). None where the label is not
/// of that form; the scene's own refusal where it is but the scene does not validate (a box too
/// small for its measurement circle, say), so that the message names the field, not the form.
pub(super) fn parse_case(label: &str) -> Option<Result<Case>> {
    let parts: Vec<&str> = label.split('_').collect();
    let [d, a, p, b] = parts.as_slice() else { return None };
    let dim: u32 = d.strip_suffix('d')?.parse().ok().filter(|d| *d == 2 || *d == 3)?;
    let num = |t: &str, prefix: char| t.strip_prefix(prefix)?.parse::<f64>().ok().filter(|x| x.is_finite() && *x >= 0.0);
    let (alpha, p, b) = (num(a, 'a')?, num(p, 'p')?, num(b, 'b')?);
    if alpha < 1.0 || p > 100.0 || b <= 0.0 {
        return None;
    }
    let mut s = Scene::default_for(dim, alpha, p);
    s.box_.width = Quantity::new(b, "mm");
    if let Err(e) = s.validate() {
        return Some(Err(BimixError::invalid("--cases", label, &format!("the case's scene is refused: {e}"))));
    }
    Some(Ok(Case { label: label.into(), scene: s }))
}

/// Pick cases by label prefix (`2d_a2`, `3d`, ...); `all` or empty = every standard case.
pub fn select_cases(names: &[String]) -> Result<Vec<Case>> {
    let all = standard_cases();
    if names.is_empty() || names.iter().any(|n| n == "all") {
        return Ok(all);
    }
    let mut out = vec![];
    for n in names {
        let hit: Vec<Case> = all.iter().filter(|c| c.label.starts_with(n.as_str())).cloned().collect();
        if !hit.is_empty() {
            out.extend(hit);
        } else if let Some(c) = parse_case(n) {
            out.push(c?);
        } else {
            let labels: Vec<&str> = all.iter().map(|c| c.label.as_str()).collect();
            return Err(BimixError::invalid(
                "--cases",
                n,
                &format!("no case starts so and it is not of the form 2d_a2_p30_b24 (dim, alpha, P %, box mm); the standard cases are {}", labels.join(", ")),
            ));
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_case_label_parses_and_an_invalid_scene_is_refused_by_its_field() {
        let c = select_cases(&["2d_a9.5_p90_b100".into()]).unwrap();
        assert_eq!((c[0].scene.mixture.alpha, c[0].scene.mixture.p_percent, c[0].scene.box_.width.value()), (9.5, 90.0, 0.1));
        // The form is right, the box too small for Table 6's measurement circle at alpha 9.5.
        let e = select_cases(&["2d_a9.5_p90_b64".into()]).unwrap_err().to_string();
        assert!(e.contains("--cases") && e.contains("clearance_large_diameters"), "{e}");
        let e = select_cases(&["2d_alpha2".into()]).unwrap_err().to_string();
        assert!(e.contains("not of the form"), "{e}");
    }
}
