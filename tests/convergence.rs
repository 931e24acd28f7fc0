//! The box-convergence study end to end on tiny boxes: its rows, and its resume (a finished case is
//! reused, not recomputed; a removed one is recomputed to the same numbers).

mod common;
use common::walk;
use bimix::studies::convergence::{run, BoxPoint};

fn points() -> Vec<BoxPoint> {
    [12.0, 16.0].iter().map(|&box_mm| BoxPoint { table: bimix::quantity::Table::Six, alpha: 1.0, box_mm, clearance_dl: 1.0 }).collect()
}

fn summaries(dir: &std::path::Path) -> Vec<(std::path::PathBuf, std::time::SystemTime)> {
    let mut v: Vec<_> = walk(dir).into_iter().filter(|p| p.file_name().is_some_and(|n| n == "summary.json")).map(|p| {
        let t = std::fs::metadata(&p).unwrap().modified().unwrap();
        (p, t)
    }).collect();
    v.sort();
    v
}


#[test]
fn the_study_resumes_from_its_finished_cases() {
    let dir = tempfile::tempdir().unwrap();
    let first = run(&points(), 2, 2, dir.path()).unwrap();
    // Two boxes x the P grid x 2 seeds, each a finished case.
    let cases = summaries(dir.path());
    assert_eq!(cases.len(), 2 * 11 * 2);
    let pl: Vec<_> = first.rows.iter().filter(|r| r.quantity == bimix::quantity::Reading::ZlCrossing { side: bimix::quantity::Side::Large, dim: 2 }).collect();
    assert_eq!(pl.len(), 2);
    assert_eq!(pl[1].verdict, "largest");
    assert!(["agree", "differ", "inconclusive"].contains(&pl[0].verdict.as_str()), "{}", pl[0].verdict);
    assert_eq!(pl[0].seeds, 2);
    // A second run computes nothing: every summary.json is the one written first.
    let again = run(&points(), 2, 2, dir.path()).unwrap();
    assert_eq!(summaries(dir.path()), cases, "a finished case was recomputed");
    assert_eq!(again.markdown, first.markdown);
    // A case removed is recomputed, to the same numbers.
    let gone = cases[5].0.parent().unwrap().to_path_buf();
    std::fs::remove_dir_all(&gone).unwrap();
    let third = run(&points(), 2, 2, dir.path()).unwrap();
    assert!(gone.join("summary.json").exists());
    // (The case times, which the rows also carry, are the only thing that may differ.)
    let key = |o: &bimix::studies::convergence::Outcome| o.rows.iter().map(|r| (r.box_mm.to_bits(), r.quantity.clone(), r.per_seed.clone(), r.verdict.clone())).collect::<Vec<_>>();
    assert_eq!(key(&third), key(&first));
    assert!(dir.path().join("convergence.csv").exists() && dir.path().join("convergence_2d_alpha1.png").exists());
}
