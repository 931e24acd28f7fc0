//! The speed-accuracy chart (`bimix tradeoff`): one case under a grid of method choices, each
//! against a converged reference of the same case.
//!
//! The reference is the case with a 6x smaller timestep (dt_fraction 0.05) and 10x tighter
//! equilibrium tolerances, over the same seeds. Every variant changes one choice from the default
//! scene; its error is |mean over seeds - reference mean| in porosity, ZL and (with a shear stage)
//! phi_max, with the standard error of that difference from the two seed spreads as its error
//! bar, and the reference's seed standard error drawn as the noise level: a variant under that
//! line is as good as the reference can tell. Cost is the mean wall time of one run. YADE and
//! LIGGGHTS runs of the same case (`--peers`) go on the chart as points of their own.
//!
//! Every run is a `prepare` folder under OUT/runs/VARIANT/seedK (reused when its scene.toml is
//! unchanged), so an interrupted study resumes; tradeoff.csv and the charts are rewritten at the end.

use crate::error::{BimixError, Result};
use crate::code::Peer;
use crate::io::read_summary;
use crate::plot::{Chart, Series};
use crate::protocol::Monitor;
use crate::scene::{units::Quantity, CaseOptions, MassConvention, Scene};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// One method choice: a family (what is varied), a label, and the change to the default scene.
pub struct Variant {
    pub family: &'static str,
    pub label: String,
    pub threads: usize,
    pub apply: Box<dyn Fn(&mut Scene) + Sync>,
}

fn variant(family: &'static str, label: impl Into<String>, apply: impl Fn(&mut Scene) + Sync + 'static) -> Variant {
    Variant { family, label: label.into(), threads: 1, apply: Box::new(apply) }
}

/// Step limits are safety bounds on simulated time, not method choices: a choice that shrinks the
/// timestep by `f` gets `f` times the steps (and `extra` for tighter tolerances).
fn more_steps(s: &mut Scene, f: f64) {
    let f = f.max(1.0);
    s.deposit.max_steps = (s.deposit.max_steps as f64 * f).ceil() as u64;
    s.compress.max_steps = (s.compress.max_steps as f64 * f).ceil() as u64;
}

/// Every stiffness x `f` (particles, walls, the 3D contact modulus), with sqrt(f) times the step budget.
pub fn scale_stiffness(s: &mut Scene, f: f64) {
    more_steps(s, f.sqrt());
    for q in [&mut s.material.kn, &mut s.material.ks, &mut s.material.wall_kn, &mut s.material.wall_ks] {
        *q = Quantity::new(q.value() * f, "N/m");
    }
    s.material.contact_modulus = Quantity::new(s.material.contact_modulus.value() * f, "Pa");
}

/// The reference: small timestep, tight equilibrium.
pub fn reference(s: &mut Scene) {
    more_steps(s, 3.0 * s.integration.dt_fraction / 0.05);
    s.integration.dt_fraction = 0.05;
    s.deposit.unbalanced_tolerance *= 0.1;
    s.compress.unbalanced_tolerance *= 0.1;
    s.compress.stress_tolerance *= 0.1;
}

/// The families of the grid (`--families` picks among these), in grid order.
pub fn families(base: &Scene) -> Vec<&'static str> {
    let mut out: Vec<&'static str> = vec![];
    for v in grid(base) {
        if v.family != "default" && !out.contains(&v.family) {
            out.push(v.family);
        }
    }
    out
}

/// Opt-in: the paper's Table 1 box (100 mm at alpha 2: 6x the disks, ~10 min per sheared seed here)
/// runs only when named in `families`; box readings belong to the deviations study.
pub const TABLE1_BOX: &str = "table 1 box";

/// The grid. `families` empty = all but the opt-in Table 1 box (only when the case has one).
pub fn variants(base: &Scene, families: &[String]) -> Vec<Variant> {
    let mut v = grid(base);
    if families.is_empty() {
        v.retain(|x| x.family != TABLE1_BOX);
    } else {
        v.retain(|x| x.family == "default" || families.iter().any(|f| f == x.family));
    }
    v
}

/// Every variant, the opt-in ones included.
fn grid(base: &Scene) -> Vec<Variant> {
    let mut v = vec![variant("default", "default", |_| {})];
    v.push(variant("protocol", "legacy protocol (bimix 0.1)", |s| {
        more_steps(s, 3.0);
        crate::studies::equivalence::legacy(s)
    }));
    for g in [1.0, 4.0, 64.0] {
        v.push(variant("gravity", format!("deposit gravity x{g}"), move |s| {
            more_steps(s, 1.0 + (s.deposit_gravity() / g).sqrt());
            s.deposit.gravity_factor = crate::scene::GravityFactor::Fixed(g)
        }));
    }
    for w in [0.0125, 0.2] {
        v.push(variant("wall speed", format!("servo wall speed {w} m/s"), move |s| {
            more_steps(s, s.compress.max_wall_speed.value() / w);
            s.compress.max_wall_speed = Quantity::new(w, "m/s")
        }));
    }
    for d in [4.0, 16.0] {
        v.push(variant("density scale", format!("compress density x{d}"), move |s| s.compress.density_scale = d));
    }
    for f in [0.1, 0.3, 0.8] {
        v.push(variant("timestep", format!("dt {f}"), move |s| {
            more_steps(s, s.integration.dt_fraction / f);
            s.integration.dt_fraction = f;
        }));
    }
    v.push(variant("tolerance", "tolerances x4", |s| {
        s.deposit.unbalanced_tolerance *= 4.0;
        s.compress.unbalanced_tolerance *= 4.0;
        s.compress.stress_tolerance *= 4.0;
    }));
    v.push(variant("tolerance", "tolerances x0.1", |s| {
        more_steps(s, 3.0);
        s.deposit.unbalanced_tolerance *= 0.1;
        s.compress.unbalanced_tolerance *= 0.1;
        s.compress.stress_tolerance *= 0.1;
    }));
    v.push(variant("stiffness", "kn x10", |s| scale_stiffness(s, 10.0)));
    v.push(variant("stiffness", "kn x100", |s| scale_stiffness(s, 100.0)));
    v.push(variant("stiffness", "kn x1000 (kN/m)", |s| scale_stiffness(s, 1000.0)));
    v.push(variant("damping", "local 0.5", |s| s.damping.local = 0.5));
    v.push(variant("damping", "local 0.9", |s| s.damping.local = 0.9));
    // With contact dashpots the wall force answers the wall's own speed (F = k d + c v), a loop
    // the PFC servo rule does not know: gain x 2 beta / dt_fraction ~ 1 at the default gain, and
    // the servo rings (the watch stops it). Both are on the chart: the default gain, and 0.2.
    v.push(variant("damping", "viscous 0.3 + local 0.1", |s| {
        s.damping.local = 0.1;
        s.damping.viscous_ratio = 0.3;
    }));
    v.push(variant("damping", "viscous 0.3 + local 0.1, servo gain 0.2", |s| {
        s.damping.local = 0.1;
        s.damping.viscous_ratio = 0.3;
        s.compress.servo_gain = 0.2;
    }));
    for k in [0.05, 0.3, 0.6] {
        v.push(variant("skin", format!("skin {k} d"), move |s| s.integration.skin_fraction = k));
    }
    let b = base.box_.width.value() * 1e3;
    for f in [0.83, 1.67] {
        let mm = (b * f).round();
        v.push(variant("box", format!("B {mm} mm"), move |s| s.box_.width = Quantity::new(mm, "mm")));
    }
    if base.dim == 2 {
        if let Some(mm) = crate::mixture::table1::box_mm(base.mixture.alpha) {
            if (mm - b).abs() > 0.5 {
                v.push(variant(TABLE1_BOX, format!("B {mm} mm (Table 1)"), move |s| s.box_.width = Quantity::new(mm, "mm")));
            }
        }
        v.push(variant("mass", "sphere-in-plane mass", |s| s.material.mass = MassConvention::Sphere));
    } else {
        v.push(variant("mass", "disk-like mass", |s| s.material.mass = MassConvention::Disk));
    }
    let mut two = variant("threads", "2 threads", |_| {});
    two.threads = 2;
    v.push(two);
    v
}

/// One row of tradeoff.csv: a variant (or the reference, or a peer code) over its seeds.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct TradeoffRow {
    pub family: String,
    pub label: String,
    pub seeds: usize,
    pub threads: usize,
    /// Mean wall time of one run (preparation, plus the shear test when asked for), s.
    pub wall_seconds: f64,
    pub steps: f64,
    pub porosity: f64,
    pub porosity_sd: f64,
    pub zl: f64,
    pub zl_sd: f64,
    pub phi_max_deg: f64,
    pub phi_max_sd: f64,
    pub err_porosity: f64,
    pub err_porosity_se: f64,
    pub err_zl: f64,
    pub err_zl_se: f64,
    pub err_phi: f64,
    pub err_phi_se: f64,
    /// On the time-error Pareto front of ZL (no other row is both faster and more accurate).
    pub pareto_zl: bool,
    pub pareto_porosity: bool,
    pub failed: String,
}

pub struct TradeoffOptions {
    pub base: Scene,
    pub seeds: u64,
    pub families: Vec<String>,
    pub shear_case: Option<u32>,
    pub peers: Vec<Peer>,
    pub out: PathBuf,
}

/// The case the chart runs unless a scene is given: 2D alpha 2, P 50 %, B 40 mm (reduced Table 6's box).
pub fn default_case() -> CaseOptions {
    CaseOptions { dim: Some(2), alpha: Some(2.0), p_percent: Some(50.0), box_mm: Some(40.0), kn: None, seed: None }
}

impl TradeoffOptions {
    /// Refuse a family the base scene does not have, or a shear case Table 2 does not have, before anything runs.
    pub fn check(&self) -> Result<()> {
        let known = families(&self.base);
        for f in &self.families {
            if !known.contains(&f.as_str()) {
                return Err(BimixError::invalid("--families", f, &format!("one of {}", known.join(", "))));
            }
        }
        if let Some(c) = self.shear_case {
            crate::protocol::shear::table2_case(c)?;
        }
        Ok(())
    }
}

/// The rows as the terminal table `bimix tradeoff` prints (one line per choice, * on the ZL Pareto front).
pub fn table_text(rows: &[TradeoffRow]) -> String {
    let mut s = format!("{:10} {:36} {:>9} {:>8} {:>9} {:>8} {:>9} {:>7}  pareto(ZL)\n", "family", "choice", "time (s)", "porosity", "err", "ZL", "err", "phi");
    for r in rows {
        s += &format!(
            "{:10} {:36} {:9.2} {:8.4} {:9.2e} {:8.3} {:9.2e} {:7.2}  {}{}\n",
            r.family,
            r.label,
            r.wall_seconds,
            r.porosity,
            r.err_porosity,
            r.zl,
            r.err_zl,
            r.phi_max_deg,
            if r.pareto_zl { "*" } else { "" },
            if r.failed.is_empty() { String::new() } else { format!(" FAILED: {}", r.failed) }
        );
    }
    s
}

struct Sample {
    wall: f64,
    steps: f64,
    porosity: f64,
    zl: f64,
    phi: f64,
}

/// The message of a failure recorded in `dir` for this same scene.
fn recorded_failure(dir: &Path, s: &Scene) -> Option<String> {
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("failed.json")).ok()?).ok()?;
    (v["scene"].as_str() == Some(s.to_toml().as_str())).then(|| format!("{} (recorded)", v["message"].as_str().unwrap_or("")))
}

/// Prepare (and shear) one seed of a scene into `dir`, reusing a finished run. A run the method
/// stops (unstable, not converged) leaves `failed.json` (its scene and message), so a resumed
/// study does not spend the time again.
fn sample(s: &Scene, dir: &Path, threads: usize, shear_case: Option<u32>, monitor: &dyn Monitor) -> Result<Sample> {
    let toml = s.to_toml();
    let failed = dir.join("failed.json");
    if !super::holds(dir, s) {
        let p = match crate::protocol::prepare::prepare(s, threads, monitor) {
            Ok(p) => p,
            Err(e @ (BimixError::Unstable { .. } | BimixError::NotConverged { .. })) => {
                let v = serde_json::json!({ "scene": toml, "message": e.to_string() });
                crate::io::write_atomic(&failed, serde_json::to_string_pretty(&v).expect("json").as_bytes())?;
                return Err(e);
            }
            Err(e) => return Err(e),
        };
        crate::io::write_prepared(dir, &p)?;
    }
    let m = read_summary(&dir.join("summary.json"))?;
    let (mut wall, mut phi) = (m.wall_seconds, f64::NAN);
    if let Some(case) = shear_case {
        let sdir = dir.join(format!("shear_case{case}"));
        let path = sdir.join("summary.json");
        if !path.exists() {
            let o = match crate::protocol::shear::shear_prepared(dir, case, None, threads, monitor) {
                Ok(o) => o,
                Err(e @ (BimixError::Unstable { .. } | BimixError::NotConverged { .. })) => {
                    let v = serde_json::json!({ "scene": toml, "message": format!("shear: {e}") });
                    crate::io::write_atomic(&failed, serde_json::to_string_pretty(&v).expect("json").as_bytes())?;
                    return Err(e);
                }
                Err(e) => return Err(e),
            };
            crate::io::write_shear(&sdir, &o)?;
        }
        let sh = crate::io::read_shear_summary(&path)?;
        wall += sh.wall_seconds;
        phi = sh.phi_max_deg;
    }
    Ok(Sample { wall, steps: m.steps as f64, porosity: m.porosity, zl: m.zl, phi })
}

fn row_of(family: &str, label: &str, threads: usize, samples: &[Sample]) -> TradeoffRow {
    let col = |f: &dyn Fn(&Sample) -> f64| crate::stats::mean_std(&samples.iter().map(f).collect::<Vec<_>>());
    let (wall, _) = col(&|x| x.wall);
    let (steps, _) = col(&|x| x.steps);
    let (porosity, porosity_sd) = col(&|x| x.porosity);
    let (zl, zl_sd) = col(&|x| x.zl);
    let (phi, phi_sd) = col(&|x| x.phi);
    TradeoffRow {
        family: family.into(),
        label: label.into(),
        seeds: samples.len(),
        threads,
        wall_seconds: wall,
        steps,
        porosity,
        porosity_sd,
        zl,
        zl_sd,
        phi_max_deg: phi,
        phi_max_sd: phi_sd,
        err_porosity: f64::NAN,
        err_porosity_se: f64::NAN,
        err_zl: f64::NAN,
        err_zl_se: f64::NAN,
        err_phi: f64::NAN,
        err_phi_se: f64::NAN,
        pareto_zl: false,
        pareto_porosity: false,
        failed: String::new(),
    }
}

fn seed_scene(base: &Scene, k: u64) -> Scene {
    let mut s = base.clone();
    s.seed = base.seed + k;
    s
}

/// Run the study; returns the rows (the reference first).
pub fn tradeoff(o: &TradeoffOptions, monitor: &dyn Monitor) -> Result<Vec<TradeoffRow>> {
    if o.seeds == 0 {
        return Err(BimixError::invalid("--seeds", 0, "need at least one seed"));
    }
    let mut rows = vec![];
    let runs = o.out.join("runs");
    let mut refs = o.base.clone();
    reference(&mut refs);
    refs.validate()?;
    let mut ref_samples = vec![];
    for k in 0..o.seeds {
        monitor.stage(&format!("reference {k}"));
        ref_samples.push(sample(&seed_scene(&refs, k), &runs.join("reference").join(format!("seed{k}")), 1, o.shear_case, monitor)?);
    }
    rows.push(row_of("reference", "reference (dt 0.05, tolerances x0.1)", 1, &ref_samples));
    for v in variants(&o.base, &o.families) {
        let mut s = o.base.clone();
        (v.apply)(&mut s);
        if let Err(e) = s.validate() {
            // A choice the scene refuses is a row of the study (say why), not its end.
            let mut r = row_of(v.family, &v.label, v.threads, &[Sample { wall: f64::NAN, steps: f64::NAN, porosity: f64::NAN, zl: f64::NAN, phi: f64::NAN }]);
            r.failed = e.to_string();
            rows.push(r);
            continue;
        }
        let slug: String = v.label.chars().map(|c| if c.is_ascii_alphanumeric() || c == '.' { c } else { '_' }).collect();
        let mut samples = vec![];
        let mut failed = String::new();
        for k in 0..o.seeds {
            monitor.stage(&format!("{} {k}", v.label));
            let (sk, dir) = (seed_scene(&s, k), runs.join(&slug).join(format!("seed{k}")));
            if let Some(m) = recorded_failure(&dir, &sk) {
                failed = m;
                break;
            }
            match sample(&sk, &dir, v.threads, o.shear_case, monitor) {
                Ok(x) => samples.push(x),
                // A choice that makes the method fail is a result of the study, not its end.
                Err(e @ (BimixError::Unstable { .. } | BimixError::NotConverged { .. })) => {
                    failed = e.to_string();
                    break;
                }
                Err(e) => return Err(e),
            }
        }
        let mut r = if samples.is_empty() { row_of(v.family, &v.label, v.threads, &[Sample { wall: f64::NAN, steps: f64::NAN, porosity: f64::NAN, zl: f64::NAN, phi: f64::NAN }]) } else { row_of(v.family, &v.label, v.threads, &samples) };
        r.failed = failed;
        rows.push(r);
    }
    if !o.peers.is_empty() {
        let spec = crate::sweep::SweepSpec::new(o.base.clone(), vec![o.base.mixture.p_percent], o.seeds)?;
        for &code in &o.peers {
            let mut samples = vec![];
            for case in spec.cases() {
                monitor.stage(&format!("{code:?} seed {}", case.seed));
                let m = crate::crosscheck::run_case_with(&spec, &o.out.join("peers"), &case, code.code(), monitor)?;
                samples.push(Sample { wall: m.wall_seconds, steps: m.steps as f64, porosity: m.porosity, zl: m.zl, phi: f64::NAN });
            }
            rows.push(row_of("peer", &format!("{} (same case, default settings)", code.name()), 1, &samples));
        }
    }
    errors(&mut rows);
    write(&rows, o)?;
    Ok(rows)
}

/// Errors against the reference (row 0) and the Pareto flags.
pub fn errors(rows: &mut [TradeoffRow]) {
    let r0 = rows[0].clone();
    let se = |sd: f64, n: usize| sd / (n as f64).sqrt();
    for r in rows.iter_mut() {
        r.err_porosity = (r.porosity - r0.porosity).abs();
        r.err_porosity_se = se(r.porosity_sd, r.seeds).hypot(se(r0.porosity_sd, r0.seeds));
        r.err_zl = (r.zl - r0.zl).abs();
        r.err_zl_se = se(r.zl_sd, r.seeds).hypot(se(r0.zl_sd, r0.seeds));
        r.err_phi = (r.phi_max_deg - r0.phi_max_deg).abs();
        r.err_phi_se = se(r.phi_max_sd, r.seeds).hypot(se(r0.phi_max_sd, r0.seeds));
    }
    let front = |rows: &[TradeoffRow], err: &dyn Fn(&TradeoffRow) -> f64, k: usize| {
        let (t, e) = (rows[k].wall_seconds, err(&rows[k]));
        let ok = |r: &TradeoffRow| r.failed.is_empty() && r.wall_seconds.is_finite() && err(r).is_finite();
        ok(&rows[k])
            && !rows.iter().enumerate().any(|(j, o)| j != k && ok(o) && o.wall_seconds <= t && err(o) <= e && (o.wall_seconds < t || err(o) < e))
    };
    for k in 1..rows.len() {
        let fz = front(&rows[1..], &|r: &TradeoffRow| r.err_zl, k - 1);
        let fp = front(&rows[1..], &|r: &TradeoffRow| r.err_porosity, k - 1);
        rows[k].pareto_zl = fz;
        rows[k].pareto_porosity = fp;
    }
}

fn write(rows: &[TradeoffRow], o: &TradeoffOptions) -> Result<()> {
    crate::io::write_csv(&o.out.join("tradeoff.csv"), rows)?;
    let s = &o.base;
    let case = format!("{}D alpha {} P {} %, B {} mm, {} seeds", s.dim, s.mixture.alpha, s.mixture.p_percent, s.box_.width.value() * 1e3, o.seeds);
    let r0 = &rows[0];
    let mut charts: Vec<(&str, &str, Box<dyn Fn(&TradeoffRow) -> (f64, f64)>, Box<dyn Fn(&TradeoffRow) -> bool>, f64)> = vec![
        ("zl", "|ZL - ZL(reference)|", Box::new(|r| (r.err_zl, r.err_zl_se)), Box::new(|r| r.pareto_zl), r0.zl_sd / (r0.seeds as f64).sqrt()),
        (
            "porosity",
            "|porosity - porosity(reference)|",
            Box::new(|r| (r.err_porosity, r.err_porosity_se)),
            Box::new(|r| r.pareto_porosity),
            r0.porosity_sd / (r0.seeds as f64).sqrt(),
        ),
    ];
    if o.shear_case.is_some() {
        charts.push(("phi", "|phi_max - phi_max(reference)| (deg)", Box::new(|r| (r.err_phi, r.err_phi_se)), Box::new(|_| false), r0.phi_max_sd / (r0.seeds as f64).sqrt()));
    }
    for (name, ylabel, err, pareto, noise) in charts {
        let mut families: Vec<&str> = vec![];
        for r in &rows[1..] {
            if !families.contains(&r.family.as_str()) {
                families.push(&r.family);
            }
        }
        // Errors of exactly zero (bit-identical results: skin, threads) sit at a floor, labelled.
        let floor = noise.max(1e-12) * 1e-2;
        let mut series: Vec<Series> = families
            .iter()
            .map(|f| Series {
                name: f.to_string(),
                points: rows[1..].iter().filter(|r| r.family == *f && r.failed.is_empty()).map(|r| (r.wall_seconds, err(r).0.max(floor), err(r).1)).collect(),
                line: false,
                hollow: *f == "peer",
            })
            .collect();
        let mut front: Vec<(f64, f64, f64)> = rows[1..].iter().filter(|r| pareto(r)).map(|r| (r.wall_seconds, err(r).0.max(floor), 0.0)).collect();
        front.sort_by(|a, b| a.0.total_cmp(&b.0));
        if !front.is_empty() {
            series.push(Series { name: "Pareto front".into(), points: front, line: true, hollow: true });
        }
        let labels = rows[1..].iter().filter(|r| r.failed.is_empty()).map(|r| (r.wall_seconds, err(r).0.max(floor), r.label.clone())).collect();
        Chart {
            title: format!("Speed against accuracy: {case}"),
            x_label: "wall time of one run, s (1 thread unless marked)".into(),
            y_label: ylabel.into(),
            series,
            hlines: vec![(noise, "seed noise (reference s.e.)".into())],
            labels,
            log_x: true,
            log_y: true,
            x_ticks: Some(14),
            legend_at: crate::plot::LegendAt::LowerRight,
            ..Default::default()
        }
        .save(&o.out.join(format!("tradeoff_{name}")))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn r(label: &str, t: f64, zl: f64, failed: bool) -> TradeoffRow {
        let mut x = row_of("f", label, 1, &[Sample { wall: t, steps: 1.0, porosity: 0.1, zl, phi: f64::NAN }]);
        if failed {
            x.failed = "stopped".into();
        }
        x
    }

    #[test]
    fn pareto_front_keeps_only_undominated_finished_choices() {
        // Reference ZL 1.0; errors: a 0.5 @ 1 s, b 0.1 @ 2 s, c 0.2 @ 3 s (dominated by b),
        // d 0.0 @ 0.5 s but failed (never on the front, whatever its numbers).
        let mut rows = vec![r("ref", 10.0, 1.0, false), r("a", 1.0, 1.5, false), r("b", 2.0, 0.9, false), r("c", 3.0, 1.2, false), r("d", 0.5, 1.0, true)];
        errors(&mut rows);
        let front: Vec<&str> = rows[1..].iter().filter(|x| x.pareto_zl).map(|x| x.label.as_str()).collect();
        assert_eq!(front, ["a", "b"]);
        assert!((rows[2].err_zl - 0.1).abs() < 1e-12);
    }

    #[test]
    fn every_variant_is_one_valid_change_of_the_default() {
        let base = Scene::for_case(None, &crate::scene::CaseOptions { dim: Some(2), alpha: Some(2.0), p_percent: Some(50.0), box_mm: Some(24.0), kn: None, seed: None }, "--").unwrap();
        let vs = variants(&base, &[]);
        assert!(vs.len() >= 20);
        let mut seen = std::collections::HashSet::new();
        for v in &vs {
            assert!(seen.insert(v.label.clone()), "duplicate label {}", v.label);
            let mut s = base.clone();
            (v.apply)(&mut s);
            if v.family != "default" && v.family != "threads" {
                assert_ne!(s.to_toml(), base.to_toml(), "{} changes nothing", v.label);
            }
            s.validate().unwrap_or_else(|e| panic!("{}: {e}", v.label));
        }
        let only: Vec<_> = variants(&base, &["skin".into()]).into_iter().map(|v| v.family).collect();
        assert_eq!(only, ["default", "skin", "skin", "skin"]);
    }
}
