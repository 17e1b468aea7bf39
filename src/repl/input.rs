//! Input handling without a terminal: when an input is complete, what Tab
//! completes, the command table `:help` prints, and transcripts
//! (`reach repl --script`).

use super::Session;

/// A REPL command: its name, syntax and what it does.
pub struct CommandDoc {
    pub name: &'static str,
    pub syntax: &'static str,
    pub doc: &'static str,
}

/// Every command, in the order `:help` lists them.
pub const COMMANDS: &[CommandDoc] = &[
    CommandDoc {
        name: ":load",
        syntax: ":load FILE",
        doc: "check a script and add its items to the session (same names are replaced)",
    },
    CommandDoc {
        name: ":reload",
        syntax: ":reload",
        doc: "read the loaded files again; trained agents and the live env survive unless their definitions changed",
    },
    CommandDoc {
        name: ":check",
        syntax: ":check",
        doc: "check the session again and list its items and warnings",
    },
    CommandDoc {
        name: ":type",
        syntax: ":type EXPR",
        doc: "what an expression is: an item, a number, a component with its defaults filled in",
    },
    CommandDoc {
        name: ":show",
        syntax: ":show NAME",
        doc: "the lowered spec of an item (RON), every default filled in",
    },
    CommandDoc {
        name: ":render",
        syntax: ":render [NAME] [-o FILE.png|FILE.svg]",
        doc: "print a maze (or an env's maze) as text, or draw a maze, road network, arena or table to a picture; \
              with no NAME, the live env as it stands (a grid world's objects and agent, a pinball table with its ball)",
    },
    CommandDoc {
        name: ":env",
        syntax: ":env ENV [rewards REWARDS]",
        doc: "open ENV to step by hand (rewards: the env's default, -1 a step and 0 at the goal); reset with seed 0",
    },
    CommandDoc {
        name: ":reset",
        syntax: ":reset [SEED]",
        doc: "start a new episode of the live env; the seed (default 0) fixes start and goal",
    },
    CommandDoc {
        name: ":step",
        syntax: ":step ACTION…",
        doc: "step the live env: grid moves `up` `down` `left` `right` (or an action index; `right*3` repeats), \
              point moves `(dx, dy)`, grid_world's `forward` `pickup` `toggle` …; a grid world's objects are shown after",
    },
    CommandDoc {
        name: ":state",
        syntax: ":state",
        doc: "the live env: position, goal, last events, signals, reward so far, and the map (a grid world's with its objects, a pinball table with the ball)",
    },
    CommandDoc {
        name: ":train",
        syntax: ":train AGENT in ENV for N steps|episodes [seed S] [rewards REWARDS]",
        doc: "train an agent (pretraining included, as in experiments; seed 0 unless given) and keep it; \
              Ctrl-C stops at the next step",
    },
    CommandDoc {
        name: ":plan",
        syntax: ":plan AGENT from (X, Y) to (X, Y) [-o FILE.png]",
        doc: "a trained planner agent's waypoints between two tiles (map coordinates: column, row), drawn on the map; \
              without waypoints, why (the goal is within reach, the graph is empty, or it has no route)",
    },
    CommandDoc {
        name: ":graph",
        syntax: ":graph AGENT [-o FILE.png]",
        doc: "a trained planner agent's graph: nodes, edges, pruned edges, drawn on the map",
    },
    CommandDoc {
        name: ":run",
        syntax: ":run EXPERIMENT [for N steps]",
        doc: "run an experiment as `reach run` does (its `output:` is written, relative to its file), optionally with a smaller budget \
              (whose results go to `OUTPUT/for-N-steps/`, leaving the full run's alone)",
    },
    CommandDoc {
        name: ":save",
        syntax: ":save AGENT FILE",
        doc: "write a trained agent's learner as a checkpoint (FILE.safetensors and FILE.ron)",
    },
    CommandDoc {
        name: ":load-agent",
        syntax: ":load-agent AGENT FILE [in ENV]",
        doc: "load a checkpoint into an agent's learner (built for ENV, or its pretraining env, if not trained yet)",
    },
    CommandDoc {
        name: ":help",
        syntax: ":help [COMMAND|COMPONENT]",
        doc: "this list, one command, or a component's parameters",
    },
    CommandDoc {
        name: ":quit",
        syntax: ":quit",
        doc: "leave (Ctrl-D too)",
    },
];

/// Whether `text` needs more lines: a `{`, `[` or `(` is open, or a `"""`
/// text block, outside strings and comments. Commands are one line.
pub fn needs_more(text: &str) -> bool {
    if text.trim_start().starts_with(':') {
        return false;
    }
    let bytes = text.as_bytes();
    let (mut depth, mut i) = (0i64, 0usize);
    let mut comment_depth = 0usize;
    while i < bytes.len() {
        let rest = &bytes[i..];
        if comment_depth > 0 {
            if rest.starts_with(b"*/") {
                comment_depth -= 1;
                i += 2;
            } else if rest.starts_with(b"/*") {
                comment_depth += 1;
                i += 2;
            } else {
                i += 1;
            }
            continue;
        }
        if rest.starts_with(b"\"\"\"") {
            match text[i + 3..].find("\"\"\"") {
                Some(end) => i += 3 + end + 3,
                None => return true,
            }
            continue;
        }
        match bytes[i] {
            b'"' => {
                i += 1;
                while i < bytes.len() && bytes[i] != b'"' && bytes[i] != b'\n' {
                    i += if bytes[i] == b'\\' { 2 } else { 1 };
                }
                i += 1;
                continue;
            }
            b'/' if rest.starts_with(b"//") => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
                continue;
            }
            b'/' if rest.starts_with(b"/*") => {
                comment_depth += 1;
                i += 2;
                continue;
            }
            b'{' | b'[' | b'(' => depth += 1,
            b'}' | b']' | b')' => depth -= 1,
            _ => {}
        }
        i += 1;
    }
    depth > 0 || comment_depth > 0
}

/// What Tab offers at byte `pos` of `line`: the start of the word being
/// completed and the candidates. Commands at the start of a line; item
/// and component names elsewhere (`names`, from [`Session::names`]).
pub fn complete(line: &str, pos: usize, names: &[String]) -> (usize, Vec<String>) {
    let pos = pos.min(line.len());
    let before = line.get(..pos).unwrap_or(line);
    let start = before
        .char_indices()
        .rev()
        .find(|(_, c)| !(c.is_alphanumeric() || *c == '_' || *c == ':' || *c == '-'))
        .map_or(0, |(i, c)| i + c.len_utf8());
    let word = &before[start..];
    let first_word = before[..start].trim().is_empty();
    let mut out: Vec<String> = if first_word && word.starts_with(':') {
        COMMANDS
            .iter()
            .map(|c| c.name)
            .filter(|n| n.starts_with(word))
            .map(|n| format!("{n} "))
            .collect()
    } else if word.is_empty() {
        Vec::new()
    } else {
        let help = before.trim_start().starts_with(":help");
        let mut candidates: Vec<String> = names.iter().filter(|n| n.starts_with(word)).cloned().collect();
        if help {
            candidates.extend(
                COMMANDS
                    .iter()
                    .map(|c| c.name.trim_start_matches(':').to_string())
                    .filter(|n| n.starts_with(word)),
            );
        }
        candidates
    };
    out.sort();
    out.dedup();
    (start, out)
}

/// The prompt of a new input.
pub const PROMPT: &str = "reach> ";
/// The prompt of each further line of an input while a bracket or a text
/// block is open.
pub const CONTINUED: &str = "  ...> ";

/// The lines of one input, gathered until it is complete ([`needs_more`]):
/// what both the terminal and transcripts read lines into, so they prompt
/// alike.
#[derive(Clone, Debug, Default)]
pub struct Pending {
    lines: Vec<String>,
}

impl Pending {
    /// The prompt for the next line: [`PROMPT`] for a new input,
    /// [`CONTINUED`] inside one.
    pub fn prompt(&self) -> &'static str {
        if self.lines.is_empty() {
            PROMPT
        } else {
            CONTINUED
        }
    }

    /// Whether no line of an input is waiting.
    pub fn is_empty(&self) -> bool {
        self.lines.is_empty()
    }

    /// Add a line; the whole input once it is complete (the lines joined
    /// by newlines), `None` while it goes on.
    pub fn push(&mut self, line: &str) -> Option<String> {
        self.lines.push(line.to_string());
        let input = self.lines.join("\n");
        if needs_more(&input) {
            return None;
        }
        self.lines.clear();
        Some(input)
    }

    /// The unfinished input, taken (at the end of the input, where it is
    /// evaluated as it stands and reports what is still open).
    pub fn take(&mut self) -> Option<String> {
        (!self.lines.is_empty()).then(|| std::mem::take(&mut self.lines).join("\n"))
    }

    /// Drop the lines gathered so far (Ctrl-C).
    pub fn clear(&mut self) {
        self.lines.clear();
    }
}

/// Run a transcript: each complete input is shown after a prompt
/// ([`PROMPT`], then [`CONTINUED`] for continued lines) followed by its reply.
/// Returns the transcript and whether every input succeeded. Stops at `:quit`.
pub fn transcript(session: &mut Session, script: &str) -> (String, bool) {
    let mut out = String::new();
    let mut all_ok = true;
    let mut pending = Pending::default();
    for line in script.lines() {
        if pending.is_empty() && line.trim().is_empty() {
            continue;
        }
        out.push_str(pending.prompt());
        out.push_str(line);
        out.push('\n');
        let Some(input) = pending.push(line) else {
            continue;
        };
        let reply = session.eval(&input);
        out.push_str(&reply.text);
        all_ok &= !reply.failed;
        if reply.quit {
            return (out, all_ok);
        }
    }
    if let Some(input) = pending.take() {
        let reply = session.eval(&input);
        out.push_str(&reply.text);
        all_ok &= !reply.failed;
    }
    (out, all_ok)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn open_brackets_and_text_blocks_continue() {
        assert!(needs_more("maze m {"));
        assert!(needs_more("maze m {\n  map: \"\"\"\n  S.G\n"));
        assert!(!needs_more("maze m {\n  map: \"\"\"\n  S.{G\n  \"\"\"\n}"));
        assert!(!needs_more("let x = \"{\" // {"));
        assert!(needs_more("agent a { /* } */"));
        assert!(!needs_more(":render {"));
        assert!(!needs_more("let x = (1, 2)"));
    }

    #[test]
    fn continued_lines_get_the_continuation_prompt_until_the_input_is_complete() {
        let mut p = Pending::default();
        assert_eq!(p.prompt(), "reach> ");
        assert_eq!(p.push("maze m {"), None);
        assert_eq!(p.prompt(), "  ...> ");
        assert_eq!(p.push("  map: \"\"\""), None);
        assert_eq!(p.push("  S.G"), None);
        assert_eq!(p.prompt(), "  ...> ", "inside the text block");
        assert_eq!(p.push("  \"\"\""), None);
        assert_eq!(
            p.push("}").as_deref(),
            Some("maze m {\n  map: \"\"\"\n  S.G\n  \"\"\"\n}")
        );
        assert_eq!(p.prompt(), "reach> ", "a new input");
        // one complete line is an input at once
        assert_eq!(p.push(":state").as_deref(), Some(":state"));
        // Ctrl-C drops what was gathered; the end of input takes it as it is
        assert_eq!(p.push("agent a {"), None);
        p.clear();
        assert!(p.is_empty() && p.prompt() == "reach> " && p.take().is_none());
        assert_eq!(p.push("agent a {"), None);
        assert_eq!(p.take().as_deref(), Some("agent a {"));
        assert_eq!(p.prompt(), "reach> ");
    }

    #[test]
    fn tab_completes_commands_then_names() {
        let names = vec!["tiny".to_string(), "tc_rgl".to_string(), "dqn".to_string()];
        assert_eq!(complete(":ren", 4, &names), (0, vec![":render ".to_string()]));
        assert_eq!(complete(":re", 3, &names).1, [":reload ", ":render ", ":reset "]);
        assert_eq!(complete(":render ti", 10, &names), (8, vec!["tiny".to_string()]));
        assert_eq!(complete("env e = grid_maze(t", 19, &names).1, ["tc_rgl", "tiny"]);
        assert_eq!(complete(":help tr", 8, &names).1, ["train"]);
        assert!(complete(":render ", 8, &names).1.is_empty());
        // multi-byte text before the word
        assert_eq!(complete("let é = ti", 11, &names), (9, vec!["tiny".to_string()]));
        assert_eq!(complete("é", 1, &names), (0, vec![]));
    }
}
