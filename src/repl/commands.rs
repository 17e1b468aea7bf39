//! The `:commands`: parsing their words and dispatching to the session.

use std::path::Path;

use super::input::COMMANDS;
use super::{Reply, Session};
use crate::check::DiskLoader;
use crate::diag::{codes, Diagnostic};
use crate::registry::Registry;
use crate::render::{self, Format};

/// The words of a command line; `( … )` groups stay one word.
pub(super) fn words(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut current = String::new();
    let mut depth = 0usize;
    for c in text.chars() {
        match c {
            '(' => {
                depth += 1;
                current.push(c);
            }
            ')' => {
                depth = depth.saturating_sub(1);
                current.push(c);
            }
            c if c.is_whitespace() && depth == 0 => {
                if !current.is_empty() {
                    out.push(std::mem::take(&mut current));
                }
            }
            c => current.push(c),
        }
    }
    if !current.is_empty() {
        out.push(current);
    }
    out
}

/// `(x, y)` → the two numbers.
pub(super) fn point(word: &str) -> Option<(f64, f64)> {
    let inner = word.trim().strip_prefix('(')?.strip_suffix(')')?;
    let (x, y) = inner.split_once(',')?;
    Some((x.trim().parse().ok()?, y.trim().parse().ok()?))
}

/// Split `-o FILE` off the words.
pub(super) fn output_flag(words: &mut Vec<String>) -> Result<Option<String>, Reply> {
    match words.iter().position(|w| w == "-o" || w == "--output") {
        Some(k) => {
            if k + 1 >= words.len() {
                return Err(Reply::fault(
                    Diagnostic::error(codes::USAGE, "`-o` needs a file name").help("`-o maze.png`"),
                ));
            }
            let file = words.remove(k + 1);
            words.remove(k);
            if Format::from_path(Path::new(&file)).is_none() {
                return Err(Reply::fault(
                    Diagnostic::error(
                        codes::PICTURE_FORMAT,
                        format!("cannot tell the picture format of `{file}`"),
                    )
                    .help("use a `.png` or `.svg` file"),
                ));
            }
            Ok(Some(file))
        }
        None => Ok(None),
    }
}

pub(super) fn usage(name: &str) -> Reply {
    let syntax = COMMANDS.iter().find(|c| c.name == name).map_or(name, |c| c.syntax);
    Reply::fault(Diagnostic::error(codes::USAGE, format!("usage: {syntax}")))
}

impl Session {
    pub(super) fn command(&mut self, line: &str) -> Reply {
        let (name, rest) = match line.find(char::is_whitespace) {
            Some(k) => (&line[..k], line[k..].trim()),
            None => (line, ""),
        };
        let mut args = words(rest);
        match name {
            ":quit" | ":q" | ":exit" => Reply {
                quit: true,
                ..Reply::default()
            },
            ":help" | ":h" => help(rest),
            ":load" => match args.as_slice() {
                [file] => self.load_file(Path::new(file)),
                _ => usage(":load"),
            },
            ":reload" => self.reload(),
            ":check" => self.check_command(),
            ":type" | ":t" => {
                if rest.is_empty() {
                    return usage(":type");
                }
                self.inputs += 1;
                self.origins.push(super::Origin {
                    name: format!("<repl:{}>", self.inputs),
                    text: rest.to_string(),
                    path: None,
                });
                self.expression(self.origins.len() - 1, true)
            }
            ":show" => match args.as_slice() {
                [item] => self.show_item(item),
                _ => usage(":show"),
            },
            ":render" => {
                let out = match output_flag(&mut args) {
                    Ok(o) => o,
                    Err(r) => return r,
                };
                match args.as_slice() {
                    [item] => self.render_item(item, out.as_deref()),
                    [] => self.render_live(out.as_deref()),
                    _ => usage(":render"),
                }
            }
            ":env" => self.open_env(&args),
            ":reset" => self.reset(&args),
            ":step" => self.step(&args),
            ":state" => self.state(),
            ":train" => self.train(&args),
            ":plan" => self.plan(&mut args),
            ":graph" => self.graph(&mut args),
            ":run" => self.run_experiment(&args),
            ":save" => self.save(&args),
            ":load-agent" => self.load_agent(&args),
            other => {
                let names = COMMANDS.iter().map(|c| c.name);
                Reply::fault(
                    Diagnostic::error(codes::UNKNOWN_COMMAND, format!("unknown command `{other}`"))
                        .maybe_help(crate::diag::did_you_mean(other, names))
                        .note("`:help` lists the commands"),
                )
            }
        }
    }

    fn check_command(&mut self) -> Reply {
        let chunks = self.chunks.clone();
        let reply = self.commit(chunks, &[], Vec::new());
        if reply.failed {
            return reply;
        }
        let mut out = reply.text;
        let warnings = self.checked.diagnostics.len();
        let mut by_kind: Vec<String> = Vec::new();
        for name in self.checked.names.keys() {
            by_kind.push(super::describe_item(&self.spec, &self.checked, name));
        }
        out.push_str(&format!(
            "ok: {} name{} in scope, {warnings} warning{}\n",
            by_kind.len(),
            super::plural(by_kind.len()),
            super::plural(warnings)
        ));
        for line in by_kind {
            out.push_str(&format!("  {line}\n"));
        }
        Reply::ok(out)
    }

    fn show_item(&self, name: &str) -> Reply {
        let Some(id) = self.id_of(name).map(str::to_string) else {
            if self.chunks.iter().any(|c| c.name.as_deref() == Some(name)) {
                return Reply::fault(
                    Diagnostic::error(
                        codes::WRONG_KIND,
                        format!(
                            "`{name}` is a let: lets have no spec of their own, they are expanded where they are used"
                        ),
                    )
                    .help(format!("`:type {name}` shows its value")),
                );
            }
            let known: Vec<&String> = self.checked.names.keys().collect();
            return self.unknown("item", name, &known);
        };
        let s = &self.spec;
        let text = if let Some(x) = s.mazes.get(&id) {
            ron_of(x)
        } else if let Some(x) = s.roads.get(&id) {
            ron_of(x)
        } else if let Some(x) = s.arenas.get(&id) {
            ron_of(x)
        } else if let Some(x) = s.tables.get(&id) {
            ron_of(x)
        } else if let Some(x) = s.envs.get(&id) {
            ron_of(x)
        } else if let Some(x) = s.rewards.get(&id) {
            ron_of(x)
        } else if let Some(x) = s.agents.get(&id) {
            ron_of(x)
        } else if let Some(x) = s.experiments.get(&id) {
            ron_of(x)
        } else {
            Err(format!("`{name}` is not in the session's spec"))
        };
        match text {
            Ok(t) => Reply::ok(format!("// {id}\n{t}")),
            Err(e) => Reply::fault(Diagnostic::error(codes::INTERNAL, e)),
        }
    }

    fn render_item(&self, item: &str, out: Option<&str>) -> Reply {
        let found = match crate::app::named::find(&self.checked, item, &DiskLoader) {
            Ok(f) => f,
            Err(e) => return Reply::fault(e.into()),
        };
        if let Some(file) = out {
            return match found.write(&self.resolve(Path::new(file))) {
                Ok(what) => Reply::ok(format!("wrote `{file}`: {what}")),
                Err(e) => Reply::fault(e.into()),
            };
        }
        match found.as_text() {
            Ok(maze) => {
                let text = render::ascii(&maze);
                let mut s = format!("{}, {} x {} tiles:\n{}", found.what, maze.width, maze.height, text.text);
                for note in text.notes {
                    s.push_str(&format!("warning: {note}\n"));
                }
                Reply::ok(s)
            }
            Err(e) => Reply::fault(
                Diagnostic::error(codes::NOTHING_TO_DRAW, e).help(format!("use `:render {item} -o FILE.png`")),
            ),
        }
    }
}

fn ron_of<T: serde::Serialize>(x: &T) -> Result<String, String> {
    let config = ron::ser::PrettyConfig::new()
        .indentor("  ".to_string())
        .struct_names(true);
    ron::Options::default()
        .without_recursion_limit()
        .to_string_pretty(x, config)
        .map_err(|e| e.to_string())
}

/// `:help`, `:help train`, `:help dqn`.
fn help(topic: &str) -> Reply {
    let registry = Registry::get();
    if topic.is_empty() {
        let mut out = String::from("commands (`:help COMMAND` for one, `:help NAME` for a component):\n");
        for c in COMMANDS {
            out.push_str(&format!("  {:<44} {}\n", c.syntax, c.doc));
        }
        out.push_str(
            "anything else is reach source: items (`maze`, `env`, `agent`, …, `let`, `use`) are checked and kept \
             (a new definition of a name replaces the old one); an expression is checked and shown with its type.\n\
             Input continues on the next line while a bracket or a `\"\"\"` block is open.\n",
        );
        out.push_str(&registry.listing());
        return Reply::ok(out);
    }
    let with_colon = if topic.starts_with(':') {
        topic.to_string()
    } else {
        format!(":{topic}")
    };
    // `:help env` is the command and the item; `:help :env` the command alone
    let command = COMMANDS
        .iter()
        .find(|c| c.name == with_colon)
        .map(|c| format!("{}\n  {}", c.syntax, c.doc));
    let described = (!topic.starts_with(':')).then(|| registry.describe(topic)).flatten();
    match (command, described) {
        (Some(c), Some(d)) => return Reply::ok(format!("{c}\n\n{d}")),
        (Some(c), None) => return Reply::ok(c),
        (None, Some(d)) => return Reply::ok(d),
        (None, None) => {}
    }
    let candidates = COMMANDS
        .iter()
        .map(|c| c.name.trim_start_matches(':'))
        .chain(registry.help_names());
    Reply::fault(
        Diagnostic::error(
            codes::UNKNOWN_COMMAND,
            format!("no command, item or component named `{topic}`"),
        )
        .maybe_help(crate::diag::did_you_mean(topic.trim_start_matches(':'), candidates))
        .note("`:help` lists them all"),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn words_keep_points_whole_and_flags_come_off() {
        assert_eq!(
            words("r from (1, 2) to ( 3,4 )  -o x.png"),
            ["r", "from", "(1, 2)", "to", "( 3,4 )", "-o", "x.png"]
        );
        assert_eq!(point("( 3,4 )"), Some((3.0, 4.0)));
        assert_eq!(point("(3)"), None);
        let mut w = words("tiny -o maze.svg");
        assert_eq!(output_flag(&mut w), Ok(Some("maze.svg".to_string())));
        assert_eq!(w, ["tiny"]);
        assert!(output_flag(&mut words("tiny -o maze.txt")).is_err());
        assert!(output_flag(&mut words("tiny -o")).is_err());
    }
}
