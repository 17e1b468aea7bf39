//! The maze or road network a user names on the command line
//! (`reach render FILE ITEM`).
//!
//! ITEM is a name the script can use — one of its items or one it imports —
//! resolved by the checker (`Checked::names`), or a stdlib id such as
//! `std::mazes::hard`. An env stands for its world.

use std::path::Path;

use crate::check::{check_source, Checked, Loader};
use crate::diag::{did_you_mean, one_of};
use crate::render::arena::ArenaScene;
use crate::render::road::RoadScene;
use crate::render::table::TableScene;
use crate::render::{Options, RenderError, Scene};
use crate::spec::{self, Spec, Value};

/// Pixels a tile of a grid world's state gets when no `--scale` is given
/// (MiniGrid's tile size).
pub const GRID_TILE_PX: u32 = 32;

/// A world to draw and what it was found as.
#[derive(Clone, Debug, PartialEq)]
pub struct NamedWorld {
    pub drawing: Drawing,
    /// "maze `std::mazes::hard`", "env `grid` (maze `four_rooms`)",
    /// "road `city`".
    pub what: String,
}

/// What a found item draws.
#[derive(Clone, Debug, PartialEq)]
pub enum Drawing {
    Maze(spec::Maze),
    /// A road network at t = 0 ([`RoadScene::from_spec`]), titled with its name.
    Road(RoadScene),
    /// A robot arena ([`ArenaScene::from_spec`]).
    Arena(ArenaScene),
    /// A pinball table ([`TableScene::from_spec`]); an env's with `--seed`,
    /// the ball where that seed's first episode starts it.
    Table(TableScene),
    /// A `grid_world` env's state at the start of a seed's first episode:
    /// its layout (drawn from the seed when generated), objects and agent.
    Grid {
        state: Box<spec::GridState>,
        /// "env `dk` (door_key(8)), seed 3"
        title: String,
    },
}

impl NamedWorld {
    /// Draw it to `path`, PNG or SVG by the extension, at the default
    /// scale; says what was drawn: "maze `small`, 6 x 5 tiles, 72 x 60 px".
    /// Nothing is written when it cannot be drawn.
    pub fn write(&self, path: &Path) -> Result<String, RenderError> {
        self.write_scaled(path, None)
    }

    /// [`NamedWorld::write`] at `scale` pixels per tile (mazes), metre
    /// (arenas) or road unit (road networks), [`crate::render::SCALES`];
    /// `None`: 12 px a tile, arenas and roads fitted to their long side.
    /// A picture longer than [`crate::render::MAX_SIDE`] on a side is refused.
    pub fn write_scaled(&self, path: &Path, scale: Option<u32>) -> Result<String, RenderError> {
        if let Some(s) = scale {
            if !crate::render::SCALES.contains(&s) {
                return Err(RenderError::Scale(s));
            }
        }
        let fits = |(w, h): (u32, u32)| match scale {
            Some(s) if w.max(h) > crate::render::MAX_SIDE => Err(RenderError::TooBig {
                width: w,
                height: h,
                scale: s,
            }),
            _ => Ok((w, h)),
        };
        let (detail, (w, h)) = match &self.drawing {
            Drawing::Maze(maze) => {
                let options = match scale {
                    Some(s) => Options {
                        tile_px: s,
                        max_px: u32::MAX,
                    },
                    None => Options::default(),
                };
                let size = fits(crate::render::image_size(maze, &options)?)?;
                let size = if maze.objects.is_empty() {
                    crate::render::write(&Scene::new(maze.clone()), &options, path)?;
                    size
                } else {
                    // a maze with objects gets a legend of them
                    crate::render::Format::from_path(path)
                        .ok_or_else(|| RenderError::UnknownFormat(path.to_path_buf()))?;
                    let title = self.what.replace('`', "");
                    let p = crate::render::objects::picture(&Scene::new(maze.clone()), Some(&title), &[], &options)?;
                    crate::render::write_picture(&p, path)?;
                    (p.width, p.height)
                };
                (format!("{} x {} tiles", maze.width, maze.height), size)
            }
            Drawing::Road(scene) => {
                let scene = RoadScene {
                    scale: scale.map(f64::from),
                    ..scene.clone()
                };
                let size = fits(crate::render::road_size(&scene)?)?;
                crate::render::write_road(&scene, path)?;
                let (nodes, edges) = (scene.positions.len(), scene.edges.len());
                (format!("{nodes} nodes and {edges} directed edges"), size)
            }
            Drawing::Arena(scene) => {
                let scene = ArenaScene {
                    scale: scale.map(f64::from),
                    ..scene.clone()
                };
                let size = fits(crate::render::arena_size(&scene)?)?;
                crate::render::write_arena(&scene, path)?;
                let a = &scene.arena;
                let n = a.obstacles.len();
                let s = if n == 1 { "" } else { "s" };
                (format!("{} x {} m with {n} obstacle{s}", a.width, a.height), size)
            }
            Drawing::Table(scene) => {
                let scene = TableScene {
                    scale: scale.map(f64::from),
                    ..scene.clone()
                };
                let size = fits(crate::render::table_size(&scene)?)?;
                crate::render::write_table(&scene, path)?;
                let t = &scene.table;
                (format!("{} polygons, ball radius {}", t.polygons.len(), t.ball), size)
            }
            Drawing::Grid { state, title } => {
                // objects need room: MiniGrid's 32 px a tile unless told
                let options = Options {
                    tile_px: scale.unwrap_or(GRID_TILE_PX),
                    max_px: match scale {
                        Some(_) => u32::MAX,
                        None => Options::default().max_px,
                    },
                };
                fits(crate::render::image_size(&state.maze, &options)?)?;
                let size = crate::render::objects::write_state(state, title, &options, path)?;
                let m = &state.maze;
                let n = m.objects.len();
                let s = if n == 1 { "" } else { "s" };
                (format!("{} x {} tiles, {n} object{s}", m.width, m.height), size)
            }
        };
        Ok(format!("{}, {detail}, {w} x {h} px", self.what))
    }

    /// The maze to print as text, or why there is none: road networks and
    /// arenas are drawn only as pictures. A grid world's state prints as its
    /// maze as it stands, the agent's tile as the start.
    pub fn as_text(&self) -> Result<spec::Maze, String> {
        let kind = match &self.drawing {
            Drawing::Maze(maze) => return Ok(maze.clone()),
            Drawing::Grid { state, .. } => {
                let mut maze = state.maze.clone();
                maze.starts = vec![state.agent.at];
                return Ok(maze);
            }
            Drawing::Road(_) => "road networks",
            Drawing::Arena(_) => "arenas",
            Drawing::Table(_) => "pinball tables",
        };
        Err(format!(
            "cannot print {} as text: {kind} are drawn only as pictures",
            self.what
        ))
    }

    /// The maze, when the item is one (or an env in one).
    pub fn maze(&self) -> Option<&spec::Maze> {
        match &self.drawing {
            Drawing::Maze(maze) => Some(maze),
            Drawing::Road(_) | Drawing::Arena(_) | Drawing::Table(_) | Drawing::Grid { .. } => None,
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub enum FindError {
    /// No maze, road or env has that name.
    Unknown {
        item: String,
        hint: Option<String>,
        /// What could have been named instead.
        known: Box<Known>,
    },
    /// The item exists but has no maze or road network to draw.
    NotAMaze { item: String, reason: String },
    /// `--seed` for an item that draws nothing from a seed.
    NoSeed { item: String, what: String },
}

/// The names `reach render` could have been given.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Known {
    /// The maze, road and env names the script can see.
    pub mazes: Vec<String>,
    pub roads: Vec<String>,
    pub envs: Vec<String>,
    /// The stdlib's maze ids, `std::mazes::…`.
    pub stdlib: Vec<String>,
}

impl Known {
    /// One line per kind of name: `mazes in the script: …`.
    fn lines(&self) -> Vec<String> {
        let Known {
            mazes,
            roads,
            envs,
            stdlib,
        } = self;
        let list = |names: &[String]| {
            if names.is_empty() {
                "none".to_string()
            } else {
                one_of(names)
            }
        };
        let mut lines = vec![format!("mazes in the script: {}", list(mazes))];
        if !roads.is_empty() {
            lines.push(format!("roads in the script: {}", list(roads)));
        }
        lines.push(format!("envs in the script: {}", list(envs)));
        if !stdlib.is_empty() {
            let names: Vec<&str> = stdlib
                .iter()
                .map(|id| id.strip_prefix("std::mazes::").unwrap_or(id))
                .collect();
            lines.push(format!("stdlib mazes: std::mazes::{{{}}}", names.join(", ")));
        }
        lines
    }
}

impl std::fmt::Display for FindError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FindError::Unknown { item, hint, known } => {
                write!(f, "no maze or env named `{item}`")?;
                if let Some(hint) = hint {
                    write!(f, "; {hint}")?;
                }
                for line in known.lines() {
                    write!(f, "\n  {line}")?;
                }
                Ok(())
            }
            FindError::NotAMaze { item, reason } => write!(f, "cannot draw `{item}`: {reason}"),
            FindError::NoSeed { item, what } => write!(
                f,
                "`{item}` is {what}, which a seed does not change: `--seed` picks the first episode of a `grid_world` or `pinball` env"
            ),
        }
    }
}

/// The suggestion as help, the names that could have been given as notes.
impl From<FindError> for crate::diag::Diagnostic {
    fn from(e: FindError) -> Self {
        use crate::diag::{codes, Diagnostic};
        match &e {
            FindError::Unknown { item, hint, known } => known.lines().into_iter().fold(
                Diagnostic::error(codes::UNKNOWN_ITEM, format!("no maze or env named `{item}`"))
                    .maybe_help(hint.clone()),
                Diagnostic::note,
            ),
            FindError::NotAMaze { .. } => Diagnostic::error(codes::NOTHING_TO_DRAW, e.to_string()),
            FindError::NoSeed { item, .. } => {
                Diagnostic::error(codes::BAD_ARGUMENT, e.to_string()).help(format!("draw `{item}` without `--seed`"))
            }
        }
    }
}

impl std::error::Error for FindError {}

/// Find the maze or road network `item` names in a checked script.
pub fn find(checked: &Checked, item: &str, loader: &dyn Loader) -> Result<NamedWorld, FindError> {
    find_seeded(checked, item, loader, None)
}

/// [`find`], an env drawn at the start of seed `seed`'s first episode (the
/// env's stream of a job of that seed): a `grid_world` always (seed 0 when
/// `None`), a `pinball` env with its ball when a seed is given. A seed for
/// anything else is refused.
pub fn find_seeded(
    checked: &Checked,
    item: &str,
    loader: &dyn Loader,
    seed: Option<u64>,
) -> Result<NamedWorld, FindError> {
    let found = find_world(checked, item, loader, seed)?;
    let seeded = match &found.drawing {
        Drawing::Grid { .. } => true,
        Drawing::Table(t) => t.ball.is_some(),
        _ => false,
    };
    match seed {
        Some(_) if !seeded => Err(FindError::NoSeed {
            item: item.to_string(),
            what: found.what.replace("` (", "`, in ").trim_end_matches(')').to_string(),
        }),
        _ => Ok(found),
    }
}

fn find_world(checked: &Checked, item: &str, loader: &dyn Loader, seed: Option<u64>) -> Result<NamedWorld, FindError> {
    let Some(spec) = checked.spec.as_ref() else {
        return Err(FindError::NotAMaze {
            item: item.to_string(),
            reason: "the script has errors".into(),
        });
    };
    if let Some(id) = checked.names.get(item) {
        return lookup(spec, item, id, seed);
    }
    if spec.mazes.contains_key(item) || spec.roads.contains_key(item) || spec.envs.contains_key(item) {
        return lookup(spec, item, item, seed);
    }
    // A stdlib id the script does not import: import it on its own.
    if let Some((module, name)) = item.rsplit_once("::") {
        if crate::stdlib::module(module).is_some() && !name.is_empty() {
            let probe = check_source("<render>", &format!("use {module}::{{{name}}}\n"), loader);
            if let (Some(spec), Some(id)) = (&probe.spec, probe.names.get(name)) {
                return lookup(spec, item, id, seed);
            }
        }
    }
    Err(unknown(checked, spec, item, loader))
}

fn not_a_maze(item: &str, reason: impl Into<String>) -> FindError {
    let reason = reason.into();
    FindError::NotAMaze {
        item: item.to_string(),
        reason: format!(
            "{reason}; `reach render` draws mazes, road networks, arenas, pinball tables and the worlds of their envs"
        ),
    }
}

/// The road `id` at t = 0, titled with its name (the id's last part).
fn road_scene(road: &spec::Road, id: &str) -> Drawing {
    let mut scene = RoadScene::from_spec(road);
    let name = id.rsplit("::").next().unwrap_or(id);
    scene.title = Some(format!("road {name}"));
    Drawing::Road(scene)
}

/// The env `id` built and reset on seed `seed`'s env stream (a job's).
fn reset_env(spec: &Spec, name: &str, id: &str, seed: u64) -> Result<Box<dyn crate::env::GoalEnv + Send>, FindError> {
    use rand::SeedableRng;
    let mut env =
        crate::build::env(spec, id, &mut crate::build::Worlds::default()).map_err(|e| FindError::NotAMaze {
            item: name.to_string(),
            reason: format!("the env cannot be built: {e}"),
        })?;
    let mut rng = crate::env::Rng::seed_from_u64(seed);
    rng.set_stream(2);
    env.reset(&mut rng);
    Ok(env)
}

/// The world's words for a grid_world's `world:` parameter: `maze `m``,
/// `door_key(8)`.
fn world_words(value: Option<&Value>) -> String {
    match value {
        Some(Value::Ref(id)) => format!("maze `{id}`"),
        Some(Value::Call(c)) => {
            let args: Vec<String> = c
                .params
                .iter()
                .map(|(k, v)| format!("{k}: {}", value_text(v)))
                .collect();
            format!("{}({})", c.name, args.join(", "))
        }
        Some(Value::Word(w)) => format!("{w}()"),
        _ => "a generated layout".into(),
    }
}

fn value_text(v: &Value) -> String {
    match v {
        Value::Int(n) => n.to_string(),
        Value::Float(x) => x.to_string(),
        Value::Word(w) | Value::Ref(w) => w.clone(),
        other => format!("{other:?}"),
    }
}

/// The item `id` of `spec` as a maze or road to draw; `name` is how messages
/// call it.
fn lookup(spec: &Spec, name: &str, id: &str, seed: Option<u64>) -> Result<NamedWorld, FindError> {
    if let Some(maze) = spec.mazes.get(id) {
        return Ok(NamedWorld {
            drawing: Drawing::Maze(maze.clone()),
            what: format!("maze `{id}`"),
        });
    }
    if let Some(road) = spec.roads.get(id) {
        return Ok(NamedWorld {
            drawing: road_scene(road, id),
            what: format!("road `{id}`"),
        });
    }
    if let Some(arena) = spec.arenas.get(id) {
        return Ok(NamedWorld {
            drawing: Drawing::Arena(ArenaScene::from_spec(arena)),
            what: format!("arena `{id}`"),
        });
    }
    if let Some(table) = spec.tables.get(id) {
        return Ok(NamedWorld {
            drawing: Drawing::Table(TableScene::from_spec(table)),
            what: format!("table `{id}`"),
        });
    }
    let Some(env) = spec.envs.get(id) else {
        let kind = if spec.rewards.contains_key(id) {
            "a rewards block"
        } else if spec.agents.contains_key(id) {
            "an agent"
        } else {
            "an experiment"
        };
        return Err(not_a_maze(name, format!("it is {kind}")));
    };
    let kind = &env.kind;
    if kind.name == "grid_world" {
        let seed = seed.unwrap_or(0);
        let built = reset_env(spec, name, id, seed)?;
        let Some(state) = built.grid_state() else {
            return Err(not_a_maze(name, format!("env `{name}` has no grid state")));
        };
        let world = world_words(kind.params.get("world"));
        return Ok(NamedWorld {
            drawing: Drawing::Grid {
                state: Box::new(state),
                title: format!("env {name} ({}), seed {seed}", world.replace('`', "")),
            },
            what: format!("env `{name}` ({world}, seed {seed})"),
        });
    }
    match kind.params.get("world") {
        Some(Value::Ref(world)) => match (spec.mazes.get(world), spec.roads.get(world)) {
            (Some(maze), _) => Ok(NamedWorld {
                drawing: Drawing::Maze(maze.clone()),
                what: format!("env `{name}` (maze `{world}`)"),
            }),
            (None, Some(road)) => Ok(NamedWorld {
                drawing: road_scene(road, world),
                what: format!("env `{name}` (road `{world}`)"),
            }),
            (None, None) => match (spec.arenas.get(world), spec.tables.get(world)) {
                (Some(arena), _) => Ok(NamedWorld {
                    drawing: Drawing::Arena(ArenaScene::from_spec(arena)),
                    what: format!("env `{name}` (arena `{world}`)"),
                }),
                (None, Some(table)) => {
                    let mut scene = TableScene::from_spec(table);
                    let mut what = format!("env `{name}` (table `{world}`)");
                    if let Some(seed) = seed {
                        let built = reset_env(spec, name, id, seed)?;
                        let mut at = vec![0.0; built.goal_dim()];
                        built.achieved(&mut at);
                        if let [x, y, ..] = at[..] {
                            scene.ball = Some((x, y));
                            what = format!("env `{name}` (table `{world}`, seed {seed})");
                        }
                    }
                    Ok(NamedWorld {
                        drawing: Drawing::Table(scene),
                        what,
                    })
                }
                (None, None) => Err(not_a_maze(
                    name,
                    format!("env `{name}` ({}) runs in the world `{world}`", kind.name),
                )),
            },
        },
        // an env with no world of its own may still move in a maze it
        // makes (the playground's open field): its descriptor says
        _ => match crate::registry::Registry::get()
            .env(&kind.name)
            .and_then(|d| (d.maze)(spec, crate::spec::Params::new(name, kind)))
        {
            Some((maze, _)) => Ok(NamedWorld {
                what: format!("env `{name}` (an open {} x {} {})", maze.width, maze.height, kind.name),
                drawing: Drawing::Maze(maze),
            }),
            None => Err(not_a_maze(
                name,
                format!("env `{name}` ({}) has no maze or road world", kind.name),
            )),
        },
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
    let roads = of_kind(&|id| spec.roads.contains_key(id));
    let envs = of_kind(&|id| spec.envs.contains_key(id));
    let probe = check_source("<render>", "use std::mazes\n", loader);
    let stdlib: Vec<String> = probe.names.values().cloned().collect();
    let candidates = mazes
        .iter()
        .chain(&roads)
        .chain(&envs)
        .chain(&stdlib)
        .map(String::as_str);
    let hint = did_you_mean(item, candidates);
    FindError::Unknown {
        item: item.to_string(),
        hint,
        known: Box::new(Known {
            mazes,
            roads,
            envs,
            stdlib,
        }),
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

    const EXTRA: &str = "maze corridor {\n  map: \"\"\"\n    S..G\n  \"\"\"\n}\nroad city = grid(2, 2) {}\n";

    fn find_with(main: &str, item: &str) -> Result<NamedWorld, FindError> {
        let mut loader = MemoryLoader::new();
        loader.insert("dir/main.reach", main);
        loader.insert("dir/extra.reach", EXTRA);
        let checked = check_path(Path::new("dir/main.reach"), &loader).expect("readable");
        assert!(checked.spec.is_some(), "script errors: {:?}", checked.diagnostics);
        find(&checked, item, &loader)
    }

    fn find_in(item: &str) -> Result<NamedWorld, FindError> {
        find_with(SCRIPT, item)
    }

    /// The maze `item` names.
    fn maze_in(item: &str) -> spec::Maze {
        let found = find_in(item).expect("found");
        found.maze().cloned().expect("a maze")
    }

    /// The road scene `item` names in `main`.
    fn road_in(main: &str, item: &str) -> (RoadScene, String) {
        match find_with(main, item).expect("found") {
            NamedWorld {
                drawing: Drawing::Road(scene),
                what,
            } => (scene, what),
            other => panic!("not a road: {other:?}"),
        }
    }

    #[test]
    fn names_resolve_as_the_script_sees_them() {
        assert_eq!(maze_in("mine").width, 2);
        let four = find_in("four_rooms").expect("imported, unused");
        assert_eq!(
            (four.maze().map(|m| m.width), four.what.as_str()),
            (Some(41), "maze `std::mazes::four_rooms`")
        );
        let grid = find_in("grid").expect("env");
        assert_eq!(grid.what, "env `grid` (maze `std::mazes::medium`)");
        assert_eq!(maze_in("std::mazes::hard").width, 57);
        assert_eq!(maze_in("corridor").width, 4);
        assert_eq!(maze_in("extra.reach::corridor").width, 4);
        let field = maze_in("field");
        assert_eq!((field.width, field.height), (7, 5));
    }

    #[test]
    fn roads_and_their_envs_resolve_to_road_scenes() {
        let (city, what) = road_in(SCRIPT, "city");
        assert_eq!(what, "road `extra.reach::city`");
        assert_eq!(city.title.as_deref(), Some("road city"));
        assert_eq!(city.positions, [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)]);
        assert_eq!(city.edges.len(), 8);
        assert!(city.targets.is_empty() && city.start.is_none());
        assert_eq!(city.lights, [None; 4]);

        let main = "road town {\n  node a (0, 0)\n  node b (100, 0) light(green: 4, red: 2)\n  \
            node c (100, 80) light(green: 2, red: 3, offset: 3)\n  a <-> b\n  b -> c\n  \
            targets: [c, a]\n  start: b\n}\n\
            road lottery = grid(3, 3) {\n  targets: random(p: 0.5)\n  lights: random(p: 0.5)\n  start: random_free\n}\n\
            env traffic = road_env(town)\n";
        let (town, what) = road_in(main, "town");
        assert_eq!(what, "road `town`");
        assert_eq!(town.names, ["a", "b", "c"]);
        assert_eq!(town.edges, [(0, 1), (1, 0), (1, 2)]);
        assert_eq!(town.lights, [None, Some(false), Some(true)]);
        assert_eq!(town.targets, [2, 0]);
        assert_eq!(town.start, Some(1));
        let (env, what) = road_in(main, "traffic");
        assert_eq!(what, "env `traffic` (road `town`)");
        assert_eq!(
            (env.title.as_deref(), env.positions),
            (Some("road town"), town.positions)
        );
        // Random targets, lights and starts are left out.
        let (lottery, _) = road_in(main, "lottery");
        assert_eq!(lottery.positions.len(), 9);
        assert!(lottery.targets.is_empty() && lottery.start.is_none());
        assert!(lottery.lights.iter().all(Option::is_none));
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
        assert!(text.contains("roads in the script: `city`"), "{text}");
        assert!(text.contains("`field` or `grid`"), "{text}");
        assert!(
            text.contains("std::mazes::{four_rooms, four_rooms_sorb, hard,"),
            "{text}"
        );
        let err = find_in("ctiy").expect_err("unknown");
        assert!(err.to_string().contains("did you mean `city`?"), "{err}");
        let err = find_in("std::mazes::nope").expect_err("unknown");
        assert!(matches!(err, FindError::Unknown { .. }));
        let table = "use std::tables::{pinball_box}\nenv ball = pinball(pinball_box)\n";
        let found = find_with(table, "pinball_box").expect("a table is drawn");
        assert!(matches!(&found.drawing, Drawing::Table(s) if s.table.polygons.len() == 5));
        assert_eq!(found.what, "table `std::tables::pinball_box`");
        let found = find_with(table, "ball").expect("an env on a table is drawn");
        assert_eq!(found.what, "env `ball` (table `std::tables::pinball_box`)");
        assert!(found.as_text().is_err(), "tables are pictures only");
        let arena = "arena stage {\n  size: (4.0, 3.0)\n}\nenv robot = lidar_nav(stage)\nagent a { policy: random }\n";
        let found = find_with(arena, "stage").expect("an arena is drawn");
        assert!(
            matches!(&found.drawing, Drawing::Arena(s) if s.arena.width == 4.0),
            "{found:?}"
        );
        assert_eq!(found.what, "arena `stage`");
        let found = find_with(arena, "robot").expect("an env in an arena is drawn");
        assert_eq!(found.what, "env `robot` (arena `stage`)");
        let err = find_with(arena, "a").expect_err("an agent");
        assert_eq!(
            err.to_string(),
            "cannot draw `a`: it is an agent; `reach render` draws mazes, road networks, arenas, pinball tables and the worlds of their envs"
        );
    }
}
