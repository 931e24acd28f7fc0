//! `bimix reproduce`: the reviewer's report. Every table and figure of the paper that bimix can
//! regenerate, in the paper's order, side by side with the paper's values and a verdict per
//! threshold, written as out/report/REPORT.md and a self-contained report.html.
//!
//! The work is the table runs' (Tables 6 and 7 sweeps, Tables 4-5 shear tests on a subset), so
//! a report resumes where it stopped: finished cases are reused and only the pages are rewritten.

pub mod figures;
pub mod html;
pub mod render;

use crate::analysis::shear_tables::run_shear_tables;
use crate::analysis::tables::{paper_p_grid, run_table, Scale, TablePlan, TableResult, TableRow};
use crate::error::{BimixError, Result};
use crate::io::write_atomic;
use crate::paper;
use crate::scene::Scene;
use crate::stats::student_t;
use figures::{AlphaRun, Thresholds};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// What a report covers. `ReportPlan::for_scale` is the default; a TOML file (`--plan`) can
/// narrow it (the tests' tiny plan: two alphas, three P, one seed, small boxes).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReportPlan {
    pub scale: Scale,
    /// Seeds per point of Tables 6 and 7.
    pub seeds: u64,
    pub table6_alphas: Vec<f64>,
    pub table7_alphas: Vec<f64>,
    /// P grid of the sweeps (% by mass).
    pub p_percent: Vec<f64>,
    /// One box side (mm) for every 2D / 3D alpha instead of the scale's, and the circle clearance
    /// (large diameters) that goes with it.
    #[serde(default)]
    pub box_2d_mm: Option<f64>,
    #[serde(default)]
    pub box_3d_mm: Option<f64>,
    #[serde(default)]
    pub clearance_large_diameters: Option<f64>,
    /// Tables 4-5: the alphas and P whose seed-1 assemblies are sheared (four cases each).
    pub shear_alphas: Vec<f64>,
    pub shear_p: Vec<f64>,
    /// Fig. 11: the alpha (the paper: 5) and the P levels pictured.
    pub render_alpha: f64,
    pub render_p: Vec<f64>,
}

impl ReportPlan {
    /// Every alpha of Tables 6 and 7 on the paper's P grid; Tables 4-5 on a subset (alpha 2,
    /// six P: 24 shear tests) unless the scale is the paper's (alpha 2 and 5, every P).
    pub fn for_scale(scale: Scale, seeds: u64) -> ReportPlan {
        let (shear_alphas, shear_p) = match scale {
            Scale::Reduced => (vec![2.0], vec![0.0, 20.0, 40.0, 60.0, 80.0, 100.0]),
            Scale::Paper => (vec![2.0, 5.0], paper_p_grid()),
        };
        ReportPlan {
            scale,
            seeds,
            table6_alphas: crate::analysis::tables::alphas(6).to_vec(),
            table7_alphas: crate::analysis::tables::alphas(7).to_vec(),
            p_percent: paper_p_grid(),
            box_2d_mm: None,
            box_3d_mm: None,
            clearance_large_diameters: None,
            shear_alphas,
            shear_p,
            render_alpha: 5.0,
            render_p: vec![0.0, 20.0, 40.0, 70.0, 80.0, 100.0],
        }
    }

    pub fn from_toml(text: &str, path: &Path) -> Result<ReportPlan> {
        let plan: ReportPlan = toml::from_str(text).map_err(|e| BimixError::Input { what: path.display().to_string(), detail: e.to_string() })?;
        plan.check()?;
        Ok(plan)
    }

    fn check(&self) -> Result<()> {
        if !(1..=1000).contains(&self.seeds) {
            return Err(BimixError::invalid("seeds", self.seeds, "must lie in [1, 1000]"));
        }
        if self.p_percent.len() < 2 || self.p_percent.iter().any(|p| !(0.0..=100.0).contains(p)) || self.p_percent.windows(2).any(|w| w[0] >= w[1]) {
            return Err(BimixError::invalid("p_percent", format!("{:?}", self.p_percent), "needs at least two increasing values in [0, 100]"));
        }
        for (field, list, table) in [("table6_alphas", &self.table6_alphas, 6), ("table7_alphas", &self.table7_alphas, 7)] {
            if let Some(a) = list.iter().find(|a| !crate::analysis::tables::alphas(table).contains(a)) {
                return Err(BimixError::invalid(field, a, &format!("Table {table} covers alpha {:?}", crate::analysis::tables::alphas(table))));
            }
        }
        if let Some(a) = self.shear_alphas.iter().find(|a| !self.table6_alphas.contains(a)) {
            return Err(BimixError::invalid("shear_alphas", a, "shears Table 6's assemblies: list the alpha in table6_alphas too"));
        }
        if let Some(p) = self.shear_p.iter().chain(&self.render_p).find(|p| !self.p_percent.contains(p)) {
            return Err(BimixError::invalid("shear_p / render_p", p, "must be one of p_percent"));
        }
        Ok(())
    }

    fn table_plan(&self, table: u32) -> TablePlan {
        let (alphas, box_mm) = if table == 6 { (&self.table6_alphas, self.box_2d_mm) } else { (&self.table7_alphas, self.box_3d_mm) };
        TablePlan {
            scale: self.scale,
            seeds: self.seeds,
            alphas: alphas.clone(),
            p_percent: self.p_percent.clone(),
            box_mm,
            clearance_large_diameters: box_mm.and(self.clearance_large_diameters),
        }
    }
}

/// One number of Tables 5-7 judged against bimix's seed spread.
#[derive(Clone, Debug, Serialize)]
pub struct Judgement {
    pub table: u32,
    pub quantity: String,
    pub alpha: f64,
    pub paper_percent: Option<f64>,
    pub bimix_percent: Option<f64>,
    pub seeds: usize,
    /// 90 % prediction interval of one run (the paper's single run is one draw): mean +-
    /// t(0.95, n - 1) s sqrt(1 + 1/n).
    pub interval_lo: Option<f64>,
    pub interval_hi: Option<f64>,
    pub verdict: String,
    /// A measured cause of the difference, where one is known.
    pub cause: String,
}

/// At alpha = 1 the large particles are the small ones relabelled, so ZL = Z x_L with x_L = P:
/// the P at a ZL level is level / Z. The paper's P then implies a mean Z, to set against the Z
/// bimix measures (the same for every P at alpha 1).
fn alpha1_cause(j: &Judgement, runs: &[AlphaRun], dim: u32) -> Option<String> {
    if j.alpha != 1.0 || j.quantity.contains("Eq.") || j.quantity.contains("min porosity") {
        return None;
    }
    let level: f64 = j.quantity.rsplit("ZL = ").next()?.trim().parse().ok()?;
    let run = runs.iter().find(|r| r.alpha == 1.0 && r.dim == dim)?;
    let z: Vec<f64> = run.summaries.iter().filter(|s| s.p_percent > 0.0 && s.p_percent < 100.0).map(|s| s.z).collect();
    let cases = z.len();
    let (z, sd) = crate::stats::mean_std(&z);
    let implied = level / (j.paper_percent? / 100.0);
    z.is_finite().then(|| {
        format!(
            "alpha 1: ZL = Z x P, so P = {level} / Z. The paper's {:.0} % implies Z = {implied:.2}; bimix measures Z = {z:.2} +- {sd:.2} \
             ({cases} cases, 0 < P < 100), which puts the level at {:.1} %",
            j.paper_percent.unwrap_or(f64::NAN),
            100.0 * level / z
        )
    })
}

fn judge(table: u32, r: &TableRow) -> Judgement {
    let n = r.seeds;
    let interval = match (r.ours_percent, r.seed_std_points) {
        (Some(m), Some(s)) if n >= 2 => {
            let h = student_t(0.95, n as f64 - 1.0) * s * (1.0 + 1.0 / n as f64).sqrt();
            Some((m - h, m + h))
        }
        _ => None,
    };
    let verdict = match (r.paper_percent, r.ours_percent, interval) {
        (None, _, _) => "no paper value".to_string(),
        // One size at alpha 1: porosity has no minimum in P to read (the paper's Eq. 4 gives 0).
        (Some(_), None, _) if r.quantity.contains("min porosity") && r.alpha == 1.0 => "not measured (one size at alpha 1)".to_string(),
        (Some(_), None, _) => "not reached (the curve does not cross the level)".to_string(),
        (Some(p), Some(m), Some((lo, hi))) if (lo..=hi).contains(&p) => format!("reproduced ({:+.1} points, inside the interval)", m - p),
        (Some(p), Some(m), Some(_)) => format!("differs by {:+.1} points", m - p),
        (Some(p), Some(m), None) => format!("{:+.1} points (one seed: no interval)", m - p),
    };
    Judgement {
        table,
        quantity: r.quantity.clone(),
        alpha: r.alpha,
        paper_percent: r.paper_percent,
        bimix_percent: r.ours_percent,
        seeds: n,
        interval_lo: interval.map(|x| x.0),
        interval_hi: interval.map(|x| x.1),
        verdict,
        cause: String::new(),
    }
}

/// A Table 5 range (one seed, the paper's design) against the paper's: bimix's range is the two
/// sheared P that bracket the onset, so on a coarser P grid than the paper's it is wider.
fn judge_range(r: &TableRow, paper: &crate::analysis::shear_tables::PaperTable5, grid: &[f64]) -> Judgement {
    let name = if r.quantity.starts_with("PS") { "PS" } else { "PL" };
    let theirs = paper.row.iter().find(|x| x.alpha == r.alpha).map(|x| if name == "PS" { x.ps } else { x.pl });
    let ours = r.ours_percent.and_then(|m| grid.windows(2).find(|w| 0.5 * (w[0] + w[1]) == m).map(|w| (w[0], w[1])));
    let verdict = match (theirs, ours) {
        (None, _) => "no paper value".to_string(),
        (Some(_), None) => "no onset in the sheared P".to_string(),
        (Some(t), Some((lo, hi))) if t.lo == lo && t.hi == hi => format!("reproduced (the same range, {lo} <= P < {hi})"),
        // A coarser sheared grid gives a wider range: containing the paper's is all it can say.
        (Some(t), Some((lo, hi))) if t.lo >= lo && t.hi <= hi => format!("consistent (the paper's {} <= P < {} lies in bimix's coarser {lo} <= P < {hi})", t.lo, t.hi),
        (Some(t), Some((lo, hi))) => format!("differs: the paper's {} <= P < {}, bimix's {lo} <= P < {hi}", t.lo, t.hi),
    };
    Judgement {
        table: 5,
        quantity: format!("{name} range (dphi onset at {} deg)", crate::analysis::shear_tables::ONSET_DEG),
        alpha: r.alpha,
        paper_percent: r.paper_percent,
        bimix_percent: r.ours_percent,
        seeds: 1,
        interval_lo: ours.map(|x| x.0),
        interval_hi: ours.map(|x| x.1),
        verdict,
        cause: String::new(),
    }
}

/// What a finished report holds (also for the tests).
pub struct Report {
    pub judgements: Vec<Judgement>,
    pub markdown: String,
    pub wall_seconds: f64,
}

/// Collect an alpha's finished sweep for the figures.
fn alpha_run(plan: &TablePlan, table: u32, out: &Path, alpha: f64) -> Result<AlphaRun> {
    let dim = if table == 6 { 2 } else { 3 };
    let spec = plan.sweep_spec(table, alpha)?;
    let dir = TablePlan::sweep_dir(out, dim, alpha);
    let mut summaries = vec![];
    let mut seed1 = vec![];
    for c in spec.cases() {
        if let Some(s) = spec.finished(&dir, &c)? {
            summaries.push(s);
            if c.seed == 1 {
                seed1.push((c.p_percent, spec.case_dir(&dir, &c)));
            }
        }
    }
    Ok(AlphaRun { dim, alpha, box_mm: plan.geometry(table, alpha).0, summaries, seed1 })
}

fn thresholds(rows: &[TableRow], prefix: &str) -> Thresholds {
    rows.iter().filter(|r| r.quantity.starts_with(prefix)).filter_map(|r| Some((r.alpha, r.ours_percent?, r.seed_std_points.unwrap_or(0.0)))).collect()
}

/// Run (or resume) everything the plan asks for into `out` and write REPORT.md and report.html.
pub fn reproduce(plan: &ReportPlan, out: &Path, jobs: usize) -> Result<Report> {
    plan.check()?;
    let t0 = Instant::now();
    std::fs::create_dir_all(out).map_err(|e| BimixError::io(out, e))?;
    write_atomic(&out.join("plan.toml"), toml::to_string_pretty(plan).expect("plan serialises").as_bytes())?;
    let figs = out.join("figures");
    let (p6, p7) = (plan.table_plan(6), plan.table_plan(7));
    let (dir6, dir7) = (out.join("table6"), out.join("table7"));
    let t6 = if p6.alphas.is_empty() { None } else { Some(run_table(6, &p6, &dir6, jobs)?) };
    let t7 = if p7.alphas.is_empty() { None } else { Some(run_table(7, &p7, &dir7, jobs)?) };
    let shear = if plan.shear_alphas.is_empty() {
        None
    } else {
        let sp = TablePlan { alphas: plan.shear_alphas.clone(), ..p6.clone() };
        Some(run_shear_tables(5, &sp, Some(&plan.shear_p), &dir6, jobs)?)
    };
    let runs6: Vec<AlphaRun> = p6.alphas.iter().map(|&a| alpha_run(&p6, 6, &dir6, a)).collect::<Result<_>>()?;
    let runs7: Vec<AlphaRun> = p7.alphas.iter().map(|&a| alpha_run(&p7, 7, &dir7, a)).collect::<Result<_>>()?;

    // Figures.
    let all: Vec<&AlphaRun> = runs6.iter().chain(&runs7).collect();
    let all_owned: Vec<AlphaRun> = all.iter().map(|r| AlphaRun { dim: r.dim, alpha: r.alpha, box_mm: r.box_mm, summaries: vec![], seed1: r.seed1.clone() }).collect();
    figures::size_distributions(&all_owned, &figs.join("fig2_size_distributions"))?;
    figures::against_p(&runs6, "zl", "Fig. 6: 2D ZL against P (paper thresholds as hollow markers)", &figs.join("fig6_zl_vs_p"))?;
    figures::against_p(&runs6, "porosity", "Fig. 8: 2D porosity against P", &figs.join("fig8_porosity_vs_p"))?;
    figures::against_p(&runs7, "zl", "Fig. 14: 3D ZL against P after 100 kPa", &figs.join("fig14_zl_vs_p"))?;
    let fig13_runs: Vec<AlphaRun> = runs7.iter().filter(|r| r.alpha > 1.0).map(|r| AlphaRun { summaries: r.summaries.clone(), seed1: vec![], ..*r }).collect();
    let fig13 = figures::after_deposition(&fig13_runs, &figs.join("fig13_zl_after_deposition"))?;
    let rows6: Vec<TableRow> = t6.as_ref().map(|t| t.rows.clone()).unwrap_or_default();
    figures::thresholds_against_alpha(&thresholds(&rows6, "PLm: P at ZL"), &thresholds(&rows6, "PSm"), &figs.join("fig10_thresholds_vs_alpha"))?;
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
    for (table, t) in [(6, &t6), (7, &t7)] {
        if let Some(t) = t {
            let (dim, runs) = if table == 6 { (2, &runs6) } else { (3, &runs7) };
            judgements.extend(t.rows.iter().filter(|r| r.paper_percent.is_some()).map(|r| {
                let mut j = judge(table, r);
                j.cause = alpha1_cause(&j, runs, dim).unwrap_or_default();
                j
            }));
        }
    }
    if let Some(t5) = &shear {
        let paper5 = crate::analysis::shear_tables::paper_table5()?;
        judgements.extend(t5.rows.iter().map(|r| judge_range(r, &paper5, &plan.shear_p)));
    }
    let wall_seconds = t0.elapsed().as_secs_f64();
    let md = markdown(plan, out, &judgements, (&t6, &t7), shear.is_some(), &runs6, &runs7, fig13, &pictures, wall_seconds)?;
    write_atomic(&out.join("REPORT.md"), md.as_bytes())?;
    write_atomic(&out.join("report.html"), html::to_html(&md, out, "bimix: the paper regenerated")?.as_bytes())?;
    let mut w = csv::Writer::from_writer(Vec::new());
    for j in &judgements {
        w.serialize(j).map_err(|e| BimixError::Input { what: "verdicts.csv".into(), detail: e.to_string() })?;
    }
    write_atomic(&out.join("verdicts.csv"), &w.into_inner().expect("in memory"))?;
    Ok(Report { judgements, markdown: md, wall_seconds })
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_default()
}

/// A table run's Markdown without its own title (the report gives the section title).
fn body(md: &str) -> String {
    md.lines().skip_while(|l| !l.starts_with('#')).skip(1).collect::<Vec<_>>().join("\n")
}

/// The peers' thresholds where reference/crosscheck holds a recorded set at one of the report's
/// alphas and boxes (read off their mean ZL curves as bimix's are).
fn peers_section(md: &mut String, runs: &[AlphaRun]) {
    let mut lines = vec![];
    for run in runs {
        let (lv_l, lv_s) = crate::sweep::curves::zl_levels(run.dim);
        for (code, pts) in figures::recorded_peers(run.dim, run.alpha, run.box_mm, "zl") {
            let p: Vec<f64> = pts.iter().map(|x| x.0).collect();
            let zl: Vec<f64> = pts.iter().map(|x| x.1).collect();
            let at = |lv: f64| crate::analysis::thresholds::crossing(&p, &zl, lv).map(|x| format!("{x:.1}")).unwrap_or_else(|| format!("not reached by P {} %", p.last().copied().unwrap_or(0.0)));
            let n = pts.len();
            lines.push(format!("| {code} | {} | {} | {} | {} | P {:?} % ({n} points) |", run.alpha, run.box_mm, at(lv_l), at(lv_s), p));
        }
    }
    if lines.is_empty() {
        return;
    }
    let _ = writeln!(md, "The recorded peer runs at the same box (reference/crosscheck/, 8 seeds per P per code), read the same way:\n");
    let _ = writeln!(md, "| code | alpha | box (mm) | P at ZL = 2 (%) | P at ZL = 1 (%) | recorded |");
    let _ = writeln!(md, "|---|---|---|---|---|---|");
    for l in lines {
        let _ = writeln!(md, "{l}");
    }
    let _ = writeln!(md);
}

fn f1(v: Option<f64>) -> String {
    v.map(|x| format!("{x:.1}")).unwrap_or_else(|| "-".into())
}

#[allow(clippy::too_many_arguments)]
fn markdown(
    plan: &ReportPlan,
    out: &Path,
    judgements: &[Judgement],
    tables: (&Option<TableResult>, &Option<TableResult>),
    sheared: bool,
    runs6: &[AlphaRun],
    runs7: &[AlphaRun],
    fig13: bool,
    pictures: &[(f64, f64, std::path::PathBuf)],
    wall_seconds: f64,
) -> Result<String> {
    let mut md = String::new();
    let rel = |p: &Path| p.strip_prefix(out).unwrap_or(p).display().to_string();
    let _ = writeln!(md, "# The paper regenerated by bimix {}\n", env!("CARGO_PKG_VERSION"));
    let cases: Vec<&crate::protocol::prepare::Summary> = runs6.iter().chain(runs7).flat_map(|r| &r.summaries).collect();
    let case_seconds: f64 = cases.iter().map(|s| s.wall_seconds).sum();
    let _ = writeln!(
        md,
        "Scale **{:?}**, {} seed(s) per point of Tables 6 and 7, P = {:?} %. The plan is in `plan.toml`; rerunning \
         `bimix reproduce` with the same plan and folder reuses every finished case. Time for this run: **{:.0} s** \
         (finished cases reused from an earlier run count as zero); the {} prepared cases' own times add up to {:.0} s \
         (cases run `--jobs` at a time; the shear tests come on top).\n",
        plan.scale,
        plan.seeds,
        plan.p_percent,
        wall_seconds,
        cases.len(),
        case_seconds
    );
    let _ = writeln!(md, "## Verdicts: Tables 5, 6 and 7, number by number\n");
    let _ = writeln!(
        md,
        "A paper value is one run (one seed) of the paper's code, so it is compared with the spread of one bimix run: \
         `reproduced` when it lies inside bimix's 90 % prediction interval for one run (mean +- t s sqrt(1 + 1/n) over \
         n seeds), `differs` with the size of the difference otherwise. With one seed there is no interval. Table 5's \
         ranges (one assembly per case, as the paper) are `reproduced` when bimix's range (the two sheared P that \
         bracket the onset) is the paper's, `consistent` when a coarser sheared P grid gives a range that contains the \
         paper's; the columns then give range midpoints and bimix's range.\n"
    );
    let _ = writeln!(md, "| table | quantity | alpha | paper (%) | bimix (%) | 90 % interval of one run | seeds | verdict | measured cause |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|");
    for j in judgements {
        let iv = match (j.interval_lo, j.interval_hi) {
            (Some(a), Some(b)) => format!("[{a:.1}, {b:.1}]"),
            _ => "-".into(),
        };
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {iv} | {} | {} | {} |",
            j.table,
            j.quantity,
            j.alpha,
            f1(j.paper_percent),
            f1(j.bimix_percent),
            j.seeds,
            j.verdict,
            if j.cause.is_empty() { "-" } else { &j.cause }
        );
    }
    let reproduced = judgements.iter().filter(|j| j.verdict.starts_with("reproduced")).count();
    let differs = judgements.iter().filter(|j| j.verdict.starts_with("differs")).count();
    let consistent = judgements.iter().filter(|j| j.verdict.starts_with("consistent")).count();
    let _ = writeln!(
        md,
        "\n{reproduced} reproduced, {consistent} consistent, {differs} differ, {} without a verdict. A measured cause is given where one is known \
         (alpha 1, where ZL = Z x P); this report measures, it does not tune anything to the paper.\n",
        judgements.len() - reproduced - consistent - differs
    );

    // Table 1.
    let _ = writeln!(md, "## Table 1: samples\n");
    let _ = writeln!(md, "Particle counts: the paper's (Table 1's box) and bimix's in this report's box (seed 1).\n");
    let t1 = paper::table1()?;
    let _ = writeln!(md, "| alpha | paper box (mm) | bimix box (mm) | P (%) | paper count | bimix count |");
    let _ = writeln!(md, "|---|---|---|---|---|---|");
    for run in runs6 {
        let row = t1.row.iter().find(|r| r.alpha == run.alpha);
        for s in run.summaries.iter().filter(|s| s.seed == 1) {
            let k = t1.p_percent.iter().position(|&p| p == s.p_percent);
            let paper = row.zip(k).map(|(r, k)| r.n_total[k].to_string()).unwrap_or_else(|| "-".into());
            let _ = writeln!(md, "| {} | {} | {} | {} | {paper} | {} |", run.alpha, row.map(|r| r.box_mm.to_string()).unwrap_or("-".into()), run.box_mm, s.p_percent, s.n_small + s.n_large);
        }
    }

    // Table 3.
    let _ = writeln!(md, "\n## Table 3: parameters as read\n");
    let s2 = Scene::default_for(2, 2.0, 50.0);
    let s3 = Scene::default_for(3, 1.4, 50.0);
    let _ = writeln!(md, "| parameter | paper (as printed) | bimix reads | bimix 2D default | bimix 3D default |");
    let _ = writeln!(md, "|---|---|---|---|---|");
    let _ = writeln!(md, "| density | 2650 kg/m^3 | kg/m^3 | {} | {} |", s2.material.density, s3.material.density);
    let _ = writeln!(md, "| local damping | 0.7 | 0.7 | {} | {} |", s2.damping.local, s3.damping.local);
    let _ = writeln!(md, "| particle kn, ks | 1.5e7 kN/m | N/m (the header is read as a misprint: Table 3's note) | {}, {} | 4 Ec R, Ec = {} |", s2.material.kn, s2.material.ks, s3.material.contact_modulus);
    let _ = writeln!(md, "| wall kn, ks | 1.3e9 kN/m | N/m | {}, {} | {}, {} |", s2.material.wall_kn, s2.material.wall_ks, s3.material.wall_kn, s3.material.wall_ks);
    let _ = writeln!(md, "| friction during preparation | 0 | 0 | {} | {} |", s2.friction.ll, s3.friction.ll);
    let _ = writeln!(md, "| diameter deviation | +-12.5 % | uniform +-12.5 % | {} | {} |", s2.mixture.deviation, s3.mixture.deviation);

    // Figures of the preparation.
    let fig = |md: &mut String, stem: &str, caption: &str| {
        let _ = writeln!(md, "![{caption}](figures/{stem}.png)\n");
    };
    let _ = writeln!(md, "\n## Fig. 2: size distributions as generated\n");
    fig(&mut md, "fig2_size_distributions", "Fig. 2");
    if let Some(t) = tables.0 {
        let _ = writeln!(md, "## Figs. 6, 8, 9: 2D packings after 100 kPa\n");
        fig(&mut md, "fig6_zl_vs_p", "Fig. 6");
        fig(&mut md, "fig8_porosity_vs_p", "Fig. 8");
        let _ = writeln!(md, "![Fig. 9](table6/zl_vs_porosity.png)\n");
        let _ = writeln!(md, "## Table 6 (2D)\n{}\n", body(&t.markdown));
        peers_section(&mut md, runs6);
        let _ = writeln!(md, "## Fig. 10: thresholds against alpha\n");
        fig(&mut md, "fig10_thresholds_vs_alpha", "Fig. 10");
    }
    if !pictures.is_empty() {
        let _ = writeln!(md, "## Fig. 11: alpha = {} assemblies after the pressure (seed 1)\n", pictures[0].1);
        for (p, _, stem) in pictures {
            let _ = writeln!(md, "![P = {p} %]({}.png)\n", rel(stem));
        }
    }
    if let Some(t) = tables.1 {
        if fig13 {
            let _ = writeln!(md, "## Fig. 13: 3D ZL after deposition, before the pressure\n");
            fig(&mut md, "fig13_zl_after_deposition", "Fig. 13");
            let _ = writeln!(
                md,
                "Read with care: \"after deposition\" is where bimix's deposit stage stops, at its end criterion \
                 (deposit.unbalanced_tolerance, at most deposit.max_floating_fraction of the grains in free flight), which is \
                 looser than a settled pile because the servo stage re-equilibrates to 1e-3 anyway; the paper measures a \
                 deposit at equilibrium. The hollow markers are the same samples after 100 kPa.\n"
            );
        }
        let _ = writeln!(md, "## Fig. 14 and Table 7 (3D)\n");
        fig(&mut md, "fig14_zl_vs_p", "Fig. 14");
        let _ = writeln!(md, "{}\n", body(&t.markdown));
    }
    if sheared {
        let _ = writeln!(
            md,
            "## Tables 4 and 5, Figs. 4 and 5: direct shear (subset: alpha {:?}, P {:?} %, seed 1)\n",
            plan.shear_alphas, plan.shear_p
        );
        let _ = writeln!(md, "{}\n", body(&read(&out.join("table6").join("table4.md"))));
        let _ = writeln!(md, "{}\n", body(&read(&out.join("table6").join("table5.md"))));
        let _ = writeln!(md, "![Fig. 4](table6/fig4_dps.png)\n\n![Fig. 5](table6/fig5_dpl.png)\n");
    }
    Ok(md)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(paper: f64, ours: f64, sd: Option<f64>, seeds: usize) -> TableRow {
        TableRow {
            quantity: "PLm: P at ZL = 2".into(),
            alpha: 2.0,
            paper_percent: Some(paper),
            ours_percent: Some(ours),
            diff_points: Some(ours - paper),
            seed_std_points: sd,
            seeds,
        }
    }

    #[test]
    fn a_paper_value_inside_the_prediction_interval_is_reproduced_and_outside_differs() {
        // 3 seeds, s = 2 points: half-width t(0.95, 2) 2 sqrt(4/3) = 2.920 x 2.309 = 6.74 points.
        let j = judge(6, &row(55.0, 60.0, Some(2.0), 3));
        assert!(j.verdict.starts_with("reproduced"), "{}", j.verdict);
        assert!((j.interval_hi.unwrap() - 60.0 - 6.743).abs() < 0.01, "{:?}", j.interval_hi);
        let j = judge(6, &row(50.0, 60.0, Some(2.0), 3));
        assert_eq!(j.verdict, "differs by +10.0 points");
        // One seed: no interval, no verdict either way.
        let j = judge(6, &row(55.0, 60.0, None, 1));
        assert!(j.interval_lo.is_none() && j.verdict.contains("one seed"), "{}", j.verdict);
        // More seeds with the same spread narrow the interval: 12 seeds decide what 3 could not.
        let j = judge(6, &row(53.0, 60.0, Some(2.0), 12));
        assert!(j.verdict.starts_with("differs"), "{}", j.verdict);
    }
}
