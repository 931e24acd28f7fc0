//! Cross-code tests: recorded YADE / LIGGGHTS / LAMMPS runs compared offline with bimix as it is
//! now, the exporter round trip and short-time dynamics against real peers, and a live four-code run.
//!
//! Live tests need `yade`, `liggghts` and `lmp` on PATH (`apt-get install -y yade liggghts lammps`). Without them
//! they print a loud banner and do not pass as if they had run: under CI (CI set) or with
//! BIMIX_REQUIRE_PEERS=1 they fail.

use bimix::crosscheck::{read_rows, verdicts, Row};
use bimix::stats::Verdict;
use bimix::code::{Code, Peer};
use bimix::export::export_scene;
use bimix::sweep::SweepSpec;
use std::path::Path;
use std::process::Command;

fn peers_or_explain(test: &str) -> bool {
    let missing: Vec<&str> = ["yade", "liggghts", "lmp"]
        .into_iter()
        .filter(|exe| Command::new("sh").arg("-c").arg(format!("command -v {exe}")).output().map(|o| !o.status.success()).unwrap_or(true))
        .collect();
    if missing.is_empty() {
        return true;
    }
    let msg = format!(
        "\n#####################################################################\n\
         ## {test}: NOT RUN - {} not on PATH.\n\
         ## Install with: apt-get update && apt-get install -y yade liggghts lammps\n\
         #####################################################################\n",
        missing.join(", ")
    );
    if std::env::var_os("CI").is_some() || std::env::var_os("BIMIX_REQUIRE_PEERS").is_some() {
        panic!("{msg}");
    }
    eprintln!("{msg}");
    false
}

/// Recorded peer runs (reference/crosscheck/*/crosscheck_runs.csv) against bimix's current results
/// for the same cases, judged by the equivalence test (90 % interval of peer - bimix against +-0.005
/// porosity, +-0.1 ZL and Z): no comparison may come out `differ`, and the ones the recording
/// decided as `agree` (recorded crosscheck.csv) must still agree.
fn offline(name: &str, spec: SweepSpec) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("reference/crosscheck").join(name);
    let recorded = read_rows(&dir.join("crosscheck_runs.csv")).unwrap();
    let mut judged = csv::Reader::from_path(dir.join("crosscheck.csv")).unwrap();
    let agreed: Vec<bimix::crosscheck::Verdict> =
        judged.deserialize().map(|r| r.unwrap()).filter(|v: &bimix::crosscheck::Verdict| v.verdict == Verdict::Agree).collect();
    let out = tempfile::tempdir().unwrap();
    spec.claim(out.path()).unwrap();
    let mut rows: Vec<Row> = recorded.iter().filter(|r| r.code != Code::Bimix).cloned().collect();
    // One thread per case, two cases at a time: on two cores that is more cases per second than
    // one case on two threads (the engine gives the same bits on any thread count).
    let cases = spec.cases();
    let order: Vec<usize> = (0..cases.len()).collect();
    let summaries = bimix::protocol::run_queue(&cases, &order, 2, |c| {
        bimix::protocol::thread_pool(1, "threads").unwrap().install(|| bimix::crosscheck::run_case(&spec, out.path(), c, Code::Bimix).unwrap())
    })
    .unwrap();
    rows.extend(cases.iter().zip(&summaries).map(|(c, s)| Row::of(c.index, s)));
    let v = verdicts(&rows);
    assert!(v.len() >= 2 * spec.p_percent.len(), "both peers at every P: {}", v.len());
    let report = bimix::crosscheck::report(&rows, &v, name);
    eprintln!("{report}");
    assert!(v.iter().all(|x| x.verdict != Verdict::Differ), "a peer differs from bimix:\n{report}");
    for a in &agreed {
        let now = v.iter().find(|x| x.p_percent == a.p_percent && x.code == a.code && x.quantity == a.quantity).unwrap();
        assert_eq!(now.verdict, Verdict::Agree, "P {} {} {}: agreed when recorded, now {:?}\n{report}", a.p_percent, a.code, a.quantity, now.verdict);
    }
}

#[test]
fn recorded_peers_agree_with_bimix_2d() {
    let s = recorded_protocol("2d_alpha2_b24", bimix::crosscheck::scene(2, 2.0, Some(24.0), None, 1).unwrap());
    offline("2d_alpha2_b24", SweepSpec::new(s, vec![0.0, 50.0, 100.0], 4).unwrap());
}

/// The scene fields the recorded peers ran with where they differ from today's defaults
/// (recorded.toml, `protocol_patch`): a comparison runs one protocol in all three codes.
fn recorded_protocol(name: &str, s: bimix::scene::Scene) -> bimix::scene::Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("reference/crosscheck").join(name).join("recorded.toml");
    let rec: toml::Value = toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    match rec.get("protocol_patch").and_then(|v| v.as_str()) {
        Some(p) => s.patched(&bimix::scene::patch::parse_list(p).unwrap()).unwrap(),
        None => s,
    }
}

/// The large recorded set: 2D alpha 2, B 40 mm (Table 6's reduced box), 8 seeds per P per code.
#[test]
fn recorded_peers_agree_with_bimix_2d_b40() {
    let s = recorded_protocol("2d_alpha2_b40", bimix::crosscheck::scene(2, 2.0, Some(40.0), None, 1).unwrap());
    assert_eq!(s.deposit.max_floating_fraction, 0.01, "the peers of this set ended their deposits at 1 % floating");
    offline("2d_alpha2_b40", SweepSpec::new(s, vec![0.0, 20.0, 40.0, 60.0, 80.0, 100.0], 8).unwrap());
}

/// The recorded direct shear set (reference/crosscheck/shear_2d_alpha2_b40/: one packing per P and
/// seed prepared by bimix, sheared by bimix, LAMMPS and YADE). Offline: the recorded verdicts are
/// what the equivalence test says of the recorded rows (crosscheck_shear.csv = verdicts(runs)), and
/// bimix, rerun on three of the samples (P 0, 50, 100 %, seed 1, case 2: prepare, then shear), gives
/// the recorded bimix rows bit for bit, so the peers' rows still face today's bimix.
#[test]
fn recorded_shear_set_is_todays_bimix() {
    use bimix::crosscheck::shear::{read_runs, verdicts as shear_verdicts, ShearRun, ShearVerdict};
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("reference/crosscheck/shear_2d_alpha2_b40");
    let runs = read_runs(&dir.join("crosscheck_shear_runs.csv")).unwrap();
    let recorded: Vec<ShearVerdict> = csv::Reader::from_path(dir.join("crosscheck_shear.csv")).unwrap().deserialize().map(|r| r.unwrap()).collect();
    let now = shear_verdicts(&runs);
    assert_eq!(now.len(), recorded.len());
    for (a, b) in now.iter().zip(&recorded) {
        assert_eq!((a.p_percent, a.case, a.code, a.samples, a.verdict), (b.p_percent, b.case, b.code, b.samples, b.verdict));
        for (x, y) in [(a.diff, b.diff), (a.lo, b.lo), (a.hi, b.hi)] {
            assert!((x - y).abs() < 1e-9, "P {} case {} {}: {x} now, {y} recorded", a.p_percent, a.case, a.code);
        }
    }
    let spec = SweepSpec::new(bimix::crosscheck::scene(2, 2.0, Some(40.0), None, 1).unwrap(), vec![0.0, 50.0, 100.0], 1).unwrap();
    let out = tempfile::tempdir().unwrap();
    spec.claim(out.path()).unwrap();
    let cases = spec.cases();
    let order: Vec<usize> = (0..cases.len()).collect();
    let again = bimix::protocol::run_queue(&cases, &order, 2, |c| {
        bimix::crosscheck::run_case(&spec, out.path(), c, Code::Bimix).unwrap();
        let prepared = spec.case_dir(out.path(), c).join("bimix");
        ShearRun::of(&bimix::protocol::shear::shear_prepared(&prepared, 2, None, 1, &bimix::protocol::Silent).unwrap().summary)
    })
    .unwrap();
    for r in &again {
        let rec = runs.iter().find(|x| x.code == Code::Bimix && x.case == 2 && x.seed == r.seed && x.p_percent == r.p_percent).unwrap();
        assert_eq!(
            (r.n_particles, r.steps, r.phi_max_deg, r.displacement_at_peak_mm, r.tau_peak_kpa, r.sigma_kpa),
            (rec.n_particles, rec.steps, rec.phi_max_deg, rec.displacement_at_peak_mm, rec.tau_peak_kpa, rec.sigma_kpa),
            "P {} seed {}: bimix's shear moved since the set was recorded (rerun it: reference/crosscheck/shear_2d_alpha2_b40/recorded.toml)",
            r.p_percent,
            r.seed
        );
    }
}

/// 2D alpha 5 in Table 6's reduced box (B 50 mm, circle 2 DL from the walls), 24 seeds per P per code.
#[test]
fn recorded_peers_agree_with_bimix_2d_alpha5() {
    let s = recorded_protocol("2d_alpha5_b50", bimix::crosscheck::scene(2, 5.0, Some(50.0), None, 1).unwrap());
    assert_eq!(s.measure.clearance_large_diameters, 2.0, "the reduced box's circle, as Table 6 measures it");
    offline("2d_alpha5_b50", SweepSpec::new(s, vec![40.0, 60.0, 70.0, 80.0], 24).unwrap());
}

#[test]
fn recorded_peers_agree_with_bimix_3d() {
    let s = recorded_protocol("3d_alpha1_b6", bimix::crosscheck::scene(3, 1.0, Some(6.0), None, 1).unwrap());
    offline("3d_alpha1_b6", SweepSpec::new(s, vec![0.0, 50.0, 100.0], 4).unwrap());
}

/// The large 3D set: alpha 1.4, B 14 mm (1,573-2,793 spheres), 8 seeds per P per code.
#[test]
fn recorded_peers_agree_with_bimix_3d_b14() {
    let s = recorded_protocol("3d_alpha1.4_b14", bimix::crosscheck::scene(3, 1.4, Some(14.0), None, 1).unwrap());
    offline("3d_alpha1.4_b14", SweepSpec::new(s, vec![20.0, 40.0, 60.0, 80.0], 8).unwrap());
}

fn tiny_scene(dim: u32) -> bimix::scene::Scene {
    if dim == 2 {
        bimix::crosscheck::scene(2, 1.0, Some(12.0), None, 1).unwrap()
    } else {
        // A read-back probe, not a measurement: a clearance that leaves a one-DL circle in 5 mm.
        let mut s = bimix::scene::Scene::default_for(3, 1.0, 0.0);
        s.override_with(&bimix::scene::CaseOptions { box_mm: Some(5.0), kn: Some(4e4), seed: Some(1), ..Default::default() });
        s.measure.clearance_large_diameters = 1.5;
        s.validate().unwrap();
        s
    }
}

/// What YADE reads back (zero steps): count, radii, positions, masses, inertia, stiffnesses,
/// timestep, damping, gravity, walls.
#[test]
fn yade_reads_back_what_bimix_exported() {
    if !peers_or_explain("yade_reads_back_what_bimix_exported") {
        return;
    }
    for dim in [2, 3] {
        let s = tiny_scene(dim);
        let dir = tempfile::tempdir().unwrap();
        let ex = dir.path().join("export");
        let spec = export_scene(&s, Peer::Yade, &ex).unwrap();
        let out = dir.path().join("probe");
        let driver = concat!(env!("CARGO_MANIFEST_DIR"), "/yade_scripts/prepare.py");
        let o = Command::new("yade").args(["-n", "-x", driver]).arg(&ex).arg(&out).args(["--steps", "0"]).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let st: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("stiffness.json")).unwrap()).unwrap();
        assert_eq!(st["pair_kn"].as_f64().unwrap(), spec.pair_kn);
        assert_eq!(st["wall_kn"].as_f64().unwrap(), spec.wall_kn);
        assert_eq!(st["pair_ks"].as_f64().unwrap(), spec.pair_ks);
        assert!((st["dt"].as_f64().unwrap() - spec.dt).abs() <= 4.0 * f64::EPSILON * spec.dt, "dt");
        assert_eq!(st["damping"].as_f64().unwrap(), spec.local_damping);
        assert_eq!(st["walls"].as_array().unwrap().len(), spec.walls.len());
        let mut r = csv::Reader::from_path(out.join("bodies.csv")).unwrap();
        let exported = bimix::io::read_particles(&ex.join("particles.csv")).unwrap();
        let rows: Vec<Vec<f64>> = r.records().map(|x| x.unwrap().iter().map(|v| v.parse().unwrap()).collect()).collect();
        assert_eq!(rows.len(), exported.len());
        let rho = spec.density;
        for (y, e) in rows.iter().zip(&exported) {
            assert_eq!(y[1], e.radius);
            assert_eq!((y[4], y[5]), (e.x, e.y));
            let (m, i) = if dim == 2 {
                let m = rho * std::f64::consts::PI * e.radius.powi(2);
                (m, 0.5 * m * e.radius.powi(2))
            } else {
                let m = rho * 4.0 / 3.0 * std::f64::consts::PI * e.radius.powi(3);
                (m, 0.4 * m * e.radius.powi(2))
            };
            assert!((y[2] - m).abs() <= 1e-12 * m && (y[3] - i).abs() <= 1e-12 * i, "mass/inertia of {}", e.id);
        }
    }
}

/// Same cloud, same dt, same law: YADE and bimix follow the same trajectory until round-off
/// differences grow. Measured on this case at dt = 0.3 of critical: the largest distance is 0
/// after 4000 steps, 2e-15 m after 8000 (first impacts on the floor and between particles
/// included), then grows exponentially as collisions amplify the round-off (2e-9 m at 9000, 3e-5 m
/// at 15000): chaos, not a model difference. At the default dt = 0.5 the same physical time comes
/// in fewer steps: 1e-19 m after 3000 steps, 7e-17 m after 4000 (2 contacts), 4e-8 m at 6000,
/// 2e-5 m at 8000. So: every particle within 1e-12 m after 8000 steps at dt 0.3 and after 4000 at
/// dt 0.5. (The probe steps under the real gravity: the deposition's gravity factor belongs to the
/// deposit stage, not to these raw steps, in both codes.)
#[test]
fn yade_and_bimix_follow_the_same_early_trajectory() {
    if !peers_or_explain("yade_and_bimix_follow_the_same_early_trajectory") {
        return;
    }
    for (dt_fraction, steps) in [(0.3, 8000u64), (0.5, 4000)] {
        let mut s = tiny_scene(2);
        // The probe's steps are the preparation's: its own step fraction.
        s.integration.preparation_dt_fraction = dt_fraction;
        let dir = tempfile::tempdir().unwrap();
        let ex = dir.path().join("export");
        export_scene(&s, Peer::Yade, &ex).unwrap();
        let out = dir.path().join("probe");
        let driver = concat!(env!("CARGO_MANIFEST_DIR"), "/yade_scripts/prepare.py");
        let o = Command::new("yade").args(["-n", "-x", driver]).arg(&ex).arg(&out).args(["--steps", &steps.to_string()]).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let mut sim = bimix::protocol::build::build::<bimix::dim::D2>(&s).unwrap();
        sim.run(steps).unwrap();
        let touching = sim.contacts().len();
        let mut r = csv::Reader::from_path(out.join("bodies.csv")).unwrap();
        let mut worst: f64 = 0.0;
        for (k, rec) in r.records().enumerate() {
            let y: Vec<f64> = rec.unwrap().iter().map(|v| v.parse().unwrap()).collect();
            let p = sim.particles.pos[k];
            worst = worst.max(((y[4] - p.x).powi(2) + (y[5] - p.y).powi(2)).sqrt());
        }
        eprintln!("dt {dt_fraction}, after {steps} steps: {touching} contacts, largest YADE-bimix distance {worst:.3e} m");
        assert!(touching > 0, "the window must include impacts (dt {dt_fraction})");
        assert!(worst < 1e-12, "trajectories differ by {worst} m after {steps} steps (dt {dt_fraction})");
    }
}

/// One small case through all four codes for real, judged by the equivalence test: 2D alpha 1,
/// P 50 %, B 12 mm (~140 disks), 12 seeds per code. Each run reaches the target stress and a dense
/// frictionless packing; Z must come out `agree` with every peer (measured here: 90 % intervals
/// [-0.05, +0.03] and [-0.04, +0.06] for YADE and LIGGGHTS against +-0.1, so 12 seeds are enough), and nothing may
/// `differ`. Porosity in this box's 2 mm circle spreads by 0.013-0.018 per seed, too much to
/// decide +-0.005 with 12 seeds: it stays `inconclusive` (the report gives the seeds it would take).
#[test]
fn live_cross_code_equivalence_on_a_small_case() {
    if !peers_or_explain("live_cross_code_equivalence_on_a_small_case") {
        return;
    }
    let s = tiny_scene(2);
    let spec = SweepSpec::new(s, vec![50.0], 12).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let (rows, v) = bimix::crosscheck::run(&spec, dir.path(), &Peer::ALL, 2).unwrap();
    assert_eq!(rows.len(), 48);
    for r in &rows {
        assert!((r.stress_top_pa - 1e5).abs() < 2e3, "{}: stress {}", r.code, r.stress_top_pa);
        assert!(r.z > 3.5 && r.z < 4.6, "{}: Z {}", r.code, r.z);
        assert!(r.porosity > 0.07 && r.porosity < 0.22, "{}: porosity {}", r.code, r.porosity);
    }
    assert_eq!(v.len(), 9, "three peers x porosity, ZL, Z");
    let report = std::fs::read_to_string(dir.path().join("crosscheck.md")).unwrap();
    eprintln!("{report}");
    for x in &v {
        assert_ne!(x.verdict, Verdict::Differ, "{x:?}\n{report}");
        if x.quantity == bimix::quantity::Quantity::Z {
            assert_eq!(x.verdict, Verdict::Agree, "{x:?}\n{report}");
        }
    }
    for f in ["crosscheck.csv", "crosscheck_runs.csv", "crosscheck.md", "crosscheck_zl_vs_p.png", "crosscheck_diff_zl.png", "crosscheck_porosity_vs_p.svg"] {
        assert!(dir.path().join(f).exists(), "{f}");
    }
}

/// The strongest like-for-like check: bimix's own prepared packing, exported with `--from`, is
/// re-equilibrated under the servo by each peer and measured with bimix's code. The peers only
/// resettle it, so porosity and ZL must agree far below the seed spread.
#[test]
fn peers_measure_a_bimix_packing_as_bimix_does() {
    if !peers_or_explain("peers_measure_a_bimix_packing_as_bimix_does") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let prep = dir.path().join("prepared");
    let mut s = bimix::crosscheck::scene(2, 2.0, Some(24.0), None, 1).unwrap();
    s.mixture.p_percent = 50.0;
    let p = bimix::protocol::prepare::prepare(&s, 2, &bimix::protocol::Silent).unwrap();
    bimix::io::write_prepared(&prep, &p).unwrap();
    for code in Peer::ALL {
        let export = dir.path().join(format!("{code:?}/export"));
        let res = dir.path().join(format!("{code:?}/result"));
        let spec = bimix::export::export_prepared(&prep, code, &export).unwrap();
        assert!(spec.prepared && spec.n_particles == p.assembly.radius.len());
        bimix::crosscheck::peers::run(code, &export, &res, &dir.path().join(format!("{code:?}.log"))).unwrap();
        let m = bimix::protocol::load::measure_peer(&res).unwrap();
        eprintln!("{code:?}: porosity {:.5} vs {:.5}, ZL {:.4} vs {:.4}", m.porosity, p.summary.porosity, m.zl, p.summary.zl);
        assert_eq!(m.steps_deposit, 0, "{code:?} went straight to the servo");
        assert!((m.porosity - p.summary.porosity).abs() < 1e-3, "{code:?} porosity {} vs {}", m.porosity, p.summary.porosity);
        assert!((m.zl - p.summary.zl).abs() < 0.05, "{code:?} ZL {} vs {}", m.zl, p.summary.zl);
        assert!((m.stress_top_pa - 1e5).abs() < 1e3, "{code:?} stress {}", m.stress_top_pa);
    }
}

/// Run a LAMMPS-family deck (`-in DECK`, its folder as `drivers`, `export` and `out` set, then
/// `vars`, no log file) in `cwd`; its output, for the caller's assertions.
fn run_deck(exe: &str, deck: &Path, ex: &Path, out: &Path, vars: &[(&str, &str)], cwd: &Path) -> std::process::Output {
    let mut c = Command::new(exe);
    c.arg("-in").arg(deck).arg("-var").arg("drivers").arg(deck.parent().unwrap());
    c.arg("-var").arg("export").arg(ex).arg("-var").arg("out").arg(out);
    for (k, v) in vars {
        c.arg("-var").arg(k).arg(v);
    }
    c.arg("-log").arg("none").current_dir(cwd).output().unwrap()
}

/// What LIGGGHTS and LAMMPS read back (zero steps, `*_inputs/readback.in`): count, types, radii,
/// positions bit for bit, and the disk mass rho pi r^2 (2D) / sphere mass (3D): the two codes take
/// different masses from the same density in 2D, so the export writes each its own.
#[test]
fn lammps_family_reads_back_what_bimix_exported() {
    if !peers_or_explain("lammps_family_reads_back_what_bimix_exported") {
        return;
    }
    for (code, exe) in [(Peer::Liggghts, "liggghts"), (Peer::Lammps, "lmp")] {
        for dim in [2u32, 3] {
            let dir = tempfile::tempdir().unwrap();
            let (ex, out) = (dir.path().join("ex"), dir.path().join("out"));
            let mut s = tiny_scene(dim);
            s.mixture.alpha = 2.0;
            s.mixture.p_percent = 50.0;
            s.measure.clearance_large_diameters = 0.0;
            s.box_.width = bimix::scene::units::Quantity::new(if dim == 2 { 24.0 } else { 9.0 }, "mm");
            let spec = export_scene(&s, code, &ex).unwrap();
            std::fs::create_dir_all(&out).unwrap();
            let deck = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("{code}_inputs/readback.in"));
            let o = run_deck(exe, &deck, &ex, &out, &[], &out);
            assert!(o.status.success(), "{code} readback failed");
            let rows = bimix::io::read_particles(&ex.join("particles.csv")).unwrap();
            let dump = std::fs::read_to_string(out.join("readback.dump")).unwrap();
            let atoms: Vec<Vec<f64>> = dump.lines().skip(9).map(|l| l.split_whitespace().map(|x| x.parse().unwrap()).collect()).collect();
            assert_eq!(atoms.len(), rows.len(), "{code} {dim}D count");
            assert_eq!(spec.n_particles, rows.len());
            let rho = spec.density;
            for (a, r) in atoms.iter().zip(&rows) {
                assert_eq!(a[0] as usize, r.id + 1, "ids are bimix's + 1");
                let large = r.kind == bimix::model::Kind::Large;
                assert_eq!(a[1] as u32, if large { 2 } else { 1 }, "type of {}", r.id);
                assert_eq!(a[2], r.radius, "radius of {}", r.id);
                let m = if dim == 2 { rho * std::f64::consts::PI * r.radius.powi(2) } else { rho * 4.0 / 3.0 * std::f64::consts::PI * r.radius.powi(3) };
                assert!((a[3] - m).abs() <= 1e-12 * m, "{code} {dim}D mass of {}: {} vs {m}", r.id, a[3]);
                assert_eq!((a[4], a[5]), (r.x, r.y), "position of {}", r.id);
                if dim == 3 {
                    assert_eq!(a[6], r.z.unwrap());
                }
            }
        }
    }
}

/// The race's plumbing, live, on a small settled scene (2D alpha 2, ~1,000 disks, 300 steps, 1 and
/// 2 threads/ranks): every code reports its rows, and all four move the same packing the same way
/// in those steps (largest displacement within 5 % of bimix's: released from its servo, the
/// packing creeps by ~2e-5 m under the fixed lid; a peer that built another scene, stiffness or
/// timestep would not match it). Speed itself is measured by `bimix bench --vs`, not asserted.
#[test]
fn race_runs_the_same_scene_in_all_four_codes() {
    if !peers_or_explain("race_runs_the_same_scene_in_all_four_codes") {
        return;
    }
    use bimix::bench::race::{race, RaceOptions, RaceScene};
    let out = tempfile::tempdir().unwrap();
    let opts = RaceOptions {
        scenes: vec![RaceScene::new(2, 2.0, 1000)],
        peers: Peer::ALL.to_vec(),
        threads: vec![1, 2],
        steps: 300,
        repeats: 2,
        out: out.path().to_path_buf(),
        processes_exe: Some(env!("CARGO_BIN_EXE_bimix").into()),
    };
    let rows = race(&opts, &bimix::protocol::Silent).unwrap();
    assert_eq!(rows.len(), 16, "4 codes x 2 thread counts x 2 rounds: {rows:#?}");
    for k in 0..2 {
        assert_eq!(rows.iter().filter(|r| r.repeat == k).count(), 8, "round {k}: {rows:#?}");
    }
    let bimix_d = rows.iter().find(|r| r.code == Code::Bimix && r.threads == 1).unwrap().max_displacement_m;
    assert!(bimix_d > 1e-7, "the packing should creep a little: {bimix_d}");
    for r in &rows {
        assert_eq!(r.particles, rows[0].particles, "{r:?}");
        assert_eq!(r.steps, 300);
        assert!(r.wall_seconds > 0.0 && r.ratio_vs_bimix.is_finite() && r.ratio_vs_bimix > 0.0, "{r:?}");
        // bimix's cells carry the host's memory sweep of the same size and thread count; the peers' none.
        match (r.code, r.host_sweep_gbps) {
            (Code::Bimix, Some(g)) => assert!(g.is_finite() && g > 0.1, "{r:?}"),
            (Code::Bimix, None) => panic!("a bimix cell without its memory sweep: {r:?}"),
            (_, h) => assert_eq!(h, None, "{r:?}"),
        }
        // ... and the hand-off costs of that round, measured (times, not ordered here: on an idle
        // host parked is the slower, 79-1,896 us against 0.2-1.2 us, but beside a test run the
        // spinning thread can wait for a core longer than a parked one takes to wake: 3,986 us
        // awake against 1,919 parked was seen; the ordering is the bench's to record, not a test's).
        match (r.code, r.handoff) {
            (Code::Bimix, Some(h)) => {
                let times = [h.rayon_awake_us, h.rayon_parked_us, h.condvar_round_trip_us, h.spin_round_trip_us];
                assert!(times.iter().all(|t| t.is_finite() && *t > 0.0), "{r:?}")
            }
            (Code::Bimix, None) => panic!("a bimix cell without its hand-off costs: {r:?}"),
            (_, h) => assert_eq!(h, None, "{r:?}"),
        }
        // bimix's one-thread cells carry the two-process yardstick of their round: two copies ran
        // (each at a positive rate) and their timed windows were compared.
        match (r.code, r.threads, r.two_processes) {
            (Code::Bimix, 1, Some(tp)) => assert!(tp.rates.iter().all(|x| x.is_finite() && *x > 0.0) && (0.0..=1.0).contains(&tp.overlap), "{r:?}"),
            (Code::Bimix, 1, None) => panic!("a bimix one-thread cell without the two-process yardstick: {r:?}"),
            (_, _, tp) => assert_eq!(tp, None, "{r:?}"),
        }
        let rel = (r.max_displacement_m - bimix_d).abs() / bimix_d;
        assert!(rel < 0.05, "{} on {} threads moved the packing by {:.3e} m, bimix by {bimix_d:.3e} m", r.code, r.threads, r.max_displacement_m);
    }
    // Written as it went: bench.json holds the same rows, bench.md a line per code.
    let back = bimix::bench::race::read_rows(&out.path().join("bench.json"));
    assert_eq!(back, rows);
    let md = std::fs::read_to_string(out.path().join("bench.md")).unwrap();
    for c in ["| bimix |", "| yade |", "| liggghts |", "| lammps |", "| host x2 |", "| 2 processes |"] {
        assert!(md.contains(c), "{md}");
    }
}

/// A LIGGGHTS run that is signalled (Ctrl-C, a killed job) quits without writing
/// restart_forced_liggghts_<step>.data anywhere: not into its output folder, not into the
/// caller's directory (`write_restart_on_signal no` in the drivers; without it, LIGGGHTS 3.8.0
/// writes one on the first SIGINT).
#[cfg(unix)]
#[test]
fn a_signalled_liggghts_run_writes_no_restart_file() {
    if !peers_or_explain("a_signalled_liggghts_run_writes_no_restart_file") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let ex = dir.path().join("export");
    let s = bimix::crosscheck::scene(2, 2.0, Some(60.0), None, 1).unwrap();
    export_scene(&s, Peer::Liggghts, &ex).unwrap();
    let (exe, driver) = bimix::crosscheck::peers::locate(Peer::Liggghts).unwrap();
    let out = dir.path().join("res");
    std::fs::create_dir_all(&out).unwrap();
    let drivers = driver.parent().unwrap();
    let child = Command::new(exe)
        .arg("-in")
        .arg(&driver)
        .arg("-var").arg("drivers").arg(drivers)
        .arg("-var").arg("export").arg(&ex)
        .arg("-var").arg("out").arg(&out)
        .current_dir(&out)
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_secs(2));
    Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    let o = child.wait_with_output().unwrap();
    let log = String::from_utf8_lossy(&o.stdout);
    assert!(!log.contains("Forced restart written"), "{log}");
    let restarts = |d: &Path| std::fs::read_dir(d).unwrap().filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().starts_with("restart_forced")).count();
    assert_eq!(restarts(&out), 0, "a restart file in the output folder");
    assert_eq!(restarts(Path::new(".")), 0, "a restart file in the caller's directory");
    assert!(!out.join("run.json").exists(), "an interrupted run left a run.json: {log}");
}

/// The README's peer flow, run as the README writes it (its lines read from README.md, with
/// `yade|liggghts|lammps` taken each way), from a fresh folder that holds only the
/// driver folders: every step succeeds, `bimix measure` writes a timed summary, and nothing is
/// left beside `ex` and `res`. (The LIGGGHTS flow failed: no scene.toml in its result folder,
/// wall_seconds -1, log.liggghts in the caller's folder.)
#[test]
fn the_readme_peer_flows_work_from_any_folder_and_leave_nothing_behind() {
    if !peers_or_explain("the_readme_peer_flows_work_from_any_folder_and_leave_nothing_behind") {
        return;
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let line = |start: &str| -> String {
        let l = readme.lines().find(|l| l.starts_with(start)).unwrap_or_else(|| panic!("README has no line starting {start:?}"));
        l.split('#').next().unwrap().trim().to_string()
    };
    let export = line("bimix export --to yade|liggghts|lammps --dim");
    let measure = line("bimix measure --from res");
    let bin = Path::new(env!("CARGO_BIN_EXE_bimix")).parent().unwrap().to_path_buf();
    let path = format!("{}:{}", bin.display(), std::env::var("PATH").unwrap_or_default());
    let flows = [
        ("yade", line("yade -n -x yade_scripts/prepare.py")),
        ("liggghts", line("liggghts -log none -in liggghts_inputs/prepare.in")),
        ("lammps", line("lmp -log none -in lammps_inputs/prepare.in")),
    ];
    for (code, run) in flows {
        let cwd = tempfile::tempdir().unwrap();
        for d in ["yade_scripts", "liggghts_inputs", "lammps_inputs"] {
            std::os::unix::fs::symlink(root.join(d), cwd.path().join(d)).unwrap();
        }
        for cmd in [export.replace("yade|liggghts|lammps", code), run.clone(), measure.clone()] {
            let o = Command::new("sh").arg("-c").arg(&cmd).current_dir(cwd.path()).env("PATH", &path).output().unwrap();
            assert!(o.status.success(), "{code}: `{cmd}` failed:\n{}\n{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
        }
        let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(cwd.path().join("res/summary.json")).unwrap()).unwrap();
        let t = v["wall_seconds"].as_f64().unwrap();
        assert!(t > 0.0 && t < 3600.0, "{code}: wall_seconds {t}");
        assert!(v["porosity"].as_f64().unwrap() > 0.05 && v["porosity"].as_f64().unwrap() < 0.3, "{code}: {v}");
        let mut left: Vec<String> = std::fs::read_dir(cwd.path()).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        left.sort();
        assert_eq!(left, ["ex", "lammps_inputs", "liggghts_inputs", "res", "yade_scripts"], "{code}: the flow left files in the caller's folder");
    }
}

/// LAMMPS has no local damping style in this version; its decks emulate bimix's (F - c |F| sign v
/// per component, fix addforce). Measured in free fall, where the answer is known: over 2,000 raw
/// steps the top particle of a 2D cloud (nothing below it stops in that time) drops by
/// (1 - c) g t^2 / 2 in both codes, to within the first half-step, which neither damps (v = 0):
/// a relative excess c / ((1 - c) n) = 0.12 %. Undamped it would drop 1 / (1 - c) = 3.3x as far.
#[test]
fn lammps_damping_emulation_matches_bimix_in_free_fall() {
    if !peers_or_explain("lammps_damping_emulation_matches_bimix_in_free_fall") {
        return;
    }
    let steps = 2000u64;
    let s = tiny_scene(2);
    let dir = tempfile::tempdir().unwrap();
    let (ex, out) = (dir.path().join("ex"), dir.path().join("out"));
    let spec = export_scene(&s, Peer::Lammps, &ex).unwrap();
    std::fs::create_dir_all(&out).unwrap();
    let deck = Path::new(env!("CARGO_MANIFEST_DIR")).join("lammps_inputs/readback.in");
    let o = run_deck("lmp", &deck, &ex, &out, &[("steps", &steps.to_string())], &out);
    assert!(o.status.success(), "lammps probe failed");
    let rows = bimix::io::read_particles(&ex.join("particles.csv")).unwrap();
    let top = (0..rows.len()).max_by(|&a, &b| rows[a].y.total_cmp(&rows[b].y)).unwrap();
    let dump = std::fs::read_to_string(out.join("readback.dump")).unwrap();
    let atom: Vec<f64> = dump.lines().skip(9).nth(top).unwrap().split_whitespace().map(|x| x.parse().unwrap()).collect();
    let lammps_drop = rows[top].y - atom[5];
    let mut sim = bimix::protocol::build::build::<bimix::dim::D2>(&s).unwrap();
    sim.run(steps).unwrap();
    let bimix_drop = rows[top].y - sim.particles.pos[top].y;
    let t = steps as f64 * spec.dt;
    let c = spec.local_damping;
    let expected = (1.0 - c) * spec.gravity * t * t / 2.0;
    eprintln!("free fall over {steps} steps: LAMMPS {lammps_drop:.6e} m, bimix {bimix_drop:.6e} m, (1 - c) g t^2 / 2 = {expected:.6e} m");
    assert!(c > 0.5, "the scene damps (c = {c})");
    for (code, d) in [("lammps", lammps_drop), ("bimix", bimix_drop)] {
        assert!(((d - expected) / expected).abs() < 3e-3, "{code}: drop {d} m against {expected} m");
    }
    assert!(((lammps_drop - bimix_drop) / bimix_drop).abs() < 3e-3, "LAMMPS {lammps_drop} vs bimix {bimix_drop}");
}

/// True disks (`fix nve/sphere disc`, I = m r^2 / 2) against spheres held in the plane (I = 2/5 m
/// r^2, what YADE and LIGGGHTS run) in LAMMPS, on the same exported cloud: the frictionless
/// preparation never loads a rotation (no tangential force, so no torque), so the inertia cannot
/// enter and the two runs write the same packing, byte for byte. The question is the shear's.
#[test]
fn lammps_disks_and_spheres_in_the_plane_prepare_the_same_packing() {
    if !peers_or_explain("lammps_disks_and_spheres_in_the_plane_prepare_the_same_packing") {
        return;
    }
    let mut s = bimix::crosscheck::scene(2, 2.0, Some(24.0), None, 1).unwrap();
    s.mixture.p_percent = 50.0;
    let dir = tempfile::tempdir().unwrap();
    let ex = dir.path().join("ex");
    export_scene(&s, Peer::Lammps, &ex).unwrap();
    let (exe, deck) = bimix::crosscheck::peers::locate(Peer::Lammps).unwrap();
    let mut dumps = vec![];
    for disc in ["1", "0"] {
        let out = dir.path().join(format!("disc{disc}"));
        let o = run_deck(exe.to_str().unwrap(), &deck, &ex, &out, &[("disc", disc)], dir.path());
        assert!(o.status.success() && out.join("run.json").exists(), "disc {disc}: {}", String::from_utf8_lossy(&o.stdout));
        let log = std::fs::read_to_string(out.join("log.lammps")).unwrap();
        assert!(log.contains(if disc == "1" { "nve/sphere disc" } else { "fix integr grains nve/sphere\n" }), "disc {disc}: the integrator it asked for");
        dumps.push(std::fs::read(out.join("atoms.dump")).unwrap());
    }
    assert!(dumps[0].len() > 1000);
    assert!(dumps[0] == dumps[1], "disks and spheres in the plane prepared different packings");
}

/// The shear driver's Python callback (the rotations' damping) needs LAMMPS' Python module and
/// numpy in the system Python that lmp embeds; without them the live shear tests say so loudly
/// (and fail under CI or BIMIX_REQUIRE_PEERS=1, like a missing peer).
fn lammps_python_or_explain(test: &str) -> bool {
    if !peers_or_explain(test) {
        return false;
    }
    let ok = Command::new("/usr/bin/python3").args(["-c", "import lammps, numpy"]).output().map(|o| o.status.success()).unwrap_or(false);
    if ok {
        return true;
    }
    let msg = format!(
        "\n#####################################################################\n\
         ## {test}: NOT RUN - LAMMPS' Python module or numpy is missing.\n\
         ## Install with: apt-get install -y python3-lammps python3-numpy\n\
         #####################################################################\n"
    );
    if std::env::var_os("CI").is_some() || std::env::var_os("BIMIX_REQUIRE_PEERS").is_some() {
        panic!("{msg}");
    }
    eprintln!("{msg}");
    false
}

/// A small binary sample for the shear tests: 2D alpha 2, P 50 %, B 20 mm (the smallest box that leaves a measurement circle at alpha 2), prepared by bimix.
fn prepared_shear_sample(dir: &Path, seed: u64) -> std::path::PathBuf {
    let mut s = bimix::crosscheck::scene(2, 2.0, Some(20.0), None, seed).unwrap();
    s.mixture.p_percent = 50.0;
    let p = bimix::protocol::prepare::prepare(&s, 1, &bimix::protocol::Silent).unwrap();
    let prep = dir.join(format!("prepared_s{seed}"));
    bimix::io::write_prepared(&prep, &p).unwrap();
    prep
}

/// LAMMPS and YADE shear the exported split box as bimix does: the same packing, box, friction
/// (case 2), servo and timestep give the same reactions at the start (the bounded walls as plates
/// or thin boxes, the flanges, the lid: to 1e-6 relative), the same early curve (tau/sigma within
/// 0.5 deg over the first 0.1 mm, before the trajectories part), and a peak in the same place
/// (phi_max within 3 deg: one sample, chaotic after the peak), read back in bimix's shear schema;
/// each peer writes in its own folder only.
#[test]
fn peers_shear_the_split_box_as_bimix_does() {
    if !lammps_python_or_explain("peers_shear_the_split_box_as_bimix_does") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let prep = prepared_shear_sample(dir.path(), 1);
    let ours = bimix::protocol::shear::shear_prepared(&prep, 2, None, 1, &bimix::protocol::Silent).unwrap();
    for (peer, version) in [(Peer::Lammps, "29 Sep 2021"), (Peer::Yade, "2023.02a")] {
        let export = dir.path().join(format!("export_{peer}"));
        let spec = bimix::export::export_for_shear(&prep, peer, 2, None, &export).unwrap();
        let sh = spec.shear.clone().unwrap();
        assert_eq!((spec.friction_ll, spec.friction_ls, spec.friction_ss, spec.friction_wall), (1.0, 1.0, 1.0, 0.0));
        assert_eq!(spec.dt, ours.summary.dt_s, "the shear's timestep, not the preparation's");
        assert_eq!(spec.walls.len(), 8, "bottom, lid, four half walls, two flanges");
        let out = dir.path().join(peer.name());
        let theirs = bimix::crosscheck::peers::shear(peer, &export, &out).unwrap();
        assert!(out.join("shear.csv").exists() && out.join("summary.json").exists(), "{peer}: read back in bimix's shear schema");
        let (a, b) = (&ours.rows, &theirs.rows);
        // A row every steps_per_row steps; bimix and YADE end on a last, shorter row when the steps
        // are no multiple of it, LAMMPS' fix ave/time writes whole rows only.
        let rows = if peer == Peer::Lammps { 1 + sh.steps / sh.steps_per_row } else { a.len() as u64 };
        assert_eq!(b.len() as u64, rows, "{peer}: a row every {} steps", sh.steps_per_row);
        for (x, y) in [(a[0].tau_pa, b[0].tau_pa), (a[0].tau_upper_pa, b[0].tau_upper_pa), (a[0].sigma_pa, b[0].sigma_pa)] {
            assert!((x - y).abs() <= 1e-6 * a[0].sigma_pa, "{peer}, step 0: bimix {x}, peer {y}");
        }
        let early = a.iter().zip(b).take_while(|(x, _)| x.displacement_m <= 1e-4).count();
        assert!(early >= 5, "{early} rows in the first 0.1 mm");
        for (x, y) in a.iter().zip(b).take(early) {
            assert_eq!(x.step, y.step);
            assert!((x.displacement_m - y.displacement_m).abs() < 1e-12);
            assert!((x.phi_deg - y.phi_deg).abs() < 0.5, "{peer} at {:.3} mm: bimix {:.3} deg, peer {:.3} deg", x.displacement_m * 1e3, x.phi_deg, y.phi_deg);
        }
        let (m, n) = (&ours.summary, &theirs.summary);
        eprintln!("phi_max bimix {:.2} deg at {:.3} mm, {peer} {:.2} deg at {:.3} mm", m.phi_max_deg, m.displacement_at_peak_m * 1e3, n.phi_max_deg, n.displacement_at_peak_m * 1e3);
        assert!((m.phi_max_deg - n.phi_max_deg).abs() < 3.0, "{peer}");
        assert_eq!(n.code, peer.code());
        assert!(n.version.contains(version), "{peer}: the version it names: {}", n.version);
        assert!(n.wall_seconds > 0.0 && (n.sigma_pa - 1e5).abs() < 5e3, "{peer}");
    }
    let mut entries: Vec<String> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    entries.sort();
    assert_eq!(entries, ["export_lammps", "export_yade", "lammps", "prepared_s1", "yade"], "a peer wrote outside its own folder");
}

/// The live CI case of `crosscheck --shear`: two samples, one friction case, bimix, LAMMPS and YADE.
/// Two pairs decide little: the verdict is whatever the interval says against +-1 deg (checked
/// against the pairs themselves), and the codes must not be far apart (each pair within 3 deg).
#[test]
fn live_shear_crosscheck_on_two_samples() {
    if !lammps_python_or_explain("live_shear_crosscheck_on_two_samples") {
        return;
    }
    use bimix::crosscheck::shear::{self, ShearPlan};
    let mut s = bimix::crosscheck::scene(2, 2.0, Some(20.0), None, 1).unwrap();
    s.mixture.p_percent = 50.0;
    let spec = SweepSpec::new(s, vec![50.0], 2).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let plan = ShearPlan { cases: vec![2], codes: vec![Peer::Lammps, Peer::Yade], displacement: None };
    let (runs, v) = shear::run(&spec, dir.path(), &plan, 2, &bimix::protocol::Silent).unwrap();
    assert_eq!(runs.len(), 6, "2 samples x (bimix, LAMMPS, YADE)");
    assert_eq!(v.len(), 2, "one verdict per peer");
    for x in &v {
        assert_eq!((x.samples, x.case), (2, 2));
        let d: Vec<f64> = [1u64, 2]
            .iter()
            .map(|&seed| {
                let of = |c: Code| runs.iter().find(|r| r.seed == seed && r.code == c).unwrap().phi_max_deg;
                of(x.code) - of(Code::Bimix)
            })
            .collect();
        assert!(d.iter().all(|d| d.abs() < 3.0), "{}: {d:?}", x.code);
        let (m, sd) = bimix::stats::mean_std(&d);
        let half = bimix::stats::student_t(0.95, 1.0) * sd / 2f64.sqrt();
        assert!((x.diff - m).abs() < 1e-12 && (x.lo - (m - half)).abs() < 1e-9 && (x.hi - (m + half)).abs() < 1e-9);
        let expected = if x.lo > -1.0 && x.hi < 1.0 {
            Verdict::Agree
        } else if x.lo > 1.0 || x.hi < -1.0 {
            Verdict::Differ
        } else {
            Verdict::Inconclusive
        };
        assert_eq!(x.verdict, expected, "{}", x.code);
    }
    let mut codes: Vec<Code> = v.iter().map(|x| x.code).collect();
    codes.sort();
    let mut expected = vec![Code::Lammps, Code::Yade];
    expected.sort();
    assert_eq!(codes, expected);
    for f in ["crosscheck_shear_runs.csv", "crosscheck_shear.csv", "crosscheck_shear.md", "crosscheck_shear_diff.png"] {
        assert!(dir.path().join(f).exists(), "{f}");
    }
    // A rerun reuses every finished test (resumable) and judges the same.
    let (again, w) = shear::run(&spec, dir.path(), &plan, 2, &bimix::protocol::Silent).unwrap();
    assert_eq!(again, runs);
    assert_eq!(w, v);
}
