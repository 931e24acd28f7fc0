//! The manual's links lead somewhere: every repository path README.md and ARCHITECTURE.md name
//! (in backticks or as a Markdown link) exists, and no commit hash is quoted in the README.

use std::path::Path;

const ROOTS: [&str; 10] = ["reference/", "src/", "tests/", "yade_scripts/", "liggghts_inputs/", "lammps_inputs/", "benches/", ".ci/", "ARCHITECTURE.md", "pyproject.toml"];

/// The repository paths a Markdown text names: backticked spans and link targets that start
/// at one of the top-level folders (patterns with braces or wildcards are left out).
fn named_paths(md: &str) -> Vec<String> {
    let mut out = vec![];
    let mut spans: Vec<&str> = md.split('`').skip(1).step_by(2).collect();
    spans.extend(md.split("](").skip(1).filter_map(|t| t.split(')').next()));
    for span in spans {
        for word in span.split_whitespace() {
            let w = word.trim_matches(|c: char| matches!(c, ',' | ';' | ':' | '(' | ')' | '"' | '\''));
            let w = w.split('#').next().unwrap_or("");
            if ROOTS.iter().any(|r| w.starts_with(r)) && !w.contains(['{', '*', '<', '$']) && !w.contains("..") {
                out.push(w.trim_end_matches('.').to_string());
            }
        }
    }
    out.sort();
    out.dedup();
    out
}

#[test]
fn every_path_the_manual_names_exists() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut missing = vec![];
    let mut checked = 0;
    for doc in ["README.md", "ARCHITECTURE.md", "reference/methods/README.md", "reference/results_paper/README.md", "reference/gate/README.md", "reference/crosscheck/README.md"] {
        let text = std::fs::read_to_string(root.join(doc)).unwrap();
        for p in named_paths(&text) {
            checked += 1;
            if !root.join(&p).exists() {
                missing.push(format!("{doc}: {p}"));
            }
        }
    }
    assert!(checked > 40, "the check found only {checked} paths: is the parser still reading the manual?");
    assert!(missing.is_empty(), "paths named but absent:\n{}", missing.join("\n"));
}

#[test]
fn the_readme_is_a_manual_of_a_few_hundred_lines_without_commit_hashes() {
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md")).unwrap();
    let lines = text.lines().count();
    assert!(lines <= 360, "README.md has {lines} lines: move study detail to the reference/ folder that holds it");
    // A commit hash: 7 to 40 hex digits with at least one letter and one digit, alone as a word.
    let hashes: Vec<&str> = text
        .split(|c: char| !c.is_ascii_alphanumeric())
        .filter(|w| (7..=40).contains(&w.len()) && w.chars().all(|c| c.is_ascii_hexdigit()) && w.chars().any(|c| c.is_ascii_digit()) && w.chars().any(|c| c.is_ascii_alphabetic()))
        .collect();
    assert!(hashes.is_empty(), "commit hashes in README.md: {hashes:?}");
}

#[test]
fn the_path_reader_finds_backticked_and_linked_paths_only() {
    let md = "see `reference/gate/README.md`, [x](src/lib.rs) and `OUT/gate.md` or `reference/paper/table{1..7}.toml`; plain reference/nothing";
    assert_eq!(named_paths(md), vec!["reference/gate/README.md".to_string(), "src/lib.rs".to_string()]);
}
