//! How messages word what the user wrote and what is expected.

use crate::syntax::ast::{BinaryOp, Expr, ExprKind, UnaryOp};

/// "a string", "a list", "`foo`" — what the user wrote, for "found …".
pub fn describe_expr(e: &Expr) -> String {
    match &e.kind {
        ExprKind::Int(n) => format!("the integer `{n}`"),
        ExprKind::Float(x) => format!("the number `{x}`"),
        ExprKind::Bool(b) => format!("`{b}`"),
        ExprKind::Str(_) => "a string".into(),
        ExprKind::Text(_) => "a text block".into(),
        ExprKind::Name(n) => format!("`{n}`"),
        ExprKind::List(_) => "a list".into(),
        ExprKind::Tuple(items) => format!("a tuple of {}", items.len()),
        ExprKind::Call(c) => format!("a call of `{}`", c.callee.name),
        ExprKind::Unary(UnaryOp::Not, _) => "a condition".into(),
        ExprKind::Unary(..) => "an expression".into(),
        ExprKind::Binary(op, ..) => match op {
            BinaryOp::Or
            | BinaryOp::And
            | BinaryOp::Eq
            | BinaryOp::Ne
            | BinaryOp::Lt
            | BinaryOp::Le
            | BinaryOp::Gt
            | BinaryOp::Ge => "a condition".into(),
            _ => "an arithmetic expression".into(),
        },
        ExprKind::Range(..) => "a range".into(),
        ExprKind::Count(_, unit) => format!("a count of {}", unit.as_str()),
        ExprKind::If(..) => "an `if` expression".into(),
    }
}

/// "at least 1", "between 0 and 1", "greater than 0".
pub(super) fn float_range_text(min: f64, max: f64) -> String {
    match (min, max) {
        (lo, hi) if lo == f64::MIN && hi == f64::MAX => "any number".into(),
        (lo, hi) if lo == f64::MIN_POSITIVE && hi == f64::MAX => "greater than 0".into(),
        (lo, hi) if hi == f64::MAX => format!("at least {lo}"),
        (lo, hi) => format!("between {lo} and {hi}"),
    }
}

pub(super) fn int_range_text(min: i64, max: i64) -> String {
    if max >= i64::from(u32::MAX) {
        format!("at least {min}")
    } else {
        format!("between {min} and {max}")
    }
}

/// "a maze", "an env".
pub fn a(word: &str) -> String {
    let bare = word.trim_start_matches('`');
    // Letters named with a vowel sound: "an `S` tile", "an `every` schedule".
    let vowel =
        bare.starts_with([
            'a', 'e', 'i', 'o', 'u', 'A', 'E', 'F', 'H', 'I', 'L', 'M', 'N', 'O', 'R', 'S', 'X',
        ]) && !(bare.len() > 1 && bare.starts_with(char::is_uppercase) && bare[1..].starts_with(char::is_lowercase));
    format!("{} {word}", if vowel { "an" } else { "a" })
}
