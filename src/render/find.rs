//! The maze a user names on the command line (`reach render FILE ITEM`).
//!
//! ITEM is a name the script can use — one of its items or one it imports —
//! resolved by the checker (`Checked::names`), or a stdlib id such as
//! `std::mazes::hard`. An env stands for its world.

use crate::check::{check_source, Checked, Loader};
use crate::diag::{did_you_mean, one_of};
use crate::spec::{self, Spec, Value};

/// A maze to draw and what it was found as.
#[derive(Clone, Debug, PartialEq)]
pub struct Found {
    pub maze: spec::Maze,
    /// "maze `std::mazes::hard`", "env `grid` (maze `four_rooms`)".
    pub what: String,
}

#[derive(Clone, Debug, PartialEq)]
pub enum FindError {
    /// No maze or env has that name.
    Unknown {
        item: String,
        hint: Option<String>,
        /// The maze and env names the script can see.
        mazes: Vec<String>,
        envs: Vec<String>,
        /// The stdlib's maze ids, `std::mazes::…`.
        stdlib: Vec<String>,
    },
    /// The item exists but has no maze to draw.
    NotAMaze { item: String, reason: String },
}

impl std::fmt::Display for FindError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FindError::Unknown {
                item,
                hint,
                mazes,
                envs,
                stdlib,
            } => {
                write!(f, "no maze or env named `{item}`")?;
                if let Some(hint) = hint {
                    write!(f, "; {hint}")?;
                }
                let list = |names: &[String]| {
                    if names.is_empty() {
                        "none".to_string()
                    } else {
                        one_of(names)
                    }
                };
                write!(f, "\n  mazes in the script: {}", list(mazes))?;
                write!(f, "\n  envs in the script: {}", list(envs))?;
                if !stdlib.is_empty() {
                    let names: Vec<&str> = stdlib
                        .iter()
                        .map(|id| id.strip_prefix("std::mazes::").unwrap_or(id))
                        .collect();
                    write!(f, "\n  stdlib mazes: std::mazes::{{{}}}", names.join(", "))?;
                }
                Ok(())
            }
            FindError::NotAMaze { item, reason } => write!(f, "cannot draw `{item}`: {reason}"),
        }
    }
}

impl std::error::Error for FindError {}

/// Find the maze `item` names in a checked script.
pub fn find(checked: &Checked, item: &str, loader: &dyn Loader) -> Result<Found, FindError> {
    let Some(spec) = checked.spec.as_ref() else {
        return Err(FindError::NotAMaze {
            item: item.to_string(),
            reason: "the script has errors".into(),
        });
    };
    if let Some(id) = checked.names.get(item) {
        return lookup(spec, item, id);
    }
    if spec.mazes.contains_key(item) || spec.envs.contains_key(item) {
        return lookup(spec, item, item);
    }
    // A stdlib id the script does not import: import it on its own.
    if let Some((module, name)) = item.rsplit_once("::") {
        if crate::stdlib::module(module).is_some() && !name.is_empty() {
            let probe = check_source("<render>", &format!("use {module}::{{{name}}}\n"), loader);
            if let (Some(spec), Some(id)) = (&probe.spec, probe.names.get(name)) {
                return lookup(spec, item, id);
            }
        }
    }
    Err(unknown(checked, spec, item, loader))
}

fn not_a_maze(item: &str, reason: impl Into<String>) -> FindError {
    let reason = reason.into();
    FindError::NotAMaze {
        item: item.to_string(),
        reason: format!("{reason}; `reach render` draws mazes and the worlds of maze envs"),
    }
}

/// The item `id` of `spec` as a maze to draw; `name` is how messages call it.
fn lookup(spec: &Spec, name: &str, id: &str) -> Result<Found, FindError> {
    if let Some(maze) = spec.mazes.get(id) {
        return Ok(Found {
            maze: maze.clone(),
            what: format!("maze `{id}`"),
        });
    }
    let Some(env) = spec.envs.get(id) else {
        let kind = if spec.roads.contains_key(id) {
            "a road"
        } else if spec.arenas.contains_key(id) {
            "an arena"
        } else if spec.rewards.contains_key(id) {
            "a rewards block"
        } else if spec.agents.contains_key(id) {
            "an agent"
        } else {
            "an experiment"
        };
        return Err(not_a_maze(name, format!("it is {kind}")));
    };
    let kind = &env.kind;
    match kind.params.get("world") {
        Some(Value::Ref(world)) => match spec.mazes.get(world) {
            Some(maze) => Ok(Found {
                maze: maze.clone(),
                what: format!("env `{name}` (maze `{world}`)"),
            }),
            None => {
                let what = if spec.roads.contains_key(world) {
                    "road network"
                } else if spec.arenas.contains_key(world) {
                    "arena"
                } else {
                    "world"
                };
                Err(not_a_maze(
                    name,
                    format!("env `{name}` ({}) runs in the {what} `{world}`", kind.name),
                ))
            }
        },
        _ => {
            let size = |key: &str| match kind.params.get(key) {
                Some(Value::Int(n)) => u32::try_from(*n).ok().filter(|n| *n > 0),
                _ => None,
            };
            match (kind.name.as_str(), size("width"), size("height")) {
                ("playground", Some(w), Some(h)) => Ok(Found {
                    maze: crate::build::open_field(w, h),
                    what: format!("env `{name}` (an open {w} x {h} playground)"),
                }),
                _ => Err(not_a_maze(
                    name,
                    format!("env `{name}` ({}) has no maze world", kind.name),
                )),
            }
        }
    }
}

fn unknown(checked: &Checked, spec: &Spec, item: &str, loader: &dyn Loader) -> FindError {
    let of_kind = |map: &dyn Fn(&str) -> bool| -> Vec<String> {
        checked
            .names
            .iter()
            .filter(|(_, id)| map(id))
            .map(|(n, _)| n.clone())
            .collect()
    };
    let mazes = of_kind(&|id| spec.mazes.contains_key(id));
    let envs = of_kind(&|id| spec.envs.contains_key(id));
    let probe = check_source("<render>", "use std::mazes\n", loader);
    let stdlib: Vec<String> = probe.names.values().cloned().collect();
    let candidates = mazes.iter().chain(&envs).chain(&stdlib).map(String::as_str);
    let hint = did_you_mean(item, candidates);
    FindError::Unknown {
        item: item.to_string(),
        hint,
        mazes,
        envs,
        stdlib,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::check::{check_path, MemoryLoader};
    use std::path::Path;

    const SCRIPT: &str = "use std::mazes::{four_rooms, medium}\nuse \"./extra.reach\"\n\
        maze mine {\n  map: \"\"\"\n    S.\n  \"\"\"\n}\n\
        env grid = grid_maze(medium)\nenv field = playground(7, 5)\n";

    fn find_in(item: &str) -> Result<Found, FindError> {
        let mut loader = MemoryLoader::new();
        loader.insert("dir/main.reach", SCRIPT);
        loader.insert(
            "dir/extra.reach",
            "maze corridor {\n  map: \"\"\"\n    S..G\n  \"\"\"\n}\nroad city = grid(2, 2) {}\n",
        );
        let checked = check_path(Path::new("dir/main.reach"), &loader).expect("readable");
        assert!(checked.spec.is_some(), "script errors: {:?}", checked.diagnostics);
        find(&checked, item, &loader)
    }

    #[test]
    fn names_resolve_as_the_script_sees_them() {
        assert_eq!(find_in("mine").expect("own maze").maze.width, 2);
        let four = find_in("four_rooms").expect("imported, unused");
        assert_eq!(
            (four.maze.width, four.what.as_str()),
            (41, "maze `std::mazes::four_rooms`")
        );
        let grid = find_in("grid").expect("env");
        assert_eq!(grid.what, "env `grid` (maze `std::mazes::medium`)");
        assert_eq!(find_in("std::mazes::hard").expect("stdlib id").maze.width, 57);
        assert_eq!(find_in("corridor").expect("file import").maze.width, 4);
        assert_eq!(find_in("extra.reach::corridor").expect("file id").maze.width, 4);
        let field = find_in("field").expect("playground");
        assert_eq!((field.maze.width, field.maze.height), (7, 5));
    }

    #[test]
    fn wrong_names_get_a_suggestion_and_the_list() {
        let err = find_in("fuor_rooms").expect_err("unknown");
        let text = err.to_string();
        assert!(
            text.starts_with("no maze or env named `fuor_rooms`; did you mean `four_rooms`?"),
            "{text}"
        );
        assert!(text.contains("`corridor`, `four_rooms`, `medium` or `mine`"), "{text}");
        assert!(text.contains("`field` or `grid`"), "{text}");
        assert!(
            text.contains("std::mazes::{four_rooms, four_rooms_sorb, hard,"),
            "{text}"
        );
        let err = find_in("city").expect_err("a road");
        assert!(err.to_string().contains("it is a road"), "{err}");
        let err = find_in("std::mazes::nope").expect_err("unknown");
        assert!(matches!(err, FindError::Unknown { .. }));
    }
}
