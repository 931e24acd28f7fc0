//! The speed-accuracy study: runs on two cores give the same rows as on one (the costs aside), a
//! resumed study recomputes nothing, and the seed-noise line is the reference's standard error.

use bimix::protocol::Silent;
use bimix::scene::{units::Quantity, Scene};
use bimix::studies::tradeoff::{tradeoff, TradeoffOptions, TradeoffRow};

fn options(out: &std::path::Path, jobs: usize) -> TradeoffOptions {
    let mut base = Scene::default_for(2, 1.0, 50.0);
    base.box_.width = Quantity::new(12.0, "mm");
    TradeoffOptions { base, seeds: 2, families: vec!["skin".into(), "threads".into()], shear_case: None, peers: vec![], jobs, out: out.to_path_buf() }
}

/// Everything a row says except what the clock says (wall time and, through it, the Pareto flags).
fn physics(r: &TradeoffRow) -> String {
    format!("{} {} {} {} {} {} {} {} {} {:?}", r.family, r.label, r.seeds, r.threads, r.steps, r.porosity, r.porosity_sd, r.zl, r.zl_sd, r.failed)
}

#[test]
fn two_jobs_give_the_rows_of_one_and_a_rerun_recomputes_nothing() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let one = tradeoff(&options(a.path(), 1), &Silent).unwrap();
    let two = tradeoff(&options(b.path(), 2), &Silent).unwrap();
    // reference, default, three skins, 2 threads
    assert_eq!(one.len(), 6);
    assert_eq!(one.iter().map(physics).collect::<Vec<_>>(), two.iter().map(physics).collect::<Vec<_>>());
    // The skin and the thread count change no bit of the result: zero error against the default.
    let default = &one[1];
    for r in &one[2..] {
        assert_eq!((r.porosity, r.zl), (default.porosity, default.zl), "{}", r.label);
    }
    // The noise line is the reference's standard error, and the reference differs from the
    // default (a 6x smaller timestep and tighter tolerances move the packing by round-off at least).
    let r0 = &one[0];
    assert_eq!(r0.seeds, 2);
    assert!(r0.zl_sd.is_finite() && r0.porosity_sd > 0.0);
    assert!((default.err_porosity - (default.porosity - r0.porosity).abs()).abs() < 1e-15);
    // Resume: every run folder is reused.
    let stamp = |p: &std::path::Path| std::fs::metadata(p.join("runs/default/seed1/summary.json")).unwrap().modified().unwrap();
    let before = stamp(b.path());
    let again = tradeoff(&options(b.path(), 2), &Silent).unwrap();
    assert_eq!(stamp(b.path()), before, "a finished run was recomputed");
    assert_eq!(again.iter().map(|r| r.wall_seconds.to_bits()).collect::<Vec<_>>(), two.iter().map(|r| r.wall_seconds.to_bits()).collect::<Vec<_>>());
    assert!(b.path().join("tradeoff.csv").exists() && b.path().join("tradeoff_zl.png").exists());
}
