//! The command-line contract: outputs, and clear errors for bad input.

mod common;
use common::walk;
use std::path::Path;
use std::process::Command;

fn bimix(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_bimix")).args(args).output().unwrap()
}

/// A small 2D case (alpha 1, P 30 %, 15 mm box, seed 4) prepared by the CLI into `out`.
fn prepare_small(out: &Path) {
    let o = bimix(&["prepare", "--dim", "2", "--alpha", "1", "--p", "30", "--box-mm", "15", "--seed", "4", "--threads", "1", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// `prepare_small`, returning the prepared particle count (from its summary.json).
fn prepare_small_counted(out: &Path) -> u64 {
    prepare_small(out);
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    v["n_small"].as_u64().unwrap() + v["n_large"].as_u64().unwrap()
}

#[test]
fn prepare_writes_the_documented_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("case");
    prepare_small(&out);
    for f in ["summary.json", "particles.csv", "contacts.csv", "particles.vtk", "scene.toml"] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for k in [
        "dim", "alpha", "p_percent", "seed", "n_small", "n_large", "box_mm", "porosity", "z", "zl", "zs", "z_ls", "z_nr",
        "zl_nr", "stress_top_pa", "steps", "dt_s", "unbalanced_ratio", "wall_seconds", "particle_steps_per_second",
        "threads", "version",
    ] {
        assert!(v.get(k).is_some(), "summary.json lacks {k}");
    }
    assert_eq!(v["seed"], 4);
    let parts = std::fs::read_to_string(out.join("particles.csv")).unwrap();
    assert!(parts.starts_with("id,kind,radius,x,y\n"));
    let n = v["n_small"].as_u64().unwrap() + v["n_large"].as_u64().unwrap();
    assert_eq!(parts.lines().count() as u64, n + 1);
    let contacts = bimix::io::read_contacts(&out.join("contacts.csv")).unwrap();
    let ll = contacts.iter().filter(|c| c.kind == bimix::model::ContactType::LL).count() as f64;
    assert!((2.0 * ll / v["n_large"].as_f64().unwrap() - v["zl"].as_f64().unwrap()).abs() < 1e-12);
    // The scene written beside the results reproduces the run's parameters.
    let scene = bimix::scene::Scene::from_toml(&std::fs::read_to_string(out.join("scene.toml")).unwrap()).unwrap();
    assert_eq!(scene.seed, 4);
    assert_eq!(scene.mixture.p_percent, 30.0);
}

#[test]
fn scene_command_prints_a_scene_that_prepare_reads() {
    let o = bimix(&["scene", "--dim", "2", "--alpha", "2", "--p", "50"]);
    assert!(o.status.success());
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.contains("kn = \"1.5e7 N/m\""), "{text}");
    assert!(text.contains("target_stress = \"100 kPa\""));
    bimix::scene::Scene::from_toml(&text).unwrap();
}

#[test]
fn bench_times_the_thread_counts_asked_in_rounds_and_checks_every_run_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let case = dir.path().join("case");
    let n = prepare_small_counted(&case);
    let json = dir.path().join("bench.json");
    let o = bimix(&["bench", "--from", case.to_str().unwrap(), "--steps", "200", "--threads", "1,3", "--repeats", "2", "--out", json.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // Three threads give the one-thread run's positions, and so does every rerun.
    assert!(text.contains("3 threads: ") && text.contains("positions identical to 1 thread: true"), "{text}");
    assert!(text.contains("every round's positions identical to the first's: true"), "{text}");
    assert!(text.contains("median [range] of 2 rounds"), "{text}");
    let rows: Vec<serde_json::Value> = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let threads: Vec<u64> = rows.iter().map(|r| r["threads"].as_u64().unwrap()).collect();
    assert_eq!(threads, [1, 3, 1, 3], "one row per round and count, the counts alternating");
    for r in &rows {
        assert_eq!(r["particles"].as_u64().unwrap(), n);
        let rate = r["particle_steps_per_second"].as_f64().unwrap();
        assert!(rate.is_finite() && rate > 0.0, "{r}");
    }
    // One count, one round: one row, nothing compared.
    let o = bimix(&["bench", "--from", case.to_str().unwrap(), "--steps", "50", "--threads", "2", "--repeats", "1", "--out", json.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("2 threads: ") && !text.contains("1 thread") && !text.contains("identical"), "{text}");
    let rows: Vec<serde_json::Value> = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(rows.len(), 1);
}

/// `bench --processes`: after each round the same steps as two one-thread processes at once, each
/// in its own folder under --dir (nothing in the caller's directory), timing the same packing.
#[test]
fn bench_processes_times_two_copies_of_the_work_in_their_own_folders() {
    let dir = tempfile::tempdir().unwrap();
    let case = dir.path().join("case");
    let n = prepare_small_counted(&case);
    let caller = dir.path().join("caller");
    std::fs::create_dir_all(&caller).unwrap();
    let work = dir.path().join("b");
    let o = Command::new(env!("CARGO_BIN_EXE_bimix"))
        .current_dir(&caller)
        .args(["bench", "--from", case.to_str().unwrap(), "--steps", "300", "--threads", "1,2", "--repeats", "2", "--processes", "--dir", work.to_str().unwrap()])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(text.contains("two 1-thread processes at once: ") && text.contains("of 1 thread alone in the same round"), "{text}");
    for k in 0..2 {
        let rate: Vec<serde_json::Value> = serde_json::from_str(&std::fs::read_to_string(work.join(format!("processes/copy{k}/rate.json"))).unwrap()).unwrap();
        assert_eq!(rate.len(), 1);
        assert_eq!((rate[0]["particles"].as_u64().unwrap(), rate[0]["steps"].as_u64().unwrap(), rate[0]["threads"].as_u64().unwrap()), (n, 300, 1));
        let (a, b) = (rate[0]["started_unix_s"].as_f64().unwrap(), rate[0]["ended_unix_s"].as_f64().unwrap());
        assert!(a > 1.7e9 && b > a, "a timed window on the wall clock: {a} - {b}");
    }
    assert_eq!(std::fs::read_dir(&caller).unwrap().count(), 0, "nothing written in the caller's directory");
    // Only a prepared folder can be copied into another process.
    fails_with(&["bench", "--processes", "--steps", "10"], &["--from"]);
}

fn fails_with(args: &[&str], needles: &[&str]) {
    let o = bimix(args);
    assert_eq!(o.status.code(), Some(2), "must fail: {args:?}");
    let err = String::from_utf8_lossy(&o.stderr);
    for n in needles {
        assert!(err.contains(n), "error for {args:?} should mention `{n}`: {err}");
    }
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn bad_input_gets_a_clear_error_naming_field_and_value() {
    fails_with(&["prepare", "--dim", "2", "--alpha", "2", "--p", "150"], &["mixture.p_percent", "150"]);
    fails_with(&["prepare", "--dim", "4", "--alpha", "2", "--p", "50"], &["--dim", "4"]);
    fails_with(&["prepare", "--dim", "2", "--alpha", "0.3", "--p", "50"], &["--alpha", "0.3"]);
    fails_with(&["prepare", "--dim", "2", "--alpha", "2", "--p", "50", "--box-mm", "3"], &["box.width", "3 mm"]);
    fails_with(&["prepare", "--dim", "2", "--alpha", "2", "--p", "50", "--kn=-5"], &["material.kn", "-5"]);
    // One set of case flags for every command: a list of P is for sweep, one P elsewhere.
    fails_with(&["prepare", "--dim", "2", "--alpha", "2", "--p", "10,20"], &["--p", "10,20", "sweep"]);
    fails_with(&["sweep", "--dim", "2", "--alpha", "2", "--p", "10,150", "--box-mm", "24", "--plan"], &["150"]);
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    let scene = String::from_utf8(bimix(&["scene", "--dim", "2", "--alpha", "1", "--p", "50"]).stdout).unwrap();
    std::fs::write(&bad, scene.replace("density = \"2650 kg/m^3\"", "density = \"2650 kg/m^4\"")).unwrap();
    fails_with(&["prepare", "--scene", bad.to_str().unwrap()], &["material.density", "kg/m^4"]);
    std::fs::write(&bad, "dim = 2\nthis is not toml").unwrap();
    fails_with(&["prepare", "--scene", bad.to_str().unwrap()], &["scene"]);
    let out = dir.path().join("never");
    fails_with(
        &["prepare", "--dim", "2", "--alpha", "1", "--p", "50", "--box-mm", "15", "--kn", "2e4", "--out", out.to_str().unwrap()],
        &["overlap", "material.kn"],
    );
    assert!(!Path::new(&out).join("summary.json").exists(), "a failed run must not leave results");
}

#[test]
fn crosscheck_set_changes_the_scene_of_every_code_and_refuses_unknown_fields() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("xc");
    let o = bimix(&[
        "crosscheck", "--dim", "2", "--alpha", "1", "--p", "50", "--box-mm", "12", "--seeds", "1", "--codes", "bimix", "--jobs", "1",
        "--set", "deposit.max_floating_fraction=0.01", "--set", "compress.max_wall_speed=\"0.04 m/s\"", "--out", out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let scenes: Vec<_> = walk(&out).into_iter().filter(|p| p.ends_with("bimix/scene.toml")).collect();
    assert_eq!(scenes.len(), 1, "{scenes:?}");
    let s = bimix::scene::Scene::from_toml(&std::fs::read_to_string(&scenes[0]).unwrap()).unwrap();
    assert_eq!(s.deposit.max_floating_fraction, 0.01);
    assert_eq!(s.compress.max_wall_speed.value(), 0.04);
    fails_with(
        &["crosscheck", "--dim", "2", "--alpha", "1", "--p", "50", "--codes", "bimix", "--set", "deposit.max_floatin=0.01", "--out", out.to_str().unwrap()],
        &["deposit.max_floatin", "0.01"],
    );
}


#[test]
fn progress_reaches_a_log_where_stderr_is_not_a_terminal() {
    // With stderr redirected (a cluster job's log, CI) indicatif draws nothing; prepare and sweep
    // used to print nothing until they finished.
    let dir = tempfile::tempdir().unwrap();
    let o = bimix(&["prepare", "--dim", "2", "--alpha", "1", "--p", "30", "--box-mm", "15", "--threads", "1", "--out", dir.path().join("case").to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("deposit (fall): started") && err.contains("deposit (settle at") && err.contains("compress: started"), "{err}");
    let o = bimix(&["sweep", "--dim", "2", "--alpha", "1", "--p", "0,100", "--box-mm", "12", "--seeds", "1", "--jobs", "2", "--out", dir.path().join("sweep").to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("sweep: 1/2 cases") && err.contains("sweep: 2/2 cases"), "{err}");
}

#[test]
fn prepare_into_a_folder_of_an_earlier_case_clears_its_files_and_says_so() {
    // It overwrote the case and left the old render.png (and any file the new run does not write).
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("case");
    prepare_small(&out);
    std::fs::write(out.join("render.png"), b"old picture").unwrap();
    std::fs::create_dir_all(out.join("shear_case2")).unwrap();
    std::fs::write(out.join("notes.txt"), b"the user's own").unwrap();
    let o = bimix(&["prepare", "--dim", "2", "--alpha", "1", "--p", "50", "--box-mm", "15", "--threads", "1", "--out", out.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("held an earlier case") && err.contains("render.png") && err.contains("shear_case2/"), "{err}");
    assert!(!out.join("render.png").exists() && !out.join("shear_case2").exists(), "stale outputs left");
    assert!(out.join("notes.txt").exists(), "a file bimix did not write was removed");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(v["p_percent"].as_f64(), Some(50.0));
}

#[test]
fn two_sweeps_on_one_folder_share_its_cases() {
    // Both used to compute every case (the same bits, the last writer winning).
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let args = ["sweep", "--dim", "2", "--alpha", "2", "--p", "0,50", "--box-mm", "40", "--seeds", "1", "--jobs", "1", "--out", out.to_str().unwrap()];
    let spawn = || Command::new(env!("CARGO_BIN_EXE_bimix")).args(args).stderr(std::process::Stdio::piped()).stdout(std::process::Stdio::piped()).spawn().unwrap();
    let a = spawn();
    std::thread::sleep(std::time::Duration::from_millis(300));
    let b = spawn();
    let (a, b) = (a.wait_with_output().unwrap(), b.wait_with_output().unwrap());
    let err = format!("{}\n{}", String::from_utf8_lossy(&a.stderr), String::from_utf8_lossy(&b.stderr));
    assert!(a.status.success() && b.status.success(), "{err}");
    assert!(err.contains("being computed by process"), "the second sweep did not wait for the first's case: {err}");
    assert!(std::fs::read_dir(out.join("cases")).unwrap().all(|c| !c.unwrap().path().join(".bimix.lock").exists()), "a lock left behind");
    assert_eq!(a.stdout, b.stdout, "the two sweeps report the same curves");
}

#[test]
fn a_set_field_is_applied_before_the_scene_is_validated() {
    // The report's own alpha 9.5 box: the default clearance (4 DL) leaves no circle in 64 mm, the
    // reduced Table 6 lowers it to 1.5; `scene` (and every case command) takes that change first.
    let args = ["scene", "--dim", "2", "--alpha", "9.5", "--p", "50", "--box-mm", "64"];
    let o = bimix(&args);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("measure.clearance_large_diameters"));
    let o = bimix(&[&args[..], &["--set", "measure.clearance_large_diameters=1.5"]].concat());
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.lines().any(|l| l == "clearance_large_diameters = 1.5"), "{out}");
    // A bad value or an unknown field is refused by name.
    for (set, named) in [("measure.clearance_large_diameters=-3", "measure.clearance_large_diameters"), ("deposit.nonsense=1", "deposit.nonsense"), ("garbage", "patch")] {
        let o = bimix(&[&args[..], &["--set", set]].concat());
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(named), "{set}: {err}");
    }
    // The cross-check's scene likewise.
    let patch = bimix::scene::patch::parse_list("measure.clearance_large_diameters=1.5").unwrap();
    assert!(bimix::crosscheck::scene(2, 9.5, Some(64.0), None, 1).is_err());
    assert_eq!(bimix::crosscheck::scene_with(2, 9.5, Some(64.0), None, 1, &patch).unwrap().measure.clearance_large_diameters, 1.5);
    // And from a scene file: `scene --set` writes it, `crosscheck --scene` runs it (bimix alone
    // here: the peers' flows are tests/crosscheck.rs'); a file of another dim or alpha is refused.
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("a95.toml");
    std::fs::write(&file, &o.stdout).unwrap();
    let f = file.to_str().unwrap();
    let out_dir = dir.path().join("xc");
    let o = bimix(&["crosscheck", "--scene", f, "--dim", "2", "--alpha", "9.5", "--p", "50", "--seeds", "2", "--codes", "bimix", "--out", out_dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let runs = std::fs::read_to_string(out_dir.join("crosscheck_runs.csv")).unwrap();
    assert_eq!(runs.lines().count(), 3, "{runs}");
    let kept = std::fs::read_to_string(out_dir.join("cases").join("p050.0_s1").join("bimix").join("scene.toml")).unwrap();
    assert!(kept.lines().any(|l| l == "clearance_large_diameters = 1.5") && kept.contains("width = \"64 mm\""), "{kept}");
    fails_with(&["crosscheck", "--scene", f, "--dim", "2", "--alpha", "5", "--codes", "bimix"], &["--scene", "mixture.alpha = 9.5", "--alpha 5"]);
    fails_with(&["crosscheck", "--scene", f, "--dim", "3", "--alpha", "9.5", "--codes", "bimix"], &["--scene", "dim = 2"]);
}
