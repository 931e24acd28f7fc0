//! `bimix reproduce` end to end on a tiny plan (two alphas per table, three P, one seed, small
//! boxes), and the page it writes opened in a real headless browser.

use bimix::report::{reproduce, ReportPlan};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

const TINY: &str = r#"
scale = "reduced"
seeds = 1
table6_alphas = [1.0, 2.0]
table7_alphas = [1.0, 1.4]
p_percent = [0.0, 50.0, 100.0]
box_2d_mm = 12.0
box_3d_mm = 7.0
clearance_large_diameters = 1.0
shear_alphas = [2.0]
shear_p = [0.0, 100.0]
render_alpha = 2.0
render_p = [0.0, 50.0, 100.0]
"#;

/// The tiny report, made once for every test of this file.
fn tiny() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        // Under cargo's own scratch folder for tests (target/tmp), one name replaced at each run: a
        // static is never dropped, so a folder per process in /tmp was left behind by every run.
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("report_test");
        let _ = std::fs::remove_dir_all(&dir);
        let plan = ReportPlan::from_toml(TINY, Path::new("tiny.toml")).unwrap();
        reproduce(&plan, &dir, 2).unwrap();
        dir
    })
}

/// The image paths a Markdown page refers to.
fn images(md: &str) -> Vec<String> {
    md.match_indices("](").filter_map(|(k, _)| md[k + 2..].split(')').next()).filter(|s| s.ends_with(".png")).map(String::from).collect()
}

#[test]
fn tiny_report_holds_every_table_and_figure_with_the_papers_values() {
    let dir = tiny();
    let md = std::fs::read_to_string(dir.join("REPORT.md")).unwrap();
    for section in ["## Verdicts", "## The same numbers under two other readings", "## Table 1", "## Table 3", "## Fig. 2", "## Figs. 6, 8, 9", "## Table 6", "## Fig. 10", "## Fig. 11", "## Fig. 13", "## Fig. 14 and Table 7", "## Tables 4 and 5"] {
        assert!(md.contains(section), "REPORT.md lacks {section}");
    }
    // Tables 4 and 5 come into the page as the shear run's data, both of them.
    let shear = &md[md.find("## Tables 4 and 5").unwrap()..];
    assert!(shear.contains("| alpha | case |") && shear.contains("dPS = phi2 - phi1"), "the Tables 4-5 section lacks its tables");
    // The paper's numbers stand beside bimix's: Table 6 (alpha 1: PLm 41, PSm 21), Table 7
    // (alpha 1.4: P at ZL = 3 is 45, Eq. 5 49.2), Table 1 (alpha 2, P 0: 11,180 disks), Table 3.
    for cell in ["| 6 | PLm: P at ZL = 2 | 1 | 41.0 |", "| 6 | PSm: P at ZL = 1 | 1 | 21.0 |", "| 7 | PL: P at ZL = 3 | 1.4 | 45.0 |", "| 7 | PL: Eq. 5 | 1.4 | 49.2 |", "| 2 | 100 | 12 | 0 | 11180 |", "1.5e7 kN/m"] {
        assert!(md.contains(cell), "REPORT.md lacks `{cell}`");
    }
    // One verdict per paper number of Tables 6 (3 per alpha) and 7 (4 per alpha), and with one
    // seed none of them may claim `reproduced`: there is no interval to be inside. Table 5: PS and
    // PL of the sheared alpha, each a range from one assembly per case (the paper's design).
    let csv = std::fs::read_to_string(dir.join("verdicts.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert_eq!(rows.len(), 2 * 3 + 2 * 4 + 2, "{csv}");
    assert!(rows.iter().filter(|r| !r.starts_with("5,")).all(|r| !r.contains("reproduced")), "{csv}");
    assert_eq!(rows.iter().filter(|r| r.starts_with("5,P") && r.contains(" deg),2.0,")).count(), 2, "{csv}");
    // The two other readings stand beside every number of Tables 6-7: the gap fitted in each
    // dimension on alpha 1's Z (its own number marked as fitted, not judged), the circle without
    // a parameter.
    let header = csv.lines().next().unwrap();
    assert!(header.contains("gap_percent,gap_verdict,circle_percent,circle_verdict"), "{header}");
    assert!(md.contains("2D: g = ") && md.contains("3D: g = "), "the fitted gaps are stated");
    assert!(md.contains("| 6 | PLm: P at ZL = 2 | 1 | 41.0 |") && md.contains("| fitted |"), "the calibration's number is marked");
    // Sheared at P = 0 and 100 only, a range can contain the paper's but never be it.
    assert!(rows.iter().filter(|r| r.starts_with("5,")).all(|r| r.contains("consistent") || r.contains("differs") || r.contains("no onset")), "{csv}");
    // Every image the page shows exists, is a PNG, and is big enough to be a drawn chart.
    let imgs = images(&md);
    assert!(imgs.len() >= 12, "{imgs:?}");
    for img in &imgs {
        let bytes = std::fs::read(dir.join(img)).unwrap_or_else(|e| panic!("{img}: {e}"));
        assert!(bytes.starts_with(b"\x89PNG") && bytes.len() > 5_000, "{img}: {} bytes", bytes.len());
    }
    // The HTML page carries each of them inline and refers to no file beside it.
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    assert_eq!(html.matches("src=\"data:image/png;base64,").count(), imgs.len());
    assert!(!html.contains("src=\"figures/") && !html.contains("src=\"table6/"));
    assert!(html.contains("<table>") && html.contains("41.0"));
}

#[test]
fn summaries_carry_the_coordination_after_deposition() {
    // Fig. 13 reads ZL after the deposition: every case has it; it is 0 without large particles
    // and, at P = 100 % (alpha 1: every particle is large), it is the whole Z before the pressure.
    let dir = tiny().join("table7/sweeps/3d_alpha1/cases");
    for entry in std::fs::read_dir(&dir).unwrap() {
        let s = bimix::io::read_summary(&entry.unwrap().path().join("summary.json")).unwrap();
        let (zl, z) = (s.zl_deposit.expect("zl_deposit"), s.z_deposit.expect("z_deposit"));
        assert!(z > 3.0 && z < 7.0, "3D Z after deposition {z}");
        if s.p_percent == 0.0 {
            assert_eq!(zl, 0.0);
        }
        if s.p_percent == 100.0 {
            assert!((zl - z).abs() < 1e-12, "ZL {zl} vs Z {z}");
        }
    }
}

#[test]
fn a_rerun_reuses_every_case_and_writes_the_same_tables() {
    let dir = tiny();
    let before = std::fs::read_to_string(dir.join("verdicts.csv")).unwrap();
    let plan = ReportPlan::from_toml(TINY, Path::new("tiny.toml")).unwrap();
    let r = reproduce(&plan, dir, 2).unwrap();
    assert_eq!(std::fs::read_to_string(dir.join("verdicts.csv")).unwrap(), before);
    assert!(r.wall_seconds < 60.0, "a rerun of finished cases took {} s", r.wall_seconds);
}

#[test]
fn a_plan_naming_an_impossible_alpha_or_p_is_refused_by_field() {
    let bad = TINY.replace("table7_alphas = [1.0, 1.4]", "table7_alphas = [1.0, 3.0]");
    let e = ReportPlan::from_toml(&bad, Path::new("p.toml")).unwrap_err().to_string();
    assert!(e.contains("table7_alphas") && e.contains('3'), "{e}");
    let bad = TINY.replace("shear_p = [0.0, 100.0]", "shear_p = [0.0, 30.0]");
    let e = ReportPlan::from_toml(&bad, Path::new("p.toml")).unwrap_err().to_string();
    assert!(e.contains("shear_p") && e.contains("30"), "{e}");
    let e = ReportPlan::from_toml("scale = \"reduced\"\nseeds = 1\n", Path::new("p.toml")).unwrap_err().to_string();
    assert!(e.contains("p.toml") && e.contains("missing field"), "{e}");
}

/// Debian's chromium, or $BIMIX_CHROMIUM.
fn chromium() -> Option<PathBuf> {
    let c = std::env::var_os("BIMIX_CHROMIUM").map(PathBuf::from).unwrap_or_else(|| PathBuf::from("/usr/bin/chromium"));
    c.is_file().then_some(c)
}

#[test]
fn report_html_opens_in_a_headless_browser_with_every_image() {
    let Some(browser) = chromium() else {
        let msg = "NO BROWSER: /usr/bin/chromium (or $BIMIX_CHROMIUM) is missing, so report.html was NOT opened in a browser. \
                   Install it with `apt-get install -y chromium` (CI does, and sets BIMIX_REQUIRE_BROWSER=1).";
        if std::env::var_os("BIMIX_REQUIRE_BROWSER").is_some() {
            panic!("{msg}");
        }
        eprintln!("\n*** {msg} ***\n");
        return;
    };
    let dir = tiny();
    let page = dir.join("report.html");
    let url = format!("file://{}", page.display());
    // Artefacts beside the build: the screenshot of the page, and the browser's profile.
    let art = Path::new(env!("CARGO_TARGET_TMPDIR")).join("report_browser");
    let _ = std::fs::remove_dir_all(&art);
    std::fs::create_dir_all(&art).unwrap();
    let run = |extra: &[&str]| {
        let out = Command::new(&browser)
            .current_dir(&art)
            .args(["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking", "--disable-component-update", "--disable-sync"])
            .arg(format!("--user-data-dir={}", art.join("profile").display()))
            .arg("--virtual-time-budget=10000")
            .args(extra)
            .arg(&url)
            .output()
            .expect("chromium starts");
        assert!(out.status.success(), "chromium failed: {}", String::from_utf8_lossy(&out.stderr));
        String::from_utf8_lossy(&out.stdout).to_string()
    };
    let dom = run(&["--dump-dom"]);
    let md = std::fs::read_to_string(dir.join("REPORT.md")).unwrap();
    let n = images(&md).len();
    assert!(dom.contains(&format!("data-images-loaded=\"{n}/{n}\"")), "not every image decoded: {}", dom.lines().find(|l| l.contains("<body")).unwrap_or("no body"));
    assert!(dom.matches("<table>").count() >= 5, "the tables are not in the page");
    let shot = art.join("report.png");
    run(&[&format!("--screenshot={}", shot.display()), "--window-size=1100,2400"]);
    let bytes = std::fs::read(&shot).expect("screenshot written");
    assert!(bytes.starts_with(b"\x89PNG") && bytes.len() > 20_000, "screenshot of {} bytes", bytes.len());
    eprintln!("screenshot of the report: {}", shot.display());
}

#[test]
fn render_draws_a_3d_section_and_refuses_a_folder_without_a_case() {
    let case = tiny().join("table7/sweeps/3d_alpha1.4/cases/p050.0_s1");
    let stem = tiny().join("render_3d");
    bimix::report::render::render(&case, &stem).unwrap();
    let png = std::fs::read(stem.with_extension("png")).unwrap();
    assert!(png.starts_with(b"\x89PNG") && png.len() > 5_000);
    let svg = std::fs::read_to_string(stem.with_extension("svg")).unwrap();
    // Spheres the mid-plane cuts are drawn as their sections: some, not all, of the 3D sample.
    let circles = svg.matches("<circle").count() / 2; // a fill and an outline per section
    let rows = std::fs::read_to_string(case.join("particles.csv")).unwrap().lines().count() - 1;
    assert!(circles > 5 && circles < rows, "{circles} sections of {rows} spheres");
    let e = bimix::report::render::render(&tiny().join("figures"), &stem).unwrap_err().to_string();
    assert!(e.contains("scene.toml"), "{e}");
}
