//! Lowering roads: nodes, edges, lights, targets and the start.

use std::collections::{HashMap, HashSet};

use crate::check::items::Fields;
use crate::check::Checker;
use crate::diag::{did_you_mean, Diagnostic};
use crate::registry::items::{light_params, road_lights_ty, road_start_ty, road_targets_ty};
use crate::registry::Family;
use crate::span::Span;
use crate::spec::{self, Point, Value};
use crate::syntax::ast::{self, Def, EntryKind, ExprKind};

/// A checked `targets:` value in its typed form (`None`: not of
/// [`road_targets_ty`], which the checker has reported).
fn road_targets(v: &Value) -> Option<spec::RoadTargets> {
    let count = |c: &spec::Component, key: &str| match c.params.get(key) {
        Some(Value::Int(n)) => u32::try_from(*n).ok(),
        _ => None,
    };
    match v {
        Value::List(words) => words
            .iter()
            .map(|w| match w {
                Value::Word(n) | Value::Str(n) => Some(n.clone()),
                _ => None,
            })
            .collect::<Option<Vec<_>>>()
            .map(spec::RoadTargets::Nodes),
        Value::Call(c) if c.name == "random" => Some(spec::RoadTargets::Random {
            p: number(c.params.get("p"))?,
            at_least: count(c, "at_least")?,
        }),
        Value::Call(c) if c.name == "pick" => Some(spec::RoadTargets::Pick(count(c, "n")?)),
        _ => None,
    }
}

/// A checked `lights:` value in its typed form.
fn road_lights(v: &Value) -> Option<spec::RoadLights> {
    let steps = |c: &spec::Component, key: &str| match c.params.get(key) {
        Some(Value::Int(n)) => u32::try_from(*n).ok(),
        _ => None,
    };
    match v {
        Value::Call(c) if c.name == "random" => Some(spec::RoadLights::Random {
            p: number(c.params.get("p"))?,
            green: steps(c, "green")?,
            red: steps(c, "red")?,
        }),
        Value::Call(c) if c.name == "none" => Some(spec::RoadLights::None),
        Value::Word(w) if w == "none" => Some(spec::RoadLights::None),
        _ => None,
    }
}

fn number(v: Option<&Value>) -> Option<f64> {
    match v {
        Some(Value::Float(x)) => Some(*x),
        Some(Value::Int(n)) => Some(*n as f64),
        _ => None,
    }
}

impl Checker<'_> {
    /// Warn about targets that episodes cannot reach: from the fixed start,
    /// or (with random starts) from some node an episode may start on.
    #[allow(clippy::too_many_arguments)]
    fn unreachable_targets(
        &mut self,
        name: &str,
        nodes: &[spec::RoadNode],
        edges: &[(usize, usize)],
        node_span: &[Span],
        targets: &spec::RoadTargets,
        start: &spec::RoadStart,
        fields: &Fields,
    ) {
        let spec::RoadTargets::Nodes(words) = targets else {
            return;
        };
        let by_name: HashMap<&str, usize> = nodes.iter().enumerate().map(|(i, n)| (n.name.as_str(), i)).collect();
        let wanted: Vec<usize> = words.iter().filter_map(|n| by_name.get(n.as_str()).copied()).collect();
        let mut into: Vec<Vec<usize>> = vec![Vec::new(); nodes.len()];
        for &(a, b) in edges {
            into[b].push(a);
        }
        // The nodes from which `t` can be entered by at least one road: a
        // search backwards from its predecessors (a start on `t` must leave
        // and come back, since staying never collects).
        let enters = |t: usize| {
            let mut seen = vec![false; nodes.len()];
            let mut stack: Vec<usize> = into[t].clone();
            for &v in &stack {
                seen[v] = true;
            }
            while let Some(v) = stack.pop() {
                for &w in &into[v] {
                    if !seen[w] {
                        seen[w] = true;
                        stack.push(w);
                    }
                }
            }
            seen
        };
        let Some(span) = fields.key_span("targets") else {
            return;
        };
        let starts: Vec<usize> = match start {
            spec::RoadStart::Node(n) => by_name.get(n.as_str()).copied().into_iter().collect(),
            // random_free: any node that is not a target (checked for the first few thousand)
            _ if nodes.len() <= 4096 => (0..nodes.len()).filter(|i| !wanted.contains(i)).collect(),
            _ => Vec::new(),
        };
        let fixed = matches!(start, spec::RoadStart::Node(_));
        for &t in &wanted {
            let from_here = enters(t);
            let blocked: Vec<usize> = starts.iter().copied().filter(|&s| !from_here[s]).collect();
            let Some(&first) = blocked.first() else {
                continue;
            };
            let from = if fixed {
                format!("the start `{}`", nodes[first].name)
            } else if blocked.len() == 1 {
                format!("node `{}`, where an episode may start", nodes[first].name)
            } else {
                format!(
                    "node `{}` and {} other nodes where episodes may start",
                    nodes[first].name,
                    blocked.len() - 1
                )
            };
            self.report(
                Diagnostic::warning(
                    "W0701",
                    format!(
                        "target `{}` of road `{name}` cannot be reached from {from}",
                        nodes[t].name
                    ),
                )
                .at(span, "targets listed here")
                .also(node_span[t], format!("`{}` is defined here", nodes[t].name))
                .help("add a road into the target (`a -> target`), or make the roads two-way with `<->`"),
            );
        }
    }

    pub(in crate::check) fn road(&mut self, m: usize, def: &Def, doc: Option<String>) -> Option<spec::Road> {
        let name = def.name.name.clone();
        let fields = self.fields_of(def);
        let mut ok = true;
        let mut nodes: Vec<spec::RoadNode> = Vec::new();
        let mut index: HashMap<String, (usize, Span)> = HashMap::new();
        let mut edges: Vec<(usize, usize)> = Vec::new();
        let mut generator = None;
        if let Some(call) = &def.init {
            match self.component_call(m, &call.callee, &call.args, call.span, Family::RoadGenerator) {
                Some(g) => {
                    let generated = crate::registry::Registry::get()
                        .road_generator(&g.name)
                        .map(|d| (d.generate)(spec::Params::new(&def.name.name, &g)));
                    match generated {
                        Some(Ok((generated_nodes, generated_edges))) => {
                            for node in &generated_nodes {
                                index.insert(node.name.clone(), (index.len(), call.span));
                            }
                            nodes = generated_nodes;
                            edges = generated_edges;
                        }
                        Some(Err(why)) => {
                            self.report(Diagnostic::error("E0705", why).at(call.span, "too large"));
                            ok = false;
                        }
                        None => ok = false,
                    }
                    generator = Some(g);
                }
                None => ok = false,
            }
        }
        for entry in &def.body {
            let EntryKind::Node { name: node, at, light } = &entry.kind else {
                continue;
            };
            if let Some((_, first)) = index.get(&node.name) {
                self.report(
                    Diagnostic::error(
                        "E0702",
                        format!("node `{}` is defined twice in road `{name}`", node.name),
                    )
                    .at(node.span, "defined again here")
                    .also(*first, "first defined here"),
                );
                ok = false;
                continue;
            }
            let position = self.point(m, at);
            let light = match light {
                Some(call) if call.callee.name == "light" => {
                    let params = self.args(m, &light_params(), &call.args, call.span, "light");
                    params.map(|p| {
                        let get = |k: &str| match p.get(k) {
                            Some(Value::Int(n)) => *n as u32,
                            _ => 0,
                        };
                        spec::Light {
                            green: get("green"),
                            red: get("red"),
                            offset: get("offset"),
                        }
                    })
                }
                Some(call) => {
                    self.report(
                        Diagnostic::error("E0203", format!("expected `light(...)`, found `{}`", call.callee.name))
                            .at(call.callee.span, "a node takes only a light")
                            .help("write `node b (100, 0) light(green: 4, red: 2)`"),
                    );
                    ok = false;
                    None
                }
                None => None,
            };
            let Some((x, y)) = position else {
                ok = false;
                continue;
            };
            index.insert(node.name.clone(), (nodes.len(), node.span));
            nodes.push(spec::RoadNode {
                name: node.name.clone(),
                position: Point { x, y },
                light,
            });
        }
        let names: Vec<String> = {
            let mut n: Vec<String> = index.keys().cloned().collect();
            n.sort();
            n
        };
        let node_of = |checker: &mut Self, ident: &ast::Ident| -> Option<usize> {
            match index.get(&ident.name) {
                Some((i, _)) => Some(*i),
                None => {
                    let hint = did_you_mean(&ident.name, names.iter().map(String::as_str));
                    checker.report(
                        Diagnostic::error("E0701", format!("road `{name}` has no node `{}`", ident.name))
                            .at(ident.span, "unknown node")
                            .maybe_help(hint.or_else(|| Some(format!("define it with `node {} (x, y)`", ident.name)))),
                    );
                    None
                }
            }
        };
        for entry in &def.body {
            let EntryKind::Edge { from, to, both_ways } = &entry.kind else {
                continue;
            };
            let (a, b) = (node_of(self, from), node_of(self, to));
            let (Some(a), Some(b)) = (a, b) else {
                ok = false;
                continue;
            };
            if a == b {
                self.report(
                    Diagnostic::error("E0703", format!("road edge from `{}` to itself", from.name))
                        .at(entry.span, "a self-loop"),
                );
                ok = false;
                continue;
            }
            edges.push((a, b));
            if *both_ways {
                edges.push((b, a));
            }
        }
        if nodes.is_empty() && def.init.is_none() {
            self.report(
                Diagnostic::error("E0704", format!("road `{name}` has no nodes"))
                    .at(def.name.span, "empty road")
                    .help("use a generator (`road city = grid(5, 5)`) or add `node a (0, 0)` lines"),
            );
            return None;
        }
        let mut seen = HashSet::new();
        edges.retain(|e| seen.insert(*e));
        // Where each node was written (generated nodes: at the generator).
        let mut node_span = vec![def.name.span; nodes.len()];
        for (i, span) in index.values() {
            node_span[*i] = *span;
        }
        let mut degree = vec![0usize; nodes.len()];
        for &(a, b) in &edges {
            degree[a] += 1;
            degree[b] += 1;
        }
        for (i, node) in nodes.iter().enumerate() {
            if node.light.is_some() && degree[i] == 0 {
                self.report(
                    Diagnostic::error(
                        "E0706",
                        format!("node `{}` of road `{name}` has a light but no roads", node.name),
                    )
                    .at(node_span[i], "a light with no edge to control")
                    .help(format!(
                        "connect it (`{0} <-> other`) or drop its `light(...)`",
                        node.name
                    )),
                );
                ok = false;
            }
        }
        let targets = match fields.get("targets").cloned() {
            Some(e) => match self.value(m, &e, &road_targets_ty()) {
                Some(Value::List(words)) => {
                    // The names, wherever they were written (a list here or in a let).
                    let spans: Vec<Span> = match &e.kind {
                        ExprKind::List(items) => items.iter().map(|i| i.span).collect(),
                        _ => vec![e.span; words.len()],
                    };
                    for (word, span) in words.iter().zip(spans) {
                        if let Value::Word(n) = word {
                            if node_of(self, &ast::Ident { name: n.clone(), span }).is_none() {
                                ok = false;
                            }
                        }
                    }
                    Some(Value::List(words))
                }
                Some(v) => Some(v),
                None => {
                    ok = false;
                    None
                }
            },
            None => None,
        };
        // lowered to its typed form; `None` when the value was refused
        let targets = targets.map(|v| road_targets(&v));
        let needed = match &targets {
            Some(Some(spec::RoadTargets::Pick(n) | spec::RoadTargets::Random { at_least: n, .. })) => Some(*n as usize),
            _ => None,
        };
        if let (Some(n), Some(e)) = (needed, fields.get("targets")) {
            if n > nodes.len() && !nodes.is_empty() {
                self.report(
                    Diagnostic::error(
                        "E0204",
                        format!("road `{name}` has {} nodes, too few for {n} targets", nodes.len()),
                    )
                    .at(e.span, format!("needs {n} distinct target nodes")),
                );
                ok = false;
            }
        }
        let lights = match fields.get("lights").cloned() {
            Some(e) => {
                let v = self.value(m, &e, &road_lights_ty()).and_then(|v| road_lights(&v));
                ok &= v.is_some();
                v
            }
            None => Some(spec::RoadLights::None),
        };
        let start = match fields.get("start").cloned() {
            Some(e) => match &e.kind {
                ExprKind::Name(n) if index.contains_key(n) => Some(spec::RoadStart::Node(n.clone())),
                ExprKind::Name(n) if n != "random_free" => {
                    let hint = did_you_mean(n, names.iter().map(String::as_str).chain(["random_free"]));
                    self.report(
                        Diagnostic::error("E0701", format!("road `{name}` has no node `{n}`"))
                            .at(e.span, "expected a node name or `random_free`")
                            .maybe_help(hint),
                    );
                    ok = false;
                    None
                }
                _ => {
                    let v = self.value(m, &e, &road_start_ty()).map(|_| spec::RoadStart::RandomFree);
                    ok &= v.is_some();
                    v
                }
            },
            None => Some(spec::RoadStart::RandomFree),
        };
        let targets = match targets {
            Some(t) => t,
            None => Some(spec::RoadTargets::DEFAULT),
        };
        let (Some(targets), Some(lights), Some(start)) = (targets, lights, start) else {
            if ok {
                // every refused value was reported; a checked value that does
                // not lower is reach's own fault, and is said
                self.report(
                    Diagnostic::error("E0204", format!("road `{name}`: a field reach cannot lower"))
                        .at(def.name.span, "in this road")
                        .note("please report it: the value passed the checker"),
                );
            }
            return None;
        };
        if ok {
            self.unreachable_targets(&name, &nodes, &edges, &node_span, &targets, &start, &fields);
        }
        ok.then_some(spec::Road {
            doc,
            nodes,
            edges,
            generator,
            targets,
            lights,
            start,
        })
    }
}
