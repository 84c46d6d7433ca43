//! The parts of an algorithm that act at events: when-statements, and `assert`,
//! `terminate` and `reinit` written as statements.

use std::collections::{BTreeMap, BTreeSet};

use spindle_equations::flat::{self, BinOp as FBin};

use super::super::flatten::Lowerer;
use super::super::flatten_expr::{self, binary};
use super::super::*;
use super::{Flow, Frame};

impl Lowerer<'_> {
    /// `assert`, `terminate` and `reinit` written as statements.
    pub(super) fn call_statement(
        &mut self,
        name: &Ident,
        args: &[Expr],
        span: Span,
    ) -> Result<(), Diagnostic> {
        let origin = self.origin(span);
        match (name.name.as_str(), args) {
            ("assert", [c, msg, ..]) => {
                let (condition, _) = self.read_scalar(c, "the condition of `assert`")?;
                // Inside a branch, the check holds only where the branch is taken.
                let condition = self.guards.iter().rev().fold(condition, |acc, g| {
                    binary(FBin::Or, flat::Expr::Not(Box::new(g.clone())), acc)
                });
                let message = self.message(msg)?;
                let action = flat::WhenAction::Assert {
                    condition: condition.clone(),
                    message,
                    origin,
                };
                match self.when_actions.as_mut() {
                    Some(actions) => actions.push(action),
                    None => self.fm.when_clauses.push(flat::WhenClause {
                        branches: vec![flat::WhenBranch {
                            condition: flat::Expr::Not(Box::new(condition)),
                            actions: vec![action],
                            origin,
                        }],
                        origin,
                    }),
                }
                Ok(())
            }
            ("terminate" | "reinit", _) if self.when_actions.is_none() => Err(self.sm.diag(
                span,
                format!("`{}` is only allowed inside a when-statement", name.name),
                None,
            )),
            ("terminate", [msg]) => {
                let message = self.message(msg)?;
                self.push_action(flat::WhenAction::Terminate { message, origin });
                Ok(())
            }
            ("reinit", [x, value]) => {
                let target = self.expr(x)?;
                let [flat::Expr::Var(var)] = target.items[..] else {
                    return Err(self
                        .sm
                        .diag(x.span, "`reinit` takes a state variable", None));
                };
                let (value, _) = self.read_scalar(value, "the value of `reinit`")?;
                self.push_action(flat::WhenAction::Reinit { var, value, origin });
                Ok(())
            }
            _ => Err(self.sm.diag(
                name.span,
                format!("`{}(…)` is not a statement", name.name),
                Some("assign its value: `v := …;`".into()),
            )),
        }
    }

    fn push_action(&mut self, a: flat::WhenAction) {
        if let Some(actions) = self.when_actions.as_mut() {
            actions.push(a);
        }
    }

    pub(super) fn when_statement(
        &mut self,
        branches: &[(Expr, Vec<Statement>)],
        span: Span,
        depth: usize,
    ) -> Result<(), Diagnostic> {
        if !matches!(self.frames.last(), Some(Frame::Model(_))) {
            return Err(self
                .sm
                .diag(span, "a function cannot hold a when-statement", None));
        }
        let origin = self.origin(span);
        let mut clause = flat::WhenClause {
            branches: Vec::new(),
            origin,
        };
        let before = self.frames.last().cloned();
        let mut assigned = BTreeSet::new();
        for (c, body) in branches {
            if let (Some(top), Some(b)) = (self.frames.last_mut(), &before) {
                *top = b.clone();
            }
            let cond = self.read(c)?;
            // A vector condition `{a, b}` fires when any element becomes true.
            let condition =
                flatten_expr::balanced(cond.items, FBin::Or).unwrap_or(flat::Expr::Const(0.0));
            let branch_origin = self.origin(c.span);
            self.when_actions = Some(Vec::new());
            self.when_assigned = Some(BTreeMap::new());
            let flow = self.statements(body, depth + 1);
            let mut actions = self.when_actions.take().unwrap_or_default();
            let ids = self.when_assigned.take().unwrap_or_default();
            if flow? != Flow::Next {
                return Err(self.sm.diag(
                    span,
                    "`break` or `return` inside a when-statement",
                    None,
                ));
            }
            let Some(Frame::Model(m)) = self.frames.last() else {
                break;
            };
            let mut assigns = Vec::new();
            for (id, at) in &ids {
                assigns.push(flat::WhenAction::Assign {
                    var: *id,
                    value: m.values[id].clone(),
                    origin: self.origins.len() as flat::Origin,
                });
                self.origins.push(*at);
                assigned.insert(*id);
            }
            assigns.append(&mut actions);
            clause.branches.push(flat::WhenBranch {
                condition,
                actions: assigns,
                origin: branch_origin,
            });
        }
        // After the statement a variable it assigns has its held (or new) value.
        if let (Some(Frame::Model(m)), Some(Frame::Model(b))) = (self.frames.last_mut(), before) {
            let mut restored = b;
            for id in assigned {
                restored.values.insert(id, flat::Expr::Var(id));
                restored.in_when.insert(id);
            }
            *m = restored;
        }
        self.fm.when_clauses.push(clause);
        Ok(())
    }
}
