//! Layering rules that keep the code base honest: pest stays inside
//! `src/syntax/`, candle inside `src/learn/`, zenoh, ratatui and axum inside
//! `src/live/`, and only `src/diag/` formats diagnostics for people.

use std::path::{Path, PathBuf};

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("readable dir") {
        let path = entry.expect("entry").path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

fn files_outside(layer: &str) -> Vec<(PathBuf, String)> {
    let mut files = Vec::new();
    rust_files(Path::new("src"), &mut files);
    files
        .into_iter()
        .filter(|p| !p.starts_with(layer))
        .map(|p| {
            let text = std::fs::read_to_string(&p).expect("utf-8 source");
            (p, text)
        })
        .collect()
}

#[test]
fn pest_is_used_only_in_the_syntax_layer() {
    for (path, text) in files_outside("src/syntax") {
        assert!(
            !text.contains("pest::") && !text.contains("pest_derive"),
            "{} uses pest",
            path.display()
        );
    }
}

#[test]
fn candle_is_used_only_in_the_learn_layer() {
    for (path, text) in files_outside("src/learn") {
        assert!(
            !text.contains("candle_core") && !text.contains("candle_nn") && !text.contains("gemm::"),
            "{} uses candle",
            path.display()
        );
    }
}

#[test]
fn diagnostics_are_rendered_only_in_the_diag_layer() {
    for (path, text) in files_outside("src/diag") {
        assert!(
            !text.contains("codespan_reporting"),
            "{} renders diagnostics itself",
            path.display()
        );
    }
}

#[test]
fn every_diagnostic_code_is_documented() {
    let docs = std::fs::read_to_string("docs/errors.md").expect("docs/errors.md");
    let mut files = Vec::new();
    rust_files(Path::new("src"), &mut files);
    let mut codes = Vec::new();
    for path in files {
        let text = std::fs::read_to_string(&path).expect("utf-8");
        let bytes = text.as_bytes();
        for (i, _) in text.match_indices("\"E") {
            let code = &text[i + 1..(i + 6).min(text.len())];
            if code.len() == 5 && bytes[i + 6..].first() == Some(&b'"') && code[1..].bytes().all(|b| b.is_ascii_digit())
            {
                codes.push(code.to_string());
            }
        }
    }
    codes.sort();
    codes.dedup();
    assert!(codes.len() > 50, "found only {codes:?}");
    for code in codes {
        assert!(docs.contains(&format!("| {code} |")), "{code} is not in docs/errors.md");
    }
}

/// Codes of one group of ten (`E040x`) run on without a hole, so a reader
/// never wonders whether a code is missing from the page: a code that is
/// not used is listed as "not assigned" (and then nothing may report it).
#[test]
fn diagnostic_codes_have_no_unexplained_gaps() {
    let docs = std::fs::read_to_string("docs/errors.md").expect("docs/errors.md");
    let rows: Vec<(String, &str)> = docs
        .lines()
        .filter_map(|line| {
            let rest = line.strip_prefix("| ")?;
            let (code, meaning) = rest.split_once(" |")?;
            let is_code =
                code.len() == 5 && code.starts_with(['E', 'W']) && code[1..].bytes().all(|b| b.is_ascii_digit());
            is_code.then(|| (code.to_string(), meaning.trim()))
        })
        .collect();
    assert!(rows.len() > 100, "found only {} codes", rows.len());
    let number = |code: &str| code[1..].parse::<u32>().expect("digits");
    for pair in rows.windows(2) {
        let ((a, _), (b, _)) = (&pair[0], &pair[1]);
        let (x, y) = (number(a), number(b));
        if a[..1] == b[..1] && x / 10 == y / 10 {
            assert_eq!(
                y,
                x + 1,
                "docs/errors.md goes from {a} to {b}: list the codes between as \"not assigned\""
            );
        }
    }
    let mut source = String::new();
    let mut files = Vec::new();
    rust_files(Path::new("src"), &mut files);
    for path in files {
        source.push_str(&std::fs::read_to_string(&path).expect("utf-8"));
    }
    for (code, meaning) in &rows {
        if meaning.starts_with("not assigned") {
            assert!(
                !source.contains(&format!("\"{code}\"")),
                "{code} is listed as not assigned but is used"
            );
        }
    }
}

#[test]
fn the_terminal_is_used_only_in_the_repl_frontend() {
    for (path, text) in files_outside("src/repl/terminal.rs") {
        assert!(
            !text.contains("rustyline::") && !text.contains("use rustyline"),
            "{} uses the line editor",
            path.display()
        );
        // the signal handlers: the REPL's Ctrl-C, and `reach run`'s SIGINT/SIGTERM in the binary
        assert!(
            !text.contains("ctrlc::") || path == Path::new("src/main.rs"),
            "{} installs a signal handler",
            path.display()
        );
    }
    // the REPL backend is terminal-free: no printing, no terminal checks
    let mut files = Vec::new();
    rust_files(Path::new("src/repl"), &mut files);
    for path in files.iter().filter(|p| !p.ends_with("terminal.rs")) {
        let text = std::fs::read_to_string(path).expect("utf-8");
        for needle in [
            "println!",
            "eprintln!",
            "print!(",
            "outln!",
            "errln!",
            "out!(",
            "is_terminal",
            "std::io::stdin",
        ] {
            assert!(!text.contains(needle), "{} uses `{needle}`", path.display());
        }
    }
}

#[test]
fn zenoh_and_the_dashboard_stay_in_the_live_layer() {
    for (path, text) in files_outside("src/live") {
        assert!(
            !text.contains("zenoh::") && !text.contains("ratatui::") && !text.contains("axum::"),
            "{} uses zenoh, ratatui or axum outside src/live",
            path.display()
        );
    }
    // the runner emits events and knows no sink
    let mut files = Vec::new();
    rust_files(Path::new("src/run"), &mut files);
    for path in files {
        let text = std::fs::read_to_string(&path).expect("utf-8");
        assert!(
            !text.contains("crate::live"),
            "{} reaches up into the live layer",
            path.display()
        );
    }
}

/// Which top-level modules of `src/` each module may use (`crate::NAME`).
/// Everything else is a backward import. Written once, here; a new module
/// gets a row, and `ARCHITECTURE.md` gets its line.
const ALLOWED: &[(&str, &[&str])] = &[
    ("rng", &[]),
    ("space", &[]),
    ("durable", &[]),
    ("span", &[]),
    ("spec", &["span"]),
    ("stdlib", &[]),
    ("diag", &["span"]),
    ("syntax", &["span", "diag"]),
    ("signature", &["spec", "diag"]),
    ("world", &["spec", "rng", "signature"]),
    ("env", &["world", "spec", "rng", "space", "signature"]),
    ("reward", &["spec", "rng", "space"]),
    ("learn", &["spec", "rng", "space", "signature", "durable"]),
    ("metric", &["spec", "signature"]),
    ("plan", &["learn", "spec", "rng", "space", "signature", "world"]),
    (
        "registry",
        &["signature", "env", "learn", "plan", "world", "metric", "spec"],
    ),
    (
        "check",
        &[
            "registry",
            "signature",
            "syntax",
            "spec",
            "diag",
            "span",
            "stdlib",
            "world",
        ],
    ),
    ("render", &["spec", "world", "diag", "durable"]),
    (
        "build",
        &["registry", "env", "learn", "plan", "world", "spec", "rng", "diag"],
    ),
    (
        "run",
        &[
            "build",
            "registry",
            "env",
            "learn",
            "plan",
            "reward",
            "spec",
            "world",
            "rng",
            "diag",
            "metric",
            "signature",
        ],
    ),
    (
        "results",
        &[
            "run", "render", "spec", "diag", "learn", "world", "build", "env", "plan", "registry", "durable",
        ],
    ),
    (
        "live",
        &[
            "run", "spec", "world", "diag", "build", "env", "plan", "render", "registry",
        ],
    ),
    (
        "app",
        &[
            "check", "run", "results", "render", "live", "spec", "diag", "registry", "build", "world", "span",
            "syntax", "env", "stdlib",
        ],
    ),
    (
        "embed",
        &[
            "app", "check", "run", "results", "render", "spec", "diag", "registry", "build", "env", "reward", "rng",
            "span", "learn", "world",
        ],
    ),
    (
        "repl",
        &[
            "app",
            "check",
            "run",
            "results",
            "render",
            "spec",
            "diag",
            "registry",
            "signature",
            "env",
            "learn",
            "plan",
            "build",
            "world",
            "span",
            "syntax",
            "reward",
            "rng",
        ],
    ),
];

/// The crate root's macros (`outln!`, `errln!`, `out!`), which any module
/// may use.
const ROOT_MACROS: &[&str] = &["outln", "errln", "out"];

/// Backward imports that remain, each by file and module. A new one fails
/// the test; removing one fails it too until its line here is struck, so
/// the list only shrinks. It is empty: the last two (`run` drawing its own
/// plots through `render`) went with the results sinks.
const KNOWN_BACKWARD: &[&str] = &[];

/// The top-level module a file of `src/` belongs to (`None` for the crate
/// roots).
fn module_of(path: &Path) -> Option<String> {
    let rel = path.strip_prefix("src").ok()?;
    let first = rel.components().next()?.as_os_str().to_str()?;
    match first {
        "lib.rs" | "main.rs" => None,
        name => Some(name.trim_end_matches(".rs").to_string()),
    }
}

/// The library code of a file: comments and test modules cut away.
fn library_code(path: &Path, text: &str) -> String {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
    if name == "tests.rs" || name.ends_with("_tests.rs") {
        return String::new();
    }
    let mut out = String::new();
    let mut lines = text.lines().peekable();
    while let Some(line) = lines.next() {
        let t = line.trim_start();
        if t.starts_with("#[cfg(test)]") && lines.peek().is_some_and(|l| l.trim_start().starts_with("mod ")) {
            break;
        }
        if t.starts_with("//") {
            continue;
        }
        out.push_str(line);
        out.push('\n');
    }
    out
}

/// Every `crate::NAME` that `code` names, with the `use` groups opened:
/// `use crate::{a, b::c}` names `a` and `b`.
fn crate_modules(code: &str) -> Vec<String> {
    let mut names = Vec::new();
    let mut rest = code;
    while let Some(i) = rest.find("crate::") {
        let before = rest[..i].chars().next_back();
        rest = &rest[i + "crate::".len()..];
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == '$') {
            continue;
        }
        if let Some(group) = rest.strip_prefix('{') {
            let end = group.find('}').unwrap_or(group.len());
            for part in group[..end].split(',') {
                let name: String = part
                    .trim()
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect();
                if !name.is_empty() {
                    names.push(name);
                }
            }
        } else {
            let name: String = rest.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
            if !name.is_empty() {
                names.push(name);
            }
        }
    }
    names
}

/// Every backward import among `files` (path, text): `(file, module, used)`.
fn backward_imports(files: &[(PathBuf, String)]) -> Vec<String> {
    let mut found = Vec::new();
    for (path, text) in files {
        let Some(module) = module_of(path) else { continue };
        let allowed = ALLOWED
            .iter()
            .find(|(m, _)| *m == module)
            .map(|(_, a)| *a)
            .unwrap_or_else(|| panic!("module `{module}` ({}) has no row in ALLOWED", path.display()));
        for used in crate_modules(&library_code(path, text)) {
            let root = ROOT_MACROS.contains(&used.as_str());
            if used != module && used != "self" && used != "super" && !root && !allowed.contains(&used.as_str()) {
                found.push(format!("{}: `{module}` uses `crate::{used}`", path.display()));
            }
        }
    }
    found.sort();
    found.dedup();
    found
}

fn every_source_file() -> Vec<(PathBuf, String)> {
    let mut files = Vec::new();
    rust_files(Path::new("src"), &mut files);
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let text = std::fs::read_to_string(&p).expect("utf-8 source");
            (p, text)
        })
        .collect()
}

#[test]
fn dependencies_point_one_way() {
    let found = backward_imports(&every_source_file());
    let new: Vec<&String> = found.iter().filter(|f| !KNOWN_BACKWARD.contains(&f.as_str())).collect();
    assert!(new.is_empty(), "backward imports:\n{new:#?}");
    let gone: Vec<&&str> = KNOWN_BACKWARD
        .iter()
        .filter(|k| !found.iter().any(|f| f == *k))
        .collect();
    assert!(
        gone.is_empty(),
        "no longer backward, strike from KNOWN_BACKWARD: {gone:#?}"
    );
}

#[test]
fn the_layer_check_sees_a_backward_import() {
    // `env` may not use the runtime: a `use` of it, a group and an inline
    // path are each caught, and comments and test modules are not code.
    let file = |path: &str, text: &str| (PathBuf::from(path), text.to_string());
    let files = [
        file("src/env/a.rs", "use crate::run::Report;\n"),
        file("src/env/b.rs", "use crate::{world::Frame, check::Checked};\n"),
        file("src/env/c.rs", "fn f() { crate::repl::Session::new(); }\n"),
        file(
            "src/env/d.rs",
            "// see crate::run\nuse crate::world::Frame;\n#[cfg(test)]\nmod tests {\n    use crate::check::x;\n}\n",
        ),
    ];
    let found = backward_imports(&files);
    assert_eq!(
        found,
        [
            "src/env/a.rs: `env` uses `crate::run`",
            "src/env/b.rs: `env` uses `crate::check`",
            "src/env/c.rs: `env` uses `crate::repl`",
        ]
    );
}

#[test]
fn every_module_has_a_layer_and_a_line_in_the_architecture() {
    let architecture = std::fs::read_to_string("ARCHITECTURE.md").expect("ARCHITECTURE.md");
    let mut modules: Vec<String> = std::fs::read_dir("src")
        .expect("src")
        .filter_map(|e| e.ok())
        .filter_map(|e| module_of(&e.path()))
        .collect();
    modules.sort();
    for module in &modules {
        assert!(
            ALLOWED.iter().any(|(m, _)| m == module),
            "src/{module} has no row in tests/layers.rs ALLOWED"
        );
        let dir = format!("`src/{module}/`");
        let file = format!("`src/{module}.rs`");
        assert!(
            architecture.contains(&dir) || architecture.contains(&file),
            "ARCHITECTURE.md does not list src/{module}"
        );
    }
    for (module, _) in ALLOWED {
        assert!(
            modules.iter().any(|m| m == module),
            "ALLOWED lists `{module}`, which src/ lacks"
        );
    }
}
