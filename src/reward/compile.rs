//! Compiling a `spec::Rewards` for one env: events to bits, signals to
//! indices, formulas typed, constant-folded and lowered to ops.
//!
//! Lowering goes through a small tree (`Node`) whose leaves are resolved and
//! whose constant subtrees are already folded, then emits postfix ops. The
//! spec is re-checked here (types, arities, probabilities, depth) because a
//! spec file can be edited by hand; nothing a spec holds makes this panic.

use std::fmt;

use super::eval::{clip, Bin, Code, Op, Un};
use super::{event_text, End, RewardProgram, Rule};
use crate::spec::{self, BinaryOp, Formula, Function};

/// Formulas nested deeper than this are refused (the checker's own limit on
/// script nesting is far lower), so lowering recursion is bounded.
pub use crate::spec::MAX_FORMULA_DEPTH;

/// Events beyond this index cannot be represented in [`crate::space::Events`].
const EVENT_BITS: usize = 32;

/// The part of a rewards block an error is in.
#[derive(Clone, Debug, PartialEq)]
pub enum Part {
    /// The `index`-th `each step` formula (from 0, in source order).
    EachStep { index: usize },
    /// The `index`-th `on` rule (from 0, in source order), with its event's
    /// canonical text.
    Rule { index: usize, event: String },
}

impl fmt::Display for Part {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Part::EachStep { index } => write!(f, "`each step` formula {}", index + 1),
            Part::Rule { index, event } => write!(f, "rule {} (`on {event}`)", index + 1),
        }
    }
}

/// The type of a formula.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Type {
    Number,
    Condition,
}

impl Type {
    fn describe(self) -> &'static str {
        match self {
            Type::Number => "a number",
            Type::Condition => "a condition",
        }
    }
}

/// What is wrong.
#[derive(Clone, Debug, PartialEq)]
pub enum Problem {
    /// The env's vocabulary has no such event.
    UnknownEvent {
        event: String,
        known: Vec<String>,
    },
    /// The event is in the vocabulary, but past the 32 bits of `Events`.
    EventBeyondBits {
        event: String,
        index: usize,
    },
    /// The env provides no such signal.
    UnknownSignal {
        signal: String,
        known: Vec<String>,
    },
    /// `delta` or `prev` of something that is not a signal.
    NotASignal {
        function: &'static str,
    },
    WrongArity {
        function: &'static str,
        expected: usize,
        found: usize,
    },
    /// `context` needs `expected`, found `found`.
    WrongType {
        context: &'static str,
        expected: Type,
        found: Type,
    },
    /// The branches of an `if` have different types.
    BranchTypes,
    /// An end probability that is not in [0, 1].
    BadProbability(f64),
    TooDeep,
}

/// A rewards block that cannot run with an env: which part, and why.
#[derive(Clone, Debug, PartialEq)]
pub struct CompileError {
    pub part: Part,
    pub problem: Problem,
}

fn list(names: &[String]) -> String {
    if names.is_empty() {
        return "none".to_string();
    }
    names.iter().map(|n| format!("`{n}`")).collect::<Vec<_>>().join(", ")
}

impl fmt::Display for CompileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: ", self.part)?;
        match &self.problem {
            Problem::UnknownEvent { event, known } => {
                write!(f, "the env never emits `{event}`; its events are {}", list(known))
            }
            Problem::EventBeyondBits { event, index } => write!(
                f,
                "event `{event}` is number {} of the env's events, but only the first {EVENT_BITS} can be used",
                index + 1
            ),
            Problem::UnknownSignal { signal, known } => {
                write!(f, "the env has no signal `{signal}`; its signals are {}", list(known))
            }
            Problem::NotASignal { function } => write!(f, "`{function}` needs a signal name"),
            Problem::WrongArity {
                function,
                expected,
                found,
            } => write!(f, "`{function}` takes {expected} argument(s), found {found}"),
            Problem::WrongType {
                context,
                expected,
                found,
            } => write!(f, "{context} needs {}, found {}", expected.describe(), found.describe()),
            Problem::BranchTypes => write!(f, "the branches of an `if` have different types"),
            Problem::BadProbability(p) => write!(f, "end probability {p} is not between 0 and 1"),
            Problem::TooDeep => write!(f, "formula nested more than {MAX_FORMULA_DEPTH} deep"),
        }
    }
}

impl std::error::Error for CompileError {}

/// A resolved, folded formula.
#[derive(Clone, Debug, PartialEq)]
enum Node {
    Const(f64),
    Signal(usize),
    Prev(usize),
    Delta(usize),
    Unary(Un, Box<Node>),
    Binary(Bin, Box<Node>, Box<Node>),
    Clip(Box<Node>, Box<Node>, Box<Node>),
    If(Box<Node>, Box<Node>, Box<Node>),
}

impl Node {
    fn unary(op: Un, a: Node) -> Node {
        match a {
            Node::Const(k) => Node::Const(op.apply(k)),
            a => Node::Unary(op, Box::new(a)),
        }
    }

    fn binary(op: Bin, a: Node, b: Node) -> Node {
        match (a, b) {
            (Node::Const(x), Node::Const(y)) => Node::Const(op.apply(x, y)),
            (a, b) => Node::Binary(op, Box::new(a), Box::new(b)),
        }
    }

    fn clip(x: Node, lo: Node, hi: Node) -> Node {
        match (x, lo, hi) {
            (Node::Const(x), Node::Const(lo), Node::Const(hi)) => Node::Const(clip(x, lo, hi)),
            (x, lo, hi) => Node::Clip(Box::new(x), Box::new(lo), Box::new(hi)),
        }
    }

    fn choose(c: Node, t: Node, f: Node) -> Node {
        match c {
            Node::Const(c) if c != 0.0 => t,
            Node::Const(_) => f,
            c => Node::If(Box::new(c), Box::new(t), Box::new(f)),
        }
    }
}

fn function_name(function: Function) -> &'static str {
    Function::ALL
        .iter()
        .find(|(_, f, _)| *f == function)
        .map_or("?", |(name, _, _)| *name)
}

fn function_context(function: Function) -> &'static str {
    match function {
        Function::Abs => "`abs`",
        Function::Min => "`min`",
        Function::Max => "`max`",
        Function::Clip => "`clip`",
        Function::Frac => "`frac`",
        Function::Sqrt => "`sqrt`",
        Function::Exp => "`exp`",
        Function::Atan2 => "`atan2`",
        Function::Round => "`round`",
        Function::Pow => "`pow`",
        Function::Delta => "`delta`",
        Function::Prev => "`prev`",
    }
}

fn arity(function: Function) -> usize {
    Function::ALL
        .iter()
        .find(|(_, f, _)| *f == function)
        .map_or(0, |(_, _, n)| *n)
}

fn binary_context(op: BinaryOp) -> &'static str {
    match op {
        BinaryOp::Or => "`or`",
        BinaryOp::And => "`and`",
        BinaryOp::Eq => "`==`",
        BinaryOp::Ne => "`!=`",
        BinaryOp::Lt => "`<`",
        BinaryOp::Le => "`<=`",
        BinaryOp::Gt => "`>`",
        BinaryOp::Ge => "`>=`",
        BinaryOp::Add => "`+`",
        BinaryOp::Sub => "`-`",
        BinaryOp::Mul => "`*`",
        BinaryOp::Div => "`/`",
        BinaryOp::Rem => "`%`",
    }
}

fn bin(op: BinaryOp) -> Bin {
    match op {
        BinaryOp::Or => Bin::Or,
        BinaryOp::And => Bin::And,
        BinaryOp::Eq => Bin::Eq,
        BinaryOp::Ne => Bin::Ne,
        BinaryOp::Lt => Bin::Lt,
        BinaryOp::Le => Bin::Le,
        BinaryOp::Gt => Bin::Gt,
        BinaryOp::Ge => Bin::Ge,
        BinaryOp::Add => Bin::Add,
        BinaryOp::Sub => Bin::Sub,
        BinaryOp::Mul => Bin::Mul,
        BinaryOp::Div => Bin::Div,
        BinaryOp::Rem => Bin::Rem,
    }
}

/// Formulas to nodes against one signal vocabulary.
struct Lower<'a> {
    signal_names: &'a [&'a str],
}

impl Lower<'_> {
    fn signal(&self, name: &str) -> Result<usize, Problem> {
        self.signal_names
            .iter()
            .position(|s| *s == name)
            .ok_or_else(|| Problem::UnknownSignal {
                signal: name.to_string(),
                known: self.signal_names.iter().map(|s| s.to_string()).collect(),
            })
    }

    fn expect(found: Type, expected: Type, context: &'static str) -> Result<(), Problem> {
        if found == expected {
            Ok(())
        } else {
            Err(Problem::WrongType {
                context,
                expected,
                found,
            })
        }
    }

    fn number(&self, f: &Formula) -> Result<Node, Problem> {
        let (node, ty) = self.formula(f, 0)?;
        Self::expect(ty, Type::Number, "a reward")?;
        Ok(node)
    }

    fn formula(&self, f: &Formula, depth: usize) -> Result<(Node, Type), Problem> {
        if depth > MAX_FORMULA_DEPTH {
            return Err(Problem::TooDeep);
        }
        let depth = depth + 1;
        Ok(match f {
            Formula::Number(x) => (Node::Const(*x), Type::Number),
            Formula::Bool(b) => (Node::Const(if *b { 1.0 } else { 0.0 }), Type::Condition),
            Formula::Signal(name) => (Node::Signal(self.signal(name)?), Type::Number),
            Formula::Neg(a) => {
                let (a, ty) = self.formula(a, depth)?;
                Self::expect(ty, Type::Number, "`-`")?;
                (Node::unary(Un::Neg, a), Type::Number)
            }
            Formula::Not(a) => {
                let (a, ty) = self.formula(a, depth)?;
                Self::expect(ty, Type::Condition, "`not`")?;
                (Node::unary(Un::Not, a), Type::Condition)
            }
            Formula::Binary(op, a, b) => {
                let (a, ta) = self.formula(a, depth)?;
                let (b, tb) = self.formula(b, depth)?;
                let context = binary_context(*op);
                let (operand, result) = match op {
                    BinaryOp::Or | BinaryOp::And => (Type::Condition, Type::Condition),
                    BinaryOp::Eq | BinaryOp::Ne => (ta, Type::Condition),
                    BinaryOp::Lt | BinaryOp::Le | BinaryOp::Gt | BinaryOp::Ge => (Type::Number, Type::Condition),
                    BinaryOp::Add | BinaryOp::Sub | BinaryOp::Mul | BinaryOp::Div | BinaryOp::Rem => {
                        (Type::Number, Type::Number)
                    }
                };
                Self::expect(ta, operand, context)?;
                Self::expect(tb, operand, context)?;
                (Node::binary(bin(*op), a, b), result)
            }
            Formula::If(c, t, e) => {
                let (c, tc) = self.formula(c, depth)?;
                Self::expect(tc, Type::Condition, "`if`")?;
                let (t, tt) = self.formula(t, depth)?;
                let (e, te) = self.formula(e, depth)?;
                if tt != te {
                    return Err(Problem::BranchTypes);
                }
                (Node::choose(c, t, e), tt)
            }
            Formula::Call(function, args) => {
                let name = function_name(*function);
                let expected = arity(*function);
                if args.len() != expected {
                    return Err(Problem::WrongArity {
                        function: name,
                        expected,
                        found: args.len(),
                    });
                }
                if let Function::Delta | Function::Prev = function {
                    let [Formula::Signal(signal)] = args.as_slice() else {
                        return Err(Problem::NotASignal { function: name });
                    };
                    let index = self.signal(signal)?;
                    let node = if *function == Function::Delta {
                        Node::Delta(index)
                    } else {
                        Node::Prev(index)
                    };
                    return Ok((node, Type::Number));
                }
                let mut nodes = Vec::with_capacity(args.len());
                for arg in args {
                    let (node, ty) = self.formula(arg, depth)?;
                    Self::expect(ty, Type::Number, function_context(*function))?;
                    nodes.push(node);
                }
                let mut nodes = nodes.into_iter();
                let node = match (function, nodes.next(), nodes.next(), nodes.next()) {
                    (Function::Abs, Some(a), None, None) => Node::unary(Un::Abs, a),
                    (Function::Frac, Some(a), None, None) => Node::unary(Un::Frac, a),
                    (Function::Sqrt, Some(a), None, None) => Node::unary(Un::Sqrt, a),
                    (Function::Exp, Some(a), None, None) => Node::unary(Un::Exp, a),
                    (Function::Min, Some(a), Some(b), None) => Node::binary(Bin::Min, a, b),
                    (Function::Max, Some(a), Some(b), None) => Node::binary(Bin::Max, a, b),
                    (Function::Atan2, Some(y), Some(x), None) => Node::binary(Bin::Atan2, y, x),
                    (Function::Round, Some(x), Some(digits), None) => Node::binary(Bin::Round, x, digits),
                    (Function::Pow, Some(x), Some(y), None) => Node::binary(Bin::Pow, x, y),
                    (Function::Clip, Some(x), Some(lo), Some(hi)) => Node::clip(x, lo, hi),
                    _ => {
                        // `Function::ALL` and this match disagree: an internal
                        // inconsistency, reported rather than panicking.
                        return Err(Problem::WrongArity {
                            function: name,
                            expected,
                            found: args.len(),
                        });
                    }
                };
                (node, Type::Number)
            }
        })
    }
}

/// Nodes to ops.
#[derive(Default)]
struct Emit {
    ops: Vec<Op>,
    /// Where the formula being emitted starts; jumps are relative to it.
    base: usize,
    depth: usize,
    max_depth: usize,
}

impl Emit {
    fn formula(&mut self, node: &Node) -> Code {
        if let Node::Const(k) = node {
            return Code::Const(*k);
        }
        self.base = self.ops.len();
        self.depth = 0;
        self.node(node);
        Code::Ops {
            start: self.base,
            len: self.ops.len() - self.base,
        }
    }

    fn push(&mut self, op: Op) {
        self.ops.push(op);
        self.depth += 1;
        self.max_depth = self.max_depth.max(self.depth);
    }

    fn here(&self) -> usize {
        self.ops.len() - self.base
    }

    fn node(&mut self, node: &Node) {
        match node {
            Node::Const(k) => self.push(Op::Const(*k)),
            Node::Signal(i) => self.push(Op::Signal(*i)),
            Node::Prev(i) => self.push(Op::Prev(*i)),
            Node::Delta(i) => self.push(Op::Delta(*i)),
            Node::Unary(op, a) => {
                self.node(a);
                self.ops.push(op.op());
            }
            Node::Binary(op, a, b) => {
                let constant = |n: &Node| match n {
                    Node::Const(k) => Some(*k),
                    _ => None,
                };
                if let Some(fused) = constant(b).and_then(|k| op.with_right(k)) {
                    self.node(a);
                    self.ops.push(fused);
                } else if let Some(fused) = constant(a).and_then(|k| op.with_left(k)) {
                    self.node(b);
                    self.ops.push(fused);
                } else {
                    self.node(a);
                    self.node(b);
                    self.ops.push(op.op());
                    self.depth -= 1;
                }
            }
            Node::Clip(x, lo, hi) => {
                self.node(x);
                self.node(lo);
                self.node(hi);
                self.ops.push(Op::Clip);
                self.depth -= 2;
            }
            Node::If(c, t, e) => {
                self.node(c);
                let jump_unless = self.ops.len();
                self.ops.push(Op::JumpUnless(0));
                self.depth -= 1;
                self.node(t);
                let jump = self.ops.len();
                self.ops.push(Op::Jump(0));
                self.depth -= 1;
                let else_at = self.here();
                self.node(e);
                let end_at = self.here();
                self.ops[jump_unless] = Op::JumpUnless(else_at);
                self.ops[jump] = Op::Jump(end_at);
            }
        }
    }
}

fn end_of(p: Option<f64>) -> Result<End, Problem> {
    match p {
        None => Ok(End::Never),
        Some(p) if !(0.0..=1.0).contains(&p) => Err(Problem::BadProbability(p)),
        Some(p) if p <= 0.0 => Ok(End::Never),
        Some(p) if p >= 1.0 => Ok(End::Always),
        Some(p) => Ok(End::Maybe(p)),
    }
}

pub(super) fn compile(
    rewards: &spec::Rewards,
    event_names: &[&str],
    signal_names: &[&str],
) -> Result<RewardProgram, CompileError> {
    let lower = Lower { signal_names };
    // The `each step` formulas summed left to right, as one formula.
    let mut each_step: Option<Node> = None;
    for (index, formula) in rewards.each_step.iter().enumerate() {
        let node = lower.number(formula).map_err(|problem| CompileError {
            part: Part::EachStep { index },
            problem,
        })?;
        each_step = Some(match each_step {
            None => node,
            Some(sum) => Node::binary(Bin::Add, sum, node),
        });
    }
    let mut resolved = Vec::with_capacity(rewards.rules.len());
    for (index, rule) in rewards.rules.iter().enumerate() {
        let event = event_text(&rule.event);
        let error = |problem| CompileError {
            part: Part::Rule {
                index,
                event: event.clone(),
            },
            problem,
        };
        let Some(bit) = event_names.iter().position(|e| *e == event) else {
            return Err(error(Problem::UnknownEvent {
                event: event.clone(),
                known: event_names.iter().map(|s| s.to_string()).collect(),
            }));
        };
        if bit >= EVENT_BITS {
            return Err(error(Problem::EventBeyondBits {
                event: event.clone(),
                index: bit,
            }));
        }
        let reward = lower.number(&rule.reward).map_err(error)?;
        let end = end_of(rule.end).map_err(error)?;
        resolved.push((bit as u32, reward, end));
    }

    let mut emit = Emit::default();
    let each_step = emit.formula(&each_step.unwrap_or(Node::Const(0.0)));
    let rules: Vec<Rule> = resolved
        .iter()
        .map(|(bit, reward, end)| Rule {
            bit: *bit,
            reward: emit.formula(reward),
            end: *end,
        })
        .collect();
    let mask = rules.iter().fold(0u32, |mask, rule| mask | (1 << rule.bit));
    Ok(RewardProgram {
        each_step,
        rules,
        mask,
        ops: emit.ops,
        stack: vec![0.0; emit.max_depth],
        now: vec![f64::NAN; signal_names.len()],
        prev: vec![f64::NAN; signal_names.len()],
    })
}
