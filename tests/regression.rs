//! The regression gate: a reduced 2D sweep whose ZL, porosity and Z must stay within stated
//! tolerances of recorded values (reference/regression/sweep_2d_alpha2_b24.*).

use bimix::scene::{units::Quantity, Scene};
use bimix::sweep::{curves::mean_curve, curves::CurvePoint, SweepSpec};

#[test]
fn reduced_2d_sweep_matches_the_recorded_curve() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/reference/regression/sweep_2d_alpha2_b24.csv");
    let recorded: Vec<CurvePoint> = csv::Reader::from_path(path).unwrap().deserialize().map(|r| r.unwrap()).collect();
    let mut s = Scene::default_for(2, 2.0, 0.0);
    s.box_.width = Quantity::new(24.0, "mm");
    let seeds = recorded[0].seeds as u64;
    let spec = SweepSpec::new(s, vec![0.0, 30.0, 60.0, 100.0], seeds).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let now = mean_curve(&spec.run(dir.path(), 2, 1, "regression").unwrap());
    assert_eq!(now.len(), recorded.len());
    let mut report = String::new();
    let mut failed = false;
    let mut identical = true;
    for (a, r) in now.iter().zip(&recorded) {
        assert_eq!(a.p_percent, r.p_percent);
        let k = 3.0 * (2.0 / r.seeds as f64).sqrt();
        for (name, x, rec, sd, floor) in [
            ("porosity", a.porosity, r.porosity, r.porosity_std, 0.004),
            ("ZL", a.zl, r.zl, r.zl_std, 0.05),
            ("Z", a.z, r.z, r.z_std, 0.02),
        ] {
            let tol = (k * sd).max(floor);
            let ok = (x - rec).abs() <= tol;
            identical &= x == rec;
            failed |= !ok;
            report += &format!("P {:5.1}% {name:8} now {x:.4} recorded {rec:.4} |d| {:.4} tol {tol:.4} {}\n", a.p_percent, (x - rec).abs(), if ok { "ok" } else { "FAIL" });
        }
    }
    eprintln!("{report}bit-identical to the recording: {identical}");
    assert!(!failed, "the physics moved:\n{report}");
}
