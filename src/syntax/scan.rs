//! A linear pre-pass over the raw text, run before pest.
//!
//! It finds the problems a recursive-descent parser reports badly or not at
//! all: unterminated strings and comments, unbalanced brackets, and nesting
//! so deep that parsing it would exhaust the stack. It also records where
//! top-level items start, so that a file with several syntax errors can be
//! re-parsed item by item and report each one. It never allocates per byte
//! and never recurses.

use crate::diag::Diagnostic;
use crate::span::{FileId, Span};

/// Deeper nesting than this (brackets, `if`s, chains of prefix operators) is
/// rejected before parsing.
pub const MAX_NESTING: usize = 64;

const ITEM_KEYWORDS: [&str; 10] = [
    "use",
    "let",
    "maze",
    "road",
    "arena",
    "table",
    "env",
    "rewards",
    "agent",
    "experiment",
];

/// Block comments nest; deeper than this is refused.
pub const MAX_COMMENT_NESTING: usize = 256;

/// Operators in one statement (up to its next top-level `,` or `:`) beyond
/// which the scanner refuses the text without parsing it: far above what
/// the parser accepts in one expression ([`super::MAX_OPERATORS`]), so that
/// limit is what real scripts meet, but low enough that a 10 MB line of
/// `1 + 1 + …` is refused in linear time.
const MAX_STATEMENT_OPERATORS: usize = 16 * super::MAX_OPERATORS;

pub struct Scan {
    /// Byte offsets of top-level item keywords (or of the doc comment before them).
    pub item_starts: Vec<usize>,
}

pub fn scan(file: FileId, text: &str) -> Result<Scan, Diagnostic> {
    let bytes = text.as_bytes();
    let mut i = 0;
    // Open brackets: (bracket, offset, `if`s opened at this level).
    let mut stack: Vec<(u8, usize, usize)> = Vec::new();
    // `if`s opened at the top level and in all open brackets. An `if`'s else
    // branch extends to the end of its expression, so `if`s only close with
    // their bracket or at the next `,` or `:` of their level.
    let mut top_ifs = 0usize;
    let mut open_ifs = 0usize;
    let mut prefix_run = 0usize;
    let mut operators = 0usize;
    let mut item_starts = Vec::new();
    // Whether only whitespace has been seen since the last newline.
    let mut line_start = true;
    // Start of the doc comment block directly above the current line, if any.
    let mut doc_start: Option<usize> = None;
    let span = |a: usize, b: usize| Span::new(file, a, b);

    while i < bytes.len() {
        let b = bytes[i];
        match b {
            b'\n' => {
                line_start = true;
                i += 1;
                continue;
            }
            b' ' | b'\t' | b'\r' => {
                i += 1;
                continue;
            }
            _ => {}
        }
        let at_line_start = line_start;
        line_start = false;
        if b == b'/' && bytes.get(i + 1) == Some(&b'/') {
            if at_line_start && bytes.get(i + 2) == Some(&b'/') && stack.is_empty() {
                doc_start.get_or_insert(i);
            }
            while i < bytes.len() && bytes[i] != b'\n' {
                i += 1;
            }
            continue;
        }
        if b == b'/' && bytes.get(i + 1) == Some(&b'*') {
            let start = i;
            let mut depth = 0usize;
            loop {
                if i + 1 >= bytes.len() {
                    return Err(Diagnostic::error("E0003", "unterminated block comment")
                        .at(span(start, start + 2), "this comment is never closed")
                        .help("close it with `*/` (block comments nest)"));
                }
                if bytes[i] == b'/' && bytes[i + 1] == b'*' {
                    depth += 1;
                    if depth > MAX_COMMENT_NESTING {
                        return Err(Diagnostic::error("E0005", "block comments nested too deeply")
                            .at(
                                span(i, i + 2),
                                format!("nesting passes {MAX_COMMENT_NESTING} levels here"),
                            )
                            .help("block comments nest; close the inner ones with `*/`"));
                    }
                    i += 2;
                } else if bytes[i] == b'*' && bytes[i + 1] == b'/' {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
            continue;
        }
        if !(at_line_start && b.is_ascii_alphabetic()) {
            // Anything but a comment or an item keyword ends a doc block's hold.
            doc_start = None;
        }
        match b {
            b'"' => {
                let start = i;
                if bytes[i..].starts_with(b"\"\"\"") {
                    match text[i + 3..].find("\"\"\"") {
                        Some(end) => i = i + 3 + end + 3,
                        None => {
                            return Err(Diagnostic::error("E0002", "unterminated text block")
                                .at(span(start, start + 3), "this `\"\"\"` is never closed")
                                .help("end the block with `\"\"\"` on a line of its own"))
                        }
                    }
                } else {
                    i += 1;
                    loop {
                        match bytes.get(i) {
                            None | Some(b'\n') => {
                                // A trailing `\` steps past the end: clamp.
                                return Err(Diagnostic::error("E0002", "unterminated string")
                                    .at(span(start, i.min(bytes.len())), "this string is never closed")
                                    .help(
                                        "close it with `\"` on the same line; use `\"\"\"` for text over several lines",
                                    ));
                            }
                            Some(b'\\') => i += 2,
                            Some(b'"') => {
                                i += 1;
                                break;
                            }
                            Some(_) => i += 1,
                        }
                    }
                }
                prefix_run = 0;
                continue;
            }
            b'(' | b'[' | b'{' => {
                stack.push((b, i, 0));
                check_depth(file, i, stack.len() + open_ifs + prefix_run)?;
                prefix_run = 0;
            }
            b')' | b']' | b'}' => {
                let want = match b {
                    b')' => b'(',
                    b']' => b'[',
                    _ => b'{',
                };
                match stack.pop() {
                    None => {
                        return Err(Diagnostic::error("E0004", format!("unmatched `{}`", b as char))
                            .at(span(i, i + 1), "nothing opened this")
                            .help("remove it, or add the opening bracket it belongs to"))
                    }
                    Some((open, at, _)) if open != want => {
                        return Err(Diagnostic::error(
                            "E0004",
                            format!("mismatched brackets: `{}` closed by `{}`", open as char, b as char),
                        )
                        .at(span(i, i + 1), format!("expected `{}` here", closer(open)))
                        .also(span(at, at + 1), "opened here"))
                    }
                    Some((_, _, ifs)) => open_ifs -= ifs,
                }
                prefix_run = 0;
            }
            b',' | b':' => {
                if stack.is_empty() {
                    operators = 0;
                }
                let level = stack.last_mut().map(|l| &mut l.2).unwrap_or(&mut top_ifs);
                open_ifs -= *level;
                *level = 0;
                prefix_run = 0;
            }
            b'-' | b'+' if bytes.get(i + 1) != Some(&b'>') => {
                prefix_run += 1;
                check_depth(file, i, stack.len() + open_ifs + prefix_run)?;
                operators += 1;
                check_operators(file, i, operators)?;
            }
            b'*' | b'/' | b'%' | b'<' | b'>' | b'=' | b'!' => {
                prefix_run = 0;
                operators += 1;
                check_operators(file, i, operators)?;
            }
            _ if b.is_ascii_alphabetic() || b == b'_' => {
                let start = i;
                while i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_') {
                    i += 1;
                }
                let word = &text[start..i];
                match word {
                    "if" => {
                        *stack.last_mut().map(|l| &mut l.2).unwrap_or(&mut top_ifs) += 1;
                        open_ifs += 1;
                        check_depth(file, start, stack.len() + open_ifs + prefix_run)?;
                        prefix_run = 0;
                    }
                    "not" => {
                        prefix_run += 1;
                        check_depth(file, start, stack.len() + open_ifs + prefix_run)?;
                    }
                    "and" | "or" => {
                        prefix_run = 0;
                        operators += 1;
                        check_operators(file, start, operators)?;
                    }
                    _ => prefix_run = 0,
                }
                if at_line_start && stack.is_empty() && ITEM_KEYWORDS.contains(&word) {
                    item_starts.push(doc_start.take().unwrap_or(start));
                    open_ifs = 0;
                    top_ifs = 0;
                    operators = 0;
                }
                doc_start = None;
                continue;
            }
            _ => prefix_run = 0,
        }
        i += 1;
    }
    if let Some(&(open, at, _)) = stack.last() {
        return Err(Diagnostic::error("E0004", format!("unclosed `{}`", open as char))
            .at(span(at, at + 1), "opened here and never closed")
            .help(format!("add `{}` where this {} ends", closer(open), bracket_name(open))));
    }
    Ok(Scan { item_starts })
}

fn check_operators(file: FileId, at: usize, count: usize) -> Result<(), Diagnostic> {
    if count > MAX_STATEMENT_OPERATORS {
        return Err(Diagnostic::error("E0006", "expression too long")
            .at(
                Span::new(file, at, at + 1),
                format!("more than {MAX_STATEMENT_OPERATORS} operators before here"),
            )
            .help(format!(
                "reach accepts up to {} operators in one expression; split it with `let` definitions",
                super::MAX_OPERATORS
            )));
    }
    Ok(())
}

fn check_depth(file: FileId, at: usize, depth: usize) -> Result<(), Diagnostic> {
    if depth > MAX_NESTING {
        return Err(Diagnostic::error("E0005", "expression nested too deeply")
            .at(
                Span::new(file, at, at + 1),
                format!("nesting passes {MAX_NESTING} levels here"),
            )
            .help("split the expression with `let` definitions"));
    }
    Ok(())
}

fn closer(open: u8) -> char {
    match open {
        b'(' => ')',
        b'[' => ']',
        _ => '}',
    }
}

fn bracket_name(open: u8) -> &'static str {
    match open {
        b'(' => "group",
        b'[' => "list",
        _ => "block",
    }
}
