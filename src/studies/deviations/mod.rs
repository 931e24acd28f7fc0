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


mod count;
mod readings;
mod report;

pub use count::{Number, Row};
pub use readings::{run_readings, Count, Mixture, RunReading, Scope};

use count::{count_case, rows_for, Counted};
use report::{chart, render};
use crate::analysis::tables::paper_p_grid;
use crate::error::{BimixError, Result};
use crate::io::write_atomic;
use crate::record::Summary;
use crate::protocol::Silent;
use crate::scene::{units::Quantity, Scene};
use crate::sweep::{run_sweeps, SweepSpec};
use std::path::{Path, PathBuf};
use std::time::Instant;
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
        cost.push((r.name, seeds, cases.len(), cases.iter().map(|c| c.wall_seconds()).sum()));
        for k in 0..Count::all().len() {
            for (m, counted) in &per_mixture {
                rows.extend(rows_for(r.name, m, counted, k)?);
            }
        }
    }
    let wall_seconds = t0.elapsed().as_secs_f64();
    let markdown = render(&rows, &complete, &cost, o.seeds, wall_seconds);
    crate::io::write_csv(&o.out.join("deviations.csv"), &rows)?;
    write_atomic(&o.out.join("deviations.md"), markdown.as_bytes())?;
    chart(&rows, &o.out)?;
    Ok(Outcome { rows, markdown, wall_seconds })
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
                let sum = Summary { p_percent: p, seed: s as u64, z, zl: k * p, wall_seconds: 1.0, ..Summary::default() };
                v.push(Counted { readings: vec![sum; Count::all().len()] });
            }
        }
        v
    }

    #[test]
    fn thresholds_are_the_mean_curves_crossings_with_per_seed_spread() {
        // Slopes 0.04 and 0.05 per %: per seed ZL = 2 at P = 50 and 40, ZL = 1 at 25 and 20; the
        // mean curve 0.045 P crosses 2 at 44.4 %.
        let m = Mixture::reduced(2, 1.0);
        let rows = rows_for("default", &m, &cases(&[0.04, 0.05]), 0).unwrap();
        let get = |q: Number| rows.iter().find(|r| r.quantity == q).unwrap();
        let pl = get(Number::PL);
        assert!((pl.value.unwrap() - 2.0 / 0.045).abs() < 1e-9);
        assert!((pl.seed_std.unwrap() - (50.0f64 - 40.0).abs() / 2f64.sqrt()).abs() < 1e-9);
        assert_eq!(pl.paper, Some(41.0));
        assert!((pl.distance.unwrap() - (2.0 / 0.045 - 41.0)).abs() < 1e-9);
        assert!((get(Number::PS).value.unwrap() - 1.0 / 0.045).abs() < 1e-9);
        let z = get(Number::Z);
        assert!((z.value.unwrap() - 4.05).abs() < 1e-12 && z.seeds == 2);
        assert!((z.paper.unwrap() - 2.0 / 0.41).abs() < 1e-12, "Z the paper's PLm at alpha 1 implies");
        // Only alpha 1 reports Z; 3D reads its own levels (3 and 1.5).
        let rows = rows_for("default", &Mixture::reduced(3, 1.4), &cases(&[0.06]), 0).unwrap();
        assert!(rows.iter().all(|r| r.quantity != Number::Z));
        assert!((rows.iter().find(|r| r.quantity == Number::PL).unwrap().value.unwrap() - 50.0).abs() < 1e-9);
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

