//! The equivalence study (`bimix equivalence`): does a cheaper protocol reach the same prepared
//! state? Each case is prepared over the same seeds with a baseline protocol and with each
//! candidate; for porosity, ZL and Z the paired 90 % confidence interval of the mean difference
//! (candidate - baseline, seed by seed: the same sizes and cloud) is held against a margin
//! (0.005 in porosity, 0.1 in ZL and Z, the cross-code margins): `agree` only when the whole
//! interval lies inside it ([`crate::stats::paired`]). Beside it, what the candidate costs: steps
//! (deposit and compress) and wall time as ratios to the baseline over the same seeds.
//!
//! A protocol is a base (`legacy`: the defaults before the fewer-steps work; `default`: today's)
//! and optionally a patch of scene fields, written `legacy:deposit.gravity_factor=16;...`.
//! Runs are `prepare` folders under OUT/runs/CASE/PROTOCOL/seedK, reused while their scene is
//! unchanged, so the study resumes; a run the method stops is a recorded failure, never rerun.

use crate::error::{BimixError, Result};
use crate::io::read_summary;
use crate::plot::{Chart, Series};
use crate::protocol::{run_jobs, Silent};
use crate::scene::patch::{parse_list, Assignment};
use crate::scene::{units::Quantity, Scene};
use crate::stats::{mean_std, paired, Equivalence, Verdict};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The margins a protocol change must stay inside (the cross-code margins).
pub const MARGINS: [(&str, f64); 3] = [("porosity", 0.005), ("zl", 0.1), ("z", 0.1)];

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
    let case = |label: &str, table: u32, alpha: f64, p: f64| {
        let dim = if table == 6 { 2 } else { 3 };
        let mut s = Scene::default_for(dim, alpha, p);
        let (b, clearance) = geometry(table, alpha, Scale::Reduced);
        s.box_.width = Quantity::new(b, "mm");
        s.measure.clearance_large_diameters = clearance;
        Case { label: label.into(), scene: s }
    };
    vec![case("2d_a2_p50_b40", 6, 2.0, 50.0), case("2d_a9.5_p70_b64", 6, 9.5, 70.0), case("3d_a1.4_p50_b13", 7, 1.4, 50.0)]
}

/// Any other case, written as its label `{dim}d_a{alpha}_p{P}_b{box mm}`: the default scene of that
/// mixture in that box (e.g. the regression gate's `2d_a2_p30_b24`).
fn parse_case(label: &str) -> Option<Case> {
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
    s.validate().ok()?;
    Some(Case { label: label.into(), scene: s })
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
            out.push(c);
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

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Base {
    Legacy,
    Default,
}

/// A protocol: a base and a patch of scene fields.
#[derive(Clone, Debug)]
pub struct Protocol {
    pub label: String,
    base: Base,
    patch: Vec<Assignment>,
}

/// The preparation protocol as it was before the fewer-steps work (bimix 0.1, commit 7aa0fb5):
/// every field that work changed, at its old value.
pub fn legacy(s: &mut Scene) {
    let three = s.dim == 3;
    s.integration.dt_fraction = 0.3;
    s.box_.generation_fraction = if three { 0.25 } else { 0.40 };
    s.deposit.gravity_factor = crate::scene::GravityFactor::Fixed(1.0);
    s.deposit.unbalanced_tolerance = 5e-2;
    s.deposit.max_floating_fraction = 0.0;
    s.deposit.max_steps = 2_000_000;
    s.compress.servo_gain = 0.5;
    s.compress.max_wall_speed = Quantity::new(0.05, "m/s");
    s.compress.stress_tolerance = 0.01;
    s.compress.unbalanced_tolerance = 1e-3;
    s.compress.max_steps = 2_000_000;
    s.integration.check_interval = 100;
}

impl Protocol {
    /// `legacy`, `default`, or either followed by `:field=value;field=value`.
    pub fn parse(text: &str) -> Result<Protocol> {
        let (base, patch) = match text.split_once(':') {
            Some((b, p)) => (b.trim(), parse_list(p)?),
            None => (text.trim(), vec![]),
        };
        let base = match base {
            "legacy" => Base::Legacy,
            "default" => Base::Default,
            other => return Err(BimixError::invalid("protocol", other, "starts with `legacy` or `default` (then `:field=value;...`)")),
        };
        Ok(Protocol { label: text.trim().to_string(), base, patch })
    }

    /// The scene of `case` under this protocol.
    pub fn apply(&self, case: &Scene) -> Result<Scene> {
        let mut s = case.clone();
        if self.base == Base::Legacy {
            legacy(&mut s);
        }
        s.patched(&self.patch).map_err(|e| BimixError::invalid("protocol", &self.label, &e.to_string()))
    }

    /// A folder name for the protocol's runs.
    pub fn slug(&self) -> String {
        let s: String = self.label.chars().map(|c| if c.is_ascii_alphanumeric() || c == '.' || c == '-' { c } else { '_' }).collect();
        if s.len() <= 80 {
            s
        } else {
            format!("{}_{:016x}", &s[..60], fnv(&self.label))
        }
    }
}

fn fnv(s: &str) -> u64 {
    s.bytes().fold(0xcbf29ce484222325u64, |h, b| (h ^ b as u64).wrapping_mul(0x100000001b3))
}

pub struct Options {
    pub cases: Vec<Case>,
    pub baseline: Protocol,
    pub candidates: Vec<Protocol>,
    pub seeds: u64,
    pub jobs: usize,
    pub out: PathBuf,
}

/// One run of the study (runs.csv).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RunRow {
    pub case: String,
    pub protocol: String,
    pub seed: u64,
    /// Empty when the run finished; else the method's message.
    pub failed: String,
    pub porosity: f64,
    pub zl: f64,
    pub z: f64,
    pub steps: u64,
    pub steps_deposit: u64,
    pub steps_compress: u64,
    pub steps_free_fall: u64,
    pub deposit_max_overlap_fraction: f64,
    pub wall_seconds: f64,
}

impl RunRow {
    fn quantity(&self, name: &str) -> f64 {
        match name {
            "porosity" => self.porosity,
            "zl" => self.zl,
            _ => self.z,
        }
    }
}

/// One comparison (equivalence.csv): a case, a candidate, a quantity.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct EquivRow {
    pub case: String,
    pub baseline: String,
    pub candidate: String,
    pub quantity: String,
    /// Seeds where both runs finished.
    pub pairs: usize,
    pub failed_baseline: usize,
    pub failed_candidate: usize,
    pub baseline_mean: f64,
    pub baseline_sd: f64,
    pub candidate_mean: f64,
    pub candidate_sd: f64,
    pub diff: f64,
    pub ci90_lo: f64,
    pub ci90_hi: f64,
    pub margin: f64,
    pub verdict: Verdict,
    pub seeds_to_decide: Option<usize>,
    /// Mean steps and wall time, candidate / baseline, over the paired seeds.
    pub steps_ratio: f64,
    pub deposit_steps_ratio: f64,
    pub wall_ratio: f64,
    pub candidate_steps: f64,
    pub candidate_deposit_over_free_fall: f64,
    pub candidate_deposit_max_overlap: f64,
}

/// A recorded failure in `dir` for this same scene (compared as a value, as `studies::holds`).
fn recorded_failure(dir: &Path, s: &Scene) -> Option<String> {
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("failed.json")).ok()?).ok()?;
    let recorded = Scene::from_toml(v["scene"].as_str()?).ok()?;
    (&recorded == s).then(|| v["message"].as_str().unwrap_or("").to_string())
}

fn run_one(s: &Scene, dir: &Path, case: &str, protocol: &str) -> Result<RunRow> {
    let toml = s.to_toml();
    let mut row = RunRow {
        case: case.into(),
        protocol: protocol.into(),
        seed: s.seed,
        failed: String::new(),
        porosity: f64::NAN,
        zl: f64::NAN,
        z: f64::NAN,
        steps: 0,
        steps_deposit: 0,
        steps_compress: 0,
        steps_free_fall: 0,
        deposit_max_overlap_fraction: f64::NAN,
        wall_seconds: f64::NAN,
    };
    if let Some(msg) = recorded_failure(dir, s) {
        row.failed = msg;
        return Ok(row);
    }
    if !super::holds(dir, s) {
        match crate::protocol::prepare::prepare_on_current_pool(s, &Silent) {
            Ok(p) => crate::io::write_prepared(dir, &p)?,
            Err(e @ (BimixError::Unstable { .. } | BimixError::NotConverged { .. })) => {
                let v = serde_json::json!({ "scene": toml, "message": e.to_string() });
                crate::io::write_atomic(&dir.join("failed.json"), serde_json::to_string_pretty(&v).expect("json").as_bytes())?;
                row.failed = e.to_string();
                return Ok(row);
            }
            Err(e) => return Err(e),
        }
    }
    let m = read_summary(&dir.join("summary.json"))?;
    Ok(RunRow {
        porosity: m.porosity,
        zl: m.zl,
        z: m.z,
        steps: m.steps,
        steps_deposit: m.steps_deposit,
        steps_compress: m.steps_compress,
        steps_free_fall: m.steps_free_fall,
        deposit_max_overlap_fraction: m.deposit_max_overlap_fraction,
        wall_seconds: m.wall_seconds,
        ..row
    })
}

/// Compare one candidate's runs with the baseline's on one case.
pub fn compare(case: &str, base: &[&RunRow], cand: &[&RunRow]) -> Vec<EquivRow> {
    let pairs: Vec<(&RunRow, &RunRow)> = base
        .iter()
        .filter(|b| b.failed.is_empty())
        .filter_map(|b| cand.iter().find(|c| c.seed == b.seed && c.failed.is_empty()).map(|c| (*b, *c)))
        .collect();
    let mean = |f: &dyn Fn(&RunRow) -> f64, side: usize| {
        mean_std(&pairs.iter().map(|p| f(if side == 0 { p.0 } else { p.1 })).collect::<Vec<_>>()).0
    };
    let ratio = |f: &dyn Fn(&RunRow) -> f64| mean(f, 1) / mean(f, 0);
    MARGINS
        .iter()
        .map(|&(q, margin)| {
            let col = |side: usize| -> Vec<f64> {
                pairs
                    .iter()
                    .map(|p| {
                        let r = if side == 0 { p.0 } else { p.1 };
                        r.quantity(q)
                    })
                    .collect()
            };
            let (a, b) = (col(0), col(1));
            let e: Equivalence = paired(&a, &b, margin);
            let (bm, bs) = mean_std(&a);
            let (cm, cs) = mean_std(&b);
            EquivRow {
                case: case.into(),
                baseline: base.first().map(|r| r.protocol.clone()).unwrap_or_default(),
                candidate: cand.first().map(|r| r.protocol.clone()).unwrap_or_default(),
                quantity: q.into(),
                pairs: pairs.len(),
                failed_baseline: base.iter().filter(|r| !r.failed.is_empty()).count(),
                failed_candidate: cand.iter().filter(|r| !r.failed.is_empty()).count(),
                baseline_mean: bm,
                baseline_sd: bs,
                candidate_mean: cm,
                candidate_sd: cs,
                diff: e.diff,
                ci90_lo: e.lo,
                ci90_hi: e.hi,
                margin,
                verdict: e.verdict,
                seeds_to_decide: e.seeds_to_decide,
                steps_ratio: ratio(&|r| r.steps as f64),
                deposit_steps_ratio: ratio(&|r| r.steps_deposit as f64),
                wall_ratio: ratio(&|r| r.wall_seconds),
                candidate_steps: mean(&|r| r.steps as f64, 1),
                candidate_deposit_over_free_fall: mean(&|r| r.steps_deposit as f64 / r.steps_free_fall as f64, 1),
                candidate_deposit_max_overlap: mean(&|r| r.deposit_max_overlap_fraction, 1),
            }
        })
        .collect()
}

/// Run (or reuse) every run of the study and write runs.csv, equivalence.csv/md and the charts.
pub fn run(o: &Options) -> Result<Vec<EquivRow>> {
    if o.seeds < 2 {
        return Err(BimixError::invalid("--seeds", o.seeds, "an interval needs at least 2 seeds (8 or more to decide)"));
    }
    if o.candidates.is_empty() {
        return Err(BimixError::invalid("--candidate", "(none)", "give at least one protocol to compare with the baseline"));
    }
    let protocols: Vec<&Protocol> = std::iter::once(&o.baseline).chain(o.candidates.iter()).collect();
    let mut tasks = vec![];
    for c in &o.cases {
        for p in &protocols {
            for k in 0..o.seeds {
                let mut s = c.scene.clone();
                s.seed = c.scene.seed + k;
                let s = p.apply(&s)?;
                let dir = o.out.join("runs").join(&c.label).join(p.slug()).join(format!("seed{}", s.seed));
                tasks.push((c.label.clone(), p.label.clone(), s, dir));
            }
        }
    }
    let results = run_jobs(&tasks, o.jobs, "{bar:30} {pos}/{len} runs [{elapsed_precise}, eta {eta}]", |(c, p, s, d)| run_one(s, d, c, p))?;
    let runs: Vec<RunRow> = results.into_iter().collect::<Result<_>>()?;
    crate::io::write_csv(&o.out.join("runs.csv"), &runs)?;
    let mut rows = vec![];
    for c in &o.cases {
        let of = |p: &str| runs.iter().filter(|r| r.case == c.label && r.protocol == p).collect::<Vec<_>>();
        let base = of(&o.baseline.label);
        for cand in &o.candidates {
            rows.extend(compare(&c.label, &base, &of(&cand.label)));
        }
    }
    crate::io::write_csv(&o.out.join("equivalence.csv"), &rows)?;
    crate::io::write_atomic(&o.out.join("equivalence.md"), report(&rows, &runs, o).as_bytes())?;
    charts(&o.out, &rows)?;
    Ok(rows)
}


fn report(rows: &[EquivRow], runs: &[RunRow], o: &Options) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "# Equivalence study: `{}` against the baseline `{}`\n", o.candidates.iter().map(|c| c.label.as_str()).collect::<Vec<_>>().join("`, `"), o.baseline.label);
    let _ = writeln!(
        md,
        "{} seeds per case and protocol (paired by seed). d = candidate - baseline; 90 % CI of the mean difference (paired t); \
         verdict against the margin (porosity 0.005, ZL 0.1, Z 0.1): agree = the whole interval inside it. Steps and wall \
         time: mean candidate / mean baseline over the same seeds; deposit / free fall: the candidate's deposition steps \
         over the steps its cloud takes to fall (damped gravity); overlap: the largest overlap at any deposition step, \
         fraction of the smaller radius.\n",
        o.seeds
    );
    for c in &o.cases {
        let _ = writeln!(md, "## {}\n", c.label);
        let _ = writeln!(md, "| candidate | steps | deposit steps | wall time | deposit / free fall | deposit overlap | d porosity [90 % CI] | d ZL [90 % CI] | d Z [90 % CI] | failed (base/cand) |");
        let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|");
        for cand in &o.candidates {
            let rs: Vec<&EquivRow> = rows.iter().filter(|r| r.case == c.label && r.candidate == cand.label).collect();
            let Some(first) = rs.first() else { continue };
            let cell = |q: &str| {
                rs.iter()
                    .find(|r| r.quantity == q)
                    .map(|r| {
                        let more = match (r.verdict, r.seeds_to_decide) {
                            (Verdict::Inconclusive, Some(n)) => format!(", ~{n} seeds to decide"),
                            _ => String::new(),
                        };
                        format!("{:+.4} [{:+.4}, {:+.4}] **{}**{more}", r.diff, r.ci90_lo, r.ci90_hi, r.verdict.name())
                    })
                    .unwrap_or_default()
            };
            let _ = writeln!(
                md,
                "| `{}` | x{:.3} ({:.0}) | x{:.3} | x{:.3} | {:.2} | {:.2} % | {} | {} | {} | {}/{} |",
                cand.label,
                first.steps_ratio,
                first.candidate_steps,
                first.deposit_steps_ratio,
                first.wall_ratio,
                first.candidate_deposit_over_free_fall,
                100.0 * first.candidate_deposit_max_overlap,
                cell("porosity"),
                cell("zl"),
                cell("z"),
                first.failed_baseline,
                first.failed_candidate
            );
        }
        let base: Vec<&RunRow> = runs.iter().filter(|r| r.case == c.label && r.protocol == o.baseline.label && r.failed.is_empty()).collect();
        let col = |f: &dyn Fn(&RunRow) -> f64| mean_std(&base.iter().map(|r| f(r)).collect::<Vec<_>>());
        let (sm, _) = col(&|r| r.steps as f64);
        let (dm, _) = col(&|r| r.steps_deposit as f64);
        let (pm, ps) = col(&|r| r.porosity);
        let (zm, zs) = col(&|r| r.zl);
        let (am, az) = col(&|r| r.z);
        let _ = writeln!(
            md,
            "\nBaseline: {sm:.0} steps ({dm:.0} deposit), porosity {pm:.4} +- {ps:.4}, ZL {zm:.3} +- {zs:.3}, Z {am:.3} +- {az:.3} (mean +- seed sd).\n"
        );
        for r in runs.iter().filter(|r| r.case == c.label && !r.failed.is_empty()) {
            let _ = writeln!(md, "- failed: `{}` seed {}: {}", r.protocol, r.seed, r.failed.lines().next().unwrap_or(""));
        }
    }
    md
}

fn charts(out: &Path, rows: &[EquivRow]) -> Result<()> {
    let mut cands: Vec<String> = vec![];
    let mut cases: Vec<String> = vec![];
    for r in rows {
        if !cands.contains(&r.candidate) {
            cands.push(r.candidate.clone());
        }
        if !cases.contains(&r.case) {
            cases.push(r.case.clone());
        }
    }
    for &(q, margin) in &MARGINS {
        // x: the case (1, 2, ...), candidates side by side; the margins as labelled lines.
        let width = 0.5 / cands.len() as f64;
        let x = |case: &str, cand: &str| {
            let (ci, ki) = (cases.iter().position(|c| c == case).unwrap_or(0), cands.iter().position(|c| c == cand).unwrap_or(0));
            ci as f64 + 1.0 + width * (ki as f64 - 0.5 * (cands.len() as f64 - 1.0))
        };
        let series = cands
            .iter()
            .map(|cand| Series {
                name: cand.clone(),
                points: rows.iter().filter(|r| &r.candidate == cand && r.quantity == q && r.pairs > 1).map(|r| (x(&r.case, cand), r.diff, 0.5 * (r.ci90_hi - r.ci90_lo))).collect(),
                line: false,
                hollow: false,
            })
            .collect();
        let labels = rows
            .iter()
            .filter(|r| r.quantity == q && r.pairs > 1 && r.candidate == cands[0])
            .map(|r| (x(&r.case, &r.candidate) + 0.04, r.diff, format!("{} ({}, {} seeds)", r.case, r.verdict.name(), r.pairs)))
            .collect();
        Chart {
            title: format!("{q}: candidate - baseline, mean and 90 % CI over paired seeds"),
            x_label: "case".into(),
            y_label: format!("difference in {q}"),
            series,
            hlines: vec![(margin, format!("margin +{margin}")), (-margin, format!("margin -{margin}")), (0.0, String::new())],
            labels,
            legend_at: crate::plot::LegendAt::LowerRight,
            x_range: Some((0.6, cases.len() as f64 + 0.9)),
            x_ticks: Some(cases.len()),
            ..Default::default()
        }
        .save(&out.join(format!("equivalence_{q}")))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn protocols_parse_and_apply_their_patch_on_their_base() {
        let case = &standard_cases()[0].scene;
        let p = Protocol::parse("legacy:deposit.gravity_factor=16").unwrap();
        let s = p.apply(case).unwrap();
        assert_eq!(s.deposit_gravity(), 16.0);
        assert_eq!(s.integration.dt_fraction, 0.3);
        assert_eq!(s.box_.width.value(), 0.040);
        let d = Protocol::parse("default").unwrap().apply(case).unwrap();
        assert_eq!(&d, case);
        assert!(Protocol::parse("newest").is_err());
        let e = Protocol::parse("legacy:deposit.gravity=2").unwrap().apply(case).unwrap_err().to_string();
        assert!(e.contains("deposit.gravity"), "{e}");
    }

    fn run(seed: u64, protocol: &str, porosity: f64, zl: f64) -> RunRow {
        RunRow {
            case: "c".into(),
            protocol: protocol.into(),
            seed,
            failed: String::new(),
            porosity,
            zl,
            z: 4.2,
            steps: if protocol == "b" { 100 } else { 20 },
            steps_deposit: 10,
            steps_compress: 10,
            steps_free_fall: 5,
            deposit_max_overlap_fraction: 0.01,
            wall_seconds: 1.0,
        }
    }

    #[test]
    fn comparison_pairs_by_seed_and_skips_failures() {
        let base: Vec<RunRow> = (1..=8).map(|k| run(k, "b", 0.12 + 0.003 * (k % 3) as f64, 1.4 + 0.05 * (k % 2) as f64)).collect();
        let mut cand: Vec<RunRow> = (1..=8).rev().map(|k| run(k, "c", 0.12 + 0.003 * (k % 3) as f64 + 0.0005, 1.4 + 0.05 * (k % 2) as f64)).collect();
        cand[0].failed = "stopped".into();
        let rows = compare("c", &base.iter().collect::<Vec<_>>(), &cand.iter().collect::<Vec<_>>());
        let p = rows.iter().find(|r| r.quantity == "porosity").unwrap();
        assert_eq!(p.pairs, 7);
        assert_eq!(p.failed_candidate, 1);
        assert!((p.diff - 0.0005).abs() < 1e-12, "{}", p.diff);
        assert_eq!(p.verdict, Verdict::Agree);
        assert!((p.steps_ratio - 0.2).abs() < 1e-12);
        let z = rows.iter().find(|r| r.quantity == "zl").unwrap();
        assert!(z.diff.abs() < 1e-12 && z.verdict == Verdict::Agree);
    }
}
