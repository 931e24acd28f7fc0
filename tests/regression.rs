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

/// The sensitive gate: 2D alpha 2, P 50 %, B 40 mm, 32 seeds, recorded per seed
/// (reference/regression/gate_2d_alpha2_p50_b40.*). Per quantity it fails when the seed-mean moves
/// by more than tol = 3 s sqrt(2/n) (s the recorded seed spread): a change that only reorders
/// floating-point sums acts like new seeds and passes 99.7 % of the time per quantity. The shift it
/// is sure to catch (95 % of the time) is (3 + 1.645) s sqrt(2/n); the gate is sized so that this
/// is at most the cross-code margins, 0.005 in porosity and 0.1 in ZL and Z.
mod gate {
    use bimix::scene::{units::Quantity, Scene};
    use bimix::sweep::SweepSpec;

    pub const MARGINS: [(&str, f64); 3] = [("porosity", 0.005), ("zl", 0.1), ("z", 0.1)];
    const Z_FALSE_ALARM: f64 = 3.0;
    const Z_POWER: f64 = 1.645;

    #[derive(Debug, serde::Deserialize)]
    pub struct Seed {
        pub seed: u64,
        pub porosity: f64,
        pub zl: f64,
        pub z: f64,
    }

    fn get(s: &Seed, q: &str) -> f64 {
        match q {
            "porosity" => s.porosity,
            "zl" => s.zl,
            _ => s.z,
        }
    }

    pub fn recorded() -> Vec<Seed> {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/reference/regression/gate_2d_alpha2_p50_b40.csv");
        csv::Reader::from_path(path).unwrap().deserialize().map(|r| r.unwrap()).collect()
    }

    /// The gate's case with `change` applied, run over the recorded seeds.
    pub fn run(change: impl Fn(&mut Scene)) -> Vec<Seed> {
        let mut s = Scene::default_for(2, 2.0, 50.0);
        s.box_.width = Quantity::new(40.0, "mm");
        change(&mut s);
        let spec = SweepSpec::new(s, vec![50.0], recorded().len() as u64).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let mut v: Vec<Seed> = spec.run(dir.path(), 2, 1, "gate").unwrap().iter().map(|m| Seed { seed: m.seed, porosity: m.porosity, zl: m.zl, z: m.z }).collect();
        v.sort_by_key(|s| s.seed);
        v
    }

    pub struct Check {
        pub quantity: &'static str,
        pub diff: f64,
        pub tol: f64,
        /// The smallest shift of the mean this gate catches 95 % of the time.
        pub sure_to_catch: f64,
        pub margin: f64,
    }

    pub fn judge(recorded: &[Seed], now: &[Seed]) -> Vec<Check> {
        MARGINS
            .iter()
            .map(|&(q, margin)| {
                let r: Vec<f64> = recorded.iter().map(|s| get(s, q)).collect();
                let x: Vec<f64> = now.iter().map(|s| get(s, q)).collect();
                let (mr, sr) = bimix::stats::mean_std(&r);
                let (mx, _) = bimix::stats::mean_std(&x);
                let se = sr * (2.0 / r.len() as f64).sqrt();
                Check { quantity: q, diff: mx - mr, tol: Z_FALSE_ALARM * se, sure_to_catch: (Z_FALSE_ALARM + Z_POWER) * se, margin }
            })
            .collect()
    }

    pub fn report(c: &[Check]) -> String {
        c.iter()
            .map(|c| {
                format!(
                    "{:8} d {:+.4} tol {:.4} sure to catch {:.4} (margin {}) {}\n",
                    c.quantity,
                    c.diff,
                    c.tol,
                    c.sure_to_catch,
                    c.margin,
                    if c.diff.abs() <= c.tol { "ok" } else { "FAIL" }
                )
            })
            .collect()
    }
}

#[test]
fn the_sensitive_gate_passes_and_is_sized_to_catch_the_margins() {
    let rec = gate::recorded();
    let now = gate::run(|_| {});
    assert_eq!(now.iter().map(|s| s.seed).collect::<Vec<_>>(), rec.iter().map(|s| s.seed).collect::<Vec<_>>());
    let checks = gate::judge(&rec, &now);
    let report = gate::report(&checks);
    eprintln!("{report}");
    for c in &checks {
        assert!(c.sure_to_catch <= c.margin, "the gate is too weak for {}: it is sure to catch only {:.4}\n{report}", c.quantity, c.sure_to_catch);
        assert!(c.diff.abs() <= c.tol, "the physics moved:\n{report}");
    }
}

/// The gate can fail: changes of the physics of about a margin, run over the gate's seeds, must
/// fail it. Measured when the gate was recorded (reference/regression/gate_2d_alpha2_p50_b40.toml):
/// the particle stiffness x1.5 moves porosity by +0.0085 (1.7 margins), ZL by -0.060 and Z by
/// -0.126; x4 moves ZL by -0.155 (1.5 margins) and porosity by +0.020.
fn gate_fails_for(kn: f64, quantity: &str, at_least: f64) {
    let rec = gate::recorded();
    let changed = gate::run(|s| s.override_with(&bimix::scene::Overrides { kn: Some(kn), ..Default::default() }));
    let checks = gate::judge(&rec, &changed);
    let report = gate::report(&checks);
    eprintln!("kn {kn:e} N/m:\n{report}");
    let c = checks.iter().find(|c| c.quantity == quantity).unwrap();
    assert!(c.diff.abs() >= at_least, "the change moves {quantity} by less than it stands for ({at_least}):\n{report}");
    assert!(c.diff.abs() > c.tol, "the gate missed a shift of {quantity} of the margin's size:\n{report}");
}

#[test]
fn the_sensitive_gate_fails_when_porosity_moves_by_its_margin() {
    gate_fails_for(2.25e7, "porosity", 0.005);
}

#[test]
fn the_sensitive_gate_fails_when_zl_moves_by_its_margin() {
    gate_fails_for(6e7, "zl", 0.1);
}
