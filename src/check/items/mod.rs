//! Lowering items: the driver (phase order) here; let cycles and unused
//! lets in [`lets`], item bodies in [`fields`], and the pipeline items —
//! envs ([`env`]), agents ([`agent`]), experiments ([`experiment`]) — with
//! the cross-item checks in [`fit`]. Worlds are in [`super::worlds`],
//! rewards in [`super::rewards`].

mod agent;
mod env;
mod experiment;
mod fields;
mod fit;
mod lets;
mod sweep;

pub(super) use experiment::publish_key_fault;
pub(super) use fields::Fields;

use super::{Binding, Checker};
use crate::syntax::ast::{self, DefKind};

impl Checker<'_> {
    pub(super) fn check_items(&mut self) {
        self.find_let_cycles();
        let order = [
            DefKind::Maze,
            DefKind::Road,
            DefKind::Arena,
            DefKind::Table,
            DefKind::Env,
            DefKind::Rewards,
            DefKind::Agent,
            DefKind::Experiment,
        ];
        for kind in order {
            for m in 0..self.modules.len() {
                for i in 0..self.modules[m].items.len() {
                    let ast::ItemKind::Def(def) = &self.modules[m].items[i].kind else {
                        continue;
                    };
                    if def.kind != kind {
                        continue;
                    }
                    let def = def.clone();
                    let doc = self.modules[m].items[i].doc.clone();
                    let b = Binding { module: m, item: i };
                    self.current = Some(b);
                    match kind {
                        DefKind::Maze => {
                            let x = self.maze(m, &def, doc);
                            self.lowered.mazes.insert(b, x);
                        }
                        DefKind::Road => {
                            let x = self.road(m, &def, doc);
                            self.lowered.roads.insert(b, x);
                        }
                        DefKind::Arena => {
                            let x = self.arena(m, &def, doc);
                            self.lowered.arenas.insert(b, x);
                        }
                        DefKind::Table => {
                            let x = self.table(m, &def, doc);
                            self.lowered.tables.insert(b, x);
                        }
                        DefKind::Env => {
                            let x = self.env(m, &def, doc);
                            self.lowered.envs.insert(b, x);
                        }
                        DefKind::Rewards => {
                            let x = self.rewards(m, &def, doc);
                            self.lowered.rewards.insert(b, x);
                        }
                        DefKind::Agent => {
                            let x = self.agent(m, &def, doc);
                            self.lowered.agents.insert(b, x);
                        }
                        DefKind::Experiment => {
                            let x = self.experiment(m, &def, doc);
                            self.lowered.experiments.insert(b, x);
                        }
                    }
                    self.current = None;
                }
            }
        }
        self.check_unused_lets();
    }
}
