//! Where a case's steps go (`bimix steps`): the demo's two cases prepared under the legacy and
//! the default protocol with every stage traced (unbalanced ratio, floating fraction, top speed,
//! pile top, wall stress at each check), and what each stage criterion costs: the step at which
//! it first held on its own, against the step at which the stage ended.
//!
//! Output: OUT/CASE/PROTOCOL/{trace.csv, prepare outputs}, OUT/steps.md and steps.csv, and a
//! chart per case and protocol (OUT/trace_CASE_PROTOCOL.png/svg).

use crate::error::{BimixError, Result};
use crate::plot::{Chart, Series};
use crate::protocol::{Probe, Silent, Trace};
use crate::scene::{units::Quantity, Scene};
use crate::studies::equivalence::Protocol;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

/// The demo's cases: 2D alpha 2 P 50 % B 40 mm, 3D alpha 1.4 P 50 % (default box).
pub fn demo_cases() -> Vec<(String, Scene)> {
    let mut a = Scene::default_for(2, 2.0, 50.0);
    a.box_.width = Quantity::new(40.0, "mm");
    let b = Scene::default_for(3, 1.4, 50.0);
    vec![("2d_alpha2_p50".into(), a), ("3d_alpha1.4_p50".into(), b)]
}

/// One line of steps.csv.
#[derive(Clone, Debug, Serialize)]
pub struct StepAccount {
    pub case: String,
    pub protocol: String,
    pub particles: usize,
    pub dt_s: f64,
    pub steps_free_fall: u64,
    pub steps_deposit: u64,
    pub steps_compress: u64,
    pub deposit_over_free_fall: f64,
    /// First check at which each deposition criterion held on its own (None: never).
    pub deposit_ratio_met: Option<u64>,
    pub deposit_floating_met: Option<u64>,
    /// First check with the pile top within one small diameter of where the deposition left it.
    pub deposit_pile_within_d: Option<u64>,
    pub compress_stress_met: Option<u64>,
    pub compress_ratio_met: Option<u64>,
    pub porosity: f64,
    pub zl: f64,
    pub z: f64,
    pub wall_seconds: f64,
}

fn first(rows: &[&Probe], ok: impl Fn(&Probe) -> bool) -> Option<u64> {
    rows.iter().find(|p| ok(p)).map(|p| p.step)
}

/// The trace with the deposit's phases (a settling schedule traces fall, settle and back as stages
/// of their own, each counted from its start) as one stage "deposit" counted from its start.
fn one_deposit(trace: &[Probe]) -> Vec<Probe> {
    let (mut out, mut offset, mut phase, mut phase_last) = (vec![], 0, String::new(), 0);
    for p in trace {
        let mut q = p.clone();
        if p.stage.starts_with("deposit") {
            if p.stage != phase {
                offset += phase_last;
                phase = p.stage.clone();
            }
            phase_last = p.step;
            q.step += offset;
            q.stage = "deposit".into();
        }
        out.push(q);
    }
    out
}

fn account(case: &str, protocol: &str, s: &Scene, trace: &[Probe], m: &crate::record::Summary) -> StepAccount {
    let trace = one_deposit(trace);
    let dep: Vec<&Probe> = trace.iter().filter(|p| p.stage == "deposit").collect();
    let cmp: Vec<&Probe> = trace.iter().filter(|p| p.stage == "compress").collect();
    let final_top = dep.last().map_or(f64::NAN, |p| p.pile_top_m);
    let target = s.compress.target_stress.value();
    StepAccount {
        case: case.into(),
        protocol: protocol.into(),
        particles: m.n_small + m.n_large,
        dt_s: m.dt_s,
        steps_free_fall: m.steps_free_fall,
        steps_deposit: m.steps_deposit,
        steps_compress: m.steps_compress,
        deposit_over_free_fall: m.steps_deposit as f64 / m.steps_free_fall as f64,
        deposit_ratio_met: first(&dep, |p| p.unbalanced_ratio < s.deposit.unbalanced_tolerance),
        deposit_floating_met: first(&dep, |p| p.floating_fraction <= s.deposit.max_floating_fraction),
        deposit_pile_within_d: first(&dep, |p| (p.pile_top_m - final_top).abs() < s.mixture.d_small.value()),
        compress_stress_met: first(&cmp, |p| (p.wall_stress_pa - target).abs() / target < s.compress.stress_tolerance),
        compress_ratio_met: first(&cmp, |p| p.unbalanced_ratio < s.compress.unbalanced_tolerance),
        porosity: m.porosity,
        zl: m.zl,
        z: m.z,
        wall_seconds: m.wall_seconds,
    }
}

fn chart(trace: &[Probe], title: &str, stem: &Path) -> Result<()> {
    let trace = &one_deposit(trace);
    let dep_end = trace.iter().filter(|p| p.stage == "deposit").map(|p| p.step).max().unwrap_or(0);
    let x = |p: &Probe| (if p.stage == "deposit" { p.step } else { dep_end + p.step }) as f64;
    let vmax = trace.iter().map(|p| p.max_speed_m_s).fold(0.0, f64::max).max(1e-300);
    let series = |name: &str, f: &dyn Fn(&Probe) -> f64| Series {
        name: name.into(),
        points: trace.iter().map(|p| (x(p), f(p), 0.0)).filter(|q| q.1 > 0.0 && q.1.is_finite()).collect(),
        line: true,
        hollow: false,
    };
    let c = Chart {
        title: title.into(),
        x_label: "step (deposit, then compress)".into(),
        y_label: "criterion value".into(),
        series: vec![
            series("unbalanced force ratio", &|p| p.unbalanced_ratio),
            series("floating fraction", &|p| p.floating_fraction),
            series("top speed / its maximum", &|p| p.max_speed_m_s / vmax),
        ],
        vlines: vec![(dep_end as f64, "deposit | compress".into())],
        log_y: true,
        ..Default::default()
    };
    c.save(stem)
}

/// Run (or reuse) the traced cases and write the account.
pub fn run(out: &Path, protocols: &[Protocol]) -> Result<Vec<StepAccount>> {
    let mut rows = vec![];
    for (case, base) in demo_cases() {
        for proto in protocols {
            let s = proto.apply(&base)?;
            let dir = out.join(&case).join(proto.slug());
            let trace_path = dir.join("trace.csv");
            if !(super::holds(&dir, &s) && trace_path.exists()) {
                let t = Trace::new(&Silent);
                let p = crate::protocol::prepare::prepare_on_current_pool(&s, &t)?;
                crate::io::write_trace(&trace_path, &t.take())?;
                crate::io::write_prepared(&dir, &p)?;
            }
            let mut rdr = csv::Reader::from_path(&trace_path).map_err(|e| BimixError::Input { what: trace_path.display().to_string(), detail: e.to_string() })?;
            let trace: Vec<Probe> = rdr
                .deserialize()
                .collect::<std::result::Result<_, _>>()
                .map_err(|e| BimixError::Input { what: trace_path.display().to_string(), detail: e.to_string() })?;
            let m = crate::io::read_summary(&dir.join("summary.json"))?;
            chart(&trace, &format!("{case}, {}: the stage criteria against step", proto.label), &out.join(format!("trace_{case}_{}", proto.slug())))?;
            rows.push(account(&case, &proto.label, &s, &trace, &m));
        }
    }
    crate::io::write_csv(&out.join("steps.csv"), &rows)?;
    crate::io::write_atomic(&out.join("steps.md"), report(&rows).as_bytes())?;
    Ok(rows)
}

fn report(rows: &[StepAccount]) -> String {
    let opt = |v: Option<u64>| v.map_or("never".to_string(), |s| s.to_string());
    let mut md = String::from("# Where the steps go\n\nEach stage's criteria, traced at every check: the step at which each one first held on its own, and the step at which the stage ended (all criteria at one check). Free fall: the steps the top of the cloud takes to fall to the bottom at (1 - local damping) x the deposition gravity.\n\n");
    let _ = writeln!(md, "| case | protocol | N | dt (s) | free fall | deposit | ratio first met | floating first met | pile within 1 d | compress | stress first met | ratio first met | porosity | ZL | Z | wall (s) |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for r in rows {
        let _ = writeln!(
            md,
            "| {} | `{}` | {} | {:.2e} | {} | {} ({:.1}x free fall) | {} | {} | {} | {} | {} | {} | {:.4} | {:.3} | {:.3} | {:.1} |",
            r.case,
            r.protocol,
            r.particles,
            r.dt_s,
            r.steps_free_fall,
            r.steps_deposit,
            r.deposit_over_free_fall,
            opt(r.deposit_ratio_met),
            opt(r.deposit_floating_met),
            opt(r.deposit_pile_within_d),
            r.steps_compress,
            opt(r.compress_stress_met),
            opt(r.compress_ratio_met),
            r.porosity,
            r.zl,
            r.z,
            r.wall_seconds
        );
    }
    md
}

#[cfg(test)]
mod phase_tests {
    use super::*;

    #[test]
    fn the_deposit_phases_count_as_one_stage_from_its_start() {
        let probe = |stage: &str, step: u64| Probe { stage: stage.into(), step, ..Probe::default() };
        let t = [probe("deposit (fall)", 100), probe("deposit (fall)", 200), probe("deposit (settle at 9.0 g)", 100), probe("deposit (back at the fall's gravity)", 100), probe("compress", 100)];
        let one: Vec<(String, u64)> = one_deposit(&t).into_iter().map(|p| (p.stage, p.step)).collect();
        let want = [("deposit", 100), ("deposit", 200), ("deposit", 300), ("deposit", 400), ("compress", 100)];
        assert_eq!(one, want.map(|(s, n)| (s.to_string(), n)));
    }
}
