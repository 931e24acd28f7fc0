//! The hostile inputs of the hostile-input issue, each as a regression test: what used to panic,
//! abort or pass in silence is refused with a message naming the flag, field, file or row.

use bimix::cli::check_args;
use bimix::scene::Scene;
use std::path::Path;
use std::process::Command;

fn refused(args: &[&str], names: &[&str]) {
    let mut v = vec!["bimix"];
    v.extend_from_slice(args);
    match check_args(&v) {
        Ok(_) => panic!("accepted: {v:?}"),
        Err(m) => assert!(names.iter().all(|n| m.contains(n)), "{v:?}: the message does not name {names:?}: {m}"),
    }
}

#[test]
fn flags_that_crashed_or_ran_are_refused_by_name() {
    // Panics and allocation aborts (capacity overflow, gigabytes), all after validation.
    refused(&["prepare", "--dim", "2", "--alpha", "2", "--p", "50", "--box-mm", "1e308"], &["--box-mm", "100 m"]);
    refused(&["sweep", "--dim", "2", "--alpha", "2", "--seeds", "1000000000000", "--plan"], &["--seeds"]);
    refused(&["bench", "--alpha", "nan"], &["--alpha"]);
    refused(&["bench", "--n", "1000000000000"], &["--n"]);
    // Thread counts of every bench mode (plain, race, scaling), refused before anything is settled.
    refused(&["bench", "--threads", "0"], &["--threads", "1 to 1024"]);
    refused(&["bench", "--threads", "1,2000"], &["--threads", "2000"]);
    refused(&["bench", "--vs", "liggghts", "--threads", "1000000000000"], &["--threads"]);
    refused(&["bench", "--repeats", "0"], &["--repeats", "1 to 1000"]);
    refused(&["bench", "--scaling", "--repeats", "1000000000000"], &["--repeats"]);
    refused(&["scene", "--dim", "2", "--alpha", "2", "--p", "50", "--box-mm", "1e308"], &["--box-mm"]);
    // Accepted without a word: a 1e-15 s timestep, a repeated flag.
    refused(&["prepare", "--dim", "2", "--alpha", "2", "--p", "50", "--kn", "1e30"], &["--kn", "timestep", "deposit.max_steps"]);
    refused(&["prepare", "--dim", "2", "--dim", "3", "--alpha", "2", "--p", "50"], &["'--dim"]);
    // Messages that misled: a negative number read as a flag, an internal's name.
    refused(&["prepare", "--dim", "-inf", "--alpha", "2", "--p", "50"], &["'-inf'", "'--dim"]);
    refused(&["prepare", "--dim", "-1", "--alpha", "2", "--p", "50"], &["'-1'", "'--dim", "2 (disks) or 3 (spheres)"]);
    refused(&["bench", "--dim", "4"], &["'--dim", "2 (disks) or 3 (spheres)"]);
    refused(&["crosscheck", "--dim", "1", "--alpha", "2"], &["'--dim", "2 (disks) or 3 (spheres)"]);
    // A content below one large grain in the box was built as one large grain and printed with
    // hundreds of digits (the second fuzz run): refused, naming the flag and the content one grain is.
    refused(&["prepare", "--dim", "2", "--alpha", "2", "--p", "1e-320"], &["--p (mixture.p_percent)", "1.000e-320", "one large grain is"]);

    refused(&["prepare", "--dim", "2", "--alpha", "-2", "--p", "50"], &["--alpha"]);
    refused(&["prepare", "--dim", "2", "--alpha", "2", "--p", "50", "--kn", "1e308"], &["--kn"]);
    refused(&["prepare", "--dim", "2", "--alpha", "2", "--p", "50", "--out", "/dev/null"], &["--out", "/dev/null", "not a folder"]);
    refused(&["prepare", "--scene", "/tmp", "--dim", "2"], &["--scene", "/tmp"]);
    refused(&["prepare", "--dim", "2", "--alpha", "2", "--p", "50", "--threads", "1000000000000"], &["--threads"]);
}

fn scene_with(edit: &str, value: &str) -> String {
    let base = Scene::default_for(2, 2.0, 50.0);
    let mut s = base.clone();
    s.override_with(&bimix::scene::CaseOptions { box_mm: Some(24.0), ..Default::default() });
    let text = s.to_toml();
    let key = edit.rsplit('.').next().unwrap();
    let mut done = false;
    let out: Vec<String> = text
        .lines()
        .map(|l| {
            if !done && l.starts_with(&format!("{key} = ")) {
                done = true;
                format!("{key} = {value}")
            } else {
                l.to_string()
            }
        })
        .collect();
    assert!(done, "no field {edit}");
    out.join("\n")
}

fn scene_refused(field: &str, value: &str) {
    match Scene::from_toml(&scene_with(field, value)) {
        Ok(_) => panic!("{field} = {value} accepted"),
        Err(e) => assert!(e.to_string().contains(field), "{field} = {value}: {e}"),
    }
}

#[test]
fn scene_values_that_cannot_mean_anything_are_refused_by_field() {
    scene_refused("box.width", "1e308");
    scene_refused("box.width", "\"1e308 mm\"");
    scene_refused("box.width", "\"24 m\"");
    scene_refused("mixture.d_small", "\"5e-324 m\"");
    scene_refused("mixture.d_small", "\"1e308 m\"");
    scene_refused("mixture.n_total", "9223372036854775807");
    scene_refused("mixture.n_total", "100000000");
    scene_refused("mixture.n_total", "4000000000");
    scene_refused("mixture.fill_fraction", "2.0");
    scene_refused("measure.rattler_min_contacts", "1000");
    scene_refused("deposit.unbalanced_tolerance", "1e308");
    scene_refused("compress.stress_tolerance", "1e308");
    scene_refused("compress.max_wall_speed", "\"1e308 m/s\"");
    scene_refused("shear.record_every", "\"0.01 m\"");
    scene_refused("measure.clearance_large_diameters", "5.5");
    scene_refused("material.kn", "\"1 N/m\"");
    scene_refused("material.kn", "\"1e30 N/m\"");
    // Found by tests/fuzz.rs: no gravity, nothing lands, and the deposit's ratio was reported as inf.
    scene_refused("integration.gravity", "0");
    // check_interval beyond the step limits: no check could ever happen.
    match Scene::from_toml(&scene_with("integration.check_interval", "4294967296")) {
        Ok(_) => panic!("check_interval 2^32 accepted"),
        Err(e) => assert!(e.to_string().contains("integration.check_interval") && e.to_string().contains("max_steps"), "{e}"),
    }
    // d_small = "1 um" with the fill rule: billions of grains; named by the box it would fill.
    let t = scene_with("mixture.d_small", "\"1 um\"").replace("count_rule = \"table1\"", "count_rule = \"fill\"");
    let e = Scene::from_toml(&t).unwrap_err().to_string();
    assert!(e.contains("box.width"), "{e}");
    // A key missing inside a section is named in full.
    let t: String = scene_with("shear.split_fraction", "0.5").lines().filter(|l| !l.starts_with("displacement_fraction")).collect::<Vec<_>>().join("\n");
    let e = Scene::from_toml(&t).unwrap_err().to_string();
    assert!(e.contains("`shear.displacement_fraction` is missing"), "{e}");
    // A value the clearance check used to pass (5.5 DL in 24 mm) and one it still passes.
    assert!(Scene::from_toml(&scene_with("measure.clearance_large_diameters", "5.0")).is_ok());
}

#[test]
fn non_utf8_files_are_refused_with_the_byte_offset() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("scene.toml");
    std::fs::write(&f, b"dim = 2\nseed = \xff\n").unwrap();
    let e = bimix::io::read_text(&f).unwrap_err().to_string();
    assert!(e.contains("byte offset 15") && e.contains("0xff"), "{e}");
}

/// A tiny prepared case, once: the folders the tests below corrupt.
fn prepared() -> &'static Path {
    static DIR: std::sync::OnceLock<tempfile::TempDir> = std::sync::OnceLock::new();
    DIR.get_or_init(|| {
        let d = tempfile::tempdir().unwrap();
        let mut s = Scene::default_for(2, 1.0, 0.0);
        s.override_with(&bimix::scene::CaseOptions { box_mm: Some(12.0), ..Default::default() });
        s.measure.clearance_large_diameters = 2.0;
        let p = bimix::protocol::prepare::prepare(&s, 1, &bimix::protocol::Silent).unwrap();
        bimix::io::write_prepared(&d.path().join("case"), &p).unwrap();
        d
    })
    .path()
    .join("case")
    .leak()
}

/// Copy the prepared case, change one file with `f`, and check that shear, bench, export and
/// measure-style loads all refuse it with a message holding `names`.
fn corrupt(file: &str, f: impl Fn(String) -> String, names: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let case = dir.path().join("case");
    std::fs::create_dir_all(&case).unwrap();
    for e in std::fs::read_dir(prepared()).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), case.join(e.file_name())).unwrap();
    }
    let text = std::fs::read_to_string(case.join(file)).unwrap();
    std::fs::write(case.join(file), f(text)).unwrap();
    let load = bimix::protocol::load::load_prepared::<bimix::dim::D2>(&case).map(|_| ());
    let shear = bimix::protocol::shear::shear_prepared(&case, 2, None, 1, &bimix::protocol::Silent).map(|_| ());
    let export = bimix::export::export_prepared(&case, bimix::code::Peer::Yade, &dir.path().join("x")).map(|_| ());
    for (what, r) in [("load", load), ("shear", shear), ("export", export)] {
        let m = r.err().unwrap_or_else(|| panic!("{what} accepted a corrupt {file}")).to_string();
        assert!(names.iter().all(|n| m.contains(n)), "{what}: the message does not name {names:?}: {m}");
    }
    assert!(!dir.path().join("x").join("scene.json").exists(), "export left a file");
}

fn edit_row(text: String, row: usize, f: impl Fn(&mut Vec<String>)) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut cells: Vec<String> = lines[row].split(',').map(str::to_string).collect();
    f(&mut cells);
    lines[row] = cells.join(",");
    lines.join("\n") + "\n"
}

#[test]
fn prepared_folders_that_cannot_be_are_refused_by_file_row_and_field() {
    corrupt("particles.csv", |t| edit_row(t, 1, |c| {
        c[3] = "1e6".into();
        c[4] = "-1e6".into();
    }), &["particles.csv row 1", "`x`"]);
    corrupt("particles.csv", |t| edit_row(t, 1, |c| c[2] = "0.5".into()), &["particles.csv row 1", "`radius`"]);
    corrupt("particles.csv", |t| edit_row(t, 2, |c| c[0] = "0".into()), &["particles.csv row 2", "`id`", "duplicate"]);
    corrupt("particles.csv", |t| edit_row(t, 2, |c| c[4] = "NaN".into()), &["particles.csv", "row 2"]);
    corrupt("summary.json", |t| t.replacen("\"sample_height_mm\": ", "\"sample_height_mm\": 1e300, \"junk1\": ", 1), &["sample_height"]);
    corrupt("summary.json", |t| t.replacen("\"box_mm\": ", "\"box_mm\": 13.0, \"junk2\": ", 1), &["summary.json", "box_mm"]);
    corrupt("summary.json", |t| t.replacen("\"n_small\": ", "\"n_small\": 1, \"junk3\": ", 1), &["summary.json", "n_small"]);
    corrupt("summary.json", |t| t.replacen("\"box_mm\": ", "\"box_mm\": NaN, \"junk4\": ", 1), &["summary.json"]);
}

/// Ctrl-C on the command line: stops at the next check, says in which stage, exit 130, no case folder.
#[cfg(unix)]
/// Run bimix with `args`, send it SIGINT after 1.5 s, and return its stderr once it has exited
/// with status 130 (asserted).
fn interrupted(args: &[&str]) -> String {
    let child = Command::new(env!("CARGO_BIN_EXE_bimix")).args(args).stderr(std::process::Stdio::piped()).spawn().unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(130), "{args:?}: {err}");
    err
}

#[test]
fn ctrl_c_stops_the_cli_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("case");
    // A 90 mm box (~6,300 disks, ~5 s on one thread here; the 60 mm box of before finished inside
    // the 1.5 s once the preparation took the step 0.8): the signal lands mid-run.
    let out_s = out.to_str().unwrap();
    let err = interrupted(&["prepare", "--dim", "2", "--alpha", "2", "--p", "50", "--box-mm", "90", "--threads", "1", "--out", out_s]);
    // Which stage it lands in depends on the machine's speed; that it names the stage does not.
    // A stage with phases names the phase: "deposit (settle at 32.6 g)".
    let staged = ["deposit", "compress"].iter().any(|stage| err.contains(&format!("interrupted during {stage}"))) && err.contains(" at step ");
    assert!(staged && err.contains("Ctrl-C"), "{err}");
    assert!(!out.join("summary.json").exists() && !out.join("particles.csv").exists(), "a half-written case");
}

#[test]
fn a_sweep_folder_given_as_one_case_is_named_as_such() {
    // `render --from SWEEP_DIR` (and every reader of a prepared folder) said only
    // "i/o on DIR/scene.toml: No such file or directory".
    let sweep = tempfile::tempdir().unwrap();
    let case = sweep.path().join("p50_s1");
    std::fs::create_dir_all(&case).unwrap();
    std::fs::copy(prepared().join("scene.toml"), case.join("scene.toml")).unwrap();
    let e = bimix::protocol::load::load_scene(sweep.path()).unwrap_err().to_string();
    assert!(e.contains("is a sweep folder") && e.contains("p50_s1"), "{e}");
    let out = Command::new(env!("CARGO_BIN_EXE_bimix")).args(["render", "--from"]).arg(sweep.path()).output().unwrap();
    let text = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{text}");
    assert!(text.contains("is a sweep folder"), "{text}");
}

#[test]
fn the_timestep_advice_quotes_the_default_in_force() {
    // It said "0.3 is the tested default" after the default became 0.5.
    let mut s = Scene::default_for(2, 2.0, 50.0);
    assert_eq!(s.integration.dt_fraction, bimix::engine::timestep::DEFAULT_DT_FRACTION);
    s.integration.dt_fraction = 3.0;
    let e = s.validate().unwrap_err().to_string();
    assert!(e.contains("integration.dt_fraction") && e.contains(&format!("{} is the tested default", bimix::engine::timestep::DEFAULT_DT_FRACTION)), "{e}");
    // The preparation's own fraction likewise, by its name and default.
    let mut s = Scene::default_for(2, 2.0, 50.0);
    s.integration.preparation_dt_fraction = 1.5;
    let e = s.validate().unwrap_err().to_string();
    let default = bimix::engine::timestep::DEFAULT_PREPARATION_DT_FRACTION;
    assert!(e.contains("integration.preparation_dt_fraction") && e.contains("1.5") && e.contains(&format!("{default} is the tested default")), "{e}");
    s.integration.preparation_dt_fraction = -0.1;
    assert!(s.validate().unwrap_err().to_string().contains("integration.preparation_dt_fraction"));
}

#[test]
fn ctrl_c_in_a_sweep_reports_the_whole_queue() {
    // It said "interrupted during sweep case 0 at step 0" though other cases had finished or
    // were running. 64 mm: ~1 s a case here, so the signal at 1.5 s finds some done, two running
    // and some not started (the 40 mm sweep of before finished all six in 1 s at the 2D step 0.8).
    let dir = tempfile::tempdir().unwrap();
    let err = interrupted(&["sweep", "--dim", "2", "--alpha", "2", "--p", "0,50,100", "--box-mm", "64", "--seeds", "2", "--jobs", "2", "--out", dir.path().to_str().unwrap()]);
    assert!(err.contains("of 6 cases finished and kept") && err.contains("stopped while running") && err.contains("not started"), "{err}");
}

/// A full disk, made here by a file-size limit (`ulimit -f` with SIGXFSZ ignored, so a write past
/// it fails with EFBIG as on a full disk): the case stops with an error that says it is unfinished
/// and will be recomputed, and leaves none of its files; the same command with room finishes it.
#[test]
fn a_full_disk_leaves_no_partial_case_and_says_it_will_be_recomputed() {
    if std::process::Command::new("bash").arg("-c").arg("ulimit -f 40").status().map(|s| !s.success()).unwrap_or(true) {
        panic!("this test needs bash and `ulimit -f` to make a write fail as on a full disk; neither works here");
    }
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("case");
    let exe = env!("CARGO_BIN_EXE_bimix");
    let args = ["prepare", "--dim", "2", "--alpha", "2", "--p", "50", "--box-mm", "40", "--out", out.to_str().unwrap()];
    // 40 KB: scene.toml (~10 KB) fits, particles.csv (~90 KB for 1,247 disks) does not.
    let o = std::process::Command::new("bash").arg("-c").arg("trap '' XFSZ; ulimit -f 40; exec \"$0\" \"$@\"").arg(exe).args(args).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("File too large") && err.contains("The case is unfinished (no summary.json)") && err.contains("computes it again"), "{err}");
    assert!(err.contains("partial files (scene.toml) were removed"), "{err}");
    let left: Vec<_> = std::fs::read_dir(&out).map(|d| d.flatten().map(|e| e.file_name()).collect()).unwrap_or_default();
    assert!(left.is_empty(), "files left behind: {left:?}");
    let o = std::process::Command::new(exe).args(args).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("summary.json").is_file() && out.join("particles.csv").is_file());
}
