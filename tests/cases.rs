//! The reviewed diagnostic corpus.
//!
//! * `tests/cases/*.reach`: scripts with mistakes. Each is checked from disk
//!   with a path relative to the crate root (cargo runs integration tests
//!   there), must fail, and its rendered diagnostics are snapshotted in
//!   `tests/snapshots/cases/`. Subdirectories of `tests/cases` hold files the
//!   cases import; they are not cases themselves.
//! * `tests/good/*.reach`: valid scripts covering every language form. Each
//!   must check without diagnostics; its spec is snapshotted as RON in
//!   `tests/snapshots/good/` and must read back to the same spec.
//!
//! Regenerate with `INSTA_UPDATE=always cargo test --test cases` and review
//! every changed snapshot by reading it.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

use reach::check::{check_path, check_source, Checked, DiskLoader, MemoryLoader};
use reach::diag::{render_human, render_json, ColorMode};
use reach::spec::Spec;

const CASES: &str = "tests/cases";
const GOOD: &str = "tests/good";

/// Cases whose mistake the checker does not report yet. They are kept so that
/// the fix has a test: once the checker reports the mistake, this test fails
/// until the case is removed from the list (and its snapshot re-reviewed).
const KNOWN_MISSED: &[&str] = &[];

/// The top-level `*.reach` files of `dir`, sorted, as paths relative to the
/// crate root.
fn reach_files(dir: &str) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("cannot list `{dir}`: {e}"))
        .map(|entry| entry.expect("directory entry").path())
        .filter(|p| p.is_file() && p.extension().is_some_and(|e| e == "reach"))
        .collect();
    files.sort();
    files
}

fn stem(path: &Path) -> String {
    path.file_stem()
        .and_then(|s| s.to_str())
        .expect("a UTF-8 file name")
        .to_string()
}

fn check(path: &Path) -> Checked {
    check_path(path, &DiskLoader).unwrap_or_else(|e| panic!("{e}"))
}

fn render(checked: &Checked) -> String {
    render_human(&checked.sources, &checked.diagnostics, ColorMode::Never)
}

fn codes(checked: &Checked) -> Vec<&'static str> {
    checked.diagnostics.iter().map(|d| d.code).collect()
}

fn snapshot(folder: &str, name: &str, description: &str, value: &str) {
    insta::with_settings!({
        snapshot_path => folder,
        prepend_module_to_snapshot => false,
        description => description,
        omit_expression => true,
    }, {
        insta::assert_snapshot!(name, value);
    });
}

/// Run `each` on every file, collecting failures (panics, snapshot
/// mismatches) so that one run reports all of them.
fn for_each_file(files: &[PathBuf], mut each: impl FnMut(&Path)) {
    let mut failures = Vec::new();
    for path in files {
        if let Err(panic) = catch_unwind(AssertUnwindSafe(|| each(path))) {
            let message = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "(no message)".to_string());
            failures.push(format!("{}: {message}", path.display()));
        }
    }
    assert!(
        failures.is_empty(),
        "{} file(s) failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn bad_cases() {
    let files = reach_files(CASES);
    assert!(
        files.len() >= 70,
        "the corpus should hold at least 70 cases, found {}",
        files.len()
    );
    for known in KNOWN_MISSED {
        assert!(
            files.iter().any(|f| stem(f) == *known),
            "KNOWN_MISSED names `{known}`, which is not a case"
        );
    }
    for_each_file(&files, |path| {
        let name = stem(path);
        let checked = check(path);
        let rendered = render(&checked);
        if KNOWN_MISSED.contains(&name.as_str()) {
            assert!(
                checked.error_count() == 0 && checked.spec.is_some(),
                "`{name}` is listed in KNOWN_MISSED but now reports errors; \
                 remove it from the list and review its snapshot:\n{rendered}"
            );
        } else {
            assert!(checked.error_count() >= 1, "`{name}` reported no error:\n{rendered}");
            assert!(checked.spec.is_none(), "`{name}` has errors but produced a spec");
        }
        snapshot("snapshots/cases", &name, &path.display().to_string(), &rendered);
    });
}

#[test]
fn case_files_are_small() {
    for path in reach_files(CASES) {
        let size = std::fs::metadata(&path).expect("metadata").len();
        assert!(
            size < 30 * 1024,
            "{} is {size} bytes; generate large inputs in the harness instead",
            path.display()
        );
    }
}

#[test]
fn five_mistakes_report_five_errors() {
    let checked = check(Path::new("tests/cases/five_mistakes.reach"));
    assert_eq!(
        checked.error_count(),
        5,
        "expected exactly five errors:\n{}",
        render(&checked)
    );
}

#[test]
fn deep_parentheses_are_refused_not_crashed_on() {
    let path = Path::new("tests/cases/deep_parens_10000.reach");
    let text = std::fs::read_to_string(path).expect("the case exists");
    assert_eq!(text.matches('(').count(), 10_000);
    let checked = check(path);
    assert!(checked.spec.is_none());
    assert_eq!(codes(&checked), ["E0005"], "expected one E0005:\n{}", render(&checked));
}

/// A 10 MB single line, generated here rather than committed. The error sits
/// at the far end of the line; the renderer must window it.
#[test]
fn ten_megabyte_line() {
    let name = "tests/cases/generated/ten_megabyte_line.reach";
    let text = format!("let x = \"{}\" @\n", "x".repeat(10 * 1024 * 1024));
    let checked = check_source(name, &text, &MemoryLoader::new());
    assert!(checked.spec.is_none());
    assert!(checked.error_count() >= 1);
    let rendered = render(&checked);
    assert!(
        rendered.len() < 4096,
        "the rendered output is {} bytes; long lines must be windowed",
        rendered.len()
    );
    snapshot("snapshots/cases", "generated_ten_megabyte_line", name, &rendered);
}

/// A 10 MB map row: the ragged-row label covers the whole line, and the
/// renderer shows a window at each end of it.
#[test]
fn ten_megabyte_map_row() {
    let name = "tests/cases/generated/ten_megabyte_map_row.reach";
    let text = format!(
        "maze wide {{\n  map: \"\"\"\n    #S.#\n    {}\n    #..#\n  \"\"\"\n}}\n",
        "#".repeat(10 * 1024 * 1024)
    );
    let checked = check_source(name, &text, &MemoryLoader::new());
    assert_eq!(codes(&checked), ["E0301"]);
    let rendered = render(&checked);
    assert!(
        rendered.len() < 4096,
        "the rendered output is {} bytes; long lines must be windowed",
        rendered.len()
    );
    snapshot("snapshots/cases", "generated_ten_megabyte_map_row", name, &rendered);
}

#[test]
fn json_diagnostics_are_json_lines_with_positions() {
    let path = Path::new("tests/cases/map_ragged_rows.reach");
    let checked = check(path);
    let json = render_json(&checked.sources, &checked.diagnostics);
    let lines: Vec<&str> = json.lines().collect();
    assert_eq!(lines.len(), checked.diagnostics.len());
    assert!(!lines.is_empty());
    for line in lines {
        let value: serde_json::Value = serde_json::from_str(line).unwrap_or_else(|e| panic!("not JSON ({e}): {line}"));
        assert_eq!(value["file"], "tests/cases/map_ragged_rows.reach");
        assert_eq!(value["severity"], "error");
        assert_eq!(value["code"], "E0301");
        // Row 4 of the map is line 6 of the file; the row starts in column 5.
        assert_eq!(value["line"], 6);
        assert_eq!(value["column"], 5);
        assert!(value["end_line"].is_u64() && value["end_column"].is_u64());
        assert!(value["message"].as_str().is_some_and(|m| m.contains("row 4")));
        assert!(value["rendered"]
            .as_str()
            .is_some_and(|r| r.contains("tests/cases/map_ragged_rows.reach:6:5")));
        let labels = value["labels"].as_array().expect("labels");
        assert!(labels.iter().any(|l| l["primary"] == true && l["line"] == 6));
    }
}

#[test]
fn good_scripts() {
    let files = reach_files(GOOD);
    assert!(!files.is_empty(), "no good scripts in {GOOD}");
    for_each_file(&files, |path| {
        let name = stem(path);
        let checked = check(path);
        assert!(
            checked.diagnostics.is_empty(),
            "`{name}` should check cleanly:\n{}",
            render(&checked)
        );
        let spec = checked.spec.expect("a script without errors has a spec");
        let ron = spec.to_ron().expect("the spec serialises to RON");
        let back = Spec::from_ron(&ron).unwrap_or_else(|e| panic!("`{name}`: RON does not parse: {e}"));
        assert!(back == spec, "`{name}`: the spec does not round-trip through RON");
        snapshot("snapshots/good", &name, &path.display().to_string(), &ron);
    });
}
