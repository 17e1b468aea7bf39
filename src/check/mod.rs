//! The checker: AST → [`Spec`], or located diagnostics.
//!
//! Checking happens in three passes over every loaded module:
//!
//! 1. [`load`]: read the root file and, transitively, every file and stdlib
//!    module it `use`s (import cycles, missing files and non-UTF-8 bytes are
//!    reported here), parse each, and build each module's scope.
//! 2. [`items`]: lower worlds (mazes, roads, arenas), then envs, rewards,
//!    agents and experiments, each against the [`Registry`] of component
//!    signatures, through the typed value checker in [`value`].
//! 3. Collect the items the root module defines, plus everything they refer
//!    to, into the [`Spec`].
//!
//! Errors accumulate: every item is checked even after others failed, and a
//! name whose definition failed to parse is not reported again as unknown.
//! The checker never touches the file system itself; it reads through a
//! [`Loader`].

mod inspect;
mod items;
mod load;
mod maps;
mod resources;
mod rewards;
mod spec_file;
mod value;
mod worlds;

use std::collections::{BTreeMap, BTreeSet, HashMap, HashSet};
use std::path::{Path, PathBuf};

/// The most points a sweep may have (each is a series on every seed).
pub const MAX_SWEEP_POINTS: u64 = 10_000;

pub use inspect::Shown;
pub use resources::{parse_size, resources, Limits, DEFAULT_MEMORY_LIMIT};
pub use spec_file::{check_spec_path, check_spec_text};

use crate::diag::Diagnostic;
use crate::registry::Registry;
use crate::span::{FileId, SourceMap, Span};
use crate::spec::{self, Spec};
use crate::syntax::ast::{self, DefKind};

/// Where module text comes from: the disk for the CLI, memory for tests and
/// embedding.
pub trait Loader: Sync {
    fn read(&self, path: &Path) -> std::io::Result<Vec<u8>>;
}

/// Reads files from the file system.
pub struct DiskLoader;

impl Loader for DiskLoader {
    fn read(&self, path: &Path) -> std::io::Result<Vec<u8>> {
        read_source(path)
    }
}

/// The largest script or spec reach reads (64 MiB): a source is text a
/// person wrote or a run compiled, never gigabytes.
pub const MAX_SOURCE_BYTES: u64 = 64 * 1024 * 1024;

/// Read a script or spec from disk: a regular file (not a device, a FIFO or
/// a directory, which could be read forever) of at most
/// [`MAX_SOURCE_BYTES`], refused before reading when larger.
pub fn read_source(path: &Path) -> std::io::Result<Vec<u8>> {
    use std::io::Read;
    let refuse = |why: String| std::io::Error::new(std::io::ErrorKind::InvalidInput, why);
    let file = std::fs::File::open(path)?;
    let meta = file.metadata()?;
    if !meta.is_file() {
        return Err(refuse("not a regular file".into()));
    }
    if meta.len() > MAX_SOURCE_BYTES {
        return Err(refuse(format!(
            "{} bytes is larger than the {} MiB a script or spec may have",
            meta.len(),
            MAX_SOURCE_BYTES >> 20
        )));
    }
    let mut bytes = Vec::new();
    file.take(MAX_SOURCE_BYTES + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > MAX_SOURCE_BYTES {
        return Err(refuse(format!(
            "it grew past the {} MiB a script or spec may have while being read",
            MAX_SOURCE_BYTES >> 20
        )));
    }
    Ok(bytes)
}

/// Files held in memory, keyed by path.
#[derive(Default)]
pub struct MemoryLoader {
    files: HashMap<PathBuf, Vec<u8>>,
}

impl MemoryLoader {
    pub fn new() -> MemoryLoader {
        MemoryLoader::default()
    }

    pub fn insert(&mut self, path: impl Into<PathBuf>, bytes: impl Into<Vec<u8>>) -> &mut MemoryLoader {
        self.files.insert(load::normalize(&path.into()), bytes.into());
        self
    }
}

impl Loader for MemoryLoader {
    fn read(&self, path: &Path) -> std::io::Result<Vec<u8>> {
        self.files
            .get(&load::normalize(path))
            .cloned()
            .ok_or_else(|| std::io::Error::new(std::io::ErrorKind::NotFound, "no such file"))
    }
}

/// The outcome of checking a script.
pub struct Checked {
    pub sources: SourceMap,
    pub diagnostics: Vec<Diagnostic>,
    /// Present exactly when there are no errors.
    pub spec: Option<Spec>,
    /// Every item name the root script can use — its own items and what it
    /// imports — with the item's spec id (`four_rooms` →
    /// `std::mazes::four_rooms`). Lets are not items and are not listed.
    pub names: BTreeMap<String, String>,
}

impl Checked {
    pub fn error_count(&self) -> usize {
        self.diagnostics.iter().filter(|d| d.is_error()).count()
    }
}

/// The root script could not be read at all (a usage error, not a script error).
#[derive(Debug)]
pub struct ReadError {
    pub path: PathBuf,
    pub error: std::io::Error,
}

impl std::fmt::Display for ReadError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "cannot read `{}`: {}", self.path.display(), self.error)
    }
}

impl std::error::Error for ReadError {}

/// Check the script at `path`, reading it and its imports through `loader`.
pub fn check_path(path: &Path, loader: &dyn Loader) -> Result<Checked, ReadError> {
    let bytes = loader.read(path).map_err(|error| ReadError {
        path: path.to_path_buf(),
        error,
    })?;
    Ok(check_bytes(&path.display().to_string(), path, bytes, loader))
}

/// Check a script held in memory; relative `use`s resolve against the
/// directory of `name`.
pub fn check_source(name: &str, text: &str, loader: &dyn Loader) -> Checked {
    check_bytes(name, Path::new(name), text.as_bytes().to_vec(), loader)
}

/// Check a script held in memory, as [`check_source`], and read the value
/// of its root `let probe` ([`Shown`]); `None` when the let's value does
/// not check (its errors are among the diagnostics).
pub fn check_source_showing(name: &str, text: &str, probe: &str, loader: &dyn Loader) -> (Checked, Option<Shown>) {
    check_bytes_showing(name, Path::new(name), text.as_bytes().to_vec(), loader, Some(probe))
}

/// Stack for the checker thread: lowering recurses over expressions, whose
/// size the parser bounds, and lets nest them further.
const CHECKER_STACK: usize = 256 * 1024 * 1024;

fn check_bytes(display: &str, path: &Path, bytes: Vec<u8>, loader: &dyn Loader) -> Checked {
    check_bytes_showing(display, path, bytes, loader, None).0
}

fn check_bytes_showing(
    display: &str,
    path: &Path,
    bytes: Vec<u8>,
    loader: &dyn Loader,
    probe: Option<&str>,
) -> (Checked, Option<Shown>) {
    std::thread::scope(|scope| {
        let run = || check_here(display, path, &bytes, loader, probe);
        match std::thread::Builder::new()
            .name("reach-checker".into())
            .stack_size(CHECKER_STACK)
            .spawn_scoped(scope, run)
        {
            Ok(handle) => handle.join().unwrap_or_else(|_| {
                let mut sources = SourceMap::default();
                let file = sources.add(display.to_string(), String::new());
                let checked = Checked {
                    sources,
                    diagnostics: vec![Diagnostic::error("E0999", "internal error: the checker crashed")
                        .at(Span::new(file, 0, 0), "while checking this file")
                        .help("this is a bug in reach; please report it with the script that caused it")],
                    spec: None,
                    names: BTreeMap::new(),
                };
                (checked, None)
            }),
            Err(_) => check_here(display, path, &bytes, loader, probe),
        }
    })
}

fn check_here(
    display: &str,
    path: &Path,
    bytes: &[u8],
    loader: &dyn Loader,
    probe: Option<&str>,
) -> (Checked, Option<Shown>) {
    let mut checker = Checker::new(loader);
    checker.load_root(display, path, bytes.to_vec());
    checker.check_items();
    let shown = probe.and_then(|p| checker.show_let(p));
    let spec = checker.collect_spec(display);
    let names = checker.root_names();
    let Checker { sources, mut diags, .. } = checker;
    // Source order: file by file in load order, then by position.
    diags.sort_by_key(|d| d.primary_span().map(|s| (s.file, s.start, s.end)));
    // (a probed let is read twice: once as an unused let, once for its value)
    let mut seen: Vec<Diagnostic> = Vec::with_capacity(diags.len());
    for d in diags {
        if probe.is_none() || !seen.contains(&d) {
            seen.push(d);
        }
    }
    let diags = seen;
    let has_errors = diags.iter().any(Diagnostic::is_error);
    let checked = Checked {
        sources,
        diagnostics: diags,
        spec: if has_errors { None } else { Some(spec) },
        names,
    };
    (checked, shown)
}

/// An item: its module and its index in that module's item list.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(crate) struct Binding {
    pub module: usize,
    pub item: usize,
}

/// One loaded file or stdlib module.
pub(crate) struct Module {
    /// `std::mazes`, or the file's path relative to the root script's directory.
    pub label: String,
    pub root: bool,
    pub file: FileId,
    /// Directory relative `use`s resolve against (`None` for the stdlib).
    pub dir: Option<PathBuf>,
    pub items: Vec<ast::Item>,
    /// Names whose definitions did not parse: never reported as unknown.
    pub broken: HashSet<String>,
    /// Names in scope: the module's own items and what it imports.
    pub scope: HashMap<String, Binding>,
}

/// What a name in scope is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Kind {
    Let,
    Def(DefKind),
}

impl Kind {
    pub fn describe(self) -> &'static str {
        match self {
            Kind::Let => "let",
            Kind::Def(kind) => kind.noun(),
        }
    }
}

pub(crate) struct Checker<'l> {
    loader: &'l dyn Loader,
    registry: &'static Registry,
    pub sources: SourceMap,
    pub diags: Vec<Diagnostic>,
    pub modules: Vec<Module>,
    /// Lets being expanded, innermost last, with the span of each use.
    let_stack: Vec<(Binding, Span)>,
    /// Numeric lets already evaluated (each is evaluated, and its errors
    /// reported, once; a chain of lets that doubles per line stays linear).
    let_numbers: HashMap<Binding, Option<value::Num>>,
    /// Lets in a definition cycle: reported once, silent where used.
    cyclic_lets: HashSet<Binding>,
    /// Lets expanded somewhere; the others are checked on their own.
    used_lets: HashSet<Binding>,
    /// The item being lowered, for dependency tracking.
    current: Option<Binding>,
    deps: BTreeMap<Binding, BTreeSet<Binding>>,
    lowered: Lowered,
}

/// Lowered items; `None` where the item had errors.
#[derive(Default)]
pub(crate) struct Lowered {
    pub mazes: HashMap<Binding, Option<spec::Maze>>,
    pub roads: HashMap<Binding, Option<spec::Road>>,
    pub arenas: HashMap<Binding, Option<spec::Arena>>,
    pub tables: HashMap<Binding, Option<spec::Table>>,
    pub envs: HashMap<Binding, Option<spec::Env>>,
    pub rewards: HashMap<Binding, Option<rewards::CheckedRewards>>,
    pub agents: HashMap<Binding, Option<spec::Agent>>,
    pub experiments: HashMap<Binding, Option<spec::Experiment>>,
}

impl<'l> Checker<'l> {
    fn new(loader: &'l dyn Loader) -> Checker<'l> {
        Checker {
            loader,
            registry: Registry::get(),
            sources: SourceMap::default(),
            diags: Vec::new(),
            modules: Vec::new(),
            let_stack: Vec::new(),
            cyclic_lets: HashSet::new(),
            let_numbers: HashMap::new(),
            used_lets: HashSet::new(),
            current: None,
            deps: BTreeMap::new(),
            lowered: Lowered::default(),
        }
    }

    /// Report a diagnostic; inside a `let` expansion, point at the use too.
    pub fn report(&mut self, mut diagnostic: Diagnostic) {
        for (binding, span) in self.let_stack.iter().rev() {
            let name = self.item(*binding).name().map(|n| n.name.clone()).unwrap_or_default();
            diagnostic = diagnostic.also(*span, format!("through `let {name}`, used here"));
        }
        self.diags.push(diagnostic);
    }

    pub fn item(&self, binding: Binding) -> &ast::Item {
        &self.modules[binding.module].items[binding.item]
    }

    pub fn kind(&self, binding: Binding) -> Kind {
        match &self.item(binding).kind {
            ast::ItemKind::Let { .. } => Kind::Let,
            ast::ItemKind::Def(def) => Kind::Def(def.kind),
            ast::ItemKind::Use(_) => Kind::Let,
        }
    }

    /// The spec id of an item: its name in the root script, `module::name` elsewhere.
    pub fn id(&self, binding: Binding) -> String {
        let module = &self.modules[binding.module];
        let name = self.item(binding).name().map(|n| n.name.as_str()).unwrap_or("");
        if module.root {
            name.to_string()
        } else {
            format!("{}::{}", module.label, name)
        }
    }

    /// Record that the item being lowered depends on `binding`.
    pub fn depend(&mut self, binding: Binding) {
        if let Some(current) = self.current {
            self.deps.entry(current).or_default().insert(binding);
        }
    }

    /// The root module's scope, items only.
    fn root_bindings(&self) -> impl Iterator<Item = (&String, Binding)> + '_ {
        self.modules
            .iter()
            .filter(|m| m.root)
            .flat_map(|m| m.scope.iter().map(|(n, b)| (n, *b)))
            .filter(|(_, b)| matches!(self.item(*b).kind, ast::ItemKind::Def(_)))
    }

    fn root_names(&self) -> BTreeMap<String, String> {
        self.root_bindings().map(|(n, b)| (n.clone(), self.id(b))).collect()
    }

    fn collect_spec(&self, source: &str) -> Spec {
        // What the root script can name (its items and its imports) and,
        // transitively, what those use.
        let mut wanted: BTreeSet<Binding> = BTreeSet::new();
        let mut queue: Vec<Binding> = self.root_bindings().map(|(_, b)| b).collect();
        while let Some(b) = queue.pop() {
            if wanted.insert(b) {
                if let Some(deps) = self.deps.get(&b) {
                    queue.extend(deps.iter().copied());
                }
            }
        }
        let mut spec = Spec::empty(source);
        let l = &self.lowered;
        for b in wanted {
            let id = self.id(b);
            let item = self.item(b);
            let at = item.name().map_or(item.span, |n| n.span);
            spec.origins.0.insert(id.clone(), at);
            if let Some(Some(x)) = l.mazes.get(&b) {
                spec.mazes.insert(id, x.clone());
            } else if let Some(Some(x)) = l.roads.get(&b) {
                spec.roads.insert(id, x.clone());
            } else if let Some(Some(x)) = l.arenas.get(&b) {
                spec.arenas.insert(id, x.clone());
            } else if let Some(Some(x)) = l.tables.get(&b) {
                spec.tables.insert(id, x.clone());
            } else if let Some(Some(x)) = l.envs.get(&b) {
                spec.envs.insert(id, x.clone());
            } else if let Some(Some(x)) = l.rewards.get(&b) {
                spec.rewards.insert(id, x.rewards.clone());
            } else if let Some(Some(x)) = l.agents.get(&b) {
                spec.agents.insert(id, x.clone());
            } else if let Some(Some(x)) = l.experiments.get(&b) {
                spec.experiments.insert(id, x.clone());
            }
        }
        if spec
            .experiments
            .values()
            .any(|e| e.rewards == crate::spec::DEFAULT_REWARDS)
        {
            spec.default_rewards();
        }
        spec
    }
}
