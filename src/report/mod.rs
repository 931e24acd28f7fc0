//! `bimix reproduce`: the reviewer's report. Every table and figure of the paper that bimix can
//! regenerate, in the paper's order, side by side with the paper's values and a verdict per
//! threshold, written as out/report/REPORT.md and a self-contained report.html.
//!
//! The work is the table runs' (Tables 6 and 7 sweeps, Tables 4-5 shear tests on a subset), so
//! a report resumes where it stopped: finished cases are reused and only the pages are rewritten.

mod answer;
pub mod figures;
pub mod html;
mod page;
mod plan;
pub mod readings;
pub mod recorded;
pub mod render;
pub mod verdict;

use crate::analysis::shear_tables::run_shear_tables;
use crate::analysis::tables::{run_table, TablePlan, TableRow};
use crate::error::{BimixError, Result};
use crate::io::write_atomic;
use crate::quantity::Table;
use figures::{AlphaRun, Thresholds};
pub use plan::ReportPlan;
pub use verdict::Judgement;
use verdict::{alpha1_cause, judge, judge_range};
use std::path::Path;
use std::time::Instant;

/// What a finished report holds (also for the tests).
pub struct Report {
    pub judgements: Vec<Judgement>,
    pub markdown: String,
    pub wall_seconds: f64,
}

/// Collect an alpha's finished sweep for the figures.
fn alpha_run(plan: &TablePlan, table: Table, out: &Path, alpha: f64) -> Result<AlphaRun> {
    let dim = table.dim();
    let spec = plan.sweep_spec(table, alpha)?;
    let dir = TablePlan::sweep_dir(out, dim, alpha);
    let (mut summaries, mut dirs, mut seed1) = (vec![], vec![], vec![]);
    for c in spec.cases() {
        if let Some(s) = spec.finished(&dir, &c)? {
            summaries.push(s);
            dirs.push(spec.case_dir(&dir, &c));
            if c.seed == 1 {
                seed1.push((c.p_percent, spec.case_dir(&dir, &c)));
            }
        }
    }
    Ok(AlphaRun { dim, alpha, box_mm: plan.geometry(table, alpha).0, summaries, dirs, seed1 })
}

fn thresholds(rows: &[TableRow], reading: crate::quantity::Reading) -> Thresholds {
    rows.iter().filter(|r| r.quantity == reading).filter_map(|r| Some((r.alpha, r.ours_percent?, r.seed_std_points.unwrap_or(0.0)))).collect()
}

/// Run (or resume) everything the plan asks for into `out` and write REPORT.md and report.html.
pub fn reproduce(plan: &ReportPlan, out: &Path, jobs: usize) -> Result<Report> {
    plan.check()?;
    let t0 = Instant::now();
    std::fs::create_dir_all(out).map_err(|e| BimixError::io(out, e))?;
    write_atomic(&out.join("plan.toml"), toml::to_string_pretty(plan).expect("plan serialises").as_bytes())?;
    let figs = out.join("figures");
    let (p6, p7) = (plan.table_plan(Table::Six), plan.table_plan(Table::Seven));
    let (dir6, dir7) = (out.join("table6"), out.join("table7"));
    let t6 = if p6.alphas.is_empty() { None } else { Some(run_table(Table::Six, &p6, &dir6, jobs)?) };
    let t7 = if p7.alphas.is_empty() { None } else { Some(run_table(Table::Seven, &p7, &dir7, jobs)?) };
    let shear = if plan.shear_alphas.is_empty() {
        None
    } else {
        let sp = TablePlan { alphas: plan.shear_alphas.clone(), ..p6.clone() };
        Some(run_shear_tables(&sp, Some(&plan.shear_p), plan.shear_seeds, &dir6, jobs)?)
    };
    let runs6: Vec<AlphaRun> = p6.alphas.iter().map(|&a| alpha_run(&p6, Table::Six, &dir6, a)).collect::<Result<_>>()?;
    let runs7: Vec<AlphaRun> = p7.alphas.iter().map(|&a| alpha_run(&p7, Table::Seven, &dir7, a)).collect::<Result<_>>()?;

    // Figures.
    figures::size_distributions(&runs6, &figs.join("fig2_size_distributions"))?;
    // The paper's numbering: Fig. 6 is porosity against P, Fig. 8 is ZL against P.
    figures::against_p(&runs6, "porosity", "Fig. 6: 2D porosity against P", &figs.join("fig6_porosity_vs_p"))?;
    figures::against_p(&runs6, "zl", "Fig. 8: 2D ZL against P (paper thresholds as hollow markers)", &figs.join("fig8_zl_vs_p"))?;
    figures::against_p(&runs7, "zl", "Fig. 14: 3D ZL against P after 100 kPa", &figs.join("fig14_zl_vs_p"))?;
    let fig13_runs: Vec<&AlphaRun> = runs7.iter().filter(|r| r.alpha > 1.0).collect();
    let fig13 = figures::after_deposition(&fig13_runs, &figs.join("fig13_zl_after_deposition"))?;
    let rows6: Vec<TableRow> = t6.as_ref().map(|t| t.rows.clone()).unwrap_or_default();
        use crate::quantity::{Reading, Side};
    let (pl, ps) = (Reading::ZlCrossing { side: Side::Large, dim: 2 }, Reading::ZlCrossing { side: Side::Small, dim: 2 });
    figures::thresholds_against_alpha(&thresholds(&rows6, pl), &thresholds(&rows6, ps), &figs.join("fig10_thresholds_vs_alpha"))?;
    let mut pictures = vec![];
    if let Some(run) = runs6.iter().find(|r| r.alpha == plan.render_alpha).or(runs6.last()) {
        for &p in &plan.render_p {
            if let Some((_, dir)) = run.seed1.iter().find(|(q, _)| *q == p) {
                let stem = figs.join(format!("fig11_alpha{}_p{p}", run.alpha));
                render::render(dir, &stem)?;
                pictures.push((p, run.alpha, stem));
            }
        }
    }

    let mut judgements: Vec<Judgement> = vec![];
    let mut other_readings = vec![];
    for (table, t) in [(Table::Six, &t6), (Table::Seven, &t7)] {
        if let Some(t) = t {
            let runs = if table == Table::Six { &runs6 } else { &runs7 };
            let r = readings::readings(table, runs)?;
            judgements.extend(t.rows.iter().filter(|r| r.paper_percent.is_some()).map(|row| {
                let mut j = judge(table, row);
                j.cause = alpha1_cause(&j, runs).unwrap_or_default();
                r.fill(&mut j);
                j
            }));
            other_readings.push(r);
        }
    }
    // Table 5: judged on the recorded several-seed tests where they are this build's (one seed
    // cannot resolve an onset), else on this run's own.
    let recorded = match &shear {
        Some(_) if plan.shear_seeds == 1 => {
            let this_run: Vec<crate::analysis::shear_tables::Table4Row> = crate::io::read_csv(&dir6.join("table4.csv"))?;
            Some(recorded::recorded_shear(&recorded::record_dir(), plan.scale, &plan.shear_alphas, &plan.shear_p, &this_run, &out.join("table5_recorded"))?)
        }
        _ => None,
    };
    if let Some(s) = &shear {
        let paper5 = crate::analysis::shear_tables::paper_table5()?;
        let rows5 = match &recorded {
            Some(recorded::Recorded::Used { tables, .. }) => &tables.table5.rows,
            _ => &s.table5.rows,
        };
        judgements.extend(rows5.iter().map(|r| judge_range(r, &paper5, &plan.shear_p)));
    }
    let wall_seconds = t0.elapsed().as_secs_f64();
    let md = page::markdown(plan, out, &judgements, &other_readings, (&t6, &t7), (shear.as_ref(), recorded.as_ref()), &runs6, &runs7, fig13, &pictures, wall_seconds)?;
    write_atomic(&out.join("REPORT.md"), md.as_bytes())?;
    write_atomic(&out.join("report.html"), html::to_html(&md, out, "bimix: the paper regenerated")?.as_bytes())?;
    crate::io::write_csv(&out.join("verdicts.csv"), &judgements)?;
    Ok(Report { judgements, markdown: md, wall_seconds })
}

