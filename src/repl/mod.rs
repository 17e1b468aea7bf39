//! The REPL: a session over the same front end and runtime as `reach run`.
//!
//! A [`Session`] holds what was typed or loaded as a list of item chunks,
//! each remembered with where it came from (`<repl:3>`, `maze.reach`).
//! Every change is checked as one script made of all the chunks, so an
//! item typed at the prompt may use any other, and diagnostics are mapped
//! back to the input or file they point into: the same located messages
//! `reach check` prints. A change that does not check is refused and the
//! session keeps its last good state, so the session always has a spec.
//! Beside the script the session keeps live state: one env being stepped
//! by hand ([`live`]) and the learners (with their planners) trained by
//! `:train` or loaded from checkpoints ([`agents`]).
//!
//! This module and its children never touch the terminal: input is a line
//! of text, output a [`Reply`]. The one exception is [`terminal`], the
//! rustyline frontend that `reach repl` runs; `--script` and the tests
//! drive the session through [`transcript`].

mod agents;
mod commands;
mod draw;
mod input;
mod live;
pub mod terminal;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

pub use input::{complete, needs_more, transcript, Pending, COMMANDS, CONTINUED, PROMPT};

use crate::check::{self, Checked, DiskLoader, Shown};
use crate::diag::{codes, render, render_human, render_json, ColorMode, Diagnostic, Format};
use crate::span::{FileId, SourceMap, Span};
use crate::spec::{self, Spec};
use crate::syntax::ast;

/// How a session presents itself.
#[derive(Clone, Debug)]
pub struct Config {
    /// Colour in diagnostics.
    pub color: bool,
    /// Diagnostics as JSON, one object a line (as `reach check --message-format json`).
    pub json: bool,
    /// Progress bars on stderr during `:train` and `:run`.
    pub progress: bool,
    /// Where relative paths (`:load`, `-o`, `use "./x.reach"`) resolve.
    pub base_dir: PathBuf,
}

impl Default for Config {
    fn default() -> Config {
        Config {
            color: false,
            json: false,
            progress: false,
            base_dir: PathBuf::from("."),
        }
    }
}

/// What one input produced.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Reply {
    /// Everything to show, diagnostics included; ends in a newline unless empty.
    pub text: String,
    /// The input failed (a diagnostic, an unknown command, a runtime fault).
    pub failed: bool,
    /// `:quit`.
    pub quit: bool,
    /// Faults to show after `text`, rendered by the session as it presents
    /// diagnostics (human or JSON) before the reply leaves it.
    faults: Vec<Diagnostic>,
}

impl Reply {
    fn ok(text: impl Into<String>) -> Reply {
        Reply {
            text: with_newline(text.into()),
            ..Reply::default()
        }
    }

    fn error(text: impl Into<String>) -> Reply {
        Reply {
            text: with_newline(text.into()),
            failed: true,
            ..Reply::default()
        }
    }

    /// A failed input: `fault`, shown as every diagnostic is.
    fn fault(fault: Diagnostic) -> Reply {
        Reply {
            failed: true,
            faults: vec![fault],
            ..Reply::default()
        }
    }

    /// A failed input that showed `text` before `fault` (a partial run).
    fn fault_after(text: impl Into<String>, fault: Diagnostic) -> Reply {
        Reply::faults_after(text, vec![fault])
    }

    /// A failed input that showed `text` before `faults`.
    fn faults_after(text: impl Into<String>, faults: Vec<Diagnostic>) -> Reply {
        Reply {
            text: with_newline(text.into()),
            failed: true,
            faults,
            quit: false,
        }
    }
}

/// A file the session cannot read.
fn cannot_read(path: &Path, e: std::io::Error) -> Reply {
    Reply::fault(Diagnostic::error(
        codes::CANNOT_READ,
        format!("cannot read `{}`: {e}", path.display()),
    ))
}

fn with_newline(mut text: String) -> String {
    if !text.is_empty() && !text.ends_with('\n') {
        text.push('\n');
    }
    text
}

/// A piece of source text: an input typed at the prompt or a loaded file.
#[derive(Clone, Debug)]
struct Origin {
    name: String,
    text: String,
    /// The file it was read from (`None` for inputs).
    path: Option<PathBuf>,
}

/// One item of the session: a byte range of an origin.
#[derive(Clone, Debug)]
struct Chunk {
    origin: usize,
    start: usize,
    end: usize,
    /// Text put before it in the script (the REPL's own `let` for expressions).
    prefix: &'static str,
    /// The name it defines (`None` for `use`).
    name: Option<String>,
}

/// The name the REPL gives an expression to check it as a `let`.
const PROBE: &str = "__repl_it";
const PROBE_PREFIX: &str = "let __repl_it = ";

/// The session script assembled from chunks, with where each chunk starts.
struct Assembled {
    text: String,
    starts: Vec<usize>,
}

/// A session: the script so far, the live env and the trained agents.
pub struct Session {
    config: Config,
    interrupt: Arc<AtomicBool>,
    origins: Vec<Origin>,
    chunks: Vec<Chunk>,
    /// Files `:load`ed, in order, for `:reload`.
    files: Vec<PathBuf>,
    inputs: usize,
    checked: Checked,
    spec: Spec,
    live: Option<live::Live>,
    agents: BTreeMap<String, agents::TrainedAgent>,
}

impl Session {
    pub fn new(config: Config) -> Session {
        let checked = check::check_source(&root_name(&config.base_dir), "", &DiskLoader);
        let spec = checked.spec.clone().unwrap_or_else(|| Spec::empty(""));
        Session {
            config,
            interrupt: Arc::new(AtomicBool::new(false)),
            origins: Vec::new(),
            chunks: Vec::new(),
            files: Vec::new(),
            inputs: 0,
            checked,
            spec,
            live: None,
            agents: BTreeMap::new(),
        }
    }

    /// The flag a frontend sets to cancel the running command (Ctrl-C):
    /// training stops at its next env step.
    pub fn interrupt_flag(&self) -> Arc<AtomicBool> {
        self.interrupt.clone()
    }

    /// Names worth completing: the session's items and the registry's components.
    pub fn names(&self) -> Vec<String> {
        let mut names: Vec<String> = self.checked.names.keys().cloned().collect();
        names.extend(
            crate::registry::Registry::get()
                .components
                .iter()
                .map(|c| c.name.to_string()),
        );
        names.sort();
        names.dedup();
        names
    }

    /// Evaluate one input: a `:command`, items to define, or an expression.
    pub fn eval(&mut self, input: &str) -> Reply {
        let reply = self.eval_input(input);
        self.present(reply)
    }

    /// Render a reply's faults into its text, in the session's format.
    fn present(&self, mut reply: Reply) -> Reply {
        if reply.faults.is_empty() {
            return reply;
        }
        let format = if self.config.json {
            Format::Json
        } else if self.config.color {
            Format::Human(ColorMode::Always)
        } else {
            Format::Human(ColorMode::Never)
        };
        let faults = std::mem::take(&mut reply.faults);
        reply.text.push_str(&render(&SourceMap::default(), &faults, format));
        reply
    }

    fn eval_input(&mut self, input: &str) -> Reply {
        self.interrupt.store(false, Ordering::Relaxed);
        let trimmed = input.trim();
        if trimmed.is_empty() {
            return Reply::default();
        }
        if trimmed.starts_with(':') {
            return self.command(trimmed);
        }
        self.inputs += 1;
        let origin = Origin {
            name: format!("<repl:{}>", self.inputs),
            text: input.to_string(),
            path: None,
        };
        self.define(origin)
    }

    /// Load a file into the session (`reach repl FILE`, `:load FILE`).
    pub fn load(&mut self, path: &Path) -> Reply {
        let reply = self.load_file(path);
        self.present(reply)
    }

    fn load_file(&mut self, path: &Path) -> Reply {
        let full = self.resolve(path);
        let text = match crate::check::read_source(&full) {
            Ok(bytes) => match String::from_utf8(bytes) {
                Ok(text) => text,
                Err(_) => {
                    return Reply::fault(Diagnostic::error(
                        "E0103",
                        format!("`{}` is not UTF-8 text", path.display()),
                    ))
                }
            },
            Err(e) => return cannot_read(path, e),
        };
        let origin = Origin {
            name: path.display().to_string(),
            text,
            path: Some(full.clone()),
        };
        let reply = self.define(origin);
        if !reply.failed && !self.files.contains(&full) {
            self.files.push(full);
        }
        reply
    }

    /// The file the item `name` of the session was read from (`None` when
    /// it was typed at the prompt).
    fn file_of(&self, name: &str) -> Option<&Path> {
        let chunk = self.chunks.iter().find(|c| c.name.as_deref() == Some(name))?;
        self.origins[chunk.origin].path.as_deref()
    }

    fn resolve(&self, path: &Path) -> PathBuf {
        if path.is_absolute() {
            path.to_path_buf()
        } else {
            self.config.base_dir.join(path)
        }
    }

    /// Split `origin` into items, put them in place of same-named ones,
    /// check, and keep the result if it has no errors.
    fn define(&mut self, origin: Origin) -> Reply {
        let origin_index = self.origins.len();
        self.origins.push(origin);
        let text = self.origins[origin_index].text.clone();
        let parsed = crate::syntax::parse(FileId(0), &text);
        if !parsed.diagnostics.is_empty() && !starts_like_an_item(&text) {
            // not items: perhaps an expression
            let probe = crate::syntax::parse(FileId(0), &format!("{PROBE_PREFIX}{text}"));
            if probe.diagnostics.is_empty() && probe.module.items.len() == 1 {
                return self.expression(origin_index, false);
            }
        }
        let new: Vec<Chunk> = if parsed.diagnostics.is_empty() {
            chunks_of(origin_index, &text, &parsed.module.items)
        } else {
            // the checker reports the syntax errors, located
            vec![Chunk {
                origin: origin_index,
                start: 0,
                end: text.len(),
                prefix: "",
                name: None,
            }]
        };
        if new.is_empty() {
            return Reply::default();
        }
        let mut notes = Vec::new();
        let mut chunks: Vec<Chunk> = Vec::with_capacity(self.chunks.len() + new.len());
        for old in &self.chunks {
            let replaced = old
                .name
                .as_ref()
                .is_some_and(|n| new.iter().any(|c| c.name.as_ref() == Some(n)));
            let same_use = old.name.is_none()
                && new
                    .iter()
                    .any(|c| c.name.is_none() && self.chunk_text(c).trim() == self.chunk_text(old).trim());
            if replaced {
                let name = old.name.clone().unwrap_or_default();
                notes.push(format!(
                    "note: `{name}` redefined (it was defined in {})",
                    self.origins[old.origin].name
                ));
            } else if !same_use {
                chunks.push(old.clone());
            }
        }
        chunks.extend(new.iter().cloned());
        self.commit(chunks, &new, notes)
    }

    /// Check `chunks`; keep them if they check. `new` are the chunks this
    /// change adds (for the summary).
    fn commit(&mut self, chunks: Vec<Chunk>, new: &[Chunk], notes: Vec<String>) -> Reply {
        let assembled = self.assemble(&chunks);
        let checked = check::check_source(&root_name(&self.config.base_dir), &assembled.text, &DiskLoader);
        let mut out = self.render(&checked, &chunks, &assembled);
        let Some(spec) = checked.spec.clone() else {
            let in_new = checked.diagnostics.iter().filter(|d| d.is_error()).any(|d| {
                d.primary_span().is_some_and(|s| {
                    s.file != FileId(0)
                        || self
                            .chunk_at(&assembled, &chunks, s)
                            .is_some_and(|k| new.iter().any(|c| same_chunk(c, &chunks[k])))
                })
            });
            if !in_new {
                out.push_str(
                    "note: these errors are in earlier definitions that depend on what was redefined; \
                     nothing was changed (redefine them together in one input)\n",
                );
            } else {
                out.push_str("note: nothing was changed\n");
            }
            return Reply::error(out);
        };
        for note in notes {
            out.push_str(&note);
            out.push('\n');
        }
        for chunk in new {
            if let Some(name) = &chunk.name {
                out.push_str(&describe_item(&spec, &checked, name));
                out.push('\n');
            }
        }
        // what new `use`s brought into scope
        if new.iter().any(|c| c.name.is_none()) {
            let defined: Vec<&str> = chunks.iter().filter_map(|c| c.name.as_deref()).collect();
            let imported: Vec<String> = checked
                .names
                .iter()
                .filter(|(n, _)| !self.checked.names.contains_key(*n) && !defined.contains(&n.as_str()))
                .map(|(n, id)| format!("`{n}` ({id})"))
                .collect();
            if !imported.is_empty() {
                out.push_str(&format!("imported {}\n", imported.join(", ")));
            }
        }
        self.chunks = chunks;
        self.checked = checked;
        self.spec = spec;
        out.push_str(&self.keep_compatible());
        Reply::ok(out)
    }

    /// An expression (or `:type EXPR`): check it in the session's scope and show it.
    fn expression(&mut self, origin: usize, type_only: bool) -> Reply {
        let text = self.origins[origin].text.clone();
        let mut chunks = self.chunks.clone();
        chunks.push(Chunk {
            origin,
            start: 0,
            end: text.len(),
            prefix: PROBE_PREFIX,
            name: Some(PROBE.to_string()),
        });
        let assembled = self.assemble(&chunks);
        let (checked, shown) =
            check::check_source_showing(&root_name(&self.config.base_dir), &assembled.text, PROBE, &DiskLoader);
        let out = self.render(&checked, &chunks, &assembled);
        match shown {
            Some(shown) if checked.error_count() == 0 => {
                let (value, ty) = show(&shown, &self.spec);
                let line = if type_only {
                    format!("{} : {ty}", text.trim())
                } else {
                    format!("{value} : {ty}")
                };
                Reply::ok(format!("{out}{line}"))
            }
            _ => Reply::error(out),
        }
    }

    fn chunk_text(&self, c: &Chunk) -> &str {
        self.origins[c.origin].text.get(c.start..c.end).unwrap_or("")
    }

    fn assemble(&self, chunks: &[Chunk]) -> Assembled {
        let mut text = String::new();
        let mut starts = Vec::with_capacity(chunks.len());
        for c in chunks {
            starts.push(text.len());
            text.push_str(c.prefix);
            text.push_str(self.chunk_text(c));
            text.push('\n');
        }
        Assembled { text, starts }
    }

    /// The chunk a span of the assembled script falls in.
    fn chunk_at(&self, assembled: &Assembled, chunks: &[Chunk], span: Span) -> Option<usize> {
        if chunks.is_empty() {
            return None;
        }
        let pos = span.start as usize;
        Some(match assembled.starts.binary_search(&pos) {
            Ok(k) => k,
            Err(k) => k.saturating_sub(1),
        })
    }

    /// Render diagnostics of a check of the assembled script, each span
    /// moved into the input or file it came from.
    fn render(&self, checked: &Checked, chunks: &[Chunk], assembled: &Assembled) -> String {
        if checked.diagnostics.is_empty() {
            return String::new();
        }
        let mut sources = SourceMap::default();
        for o in &self.origins {
            sources.add(o.name.clone(), o.text.clone());
        }
        let offset = self.origins.len() as u32;
        let mut others = Vec::new();
        for (id, file) in checked.sources.files() {
            if id != FileId(0) {
                others.push(sources.add(file.name.clone(), file.text.clone()));
            }
        }
        let move_span = |s: Span| -> Span {
            if s.file != FileId(0) {
                return Span {
                    file: FileId(offset + s.file.0 - 1),
                    ..s
                };
            }
            let Some(k) = self.chunk_at(assembled, chunks, s) else {
                return s;
            };
            let c = &chunks[k];
            let base = assembled.starts[k] + c.prefix.len();
            let map = |p: u32| -> usize {
                let p = (p as usize).saturating_sub(base);
                (c.start + p).min(c.end)
            };
            Span::new(FileId(c.origin as u32), map(s.start), map(s.end))
        };
        let diagnostics: Vec<Diagnostic> = checked
            .diagnostics
            .iter()
            .map(|d| {
                let mut d = d.clone();
                for l in &mut d.labels {
                    l.span = move_span(l.span);
                }
                d
            })
            .collect();
        if self.config.json {
            return render_json(&sources, &diagnostics);
        }
        let color = if self.config.color {
            ColorMode::Always
        } else {
            ColorMode::Never
        };
        render_human(&sources, &diagnostics, color)
    }

    /// After a change: drop the live env and trained agents whose
    /// definitions changed; say so.
    fn keep_compatible(&mut self) -> String {
        let mut out = String::new();
        if let Some(l) = &self.live {
            if live::footprint(&self.spec, &l.env_id, l.rewards_id.as_deref()) != l.footprint {
                out.push_str(&format!(
                    "note: env `{}` changed; the live env was closed (`:env {}` opens it again)\n",
                    l.name, l.name
                ));
                self.live = None;
            }
        }
        let spec = &self.spec;
        let stale: Vec<String> = self
            .agents
            .iter()
            .filter(|(_, a)| a.footprint(spec) != a.footprint)
            .map(|(n, _)| n.clone())
            .collect();
        for name in stale {
            self.agents.remove(&name);
            out.push_str(&format!(
                "note: agent `{name}` or its env changed; its trained learner was dropped\n"
            ));
        }
        out
    }

    /// The spec id of a name the session can use (its items and imports).
    fn id_of(&self, name: &str) -> Option<&str> {
        self.checked.names.get(name).map(String::as_str)
    }

    /// "unknown env `x`; did you mean `y`?" over the names of one kind.
    fn unknown(&self, what: &str, name: &str, known: &[&String]) -> Reply {
        let hint = crate::diag::did_you_mean(name, known.iter().map(|s| s.as_str()));
        let list = if known.is_empty() {
            format!("the session has no {what}")
        } else {
            format!("the session's: {}", crate::diag::one_of(known))
        };
        // the name is there, but of another kind
        let other = self.checked.names.get(name).and_then(|id| {
            let s = &self.spec;
            [
                ("a maze", s.mazes.contains_key(id)),
                ("a road", s.roads.contains_key(id)),
                ("an arena", s.arenas.contains_key(id)),
                ("a table", s.tables.contains_key(id)),
                ("an env", s.envs.contains_key(id)),
                ("a rewards block", s.rewards.contains_key(id)),
                ("an agent", s.agents.contains_key(id)),
                ("an experiment", s.experiments.contains_key(id)),
            ]
            .into_iter()
            .find_map(|(kind, here)| here.then_some(kind))
        });
        let is = other.map(|kind| format!(": `{name}` is {kind}")).unwrap_or_default();
        Reply::fault(
            Diagnostic::error(codes::UNKNOWN_NAME, format!("no {what} named `{name}`{is}"))
                .maybe_help(hint)
                .note(list),
        )
    }

    /// Names of the session's items whose spec id is in `map`.
    fn names_in<T>(&self, map: &BTreeMap<String, T>) -> Vec<&String> {
        self.checked
            .names
            .iter()
            .filter(|(_, id)| map.contains_key(*id))
            .map(|(n, _)| n)
            .collect()
    }

    /// `:reload`: read every loaded file again; changed ones replace their items.
    fn reload(&mut self) -> Reply {
        if self.files.is_empty() {
            return Reply::fault(
                Diagnostic::error(codes::NOT_READY, "no file has been loaded").help("`:load FILE` loads one"),
            );
        }
        let mut chunks = self.chunks.clone();
        let mut new = Vec::new();
        let mut changed = Vec::new();
        for path in self.files.clone() {
            let text = match crate::check::read_source(&path).and_then(|b| {
                String::from_utf8(b).map_err(|_| std::io::Error::new(std::io::ErrorKind::InvalidData, "not UTF-8 text"))
            }) {
                Ok(t) => t,
                Err(e) => return cannot_read(&path, e),
            };
            let from_file: Vec<usize> = (0..self.origins.len())
                .filter(|&k| self.origins[k].path.as_ref() == Some(&path))
                .collect();
            let current = from_file.last().map(|&k| self.origins[k].text.as_str());
            if current == Some(text.as_str()) {
                continue;
            }
            let name = from_file
                .last()
                .map(|&k| self.origins[k].name.clone())
                .unwrap_or_else(|| path.display().to_string());
            changed.push(name.clone());
            let origin = self.origins.len();
            self.origins.push(Origin {
                name,
                text: text.clone(),
                path: Some(path.clone()),
            });
            let parsed = crate::syntax::parse(FileId(0), &text);
            let fresh = if parsed.diagnostics.is_empty() {
                chunks_of(origin, &text, &parsed.module.items)
            } else {
                vec![Chunk {
                    origin,
                    start: 0,
                    end: text.len(),
                    prefix: "",
                    name: None,
                }]
            };
            // the file's items (and what it now defines) are replaced
            chunks.retain(|c| {
                !from_file.contains(&c.origin)
                    && !c
                        .name
                        .as_ref()
                        .is_some_and(|n| fresh.iter().any(|f| f.name.as_ref() == Some(n)))
            });
            chunks.extend(fresh.iter().cloned());
            new.extend(fresh);
        }
        if changed.is_empty() {
            return Reply::ok("no loaded file changed");
        }
        let mut reply = self.commit(chunks, &new, Vec::new());
        if !reply.failed {
            reply.text = format!("reloaded {}\n{}", crate::diag::one_of(&changed), reply.text);
        }
        reply
    }
}

fn same_chunk(a: &Chunk, b: &Chunk) -> bool {
    a.origin == b.origin && a.start == b.start && a.end == b.end
}

/// Whether text begins with an item keyword (or a doc comment), so that
/// its parse errors are the ones to show.
fn starts_like_an_item(text: &str) -> bool {
    let code = text
        .lines()
        .map(str::trim)
        .find(|l| !l.is_empty() && (!l.starts_with("//") || l.starts_with("///")));
    let Some(code) = code else {
        return true;
    };
    if code.starts_with("///") {
        return true;
    }
    let word: String = code.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
    let rest = code[word.len()..].trim_start();
    // `maze x {`, `let x =`, `use std`: an item; `maze` alone is a name
    matches!(
        word.as_str(),
        "use" | "let" | "maze" | "road" | "arena" | "table" | "env" | "rewards" | "agent" | "experiment"
    ) && rest.starts_with(|c: char| c.is_alphabetic() || c == '_' || c == '"')
}

/// Items of one origin as chunks: item k runs from the end of item k − 1
/// (so its doc comment comes along) to its own end.
fn chunks_of(origin: usize, text: &str, items: &[ast::Item]) -> Vec<Chunk> {
    let mut out = Vec::with_capacity(items.len());
    let mut from = 0;
    for item in items {
        let end = (item.span.end as usize).min(text.len());
        out.push(Chunk {
            origin,
            start: from.min(end),
            end,
            prefix: "",
            name: item.name().map(|n| n.name.clone()),
        });
        from = end;
    }
    out
}

/// The script name the session is checked under: relative `use`s resolve
/// against `base_dir`.
fn root_name(base_dir: &Path) -> String {
    base_dir.join("<repl>").display().to_string()
}

/// One line about a defined item: "maze `tiny`: 6 x 5 tiles, 1 start, 1 goal".
fn describe_item(spec: &Spec, checked: &Checked, name: &str) -> String {
    let Some(id) = checked.names.get(name) else {
        return format!("let `{name}` (expanded where it is used)");
    };
    if let Some(m) = spec.mazes.get(id) {
        let kind = match m.layout {
            spec::Layout::Blocks { .. } => "block",
            spec::Layout::Walls { .. } => "thin-wall",
        };
        return format!(
            "maze `{name}`: {} x {} tiles ({kind}), {} start{}, {} goal{}",
            m.width,
            m.height,
            m.starts.len(),
            plural(m.starts.len()),
            m.goals.len(),
            plural(m.goals.len())
        );
    }
    if let Some(r) = spec.roads.get(id) {
        return format!(
            "road `{name}`: {} nodes, {} directed edges",
            r.nodes.len(),
            r.edges.len()
        );
    }
    if spec.arenas.contains_key(id) {
        return format!("arena `{name}`");
    }
    if let Some(t) = spec.tables.get(id) {
        return format!(
            "table `{name}`: {} polygons, {} start(s), ball radius {}",
            t.polygons.len(),
            t.starts.len(),
            t.ball
        );
    }
    if let Some(e) = spec.envs.get(id) {
        let world = match e.kind.params.get("world") {
            Some(spec::Value::Ref(w)) => format!(" in `{w}`"),
            _ => String::new(),
        };
        return format!("env `{name}`: {}{world}", e.kind.name);
    }
    if let Some(r) = spec.rewards.get(id) {
        return format!(
            "rewards `{name}`: {} rule{}{}",
            r.rules.len(),
            plural(r.rules.len()),
            if r.each_step.is_empty() {
                ""
            } else {
                " and an `each step` formula"
            }
        );
    }
    if let Some(a) = spec.agents.get(id) {
        let mut stages = Vec::new();
        if let Some(p) = a.policy.as_ref().or(a.navigator.as_ref()) {
            stages.push(p.name.clone());
        }
        if let Some(p) = &a.pretrain {
            stages.push(format!("pretrained {} episodes in `{}`", p.episodes, p.env));
        }
        if let Some(p) = &a.planner {
            stages.push(format!("planner {}", p.name));
        }
        if let Some(o) = &a.order {
            stages.push(format!("order {}", o.name));
        }
        return format!("agent `{name}`: {}", stages.join(", "));
    }
    if let Some(x) = spec.experiments.get(id) {
        return format!(
            "experiment `{name}`: {} agent{} in `{}`, {} seed{}, {} steps",
            x.agents.len(),
            plural(x.agents.len()),
            x.env,
            x.seeds.len(),
            plural(x.seeds.len()),
            x.budget_steps
        );
    }
    format!("`{name}`")
}

/// `1 node`, `3 nodes`.
fn counted(n: usize, word: &str) -> String {
    format!("{n} {word}{}", plural(n))
}

fn plural(n: usize) -> &'static str {
    if n == 1 {
        ""
    } else {
        "s"
    }
}

/// A value as the language writes it, and its type.
fn show(shown: &Shown, spec: &Spec) -> (String, String) {
    match shown {
        Shown::Item { kind, id } => {
            let detail = match spec.mazes.get(id) {
                Some(m) => format!(" ({} x {} tiles)", m.width, m.height),
                None => String::new(),
            };
            (id.clone(), format!("{kind}{detail}"))
        }
        Shown::Int(n) => (n.to_string(), "integer".into()),
        Shown::Float(x) => (number(*x), "number".into()),
        Shown::Component { family, component } => (component_text(component), format!("{family} `{}`", component.name)),
        Shown::Value { what, value } => (value_text(value), what.trim_start_matches("a ").to_string()),
        Shown::List(items) => {
            let parts: Vec<(String, String)> = items.iter().map(|s| show(s, spec)).collect();
            let mut types: Vec<&str> = parts.iter().map(|(_, t)| t.as_str()).collect();
            types.dedup();
            let ty = match types.as_slice() {
                [] => "empty list".to_string(),
                [one] => format!("list of {one}"),
                _ => "list".to_string(),
            };
            let values: Vec<&str> = parts.iter().map(|(v, _)| v.as_str()).collect();
            (format!("[{}]", values.join(", ")), ty)
        }
    }
}

/// A float as the language writes it: always with a point or exponent.
fn number(x: f64) -> String {
    let s = format!("{x}");
    if s.contains(['.', 'e', 'i', 'N']) {
        s
    } else {
        format!("{s}.0")
    }
}

fn component_text(c: &spec::Component) -> String {
    if c.params.is_empty() {
        return c.name.clone();
    }
    let args: Vec<String> = c
        .params
        .iter()
        .map(|(k, v)| format!("{k}: {}", value_text(v)))
        .collect();
    format!("{}({})", c.name, args.join(", "))
}

fn value_text(v: &spec::Value) -> String {
    use spec::Value;
    match v {
        Value::Int(n) => n.to_string(),
        Value::Float(x) => number(*x),
        Value::Bool(b) => b.to_string(),
        Value::Str(s) => format!("{s:?}"),
        Value::Point(x, y) => format!("({}, {})", short(*x), short(*y)),
        Value::List(items) => format!("[{}]", items.iter().map(value_text).collect::<Vec<_>>().join(", ")),
        Value::Range(a, b) => format!("{}..{}", short(*a), short(*b)),
        Value::Count(n, unit) => format!(
            "{n} {}",
            match unit {
                spec::Unit::Steps => "steps",
                spec::Unit::Episodes => "episodes",
            }
        ),
        Value::Word(w) => w.clone(),
        Value::Call(c) => component_text(c),
        Value::Ref(id) => id.clone(),
    }
}

/// A coordinate without a needless `.0`.
fn short(x: f64) -> String {
    format!("{x}")
}
