//! REPORT.md itself: the sections in the paper's order, from what the run produced.

use super::figures::{self, AlphaRun};
use super::verdict::{Judgement, Verdict};
use super::plan::ReportPlan;
use crate::analysis::shear_tables::ShearTables;
use crate::analysis::tables::TableResult;
use crate::error::Result;
use crate::paper;
use crate::scene::Scene;
use std::fmt::Write as _;
use std::path::Path;

/// A table run's Markdown without its own title (the report gives the section title).
fn body(md: &str) -> String {
    md.lines().skip_while(|l| !l.starts_with('#')).skip(1).collect::<Vec<_>>().join("\n")
}

/// Fig. 7's question with bimix's own packings: the porosity n0 of the one-size packings (P = 0
/// and 100 %) in each run's box, beside the n0 = 0.39 (literature spheres) that Eq. 4 rests on,
/// and what Eq. 3, PLm = (1 - 1/alpha^2) / (1 + n0), gives with bimix's n0.
fn one_size_section(md: &mut String, runs6: &[AlphaRun], runs7: &[AlphaRun]) {
    const PAPER_N0: f64 = 0.39;
    let at = |run: &AlphaRun, p: f64| -> Option<(f64, f64, usize)> {
        let v: Vec<f64> = run.summaries.iter().filter(|s| s.p_percent == p).map(|s| s.porosity).collect();
        if v.is_empty() {
            return None;
        }
        let (m, sd) = crate::stats::mean_std(&v);
        Some((m, sd, v.len()))
    };
    let cell = |x: Option<(f64, f64, usize)>| x.map_or("-".to_string(), |(m, sd, n)| if n > 1 { format!("{m:.4} +- {sd:.4}") } else { format!("{m:.4}") });
    let _ = writeln!(md, "## Fig. 7: the porosity of one-size packings, and Eq. 3 with bimix's n0\n");
    let _ = writeln!(
        md,
        "Eq. 4 is Eq. 3, PLm = (1 - 1/alpha^2) / (1 + n0), with n0 = {PAPER_N0}, the mean porosity of random one-size packings of \
         spheres and glass beads in the literature (the paper's Fig. 7). bimix's one-size packings are its P = 0 and 100 % samples \
         (mean +- seed spread, in the measurement circle after 100 kPa); n0 below is their mean, and Eq. 3 is evaluated with it. A 2D \
         packing of disks is far denser than one of spheres, so Eq. 4's n0 is a 3D value applied to a 2D model.\n"
    );
    let _ = writeln!(md, "| dim | alpha | box (mm) | porosity at P = 0 | porosity at P = 100 % | bimix n0 | Eq. 4 (n0 = {PAPER_N0}) PLm (%) | Eq. 3 with bimix n0 PLm (%) |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|");
    for run in runs6.iter().chain(runs7) {
        let (lo, hi) = (at(run, 0.0), at(run, 100.0));
        let n0 = match (lo, hi) {
            (Some(a), Some(b)) => Some(0.5 * (a.0 + b.0)),
            (Some(a), None) | (None, Some(a)) => Some(a.0),
            _ => None,
        };
        let eq3 = |n0: f64| 100.0 * (1.0 - 1.0 / (run.alpha * run.alpha)) / (1.0 + n0);
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {:.1} | {} |",
            run.dim,
            run.alpha,
            run.box_mm,
            cell(lo),
            cell(hi),
            n0.map_or("-".into(), |n| format!("{n:.4}")),
            eq3(PAPER_N0),
            n0.map_or("-".into(), |n| format!("{:.1}", eq3(n)))
        );
    }
    let _ = writeln!(md);
}

/// The peers' thresholds where reference/crosscheck holds a recorded set at one of the report's
/// alphas and boxes (read off their mean ZL curves as bimix's are).
fn peers_section(md: &mut String, runs: &[AlphaRun]) {
    let mut lines = vec![];
    for run in runs {
        let (lv_l, lv_s) = crate::sweep::curves::zl_levels(run.dim);
        for figures::RecordedCurve { code, points: pts, seeds } in figures::recorded_peers(run.dim, run.alpha, run.box_mm, "zl") {
            let p: Vec<f64> = pts.iter().map(|x| x.0).collect();
            let zl: Vec<f64> = pts.iter().map(|x| x.1).collect();
            let at = |lv: f64| crate::analysis::thresholds::crossing(&p, &zl, lv).map(|x| format!("{x:.1}")).unwrap_or_else(|| format!("not reached by P {} %", p.last().copied().unwrap_or(0.0)));
            let n = pts.len();
            lines.push(format!("| {code} | {} | {} | {} | {} | P {:?} % ({n} points, {seeds} seeds each) |", run.alpha, run.box_mm, at(lv_l), at(lv_s), p));
        }
    }
    if lines.is_empty() {
        return;
    }
    let _ = writeln!(md, "The recorded peer runs at the same box (reference/crosscheck/), read the same way:\n");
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
pub(super) fn markdown(
    plan: &ReportPlan,
    out: &Path,
    judgements: &[Judgement],
    readings: &[super::readings::Readings],
    tables: (&Option<TableResult>, &Option<TableResult>),
    (shear, recorded): (Option<&ShearTables>, Option<&super::recorded::Recorded>),
    runs6: &[AlphaRun],
    runs7: &[AlphaRun],
    fig13: bool,
    pictures: &[(f64, f64, std::path::PathBuf)],
    wall_seconds: f64,
) -> Result<String> {
    let mut md = String::new();
    let rel = |p: &Path| p.strip_prefix(out).unwrap_or(p).display().to_string();
    let _ = writeln!(md, "# The paper regenerated by bimix {}\n", env!("CARGO_PKG_VERSION"));
    let cases: Vec<&crate::record::Summary> = runs6.iter().chain(runs7).flat_map(|r| &r.summaries).collect();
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
    let box_note = match plan.scale {
        crate::analysis::tables::Scale::Reduced if plan.box_2d_mm.is_none() => {
            "These numbers come from the reduced boxes (2D alpha 5 and 9.5 at 10 and 7 DL, the circle 2 and 1.5 DL from the walls), which the \
             convergence study below finds biased upwards at the wide size ratios; `bimix reproduce --scale paper` runs Table 1's boxes."
        }
        crate::analysis::tables::Scale::Paper if plan.box_2d_mm.is_none() => "These numbers come from Table 1's boxes (2D) and 12 Dmax (3D).",
        _ => "These numbers come from the plan's own boxes.",
    };
    super::answer::section(&mut md, judgements, out, box_note)?;
    let _ = writeln!(md, "## Verdicts: Tables 5, 6 and 7, number by number\n");
    let _ = writeln!(
        md,
        "A paper value is one run (one seed) of the paper's code, so it is compared with the spread of one bimix run: \
         `reproduced` when it lies inside bimix's 90 % prediction interval for one run (mean +- t s sqrt(1 + 1/n) over \
         n seeds) and that interval is no wider than +-{margin:.0} points of P, `differs` with the size of the difference \
         when the interval excludes it, and `inconclusive` when it lies inside an interval wider than the margin, saying \
         what would decide it: more seeds (how many, at today's spread), or, where one run's own spread exceeds the \
         margin (1.645 s > {margin:.0}), a larger box, since no number of seeds narrows one run's interval below 1.645 s. \
         With one seed there is no interval. Table 5's \
         ranges (one assembly per case, as the paper) are `reproduced` when bimix's range (the two sheared P that \
         bracket the onset) is the paper's, `consistent` when a coarser sheared P grid gives a range that contains the \
         paper's; the columns then give range midpoints and bimix's range. From several seeds (the recorded Table 5, \
         below), each seed's onset is linear between its bracketing P and one run's 90 % onset interval is judged \
         against the paper's range: inside it `reproduced`, apart from it `differs`, across its edge `inconclusive`.\n",
        margin = super::verdict::MARGIN_POINTS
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
    let super::verdict::Tally { reproduced, consistent, differs, inconclusive } = super::verdict::tally(judgements);
    let _ = writeln!(
        md,
        "\n{reproduced} reproduced, {consistent} consistent, {differs} differ, {inconclusive} inconclusive, {} without a verdict. A measured cause is given where one is known \
         (alpha 1, where ZL = Z x P); this report measures, it does not tune anything to the paper.\n",
        judgements.len() - reproduced - consistent - differs - inconclusive
    );

    readings_section(&mut md, judgements, readings);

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
        fig(&mut md, "fig6_porosity_vs_p", "Fig. 6");
        fig(&mut md, "fig8_zl_vs_p", "Fig. 8");
        let _ = writeln!(md, "![Fig. 9](table6/zl_vs_porosity.png)\n");
        one_size_section(&mut md, runs6, runs7);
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
            let _ = writeln!(
                md,
                "The paper calls Fig. 13 consistent with Pinson et al. (1998, measured steel-ball packings) and Biazzo et al. (2009, \
                 theory, arXiv:0903.5099) at alpha 1.4 and 2. Their partial coordination numbers are not recorded in reference/ \
                 (the sources at hand give them, where at all, as figures), so this report does not compare with them.\n"
            );
        }
        let _ = writeln!(md, "## Fig. 14 and Table 7 (3D)\n");
        fig(&mut md, "fig14_zl_vs_p", "Fig. 14");
        let _ = writeln!(md, "{}\n", body(&t.markdown));
    }
    if let Some(s) = shear {
        let seeds = if plan.shear_seeds == 1 { "seed 1".to_string() } else { format!("seeds 1-{}", plan.shear_seeds) };
        let _ = writeln!(md, "## Tables 4 and 5, Figs. 4 and 5: direct shear (subset: alpha {:?}, P {:?} %, {seeds})\n", plan.shear_alphas, plan.shear_p);
        let _ = writeln!(md, "{}\n", body(&s.table4.markdown));
        let _ = writeln!(md, "{}\n", body(&s.table5.markdown));
        let _ = writeln!(md, "![Fig. 4](table6/fig4_dps.png)\n\n![Fig. 5](table6/fig5_dpl.png)\n");
        match recorded {
            Some(super::recorded::Recorded::Used { tables, seeds, matched }) => {
                let _ = writeln!(
                    md,
                    "### Table 5 from {seeds} seeds (recorded), the one the verdicts use\n\nOne seed cannot resolve an onset, so the verdicts \
                     above judge Table 5 on the {seeds}-seed shear tests recorded in `reference/results_reduced/table5_seeds8/` (its README: \
                     command, version, machine, times). They are this build's: all {matched} tests of this run are in the record with the same \
                     peak angle, bit for bit. Re-read here (`table5_recorded/`):\n"
                );
                let _ = writeln!(md, "{}\n", body(&tables.table4.markdown));
                let _ = writeln!(md, "{}\n", body(&tables.table5.markdown));
                let _ = writeln!(md, "![Fig. 4, {seeds} seeds](table5_recorded/fig4_dps.png)\n\n![Fig. 5, {seeds} seeds](table5_recorded/fig5_dpl.png)\n");
            }
            Some(super::recorded::Recorded::NotUsed(why)) => {
                let _ = writeln!(md, "The recorded several-seed shear tests were not used ({why}): Table 5's verdicts rest on this run's one seed.\n");
            }
            None => {}
        }
    }
    Ok(md)
}

/// The two other readings of "contact" (report::readings): what each says, number by number, and
/// how many numbers each reproduces beside the default.
fn readings_section(md: &mut String, judgements: &[Judgement], readings: &[super::readings::Readings]) {
    use super::readings::is_calibration_number;
    let rows: Vec<&Judgement> = judgements.iter().filter(|j| !j.table.is_shear()).collect();
    if rows.is_empty() {
        return;
    }
    let _ = writeln!(md, "## The same numbers under two other readings of \"contact\"\n");
    let gaps: Vec<String> = readings
        .iter()
        .map(|r| match r.gap {
            Some(g) => format!("{}D: g = {:.1} % DS (bimix's Z at alpha 1 = {:.2}, the Z the paper's PL at alpha 1 implies)", r.table.dim(), 100.0 * g, r.target_z),
            None => format!("{}D: no gap up to {:.0} % DS reaches Z = {:.2} (or no alpha-1 run)", r.table.dim(), 100.0 * crate::analysis::calibration::MAX_GAP, r.target_z),
        })
        .collect();
    let _ = writeln!(
        md,
        "The deviation study (reference/deviations/) found that PFC's count may include pairs closer than a small gap \
         (its contact objects outlive the touch). Here that reading is a test, not a fit: one parameter, the gap g within \
         which a pair counts as a contact, is fitted on one number, the Z at alpha 1 that the paper's PL there implies \
         (ZL = Z x P at alpha 1), separately in 2D and 3D; {}. Every other number is then a prediction at that g, judged \
         by the same rule as the default. The second reading, the contacts of the particles whose centres lie in the \
         measurement circle (sphere) only, has no parameter. Porosity, and so Eq. 4's minimum, does not depend on the \
         reading.\n",
        gaps.join("; ")
    );
    // The verdict without its explanation: "differs by +6.0 points", "inconclusive", "not reached".
    let word = |v: &Verdict| v.short.clone();
    let _ = writeln!(md, "| table | quantity | alpha | paper (%) | default: bimix (%) | verdict | gap g: bimix (%) | verdict | circle: bimix (%) | verdict |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|");
    for j in &rows {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            j.table,
            j.quantity,
            j.alpha,
            f1(j.paper_percent),
            f1(j.bimix_percent),
            word(&j.verdict),
            f1(j.gap_percent),
            match &j.gap_verdict {
                None => "-".into(),
                Some(_) if is_calibration_number(j) => "fitted".into(),
                Some(v) => word(v),
            },
            f1(j.circle_percent),
            j.circle_verdict.as_ref().map(word).unwrap_or_else(|| "-".into()),
        );
    }
    let out_of_sample = rows.iter().filter(|j| !is_calibration_number(j)).count();
    let line = |name: &str, f: &dyn Fn(&Judgement) -> Option<&Verdict>, skip: bool| {
        let t = super::verdict::tally_of(rows.iter().filter(|j| !(skip && is_calibration_number(j))).filter_map(|j| f(j)));
        let (r, d, i) = (t.reproduced, t.differs, t.inconclusive);
        let judged = if skip { out_of_sample } else { rows.len() };
        format!("{name}: {r} reproduced, {d} differ, {i} inconclusive, {} without a verdict (one seed, or no crossing)", judged - r - d - i)
    };
    let _ = writeln!(
        md,
        "\nOf these {} numbers of Tables 6 and 7 ({out_of_sample} not used by the calibration): {}; {} (the {out_of_sample} \
         predictions only); {}. One parameter fitted on one number per dimension: a reading that reproduces the \
         predictions would name the count as the cause; one that does not is not the whole cause.\n",
        rows.len(),
        line("default", &|j| Some(&j.verdict), false),
        line("gap g", &|j| j.gap_verdict.as_ref(), true),
        line("circle only", &|j| j.circle_verdict.as_ref(), false),
    );
}
