//! The readings of `bimix deviations` are physics, not bookkeeping: a geometric recount at zero gap
//! is the engine's own count, a gap only adds contacts, and friction in the preparation does what
//! friction does to a packing (fewer contacts when it acts while the contacts form, almost none
//! changed when it is switched on at equilibrium).

use bimix::io::write_prepared;
use bimix::measure::recount::Packing;
use bimix::model::ContactType;
use bimix::protocol::{prepare::prepare, Silent};
use bimix::scene::{units::Quantity, Scene};

fn case(dim: u32, alpha: f64, box_mm: f64) -> Scene {
    let mut s = Scene::default_for(dim, alpha, 50.0);
    s.box_.width = Quantity::new(box_mm, "mm");
    s.measure.clearance_large_diameters = 2.0;
    s
}

#[test]
fn zero_gap_recount_is_the_engines_count_and_gaps_only_add() {
    for (dim, alpha, b) in [(2, 2.0, 20.0), (3, 1.4, 9.0)] {
        let p = prepare(&case(dim, alpha, b), 1, &Silent).unwrap();
        let (a, m) = (&p.assembly, &p.summary);
        let packing = Packing { dim: a.dim, kind: &a.kind, radius: &a.radius, pos: &a.pos, width: m.box_mm * 1e-3, height: m.sample_height_mm * 1e-3 };
        let c = packing.coordination_within(0.0, dim + 1);
        assert_eq!((c.c_ll, c.c_ls, c.c_ss, c.c_pw), (m.c_ll, m.c_ls, m.c_ss, m.c_pw), "{dim}D recount");
        assert_eq!((c.z, c.zl, c.zl_nr, c.rattlers), (m.z, m.zl, m.zl_nr, m.rattlers));
        // Pair by pair: the same particles, the same overlaps.
        let mut engine: Vec<(usize, usize, ContactType)> = a.contacts.iter().filter(|c| c.overlap > 0.0).map(|c| (c.i.min(c.j), c.i.max(c.j), c.kind)).collect();
        let mut ours: Vec<(usize, usize, ContactType)> = packing.contacts_within(0.0).iter().map(|c| (c.i.min(c.j), c.i.max(c.j), c.kind)).collect();
        // (PW rows hold particle and wall index; both lists get the same ordering.)
        engine.sort_by_key(|x| (x.0, x.1, x.2.name()));
        ours.sort_by_key(|x| (x.0, x.1, x.2.name()));
        assert_eq!(engine, ours, "{dim}D: the same pairs");
        let ds = 1e-3;
        let mut last = c.z;
        for g in [0.001, 0.01, 0.05, 0.1] {
            let z = packing.coordination_within(g * ds, dim + 1).z;
            assert!(z >= last, "{dim}D: Z {z} at gap {g} below {last}");
            last = z;
        }
        assert!(last > c.z + 0.2, "{dim}D: a 10 % DS gap finds near contacts (Z {} -> {last})", c.z);
        // The circle count: only particles inside; for alpha 2 in 2D, a bulk Z above the whole
        // sample's (the walls and the free top hold fewer contacts).
        let mut centre = [0.5 * m.box_mm * 1e-3; 3];
        centre[a.dim - 1] = 0.5 * m.sample_height_mm * 1e-3;
        if a.dim == 2 {
            centre[2] = 0.0;
        }
        let (z_in, _) = packing.coordination_inside(0.0, centre, m.measure_radius_mm * 1e-3);
        assert!(z_in > c.z, "{dim}D: Z inside the circle {z_in} vs the whole sample {}", c.z);
    }
}

#[test]
fn friction_in_the_preparation_lowers_z_while_contacts_form_but_not_after() {
    // 3D at the default dt_fraction 0.5 never reached equilibrium before the timestep estimate
    // counted the tangential mode (unbalanced ratio 0.93 after 150,000 steps).
    for (dim, box_mm) in [(2, 25.0), (3, 9.0)] {
        let base = case(dim, 1.0, box_mm);
        let mut during = base.clone();
        during.compress.friction_case = 2;
        let mut after = during.clone();
        after.compress.friction_after_servo = true;
        let [b, d, a] = [&base, &during, &after].map(|s| prepare(s, 1, &Silent).unwrap());
        let z = |p: &bimix::record::Prepared| p.summary.z;
        // Frictional packings are hypostatic (Z -> d + 1 as mu grows), frictionless ones near 2d.
        assert!(z(&d) < z(&b) - 0.3, "{dim}D friction during the servo: Z {} vs frictionless {}", z(&d), z(&b));
        assert!(d.summary.porosity > b.summary.porosity + 0.01, "{dim}D looser: {} vs {}", d.summary.porosity, b.summary.porosity);
        // Switched on at equilibrium, friction only adds shear springs: the packing barely moves.
        assert!((z(&a) - z(&b)).abs() < 0.05, "{dim}D friction after the servo: Z {} vs {}", z(&a), z(&b));
        assert!((a.summary.porosity - b.summary.porosity).abs() < 0.002);
        // Both frictional runs end at the target stress, in equilibrium, at a shorter step.
        for p in [&d, &a] {
            assert!((p.summary.stress_top_pa - 1e5).abs() / 1e5 < base.compress.stress_tolerance);
            assert!(p.summary.unbalanced_ratio < base.compress.unbalanced_tolerance);
            assert!(p.assembly.contacts.iter().any(|c| c.ft.abs() > 0.0), "frictional contacts carry shear force");
            assert!(p.summary.dt_s < b.summary.dt_s, "{dim}D: the tangential mode shortens the step");
        }
        // The frictional case can be written and read like any other.
        let dir = std::env::temp_dir().join(format!("bimix_dev_fric_{}_{dim}", std::process::id()));
        write_prepared(&dir, &d).unwrap();
        let back = Scene::from_toml(&std::fs::read_to_string(dir.join("scene.toml")).unwrap()).unwrap();
        assert_eq!(back.compress.friction_case, 2);
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn impossible_friction_readings_are_refused_by_field() {
    let mut s = case(2, 1.0, 25.0);
    s.compress.friction_case = 5;
    let e = s.validate().unwrap_err().to_string();
    assert!(e.contains("compress.friction_case") && e.contains('5'), "{e}");
    let mut s = case(2, 1.0, 25.0);
    s.compress.friction_after_servo = true;
    let e = s.validate().unwrap_err().to_string();
    assert!(e.contains("compress.friction_after_servo"), "{e}");
    let o = bimix::studies::deviations::Options { out: std::env::temp_dir().join("bimix_dev_none"), seeds: 1, readings: vec!["kN".into()], jobs: 1 };
    let e = bimix::studies::deviations::run(&o).err().expect("unknown reading").to_string();
    assert!(e.contains("--readings") && e.contains("kn_per_mm"), "{e}");
    assert!(!o.out.exists(), "nothing written for a refused call");
}
