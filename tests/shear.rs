//! Direct shear: an analytical sliding block and invariances of the split box (the shear's
//! regression gate is the gate set `shear-2d`: tests/regression.rs, reference/gate/).

mod common;
use bimix::dim::D2;
use bimix::engine::Simulation;
use bimix::model::FrictionTable;
use bimix::protocol::prepare::prepare;
use bimix::protocol::shear::{drive_lower_half, install_shear_box, peak, run_shear, setup_for, shear_prepared, ShearSetup};
use bimix::protocol::Silent;
use bimix::scene::{units::Quantity, Scene};
use common::*;
use glam::DVec2;

const R: f64 = 0.5e-3;
/// One column: the sliding pair's horizontal load path (two wall springs) stays stiff; a wide
/// row would be a soft chain that must compress by about mu sigma B / (k / N) before its
/// middle columns slip.
const N: usize = 1;
const KN: f64 = 1.5e7;

/// Two rows of N equal disks filling the box width exactly, one in each half, spins blocked
/// (PFC's "fix rotation"), no gravity: shearing can only slide the upper row over the lower one.
#[allow(clippy::modulo_one)] // N is a knob of the test, 1 today
fn block(mu: f64) -> (Simulation<D2>, ShearSetup) {
    let balls: Vec<(f64, DVec2)> = (0..2 * N).map(|k| (R, DVec2::new(R + 2.0 * R * (k % N) as f64, R + 2.0 * R * (k / N) as f64))).collect();
    let mut s = sim::<D2>(&balls, bimix::protocol::build::box_walls::<D2>(2.0 * R * N as f64, 4.0 * R), model(KN, 0.0, 0.0));
    s.particles.inv_inertia.iter_mut().for_each(|x| *x = 0.0);
    s.local_damping = 0.7;
    s.set_timestep_fraction(0.3).unwrap();
    let setup = ShearSetup {
        width: 2.0 * R * N as f64,
        split: 2.0 * R,
        speed: 0.005,
        displacement: 0.2 * R,
        record_every: 0.002 * R,
        target_stress: 1e5,
        servo_gain: 0.5,
        max_wall_speed: 0.05,
        friction: FrictionTable { ll: mu, ls: mu, ss: mu, wall: 0.0 },
        check_interval: 100,
    };
    install_shear_box(&mut s, &setup).unwrap();
    // Load to the target stress with the lower half held, then drive it.
    drive_lower_half(&mut s, 0.0);
    s.run(30_000).unwrap();
    drive_lower_half(&mut s, setup.speed);
    (s, setup)
}

#[test]
fn a_sliding_block_peaks_at_the_coulomb_angle() {
    for mu in [0.5, 1.0] {
        let (mut s, setup) = block(mu);
        let rows = run_shear(&mut s, &setup, &Silent).unwrap();
        let pk = peak(&rows).unwrap();
        if std::env::var_os("SHEAR_DEBUG").is_some() {
            for r in rows.iter().step_by(5) {
                eprintln!("{:.3e} tau {:.1} up {:.1} sigma {:.1} ratio {:.4} dil {:.3e}", r.displacement_m, r.tau_pa, r.tau_upper_pa, r.sigma_pa, r.ratio, r.dilatancy_m);
            }
            for c in s.contacts() {
                eprintln!("{:?}", c);
            }
        }
        // Sliding starts when the shear spring reaches mu Fn, after an elastic displacement
        // d_e = mu Fn / ks (ks of two disks in series); the contact normal has then tilted by
        // asin(d_e / 2R) against the motion: phi = atan(mu) - tilt.
        let fn_col = setup.target_stress * 2.0 * R;
        let tilt = (mu * fn_col / (0.5 * KN) / (2.0 * R)).asin().to_degrees();
        let expected = mu.atan().to_degrees() - tilt;
        eprintln!("mu {mu}: phi_max {:.3} deg, expected {expected:.3} (atan mu {:.3}, tilt {tilt:.3})", pk.phi_max_deg, mu.atan().to_degrees());
        assert!((pk.phi_max_deg - expected).abs() < 0.25, "mu {mu}: phi_max {} vs {expected}", pk.phi_max_deg);
        assert!((pk.sigma_pa - 1e5).abs() < 1e3, "servo holds sigma: {}", pk.sigma_pa);
        // The lower half's reaction is the upper half's: the block is in equilibrium at the peak.
        let at = rows.iter().find(|r| r.displacement_m == pk.displacement_at_peak_m).unwrap();
        assert!((at.tau_pa - at.tau_upper_pa).abs() < 0.01 * at.tau_pa, "{} vs {}", at.tau_pa, at.tau_upper_pa);
    }
    // Without friction the rows slide freely: the only resistance is the small tilt.
    let (mut s, setup) = block(0.0);
    let setup = ShearSetup { friction: FrictionTable::FRICTIONLESS, ..setup };
    let rows = run_shear(&mut s, &setup, &Silent).unwrap();
    assert!(peak(&rows).unwrap().phi_max_deg.abs() < 0.5, "{:?}", peak(&rows));
}

fn prepared_dir(seed: u64) -> tempfile::TempDir {
    let mut s = Scene::default_for(2, 2.0, 50.0);
    s.box_.width = Quantity::new(24.0, "mm");
    s.seed = seed;
    let dir = tempfile::tempdir().unwrap();
    bimix::io::write_prepared(dir.path(), &prepare(&s, 2, &Silent).unwrap()).unwrap();
    dir
}

#[test]
fn friction_cases_share_the_assembly_and_order_the_peaks() {
    let dir = prepared_dir(1);
    let c2 = shear_prepared(dir.path(), 2, None, 2, &Silent).unwrap();
    let c4 = shear_prepared(dir.path(), 4, None, 1, &Silent).unwrap();
    // Same assembly: the first row (before any motion) is identical; only friction differs.
    assert_eq!(c2.rows[0], c4.rows[0]);
    // Case 4 (f = 0.5) peaks inside the default 6 % of B. Case 2 (f = 1) does on 7 of seeds 1-8
    // (0.56-1.03 mm) but not on this one: seed 1, prepared with the settling schedule, is still
    // hardening at 1.44 mm = 6 % of B (40.4 deg there); the report flags such a case.
    assert!(!c4.summary.peak_at_end, "case 4 reaches its peak within the default displacement");
    assert!(c2.summary.phi_max_deg > c4.summary.phi_max_deg + 2.0, "{} vs {}", c2.summary.phi_max_deg, c4.summary.phi_max_deg);
    for o in [&c2, &c4] {
        let m = &o.summary;
        assert!(m.quasi_static && m.inertial_number < 1e-4, "I = {}", m.inertial_number);
        // The flag tells the truth: set exactly when the largest ratio is the last row's.
        let last = o.rows.last().unwrap();
        assert_eq!(m.peak_at_end, m.displacement_at_peak_m == last.displacement_m, "{m:?}");
        // The shear force read on the lower half equals the upper half's reaction at the peak.
        let r = o.rows.iter().find(|r| r.displacement_m == m.displacement_at_peak_m).unwrap();
        assert!((r.tau_pa - r.tau_upper_pa).abs() < 0.03 * r.tau_pa, "lower {} upper {}", r.tau_pa, r.tau_upper_pa);
        // Dense sample: it dilates past the peak.
        assert!(o.rows.last().unwrap().dilatancy_m > 0.0);
    }
    // Frictionless: geometry alone (interlocking) gives a small but non-zero angle.
    let (s, mut sim) = bimix::protocol::load::load_prepared::<D2>(dir.path()).unwrap();
    let h = sim.walls[bimix::protocol::build::TOP].position();
    let setup = setup_for(&s, h, 0.06 * 24e-3, FrictionTable::FRICTIONLESS);
    install_shear_box(&mut sim, &setup).unwrap();
    let pk = peak(&run_shear(&mut sim, &setup, &Silent).unwrap()).unwrap();
    eprintln!("frictionless phi_max {:.2} deg, case 4 {:.2}, case 2 {:.2}", pk.phi_max_deg, c4.summary.phi_max_deg, c2.summary.phi_max_deg);
    // Measured here: 16.9 deg (B/Dmax = 10.7: a few large disks span the shear zone), against
    // 33.2 (case 4) and 40.1 (case 2).
    assert!(pk.phi_max_deg > 0.0 && pk.phi_max_deg < 0.6 * c4.summary.phi_max_deg, "frictionless phi_max {}", pk.phi_max_deg);
}

#[test]
fn a_fast_shear_is_flagged_not_quasi_static() {
    let dir = prepared_dir(2);
    let path = dir.path().join("scene.toml");
    let text = std::fs::read_to_string(&path).unwrap().replace("speed = \"0.005 m/s\"", "speed = \"0.3 m/s\"");
    std::fs::write(&path, text).unwrap();
    let o = shear_prepared(dir.path(), 4, Some(0.2e-3), 2, &Silent).unwrap();
    assert!(!o.summary.quasi_static);
    assert!(o.summary.warnings.iter().any(|w| w.contains("inertial number")), "{:?}", o.summary.warnings);
}

#[test]
fn bad_shear_requests_name_the_problem() {
    let dir = prepared_dir(3);
    let e = shear_prepared(dir.path(), 5, None, 1, &Silent).unwrap_err().to_string();
    assert!(e.contains("--case") && e.contains("5"), "{e}");
    let e = shear_prepared(dir.path(), 1, Some(0.02), 1, &Silent).unwrap_err().to_string();
    assert!(e.contains("--displacement-mm") && e.contains("20"), "{e}");
    let e = shear_prepared(&dir.path().join("nothing"), 1, None, 1, &Silent).unwrap_err().to_string();
    assert!(e.contains("scene.toml"), "{e}");
    // No LIGGGHTS shear driver: the export says so instead of writing files nothing will read.
    let out = dir.path().join("export_liggghts");
    let e = bimix::export::export_for_shear(dir.path(), bimix::code::Peer::Liggghts, 2, None, &out).unwrap_err().to_string();
    assert!(e.contains("--to") && e.contains("liggghts") && e.contains("lammps"), "{e}");
    assert!(!out.exists(), "a refused export wrote {}", out.display());
}

/// Table 2's cases differ only on some contact types: where a sample has none of those, two
/// cases are the same test, and a deterministic engine must give the same numbers bit for bit.
#[test]
fn cases_that_differ_on_absent_contacts_give_identical_tests() {
    for (p, same) in [(0.0, [(1, 2), (3, 4)]), (100.0, [(2, 3), (1, 4)])] {
        let mut s = Scene::default_for(2, 2.0, p);
        s.box_.width = Quantity::new(20.0, "mm");
        let dir = tempfile::tempdir().unwrap();
        bimix::io::write_prepared(dir.path(), &prepare(&s, 2, &Silent).unwrap()).unwrap();
        for (a, b) in same {
            let x = shear_prepared(dir.path(), a, Some(0.3e-3), 2, &Silent).unwrap();
            let y = shear_prepared(dir.path(), b, Some(0.3e-3), 1, &Silent).unwrap();
            assert_eq!(x.rows, y.rows, "P {p}%: cases {a} and {b}");
        }
    }
}


#[test]
fn the_preparation_and_the_shear_take_their_own_timesteps() {
    // The frictionless preparation runs at integration.preparation_dt_fraction of its critical
    // estimate, the frictional shear at integration.dt_fraction of its own (friction adds the
    // tangential mode); 0 makes the preparation follow dt_fraction.
    let mut s = Scene::default_for(2, 2.0, 50.0);
    s.box_.width = Quantity::new(20.0, "mm");
    s.integration.dt_fraction = 0.5;
    s.integration.preparation_dt_fraction = 0.8;
    let dir = tempfile::tempdir().unwrap();
    let p = prepare(&s, 1, &Silent).unwrap();
    approx::assert_relative_eq!(p.summary.dt_s / p.summary.dt_critical_s, 0.8, max_relative = 1e-12);
    bimix::io::write_prepared(dir.path(), &p).unwrap();
    let o = shear_prepared(dir.path(), 4, Some(0.1e-3), 1, &Silent).unwrap();
    let (loaded, mut sim) = bimix::protocol::load::load_prepared::<D2>(dir.path()).unwrap();
    let h = sim.walls[bimix::protocol::build::TOP].position();
    install_shear_box(&mut sim, &setup_for(&loaded, h, 0.1e-3, bimix::model::FrictionTable::table2(4).unwrap())).unwrap();
    approx::assert_relative_eq!(o.summary.dt_s, 0.5 * sim.critical_timestep(), max_relative = 1e-12);
    s.integration.preparation_dt_fraction = 0.0;
    let p = prepare(&s, 1, &Silent).unwrap();
    approx::assert_relative_eq!(p.summary.dt_s / p.summary.dt_critical_s, 0.5, max_relative = 1e-12);
}

/// Tables 4-5 from two seeds on a tiny plan: every cell sheared on both seeds' assemblies, Table 4's
/// rows the seed means (with their spread), Table 5's onset read on the mean difference curve with
/// each seed's own onset as the verdict's sample; a plan asking for more shear seeds than it
/// prepares is refused by name.
#[test]
fn tables_4_and_5_from_two_seeds_carry_each_seeds_tests() {
    use bimix::analysis::shear_tables::run_shear_tables;
    use bimix::analysis::tables::{Scale, TablePlan};
    use bimix::quantity::{Reading, Table};
    let mut plan = TablePlan::new(Table::Six, Scale::Reduced, 2, Some(&[2.0])).unwrap();
    plan.p_percent = vec![0.0, 50.0, 100.0];
    plan.box_mm = Some(12.0);
    plan.clearance_large_diameters = Some(1.0);
    let dir = tempfile::tempdir().unwrap();
    let e = run_shear_tables(&plan, None, 3, dir.path(), 2).err().expect("3 shear seeds of 2 prepared").to_string();
    assert!(e.contains("shear_seeds") && e.contains('3'), "{e}");
    let t = run_shear_tables(&plan, None, 2, dir.path(), 2).unwrap();
    // 3 P x 4 cases, each the mean of two tests (a guard stop would leave a cell with one).
    assert_eq!(t.table4.rows.len(), 12);
    for r in &t.table4.rows {
        assert!(r.seeds == 2 && r.seed_values.len() == 2 && r.seed_std_points.is_some(), "{r:?}");
        let (a, b) = (r.seed_values[0], r.seed_values[1]);
        assert!((r.ours_percent.unwrap() - 0.5 * (a + b)).abs() < 1e-12);
        assert_ne!(a, b, "two seeds' assemblies are two samples");
    }
    let csv = std::fs::read_to_string(dir.path().join("table4.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 24, "one line per test");
    assert!(csv.lines().next().unwrap().ends_with(",seed"));
    for r in &t.table5.rows {
        assert!(matches!(r.quantity, Reading::RangeMidpoint(_)));
        assert!(r.seed_values.len() <= 2 && r.seed_values.iter().all(|&p| (0.0..=100.0).contains(&p)), "{r:?}");
    }
    assert!(t.table5.markdown.contains("Seeds 1-2") && t.table4.markdown.contains("seeds 1-2"), "{}", t.table5.markdown);
}
