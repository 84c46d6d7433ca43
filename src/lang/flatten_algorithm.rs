//! Algorithm sections run symbolically (Modelica 3.6 chapter 11). The statements are
//! executed in order over expressions instead of numbers: each assignment replaces the
//! variable's current value, an `if` whose condition depends on variables runs every
//! branch and joins the results into if-expressions, loops are unrolled, and a `while`
//! runs while its condition is known now. What remains is one equation `v = value` per
//! variable the section assigns, in terms of the variables it does not assign, so that
//! the section determines exactly those variables, as §11.1.2 asks. A `when` statement
//! becomes a when-clause whose assignments act at its events.
//!
//! Variables assigned in a section start from their `start` value, discrete ones from
//! `pre(v)` (§11.1.2); a first pass over the statements finds which they are.

use std::collections::{BTreeMap, BTreeSet, HashMap};

use spindle_equations::flat::{self, VarId, Variability};

use super::flatten::Lowerer;
use super::flatten_expr::{Dim, Lowered};
use super::*;

/// Statements and loop iterations run by one section (or by one call written in an
/// equation, the calls it makes included) before it is refused as endless.
const MAX_STEPS: usize = 1_000_000;

/// A value larger than this (in expression nodes) is given a variable of its own when
/// assigned, so that a value read twice per step (`r := (r + a/r)/2`) does not double
/// the expression at every step.
const SHARED_ABOVE: usize = 200;

/// No value may grow beyond this many nodes (the bound on what a branch can build).
const MAX_NODES: usize = 2_000_000;

/// What a statement did to the flow of control.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Flow {
    Next,
    Break,
    Return,
}

/// The state of a model's algorithm section while it runs.
#[derive(Clone, Debug, Default)]
pub(super) struct ModelValues {
    /// The current value of each variable assigned so far.
    values: HashMap<VarId, flat::Expr>,
    /// Variables assigned outside when-statements, with where they were assigned last.
    continuous: BTreeMap<VarId, Span>,
    /// Variables assigned inside when-statements.
    in_when: BTreeSet<VarId>,
}

/// A variable of a function while its body runs.
#[derive(Clone, Debug)]
pub(super) struct Local {
    /// `None` until assigned (or bound).
    pub value: Option<Lowered>,
    /// The declared shape, when the declaration gives one.
    pub shape: Option<Vec<usize>>,
    /// The declared unit, or any.
    pub dim: Dim,
    pub input: bool,
}

/// Where the names a statement reads and assigns live.
#[derive(Clone, Debug)]
pub(super) enum Frame {
    Model(ModelValues),
    Function(HashMap<String, Local>),
}

impl Lowerer<'_> {
    /// Lowers one algorithm section of the model into equations (or initial equations).
    pub(super) fn algorithm(&mut self, body: &[Statement], initial: bool) {
        // The first pass only finds the assigned variables; what it reports or adds is
        // dropped, the second pass redoes it from the right start values.
        let marks = (
            self.errors.len(),
            self.origins.len(),
            self.fm.when_clauses.len(),
        );
        let added = (
            self.fm.variables.len(),
            self.fm.equations.len(),
            self.intermediates,
        );
        self.steps = 0;
        self.frames.push(Frame::Model(ModelValues::default()));
        let _ = self.statements(body, 0);
        let probe = self.frames.pop();
        self.errors.truncate(marks.0);
        self.origins.truncate(marks.1);
        self.fm.when_clauses.truncate(marks.2);
        self.fm.variables.truncate(added.0);
        self.fm.equations.truncate(added.1);
        self.intermediates = added.2;
        let Some(Frame::Model(probe)) = probe else {
            return;
        };
        let mut start = ModelValues::default();
        for id in probe.continuous.keys().chain(&probe.in_when) {
            start.values.insert(*id, self.entry_value(*id));
        }
        self.steps = 0;
        self.frames.push(Frame::Model(start));
        let flow = self.statements(body, 0);
        let Some(Frame::Model(done)) = self.frames.pop() else {
            return;
        };
        match flow {
            Err(d) => return self.errors.push(d),
            Ok(Flow::Next) => {}
            Ok(_) => {
                let span = body.first().map(Statement::span).unwrap_or_default();
                let d = self.sm.diag(
                    span,
                    "`break` and `return` belong in loops and functions",
                    None,
                );
                return self.errors.push(d);
            }
        }
        for (id, span) in &done.continuous {
            if done.in_when.contains(id) {
                let name = self.fm.variables[id.0 as usize].name.clone();
                let d = self.sm.diag(
                    *span,
                    format!("`{name}` is assigned both inside and outside a when-statement"),
                    None,
                );
                self.errors.push(d);
                continue;
            }
            let origin = self.origin(*span);
            let eq = flat::Equation {
                lhs: flat::Expr::Var(*id),
                rhs: done.values[id].clone(),
                origin,
            };
            if initial {
                self.fm.initial_equations.push(eq);
            } else {
                self.fm.equations.push(eq);
            }
        }
    }

    /// The value a variable has on entry to a section that assigns it (§11.1.2).
    fn entry_value(&self, id: VarId) -> flat::Expr {
        let v = &self.fm.variables[id.0 as usize];
        if v.variability == Variability::Discrete || v.ty != flat::ScalarType::Real {
            flat::Expr::Pre(id)
        } else {
            flat::Expr::Const(v.start.unwrap_or(0.0))
        }
    }

    pub(super) fn statements(
        &mut self,
        body: &[Statement],
        depth: usize,
    ) -> Result<Flow, Diagnostic> {
        for s in body {
            let flow = self.statement(s, depth)?;
            if flow != Flow::Next {
                return Ok(flow);
            }
        }
        Ok(Flow::Next)
    }

    fn statement(&mut self, s: &Statement, depth: usize) -> Result<Flow, Diagnostic> {
        if depth > super::super::parser::MAX_DEPTH {
            return Err(self.sm.diag(s.span(), "statements nested too deeply", None));
        }
        self.tick(s.span())?;
        match s {
            Statement::Assign {
                target,
                value,
                span,
            } => {
                let v = self.read(value)?;
                self.assign(target, v, *span)?;
            }
            Statement::Tuple {
                targets,
                call,
                span,
            } => self.tuple_assignment(targets, call, *span)?,
            Statement::Call { name, args, span } => self.call_statement(name, args, *span)?,
            Statement::If {
                branches,
                otherwise,
                span,
            } => return self.if_statement(branches, otherwise.as_deref(), *span, depth),
            Statement::For {
                var, range, body, ..
            } => return self.for_statement(var, range, body, depth),
            Statement::While {
                condition, body, ..
            } => return self.while_statement(condition, body, depth),
            Statement::When { branches, span } => {
                if depth > 0 || self.when_actions.is_some() {
                    return Err(self.sm.diag(
                        *span,
                        "a when-statement cannot be inside another statement",
                        Some("Modelica allows when-statements only at the top of an algorithm section".into()),
                    ));
                }
                self.when_statement(branches, *span, depth)?;
            }
            Statement::Break(_) => return Ok(Flow::Break),
            Statement::Return(span) => {
                if !matches!(self.frames.last(), Some(Frame::Function(_))) {
                    return Err(self.sm.diag(*span, "`return` belongs in a function", None));
                }
                return Ok(Flow::Return);
            }
        }
        Ok(Flow::Next)
    }

    /// Counts one statement or loop iteration against [`MAX_STEPS`].
    fn tick(&mut self, span: Span) -> Result<(), Diagnostic> {
        self.steps += 1;
        if self.steps > MAX_STEPS {
            return Err(self.sm.diag(
                span,
                format!(
                    "more than {MAX_STEPS} statements and loop iterations run (an endless loop?)"
                ),
                None,
            ));
        }
        Ok(())
    }

    /// `e` as the statement sees it: the current values of assigned variables in place
    /// of the variables.
    pub(super) fn read(&mut self, e: &Expr) -> Result<Lowered, Diagnostic> {
        let l = self.expr(e)?;
        let Some(Frame::Model(m)) = self.frames.last() else {
            return Ok(l);
        };
        let items = l.items.iter().map(|x| substitute(x, &m.values)).collect();
        Ok(Lowered { items, ..l })
    }

    /// A scalar read now and, when it can be, folded to its number.
    pub(super) fn read_scalar(
        &mut self,
        e: &Expr,
        what: &str,
    ) -> Result<(flat::Expr, Option<f64>), Diagnostic> {
        let l = self.read(e)?;
        if !l.shape.is_empty() {
            return Err(self.sm.diag(
                e.span,
                format!("{what} must be a scalar, got {}", l.shape_name()),
                None,
            ));
        }
        let x = l.items.into_iter().next().unwrap_or(flat::Expr::Const(0.0));
        let known = self.fold(&x);
        Ok((x, known))
    }

    /// The number `e` stands for, if it reads no variable.
    pub(super) fn fold(&self, e: &flat::Expr) -> Option<f64> {
        fold(e, &|p| {
            self.fm.parameters.get(p.0 as usize).map(|p| p.value)
        })
    }

    fn assign(&mut self, target: &Expr, value: Lowered, span: Span) -> Result<(), Diagnostic> {
        let value = self.bounded(value, span)?;
        if matches!(self.frames.last(), Some(Frame::Function(_))) {
            return self.assign_local(target, value);
        }
        if !self.reads_variables(target) {
            return Err(self.sm.diag(
                target.span,
                "only variables can be assigned (this is a parameter or a constant)",
                None,
            ));
        }
        let t = self.expr(target)?;
        if t.shape != value.shape {
            return Err(self.sm.diag(
                span,
                format!("this assigns {} to {}", value.shape_name(), t.shape_name()),
                None,
            ));
        }
        if t.dim.agree(value.dim).is_none() {
            return Err(self.sm.diag(
                span,
                format!(
                    "this assigns {} to a variable in {}",
                    value.dim.describe(),
                    t.dim.describe()
                ),
                None,
            ));
        }
        let in_when = self.when_actions.is_some();
        for (x, v) in t.items.iter().zip(value.items) {
            let flat::Expr::Var(id) = *x else {
                return Err(self.sm.diag(
                    target.span,
                    "the left side of an assignment must be a variable",
                    None,
                ));
            };
            if self.fm.variables[id.0 as usize].causality == flat::Causality::Input {
                return Err(self.sm.diag(
                    target.span,
                    format!(
                        "`{}` is an input and cannot be assigned",
                        self.fm.variables[id.0 as usize].name
                    ),
                    None,
                ));
            }
            let Some(Frame::Model(m)) = self.frames.last_mut() else {
                return Ok(());
            };
            m.values.insert(id, v);
            if in_when {
                m.in_when.insert(id);
                if let Some(list) = self.when_assigned.as_mut() {
                    list.insert(id, span);
                }
            } else {
                m.continuous.insert(id, span);
            }
        }
        Ok(())
    }

    fn tuple_assignment(
        &mut self,
        targets: &[Option<Expr>],
        call: &Expr,
        span: Span,
    ) -> Result<(), Diagnostic> {
        let ExprKind::Call(f, args) = &call.kind else {
            return Err(self.sm.diag(call.span, "expected a function call", None));
        };
        let Some(info) = self.user_function(&f.name) else {
            return Err(self.sm.diag(
                f.span,
                format!("`{}` is not a function with several outputs", f.name),
                None,
            ));
        };
        let outputs = self.inline(call, &info, args)?;
        if targets.len() > outputs.len() {
            return Err(self.sm.diag(
                span,
                format!(
                    "{} outputs are assigned, but `{}` has {}",
                    targets.len(),
                    f.name,
                    outputs.len()
                ),
                None,
            ));
        }
        for (t, out) in targets.iter().zip(outputs) {
            if let Some(t) = t {
                let out = match self.frames.last() {
                    Some(Frame::Model(m)) => Lowered {
                        items: out.items.iter().map(|x| substitute(x, &m.values)).collect(),
                        ..out
                    },
                    _ => out,
                };
                self.assign(t, out, span)?;
            }
        }
        Ok(())
    }

    fn if_statement(
        &mut self,
        branches: &[(Expr, Vec<Statement>)],
        otherwise: Option<&[Statement]>,
        span: Span,
        depth: usize,
    ) -> Result<Flow, Diagnostic> {
        // Leading branches whose conditions are known now are decided now.
        let mut rest = branches;
        let mut conds = Vec::new();
        while let Some(((c, body), tail)) = rest.split_first() {
            let (cond, known) = self.read_scalar(c, "an if-condition")?;
            match known {
                Some(x) if x != 0.0 && conds.is_empty() => return self.statements(body, depth + 1),
                Some(0.0) => {}
                _ => conds.push((cond, body)),
            }
            rest = tail;
        }
        if conds.is_empty() {
            return self.statements(otherwise.unwrap_or(&[]), depth + 1);
        }
        let before = self.frames.last().cloned();
        let mut outcomes = Vec::new();
        for (cond, body) in &conds {
            outcomes.push(self.branch_outcome(&before, Some(cond.clone()), body, span, depth)?);
        }
        let mut joined =
            self.branch_outcome(&before, None, otherwise.unwrap_or(&[]), span, depth)?;
        for ((cond, _), frame) in conds.iter().zip(outcomes).rev() {
            joined = join(cond, frame, joined);
        }
        if let Some(top) = self.frames.last_mut() {
            *top = joined;
        }
        self.bound_frame(span)?;
        Ok(Flow::Next)
    }

    /// The frame after running one branch from `before`.
    fn branch_outcome(
        &mut self,
        before: &Option<Frame>,
        guard: Option<flat::Expr>,
        body: &[Statement],
        span: Span,
        depth: usize,
    ) -> Result<Frame, Diagnostic> {
        if let (Some(top), Some(b)) = (self.frames.last_mut(), before) {
            *top = b.clone();
        }
        let guarded = guard.is_some();
        if let Some(g) = guard {
            self.guards.push(g);
        }
        let flow = self.statements(body, depth + 1);
        if guarded {
            self.guards.pop();
        }
        if flow? != Flow::Next {
            return Err(self.sm.diag(
                span,
                "`break` or `return` inside an if-statement whose condition depends on variables is not supported",
                Some("assign the results in every branch instead".into()),
            ));
        }
        Ok(self.frames.last().cloned().expect("a frame is running"))
    }

    fn for_statement(
        &mut self,
        var: &Ident,
        range: &Expr,
        body: &[Statement],
        depth: usize,
    ) -> Result<Flow, Diagnostic> {
        let values = if self.reads_variables(range) {
            self.known_range(range)?
        } else {
            flatten::loop_values(range, self.scope, self.sm)?
        };
        for x in values {
            self.tick(range.span)?;
            self.scope.loop_vars.push((var.name.clone(), x));
            let flow = self.statements(body, depth + 1);
            self.scope.loop_vars.pop();
            match flow? {
                Flow::Next => {}
                Flow::Break => break,
                Flow::Return => return Ok(Flow::Return),
            }
        }
        Ok(Flow::Next)
    }

    /// The values of a loop range that reads a function's variables (known numbers at
    /// the call, such as its sizes).
    fn known_range(&mut self, range: &Expr) -> Result<Vec<f64>, Diagnostic> {
        let unknown = |this: &Self| {
            this.sm.diag(
                range.span,
                "a for-loop's range must be known before the simulation (it depends on variables)",
                None,
            )
        };
        let ExprKind::Range(a, step, b) = &range.kind else {
            let l = self.read(range)?;
            return l
                .items
                .iter()
                .map(|x| self.fold(x))
                .collect::<Option<Vec<f64>>>()
                .ok_or_else(|| unknown(self));
        };
        let number = |this: &mut Self, e: &Expr| -> Result<f64, Diagnostic> {
            let (_, k) = this.read_scalar(e, "a range bound")?;
            k.ok_or_else(|| unknown(this))
        };
        let first = number(self, a)?;
        let by = match step {
            Some(s) => number(self, s)?,
            None => 1.0,
        };
        let last = number(self, b)?;
        let (f, s, l) = (
            eval::Value::num(first, None),
            eval::Value::num(by, None),
            eval::Value::num(last, None),
        );
        eval::range_values(self.sm, range.span, &f, Some(&s), &l)
    }

    fn while_statement(
        &mut self,
        condition: &Expr,
        body: &[Statement],
        depth: usize,
    ) -> Result<Flow, Diagnostic> {
        loop {
            self.tick(condition.span)?;
            let (_, known) = self.read_scalar(condition, "a while-condition")?;
            let Some(go) = known else {
                return Err(self.sm.diag(
                    condition.span,
                    "a while-loop whose condition depends on variables is not supported",
                    Some("use a for-loop with a fixed number of iterations".into()),
                ));
            };
            if go == 0.0 {
                return Ok(Flow::Next);
            }
            match self.statements(body, depth + 1)? {
                Flow::Next => {}
                Flow::Break => return Ok(Flow::Next),
                Flow::Return => return Ok(Flow::Return),
            }
        }
    }
}

#[path = "flatten_algorithm_events.rs"]
mod events;
#[path = "flatten_algorithm_values.rs"]
mod values;
pub(super) use values::substitute;
use values::{fold, join};
