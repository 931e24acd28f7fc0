//! Why the paper's thresholds sit lower than bimix (and YADE, LIGGGHTS) put them: every open
//! reading of the paper measured on the same seeds (`bimix deviations`).
//!
//! Two kinds of reading:
//! - a **run** reading changes the scene (stiffness, friction in the preparation, the size
//!   distribution, the 2D mass, the box) and needs its own sweeps, under OUT/runs/READING/;
//! - a **count** reading changes only how the finished packings are counted (pairs within a gap
//!   of each other, counted inside the measurement circle, without rattlers): it is recomputed from
//!   every run reading's particles.csv, so every run x count combination comes for free.
//!
//! Each reading reports Z at alpha = 1 (where ZL = Z x_L, so the paper's PLm = 41 % implies
//! Z = 2 / 0.41 = 4.9 in 2D and its PL = 41 % implies Z = 3 / 0.41 = 7.3 in 3D) and the
//! thresholds, read as Tables 6-7 read them (the mean ZL(P) curve crossing the level, the spread
//! over seeds of each seed's crossing). Finished cases are reused: the study resumes, and a
//! reading not asked for this time is reported if its sweeps are complete on disk.

use crate::analysis::tables::{geometry, paper_p_grid, Scale};
use crate::analysis::thresholds::crossing;
use crate::error::{BimixError, Result};
use crate::io::{read_particles, write_atomic};
use crate::record::Summary;
use crate::measure::recount::Packing;
use crate::model::Kind;
use crate::paper;
use crate::protocol::Silent;
use crate::scene::{units::Quantity, MassConvention, Scene};
use crate::stats::mean_std;
use crate::sweep::curves::zl_levels;
use crate::sweep::{run_sweeps, SweepSpec};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// A mixture the study sweeps over P: dimension, alpha, box (mm), circle clearance (DL).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mixture {
    pub dim: u32,
    pub alpha: f64,
    pub box_mm: f64,
    pub clearance: f64,
}

impl Mixture {
    fn reduced(dim: u32, alpha: f64) -> Mixture {
        let (box_mm, clearance) = geometry(if dim == 2 { 6 } else { 7 }, alpha, Scale::Reduced);
        Mixture { dim, alpha, box_mm, clearance }
    }
    fn label(&self) -> String {
        format!("{}d_alpha{}_b{}", self.dim, self.alpha, self.box_mm)
    }
}

/// Which mixtures a run reading covers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Scope {
    /// 2D alpha 1, 2, 5 and 3D alpha 1, 1.4 in Tables 6-7's reduced boxes.
    All,
    /// 2D alpha 1 only: for the readings whose timestep is 32x (kN/m) or 39x (2D sphere mass) shorter.
    TwoDAlphaOne,
    /// alpha = 1 only, 2D and 3D (Z, and the alpha-1 thresholds): for readings too costly for all.
    AlphaOne,
    /// 2D alpha 1 and 2 in Table 1's boxes (50 and 100 mm).
    Table1Boxes,
}

impl Scope {
    pub fn mixtures(self) -> Vec<Mixture> {
        let all = vec![
            Mixture::reduced(2, 1.0),
            Mixture::reduced(2, 2.0),
            Mixture::reduced(2, 5.0),
            Mixture::reduced(3, 1.0),
            Mixture::reduced(3, 1.4),
        ];
        match self {
            Scope::All => all,
            Scope::TwoDAlphaOne => all.into_iter().filter(|m| m.dim == 2 && m.alpha == 1.0).collect(),
            Scope::AlphaOne => all.into_iter().filter(|m| m.alpha == 1.0).collect(),
            Scope::Table1Boxes => [1.0, 2.0]
                .iter()
                .map(|&a| Mixture { dim: 2, alpha: a, box_mm: geometry(6, a, Scale::Paper).0, clearance: 4.0 })
                .collect(),
        }
    }
}

/// A reading that changes the scene: its own sweeps.
pub struct RunReading {
    pub name: &'static str,
    pub what: &'static str,
    pub scope: Scope,
    /// At most this many seeds (the costly readings), whatever --seeds says.
    pub seed_cap: Option<u64>,
    pub apply: fn(&mut Scene),
}

/// Every run reading, in report order (`--readings` picks among the names).
pub fn run_readings() -> Vec<RunReading> {
    fn r(name: &'static str, what: &'static str, scope: Scope, seed_cap: Option<u64>, apply: fn(&mut Scene)) -> RunReading {
        RunReading { name, what, scope, seed_cap, apply }
    }
    vec![
        r("default", "bimix's reading: N/m, frictionless preparation, uniform +-12.5 %, disk mass, reduced boxes", Scope::All, None, |_| {}),
        r("kn_x10", "every stiffness x10", Scope::All, None, |s| crate::studies::tradeoff::scale_stiffness(s, 10.0)),
        r("kn_x100", "every stiffness x100", Scope::AlphaOne, Some(2), |s| crate::studies::tradeoff::scale_stiffness(s, 100.0)),
        r("kn_per_mm", "Table 3's stiffness read as kN/m (x1000)", Scope::TwoDAlphaOne, Some(2), |s| {
            crate::studies::tradeoff::scale_stiffness(s, 1000.0)
        }),
        r("friction_servo", "Table 2 case 2 (f = 1) during the servo stage", Scope::All, None, |s| s.compress.friction_case = 2),
        r("friction_after", "Table 2 case 2 switched on after the frictionless servo, equilibrium again", Scope::All, None, |s| {
            s.compress.friction_case = 2;
            s.compress.friction_after_servo = true;
        }),
        r("size_sd", "12.5 % read as the standard deviation of the uniform sizes (half-width 21.65 %)", Scope::All, None, |s| {
            s.mixture.deviation = 0.125 * 3f64.sqrt()
        }),
        r("size_mass_uniform", "12.5 % as the bounds of a straight mass-passing curve (one reading of Fig. 2)", Scope::All, None, |s| {
            s.mixture.distribution = crate::scene::SizeShape::MassUniform
        }),
        r("size_normal", "12.5 % as the bounds of a normal of sd 6.25 % cut at +-2 sd", Scope::All, None, |s| {
            s.mixture.distribution = crate::scene::SizeShape::Normal
        }),
        r("mass_sphere", "2D mass of a sphere held in the plane instead of a unit-thickness disk", Scope::TwoDAlphaOne, Some(2), |s| s.material.mass = MassConvention::Sphere),
        r("box_table1", "Table 1's boxes (alpha 1: 50 mm, alpha 2: 100 mm), circle 4 DL from the walls", Scope::Table1Boxes, None, |_| {}),
    ]
}

/// A reading of how a finished packing is counted.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Count {
    /// Overlap > 0 over the whole sample (the paper's definition, bimix's default).
    Overlap,
    /// Pairs whose surfaces are within this fraction of DS (PFC's contact objects).
    Gap(f64),
    /// Only the particles inside the measurement circle / sphere.
    Circle,
    /// Rattlers removed (fewer than d + 1 contacts, recursively).
    NoRattlers,
}

impl Count {
    pub fn all() -> Vec<Count> {
        vec![Count::Overlap, Count::Gap(0.001), Count::Gap(0.01), Count::Gap(0.05), Count::Gap(0.10), Count::Circle, Count::NoRattlers]
    }
    pub fn name(&self) -> String {
        match self {
            Count::Overlap => "overlap".into(),
            Count::Gap(g) => format!("gap {}% DS", g * 100.0),
            Count::Circle => "in circle".into(),
            Count::NoRattlers => "no rattlers".into(),
        }
    }
}

/// One finished case under every count reading: (Z, ZL) per `Count::all()` entry.
#[derive(Clone, Debug)]
struct Counted {
    p_percent: f64,
    seed: u64,
    z_zl: Vec<(f64, f64)>,
    /// The case's own wall time (s), for the cost column.
    wall_seconds: f64,
}

/// Count the finished case in `dir` whose summary is `sum` under every count reading.
fn count_case(dir: &Path, sum: &Summary) -> Result<Counted> {
    let rows = read_particles(&dir.join("particles.csv"))?;
    let kind: Vec<Kind> = rows.iter().map(|r| r.kind).collect();
    let radius: Vec<f64> = rows.iter().map(|r| r.radius).collect();
    let pos: Vec<[f64; 3]> = rows.iter().map(|r| [r.x, r.y, r.z.unwrap_or(0.0)]).collect();
    let dim = sum.dim as usize;
    let (width, height) = (sum.box_mm * 1e-3, sum.sample_height_mm * 1e-3);
    let packing = Packing { dim, kind: &kind, radius: &radius, pos: &pos, width, height };
    let ds = crate::scene::Scene::from_toml(&crate::io::read_text(&dir.join("scene.toml"))?)?.mixture.d_small.value();
    let mut centre = [0.5 * width; 3];
    centre[dim - 1] = 0.5 * height;
    if dim == 2 {
        centre[2] = 0.0;
    }
    let z_zl = Count::all()
        .iter()
        .map(|c| match c {
            Count::Overlap => (sum.z, sum.zl),
            Count::Gap(g) => {
                let k = packing.coordination_within(g * ds, dim as u32 + 1);
                (k.z, k.zl)
            }
            Count::Circle => packing.coordination_inside(0.0, centre, sum.measure_radius_mm * 1e-3),
            Count::NoRattlers => (sum.z_nr, sum.zl_nr),
        })
        .collect();
    Ok(Counted { p_percent: sum.p_percent, seed: sum.seed, z_zl, wall_seconds: sum.wall_seconds })
}

/// One number of the report: a reading's value against the paper's.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    pub run: String,
    pub count: String,
    pub quantity: String,
    pub dim: u32,
    pub alpha: f64,
    pub box_mm: f64,
    pub paper: Option<f64>,
    /// From the mean curve (thresholds) or the mean over seeds (Z).
    pub value: Option<f64>,
    pub seed_std: Option<f64>,
    pub seeds: usize,
    /// value - paper (percentage points for thresholds).
    pub distance: Option<f64>,
}

/// The paper's value of a quantity: thresholds from Tables 6-7; Z at alpha 1 as their PL implies.
fn paper_value(quantity: &str, dim: u32, alpha: f64) -> Option<f64> {
    let (lv_l, _) = zl_levels(dim);
    if dim == 2 {
        let t = paper::table6().ok()?;
        match quantity {
            "Z" => paper::lookup(&t.alpha, &t.plm_zl2, 1.0).map(|p| lv_l / (p / 100.0)),
            "PL" => paper::lookup(&t.alpha, &t.plm_zl2, alpha),
            _ => paper::lookup(&t.alpha, &t.psm_zl1, alpha),
        }
    } else {
        let t = paper::table7().ok()?;
        match quantity {
            "Z" => paper::lookup(&t.alpha, &t.p_zl3, 1.0).map(|p| lv_l / (p / 100.0)),
            "PL" => paper::lookup(&t.alpha, &t.p_zl3, alpha),
            _ => paper::lookup(&t.alpha, &t.p_zl15, alpha),
        }
    }
}

/// Z (alpha 1 only), PL and PS of one mixture's counted cases under count reading `k`.
fn rows_for(run: &str, m: &Mixture, cases: &[Counted], k: usize) -> Vec<Row> {
    let count = Count::all()[k].name();
    let mut seeds: Vec<u64> = cases.iter().map(|c| c.seed).collect();
    seeds.sort();
    seeds.dedup();
    let curve = |seed: Option<u64>| -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let mut ps: Vec<f64> = cases.iter().map(|c| c.p_percent).collect();
        ps.sort_by(|a, b| a.partial_cmp(b).unwrap());
        ps.dedup();
        let mut out = (vec![], vec![], vec![]);
        for p in ps {
            let g: Vec<&Counted> = cases.iter().filter(|c| c.p_percent == p && seed.map_or(true, |s| c.seed == s)).collect();
            if g.is_empty() {
                continue;
            }
            out.0.push(p);
            out.1.push(mean_std(&g.iter().map(|c| c.z_zl[k].0).collect::<Vec<_>>()).0);
            out.2.push(mean_std(&g.iter().map(|c| c.z_zl[k].1).collect::<Vec<_>>()).0);
        }
        out
    };
    let row = |quantity: &str, value: Option<f64>, per_seed: &[f64]| {
        let paper = paper_value(quantity, m.dim, m.alpha);
        Row {
            run: run.into(),
            count: count.clone(),
            quantity: quantity.into(),
            dim: m.dim,
            alpha: m.alpha,
            box_mm: m.box_mm,
            paper,
            value,
            seed_std: (per_seed.len() > 1).then(|| mean_std(per_seed).1),
            seeds: per_seed.len(),
            distance: value.zip(paper).map(|(v, p)| v - p),
        }
    };
    let mut out = vec![];
    if m.alpha == 1.0 {
        // Z does not depend on P at alpha 1 (one size class): the mean over each seed's packings
        // with particles, then over seeds.
        let per_seed: Vec<f64> = seeds
            .iter()
            .map(|&s| mean_std(&cases.iter().filter(|c| c.seed == s).map(|c| c.z_zl[k].0).collect::<Vec<_>>()).0)
            .collect();
        out.push(row("Z", Some(mean_std(&per_seed).0), &per_seed));
    }
    let (lv_l, lv_s) = zl_levels(m.dim);
    let (p, _, zl) = curve(None);
    for (q, level) in [("PL", lv_l), ("PS", lv_s)] {
        let per_seed: Vec<f64> = seeds
            .iter()
            .filter_map(|&s| {
                let (p, _, zl) = curve(Some(s));
                crossing(&p, &zl, level)
            })
            .collect();
        out.push(row(q, crossing(&p, &zl, level), &per_seed));
    }
    out
}

pub struct Options {
    pub out: PathBuf,
    pub seeds: u64,
    /// Run readings to run now (empty = all); others are reported when complete on disk.
    pub readings: Vec<String>,
    pub jobs: usize,
}

/// The sweep of mixture `m` under a run reading with `seeds` seeds.
fn sweep_spec(r: &RunReading, m: &Mixture, seeds: u64) -> Result<SweepSpec> {
    let mut s = Scene::default_for(m.dim, m.alpha, 0.0);
    s.box_.width = Quantity::new(m.box_mm, "mm");
    s.measure.clearance_large_diameters = m.clearance;
    (r.apply)(&mut s);
    SweepSpec::new(s, paper_p_grid(), r.seed_cap.map_or(seeds, |c| c.min(seeds)))
}

fn sweep_dir(out: &Path, r: &RunReading, m: &Mixture) -> PathBuf {
    out.join("runs").join(r.name).join(m.label())
}

pub struct Outcome {
    pub rows: Vec<Row>,
    pub markdown: String,
    pub wall_seconds: f64,
}

/// Run the asked readings (resuming), then count every complete reading and write
/// deviations.md, deviations.csv (every run x count x quantity) and the chart.
pub fn run(o: &Options) -> Result<Outcome> {
    let t0 = Instant::now();
    let all = run_readings();
    for name in &o.readings {
        if !all.iter().any(|r| r.name == name) {
            let names: Vec<&str> = all.iter().map(|r| r.name).collect();
            return Err(BimixError::invalid("--readings", name, &format!("known readings: {}", names.join(", "))));
        }
    }
    if o.seeds == 0 {
        return Err(BimixError::invalid("--seeds", 0, "need at least one seed"));
    }
    let asked = |r: &RunReading| o.readings.is_empty() || o.readings.iter().any(|n| n == r.name);
    // Every asked reading's sweeps in one queue, the slowest cases first.
    let mut specs: Vec<(SweepSpec, PathBuf)> = vec![];
    for r in all.iter().filter(|r| asked(r)) {
        for m in r.scope.mixtures() {
            specs.push((sweep_spec(r, &m, o.seeds)?, sweep_dir(&o.out, r, &m)));
        }
    }
    let refs: Vec<(&SweepSpec, &Path)> = specs.iter().map(|(s, d)| (s, d.as_path())).collect();
    run_sweeps(&refs, o.jobs, 1, "deviations", &Silent)?;

    // Count every reading whose sweeps are complete (asked now or run before).
    let mut rows = vec![];
    let mut complete: Vec<&RunReading> = vec![];
    let mut cost: Vec<(&str, u64, usize, f64)> = vec![];
    for r in &all {
        let mut per_mixture = vec![];
        let mut seeds = 0;
        for m in r.scope.mixtures() {
            let dir = sweep_dir(&o.out, r, &m);
            let Ok(spec) = SweepSpec::load(&dir) else { break };
            seeds = spec.seeds;
            let cases = spec.cases();
            let done: Vec<(PathBuf, Summary)> =
                cases.iter().filter_map(|c| spec.finished(&dir, c).ok().flatten().map(|sum| (spec.case_dir(&dir, c), sum))).collect();
            if done.len() < cases.len() {
                break;
            }
            let counted: Vec<Counted> = done.iter().map(|(d, sum)| count_case(d, sum)).collect::<Result<_>>()?;
            per_mixture.push((m, counted));
        }
        if per_mixture.len() < r.scope.mixtures().len() {
            continue;
        }
        complete.push(r);
        let cases: Vec<&Counted> = per_mixture.iter().flat_map(|(_, c)| c.iter()).collect();
        cost.push((r.name, seeds, cases.len(), cases.iter().map(|c| c.wall_seconds).sum()));
        for k in 0..Count::all().len() {
            for (m, counted) in &per_mixture {
                rows.extend(rows_for(r.name, m, counted, k));
            }
        }
    }
    let wall_seconds = t0.elapsed().as_secs_f64();
    let markdown = render(&rows, &complete, &cost, o, wall_seconds);
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in &rows {
        w.serialize(r).map_err(|e| BimixError::Input { what: "deviations.csv".into(), detail: e.to_string() })?;
    }
    write_atomic(&o.out.join("deviations.csv"), &w.into_inner().expect("in memory"))?;
    write_atomic(&o.out.join("deviations.md"), markdown.as_bytes())?;
    chart(&rows, &o.out)?;
    Ok(Outcome { rows, markdown, wall_seconds })
}

/// The columns of the report: (quantity, dim, alpha) with a short header.
fn columns() -> Vec<(&'static str, u32, f64, String)> {
    vec![
        ("Z", 2, 1.0, "Z 2D a1".into()),
        ("Z", 3, 1.0, "Z 3D a1".into()),
        ("PL", 2, 1.0, "PLm a1".into()),
        ("PL", 2, 2.0, "PLm a2".into()),
        ("PL", 2, 5.0, "PLm a5".into()),
        ("PS", 2, 1.0, "PSm a1".into()),
        ("PS", 2, 2.0, "PSm a2".into()),
        ("PS", 2, 5.0, "PSm a5".into()),
        ("PL", 3, 1.4, "PL 3D a1.4".into()),
        ("PS", 3, 1.4, "PS 3D a1.4".into()),
    ]
}

fn find<'a>(rows: &'a [Row], run: &str, count: &str, q: &str, dim: u32, alpha: f64) -> Option<&'a Row> {
    rows.iter().find(|r| r.run == run && r.count == count && r.quantity == q && r.dim == dim && r.alpha == alpha)
}

/// Mean |value - paper| over the thresholds a reading has (points).
fn mean_distance(rows: &[Row], run: &str, count: &str) -> Option<f64> {
    let d: Vec<f64> = rows
        .iter()
        .filter(|r| r.run == run && r.count == count && r.quantity != "Z")
        .filter_map(|r| r.distance.map(f64::abs))
        .collect();
    (!d.is_empty()).then(|| d.iter().sum::<f64>() / d.len() as f64)
}

fn cell(r: Option<&Row>) -> String {
    match r.and_then(|r| r.value.map(|v| (v, r))) {
        None => "-".into(),
        Some((v, r)) => {
            let prec = if r.quantity == "Z" { 2 } else { 1 };
            let sd = r.seed_std.map(|s| format!(" ±{s:.prec$}")).unwrap_or_default();
            let d = r.distance.map(|d| format!(" ({d:+.prec$})")).unwrap_or_default();
            format!("{v:.prec$}{sd}{d}")
        }
    }
}

fn render(rows: &[Row], complete: &[&RunReading], cost: &[(&str, u64, usize, f64)], o: &Options, wall_seconds: f64) -> String {
    let mut md = String::new();
    let cols = columns();
    let _ = writeln!(md, "# Deviations: each reading of the paper against its Tables 6-7\n");
    let _ = writeln!(
        md,
        "Values: mean ± seed standard deviation (distance to the paper). Thresholds (% by mass) are read as Tables 6-7 \
         read them: the mean ZL(P) curve (P = 0, 10, ..., 100 %) crossing ZL = 2 (PLm) and 1 (PSm) in 2D, 3 (PL) and \
         1.5 (PS) in 3D. Z at alpha 1 is the mean over every packing of a seed (it does not depend on P there), then \
         over seeds; the paper's Z is the one its PL at alpha 1 implies (ZL = Z x_L): 2 / 0.41 in 2D, 3 / 0.41 in 3D. \
         Mean distance: the mean |bimix - paper| over the thresholds the reading covers.\n"
    );
    let header = |md: &mut String, first: &str| {
        let names: Vec<&str> = cols.iter().map(|c| c.3.as_str()).collect();
        let _ = writeln!(md, "| {first} | {} | mean distance |", names.join(" | "));
        let _ = writeln!(md, "|---|{}---|", "---|".repeat(cols.len()));
    };
    let paper_row = |md: &mut String| {
        let cells: Vec<String> = cols
            .iter()
            .map(|(q, d, a, _)| paper_value(q, *d, *a).map(|v| if *q == "Z" { format!("{v:.2}") } else { format!("{v:.0}") }).unwrap_or("-".into()))
            .collect();
        let _ = writeln!(md, "| **paper** | {} | |", cells.join(" | "));
    };
    let line = |md: &mut String, label: &str, run: &str, count: &str| {
        let cells: Vec<String> = cols.iter().map(|(q, d, a, _)| cell(find(rows, run, count, q, *d, *a))).collect();
        let dist = mean_distance(rows, run, count).map(|d| format!("{d:.1}")).unwrap_or("-".into());
        let _ = writeln!(md, "| {label} | {} | {dist} |", cells.join(" | "));
    };
    let overlap = Count::Overlap.name();
    let _ = writeln!(md, "## One reading at a time\n");
    header(&mut md, "reading");
    paper_row(&mut md);
    for r in complete {
        line(&mut md, &format!("{} ({})", r.name, r.what), r.name, &overlap);
    }
    if complete.iter().any(|r| r.name == "default") {
        for c in Count::all().iter().skip(1) {
            line(&mut md, &format!("count: {}", c.name()), "default", &c.name());
        }
    }
    let _ = writeln!(md, "\n## Every run reading under every count reading (mean distance to the paper, points; Z at alpha 1 2D / 3D)\n");
    let counts = Count::all();
    let names: Vec<String> = counts.iter().map(|c| c.name()).collect();
    let _ = writeln!(md, "| run reading | {} |", names.join(" | "));
    let _ = writeln!(md, "|---|{}", "---|".repeat(counts.len()));
    for r in complete {
        let cells: Vec<String> = counts
            .iter()
            .map(|c| {
                let n = c.name();
                let d = mean_distance(rows, r.name, &n).map(|d| format!("{d:.1}")).unwrap_or("-".into());
                let z = |dim| find(rows, r.name, &n, "Z", dim, 1.0).and_then(|x| x.value).map(|v| format!("{v:.2}")).unwrap_or("-".into());
                format!("{d} ({} / {})", z(2), z(3))
            })
            .collect();
        let _ = writeln!(md, "| {} | {} |", r.name, cells.join(" | "));
    }
    let _ = writeln!(md, "\n## What each run reading cost (the cases' own wall times, one core each)\n");
    let _ = writeln!(md, "| run reading | seeds | cases | case time (s) | per case (s) |");
    let _ = writeln!(md, "|---|---|---|---|---|");
    for (name, seeds, n, t) in cost {
        let _ = writeln!(md, "| {name} | {seeds} | {n} | {t:.0} | {:.1} |", t / (*n).max(1) as f64);
    }
    let missing: Vec<&str> = run_readings().iter().map(|r| r.name).filter(|n| !complete.iter().any(|c| c.name == *n)).collect();
    if !missing.is_empty() {
        let _ = writeln!(md, "\nNot (yet) complete in this folder: {}.", missing.join(", "));
    }
    let _ = writeln!(
        md,
        "\nSeeds: at most {} per point (each reading's count above; a sweep grows its seeds in place when asked for more). Mixtures: 2D alpha 1, 2, 5 in B = 25, 40, 50 mm; \
         3D alpha 1, 1.4 in B = 9, 13 mm (Tables 6-7's reduced boxes); kn_x100 covers alpha 1 only (10x the steps), \
         kn_per_mm 2D alpha 1 only (32x), mass_sphere 2D alpha 1 only (a 1 mm sphere weighs 1/1500 of a unit-thickness disk: \
         39x the steps), box_table1 2D alpha 1 and 2 only (the other cells: not run). This call: {wall_seconds:.0} s.",
        o.seeds
    );
    md
}

/// One row per reading (run readings under the overlap count, then the default run under each
/// count reading), the distance of each threshold to the paper on x (points; bars: seed std):
/// which readings bring which thresholds to the paper's (x = 0).
fn chart(rows: &[Row], out: &Path) -> Result<()> {
    use crate::plot::{Chart, LegendAt, Series};
    let overlap = Count::Overlap.name();
    let mut lines: Vec<(String, String, String)> = vec![];
    for r in run_readings() {
        lines.push((r.name.to_string(), overlap.clone(), r.name.to_string()));
    }
    for c in Count::all().iter().skip(1) {
        lines.push(("default".into(), c.name(), format!("count: {}", c.name())));
    }
    lines.retain(|(run, count, _)| rows.iter().any(|r| &r.run == run && &r.count == count));
    if lines.is_empty() {
        return Ok(());
    }
    let groups: [(&str, u32, &str); 4] = [("PL", 2, "PLm 2D (alpha 1, 2, 5)"), ("PS", 2, "PSm 2D (alpha 1, 2, 5)"), ("PL", 3, "PL 3D (alpha 1.4)"), ("PS", 3, "PS 3D (alpha 1.4)")];
    let n = lines.len();
    let mut series = vec![];
    let mut labels = vec![];
    for (g, (q, dim, name)) in groups.iter().enumerate() {
        let mut pts = vec![];
        for (k, (run, count, _)) in lines.iter().enumerate() {
            let y = (n - k) as f64 + 0.15 * (g as f64 - 1.5);
            for r in rows.iter().filter(|r| &r.run == run && &r.count == count && r.quantity == *q && r.dim == *dim) {
                if *dim == 3 && r.alpha != 1.4 {
                    continue;
                }
                if let Some(d) = r.distance {
                    pts.push((d, y, r.seed_std.unwrap_or(0.0)));
                }
            }
        }
        series.push(Series { name: name.to_string(), points: pts, line: false, hollow: g >= 2 });
    }
    // Labels just right of the plotted points; the legend in the empty space left of the paper's line.
    let right = series.iter().flat_map(|s| s.points.iter().map(|p| p.0 + p.2)).fold(0.0f64, f64::max);
    for (k, (_, _, label)) in lines.iter().enumerate() {
        labels.push((right + 0.5, (n - k) as f64, label.clone()));
    }
    Chart {
        title: "Distance of each threshold to the paper's, per reading (bars: seed std)".into(),
        x_label: "bimix - paper (percentage points)".into(),
        y_label: "reading (labelled at the right)".into(),
        series,
        labels,
        vlines: vec![(0.0, "paper".into())],
        legend_at: LegendAt::UpperLeft,
        x_range: Some((-32.0, right + 12.0)),
        x_errors: true,
        ..Default::default()
    }
    .save(&out.join("deviations"))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Synthetic counted cases: ZL = slope x P (seed-dependent slope), Z = 4 + 0.1 seed.
    fn cases(slopes: &[f64]) -> Vec<Counted> {
        let mut v = vec![];
        for (s, &k) in slopes.iter().enumerate() {
            for p in paper_p_grid() {
                let z = 4.0 + 0.1 * s as f64;
                v.push(Counted { p_percent: p, seed: s as u64, z_zl: vec![(z, k * p); Count::all().len()], wall_seconds: 1.0 });
            }
        }
        v
    }

    #[test]
    fn thresholds_are_the_mean_curves_crossings_with_per_seed_spread() {
        // Slopes 0.04 and 0.05 per %: per seed ZL = 2 at P = 50 and 40, ZL = 1 at 25 and 20; the
        // mean curve 0.045 P crosses 2 at 44.4 %.
        let m = Mixture::reduced(2, 1.0);
        let rows = rows_for("default", &m, &cases(&[0.04, 0.05]), 0);
        let get = |q: &str| rows.iter().find(|r| r.quantity == q).unwrap();
        let pl = get("PL");
        assert!((pl.value.unwrap() - 2.0 / 0.045).abs() < 1e-9);
        assert!((pl.seed_std.unwrap() - (50.0f64 - 40.0).abs() / 2f64.sqrt()).abs() < 1e-9);
        assert_eq!(pl.paper, Some(41.0));
        assert!((pl.distance.unwrap() - (2.0 / 0.045 - 41.0)).abs() < 1e-9);
        assert!((get("PS").value.unwrap() - 1.0 / 0.045).abs() < 1e-9);
        let z = get("Z");
        assert!((z.value.unwrap() - 4.05).abs() < 1e-12 && z.seeds == 2);
        assert!((z.paper.unwrap() - 2.0 / 0.41).abs() < 1e-12, "Z the paper's PLm at alpha 1 implies");
        // Only alpha 1 reports Z; 3D reads its own levels (3 and 1.5).
        let rows = rows_for("default", &Mixture::reduced(3, 1.4), &cases(&[0.06]), 0);
        assert!(rows.iter().all(|r| r.quantity != "Z"));
        assert!((rows.iter().find(|r| r.quantity == "PL").unwrap().value.unwrap() - 50.0).abs() < 1e-9);
    }

    #[test]
    fn every_reading_makes_a_valid_scene() {
        for r in run_readings() {
            for m in r.scope.mixtures() {
                let spec = sweep_spec(&r, &m, 3).unwrap_or_else(|e| panic!("{}: {e}", r.name));
                assert_eq!(spec.seeds, r.seed_cap.map_or(3, |c| c.min(3)));
            }
        }
    }
}
