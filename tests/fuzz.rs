//! Hostile input, generated: malformed scene files and argument vectors (proptest). Each must be
//! refused with a message that names a field or a flag, or validate and then run a bounded number
//! of steps without a panic and without a non-finite number in what it reports.
//!
//! 1,000 scenes and 1,000 argument vectors per run (PROPTEST_CASES overrides); a failure prints the
//! shrunk input, which then belongs in tests/hostile.rs as a regression test.

use bimix::error::BimixError;
use bimix::protocol::{prepare::prepare, Silent};
use bimix::scene::Scene;
use proptest::prelude::*;
use proptest::test_runner::{Config, FileFailurePersistence, TestRunner};

/// Small cases (a run of a few hundred steps costs milliseconds), with a measurement circle
/// that fits their small boxes.
fn bases() -> &'static [Scene] {
    static BASES: std::sync::OnceLock<Vec<Scene>> = std::sync::OnceLock::new();
    BASES.get_or_init(|| {
        [(2, 2.0, 50.0, 12.0), (3, 1.4, 50.0, 6.0), (2, 1.0, 0.0, 10.0), (2, 5.0, 80.0, 30.0)]
            .iter()
            .map(|&(dim, alpha, p, b)| {
                let mut s = Scene::default_for(dim, alpha, p);
                s.override_with(&bimix::scene::CaseOptions { box_mm: Some(b), ..Default::default() });
                s.measure.clearance_large_diameters = 1.0;
                s.validate().expect("base scene");
                s
            })
            .collect()
    })
}

/// Every name a scene error may give: the dotted fields of the scene file and its sections.
fn field_names() -> Vec<String> {
    let mut names = vec!["mixture".to_string()];
    let mut section = String::new();
    for line in bases()[0].to_toml().lines() {
        let t = line.trim();
        if t.starts_with('[') {
            section = t.trim_matches(|c| c == '[' || c == ']').to_string();
            names.push(section.clone());
        } else if let Some((key, _)) = t.split_once(" = ") {
            names.push(if section.is_empty() { key.to_string() } else { format!("{section}.{key}") });
        }
    }
    names
}

const VALUES: &[&str] = &[
    "0", "-1", "1", "2", "3", "0.5", "2.0", "100", "1000", "1e-30", "5e-324", "1e308", "-1e308", "nan", "inf", "-inf",
    "4294967296", "9223372036854775807", "18446744073709551616", "\"\"", "\"1e308 mm\"", "\"24 m\"", "\"1 um\"",
    "\"-5 mm\"", "\"nan m\"", "\"0.01 m\"", "\"1 kg\"", "\"abc\"", "\"1e7 Pa\"", "\"1e30 N/m\"", "\"1 N/m\"", "\"auto\"",
    "\"fill\"", "\"sphere\"", "\"disk\"", "\"table1\"", "\"5e-324 m\"", "\"1e9 m/s\"", "true", "[]", "[1, 2]", "{}",
    "'", "\"unterminated",
];

#[derive(Clone, Debug)]
enum Edit {
    /// Line k (modulo the line count) gets the value VALUES[v].
    Set(usize, usize),
    Delete(usize),
    Duplicate(usize),
    Unknown(usize),
    /// Cut the file at this fraction of its length.
    Truncate(f64),
    /// A plausible change: a number on line k times this factor (may still be out of range).
    Scale(usize, f64),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        6 => (any::<usize>(), 0..VALUES.len()).prop_map(|(k, v)| Edit::Set(k, v)),
        1 => any::<usize>().prop_map(Edit::Delete),
        1 => any::<usize>().prop_map(Edit::Duplicate),
        1 => any::<usize>().prop_map(Edit::Unknown),
        1 => (0.0..1.0f64).prop_map(Edit::Truncate),
        12 => (any::<usize>(), prop_oneof![0.2..0.9f64, 1.1..5.0f64]).prop_map(|(k, f)| Edit::Scale(k, f)),
    ]
}

fn apply(text: &str, edits: &[Edit]) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    for e in edits {
        let kv: Vec<usize> = (0..lines.len()).filter(|&i| lines[i].contains(" = ") && !lines[i].starts_with('#')).collect();
        if kv.is_empty() {
            break;
        }
        let pick = |k: usize| kv[k % kv.len()];
        match *e {
            Edit::Set(k, v) => {
                let i = pick(k);
                let key = lines[i].split(" = ").next().unwrap().to_string();
                lines[i] = format!("{key} = {}", VALUES[v]);
            }
            Edit::Delete(k) => lines[pick(k)] = String::new(),
            Edit::Scale(k, f) => {
                let i = pick(k);
                let (key, value) = lines[i].split_once(" = ").map(|(a, b)| (a.to_string(), b.to_string())).unwrap();
                let (num, unit) = match value.trim_matches('"').split_once(' ') {
                    Some((n, u)) => (n.to_string(), format!(" {u}")),
                    None => (value.trim_matches('"').to_string(), String::new()),
                };
                if let Ok(x) = num.parse::<f64>() {
                    let y = if num.contains('.') || num.contains('e') || !unit.is_empty() { format!("{}", x * f) } else { format!("{}", (x * f).round() as i64) };
                    lines[i] = if value.starts_with('"') { format!("{key} = \"{y}{unit}\"") } else { format!("{key} = {y}") };
                }
            }
            Edit::Duplicate(k) => {
                let i = pick(k);
                let l = lines[i].clone();
                lines.insert(i, l);
            }
            Edit::Unknown(k) => lines.insert(pick(k), "no_such_field = 1".into()),
            Edit::Truncate(f) => {
                let s = lines.join("\n");
                let mut cut = (s.len() as f64 * f) as usize;
                while !s.is_char_boundary(cut) {
                    cut -= 1;
                }
                return s[..cut].to_string();
            }
        }
    }
    lines.join("\n")
}

/// A refused scene or run must say which field: an `Invalid` names one of the scene's fields (or
/// the option the caller gave), a parse error names the field or the line.
fn names_a_field(e: &BimixError, names: &[String]) -> bool {
    match e {
        BimixError::Invalid { field, .. } => names.iter().any(|n| field == n || field.ends_with(&format!("({n})"))) || field.starts_with("--"),
        BimixError::SceneParse(m) => m.contains("field `") || m.contains("line "),
        BimixError::Unstable { .. } | BimixError::NotConverged { .. } => true,
        _ => false,
    }
}

/// Run a validated scene for a bounded number of steps; it may stop (not converged, unstable,
/// refused after the compression), but never panic or report a non-finite number.
fn bounded_run(s: &Scene, names: &[String], budget: u64) -> std::result::Result<(), String> {
    let plan = s.mixture_plan().map_err(|e| e.to_string())?;
    if plan.n_small + plan.n_large > 2_000 {
        outcome(2);
        return Ok(()); // validated and bounded (MAX_PARTICLES); too big to run here
    }
    let mut s = s.clone();
    s.deposit.max_steps = s.deposit.max_steps.min(budget);
    s.compress.max_steps = s.compress.max_steps.min(budget);
    s.integration.check_interval = s.integration.check_interval.min(50);
    match prepare(&s, 1, &Silent) {
        Ok(p) => {
            outcome(0);
            let m = &p.summary;
            for (name, v) in [("porosity", m.porosity), ("z", m.z), ("zl", m.zl), ("stress_top_pa", m.stress_top_pa), ("sample_height_mm", m.sample_height_mm)] {
                if !v.is_finite() {
                    return Err(format!("summary {name} = {v}"));
                }
            }
            Ok(())
        }
        Err(e) if names_a_field(&e, names) => {
            outcome(1);
            let m = e.to_string();
            if m.contains("NaN") || m.contains("inf ") {
                return Err(format!("a stop that reports a non-finite number: {m}"));
            }
            Ok(())
        }
        Err(e) => Err(format!("run refused without naming a field: {e}")),
    }
}

fn config(cases: u32) -> Config {
    Config { cases, failure_persistence: Some(Box::new(FileFailurePersistence::Off)), ..Config::default() }
}

/// What the generated inputs came to: refused, validated and run, validated but too big to run.
#[derive(Default, Debug)]
struct Tally {
    refused: usize,
    ran: usize,
}

static OUTCOMES: std::sync::Mutex<[usize; 3]> = std::sync::Mutex::new([0; 3]);

fn outcome(k: usize) {
    OUTCOMES.lock().unwrap()[k] += 1;
}

fn cases() -> u32 {
    std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(1000)
}

#[test]
fn malformed_scenes_are_refused_by_name_or_run_bounded() {
    let names = field_names();
    let tally = std::sync::Mutex::new(Tally::default());
    let mut runner = TestRunner::new(config(cases()));
    let strategy = (0usize..4, proptest::collection::vec(edit(), 1..4));
    let result = runner.run(&strategy, |(base, edits)| {
        let text = apply(&bases()[base].to_toml(), &edits);
        match Scene::from_toml(&text) {
            Err(e) => {
                tally.lock().unwrap().refused += 1;
                prop_assert!(names_a_field(&e, &names), "refused without naming a field: {e}\n--- scene ---\n{text}")
            }
            Ok(s) => {
                // One valid scene in eight gets steps enough to finish (a few 10^4), the rest 150.
                let budget = {
                    let mut t = tally.lock().unwrap();
                    t.ran += 1;
                    if t.ran % 8 == 0 { 30_000 } else { 150 }
                };
                let r = bounded_run(&s, &names, budget);
                prop_assert!(r.is_ok(), "{}\n--- scene ---\n{text}", r.unwrap_err());
            }
        }
        Ok(())
    });
    let t = tally.into_inner().unwrap();
    eprintln!("scenes: {t:?}; runs finished, stopped, too big to run (both tests): {:?}", OUTCOMES.lock().unwrap());
    if let Err(e) = result {
        panic!("{e}");
    }
    // Both paths must be exercised, or the generator is broken.
    assert!(t.refused >= cases() as usize / 10 && t.ran >= cases() as usize / 10, "{t:?}");
    assert!(OUTCOMES.lock().unwrap()[0] > 0, "no generated scene ran to the end: the finite-output check saw nothing");
}

/// Each command with the flags it takes (and one it does not).
const COMMANDS: &[(&str, &[&str])] = &[
    ("prepare", &["--dim", "--alpha", "--p", "--box-mm", "--kn", "--seed", "--threads", "--scene", "--out", "--bogus"]),
    ("scene", &["--dim", "--alpha", "--p", "--box-mm", "--kn", "--seed"]),
    ("export", &["--to", "--dim", "--alpha", "--p", "--box-mm", "--kn", "--seed", "--scene", "--out"]),
    ("sweep", &["--dim", "--alpha", "--p", "--box-mm", "--kn", "--seed", "--seeds", "--threads", "--jobs", "--scene", "--out", "--case"]),
    ("bench", &["--dim", "--alpha", "--n", "--steps"]),
    ("crosscheck", &["--dim", "--alpha", "--p", "--box-mm", "--kn", "--seed", "--seeds", "--codes", "--jobs", "--out"]),
    ("tables", &["--table", "--scale", "--seeds", "--jobs", "--out"]),
    ("shear", &["--from", "--case", "--threads"]),
    ("nonsense", &["--dim"]),
];
const ARGS: &[&str] = &[
    "2", "3", "1", "0", "-1", "-inf", "nan", "inf", "1e308", "1e-308", "1e400", "5e-324", "1000000000000", "18446744073709551616", "", "abc",
    "0,50,100", "50,-1", "2,3", "9.5", "1.4", "40", "yade", "liggghts,yade", "lammps", "reduced", "paper", "/dev/null", "/nonexistent/x",
    "/tmp", "--dim",
];

/// A sensible value for each flag, so that many vectors get past the parser to the scene.
fn benign(flag: &str, k: usize) -> &'static str {
    let list: &[&str] = match flag {
        "--dim" => &["2", "3"],
        "--alpha" => &["1", "1.4", "2"],
        "--p" => &["50", "0", "100", "0,50,100"],
        "--box-mm" => &["12", "20", "8"],
        "--kn" => &["1.5e7", "4e4"],
        "--seed" | "--seeds" | "--threads" | "--jobs" => &["1", "2"],
        "--n" => &["200", "500"],
        "--steps" => &["10"],
        "--table" => &["6", "7"],
        "--scale" => &["reduced"],
        "--to" => &["yade", "liggghts", "lammps"],
        "--codes" => &["yade"],
        _ => &["1"],
    };
    list[k % list.len()]
}

fn argv() -> impl Strategy<Value = Vec<String>> {
    let flag = (any::<usize>(), 0..ARGS.len(), any::<bool>(), 0..4u8);
    (0..COMMANDS.len(), any::<bool>(), proptest::collection::vec(flag, 0..5)).prop_map(|(c, complete, flags)| {
        let (name, allowed) = COMMANDS[c];
        let mut v = vec!["bimix".to_string(), name.to_string()];
        // Half the vectors start from a complete case, so the scene path is reached.
        if complete && allowed.contains(&"--p") {
            v.extend(["--dim", "2", "--alpha", "2", "--p", "50", "--box-mm", "12"].map(String::from));
        }
        for (f, a, joined, hostile) in flags {
            let flag = allowed[f % allowed.len()];
            if v.iter().any(|x| x == flag || x.starts_with(&format!("{flag}="))) && f % 8 != 0 {
                continue; // a repeated flag now and then, not in every vector
            }
            // One value in four is hostile; outputs only where they are harmless.
            let value = match (flag, hostile) {
                ("--out", _) => if ARGS[a] == "/nonexistent/x" { "/nonexistent/x" } else { "/dev/null" },
                (_, 0) => ARGS[a],
                (name, _) => benign(name, a),
            };
            if joined {
                v.push(format!("{flag}={value}"));
            } else {
                v.push(flag.to_string());
                v.push(value.to_string());
            }
        }
        v
    })
}

#[test]
fn hostile_argument_vectors_are_refused_by_name_or_run_bounded() {
    let names = field_names();
    let tally = std::sync::Mutex::new(Tally::default());
    let mut runner = TestRunner::new(config(cases()));
    let result = runner.run(&argv(), |args| {
        match bimix::cli::check_args(&args) {
            // clap quotes the argument it refuses ('--dim <DIM>', 'nonsense'); bimix names the flag
            // (`--alpha`) or the scene field (`mixture.alpha`).
            Err(m) => {
                if std::env::var("FUZZ_SHOW").is_ok() {
                    eprintln!("{args:?}\n  -> {}", m.lines().next().unwrap_or(""));
                }
                tally.lock().unwrap().refused += 1;
                prop_assert!(m.contains('\'') || m.contains('`'), "refused without naming a flag: {m}\n{args:?}")
            }
            Ok(scenes) => {
                tally.lock().unwrap().ran += 1;
                for s in scenes {
                    let r = bounded_run(&s, &names, 150);
                    prop_assert!(r.is_ok(), "{}\n{args:?}", r.unwrap_err());
                }
            }
        }
        Ok(())
    });
    let t = tally.into_inner().unwrap();
    eprintln!("argument vectors: {t:?}");
    if let Err(e) = result {
        panic!("{e}");
    }
    assert!(t.refused >= cases() as usize / 10 && t.ran >= cases() as usize / 20, "{t:?}");
}
