//! Item bodies: fields checked for duplicates and unknown keys, statement
//! forms checked against what the item allows.

use std::collections::HashMap;

use crate::check::Checker;
use crate::diag::{did_you_mean, one_of, Diagnostic};
use crate::registry::Item;
use crate::span::Span;
use crate::syntax::ast::{Def, EntryKind, Expr};

/// The fields of an item body, checked for duplicates and unknown keys.
pub(in crate::check) struct Fields {
    map: HashMap<String, (Span, Expr)>,
}

impl Fields {
    pub fn get(&self, key: &str) -> Option<&Expr> {
        self.map.get(key).map(|(_, e)| e)
    }

    pub fn key_span(&self, key: &str) -> Option<Span> {
        self.map.get(key).map(|(s, _)| *s)
    }
}

/// Which statement lines an item allows, for "cannot appear here" errors
/// (the registry's item syntax lists them per item).
pub(in crate::check) use crate::registry::Form;

fn form_of(kind: &EntryKind) -> Option<Form> {
    Some(match kind {
        EntryKind::Field { .. } => return None,
        EntryKind::Wall { .. } => Form::Wall,
        EntryKind::Box { .. } => Form::Box,
        EntryKind::Cylinder { .. } => Form::Cylinder,
        EntryKind::Polygon { .. } => Form::Polygon,
        EntryKind::Node { .. } => Form::Node,
        EntryKind::Edge { .. } => Form::Edge,
        EntryKind::Each { .. } => Form::Each,
        EntryKind::On { .. } => Form::On,
        EntryKind::Every { .. } => Form::Every,
        EntryKind::Pretrain { .. } => Form::Pretrain,
        EntryKind::Publish { .. } => Form::Publish,
        EntryKind::Sweep { .. } => Form::Sweep,
    })
}

impl Checker<'_> {
    /// Split the body of an item into fields and statement lines, checked
    /// against the item's syntax in the registry (`reach help ITEM` shows the
    /// same).
    pub(in crate::check) fn fields_of(&mut self, def: &Def) -> Fields {
        let syntax = self.registry.item(help_entry(def.kind));
        self.fields(def, &syntax.field_names(), &syntax.forms, syntax.hint)
    }

    /// Split a body into fields (checked against `allowed`) and statements
    /// (checked against `forms`).
    pub(in crate::check) fn fields(&mut self, def: &Def, allowed: &[&str], forms: &[Form], hint: &str) -> Fields {
        let mut map: HashMap<String, (Span, Expr)> = HashMap::new();
        let what = format!("{} `{}`", def.kind.keyword(), def.name.name);
        for entry in &def.body {
            match &entry.kind {
                EntryKind::Field { key, value } => {
                    if !allowed.contains(&key.name.as_str()) {
                        let help = did_you_mean(&key.name, allowed.iter().copied()).or_else(|| {
                            Some(if allowed.is_empty() {
                                format!("{what} takes no fields; {hint}")
                            } else {
                                format!(
                                    "the fields of {} are {}",
                                    crate::check::value::a(def.kind.noun()),
                                    one_of(allowed)
                                )
                            })
                        });
                        self.report(
                            Diagnostic::error("E0214", format!("{what} has no field `{}`", key.name))
                                .at(key.span, "unknown field")
                                .maybe_help(help),
                        );
                        continue;
                    }
                    if let Some((first, _)) = map.get(&key.name) {
                        self.report(
                            Diagnostic::error("E0215", format!("field `{}` is given twice in {what}", key.name))
                                .at(key.span, "given again here")
                                .also(*first, "first given here"),
                        );
                        continue;
                    }
                    map.insert(key.name.clone(), (key.span, value.clone()));
                }
                other => {
                    let form = form_of(other);
                    if form.is_some_and(|f| !forms.contains(&f)) {
                        self.report(
                            Diagnostic::error(
                                "E0217",
                                format!(
                                    "{} cannot appear in {}",
                                    crate::check::value::a(&other.describe()),
                                    crate::check::value::a(def.kind.noun())
                                ),
                            )
                            .at(entry.span, "not allowed here")
                            .help(hint.to_string()),
                        );
                    }
                }
            }
        }
        Fields { map }
    }

    pub(in crate::check) fn require(&mut self, def: &Def, fields: &Fields, key: &str, example: &str) -> Option<Expr> {
        match fields.get(key) {
            Some(e) => Some(e.clone()),
            None => {
                self.report(
                    Diagnostic::error(
                        "E0216",
                        format!("{} `{}` has no `{key}`", def.kind.keyword(), def.name.name),
                    )
                    .at(def.name.span, format!("needs `{key}: …`"))
                    .help(format!("add `{key}: {example}`")),
                );
                None
            }
        }
    }
}

/// The help entry of a named definition's kind, whose fields the checker accepts.
fn help_entry(kind: crate::syntax::ast::DefKind) -> Item {
    use crate::syntax::ast::DefKind;
    match kind {
        DefKind::Maze => Item::Maze,
        DefKind::Road => Item::Road,
        DefKind::Arena => Item::Arena,
        DefKind::Table => Item::Table,
        DefKind::Env => Item::Env,
        DefKind::Rewards => Item::Rewards,
        DefKind::Agent => Item::Agent,
        DefKind::Experiment => Item::Experiment,
    }
}
