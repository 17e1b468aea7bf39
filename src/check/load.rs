//! Loading modules: the root script, the files it `use`s, the stdlib; and
//! building each module's scope.

use std::collections::{HashMap, HashSet};
use std::path::{Component, Path, PathBuf};

use super::{Binding, Checker, Module};
use crate::diag::{did_you_mean, Diagnostic};
use crate::span::Span;
use crate::syntax::{self, ast};

/// `a/./b/../c` → `a/c`, without touching the file system (the loader may
/// not be a disk).
pub fn normalize(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for component in path.components() {
        match component {
            Component::CurDir => {}
            // `..` cancels a preceding name, never another `..` or a root.
            Component::ParentDir => match out.components().next_back() {
                Some(Component::Normal(_)) => {
                    out.pop();
                }
                Some(Component::RootDir | Component::Prefix(_)) => {}
                _ => out.push(".."),
            },
            other => out.push(other.as_os_str()),
        }
    }
    out
}

/// `path` relative to `base`, both normalised: `a/x.reach` from `a/b` is
/// `../x.reach`. Module labels use it, so two files never share a label and
/// a label does not depend on the directory reach runs in.
pub fn relative(path: &Path, base: &Path) -> PathBuf {
    let p: Vec<Component> = path.components().collect();
    let b: Vec<Component> = base.components().collect();
    let common = p.iter().zip(&b).take_while(|(x, y)| x == y).count();
    let mut out = PathBuf::new();
    for _ in common..b.len() {
        out.push("..");
    }
    for c in &p[common..] {
        out.push(c.as_os_str());
    }
    out
}

/// A `use` resolved to a module.
struct Import {
    module: usize,
    /// `None`: every item of the module.
    names: Option<Vec<ast::Ident>>,
    span: Span,
}

/// Where a module comes from, for cycle detection and de-duplication.
#[derive(Clone, PartialEq, Eq, Hash)]
enum Key {
    Std(String),
    File(PathBuf),
}

impl Checker<'_> {
    pub(super) fn load_root(&mut self, display: &str, path: &Path, bytes: Vec<u8>) {
        let mut state = LoadState::default();
        let key = Key::File(normalize(path));
        let dir = normalize(path).parent().map(Path::to_path_buf).unwrap_or_default();
        state.root_dir = dir.clone();
        self.load_module(
            &mut state,
            key,
            display.to_string(),
            String::new(),
            Some(dir),
            bytes,
            true,
        );
        let imports = std::mem::take(&mut state.imports);
        for (m, imports) in imports {
            self.build_scope(m, &imports);
        }
        // Modules without imports still need their own names in scope.
        for m in 0..self.modules.len() {
            if !state.scoped.contains(&m) {
                self.build_scope(m, &[]);
            }
        }
    }

    /// Parse one module and, depth first, everything it imports.
    #[allow(clippy::too_many_arguments)] // one call site each; a struct would only rename them
    fn load_module(
        &mut self,
        state: &mut LoadState,
        key: Key,
        display: String,
        label: String,
        dir: Option<PathBuf>,
        bytes: Vec<u8>,
        root: bool,
    ) -> Option<usize> {
        let text = match String::from_utf8(bytes) {
            Ok(text) => text,
            Err(e) => {
                let at = e.utf8_error().valid_up_to();
                let lossy = String::from_utf8_lossy(e.as_bytes()).into_owned();
                let file = self.sources.add(display.clone(), lossy);
                let bad = e.as_bytes()[at];
                self.report(
                    Diagnostic::error("E0103", format!("`{display}` is not valid UTF-8"))
                        // The stored text shows the byte as U+FFFD, three bytes long.
                        .at(
                            Span::new(file, at, at + '\u{FFFD}'.len_utf8()),
                            format!("byte 0x{bad:02x} is not UTF-8"),
                        )
                        .help("reach scripts are UTF-8 text; re-save the file as UTF-8"),
                );
                return None;
            }
        };
        let file = self.sources.add(display, text);
        let text = self.sources.get(file).map(|f| f.text.clone()).unwrap_or_default();
        let parsed = syntax::parse(file, &text);
        for d in parsed.diagnostics {
            self.report(d);
        }
        let index = self.modules.len();
        self.modules.push(Module {
            label,
            root,
            file,
            dir,
            items: parsed.module.items,
            broken: parsed.broken_names.into_iter().collect(),
            scope: HashMap::new(),
        });
        state.loaded.insert(key.clone(), index);
        state.stack.push((key, Span::new(file, 0, 0)));

        let mut imports = Vec::new();
        let uses: Vec<ast::Item> = self.modules[index]
            .items
            .iter()
            .filter(|i| matches!(i.kind, ast::ItemKind::Use(_)))
            .cloned()
            .collect();
        for item in uses {
            if let ast::ItemKind::Use(u) = &item.kind {
                if let Some(import) = self.resolve_use(state, index, u, item.span) {
                    imports.push(import);
                }
            }
        }
        state.stack.pop();
        state.imports.push((index, imports));
        state.scoped.insert(index);
        Some(index)
    }

    fn resolve_use(&mut self, state: &mut LoadState, from: usize, u: &ast::Use, span: Span) -> Option<Import> {
        let root_dir = state.root_dir.clone();
        match u {
            ast::Use::File {
                path,
                span: path_span,
                group,
            } => {
                let Some(dir) = self.modules[from].dir.clone() else {
                    self.report(Diagnostic::error("E0106", "the stdlib cannot import files").at(*path_span, "here"));
                    return None;
                };
                let full = normalize(&dir.join(path));
                let key = Key::File(full.clone());
                let module = self.open(state, key, *path_span, |checker| {
                    let bytes = checker
                        .loader
                        .read(&full)
                        .map_err(|e| (full.display().to_string(), e))?;
                    let label = relative(&full, &root_dir).display().to_string();
                    let dir = full.parent().map(Path::to_path_buf).unwrap_or_default();
                    Ok((full.display().to_string(), label, Some(dir), bytes))
                })?;
                Some(Import {
                    module,
                    names: group.clone(),
                    span,
                })
            }
            ast::Use::Path { segments, group } => {
                let first = segments.first()?;
                if first.name != "std" {
                    self.report(
                        Diagnostic::error("E0106", format!("cannot import `{}`", join(segments)))
                            .at(first.span, "module paths start with `std`")
                            .help("import a file of your own with a string: `use \"./my_mazes.reach\"`"),
                    );
                    return None;
                }
                // `std::mazes`, `std::mazes::four_rooms`, `std::mazes::{a, b}`.
                let (module_segments, single) = match (segments.len(), group) {
                    (2, _) => (&segments[..2], None),
                    (3, None) => (&segments[..2], Some(segments[2].clone())),
                    _ => {
                        let span = segments[0].span.to(segments[segments.len() - 1].span);
                        self.report(
                            Diagnostic::error("E0106", format!("cannot import `{}`", join(segments))).at(
                                span,
                                "expected `std::MODULE`, `std::MODULE::NAME` or `std::MODULE::{A, B}`",
                            ),
                        );
                        return None;
                    }
                };
                let path = join(module_segments);
                let path_span = module_segments[0].span.to(module_segments[1].span);
                let Some((file_name, text)) = crate::stdlib::module(&path) else {
                    let hint = did_you_mean(&path, crate::stdlib::module_names());
                    let modules = crate::diag::one_of(&crate::stdlib::module_names().collect::<Vec<_>>());
                    self.report(
                        Diagnostic::error("E0104", format!("there is no stdlib module `{path}`"))
                            .at(path_span, "unknown module")
                            .help(hint.unwrap_or_else(|| format!("the stdlib modules are {modules}"))),
                    );
                    return None;
                };
                let key = Key::Std(path.clone());
                let module = self.open(state, key, path_span, |_| {
                    Ok((file_name.to_string(), path.clone(), None, text.as_bytes().to_vec()))
                })?;
                let names = match (single, group) {
                    (Some(one), _) => Some(vec![one]),
                    (None, Some(group)) => Some(group.clone()),
                    (None, None) => None,
                };
                Some(Import { module, names, span })
            }
        }
    }

    /// Load a module once; report cycles and unreadable files at `span`.
    fn open(
        &mut self,
        state: &mut LoadState,
        key: Key,
        span: Span,
        read: impl FnOnce(&Self) -> Result<(String, String, Option<std::path::PathBuf>, Vec<u8>), (String, std::io::Error)>,
    ) -> Option<usize> {
        if let Some(position) = state.stack.iter().position(|(k, _)| *k == key) {
            let mut chain: Vec<String> = state.stack[position..]
                .iter()
                .map(|(k, _)| match k {
                    Key::Std(p) => p.clone(),
                    Key::File(p) => p.display().to_string(),
                })
                .collect();
            chain.push(chain[0].clone());
            self.report(
                Diagnostic::error("E0101", "import cycle")
                    .at(span, "this import leads back to a file that is still being loaded")
                    .note(format!("the cycle: {}", chain.join(" → ")))
                    .help("move the shared items into a file that both can import"),
            );
            return None;
        }
        if let Some(&index) = state.loaded.get(&key) {
            return Some(index);
        }
        match read(self) {
            Ok((display, label, dir, bytes)) => self.load_module(state, key, display, label, dir, bytes, false),
            Err((path, error)) => {
                let reason = match error.kind() {
                    std::io::ErrorKind::NotFound => "no such file".to_string(),
                    _ => error.to_string(),
                };
                self.report(
                    Diagnostic::error("E0102", format!("cannot read `{path}`: {reason}"))
                        .at(span, "imported here")
                        .help("relative imports are resolved against the directory of the importing file"),
                );
                None
            }
        }
    }

    /// Put a module's own items and its imports in its scope.
    fn build_scope(&mut self, m: usize, imports: &[Import]) {
        let mut scope: HashMap<String, Binding> = HashMap::new();
        let mut diags = Vec::new();
        for (i, item) in self.modules[m].items.iter().enumerate() {
            let Some(name) = item.name() else { continue };
            let binding = Binding { module: m, item: i };
            if let Some(previous) = scope.get(&name.name) {
                let first = self.modules[m].items[previous.item]
                    .name()
                    .map(|n| n.span)
                    .unwrap_or(name.span);
                diags.push(
                    Diagnostic::error("E0110", format!("`{}` is defined twice", name.name))
                        .at(name.span, "defined again here")
                        .also(first, "first defined here")
                        .help("names are unique per script; rename one of them"),
                );
                continue;
            }
            scope.insert(name.name.clone(), binding);
        }
        for import in imports {
            let target = &self.modules[import.module];
            let own: HashMap<&str, usize> = target
                .items
                .iter()
                .enumerate()
                .filter_map(|(i, item)| item.name().map(|n| (n.name.as_str(), i)))
                .collect();
            let wanted: Vec<(String, Span, Option<usize>)> = match &import.names {
                None => {
                    let mut all: Vec<(String, Span, Option<usize>)> = own
                        .iter()
                        .map(|(n, i)| (n.to_string(), import.span, Some(*i)))
                        .collect();
                    all.sort_by(|a, b| a.0.cmp(&b.0));
                    all
                }
                Some(names) => names
                    .iter()
                    .map(|n| (n.name.clone(), n.span, own.get(n.name.as_str()).copied()))
                    .collect(),
            };
            for (name, span, found) in wanted {
                let Some(item) = found else {
                    if target.broken.contains(&name) {
                        continue;
                    }
                    let hint = did_you_mean(&name, own.keys().copied());
                    diags.push(
                        Diagnostic::error("E0105", format!("`{}` has no item `{name}`", target.label))
                            .at(span, "not found in that module")
                            .maybe_help(hint),
                    );
                    continue;
                };
                let binding = Binding {
                    module: import.module,
                    item,
                };
                match scope.get(&name) {
                    Some(existing) if *existing == binding => {}
                    Some(existing) => {
                        let other = self.modules[existing.module].items[existing.item]
                            .name()
                            .map(|n| n.span);
                        let mut d = Diagnostic::error("E0110", format!("`{name}` is imported but already defined"))
                            .at(span, format!("imports `{name}` from `{}`", target.label));
                        if let Some(other) = other {
                            d = d.also(other, "the other definition");
                        }
                        let help = match (&import.names, target.dir.is_some()) {
                            (None, true) => {
                                "rename one of the two items, or import only the names you need: \
                                 `use \"./file.reach\"::{a, b}`"
                            }
                            (Some(_), true) => "rename one of the two items, or leave this name out of the import",
                            (_, false) => {
                                "rename your item, or import only the names you need: `use std::mazes::{a, b}`"
                            }
                        };
                        diags.push(d.help(help));
                    }
                    None => {
                        scope.insert(name, binding);
                    }
                }
            }
        }
        self.modules[m].scope = scope;
        for d in diags {
            self.report(d);
        }
    }
}

#[derive(Default)]
struct LoadState {
    loaded: HashMap<Key, usize>,
    /// Modules being loaded, outermost first, for cycle reports.
    stack: Vec<(Key, Span)>,
    imports: Vec<(usize, Vec<Import>)>,
    scoped: HashSet<usize>,
    root_dir: PathBuf,
}

fn join(segments: &[ast::Ident]) -> String {
    segments.iter().map(|s| s.name.as_str()).collect::<Vec<_>>().join("::")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parent_directories_cancel_names_only() {
        assert_eq!(normalize(Path::new("a/b/../../lib.reach")), PathBuf::from("lib.reach"));
        assert_eq!(
            normalize(Path::new("../../lib.reach")),
            PathBuf::from("../../lib.reach")
        );
        assert_eq!(normalize(Path::new("a/./b/../c")), PathBuf::from("a/c"));
        assert_eq!(normalize(Path::new("/x/../../y")), PathBuf::from("/y"));
    }

    #[test]
    fn labels_are_relative_to_the_root_directory() {
        assert_eq!(
            relative(Path::new("a/x.reach"), Path::new("a/b")),
            PathBuf::from("../x.reach")
        );
        assert_eq!(
            relative(Path::new("a/b/c/x.reach"), Path::new("a/b")),
            PathBuf::from("c/x.reach")
        );
        assert_eq!(
            relative(Path::new("lib.reach"), Path::new("a/b")),
            PathBuf::from("../../lib.reach")
        );
    }
}
