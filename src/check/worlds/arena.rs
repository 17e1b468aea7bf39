//! Lowering arenas: the size, obstacles, robot, LiDAR and goals.

use crate::check::Checker;
use crate::diag::Diagnostic;
use crate::registry::items::{arena_goals_ty, arena_lidar_ty, arena_robot_ty};
use crate::registry::Ty;
use crate::spec::{self, Point, Segment, Value};
use crate::syntax::ast::{Def, EntryKind, Expr};

/// A number of a checked variant (`0.0` cannot happen: the checker filled it).
fn number(c: &spec::Component, key: &str) -> f64 {
    match c.params.get(key) {
        Some(Value::Float(x)) => *x,
        Some(Value::Int(n)) => *n as f64,
        _ => 0.0,
    }
}

/// The typed robot of a checked `robot:` value.
fn robot_of(v: &Value) -> spec::Robot {
    match v {
        Value::Call(c) => spec::Robot {
            wheel_speed: number(c, "wheel_speed"),
            radius: number(c, "radius"),
            track: number(c, "track"),
        },
        _ => spec::Robot::BURGER,
    }
}

/// The typed LiDAR of a checked `lidar:` value.
fn lidar_of(v: &Value) -> spec::Lidar {
    match v {
        Value::Call(c) => {
            let (range_min, range_max) = match c.params.get("range") {
                Some(Value::Range(lo, hi)) => (*lo, *hi),
                _ => (spec::Lidar::LDS_01.range_min, spec::Lidar::LDS_01.range_max),
            };
            spec::Lidar {
                beams: number(c, "count") as u32,
                range_min,
                range_max,
            }
        }
        _ => spec::Lidar::LDS_01,
    }
}

/// The typed goals of a checked `goals:` value.
fn arena_goals_of(v: &Value) -> spec::ArenaGoals {
    match v {
        Value::Call(c) if c.name == "fixed" => spec::ArenaGoals::Fixed(Point {
            x: number(c, "x"),
            y: number(c, "y"),
        }),
        Value::Call(c) => spec::ArenaGoals::UniformFree {
            clearance: number(c, "clearance"),
        },
        _ => spec::ArenaGoals::DEFAULT,
    }
}

impl Checker<'_> {
    pub(in crate::check) fn arena(&mut self, m: usize, def: &Def, doc: Option<String>) -> Option<spec::Arena> {
        let name = def.name.name.clone();
        let fields = self.fields_of(def);
        let size = self.require(def, &fields, "size", "(12.5, 8.0)");
        let (w, h) = match size {
            Some(e) => match self.value(m, &e, &Ty::Size)? {
                Value::Point(w, h) => (w, h),
                _ => return None,
            },
            None => return None,
        };
        let mut ok = true;
        let inside = |checker: &mut Self, p: (f64, f64), e: &Expr| {
            if p.0 < 0.0 || p.1 < 0.0 || p.0 > w || p.1 > h {
                checker.report(
                    Diagnostic::error(
                        "E0307",
                        format!("({}, {}) lies outside arena `{name}` ({w} x {h})", p.0, p.1),
                    )
                    .at(e.span, "outside the arena"),
                );
                false
            } else {
                true
            }
        };
        let mut obstacles = Vec::new();
        // each solid obstacle with the line that made it, for E0308
        let mut solids: Vec<(spec::Obstacle, crate::span::Span)> = Vec::new();
        for entry in &def.body {
            match &entry.kind {
                EntryKind::Box { at, size } => {
                    let c = self.point(m, at);
                    let s = self.value(m, size, &Ty::Size);
                    if let (Some(c), Some(Value::Point(sw, sh))) = (c, s) {
                        ok &= inside(self, c, at);
                        let b = spec::Obstacle::Box {
                            centre: Point { x: c.0, y: c.1 },
                            size: Point { x: sw, y: sh },
                        };
                        solids.push((b.clone(), entry.span));
                        obstacles.push(b);
                    } else {
                        ok = false;
                    }
                }
                EntryKind::Wall { from, to } => {
                    let (a, b) = (self.point(m, from), self.point(m, to));
                    if let (Some(a), Some(b)) = (a, b) {
                        ok &= inside(self, a, from);
                        ok &= inside(self, b, to);
                        if a == b {
                            self.report(
                                Diagnostic::error("E0311", "this wall has no length")
                                    .at(entry.span, "both ends are the same point"),
                            );
                            ok = false;
                        }
                        obstacles.push(spec::Obstacle::Wall(Segment {
                            from: Point { x: a.0, y: a.1 },
                            to: Point { x: b.0, y: b.1 },
                        }));
                    } else {
                        ok = false;
                    }
                }
                EntryKind::Cylinder { at, radius } => {
                    let c = self.point(m, at);
                    let r = self.float_in(m, radius, f64::MIN_POSITIVE, f64::MAX);
                    if let (Some(c), Some(r)) = (c, r) {
                        ok &= inside(self, c, at);
                        let cyl = spec::Obstacle::Cylinder {
                            centre: Point { x: c.0, y: c.1 },
                            radius: r,
                        };
                        solids.push((cyl.clone(), entry.span));
                        obstacles.push(cyl);
                    } else {
                        ok = false;
                    }
                }
                _ => {}
            }
        }
        let mut opt = |checker: &mut Self, key: &str, ty: Ty| -> Option<Value> {
            let e = fields.get(key)?.clone();
            let v = checker.value(m, &e, &ty);
            ok &= v.is_some();
            v
        };
        // A fixed start or goal inside a box or cylinder: the robot would
        // begin in collision, or its goal could never be reached.
        let free = |checker: &mut Self, what: &str, p: (f64, f64), e: &Expr| {
            let hit = solids.iter().find(|(o, _)| match o {
                spec::Obstacle::Box { centre, size } => {
                    (p.0 - centre.x).abs() <= size.x / 2.0 && (p.1 - centre.y).abs() <= size.y / 2.0
                }
                spec::Obstacle::Cylinder { centre, radius } => (p.0 - centre.x).hypot(p.1 - centre.y) <= *radius,
                spec::Obstacle::Wall(_) => false,
            });
            match hit {
                Some((o, span)) => {
                    let kind = if matches!(o, spec::Obstacle::Box { .. }) {
                        "box"
                    } else {
                        "cylinder"
                    };
                    checker.report(
                        Diagnostic::error("E0308", format!("the {what} ({}, {}) lies inside a {kind}", p.0, p.1))
                            .at(e.span, format!("inside the {kind}"))
                            .also(*span, format!("this {kind}"))
                            .help(if kind == "box" {
                                "a box's position is its centre and its size the whole width and height; move the point into free space"
                            } else {
                                "a cylinder's position is its centre; move the point into free space"
                            }),
                    );
                    false
                }
                None => true,
            }
        };
        let robot = opt(self, "robot", arena_robot_ty());
        let lidar = opt(self, "lidar", arena_lidar_ty());
        let goals = opt(self, "goals", arena_goals_ty());
        if let (Some(Value::Call(c)), Some(e)) = (&goals, fields.get("goals")) {
            if c.name == "fixed" {
                let get = |k: &str| match c.params.get(k) {
                    Some(Value::Float(x)) => *x,
                    Some(Value::Int(n)) => *n as f64,
                    _ => 0.0,
                };
                let at = (get("x"), get("y"));
                ok &= inside(self, at, e) && free(self, "fixed goal", at, e);
            }
        }
        let start = match fields.get("start").cloned() {
            Some(e) => match self.point(m, &e) {
                Some(p) => {
                    ok &= inside(self, p, &e) && free(self, "start", p, &e);
                    Some(Point { x: p.0, y: p.1 })
                }
                None => {
                    ok = false;
                    None
                }
            },
            None => None,
        };
        ok.then_some(spec::Arena {
            doc,
            width: w,
            height: h,
            obstacles,
            robot: robot.map_or(spec::Robot::BURGER, |v| robot_of(&v)),
            lidar: lidar.map_or(spec::Lidar::LDS_01, |v| lidar_of(&v)),
            goals: goals.map_or(spec::ArenaGoals::DEFAULT, |v| arena_goals_of(&v)),
            start,
        })
    }
}
