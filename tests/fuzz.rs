//! Fuzzing the front end: whatever text a script holds, checking it must not
//! panic, hang or overflow the stack, every error must point at a real place
//! in a real file, and every diagnostic must render.
//!
//! Four proptest properties share one budget of cases (100,000 by default,
//! `PROPTEST_CASES` sets another total; see `docs/fuzzing.md`):
//!
//! * `arbitrary_bytes`: random bytes, made text with `String::from_utf8_lossy`;
//! * `token_soup`: random sequences of the language's tokens and punctuation;
//! * `mutated_items`: runs of consecutive items cut out of `experiments/*.reach`
//!   and `stdlib/*.reach`, with random byte and token edits (cheap enough to run
//!   by the ten thousand in the dev profile);
//! * `mutated_files`: whole experiment and stdlib files with the same edits.
//!
//! The deterministic edge tests at the end feed pathological inputs (10,000
//! nested brackets, 100,000 prefix operators, 10 MB lines, 5,000 `if`s).

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, OnceLock};
use std::time::{Duration, Instant};

use proptest::prelude::*;
use proptest::sample::{select, Index};
use proptest::test_runner::{Config as ProptestConfig, TestCaseError, TestError, TestRunner};

use reach::check::{check_source, Checked, MemoryLoader};
use reach::diag::{render_human, render_json, ColorMode};

// ------------------------------------------------------------------ budget

/// Cases of the four properties together when `PROPTEST_CASES` is unset.
const DEFAULT_TOTAL_CASES: u64 = 100_000;

/// Each property's share of the total, per 100,000 cases. The shares follow
/// cost: a whole experiment file loads (and parses) the stdlib modules it
/// `use`s, several times the work of a run of items.
const SHARE_BYTES: u64 = 25_000;
const SHARE_SOUP: u64 = 25_000;
const SHARE_ITEMS: u64 = 47_000;
const SHARE_FILES: u64 = 3_000;
const _: () = assert!(SHARE_BYTES + SHARE_SOUP + SHARE_ITEMS + SHARE_FILES == 100_000);

/// The total number of cases: `PROPTEST_CASES` if it is set, else 100,000.
fn total_cases() -> u64 {
    match std::env::var("PROPTEST_CASES") {
        Ok(value) => value
            .trim()
            .replace('_', "")
            .parse()
            .unwrap_or_else(|_| panic!("PROPTEST_CASES={value:?} is not a number of cases")),
        Err(_) => DEFAULT_TOTAL_CASES,
    }
}

fn config(share: u64) -> ProptestConfig {
    let cases = (total_cases() * share / 100_000).max(1);
    ProptestConfig {
        // Failures are reported with their minimal input; nothing is written
        // next to the sources.
        failure_persistence: None,
        ..ProptestConfig::with_cases(u32::try_from(cases).unwrap_or(u32::MAX))
    }
}

/// One check may take this long before the case counts as a failure (and is
/// shrunk): generous for inputs of a few kilobytes even unoptimised.
const SLOW_CASE: Duration = Duration::from_secs(3);
/// After this long a check counts as hung: the watchdog prints the input and
/// ends the test process (a hang would otherwise never report).
const HUNG_CASE: Duration = Duration::from_secs(30);

// ------------------------------------------------------------------ watchdog

struct Running {
    since: Instant,
    what: String,
}

fn running() -> &'static Mutex<HashMap<u64, Running>> {
    static RUNNING: OnceLock<Mutex<HashMap<u64, Running>>> = OnceLock::new();
    RUNNING.get_or_init(|| {
        std::thread::Builder::new()
            .name("fuzz-watchdog".into())
            .spawn(|| loop {
                std::thread::sleep(Duration::from_millis(200));
                let map = running().lock().unwrap_or_else(|e| e.into_inner());
                if let Some(r) = map.values().find(|r| r.since.elapsed() > HUNG_CASE) {
                    eprintln!(
                        "fuzz: checking has run for over {HUNG_CASE:?}, taken as a hang; input:\n{}",
                        r.what
                    );
                    std::process::exit(101);
                }
            })
            .expect("cannot start the fuzz watchdog");
        Mutex::new(HashMap::new())
    })
}

/// Registers a check with the watchdog for as long as it lives.
struct Watch(u64);

impl Watch {
    fn start(text: &str) -> Watch {
        static NEXT: AtomicU64 = AtomicU64::new(0);
        let id = NEXT.fetch_add(1, Ordering::Relaxed);
        let what = if text.len() <= 4096 {
            format!("{text:?}")
        } else {
            let cut = floor_char(text, 512);
            format!("{:?}… ({} bytes in all)", &text[..cut], text.len())
        };
        running().lock().unwrap_or_else(|e| e.into_inner()).insert(
            id,
            Running {
                since: Instant::now(),
                what,
            },
        );
        Watch(id)
    }
}

impl Drop for Watch {
    fn drop(&mut self) {
        running().lock().unwrap_or_else(|e| e.into_inner()).remove(&self.0);
    }
}

fn floor_char(text: &str, mut byte: usize) -> usize {
    byte = byte.min(text.len());
    while !text.is_char_boundary(byte) {
        byte -= 1;
    }
    byte
}

// ------------------------------------------------------------------ the property

/// Files a fuzzed script can `use` besides the stdlib: a small valid module,
/// one that is not UTF-8, and the script itself (an import cycle).
fn loader() -> MemoryLoader {
    let mut loader = MemoryLoader::new();
    loader
        .insert(
            "lib.reach",
            "maze tiny {\n  map: \"\"\"\n    ####\n    #SG#\n    ####\n  \"\"\"\n}\nlet eta = 0.1\n",
        )
        .insert("bad.reach", b"let x = \"\xff\xfe\"\n".to_vec())
        .insert("main.reach", "use \"./main.reach\"\n");
    loader
}

/// Local `use`s the item fuzzing splices in.
const USES: [&str; 4] = [
    "use \"./lib.reach\"\n",
    "use \"./bad.reach\"\n",
    "use \"./main.reach\"\n",
    "use \"./missing.reach\"\n",
];

/// A broken invariant: `kind` and `code` say which (and group the failures of
/// a survey run), `detail` gives the particulars.
#[derive(Debug)]
struct Violation {
    kind: &'static str,
    code: &'static str,
    detail: String,
}

impl Violation {
    fn new(kind: &'static str, code: &'static str, detail: String) -> Violation {
        Violation { kind, code, detail }
    }
}

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} [{}]: {}", self.kind, self.code, self.detail)
    }
}

/// Check `text` and verify what came out; the checked result and its
/// rendering are returned for the edge tests to look at further.
fn check_and_verify(text: &str, limit: Duration) -> Result<(Checked, String), Violation> {
    let loader = loader();
    let started = Instant::now();
    let checked = {
        let _watch = Watch::start(text);
        check_source("main.reach", text, &loader)
    };
    let took = started.elapsed();
    if took > limit {
        let detail = format!("checking took {took:?} (over {limit:?}) for {} bytes", text.len());
        return Err(Violation::new("slow check", "-", detail));
    }
    verify(&checked)?;
    let rendered = render_human(&checked.sources, &checked.diagnostics, ColorMode::Never);
    let _ = render_json(&checked.sources, &checked.diagnostics);
    Ok((checked, rendered))
}

/// The invariants every check result keeps, whatever its input.
fn verify(checked: &Checked) -> Result<(), Violation> {
    let errors = checked.error_count();
    if checked.spec.is_some() != (errors == 0) {
        let detail = format!("{errors} errors, spec present: {}", checked.spec.is_some());
        return Err(Violation::new("spec exactly when no errors", "-", detail));
    }
    for d in &checked.diagnostics {
        let code = d.code;
        if code == "E0999" {
            let detail = format!("{} {:?}", d.message, d.labels);
            return Err(Violation::new("internal error", code, detail));
        }
        if d.is_error() && d.primary_span().is_none() {
            return Err(Violation::new("error without a span", code, d.message.clone()));
        }
        for label in &d.labels {
            let span = label.span;
            let which = if Some(span) == d.primary_span() {
                "primary"
            } else {
                "secondary"
            };
            let what = format!(
                "{} `{}`, {which} label `{}`",
                d.severity.as_str(),
                d.message,
                label.message
            );
            let Some(file) = checked.sources.get(span.file) else {
                let detail = format!("{what} points into {:?}, which is not loaded", span.file);
                return Err(Violation::new("span in no file", code, detail));
            };
            let (start, end, len) = (span.start as usize, span.end as usize, file.text.len());
            if !(start <= end && end <= len) {
                let detail = format!("{what}: span {start}..{end} outside `{}` ({len} bytes)", file.name);
                return Err(Violation::new("span outside its file", code, detail));
            }
            if !(file.text.is_char_boundary(start) && file.text.is_char_boundary(end)) {
                let detail = format!(
                    "{what}: span {start}..{end} off the character boundaries of `{}`",
                    file.name
                );
                return Err(Violation::new("span off char boundaries", code, detail));
            }
        }
    }
    Ok(())
}

/// Whether `REACH_FUZZ_SURVEY` is set: then a property does not stop at its
/// first failure but runs all its cases, keeps the shortest input of each kind
/// of failure, and reports them all at the end (without shrinking).
fn survey() -> bool {
    std::env::var_os("REACH_FUZZ_SURVEY").is_some_and(|v| !v.is_empty() && v != "0")
}

/// A survey's failures: per (kind, code), the message and the shortest input.
type Found = std::collections::BTreeMap<(&'static str, &'static str), (String, String)>;

/// Run one property; a failure panics with proptest's minimal input.
fn run<S>(name: &str, share: u64, strategy: S)
where
    S: Strategy,
    S::Value: AsRef<str>,
{
    let config = config(share);
    let cases = config.cases;
    let started = Instant::now();
    let mut runner = TestRunner::new(config);
    let survey = survey();
    let found: Mutex<Found> = Mutex::default();
    let result = runner.run(&strategy, |text| {
        let text = text.as_ref();
        match check_and_verify(text, SLOW_CASE) {
            Ok(_) => Ok(()),
            Err(v) if survey => {
                let mut found = found.lock().unwrap_or_else(|e| e.into_inner());
                let slot = found
                    .entry((v.kind, v.code))
                    .or_insert_with(|| (v.to_string(), text.to_string()));
                if text.len() < slot.1.len() {
                    *slot = (v.to_string(), text.to_string());
                }
                Ok(())
            }
            Err(v) => Err(TestCaseError::fail(v.to_string())),
        }
    });
    let took = started.elapsed();
    let found = found.into_inner().unwrap_or_else(|e| e.into_inner());
    if !found.is_empty() {
        let mut report = format!(
            "fuzz: {name}: {cases} cases in {took:.1?}, {} kinds of failure:\n",
            found.len()
        );
        for (violation, input) in found.values() {
            report.push_str(&format!("  {violation}\n    shortest input: {input:?}\n"));
        }
        panic!("{report}");
    }
    match result {
        Ok(()) => eprintln!("fuzz: {name}: {cases} cases passed in {took:.1?}"),
        Err(TestError::Fail(reason, input)) => {
            panic!("fuzz: {name} failed: {reason}\nminimal input: {:?}", input.as_ref())
        }
        Err(TestError::Abort(reason)) => panic!("fuzz: {name} aborted: {reason}"),
    }
}

// ------------------------------------------------------------------ corpus

fn manifest_dir() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The texts of `experiments/*.reach` and `stdlib/*.reach`, sorted by path.
fn corpus() -> &'static [(PathBuf, String)] {
    static CORPUS: OnceLock<Vec<(PathBuf, String)>> = OnceLock::new();
    CORPUS.get_or_init(|| {
        let mut files = Vec::new();
        for dir in ["experiments", "stdlib"] {
            let dir = manifest_dir().join(dir);
            let entries = std::fs::read_dir(&dir).unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display()));
            for entry in entries {
                let path = entry.expect("cannot read a directory entry").path();
                if path.extension().is_some_and(|e| e == "reach") {
                    let text = std::fs::read_to_string(&path)
                        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
                    files.push((path, text));
                }
            }
        }
        files.sort();
        assert!(files.len() >= 3, "the fuzz corpus is missing");
        files
    })
}

const ITEM_KEYWORDS: [&str; 9] = [
    "use",
    "let",
    "maze",
    "road",
    "arena",
    "env",
    "rewards",
    "agent",
    "experiment",
];

/// The top-level items of `text`, each with the `///` lines above it: a new
/// item starts at an unindented line that begins with an item keyword.
fn split_items(text: &str) -> Vec<String> {
    let mut items: Vec<String> = Vec::new();
    let mut current = String::new();
    let mut docs = String::new();
    for line in text.split_inclusive('\n') {
        let first = line
            .split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
            .next()
            .unwrap_or("");
        if ITEM_KEYWORDS.contains(&first) {
            if !current.trim().is_empty() {
                items.push(std::mem::take(&mut current));
            }
            current = std::mem::take(&mut docs);
            current.push_str(line);
        } else if line.starts_with("///") {
            docs.push_str(line);
        } else if line.starts_with("//") || line.trim().is_empty() {
            // File comments and blank lines between items are dropped.
            if !docs.is_empty() || current.is_empty() {
                docs.clear();
            } else {
                current.push_str(line);
            }
        } else {
            current.push_str(line);
        }
    }
    if !current.trim().is_empty() {
        items.push(current);
    }
    items
}

/// Per corpus file, its items other than stdlib `use`s (those load and parse
/// a whole stdlib module each; `mutated_files` covers them).
fn item_runs() -> &'static [Vec<String>] {
    static ITEMS: OnceLock<Vec<Vec<String>>> = OnceLock::new();
    ITEMS.get_or_init(|| {
        corpus()
            .iter()
            .map(|(_, text)| {
                split_items(text)
                    .into_iter()
                    .filter(|item| !item.starts_with("use std"))
                    .collect::<Vec<_>>()
            })
            .filter(|items| !items.is_empty())
            .collect()
    })
}

/// Tokens and punctuation of the language, and words and values it uses.
const TOKENS: &[&str] = &[
    "{",
    "}",
    "(",
    ")",
    "[",
    "]",
    ":",
    ",",
    "->",
    "<->",
    "..",
    "\"\"\"",
    "\"",
    "/*",
    "*/",
    "//",
    "///",
    "maze",
    "env",
    "agent",
    "on",
    "each",
    "every",
    "end",
    "with",
    "p",
    "if",
    "then",
    "else",
    "and",
    "or",
    "not",
    "steps",
    "step",
    "episodes",
    "episode",
    "use",
    "let",
    "road",
    "arena",
    "rewards",
    "experiment",
    "wall",
    "node",
    "box",
    "cylinder",
    "size",
    "radius",
    "at",
    "in",
    "true",
    "false",
    "pretrain",
    "publish",
    "=",
    "::",
    "+",
    "-",
    "*",
    "/",
    "%",
    "==",
    "!=",
    "<",
    "<=",
    ">",
    ">=",
    "0",
    "1",
    "-1",
    "7",
    "1e-3",
    "0.5",
    "1.",
    "100_000",
    "1e999",
    "99999999999999999999",
    "_",
    "#",
    ".",
    "S",
    "G",
    "|",
    "+--+",
    "\\",
    "\n",
    "\t",
    " ",
    "é",
    "\u{FEFF}",
    "map",
    "thin",
    "start",
    "goals",
    "max_steps",
    "actions",
    "nsew",
    "four_rooms",
    "grid_maze",
    "point_maze",
    "playground",
    "road_env",
    "lidar_nav",
    "grid",
    "dqn",
    "sac",
    "c51",
    "rgl",
    "sgm",
    "future",
    "sparse",
    "reach",
    "goal",
    "delta",
    "goal_distance",
    "std::mazes",
    "std::agents::{dqn_her}",
    "\"./lib.reach\"",
];

// ------------------------------------------------------------------ mutations

#[derive(Clone, Debug)]
enum Edit {
    Delete { at: Index, len: usize },
    Duplicate { at: Index, len: usize },
    Insert { at: Index, token: &'static str, pad: bool },
    Swap { a: Index, b: Index, len: usize },
    Truncate { at: Index },
    Byte { at: Index, byte: u8 },
}

fn span_len() -> impl Strategy<Value = usize> {
    prop_oneof![4 => 1usize..8, 3 => 8usize..64, 1 => 64usize..2048]
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        3 => (any::<Index>(), span_len()).prop_map(|(at, len)| Edit::Delete { at, len }),
        2 => (any::<Index>(), span_len()).prop_map(|(at, len)| Edit::Duplicate { at, len }),
        4 => (any::<Index>(), select(TOKENS), any::<bool>())
            .prop_map(|(at, token, pad)| Edit::Insert { at, token, pad }),
        2 => (any::<Index>(), any::<Index>(), span_len())
            .prop_map(|(a, b, len)| Edit::Swap { a, b, len }),
        1 => any::<Index>().prop_map(|at| Edit::Truncate { at }),
        2 => (any::<Index>(), any::<u8>()).prop_map(|(at, byte)| Edit::Byte { at, byte }),
    ]
}

/// Byte offset `at` picks in a text of `len` bytes (the end included).
fn pos(at: &Index, len: usize) -> usize {
    at.index(len + 1)
}

fn apply(bytes: &mut Vec<u8>, edit: &Edit) {
    let n = bytes.len();
    match edit {
        Edit::Delete { at, len } => {
            let a = pos(at, n);
            bytes.drain(a..(a + len).min(n));
        }
        Edit::Duplicate { at, len } => {
            let a = pos(at, n);
            let copy = bytes[a..(a + len).min(n)].to_vec();
            bytes.splice(a..a, copy);
        }
        Edit::Insert { at, token, pad } => {
            let a = pos(at, n);
            let text = if *pad { format!(" {token} ") } else { token.to_string() };
            bytes.splice(a..a, text.into_bytes());
        }
        Edit::Swap { a, b, len } => {
            // Two non-overlapping ranges of up to `len` bytes trade places.
            let (x, y) = (pos(a, n), pos(b, n));
            let (lo, hi) = (x.min(y), x.max(y));
            let first = lo..(lo + len).min(hi);
            let second = hi..(hi + len).min(n);
            let mut out = Vec::with_capacity(n);
            out.extend_from_slice(&bytes[..first.start]);
            out.extend_from_slice(&bytes[second.clone()]);
            out.extend_from_slice(&bytes[first.end..second.start]);
            out.extend_from_slice(&bytes[first]);
            out.extend_from_slice(&bytes[second.end..]);
            *bytes = out;
        }
        Edit::Truncate { at } => bytes.truncate(pos(at, n)),
        Edit::Byte { at, byte } => {
            if n > 0 {
                bytes[at.index(n)] = *byte;
            }
        }
    }
}

fn mutate(text: &str, edits: &[Edit]) -> String {
    let mut bytes = text.as_bytes().to_vec();
    for edit in edits {
        apply(&mut bytes, edit);
    }
    String::from_utf8_lossy(&bytes).into_owned()
}

fn edits() -> impl Strategy<Value = Vec<Edit>> {
    prop::collection::vec(edit(), 1..=5)
}

// ------------------------------------------------------------------ properties

#[test]
fn arbitrary_bytes() {
    let strategy =
        prop::collection::vec(any::<u8>(), 0..600).prop_map(|bytes| String::from_utf8_lossy(&bytes).into_owned());
    run("arbitrary_bytes", SHARE_BYTES, strategy);
}

#[test]
fn token_soup() {
    let separator = prop_oneof![4 => Just(" "), 1 => Just("\n"), 1 => Just("")];
    let strategy = prop::collection::vec((select(TOKENS), separator), 0..80).prop_map(|tokens| {
        tokens
            .into_iter()
            .flat_map(|(token, sep)| [token, sep])
            .collect::<String>()
    });
    run("token_soup", SHARE_SOUP, strategy);
}

#[test]
fn mutated_items() {
    let runs = item_runs();
    let window = (0..runs.len(), any::<Index>(), 1usize..=4);
    let strategy = (window, prop::option::weighted(0.1, select(&USES[..])), edits()).prop_map(
        move |((file, first, count), local_use, edits)| {
            let items = &runs[file];
            let first = first.index(items.len());
            let last = (first + count).min(items.len());
            let mut text: String = local_use.unwrap_or("").to_string();
            for item in &items[first..last] {
                text.push_str(item);
            }
            mutate(&text, &edits)
        },
    );
    run("mutated_items", SHARE_ITEMS, strategy);
}

#[test]
fn mutated_files() {
    let files: Vec<&str> = corpus().iter().map(|(_, text)| text.as_str()).collect();
    let strategy = (select(files), edits()).prop_map(|(text, edits)| mutate(text, &edits));
    run("mutated_files", SHARE_FILES, strategy);
}

/// The corpus itself checks cleanly, so the mutations start from valid scripts.
#[test]
fn corpus_is_valid() {
    for (path, text) in corpus() {
        let (checked, rendered) = check_and_verify(text, SLOW_CASE).unwrap();
        assert_eq!(checked.error_count(), 0, "{}:\n{rendered}", path.display());
    }
    assert!(item_runs().iter().map(Vec::len).sum::<usize>() >= 20);
}

// ------------------------------------------------------------------ edge cases

/// How long one pathological input may take in the dev profile.
const EDGE_TIME: Duration = Duration::from_secs(10);

/// Check `text`: an error, verified spans, a short rendering, quickly.
fn expect_error(what: &str, text: &str) -> String {
    let started = Instant::now();
    let (checked, rendered) = check_and_verify(text, EDGE_TIME).unwrap_or_else(|e| panic!("{what}: {e}"));
    let took = started.elapsed();
    assert!(checked.error_count() > 0, "{what}: expected an error, got none");
    assert!(
        rendered.len() < 10_000,
        "{what}: the rendered diagnostics are {} bytes long:\n{}",
        rendered.len(),
        &rendered[..floor_char(&rendered, 2_000)]
    );
    assert!(took < EDGE_TIME, "{what}: checking took {took:?}");
    eprintln!("fuzz: {what}: {took:.1?}, {} bytes of diagnostics", rendered.len());
    rendered
}

#[test]
fn deep_parentheses() {
    let n = 10_000;
    let text = format!("let x = {}1{}\n", "(".repeat(n), ")".repeat(n));
    expect_error("10,000 nested parentheses", &text);
}

#[test]
fn deep_lists() {
    let n = 10_000;
    let text = format!("let x = {}1{}\n", "[".repeat(n), "]".repeat(n));
    expect_error("10,000 nested lists", &text);
}

#[test]
fn deep_calls() {
    let n = 10_000;
    let text = format!("agent a {{ policy: dqn({}1{}) }}\n", "f(".repeat(n), ")".repeat(n));
    expect_error("10,000 nested calls", &text);
}

#[test]
fn deep_blocks() {
    let text = format!("maze m {}\n", "{".repeat(10_000));
    expect_error("10,000 open braces", &text);
}

#[test]
fn many_prefix_minus() {
    let text = format!("let x = {}1\n", "-".repeat(100_000));
    expect_error("100,000 prefix `-`", &text);
}

#[test]
fn many_prefix_not() {
    let text = format!("let x = {}true\n", "not ".repeat(100_000));
    expect_error("100,000 prefix `not`", &text);
}

/// 10 MiB and a little more.
const TEN_MB: usize = 10 * 1024 * 1024;

#[test]
fn ten_megabyte_line_of_operators() {
    let text = format!("let x = 1{}\n", " + 1".repeat(TEN_MB / 4));
    expect_error("a 10 MB line of `+ 1`", &text);
}

#[test]
fn ten_megabyte_string() {
    let text = format!("maze m {{ size: (3, 3), bogus: \"{}\" }}\n", "a".repeat(TEN_MB));
    expect_error("a 10 MB string on one line", &text);
}

#[test]
fn ten_megabyte_line_of_junk() {
    let text = format!("let x = 1 {}\n", "$".repeat(TEN_MB));
    expect_error("a 10 MB line of junk", &text);
}

#[test]
fn ten_megabyte_maze_row() {
    let text = format!("maze m {{\n  map: \"\"\"\n    {}\n  \"\"\"\n}}\n", "#".repeat(TEN_MB));
    expect_error("a 10 MB maze row of `#`", &text);
}

#[test]
fn ten_megabyte_maze_row_then_a_short_one() {
    let text = format!(
        "maze m {{\n  map: \"\"\"\n    S{}G\n    #\n  \"\"\"\n}}\n",
        ".".repeat(TEN_MB)
    );
    expect_error("a 10 MB maze row, then a short one", &text);
}

#[test]
fn deep_if_chains() {
    let n = 5_000;
    // `if c then 1 else if c then 1 else … else 0`
    let text = format!("let x = {}0\n", "if true then 1 else ".repeat(n));
    expect_error("5,000 chained `else if`", &text);
    let text = format!(
        "rewards r {{\n  each step: {}-1\n}}\n",
        "if goal_distance > 1 then 0 else ".repeat(n)
    );
    expect_error("5,000 chained `else if` in a reward", &text);
}

#[test]
fn deep_if_conditions() {
    // `if if if … then … else …`
    let n = 5_000;
    let text = format!("let x = {}true{}\n", "if ".repeat(n), " then true else false".repeat(n));
    expect_error("5,000 nested `if` conditions", &text);
}

#[test]
fn deep_block_comments() {
    // Block comments nest: 200 levels are still just a comment; 10,000 levels
    // are refused by the scanner with a located error, not by pest's stack.
    let ok = format!("{}x{}\nlet x = 1\n", "/*".repeat(200), "*/".repeat(200));
    let (checked, rendered) = check_and_verify(&ok, EDGE_TIME).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(checked.error_count(), 0, "{rendered}");
    let n = 10_000;
    let text = format!("{}x{}\nlet x = 1\n", "/*".repeat(n), "*/".repeat(n));
    let started = Instant::now();
    let (checked, rendered) = check_and_verify(&text, EDGE_TIME).unwrap_or_else(|e| panic!("{e}"));
    let codes: Vec<&str> = checked.diagnostics.iter().map(|d| d.code).collect();
    assert_eq!(codes, ["E0005"], "{rendered}");
    assert!(started.elapsed() < EDGE_TIME);
}

// ------------------------------------------------------------------ found by fuzzing

/// An unterminated string whose last character is a backslash: the escape
/// skips past the end of the text, and the error's span must not follow it.
#[test]
fn unterminated_string_ending_in_backslash() {
    expect_error("`\"\\` at the end of the file", "\"\\");
    expect_error("`let x = \"\\` at the end of the file", "let x = \"\\");
}

/// A `use`d file that is not UTF-8: its text is shown with U+FFFD in place of
/// the bad bytes, so the error's span must be measured in that text.
#[test]
fn non_utf8_import() {
    let mut loader = MemoryLoader::new();
    loader.insert("bad.reach", b"let x = \"\xff\"\n".to_vec());
    let checked = check_source("main.reach", "use \"./bad.reach\"\n", &loader);
    assert!(checked.error_count() > 0);
    verify(&checked).unwrap_or_else(|v| panic!("{v}"));
    let _ = render_human(&checked.sources, &checked.diagnostics, ColorMode::Never);
}
