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

use spindle_equations::flat::{self, BinOp as FBin, VarId, Variability};

use super::flatten::Lowerer;
use super::flatten_expr::{self, binary, Dim, Lowered};
use super::*;

/// Statements run by one section (or one function call) before it is refused as endless.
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
        self.steps += 1;
        if self.steps > MAX_STEPS {
            return Err(self.sm.diag(
                s.span(),
                format!("more than {MAX_STEPS} statements run (an endless loop?)"),
                None,
            ));
        }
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

    /// `assert`, `terminate` and `reinit` written as statements.
    fn call_statement(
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
                Some(x) if x == 0.0 => {}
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

    /// `value` with each large element replaced by an intermediate variable (outside
    /// branches only: a branch's value may be undefined where the branch is not taken).
    fn bounded(&mut self, mut value: Lowered, span: Span) -> Result<Lowered, Diagnostic> {
        for x in &mut value.items {
            *x = self.bounded_item(std::mem::replace(x, flat::Expr::Const(0.0)), span)?;
        }
        Ok(value)
    }

    fn bounded_item(&mut self, x: flat::Expr, span: Span) -> Result<flat::Expr, Diagnostic> {
        let Some(n) = nodes_up_to(&x, MAX_NODES) else {
            return Err(self.sm.diag(
                span,
                format!("this value grows beyond {MAX_NODES} operations"),
                Some("restructure the algorithm, e.g. assign intermediate results outside if-branches".into()),
            ));
        };
        if n <= SHARED_ABOVE || !self.guards.is_empty() || self.when_actions.is_some() {
            return Ok(x);
        }
        if let Some(k) = self.fold(&x) {
            return Ok(flat::Expr::Const(k));
        }
        self.intermediates += 1;
        let id = flat::VarId(self.fm.variables.len() as u32);
        let origin = self.origin(span);
        self.fm.variables.push(flat::Variable {
            name: format!("$alg{}", self.intermediates),
            ty: flat::ScalarType::Real,
            causality: flat::Causality::Local,
            variability: Variability::Continuous,
            start: None,
            fixed: None,
            nominal: None,
            unit: String::new(),
            description: "an intermediate value of an algorithm or function".into(),
            origin,
        });
        self.fm.equations.push(flat::Equation {
            lhs: flat::Expr::Var(id),
            rhs: x,
            origin,
        });
        Ok(flat::Expr::Var(id))
    }

    /// The running frame's values bounded as [`Self::bounded`] does.
    fn bound_frame(&mut self, span: Span) -> Result<(), Diagnostic> {
        let Some(mut frame) = self.frames.pop() else {
            return Ok(());
        };
        let r = match &mut frame {
            Frame::Model(m) => {
                let mut r = Ok(());
                let ids: Vec<VarId> = m.values.keys().copied().collect();
                for id in ids {
                    let x = m.values.remove(&id).unwrap_or(flat::Expr::Var(id));
                    match self.bounded_item(x, span) {
                        Ok(x) => {
                            m.values.insert(id, x);
                        }
                        Err(d) => {
                            r = Err(d);
                            break;
                        }
                    }
                }
                r
            }
            Frame::Function(locals) => {
                let mut r = Ok(());
                for local in locals.values_mut() {
                    if let Some(v) = local.value.take() {
                        match self.bounded(v, span) {
                            Ok(v) => local.value = Some(v),
                            Err(d) => {
                                r = Err(d);
                                break;
                            }
                        }
                    }
                }
                r
            }
        };
        self.frames.push(frame);
        r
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

    fn when_statement(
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

/// `then` where `cond` holds, `otherwise` elsewhere.
fn join(cond: &flat::Expr, then: Frame, otherwise: Frame) -> Frame {
    let pick = |a: &flat::Expr, b: &flat::Expr| {
        if a == b {
            a.clone()
        } else {
            flat::Expr::If(
                Box::new(cond.clone()),
                Box::new(a.clone()),
                Box::new(b.clone()),
            )
        }
    };
    match (then, otherwise) {
        (Frame::Model(a), Frame::Model(mut b)) => {
            for (id, va) in &a.values {
                let vb = b.values.get(id).cloned().unwrap_or(flat::Expr::Var(*id));
                b.values.insert(*id, pick(va, &vb));
            }
            b.continuous.extend(a.continuous);
            b.in_when.extend(a.in_when);
            Frame::Model(b)
        }
        (Frame::Function(a), Frame::Function(mut b)) => {
            for (name, la) in a {
                let Some(lb) = b.get_mut(&name) else { continue };
                lb.value = match (la.value, lb.value.take()) {
                    (Some(x), Some(y)) if x.shape == y.shape => Some(Lowered {
                        items: x
                            .items
                            .iter()
                            .zip(&y.items)
                            .map(|(p, q)| pick(p, q))
                            .collect(),
                        ..x
                    }),
                    (Some(x), _) => Some(x),
                    (None, y) => y,
                };
            }
            Frame::Function(b)
        }
        (a, _) => a,
    }
}

/// The number of nodes of `e`, if at most `limit`.
fn nodes_up_to(e: &flat::Expr, limit: usize) -> Option<usize> {
    use flat::Expr as E;
    let mut stack = vec![e];
    let mut n = 0usize;
    while let Some(x) = stack.pop() {
        n += 1;
        if n > limit {
            return None;
        }
        match x {
            E::Neg(a) | E::Not(a) | E::NoEvent(a) | E::Smooth(_, a) => stack.push(a),
            E::Binary(_, a, b) | E::Sample(a, b) => stack.extend([a.as_ref(), b.as_ref()]),
            E::If(c, a, b) => stack.extend([c.as_ref(), a.as_ref(), b.as_ref()]),
            E::Call(_, args) => stack.extend(args.iter()),
            _ => {}
        }
    }
    Some(n)
}

/// `e` with each variable in `values` replaced by its value.
pub(super) fn substitute(e: &flat::Expr, values: &HashMap<VarId, flat::Expr>) -> flat::Expr {
    use flat::Expr as E;
    let s = |x: &E| Box::new(substitute(x, values));
    match e {
        E::Var(id) => values.get(id).cloned().unwrap_or_else(|| e.clone()),
        E::Const(_) | E::Param(_) | E::Der(_) | E::Pre(_) | E::Time | E::Initial => e.clone(),
        E::Neg(a) => E::Neg(s(a)),
        E::Not(a) => E::Not(s(a)),
        E::Binary(op, a, b) => E::Binary(*op, s(a), s(b)),
        E::Call(f, args) => E::Call(*f, args.iter().map(|a| substitute(a, values)).collect()),
        E::If(c, a, b) => E::If(s(c), s(a), s(b)),
        E::NoEvent(a) => E::NoEvent(s(a)),
        E::Smooth(p, a) => E::Smooth(*p, s(a)),
        E::Sample(a, b) => E::Sample(s(a), s(b)),
    }
}

/// The number an expression without variables stands for.
fn fold(e: &flat::Expr, param: &dyn Fn(flat::ParamId) -> Option<f64>) -> Option<f64> {
    use flat::Expr as E;
    let f = |x: &E| fold(x, param);
    let truth = |b: bool| if b { 1.0 } else { 0.0 };
    Some(match e {
        E::Const(x) => *x,
        E::Param(p) => param(*p)?,
        E::Neg(a) => -f(a)?,
        E::Not(a) => truth(f(a)? == 0.0),
        E::NoEvent(a) | E::Smooth(_, a) => f(a)?,
        E::If(c, a, b) => {
            if f(c)? != 0.0 {
                f(a)?
            } else {
                f(b)?
            }
        }
        E::Binary(op, a, b) => spindle_equations::eval_binary(*op, f(a)?, f(b)?),
        E::Call(func, args) => {
            let xs = args.iter().map(f).collect::<Option<Vec<f64>>>()?;
            spindle_equations::eval_function(*func, &xs)
        }
        E::Var(_) | E::Der(_) | E::Pre(_) | E::Time | E::Initial | E::Sample(..) => return None,
    })
}
