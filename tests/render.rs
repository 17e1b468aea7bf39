//! `reach render` end to end: pictures with the right size and pixels, SVG
//! with one rect per wall tile, byte-identical output, ASCII that checks back
//! to the same maze, and the exit-code contract for bad items and paths.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use reach::check::{check_source, MemoryLoader};
use reach::spec::{Layout, Maze};

fn reach() -> Command {
    Command::new(env!("CARGO_BIN_EXE_reach"))
}

/// A fresh directory for one test.
fn scratch(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("render").join(test);
    // A leftover from an earlier run is removed; a missing one is fine.
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch directory");
    dir
}

const SCRIPT: &str = r#"use std::mazes::{four_rooms}

/// Asymmetric on purpose: S top-left, G bottom-right, a wall tile at (3, 1).
maze small {
  map: """
    ######
    #S.#.#
    #....#
    #..#G#
    ######
  """
}

maze two_rooms {
  thin: """
    +--+--+--+--+
    |S    |     |
    +  +  +--+  +
    |     |    G|
    +--+--+--+--+
  """
}

env grid = grid_maze(four_rooms)
"#;

/// The test script in `dir`.
fn script(dir: &Path) -> PathBuf {
    let path = dir.join("mazes.reach");
    std::fs::write(&path, SCRIPT).expect("write script");
    path
}

fn run(args: &[&std::ffi::OsStr]) -> Output {
    reach().args(args).output().expect("reach runs")
}

fn render(file: &Path, item: &str, rest: &[&str]) -> Output {
    let mut cmd = reach();
    cmd.arg("render").arg(file).arg(item).args(rest);
    cmd.output().expect("reach runs")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn stdout(out: &Output) -> String {
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Decode a PNG into (width, height, RGB bytes).
fn decode(path: &Path) -> (u32, u32, Vec<u8>) {
    let file = std::fs::File::open(path).expect("the PNG exists");
    let mut reader = png::Decoder::new(file).read_info().expect("a PNG header");
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).expect("a PNG frame");
    assert_eq!(info.color_type, png::ColorType::Rgb, "RGB pixels");
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

fn checked_maze(text: &str, name: &str) -> Maze {
    let checked = check_source("roundtrip.reach", text, &MemoryLoader::new());
    let spec = checked
        .spec
        .unwrap_or_else(|| panic!("the ASCII does not check:\n{text}\n{:?}", checked.diagnostics));
    spec.mazes[name].clone()
}

/// A maze item with the given map field, each line indented.
fn maze_item(name: &str, key: &str, ascii: &str) -> String {
    let body: String = ascii.lines().map(|l| format!("    {l}\n")).collect();
    format!("maze {name} {{\n  {key}: \"\"\"\n{body}  \"\"\"\n}}\n")
}

#[test]
fn png_has_the_fixed_scale_and_row_zero_at_the_top() {
    let dir = scratch("png");
    let file = script(&dir);
    let out_path = dir.join("small.png");
    let out = render(&file, "small", &["-o", out_path.to_str().expect("utf-8 path")]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stdout(&out).contains("6 x 5 tiles, 72 x 60 px"), "{}", stdout(&out));
    let (w, h, pixels) = decode(&out_path);
    assert_eq!((w, h), (6 * 12, 5 * 12));
    let at = |col: u32, row: u32| {
        // The centre of a tile.
        let (x, y) = (col * 12 + 6, row * 12 + 6);
        let i = 3 * (y * w + x) as usize;
        (pixels[i], pixels[i + 1], pixels[i + 2])
    };
    assert_eq!(at(0, 0), reach::render::WALL);
    assert_eq!(at(3, 1), reach::render::WALL, "the wall tile in row 1");
    assert_eq!(at(3, 2), reach::render::FREE, "row 2 is open below it");
    assert_eq!(at(1, 1), reach::render::START, "S at the top left");
    assert_eq!(at(4, 3), reach::render::GOAL, "G at the bottom right");
}

#[test]
fn svg_has_one_rect_per_wall_tile() {
    let dir = scratch("svg");
    let file = script(&dir);
    let out_path = dir.join("small.svg");
    let out = render(&file, "small", &["-o", out_path.to_str().expect("utf-8 path")]);
    assert!(out.status.success(), "{}", stderr(&out));
    let svg = std::fs::read_to_string(&out_path).expect("the SVG exists");
    assert!(svg.starts_with("<svg width=\"72\" height=\"60\""), "{svg}");
    let walls = SCRIPT
        .split("maze two_rooms")
        .next()
        .map(|small| small.matches('#').count())
        .expect("the small maze");
    assert_eq!(walls, 20);
    let wall_rects = svg
        .lines()
        .filter(|l| l.starts_with("<rect") && l.contains("fill=\"#263238\""))
        .count();
    assert_eq!(wall_rects, walls, "{svg}");
    assert_eq!(svg.matches("<circle").count(), 1, "one goal");
}

#[test]
fn the_same_maze_gives_the_same_bytes() {
    let dir = scratch("deterministic");
    let file = script(&dir);
    for ext in ["png", "svg"] {
        let mut outputs = Vec::new();
        for i in 0..2 {
            let path = dir.join(format!("hard_{i}.{ext}"));
            let out = render(&file, "std::mazes::hard", &["-o", path.to_str().expect("utf-8 path")]);
            assert!(out.status.success(), "{}", stderr(&out));
            outputs.push(std::fs::read(&path).expect("written"));
        }
        assert_eq!(outputs[0], outputs[1], "{ext} output differs between runs");
    }
    let thin = dir.join("thin.svg");
    let out = render(&file, "two_rooms", &["-o", thin.to_str().expect("utf-8 path")]);
    assert!(out.status.success(), "{}", stderr(&out));
}

#[test]
fn ascii_checks_back_to_the_same_maze() {
    let dir = scratch("ascii");
    let file = script(&dir);
    let original = reach::check::check_path(&file, &reach::check::DiskLoader)
        .expect("readable")
        .spec
        .expect("the script checks");
    for (name, key) in [("two_rooms", "thin"), ("small", "map")] {
        let out = render(&file, name, &["--ascii"]);
        assert!(out.status.success(), "{}", stderr(&out));
        assert!(out.stderr.is_empty(), "no warnings: {}", stderr(&out));
        let text = stdout(&out);
        let back = checked_maze(&maze_item(name, key, &text), name);
        let mut want = original.mazes[name].clone();
        want.doc = None;
        assert_eq!(back, want, "{name} through --ascii:\n{text}");
    }
    let thin = stdout(&render(&file, "two_rooms", &["--ascii"]));
    assert_eq!(
        thin,
        "+--+--+--+--+\n|S    |     |\n+  +  +--+  +\n|     |   G |\n+--+--+--+--+\n"
    );
    // An env prints its world.
    let grid = render(&file, "grid", &["--ascii"]);
    let four = render(&file, "four_rooms", &["--ascii"]);
    assert!(grid.status.success() && four.status.success());
    assert_eq!(grid.stdout, four.stdout);
    assert!(stdout(&four).starts_with("#########################################\n#...................#"));
}

#[test]
fn every_stdlib_maze_survives_ascii() {
    let (file, text) = reach::stdlib::module("std::mazes").expect("std::mazes");
    let spec = check_source(file, text, &MemoryLoader::new()).spec.expect("checks");
    for (name, maze) in &spec.mazes {
        let key = match maze.layout {
            Layout::Blocks { .. } => "map",
            Layout::Walls { .. } => "thin",
        };
        let ascii = reach::render::ascii(maze);
        assert!(ascii.notes.is_empty(), "{name}: {:?}", ascii.notes);
        let mut want = maze.clone();
        want.doc = None;
        assert_eq!(checked_maze(&maze_item(name, key, &ascii.text), name), want, "{name}");
    }
}

#[test]
fn unknown_items_exit_2_with_a_suggestion() {
    let dir = scratch("unknown");
    let file = script(&dir);
    let out = render(&file, "two_room", &["--ascii"]);
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert!(
        err.starts_with("error[E0810]: no maze or env named `two_room`\n")
            && err.contains("= help: did you mean `two_rooms`?"),
        "{err}"
    );
    assert!(
        err.contains("mazes in the script: `four_rooms`, `small` or `two_rooms`"),
        "{err}"
    );
    assert!(err.contains("envs in the script: `grid`"), "{err}");
    assert!(err.contains("stdlib mazes: std::mazes::{four_rooms,"), "{err}");
    assert!(out.stdout.is_empty());

    let out = render(&file, "std::mazes::hardd", &["--ascii"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("did you mean `std::mazes::hard`?"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn bad_output_paths_exit_2_and_write_nothing() {
    let dir = scratch("paths");
    let file = script(&dir);
    let missing = dir.join("no_such_dir").join("x.png");
    let out = render(&file, "small", &["-o", missing.to_str().expect("utf-8 path")]);
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert!(
        err.starts_with(&format!("error[E0802]: cannot write `{}`", missing.display())),
        "{err}"
    );
    assert!(!missing.exists());

    // A directory is not a file either.
    let taken = dir.join("taken.svg");
    std::fs::create_dir_all(&taken).expect("a directory");
    let out = render(&file, "small", &["-o", taken.to_str().expect("utf-8 path")]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("cannot write"), "{}", stderr(&out));

    let jpg = dir.join("x.jpg");
    let out = render(&file, "small", &["-o", jpg.to_str().expect("utf-8 path")]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("use a `.png` or `.svg` file name"),
        "{}",
        stderr(&out)
    );
    assert!(!jpg.exists());

    // Neither `-o` nor `--ascii`: a usage error.
    let out = render(&file, "small", &[]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn script_errors_are_reported_and_exit_1() {
    let dir = scratch("errors");
    let file = dir.join("broken.reach");
    std::fs::write(&file, "maze m {\n  map: \"\"\"\n    #S#\n    ##\n  \"\"\"\n}\n").expect("write");
    let out = run(&[
        "render".as_ref(),
        file.as_os_str(),
        "m".as_ref(),
        "--ascii".as_ref(),
        "--color".as_ref(),
        "never".as_ref(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    let err = stderr(&out);
    assert!(err.contains("error[E0301]"), "{err}");
    assert!(err.contains("could not check the script: 1 error"), "{err}");
    assert!(out.stdout.is_empty());

    let out = render(&dir.join("missing.reach"), "m", &["--ascii"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn the_readme_pictures_are_up_to_date() {
    let dir = scratch("docs");
    for name in ["four_rooms", "medium", "hard", "mixed"] {
        let path = dir.join(format!("{name}.png"));
        let out = render(
            Path::new("stdlib/mazes.reach"),
            name,
            &["-o", path.to_str().expect("utf-8 path")],
        );
        assert!(out.status.success(), "{}", stderr(&out));
        let committed = std::fs::read(format!("docs/mazes/{name}.png")).expect("docs/mazes has the picture");
        assert!(
            std::fs::read(&path).expect("written") == committed,
            "docs/mazes/{name}.png is stale: redraw it with \
             `cargo run -- render stdlib/mazes.reach {name} -o docs/mazes/{name}.png`"
        );
    }
    for name in ["door_key_5", "taxi"] {
        let path = dir.join(format!("{name}.png"));
        let out = render(
            Path::new("experiments/grid_worlds.reach"),
            name,
            &["--seed", "0", "-o", path.to_str().expect("utf-8 path")],
        );
        assert!(out.status.success(), "{}", stderr(&out));
        let committed = std::fs::read(format!("docs/mazes/{name}.png")).expect("docs/mazes has the picture");
        assert!(
            std::fs::read(&path).expect("written") == committed,
            "docs/mazes/{name}.png is stale: redraw it with \
             `cargo run -- render experiments/grid_worlds.reach {name} --seed 0 -o docs/mazes/{name}.png`"
        );
    }
}

#[test]
fn an_arena_is_drawn_in_metres_with_y_up() {
    let dir = scratch("arena");
    let file = dir.join("arena.reach");
    std::fs::write(
        &file,
        "arena room {\n  size: (4.0, 2.0)\n  box (1.0, 0.5) size (0.4, 0.4)\n  start: (3.0, 1.5)\n}\n\
         env robot = lidar_nav(room)\n",
    )
    .expect("the script is written");
    let out_path = dir.join("room.png");
    let out = render(&file, "robot", &["-o", out_path.to_str().expect("utf-8 path")]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        stdout(&out).contains("env `robot` (arena `room`), 4 x 2 m with 1 obstacle, 824 x 424 px"),
        "{}",
        stdout(&out)
    );
    let (w, h, pixels) = decode(&out_path);
    assert_eq!((w, h), (824, 424));
    // 200 px a metre inside a 12 px margin, y = 0 at the bottom
    let at = |x: f64, y: f64| {
        let (px, py) = ((12.0 + 200.0 * x) as u32, (12.0 + 200.0 * (2.0 - y)) as u32);
        let i = 3 * (py * w + px) as usize;
        (pixels[i], pixels[i + 1], pixels[i + 2])
    };
    assert_eq!(at(1.0, 0.5), reach::render::WALL, "the box, low on the left");
    assert_eq!(at(1.0, 1.5), reach::render::FREE, "above it");
    assert_eq!(at(3.0, 1.5), reach::render::START, "the start, high on the right");
    let out = render(&file, "room", &["--ascii"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("arenas are drawn only as pictures"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn scale_sets_the_pixels_per_tile_or_metre_and_is_refused_out_of_range() {
    let dir = scratch("scale");
    let file = script(&dir);
    let png = |name: &str| dir.join(name).to_str().expect("utf-8 path").to_string();
    // a maze at 30 px a tile: 6 x 5 tiles
    let out = render(&file, "small", &["-o", &png("small30.png"), "--scale", "30"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stdout(&out).contains("6 x 5 tiles, 180 x 150 px"), "{}", stdout(&out));
    let (w, h, pixels) = decode(&dir.join("small30.png"));
    assert_eq!((w, h), (180, 150));
    let i = 3 * ((30 + 15) * w + 3 * 30 + 15) as usize;
    assert_eq!(
        (pixels[i], pixels[i + 1], pixels[i + 2]),
        reach::render::WALL,
        "tile (3, 1) at 30 px"
    );
    // 1 px a tile is the smallest scale
    let out = render(&file, "small", &["-o", &png("small1.png"), "--scale", "1"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(decode(&dir.join("small1.png")).0, 6);
    // an arena at 50 px a metre: 4 x 2 m inside the 12 px margin
    let arena = dir.join("arena.reach");
    std::fs::write(
        &arena,
        "arena room {\n  size: (4.0, 2.0)\n}\nenv robot = lidar_nav(room)\n",
    )
    .expect("the script is written");
    let out = render(&arena, "room", &["-o", &png("room.png"), "--scale", "50"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(decode(&dir.join("room.png")).0, 4 * 50 + 24);
    assert_eq!(decode(&dir.join("room.png")).1, 2 * 50 + 24);
    // out of range: a usage error naming the range, and nothing written
    for bad in ["0", "257"] {
        let out = render(&file, "small", &["-o", &png("bad.png"), "--scale", bad]);
        assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
        assert!(
            stderr(&out).contains("E0803") && stderr(&out).contains("1 to 256 pixels per tile"),
            "{}",
            stderr(&out)
        );
        assert!(!dir.join("bad.png").exists());
    }
    // a picture longer than the largest side is refused, naming its size
    let huge = dir.join("huge.reach");
    std::fs::write(&huge, "arena hall {\n  size: (100.0, 10.0)\n}\n").expect("the script is written");
    let out = render(&huge, "hall", &["-o", &png("hall.png"), "--scale", "200"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("20024 x 2024 px"), "{}", stderr(&out));
    assert!(!dir.join("hall.png").exists());
}

const GENERATED: &str = r#"
maze perfect = backtracker(size: 11, seed: 3)
maze halls = rooms(size: 15, seed: 2)
maze coil = spiral(size: 9, seed: 5)
maze teeth = comb(size: 11, seed: 6)
"#;

/// A fixed seed draws a fixed maze: the generators' ASCII is pinned here,
/// so a change to a generator or to the RNG stream it draws from fails it.
/// The drawing checks back (as a `map:`) to the generated maze, and renders
/// as a picture.
#[test]
fn generated_mazes_draw_a_fixed_ascii_per_seed_and_check_back() {
    let dir = scratch("generated");
    let file = dir.join("generated.reach");
    std::fs::write(&file, GENERATED).expect("write script");
    let want = [
        (
            "perfect",
            "###########\n#S..#.....#\n###.#.#.###\n#.#.#G#...#\n#.#.###.#.#\n#.#...#.#.#\n#.###.###.#\n#...#...#.#\n#.#.###.#.#\n#.#.......#\n###########\n",
        ),
        (
            "halls",
            "###############\n#S........#...#\n#...#.....#...#\n#...#.....#...#\n#...#.....#.###\n#...#.........#\n#...#.....#...#\n#...#.....#...#\n#######.#######\n#...#...#....G#\n#...#...#.....#\n#...#...#.....#\n#...#...#.....#\n#.............#\n###############\n",
        ),
        (
            "coil",
            "#########\n#......S#\n#.#######\n#.#.....#\n#.#.###.#\n#.#..G#.#\n#.#####.#\n#.......#\n#########\n",
        ),
        (
            "teeth",
            "###########\n###########\n###########\n#.#.#.#####\n#.#.#.#####\n#.#.#.#.#G#\n#.#.#.#.#.#\n#.#.#.#.#.#\n#.#.#.#.#.#\n#S........#\n###########\n",
        ),
    ];
    let original = checked_maze(GENERATED, "perfect");
    assert!(original.generator.is_some(), "the spec names the generator");
    for (name, ascii) in want {
        let out = render(&file, name, &["--ascii"]);
        assert!(out.status.success(), "{}", stderr(&out));
        assert_eq!(stdout(&out), ascii, "{name}");
        let mut generated = checked_maze(GENERATED, name);
        generated.generator = None;
        assert_eq!(checked_maze(&maze_item(name, "map", ascii), name), generated, "{name}");
        let png = dir.join(format!("{name}.png"));
        let out = render(&file, name, &["-o", png.to_str().expect("utf-8 path")]);
        assert!(out.status.success(), "{}", stderr(&out));
        let (w, h, _) = decode(&png);
        assert_eq!(w, h, "{name}: a square maze draws square");
    }
}

const GRIDS: &str = r#"
maze rooms {
  map: """
    #######
    #S.#..#
    #.K#..#
    #..D.G#
    #######
  """
}
env doors = grid_world(rooms)
env dk8 = grid_world(door_key(8))
env cab = grid_world(taxi()) { motion: compass }
env crates = grid_world(sokoban(7, 7, 2)) { motion: compass }
"#;

/// The tile of the first `glyph` in a block map's text.
fn tile_of(ascii: &str, glyph: char) -> (u32, u32) {
    ascii
        .lines()
        .enumerate()
        .find_map(|(r, l)| l.chars().position(|c| c == glyph).map(|c| (c as u32, r as u32)))
        .unwrap_or_else(|| panic!("no `{glyph}` in\n{ascii}"))
}

/// `reach render` of a generated `grid_world` draws the layout its seed
/// draws, with the key, the locked door and the agent in their colours at
/// 32 px a tile, under a title band and centred in the captioned picture.
#[test]
fn grid_world_envs_draw_the_layout_of_their_seed_with_its_objects() {
    let dir = scratch("grid_world");
    let file = dir.join("grids.reach");
    std::fs::write(&file, GRIDS).expect("write script");
    let out = render(&file, "dk8", &["--ascii", "--seed", "3"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let ascii = stdout(&out);
    insta::assert_snapshot!("door_key_8_seed_3_ascii", ascii);
    let (key, door, agent) = (tile_of(&ascii, 'K'), tile_of(&ascii, 'D'), tile_of(&ascii, 'S'));
    // another seed draws another layout
    let others: Vec<String> = (4..8)
        .map(|s| stdout(&render(&file, "dk8", &["--ascii", "--seed", &s.to_string()])))
        .collect();
    assert!(others.iter().any(|o| *o != ascii), "seeds 3 to 7 all draw one layout");
    let png = dir.join("dk8.png");
    let out = render(&file, "dk8", &["-o", png.to_str().expect("utf-8"), "--seed", "3"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        stdout(&out).contains("env `dk8` (door_key(size: 8), seed 3), 8 x 8 tiles"),
        "{}",
        stdout(&out)
    );
    let (w, h, pixels) = decode(&png);
    let side = 8 * 32;
    assert_eq!(w, 420, "the legend's minimum width");
    assert!(h > 30 + side, "title band, drawing, legend: {h}");
    let (dx, dy) = ((w - side) / 2, 30);
    let at = |(c, r): (u32, u32), fx: f64, fy: f64| {
        let x = dx + c * 32 + (fx * 32.0) as u32;
        let y = dy + r * 32 + (fy * 32.0) as u32;
        let i = 3 * (y * w + x) as usize;
        (pixels[i], pixels[i + 1], pixels[i + 2])
    };
    assert_eq!(at(key, 0.56, 0.6), (255, 255, 0), "the yellow key's shaft");
    assert_eq!(at(key, 0.2, 0.2), (255, 255, 255), "floor around the key");
    assert_eq!(at(door, 0.02, 0.5), (255, 255, 0), "the locked door's yellow frame");
    assert_eq!(at(door, 0.25, 0.25), (115, 115, 0), "the locked door's dark panel");
    assert_eq!(at(agent, 0.5, 0.5), (0xE5, 0x39, 0x35), "the agent");
    // the same seed, the same bytes
    let again = dir.join("again.png");
    let out = render(&file, "dk8", &["-o", again.to_str().expect("utf-8"), "--seed", "3"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(std::fs::read(&png).ok(), std::fs::read(&again).ok());
}

/// Fixed mazes with objects, Taxi and Sokoban: the SVG names each object's
/// colour and the legend says what is there; a seed for a maze is refused.
#[test]
fn grid_world_svgs_carry_their_objects_and_legends() {
    let dir = scratch("grid_world_svg");
    let file = dir.join("grids.reach");
    std::fs::write(&file, GRIDS).expect("write script");
    let read = |item: &str, rest: &[&str]| {
        let svg = dir.join(format!("{item}.svg"));
        let mut args = vec!["-o", svg.to_str().expect("utf-8")];
        args.extend_from_slice(rest);
        let out = render(&file, item, &args);
        assert!(out.status.success(), "{item}: {}", stderr(&out));
        std::fs::read_to_string(&svg).expect("written")
    };
    let doors = read("doors", &[]);
    for text in [
        "yellow key",
        "locked yellow door",
        "agent, facing the way it points",
        "goal",
    ] {
        assert!(doors.contains(text), "doors: no `{text}`");
    }
    assert!(doors.contains("#FFFF00"), "MiniGrid's yellow");
    let cab = read("cab", &["--seed", "1"]);
    for text in ["passenger", "its destination", "passenger waiting at depot"] {
        assert!(cab.contains(text), "cab: no `{text}`");
    }
    let crates = read("crates", &["--seed", "2"]);
    assert!(
        crates.contains("boxes on targets") && crates.contains("\ntarget\n"),
        "crates"
    );
    // the maze itself, with a legend of its objects and its start
    let rooms = read("rooms", &[]);
    assert!(rooms.contains("yellow key") && rooms.contains("\nstart\n"), "rooms");
    let out = render(&file, "rooms", &["--ascii", "--seed", "1"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("E0803") && stderr(&out).contains("draw `rooms` without `--seed`"),
        "{}",
        stderr(&out)
    );
}
