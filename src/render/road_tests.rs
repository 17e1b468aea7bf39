//! Tests of the road pictures: pixel colours at the marks, the SVG's
//! elements, byte-identical output, and bad scenes as errors.

use super::*;

/// A `w` × `h` grid as the `grid` generator makes it: `n{x}_{y}` at
/// `(x, y)`, two-way roads between neighbours.
fn grid(w: usize, h: usize) -> RoadScene {
    let mut scene = RoadScene::default();
    for y in 0..h {
        for x in 0..w {
            scene.positions.push((x as f64, y as f64));
            scene.names.push(format!("n{x}_{y}"));
        }
    }
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            if x + 1 < w {
                scene.edges.extend([(i, i + 1), (i + 1, i)]);
            }
            if y + 1 < h {
                scene.edges.extend([(i, i + w), (i + w, i)]);
            }
        }
    }
    scene.lights = vec![None; w * h];
    scene
}

/// The 3 × 3 test city: a red light at n2_0 (node 2), a green one at
/// n0_2 (node 6), targets n2_2 (8) and n1_0 (1), the agent at the centre
/// after coming from n0_0, and the plan: first n1_0, then n2_2.
fn city() -> RoadScene {
    let mut scene = grid(3, 3);
    scene.lights[2] = Some(true);
    scene.lights[6] = Some(false);
    scene.targets = vec![8, 1];
    scene.start = Some(0);
    scene.agent = Some(4);
    scene.route = vec![0, 3, 4];
    scene.order = vec![1, 8];
    scene.labels = true;
    scene.title = Some("city".into());
    scene
}

fn pixel(pixels: &[u8], w: u32, (x, y): (i32, i32)) -> (u8, u8, u8) {
    let i = 3 * (y as usize * w as usize + x as usize);
    (pixels[i], pixels[i + 1], pixels[i + 2])
}

#[test]
fn the_canvas_fits_the_long_side() {
    let picture = road_layout(&city()).expect("lays out");
    assert_eq!((picture.width, picture.height), (LONG_SIDE, LONG_SIDE + TITLE_BAND));
    let frame = picture.frame;
    assert_eq!(frame.pixel((0.0, 0.0)), (56, 56 + 34));
    assert_eq!(frame.pixel((2.0, 2.0)), (640 - 56, 640 - 56 + 34));
    // A row of nodes is wide and short; a lone node is a small square.
    let mut row = grid(4, 1);
    row.title = None;
    assert_eq!(road_size(&row).expect("size"), (640, 112));
    let lone = RoadScene {
        positions: vec![(3.0, -7.0)],
        ..RoadScene::default()
    };
    let picture = road_layout(&lone).expect("lays out");
    assert_eq!((picture.width, picture.height), (112, 112));
    assert_eq!(picture.frame.pixel((3.0, -7.0)), (56, 56));
}

#[test]
fn lights_targets_and_the_agent_have_their_colours() {
    let scene = city();
    let picture = road_layout(&scene).expect("lays out");
    let (pixels, w, h) = road_rgb(&scene).expect("renders");
    assert_eq!((w, h), (picture.width, picture.height));
    let (frame, sizes) = (picture.frame, picture.sizes);
    let at = |n: usize| frame.pixel(scene.positions[n]);
    let ring = sizes.ring as i32;
    let (rx, ry) = at(2);
    // The ring on the right of the node, where no road runs (n2_0 is the
    // top-right corner), and below it, across the road down.
    assert_eq!(pixel(&pixels, w, (rx + ring, ry)), RED_LIGHT, "the red light");
    assert_eq!(pixel(&pixels, w, (rx, ry - ring)), RED_LIGHT, "the red light, above");
    let (gx, gy) = at(6);
    assert_eq!(pixel(&pixels, w, (gx - ring, gy)), GREEN_LIGHT, "the green light");
    assert_eq!(
        pixel(&pixels, w, (gx, gy + ring)),
        GREEN_LIGHT,
        "the green light, below"
    );
    let (tx, ty) = at(8);
    assert_eq!(pixel(&pixels, w, (tx, ty)), TARGET, "a target");
    assert_eq!(pixel(&pixels, w, (tx + 1, ty - 2)), TARGET, "a target");
    let (tx, ty) = at(1);
    assert_eq!(pixel(&pixels, w, (tx, ty)), TARGET, "the other target");
    assert_eq!(pixel(&pixels, w, at(4)), AGENT, "the agent");
    // The node under the red ring, a node without marks, the start.
    assert_eq!(pixel(&pixels, w, (rx, ry)), NODE);
    assert_eq!(pixel(&pixels, w, at(5)), NODE);
    let (sx, sy) = at(0);
    let corner = sizes.start as i32 - 1;
    assert_eq!(pixel(&pixels, w, (sx + corner, sy + corner)), START, "the start square");
    // A road, the route along n0_1 → n1_1, and an empty block.
    let (ax, ay) = at(7);
    assert_eq!(pixel(&pixels, w, (ax, ay - 40)), ROAD, "the road n1_1 – n1_2");
    let (bx, by) = at(3);
    assert_eq!(pixel(&pixels, w, (bx + 60, by)), ROUTE, "the route over the road");
    assert_eq!(pixel(&pixels, w, (bx + 60, by + 60)), BACKGROUND);
    // Without the agent, its place is a plain node.
    let mut still = scene.clone();
    still.agent = None;
    let (pixels, w, _) = road_rgb(&still).expect("renders");
    assert_eq!(pixel(&pixels, w, at(4)), NODE);
}

#[test]
fn one_way_roads_have_an_arrow_pointing_along_them() {
    // a → b to the right, b ↔ c down.
    let scene = RoadScene {
        positions: vec![(0.0, 0.0), (10.0, 0.0), (10.0, 10.0)],
        edges: vec![(0, 1), (1, 2), (2, 1)],
        ..RoadScene::default()
    };
    let picture = road_layout(&scene).expect("lays out");
    let arrows: Vec<&Vec<(i32, i32)>> = picture
        .marks
        .iter()
        .filter_map(|m| match m {
            Shape::Polygon { points, color } if *color == ARROW => Some(points),
            _ => None,
        })
        .collect();
    assert_eq!(arrows.len(), 1, "one one-way road");
    let roads = picture
        .marks
        .iter()
        .filter(|m| matches!(m, Shape::Line { color, .. } if *color == ROAD))
        .count();
    assert_eq!(roads, 2, "the two-way road is drawn once");
    let (a, b) = (picture.frame.pixel((0.0, 0.0)), picture.frame.pixel((10.0, 0.0)));
    let tip = arrows[0][0];
    assert_eq!(tip.1, a.1);
    assert!(tip.0 > (a.0 + b.0) / 2, "the tip points to b: {tip:?}");
    let (pixels, w, _) = road_rgb(&scene).expect("renders");
    assert_eq!(pixel(&pixels, w, ((a.0 + b.0) / 2, a.1)), ARROW);
}

#[test]
fn the_svg_has_every_node_light_and_order_number() {
    let svg = road_svg(&city()).expect("renders");
    let circles = |fill: &str, stroke: &str| {
        svg.lines()
            .filter(|l| l.contains("<circle") && l.contains(&format!("fill=\"{fill}\"")))
            .filter(|l| l.contains(&format!("stroke=\"{stroke}\"")))
            .count()
    };
    assert_eq!(circles("#263238", "none"), 9, "a disc per node");
    assert_eq!(circles("#FFC107", "none"), 2, "a disc per target");
    assert_eq!(circles("#2962FF", "none"), 1, "the agent");
    assert_eq!(circles("#E53935", "none"), 1, "the red light");
    assert_eq!(circles("#43A047", "none"), 1, "the green light");
    // Each light on its own node: red at n2_0, green at n0_2.
    let frame = road_layout(&city()).expect("lays out").frame;
    for (node, color) in [((2.0, 0.0), "#E53935"), ((0.0, 2.0), "#43A047")] {
        let (x, y) = frame.pixel(node);
        let at = format!("cx=\"{x}\" cy=\"{y}\"");
        assert!(
            svg.lines()
                .any(|l| l.contains(&at) && l.contains(&format!("fill=\"{color}\""))),
            "{color} at {at}"
        );
    }
    let texts: Vec<&str> = svg
        .split("<text")
        .skip(1)
        .filter_map(|t| t.split_once('>').and_then(|(_, rest)| rest.split_once("</text>")))
        .map(|(inner, _)| inner.trim())
        .collect();
    assert!(texts.contains(&"1") && texts.contains(&"2"), "{texts:?}");
    assert!(texts.contains(&"city") && texts.contains(&"n1_1"), "{texts:?}");
    assert_eq!(texts.len(), 1 + 2 + 9, "title, numbers, names: {texts:?}");
    // A node planned twice carries both numbers; no labels without `labels`.
    let mut scene = city();
    scene.order = vec![1, 8, 1];
    scene.labels = false;
    let svg = road_svg(&scene).expect("renders");
    assert!(svg.contains("1, 3"), "{svg}");
    assert!(!svg.contains("n1_1"));
}

#[test]
fn the_same_scene_gives_the_same_bytes() {
    let scene = city();
    assert_eq!(road_svg(&scene).expect("svg"), road_svg(&scene).expect("svg"));
    assert_eq!(road_rgb(&scene).expect("rgb"), road_rgb(&scene).expect("rgb"));
    let dir = std::env::temp_dir().join(format!("reach-road-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a scratch directory");
    let (a, b) = (dir.join("a.png"), dir.join("b.png"));
    write_road(&scene, &a).expect("writes");
    write_road(&scene.clone(), &b).expect("writes");
    let bytes = std::fs::read(&a).expect("reads");
    assert!(bytes.starts_with(b"\x89PNG"));
    assert_eq!(bytes, std::fs::read(&b).expect("reads"));
    let svg = dir.join("c.svg");
    write_road(&scene, &svg).expect("writes");
    assert_eq!(
        std::fs::read_to_string(&svg).expect("reads"),
        road_svg(&scene).expect("svg")
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_scenes_are_errors_not_panics() {
    let empty = RoadScene::default();
    let err = road_rgb(&empty).expect_err("nothing to draw");
    assert!(matches!(err, RenderError::Road(RoadError::Empty)), "{err}");
    assert!(err.to_string().contains("no nodes"), "{err}");
    assert!(road_svg(&empty).is_err());
    let path = std::env::temp_dir().join(format!("reach-road-empty-{}.png", std::process::id()));
    assert!(write_road(&empty, &path).is_err());
    assert!(!path.exists(), "nothing is written for a scene that cannot be drawn");
    assert!(matches!(
        write_road(&city(), Path::new("city.jpg")),
        Err(RenderError::UnknownFormat(_))
    ));

    let mut scene = city();
    scene.positions[4] = (f64::NAN, 1.0);
    let err = road_svg(&scene).expect_err("a NaN position");
    assert_eq!(
        err.to_string(),
        "road node 4 (`n1_1`) is at (NaN, 1): positions must be finite numbers"
    );
    scene.positions[4] = (1.0, f64::INFINITY);
    assert!(road_rgb(&scene).is_err());
    scene.positions[4] = (1.0, 1.0);
    scene.positions[0] = (-1e308, 0.0);
    scene.positions[8] = (1e308, 0.0);
    assert!(matches!(road_rgb(&scene), Err(RenderError::Road(RoadError::TooWide))));

    let bad = |change: &dyn Fn(&mut RoadScene)| {
        let mut scene = city();
        change(&mut scene);
        road_rgb(&scene).expect_err("a bad scene").to_string()
    };
    assert_eq!(
        bad(&|s| s.edges.push((2, 9))),
        "road edge 24 refers to node 9, but the road has 9 node(s)"
    );
    assert!(bad(&|s| s.targets.push(10)).starts_with("road target 2 refers to node 10"));
    assert!(bad(&|s| s.route.push(99)).starts_with("road route step 3 refers"));
    assert!(bad(&|s| s.order.insert(0, 9)).starts_with("road order step 0 refers"));
    assert!(bad(&|s| s.start = Some(9)).starts_with("road start refers to node 9"));
    assert!(bad(&|s| s.agent = Some(usize::MAX)).starts_with("road agent refers"));
    assert_eq!(
        bad(&|s| s.lights.truncate(3)),
        "the road scene has 3 lights for 9 node(s): give one per node, or none"
    );
    assert!(bad(&|s| s.names.push("x".into())).contains("10 names"));

    // Odd but drawable: self-loops, coincident nodes, huge coordinates.
    let odd = RoadScene {
        positions: vec![(1e300, 1e300), (1e300, 1e300), (-1e300, 0.0)],
        edges: vec![(0, 0), (0, 1), (1, 2)],
        order: vec![2, 2],
        agent: Some(0),
        ..RoadScene::default()
    };
    assert!(road_rgb(&odd).is_ok());
    assert!(road_svg(&odd).is_ok());
}

#[test]
fn a_checked_road_is_drawn_at_t_0() {
    let light = |green, red, offset| Some(spec::Light { green, red, offset });
    let node = |name: &str, x, y, light| spec::RoadNode {
        name: name.into(),
        position: spec::Point { x, y },
        light,
    };
    let road = spec::Road {
        doc: None,
        nodes: vec![
            node("a", 0.0, 0.0, None),
            node("b", 100.0, 0.0, light(4, 2, 0)),
            node("c", 100.0, 80.0, light(4, 2, 4)),
            node("d", 0.0, 80.0, light(3, 3, 8)),
        ],
        edges: vec![(0, 1), (1, 0), (2, 3)],
        generator: None,
        targets: spec::RoadTargets::Nodes(vec!["d".into(), "b".into()]),
        lights: spec::RoadLights::None,
        start: spec::RoadStart::Node("c".into()),
    };
    let scene = RoadScene::from_spec(&road);
    assert_eq!(scene.positions[2], (100.0, 80.0));
    assert_eq!(scene.names, ["a", "b", "c", "d"]);
    assert_eq!(scene.edges, road.edges);
    // offset 0 of 4 green: green; 4 of 4 + 2: red; 8 mod 6 = 2 of 3: green.
    assert_eq!(scene.lights, [None, Some(false), Some(true), Some(false)]);
    assert_eq!(scene.targets, [3, 1]);
    assert_eq!(scene.start, Some(2));
    assert!(scene.labels && scene.agent.is_none() && scene.order.is_empty());

    // Random targets and a random start are not drawn.
    let mut random = road;
    random.targets = spec::RoadTargets::Random { p: 0.5, at_least: 1 };
    random.start = spec::RoadStart::RandomFree;
    let scene = RoadScene::from_spec(&random);
    assert!(scene.targets.is_empty() && scene.start.is_none());
    assert!(road_rgb(&scene).is_ok());
}
