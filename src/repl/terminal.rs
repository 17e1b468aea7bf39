//! The terminal frontend of `reach repl`: rustyline for editing, history
//! and completion, a Ctrl-C handler for running commands, and the
//! `--script` runner. The only file of the REPL that knows a terminal;
//! everything it shows comes from a [`Session`].

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;

use rustyline::completion::Completer;
use rustyline::error::ReadlineError;
use rustyline::highlight::Highlighter;
use rustyline::hint::Hinter;
use rustyline::history::DefaultHistory;
use rustyline::validate::Validator;
use rustyline::{Context, Editor, Helper};

use super::{complete, transcript, Config, Pending, Session};
use crate::diag::{codes, render, ColorMode, Diagnostic, Format};
use crate::span::SourceMap;

/// Completion from the session's names.
struct ReplHelper {
    names: Vec<String>,
}

impl Completer for ReplHelper {
    type Candidate = String;

    fn complete(&self, line: &str, pos: usize, _: &Context<'_>) -> rustyline::Result<(usize, Vec<String>)> {
        Ok(complete(line, pos, &self.names))
    }
}

impl Hinter for ReplHelper {
    type Hint = String;
}

impl Highlighter for ReplHelper {}

/// Every line is accepted as typed: an open input continues through
/// [`Pending`], one `readline` per line, so each continued line gets the
/// `  ...> ` prompt. (rustyline's `ValidationResult::Incomplete` would go on
/// in the same buffer with no prompt at all, and a highlighter that drew one
/// would put the cursor where rustyline's layout, computed from the plain
/// text, does not expect it.)
impl Validator for ReplHelper {}

impl Helper for ReplHelper {}

/// Where history is kept: `$REACH_HISTORY`, else
/// `$XDG_STATE_HOME/reach/history`, else `~/.local/state/reach/history`.
pub fn history_path() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("REACH_HISTORY").filter(|p| !p.is_empty()) {
        return Some(PathBuf::from(p));
    }
    let state = std::env::var_os("XDG_STATE_HOME")
        .filter(|p| !p.is_empty())
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| Path::new(&h).join(".local").join("state")))?;
    Some(state.join("reach").join("history"))
}

/// How diagnostics are shown: `--message-format` and `--color`.
#[derive(Clone, Copy, Debug, Default)]
pub struct Style {
    pub json: bool,
    /// `None`: colour on a terminal (interactive) or never (`--script`).
    pub color: Option<bool>,
}

impl Style {
    /// Print a fault of the frontend itself on stderr, as the session shows its own.
    fn fail(&self, fault: Diagnostic) {
        let format = if self.json {
            Format::Json
        } else if self.color.unwrap_or_else(|| std::io::stderr().is_terminal()) {
            Format::Human(ColorMode::Always)
        } else {
            Format::Human(ColorMode::Never)
        };
        let text = render(&SourceMap::default(), &[fault], format);
        let _ = std::io::stderr().lock().write_all(text.as_bytes());
    }
}

/// `reach repl [FILE]`: the interactive loop. Returns the exit code.
/// Input piped in (not a terminal) runs as a transcript: every input is
/// evaluated, an unfinished last one (an open bracket at the end) is an
/// error like any other, and the exit code is 1 if any input failed.
pub fn interactive(file: Option<&Path>, style: Style) -> i32 {
    if !std::io::stdin().is_terminal() {
        return piped(file, style);
    }
    let color = style.color.unwrap_or_else(|| std::io::stdout().is_terminal());
    let mut session = Session::new(Config {
        color,
        json: style.json,
        progress: std::io::stderr().is_terminal(),
        base_dir: PathBuf::from("."),
    });
    let flag = session.interrupt_flag();
    // While a command runs the terminal is in cooked mode and Ctrl-C is
    // SIGINT: it asks the command to stop. (At the prompt rustyline reads
    // Ctrl-C as a key.)
    if let Err(e) = ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed)) {
        crate::errln!("warning: Ctrl-C will not cancel commands: {e}");
    }
    let mut editor: Editor<ReplHelper, DefaultHistory> = match Editor::new() {
        Ok(e) => e,
        Err(e) => {
            style.fail(Diagnostic::error(
                codes::TERMINAL,
                format!("cannot start the line editor: {e}"),
            ));
            return 2;
        }
    };
    editor.set_helper(Some(ReplHelper { names: session.names() }));
    let history = history_path();
    if let Some(path) = &history {
        // a missing history file is the first session
        let _ = editor.load_history(path);
    }
    crate::outln!(
        "reach {} — `:help` for commands, Ctrl-D to quit",
        env!("CARGO_PKG_VERSION")
    );
    if let Some(file) = file {
        crate::out!("{}", session.load(file).text);
    }
    let mut pending = Pending::default();
    loop {
        if let Some(h) = editor.helper_mut() {
            h.names = session.names();
        }
        let input = match editor.readline(pending.prompt()) {
            Ok(line) => {
                if pending.is_empty() && line.trim().is_empty() {
                    continue;
                }
                match pending.push(&line) {
                    Some(input) => input,
                    None => continue,
                }
            }
            Err(ReadlineError::Interrupted) => {
                // Ctrl-C at a prompt: drop the input, continued lines and all
                pending.clear();
                continue;
            }
            Err(ReadlineError::Eof) => match pending.take() {
                // Ctrl-D inside an input: evaluate it as it stands (it says
                // what is still open), then a new prompt
                Some(input) => input,
                None => break,
            },
            Err(e) => {
                style.fail(Diagnostic::error(codes::TERMINAL, format!("cannot read the line: {e}")));
                break;
            }
        };
        // the whole input is one history entry
        let _ = editor.add_history_entry(input.as_str());
        let reply = session.eval(&input);
        crate::out!("{}", reply.text);
        let _ = std::io::stdout().flush();
        if reply.quit {
            break;
        }
    }
    if let Some(path) = &history {
        if let Some(dir) = path.parent() {
            let _ = std::fs::create_dir_all(dir);
        }
        if let Err(e) = editor.save_history(path) {
            crate::errln!("warning: cannot save history to {}: {e}", path.display());
        }
    }
    0
}

/// `reach repl [FILE] < INPUT`: stdin read to its end and run as
/// [`script`] runs a transcript, the replies on stdout.
fn piped(file: Option<&Path>, style: Style) -> i32 {
    use std::io::Read;
    let mut bytes = Vec::new();
    let limit = crate::check::MAX_SOURCE_BYTES;
    if let Err(e) = std::io::stdin().lock().take(limit + 1).read_to_end(&mut bytes) {
        style.fail(Diagnostic::error(codes::CANNOT_READ, format!("cannot read stdin: {e}")));
        return 2;
    }
    if bytes.len() as u64 > limit {
        style.fail(Diagnostic::error(
            codes::CANNOT_READ,
            format!("stdin holds more than the {} MiB a REPL input may have", limit >> 20),
        ));
        return 2;
    }
    let Ok(text) = String::from_utf8(bytes) else {
        style.fail(Diagnostic::error("E0103", "stdin is not UTF-8 text"));
        return 2;
    };
    run_transcript(style, file, &text)
}

/// Load `file`, run `text` as a transcript in a new session and print it;
/// 0, or 1 if an input failed.
fn run_transcript(style: Style, file: Option<&Path>, text: &str) -> i32 {
    let session = &mut Session::new(Config {
        color: style.color.unwrap_or(false),
        json: style.json,
        ..Config::default()
    });
    let mut out = String::new();
    let mut ok = true;
    if let Some(file) = file {
        let reply = session.load(file);
        ok &= !reply.failed;
        out.push_str(&reply.text);
    }
    let (text, all_ok) = transcript(session, text);
    out.push_str(&text);
    let mut stdout = std::io::stdout().lock();
    if stdout.write_all(out.as_bytes()).is_err() {
        return 2;
    }
    if ok && all_ok {
        0
    } else {
        1
    }
}

/// `reach repl [FILE] --script SCRIPT`: the transcript on stdout; exit 1 if
/// an input failed, 2 if the script cannot be read.
pub fn script(file: Option<&Path>, script: &Path, style: Style) -> i32 {
    let text = match std::fs::read_to_string(script) {
        Ok(t) => t,
        Err(e) => {
            style.fail(Diagnostic::error(
                codes::CANNOT_READ,
                format!("cannot read `{}`: {e}", script.display()),
            ));
            return 2;
        }
    };
    run_transcript(style, file, &text)
}
