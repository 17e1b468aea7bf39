//! Text → AST. The pest grammar (`grammar/reach.pest`) is used here and
//! nowhere else; what leaves this module is [`ast`] and [`Diagnostic`]s.
//!
//! Parsing never panics and never overflows the stack: [`scan`] rejects
//! unterminated literals, unbalanced brackets and too-deep nesting first, and
//! the parser runs on a thread with a generous stack. A file with syntax
//! errors in several items is re-parsed item by item so that each error is
//! reported.

pub mod ast;
mod parse;
mod scan;

pub use parse::MAX_OPERATORS;
pub use scan::MAX_NESTING;

use crate::diag::Diagnostic;
use crate::span::{FileId, Span};

/// The result of parsing one file: the items that parsed, the errors of those
/// that did not, and the names the broken items would have defined (so the
/// checker does not report them again as unknown).
#[derive(Debug, Default)]
pub struct Parsed {
    pub module: ast::Module,
    pub diagnostics: Vec<Diagnostic>,
    pub broken_names: Vec<String>,
}

/// Stack for the parser thread: far more than nesting within
/// [`MAX_NESTING`] needs, so that limit is what users meet.
const PARSER_STACK: usize = 64 * 1024 * 1024;

pub fn parse(file: FileId, text: &str) -> Parsed {
    let run = || parse_on_this_thread(file, text);
    std::thread::scope(|scope| {
        match std::thread::Builder::new()
            .name("reach-parser".into())
            .stack_size(PARSER_STACK)
            .spawn_scoped(scope, run)
        {
            Ok(handle) => handle.join().unwrap_or_else(|_| Parsed {
                diagnostics: vec![Diagnostic::error("E0999", "internal error: the parser crashed")
                    .at(Span::new(file, 0, 0), "while parsing this file")
                    .help("this is a bug in reach; please report it with the script that caused it")],
                ..Parsed::default()
            }),
            Err(_) => parse_on_this_thread(file, text),
        }
    })
}

fn parse_on_this_thread(file: FileId, text: &str) -> Parsed {
    let scanned = match scan::scan(file, text) {
        Ok(s) => s,
        Err(d) => {
            return Parsed {
                diagnostics: vec![d],
                ..Parsed::default()
            }
        }
    };
    match parse::parse_chunk(file, text, 0, "") {
        Ok(items) => Parsed {
            module: ast::Module { items },
            ..Parsed::default()
        },
        Err(first) => recover(file, text, &scanned.item_starts, first),
    }
}

/// Parse each top-level item on its own, keeping the good ones.
fn recover(file: FileId, text: &str, item_starts: &[usize], first: Diagnostic) -> Parsed {
    let mut bounds: Vec<usize> = std::iter::once(0).chain(item_starts.iter().copied()).collect();
    bounds.push(text.len());
    bounds.dedup();
    if bounds.len() <= 2 {
        // One chunk: parsing it again would only repeat the first error.
        return Parsed {
            diagnostics: vec![first],
            broken_names: defined_names(text),
            ..Parsed::default()
        };
    }
    let mut parsed = Parsed::default();
    for pair in bounds.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        let chunk = &text[a..b];
        match parse::parse_chunk(file, chunk, a, &text[b..]) {
            Ok(items) => parsed.module.items.extend(items),
            Err(d) => {
                parsed.broken_names.extend(defined_names(chunk));
                parsed.diagnostics.push(d);
            }
        }
    }
    if parsed.diagnostics.is_empty() {
        // The chunks parse alone but not together: report the original error.
        parsed.diagnostics.push(first);
    }
    parsed
}

/// `maze NAME …` → `NAME`, skipping doc comments.
/// The names a broken item would have brought into scope: `maze NAME …` →
/// `NAME`; a broken `use` → every name it lists.
fn defined_names(chunk: &str) -> Vec<String> {
    let Some(code) = chunk
        .lines()
        .map(str::trim)
        .find(|l| !l.is_empty() && !l.starts_with("//"))
    else {
        return Vec::new();
    };
    let mut words = code
        .split(|c: char| !(c.is_alphanumeric() || c == '_'))
        .filter(|w| !w.is_empty());
    match words.next() {
        Some("use") => words.filter(|w| *w != "std").map(str::to_string).collect(),
        Some(_) => words.next().map(str::to_string).into_iter().collect(),
        None => Vec::new(),
    }
}
