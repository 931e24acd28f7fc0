//! The TOML printer that puts each field's documentation above it (`bimix scene`). The text is the
//! field's own doc comment in `spec.rs`, read through `DocumentedFields`: one place, no copy to drift.

use super::spec::*;
use documented::DocumentedFields;

/// The doc comment of `key` in `section` ("" for the top level), as TOML comment lines.
fn field_doc(section: &str, key: &str) -> Option<&'static str> {
    let doc = match section {
        "" => Scene::get_field_docs(if key == "box" { "box_" } else { key }),
        "mixture" => MixtureSpec::get_field_docs(key),
        "box" => BoxSpec::get_field_docs(key),
        "material" => MaterialSpec::get_field_docs(key),
        "friction" => FrictionSpec::get_field_docs(key),
        "damping" => DampingSpec::get_field_docs(key),
        "integration" => IntegrationSpec::get_field_docs(key),
        "deposit" => DepositSpec::get_field_docs(key),
        "compress" => CompressSpec::get_field_docs(key),
        "measure" => MeasureSpec::get_field_docs(key),
        "shear" => ShearSpec::get_field_docs(key),
        "guard" => GuardSpec::get_field_docs(key),
        _ => return None,
    };
    doc.ok()
}

/// Doc text as comment lines, rustdoc's link brackets dropped.
fn comment(doc: &str) -> String {
    doc.lines().map(|l| format!("# {}\n", l.trim().replace("[`", "`").replace("`]", "`"))).collect()
}

impl Scene {
    /// The scene as TOML, each section and field preceded by its documentation.
    pub fn to_toml(&self) -> String {
        let raw = toml::to_string_pretty(self).expect("a scene always serialises");
        let mut out = String::from("# bimix scene: every parameter of a run. Quantities carry units (\"1.5e7 N/m\");\n# a bare number is SI. See README.md, \"Scene files\".\n");
        let mut section = String::new();
        for line in raw.lines() {
            let t = line.trim();
            if t.starts_with('[') {
                section = t.trim_matches(|c| c == '[' || c == ']').to_string();
                if let Some(doc) = field_doc("", &section) {
                    out.push_str(&comment(doc));
                }
            } else if let Some((key, _)) = t.split_once(" = ") {
                if let Some(doc) = field_doc(&section, key) {
                    out.push_str(&comment(doc));
                }
            }
            out.push_str(line);
            out.push('\n');
        }
        out
    }
}
