//! A gate's baseline: the sets it runs (each a small sweep in one code) and the values recorded
//! for every case, seed and quantity, with who recorded them. Two files in a folder:
//! `baseline.toml` (the `[recorded]` table and one `[[set]]` per set) and `runs.csv` (one row per
//! set, P, seed and quantity). The embedded default is `reference/gate/`, compiled in.

use crate::quantity::Quantity;
use crate::code::Code;
use crate::error::{BimixError, Result};
use crate::scene::Scene;
use crate::sweep::SweepSpec;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// The smallest change a gate refuses to call a shift, per quantity (a floor under the
/// tolerance the recorded spread gives; 0: the spread alone).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Floors {
    pub porosity: f64,
    pub zl: f64,
    pub z: f64,
    pub phi_max_deg: f64,
}

impl Floors {
    pub fn of(&self, q: Quantity) -> f64 {
        match q {
            Quantity::Porosity => self.porosity,
            Quantity::Zl => self.zl,
            Quantity::Z => self.z,
            Quantity::PhiMax(_) => self.phi_max_deg,
        }
    }
}

/// One gate set: a sweep over `p_percent` x seeds 1..=`seeds` in one code, from bimix's default
/// scene of (dim, alpha) with the box, the stiffness and the scene assignments given here.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GateSet {
    pub name: String,
    /// What the set gates and how strongly, in a sentence or two.
    pub about: String,
    /// bimix (this build) or an installed peer.
    pub code: Code,
    /// Part of `bimix gate --quick`.
    pub quick: bool,
    pub dim: u32,
    pub alpha: f64,
    pub box_mm: f64,
    pub p_percent: Vec<f64>,
    pub seeds: u64,
    /// Particle normal stiffness, N/m (the peers need a constant one in 3D); the default rule when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kn: Option<f64>,
    /// Scene assignments `field.path=value`, as `bimix scene` names the fields.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub set: Vec<String>,
    /// Table 2 cases sheared on every prepared case; empty: the packing quantities are gated.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub shear_cases: Vec<u32>,
    #[serde(default)]
    pub floors: Floors,
}

impl GateSet {
    /// The set's scene (P and seed are the sweep's), with `extra` assignments applied after its own.
    pub fn scene(&self, extra: &[String]) -> Result<Scene> {
        let patch = self.set.iter().chain(extra).map(|a| crate::scene::patch::Assignment::parse(a)).collect::<Result<Vec<_>>>()?;
        let mut s = Scene::default_for(self.dim, self.alpha, self.p_percent.first().copied().unwrap_or(0.0));
        s.override_with(&crate::scene::CaseOptions { box_mm: Some(self.box_mm), kn: self.kn, seed: Some(1), ..Default::default() });
        if patch.is_empty() {
            s.validate()?;
            Ok(s)
        } else {
            s.patched(&patch)
        }
    }

    pub fn spec(&self, extra: &[String]) -> Result<SweepSpec> {
        SweepSpec::new(self.scene(extra)?, self.p_percent.clone(), self.seeds)
    }

    /// The quantities the set gates at each P.
    pub fn quantities(&self) -> Vec<Quantity> {
        if self.shear_cases.is_empty() {
            Quantity::PACKING.to_vec()
        } else {
            self.shear_cases.iter().map(|&c| Quantity::PhiMax(c)).collect()
        }
    }

    /// "2D alpha 2, B 40 mm, P 50 %, 32 seeds, bimix"
    pub fn describe(&self) -> String {
        let ps = self.p_percent.iter().map(|p| format!("{p}")).collect::<Vec<_>>().join("/");
        let shear = if self.shear_cases.is_empty() { String::new() } else { format!(", shear cases {}", self.shear_cases.iter().map(|c| c.to_string()).collect::<Vec<_>>().join("+")) };
        let kn = self.kn.map(|k| format!(", kn {k:e} N/m")).unwrap_or_default();
        let set = if self.set.is_empty() { String::new() } else { format!(", {}", self.set.join(", ")) };
        format!("{}D alpha {}, B {} mm, P {ps} %, {} seeds{shear}{kn}{set}, {}", self.dim, self.alpha, self.box_mm, self.seeds, self.code)
    }
}

/// Who made a baseline, with what, where.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Recorded {
    pub bimix_version: String,
    /// The commit of the build that recorded it (`+modified`: with uncommitted changes).
    pub bimix_commit: String,
    pub date: String,
    pub machine: String,
    pub command: String,
    /// Anything a reader of the baseline should know (history, re-recordings).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub notes: String,
}

/// One recorded (or new) value: one quantity of one case in one code.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Run {
    pub set: String,
    pub code: Code,
    pub p_percent: f64,
    pub seed: u64,
    pub quantity: Quantity,
    pub value: f64,
    /// The version of the code that made it (bimix: version @ commit).
    pub version: String,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct BaselineFile {
    recorded: Recorded,
    set: Vec<GateSet>,
}

/// A baseline, read and checked whole.
#[derive(Clone, Debug)]
pub struct Baseline {
    /// Where it came from (a folder, or "embedded").
    pub source: String,
    pub recorded: Recorded,
    pub sets: Vec<GateSet>,
    pub runs: Vec<Run>,
}

const EMBEDDED_TOML: &str = include_str!("../../reference/gate/baseline.toml");
const EMBEDDED_RUNS: &str = include_str!("../../reference/gate/runs.csv");

impl Baseline {
    /// The baseline compiled into this bimix (reference/gate/ of its source).
    pub fn embedded() -> Result<Baseline> {
        Baseline::parse("embedded reference/gate", EMBEDDED_TOML, "reference/gate/baseline.toml", EMBEDDED_RUNS, "reference/gate/runs.csv")
    }

    /// A baseline folder (`bimix gate --record DIR` writes one).
    pub fn load(dir: &Path) -> Result<Baseline> {
        let (t, r) = (dir.join("baseline.toml"), dir.join("runs.csv"));
        let toml_text = crate::io::read_text(&t)?;
        let runs_text = crate::io::read_text(&r)?;
        Baseline::parse(&dir.display().to_string(), &toml_text, &t.display().to_string(), &runs_text, &r.display().to_string())
    }

    /// Parse and check: every set's scene valid, names unique, and runs.csv holding exactly one
    /// finite value per set, P, seed and quantity. Each error names the file.
    pub fn parse(source: &str, toml_text: &str, toml_name: &str, runs_text: &str, runs_name: &str) -> Result<Baseline> {
        let bad = |file: &str, detail: String| BimixError::Input { what: format!("gate baseline {file}"), detail };
        let file = parse_sets(toml_text, toml_name)?;
        let mut rdr = csv::Reader::from_reader(runs_text.as_bytes());
        let mut runs: Vec<Run> = vec![];
        for (k, r) in rdr.deserialize::<Run>().enumerate() {
            let r = r.map_err(|e| bad(runs_name, format!("row {}: {e}", k + 2)))?;
            if !r.value.is_finite() {
                return Err(bad(runs_name, format!("row {}: {} of set `{}` at P {} %, seed {} is {}", k + 2, r.quantity, r.set, r.p_percent, r.seed, r.value)));
            }
            runs.push(r);
        }
        let mut seen: BTreeMap<(String, u64, u64, Quantity), usize> = BTreeMap::new();
        for (k, r) in runs.iter().enumerate() {
            let Some(s) = file.set.iter().find(|s| s.name == r.set) else {
                return Err(bad(runs_name, format!("row {}: set `{}` is not in {toml_name}", k + 2, r.set)));
            };
            if r.code != s.code || !s.p_percent.contains(&r.p_percent) || !(1..=s.seeds).contains(&r.seed) || !s.quantities().contains(&r.quantity) {
                return Err(bad(runs_name, format!("row {}: {} {} at P {} %, seed {} is not a case of set `{}` ({})", k + 2, r.code, r.quantity, r.p_percent, r.seed, s.name, s.describe())));
            }
            if seen.insert((r.set.clone(), r.p_percent.to_bits(), r.seed, r.quantity), k + 2).is_some() {
                return Err(bad(runs_name, format!("row {}: {} of set `{}` at P {} %, seed {} is there twice", k + 2, r.quantity, r.set, r.p_percent, r.seed)));
            }
        }
        for s in &file.set {
            let missing = s.p_percent.iter().flat_map(|p| (1..=s.seeds).flat_map(move |seed| s.quantities().into_iter().map(move |q| (*p, seed, q)))).filter(|(p, seed, q)| !seen.contains_key(&(s.name.clone(), p.to_bits(), *seed, *q))).collect::<Vec<_>>();
            if let Some((p, seed, q)) = missing.first() {
                return Err(bad(runs_name, format!("set `{}` lacks {} values (first: {q} at P {p} %, seed {seed}); record it again with `bimix gate --record`", s.name, missing.len())));
            }
        }
        Ok(Baseline { source: source.to_string(), recorded: file.recorded, sets: file.set, runs })
    }

    /// The sets named in `names`, or when none is named the sets of `codes` (see [`select`]).
    pub fn select(&self, quick: bool, codes: &[Code], names: &[String]) -> Result<Vec<GateSet>> {
        select(&self.sets, &self.source, quick, codes, names)
    }

    /// The recorded values of one quantity of one set at one P, by seed.
    pub fn values(&self, set: &str, p_percent: f64, q: Quantity) -> Vec<(u64, f64)> {
        let mut v: Vec<(u64, f64)> = self.runs.iter().filter(|r| r.set == set && r.p_percent == p_percent && r.quantity == q).map(|r| (r.seed, r.value)).collect();
        v.sort_by_key(|x| x.0);
        v
    }

    /// The versions the recorded values of a set carry (one, normally).
    pub fn versions(&self, set: &str) -> Vec<String> {
        let v: BTreeSet<String> = self.runs.iter().filter(|r| r.set == set).map(|r| r.version.clone()).collect();
        v.into_iter().collect()
    }

    /// Write baseline.toml and runs.csv into `dir` (each atomically).
    pub fn write(&self, dir: &Path) -> Result<()> {
        let file = BaselineFile { recorded: self.recorded.clone(), set: self.sets.clone() };
        let head = "# A bimix gate baseline (`bimix gate --baseline DIR`): the sets, and who recorded them.\n# runs.csv beside it holds one value per set, P, seed and quantity.\n";
        let text = format!("{head}{}", toml::to_string_pretty(&file).expect("a baseline serialises"));
        crate::io::write_csv(&dir.join("runs.csv"), &self.runs)?;
        crate::io::write_atomic(&dir.join("baseline.toml"), text.as_bytes())
    }
}

/// The sets named in `names`, or when none is named the sets of `codes` (only the quick ones
/// when `quick`). An unknown name is refused with the list; so is a choice that selects nothing.
pub fn select(sets: &[GateSet], source: &str, quick: bool, codes: &[Code], names: &[String]) -> Result<Vec<GateSet>> {
    for n in names {
        if !sets.iter().any(|s| &s.name == n) {
            let all = sets.iter().map(|s| s.name.as_str()).collect::<Vec<_>>().join(", ");
            return Err(BimixError::invalid("--sets", n, &format!("no such set in the baseline ({source}): {all}")));
        }
    }
    // Named sets run as named; otherwise the sets of the codes asked (the quick ones with --quick).
    let v: Vec<GateSet> = if names.is_empty() {
        sets.iter().filter(|s| codes.contains(&s.code) && (!quick || s.quick)).cloned().collect()
    } else {
        sets.iter().filter(|s| names.contains(&s.name)).cloned().collect()
    };
    if v.is_empty() {
        let codes = codes.iter().map(|c| c.name()).collect::<Vec<_>>().join(",");
        return Err(BimixError::invalid("--codes", codes, &format!("the baseline ({source}) has no {}set for these codes", if quick { "quick " } else { "" })));
    }
    Ok(v)
}

/// baseline.toml's sets, each checked (a valid scene, a unique name, Table 2's shear cases).
fn parse_sets(toml_text: &str, toml_name: &str) -> Result<BaselineFile> {
    let bad = |detail: String| BimixError::Input { what: format!("gate baseline {toml_name}"), detail };
    let file: BaselineFile = toml::from_str(toml_text).map_err(|e| bad(e.to_string()))?;
    let mut names = BTreeSet::new();
    for s in &file.set {
        if s.name.is_empty() || !s.name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.') {
            return Err(bad(format!("set name `{}`: use letters, digits, '-', '_' or '.'", s.name)));
        }
        if !names.insert(s.name.clone()) {
            return Err(bad(format!("set `{}` is defined twice", s.name)));
        }
        if let Some(c) = s.shear_cases.iter().find(|c| !(1..=4).contains(*c)) {
            return Err(bad(format!("set `{}`: shear case {c} is not one of Table 2's (1-4)", s.name)));
        }
        if !s.shear_cases.is_empty() && s.code != Code::Bimix {
            return Err(bad(format!("set `{}`: the peers do not run the shear test here; shear sets are bimix's", s.name)));
        }
        s.spec(&[]).map_err(|e| bad(format!("set `{}`: {e}", s.name)))?;
    }
    Ok(file)
}

/// The sets of a baseline without its values (what `--record` runs): from DIR/baseline.toml, or
/// the embedded one.
pub fn sets_of(dir: Option<&Path>) -> Result<Vec<GateSet>> {
    match dir {
        None => Ok(parse_sets(EMBEDDED_TOML, "reference/gate/baseline.toml")?.set),
        Some(d) => {
            let t = d.join("baseline.toml");
            Ok(parse_sets(&crate::io::read_text(&t)?, &t.display().to_string())?.set)
        }
    }
}

/// This machine in a line: CPU model, logical cores, OS and architecture.
pub fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo").ok().and_then(|t| t.lines().find(|l| l.starts_with("model name")).and_then(|l| l.split(':').nth(1)).map(|s| s.trim().to_string())).unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
    format!("{cpu}, {cores} logical cores, {} {}", std::env::consts::OS, std::env::consts::ARCH)
}

#[cfg(test)]
mod tests {
    use super::*;

    const TOML: &str = r#"
[recorded]
bimix_version = "0.1.0"
bimix_commit = "abc"
date = "today"
machine = "here"
command = "bimix gate --record x"

[[set]]
name = "s"
about = "two seeds"
code = "bimix"
quick = true
dim = 2
alpha = 2.0
box_mm = 24.0
p_percent = [50.0]
seeds = 2
"#;

    fn runs(values: &[(u64, &str, &str)]) -> String {
        let mut s = "set,code,p_percent,seed,quantity,value,version\n".to_string();
        for (seed, q, v) in values {
            s += &format!("s,bimix,50.0,{seed},{q},{v},0.1.0 @ abc\n");
        }
        s
    }

    fn whole() -> Vec<(u64, &'static str, &'static str)> {
        vec![(1, "porosity", "0.12"), (1, "zl", "1.5"), (1, "z", "4.2"), (2, "porosity", "0.13"), (2, "zl", "1.4"), (2, "z", "4.3")]
    }

    fn parse(toml: &str, csv: &str) -> Result<Baseline> {
        Baseline::parse("test", toml, "B.toml", csv, "R.csv")
    }

    #[test]
    fn a_whole_baseline_reads_back_and_every_defect_is_refused_naming_its_file() {
        let b = parse(TOML, &runs(&whole())).unwrap();
        assert_eq!(b.values("s", 50.0, Quantity::Zl), vec![(1, 1.5), (2, 1.4)]);
        assert_eq!(b.versions("s"), vec!["0.1.0 @ abc".to_string()]);
        let err = |toml: &str, csv: &str| parse(toml, csv).unwrap_err().to_string();
        // runs.csv: a missing value, a duplicate, a NaN, a text where a number goes, a stray set or seed.
        let mut v = whole();
        v.pop();
        assert!(err(TOML, &runs(&v)).contains("R.csv") && err(TOML, &runs(&v)).contains("lacks 1 values (first: z at P 50 %, seed 2)"));
        let mut v = whole();
        v.push((2, "z", "4.3"));
        assert!(err(TOML, &runs(&v)).contains("row 8") && err(TOML, &runs(&v)).contains("there twice"));
        let mut v = whole();
        v[0].2 = "NaN";
        assert!(err(TOML, &runs(&v)).contains("row 2") && err(TOML, &runs(&v)).contains("is NaN"));
        v[0].2 = "x";
        assert!(err(TOML, &runs(&v)).starts_with("gate baseline R.csv: row 2"));
        let mut v = whole();
        v.push((3, "z", "4.3"));
        assert!(err(TOML, &runs(&v)).contains("is not a case of set `s`"));
        let stray = runs(&whole()) + "t,bimix,50.0,1,z,4.0,v\n";
        assert!(err(TOML, &stray).contains("set `t` is not in B.toml"));
        // baseline.toml: an unknown field, a duplicate set, an impossible scene, a peer that shears.
        assert!(err(&TOML.replace("seeds = 2", "seeds = 2\nsedes = 3"), &runs(&whole())).starts_with("gate baseline B.toml"));
        let twice = format!("{TOML}{}", &TOML[TOML.find("[[set]]").unwrap()..]);
        assert!(err(&twice, &runs(&whole())).contains("set `s` is defined twice"));
        assert!(err(&TOML.replace("alpha = 2.0", "alpha = -2.0"), &runs(&whole())).contains("set `s`"));
        assert!(err(&TOML.replace("seeds = 2", "seeds = 2\nshear_cases = [5]"), &runs(&whole())).contains("shear case 5"));
        let peer = TOML.replace("code = \"bimix\"", "code = \"yade\"").replace("seeds = 2", "seeds = 2\nshear_cases = [2]");
        assert!(err(&peer, &runs(&whole())).contains("shear sets are bimix's"));
    }

    #[test]
    fn selection_by_code_quickness_and_name() {
        let full = TOML.replace("quick = true", "quick = false");
        let b = parse(&full, &runs(&whole())).unwrap();
        assert_eq!(b.select(false, &[Code::Bimix], &[]).unwrap().len(), 1);
        assert!(b.select(true, &[Code::Bimix], &[]).unwrap_err().to_string().contains("no quick set"));
        assert!(b.select(false, &[Code::Liggghts], &[]).is_err());
        assert_eq!(b.select(true, &[Code::Liggghts], &["s".to_string()]).unwrap().len(), 1, "a named set runs as named");
        assert!(b.select(false, &[Code::Bimix], &["u".to_string()]).unwrap_err().to_string().contains("no such set"));
    }

    #[test]
    fn the_embedded_baseline_is_whole_and_sized() {
        let b = Baseline::embedded().unwrap();
        assert!(b.sets.iter().any(|s| s.quick && s.code == Code::Bimix) && b.sets.iter().any(|s| s.code == Code::Liggghts) && b.sets.iter().any(|s| s.code == Code::Yade));
    }
}
