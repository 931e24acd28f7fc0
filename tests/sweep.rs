//! Sweeps: resume without recomputation, grow the seeds in place, refuse a mismatched folder, case addressing.

use bimix::scene::{units::Quantity, Scene};
use bimix::sweep::SweepSpec;
use std::process::Command;

fn spec() -> SweepSpec {
    let mut s = Scene::default_for(2, 1.0, 0.0);
    s.box_.width = Quantity::new(12.0, "mm");
    SweepSpec::new(s, vec![60.0, 0.0], 2).unwrap()
}

#[test]
fn a_sweep_resumes_and_never_recomputes_a_finished_case() {
    let dir = tempfile::tempdir().unwrap();
    let sp = spec();
    assert_eq!(sp.p_percent, vec![0.0, 60.0], "P sorted");
    let cases = sp.cases();
    assert_eq!(cases.len(), 4);
    // Run one case alone, as a cluster task would.
    sp.claim(dir.path()).unwrap();
    let first = sp.run_case(dir.path(), &cases[1], 1).unwrap();
    let sum1 = sp.case_dir(dir.path(), &cases[1]).join("summary.json");
    let stamp = std::fs::metadata(&sum1).unwrap().modified().unwrap();
    // The full sweep reuses it and fills in the rest.
    let all = sp.run(dir.path(), 2, 1, "test").unwrap();
    assert_eq!(all.len(), 4);
    assert_eq!(all[1], first);
    assert_eq!(std::fs::metadata(&sum1).unwrap().modified().unwrap(), stamp, "finished case recomputed");
    for f in ["curves.csv", "curve_mean.csv", "zl_vs_p.png", "zl_vs_p.svg", "porosity_vs_p.png", "zl_vs_porosity.svg"] {
        assert!(dir.path().join(f).exists(), "{f}");
    }
    let curves = std::fs::read_to_string(dir.path().join("curves.csv")).unwrap();
    assert_eq!(curves.lines().count(), 5);
    assert!(curves.lines().next().unwrap().contains("zl_nr"));
    // ZL rises with P: at P = 0 there are no large particles.
    assert_eq!(all[0].zl, 0.0);
    assert!(all[2].zl > 1.0);
    // Another sweep in the same folder is refused.
    let mut other = spec();
    other.scene.damping.local = 0.5;
    let e = other.run(dir.path(), 1, 1, "x").unwrap_err().to_string();
    assert!(e.contains("different sweep") && e.contains("scene"), "{e}");
    // The same sweep with more seeds grows in place: the finished cases are reused, untouched.
    let grown = SweepSpec { seeds: 3, ..spec() };
    let all3 = grown.run(dir.path(), 2, 1, "grow").unwrap();
    assert_eq!(all3.len(), 6);
    assert_eq!(std::fs::metadata(&sum1).unwrap().modified().unwrap(), stamp, "finished case recomputed when growing");
    assert_eq!(SweepSpec::load(dir.path()).unwrap().seeds, 3);
    // ... but does not shrink (the curves would silently drop finished seeds).
    let e = spec().run(dir.path(), 1, 1, "x").unwrap_err().to_string();
    assert!(e.contains("seeds: 3 there, 2 asked"), "{e}");
}

#[test]
fn plan_lists_cases_and_case_runs_one() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let bin = env!("CARGO_BIN_EXE_bimix");
    let args = ["sweep", "--dim", "2", "--alpha", "1", "--p", "0,50", "--box-mm", "12", "--seeds", "2", "--out", out];
    let o = Command::new(bin).args(args).arg("--plan").output().unwrap();
    let text = String::from_utf8(o.stdout).unwrap();
    assert_eq!(text.lines().count(), 5, "{text}");
    assert!(text.lines().nth(3).unwrap().starts_with("2,50,1,"));
    let o = Command::new(bin).args(args).args(["--case", "3"]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = Command::new(bin).args(args).arg("--plan").output().unwrap();
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.lines().nth(4).unwrap().ends_with(",true") && text.lines().nth(1).unwrap().ends_with(",false"), "{text}");
    let o = Command::new(bin).args(args).args(["--case", "9"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--case"));
}

/// A case that stops does not take the table with it: Table 6 on a tiny plan with one case
/// locked by another host (refused by name) is still written from the other cases, and its page
/// names the case that did not finish and why; the strict `run_sweeps` still reports the stop.
#[test]
fn a_table_is_read_from_the_cases_that_finished_and_names_the_one_that_stopped() {
    use bimix::analysis::tables::{run_table, Scale, TablePlan};
    use bimix::quantity::{Reading, Side, Table};
    let dir = tempfile::tempdir().unwrap();
    let plan = TablePlan { scale: Scale::Reduced, seeds: 2, alphas: vec![1.0], p_percent: vec![0.0, 30.0, 60.0, 100.0], box_mm: Some(12.0), clearance_large_diameters: Some(1.0) };
    let spec = plan.sweep_spec(Table::Six, 1.0).unwrap();
    let sweep = TablePlan::sweep_dir(dir.path(), 2, 1.0);
    let locked = spec.cases().into_iter().find(|c| c.p_percent == 60.0 && c.seed == 2).unwrap();
    let case_dir = spec.case_dir(&sweep, &locked);
    std::fs::create_dir_all(&case_dir).unwrap();
    std::fs::write(case_dir.join(".bimix.lock"), "another-host 12345").unwrap();
    let t = run_table(Table::Six, &plan, dir.path(), 2).unwrap();
    assert!(t.markdown.contains("Cases that did not finish") && t.markdown.contains("P 60 % seed 2") && t.markdown.contains("another-host"), "{}", t.markdown);
    // The seven other cases finished and the crossings are read from them.
    let finished = spec.cases().iter().filter(|c| spec.finished(&sweep, c).unwrap().is_some()).count();
    assert_eq!(finished, 7);
    let pl = t.rows.iter().find(|r| r.quantity == Reading::ZlCrossing { side: Side::Large, dim: 2 }).unwrap();
    assert!(pl.ours_percent.is_some_and(|p| p > 0.0 && p < 100.0), "{pl:?}");
    let strict = bimix::sweep::run_sweeps(&[(&spec, sweep.as_path())], 2, 1, "t", &bimix::protocol::Silent).unwrap_err().to_string();
    assert!(strict.contains("another-host"), "{strict}");
}
