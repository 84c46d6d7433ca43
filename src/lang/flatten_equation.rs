//! Equations of a model to the flat IR: `lhs = rhs` (arrays element by element, the two
//! sides' dimensions checked), for-loops expanded, if-equations as one if-expression per
//! equation (a condition without variables picks its branch now), when-clauses with
//! their assignments, `reinit`, `terminate` and `assert`, and `assert` outside a
//! when-clause as a check when its condition becomes false.

use spindle_equations::flat::{self, BinOp as FBin};

use std::collections::BTreeSet;

use super::flatten_expr::{self, binary, Lowered};
use super::*;
use flatten::Lowerer;

/// Where lowered equations go: the model's equations or its initial equations.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Section {
    Equation,
    Initial,
}

impl Lowerer<'_> {
    /// Lowers every equation of `def` and the declaration equations `bindings`.
    pub(super) fn lower_model(&mut self, def: &ModelDef, bindings: &[(String, Expr, Span)]) {
        for (name, value, span) in bindings {
            let lhs = Expr {
                kind: ExprKind::Name(name.clone()),
                span: *span,
            };
            let mut out = Vec::new();
            if let Err(d) = self.simple(&lhs, value, *span, &mut out) {
                self.errors.push(d);
            }
            self.fm.equations.extend(out);
        }
        for (eqs, section) in [
            (&def.equations, Section::Equation),
            (&def.initial_equations, Section::Initial),
        ] {
            for eq in eqs {
                let mut out = Vec::new();
                self.equation(eq, section, &mut out, 0);
                match section {
                    Section::Equation => self.fm.equations.extend(out),
                    Section::Initial => self.fm.initial_equations.extend(out),
                }
            }
        }
        for body in &def.algorithms {
            self.algorithm(body, false);
        }
        for body in &def.initial_algorithms {
            self.algorithm(body, true);
        }
        self.record_algebraic_variables();
    }

    /// Every variable of the model that is neither under `der()` nor assigned in a
    /// when-clause becomes an output of its block, so that results record it as they
    /// record the states (`M.y` beside `M.x`): those two kinds are block states and
    /// recorded already. Intermediate `$` values are not recorded.
    fn record_algebraic_variables(&mut self) {
        let mut under_der = std::collections::HashSet::new();
        let eqs = self.fm.equations.iter().chain(&self.fm.initial_equations);
        for eq in eqs {
            derivatives_in(&eq.lhs, &mut under_der);
            derivatives_in(&eq.rhs, &mut under_der);
        }
        for c in &self.fm.when_clauses {
            for a in c.branches.iter().flat_map(|b| &b.actions) {
                if let flat::WhenAction::Assign { var, .. } | flat::WhenAction::Reinit { var, .. } =
                    a
                {
                    under_der.insert(*var);
                }
            }
        }
        let mut named: Vec<(&String, &flatten::VarRef)> = self.vars.iter().collect();
        named.sort_by_key(|(_, r)| r.ids.first().copied());
        let mut ports = Vec::new();
        for (name, r) in named {
            let vars = &self.fm.variables;
            let local = |id: &flat::VarId| {
                let v = &vars[id.0 as usize];
                v.causality == flat::Causality::Local && !under_der.contains(id)
            };
            if name.starts_with('$') || r.ids.is_empty() || !r.ids.iter().all(local) {
                continue;
            }
            let first = &vars[r.ids[0].0 as usize];
            ports.push(flat::Port {
                name: name.clone(),
                elements: r.ids.clone(),
                unit: first.unit.clone(),
                description: first.description.clone(),
                origin: first.origin,
            });
        }
        for p in ports {
            for id in &p.elements {
                self.fm.variables[id.0 as usize].causality = flat::Causality::Output;
            }
            self.fm.outputs.push(p);
        }
    }

    fn equation(
        &mut self,
        eq: &Equation,
        section: Section,
        out: &mut Vec<flat::Equation>,
        depth: usize,
    ) {
        if depth > super::super::parser::MAX_DEPTH {
            self.errors
                .push(self.sm.diag(eq.span(), "equations nested too deeply", None));
            return;
        }
        let r = match eq {
            Equation::Connect { .. } => Ok(()),
            Equation::Simple { lhs, rhs, span } => self.simple(lhs, rhs, *span, out),
            Equation::For {
                var, range, body, ..
            } => self.for_loop(
                var,
                range,
                |this, out| {
                    for e in body {
                        this.equation(e, section, out, depth + 1);
                    }
                },
                out,
            ),
            Equation::If {
                branches,
                otherwise,
                span,
            } => self.if_equation(branches, otherwise.as_deref(), *span, section, out, depth),
            Equation::When { branches, span } => match section {
                Section::Equation => self.when_clause(branches, *span, depth),
                Section::Initial => Err(self.sm.diag(
                    *span,
                    "a when-clause cannot be an initial equation",
                    Some("move it to the `equation` section".into()),
                )),
            },
            Equation::Call { name, args, span } => self.call_equation(name, args, *span),
        };
        if let Err(d) = r {
            self.errors.push(d);
        }
    }

    /// `lhs = rhs`, element by element.
    fn simple(
        &mut self,
        lhs: &Expr,
        rhs: &Expr,
        span: Span,
        out: &mut Vec<flat::Equation>,
    ) -> Result<(), Diagnostic> {
        if let ExprKind::Tuple(targets) = &lhs.kind {
            return self.tuple_equation(targets, rhs, span, out);
        }
        let l = self.expr(lhs)?;
        let r = self.expr(rhs)?;
        self.equate(l, r, span, out)
    }

    /// `(a, b) = f(x);`: each output of the call equals its place.
    fn tuple_equation(
        &mut self,
        targets: &[Option<Expr>],
        rhs: &Expr,
        span: Span,
        out: &mut Vec<flat::Equation>,
    ) -> Result<(), Diagnostic> {
        let ExprKind::Call(f, args) = &rhs.kind else {
            return Err(self
                .sm
                .diag(rhs.span, "`(a, b) =` takes a function call", None));
        };
        let Some(info) = self.user_function(&f.name) else {
            return Err(self.sm.diag(
                f.span,
                format!("`{}` is not a function with several outputs", f.name),
                None,
            ));
        };
        let outputs = self.inline(rhs, &info, args)?;
        if targets.len() > outputs.len() {
            return Err(self.sm.diag(
                span,
                format!(
                    "{} outputs are used, but `{}` has {}",
                    targets.len(),
                    f.name,
                    outputs.len()
                ),
                None,
            ));
        }
        for (t, value) in targets.iter().zip(outputs) {
            if let Some(t) = t {
                let l = self.expr(t)?;
                self.equate(l, value, span, out)?;
            }
        }
        Ok(())
    }

    fn equate(
        &mut self,
        l: Lowered,
        r: Lowered,
        span: Span,
        out: &mut Vec<flat::Equation>,
    ) -> Result<(), Diagnostic> {
        if l.dim.agree(r.dim).is_none() {
            return Err(self.sm.diag(
                span,
                format!(
                    "the two sides of this equation have different units: {} and {}",
                    l.dim.describe(),
                    r.dim.describe()
                ),
                None,
            ));
        }
        if l.shape != r.shape {
            return Err(self.sm.diag(
                span,
                format!(
                    "the two sides of this equation differ in size: {} and {}",
                    l.shape_name(),
                    r.shape_name()
                ),
                None,
            ));
        }
        let origin = self.origin(span);
        for (lhs, rhs) in l.items.into_iter().zip(r.items) {
            out.push(flat::Equation { lhs, rhs, origin });
        }
        Ok(())
    }

    /// Runs `body` once per value of the loop variable.
    fn for_loop<T>(
        &mut self,
        var: &Ident,
        range: &Expr,
        mut body: impl FnMut(&mut Self, &mut Vec<T>),
        out: &mut Vec<T>,
    ) -> Result<(), Diagnostic> {
        let values = flatten::loop_values(range, self.scope, self.sm)?;
        for x in values {
            if out.len() > MAX_INSTANCES {
                return Err(self.sm.diag(
                    range.span,
                    format!("more than {MAX_INSTANCES} equations"),
                    None,
                ));
            }
            self.scope.loop_vars.push((var.name.clone(), x));
            body(self, out);
            self.scope.loop_vars.pop();
        }
        Ok(())
    }

    /// The value of a condition that reads no variable, if it is one.
    fn static_condition(&mut self, c: &Expr) -> Option<Result<bool, Diagnostic>> {
        if self.reads_variables(c) {
            return None;
        }
        Some(eval(c, self.scope, self.sm).and_then(|v| match v.v {
            Val::Bool(b) => Ok(b),
            _ => Err(self.sm.diag(
                c.span,
                format!("an if-condition must be Boolean, got {}", v.shape_name()),
                None,
            )),
        }))
    }

    fn if_equation(
        &mut self,
        branches: &[(Expr, Vec<Equation>)],
        otherwise: Option<&[Equation]>,
        span: Span,
        section: Section,
        out: &mut Vec<flat::Equation>,
        depth: usize,
    ) -> Result<(), Diagnostic> {
        // Leading branches with conditions known now are decided now.
        let mut rest = branches;
        while let Some(((c, body), tail)) = rest.split_first() {
            match self.static_condition(c) {
                Some(Ok(true)) => {
                    for e in body {
                        self.equation(e, section, out, depth + 1);
                    }
                    return Ok(());
                }
                Some(Ok(false)) => rest = tail,
                Some(Err(d)) => return Err(d),
                None => break,
            }
        }
        if rest.is_empty() {
            for e in otherwise.unwrap_or(&[]) {
                self.equation(e, section, out, depth + 1);
            }
            return Ok(());
        }
        let mut conds = Vec::new();
        let mut lowered: Vec<Vec<flat::Equation>> = Vec::new();
        for (c, body) in rest {
            conds.push(self.scalar(c, "an if-condition")?);
            lowered.push(self.branch(body, section, depth)?);
        }
        lowered.push(self.branch(otherwise.unwrap_or(&[]), section, depth)?);
        let counts: Vec<usize> = lowered.iter().map(Vec::len).collect();
        if counts.iter().any(|&n| n != counts[0]) {
            let list: Vec<String> = counts.iter().map(usize::to_string).collect();
            let help = if otherwise.is_none() {
                "without `else`, the missing branch has no equations; add an `else` branch"
            } else {
                "with a condition that depends on variables, every branch needs the same number of equations"
            };
            return Err(self.sm.diag(
                span,
                format!(
                    "the branches of this if-equation have different numbers of equations ({})",
                    list.join(", ")
                ),
                Some(help.into()),
            ));
        }
        for i in 0..counts[0] {
            out.push(combine(&conds, &lowered, i));
        }
        Ok(())
    }

    /// The equations of one branch of an if-equation (no when-clause, no `reinit`).
    fn branch(
        &mut self,
        body: &[Equation],
        section: Section,
        depth: usize,
    ) -> Result<Vec<flat::Equation>, Diagnostic> {
        let mut out = Vec::new();
        for e in body {
            if let Equation::When { span, .. } | Equation::Call { span, .. } = e {
                return Err(self.sm.diag(
                    *span,
                    "a when-clause, `assert` or `reinit` inside an if-equation with a condition on variables is not supported",
                    Some("put the if inside the when-clause as an if-expression".into()),
                ));
            }
            let before = self.errors.len();
            self.equation(e, section, &mut out, depth + 1);
            if self.errors.len() > before {
                return Err(self.errors.pop().unwrap_or_else(silent));
            }
        }
        Ok(out)
    }

    fn when_clause(
        &mut self,
        branches: &[(Expr, Vec<Equation>)],
        span: Span,
        depth: usize,
    ) -> Result<(), Diagnostic> {
        let origin = self.origin(span);
        let mut clause = flat::WhenClause {
            branches: Vec::new(),
            origin,
        };
        for (c, body) in branches {
            let cond = self.expr(c)?;
            // A vector condition `{a, b}` fires when any element becomes true.
            let condition =
                flatten_expr::balanced(cond.items, FBin::Or).unwrap_or(flat::Expr::Const(0.0));
            let origin = self.origin(c.span);
            let mut actions = Vec::new();
            for e in body {
                self.when_action(e, &mut actions, depth + 1)?;
            }
            clause.branches.push(flat::WhenBranch {
                condition,
                actions,
                origin,
            });
        }
        self.fm.when_clauses.push(clause);
        Ok(())
    }

    fn when_action(
        &mut self,
        e: &Equation,
        out: &mut Vec<flat::WhenAction>,
        depth: usize,
    ) -> Result<(), Diagnostic> {
        if depth > super::super::parser::MAX_DEPTH {
            return Err(self.sm.diag(e.span(), "equations nested too deeply", None));
        }
        match e {
            Equation::Simple { lhs, rhs, span } => {
                let l = self.expr(lhs)?;
                let r = self.expr(rhs)?;
                let mut eqs = Vec::new();
                self.equate(l, r, *span, &mut eqs)?;
                for eq in eqs {
                    let flat::Expr::Var(var) = eq.lhs else {
                        return Err(self.sm.diag(
                            lhs.span,
                            "the left side of an equation in a when-clause must be a variable",
                            Some("write `v = expression;`".into()),
                        ));
                    };
                    out.push(flat::WhenAction::Assign {
                        var,
                        value: eq.rhs,
                        origin: eq.origin,
                    });
                }
                Ok(())
            }
            Equation::Call { name, args, span } => {
                let action = self.action(name, args, *span)?;
                out.push(action);
                Ok(())
            }
            Equation::For {
                var, range, body, ..
            } => {
                let mut failed = None;
                self.for_loop(
                    var,
                    range,
                    |this, out| {
                        for e in body {
                            if let Err(d) = this.when_action(e, out, depth + 1) {
                                failed.get_or_insert(d);
                            }
                        }
                    },
                    out,
                )?;
                failed.map_or(Ok(()), Err)
            }
            Equation::When { span, .. } => {
                Err(self.sm.diag(*span, "when-clauses cannot be nested", None))
            }
            Equation::If { span, .. } => Err(self.sm.diag(
                *span,
                "an if-equation inside a when-clause is not supported",
                Some("write `v = if c then a else b;`".into()),
            )),
            Equation::Connect { span, .. } => {
                Err(self
                    .sm
                    .diag(*span, "`connect` cannot be inside a when-clause", None))
            }
        }
    }

    /// `reinit(x, e)`, `terminate("…")`, `assert(c, "…")` in a when-clause.
    fn action(
        &mut self,
        name: &Ident,
        args: &[Expr],
        span: Span,
    ) -> Result<flat::WhenAction, Diagnostic> {
        let origin = self.origin(span);
        match (name.name.as_str(), args) {
            ("reinit", [x, value]) => {
                let target = self.scalar(x, "the variable of `reinit`")?;
                let flat::Expr::Var(var) = target else {
                    return Err(self
                        .sm
                        .diag(x.span, "`reinit` takes a state variable", None));
                };
                let l = self.expr(x)?;
                let v = self.expr(value)?;
                if l.dim.agree(v.dim).is_none() {
                    return Err(self.sm.diag(
                        value.span,
                        format!("`reinit` of {} to {}", l.dim.describe(), v.dim.describe()),
                        None,
                    ));
                }
                let value = self.scalar(value, "the value of `reinit`")?;
                Ok(flat::WhenAction::Reinit { var, value, origin })
            }
            ("terminate", [msg]) => Ok(flat::WhenAction::Terminate {
                message: self.message(msg)?,
                origin,
            }),
            ("assert", [c, msg, ..]) => Ok(flat::WhenAction::Assert {
                condition: self.scalar(c, "the condition of `assert`")?,
                message: self.message(msg)?,
                origin,
            }),
            ("reinit" | "terminate" | "assert", _) => Err(self.sm.diag(
                span,
                format!("wrong number of arguments to `{}`", name.name),
                None,
            )),
            _ => Err(self.sm.diag(
                name.span,
                format!("`{}(…)` is not an equation", name.name),
                Some("write `lhs = rhs;`".into()),
            )),
        }
    }

    /// A string argument, evaluated now.
    pub(super) fn message(&mut self, e: &Expr) -> Result<String, Diagnostic> {
        match eval(e, self.scope, self.sm)?.v {
            Val::Str(s) => Ok(s),
            _ => Err(self.sm.diag(e.span, "expected a string", None)),
        }
    }

    /// A call written as an equation outside a when-clause: `assert(c, "…")` is checked
    /// whenever `c` becomes false; `reinit` and `terminate` belong in a when-clause.
    fn call_equation(&mut self, name: &Ident, args: &[Expr], span: Span) -> Result<(), Diagnostic> {
        if name.name != "assert" {
            if matches!(name.name.as_str(), "reinit" | "terminate") {
                return Err(self.sm.diag(
                    span,
                    format!("`{}` is only allowed inside a when-clause", name.name),
                    None,
                ));
            }
            return self.action(name, args, span).map(|_| ());
        }
        let action = self.action(name, args, span)?;
        let flat::WhenAction::Assert {
            condition, origin, ..
        } = &action
        else {
            return Ok(());
        };
        let branch = flat::WhenBranch {
            condition: flat::Expr::Not(Box::new(condition.clone())),
            origin: *origin,
            actions: vec![action.clone()],
        };
        self.fm.when_clauses.push(flat::WhenClause {
            branches: vec![branch],
            origin: *origin,
        });
        Ok(())
    }
}

/// Adds the variables `e` takes `der()` of.
fn derivatives_in(e: &flat::Expr, out: &mut std::collections::HashSet<flat::VarId>) {
    use flat::Expr as E;
    match e {
        E::Der(id) => {
            out.insert(*id);
        }
        E::Neg(a) | E::Not(a) | E::NoEvent(a) | E::Smooth(_, a) => derivatives_in(a, out),
        E::Binary(_, a, b) | E::Sample(a, b) => {
            derivatives_in(a, out);
            derivatives_in(b, out);
        }
        E::If(c, a, b) => {
            derivatives_in(c, out);
            derivatives_in(a, out);
            derivatives_in(b, out);
        }
        E::Call(_, args) => args.iter().for_each(|a| derivatives_in(a, out)),
        E::Const(_) | E::Param(_) | E::Var(_) | E::Pre(_) | E::Time | E::Initial => {}
    }
}

/// Equation `i` of an if-equation's branches as one equation: `lhs = if c1 then r1 else …`
/// when every branch has the same left side, else the residuals `0 = if c1 then l1 - r1
/// else …`.
fn combine(conds: &[flat::Expr], branches: &[Vec<flat::Equation>], i: usize) -> flat::Equation {
    let first = &branches[0][i];
    let same_lhs = branches.iter().all(|b| b[i].lhs == first.lhs);
    let side = |eq: &flat::Equation| {
        if same_lhs {
            eq.rhs.clone()
        } else {
            binary(FBin::Sub, eq.lhs.clone(), eq.rhs.clone())
        }
    };
    let mut e = side(&branches[branches.len() - 1][i]);
    for (c, b) in conds.iter().zip(branches).rev() {
        e = flat::Expr::If(Box::new(c.clone()), Box::new(side(&b[i])), Box::new(e));
    }
    flat::Equation {
        lhs: if same_lhs {
            first.lhs.clone()
        } else {
            flat::Expr::Const(0.0)
        },
        rhs: e,
        origin: first.origin,
    }
}

/// Every name read in the equations of `def` (heads of references included).
pub(super) fn equation_names(def: &ModelDef) -> BTreeSet<String> {
    let mut names = BTreeSet::new();
    for eq in def.equations.iter().chain(&def.initial_equations) {
        equation_names_of(eq, &mut names);
    }
    for s in def
        .algorithms
        .iter()
        .chain(&def.initial_algorithms)
        .flatten()
    {
        super::flatten_function::statement_exprs(s, &mut |e| expr_names(e, &mut names));
    }
    for el in &def.elements {
        if let Element::Variable(VarDecl { value: Some(e), .. }) = el {
            expr_names(e, &mut names);
        }
    }
    names
}

fn equation_names_of(eq: &Equation, out: &mut BTreeSet<String>) {
    match eq {
        Equation::Connect { .. } => {}
        Equation::For { body, .. } => body.iter().for_each(|e| equation_names_of(e, out)),
        Equation::Simple { lhs, rhs, .. } => {
            expr_names(lhs, out);
            expr_names(rhs, out);
        }
        Equation::Call { args, .. } => args.iter().for_each(|a| expr_names(a, out)),
        Equation::If {
            branches,
            otherwise,
            ..
        } => {
            for (c, body) in branches {
                expr_names(c, out);
                body.iter().for_each(|e| equation_names_of(e, out));
            }
            otherwise
                .iter()
                .flatten()
                .for_each(|e| equation_names_of(e, out));
        }
        Equation::When { branches, .. } => {
            for (c, body) in branches {
                expr_names(c, out);
                body.iter().for_each(|e| equation_names_of(e, out));
            }
        }
    }
}

fn expr_names(e: &Expr, out: &mut BTreeSet<String>) {
    match &e.kind {
        ExprKind::Name(n) => {
            out.insert(n.clone());
        }
        ExprKind::Member(b, _) => expr_names(b, out),
        ExprKind::Call(_, a) | ExprKind::Array(a) => a.iter().for_each(|x| expr_names(x, out)),
        ExprKind::Tuple(t) => t.iter().flatten().for_each(|x| expr_names(x, out)),
        ExprKind::Index(b, s) => {
            expr_names(b, out);
            s.iter().for_each(|x| expr_names(x, out));
        }
        ExprKind::Unary(_, a) => expr_names(a, out),
        ExprKind::Binary(_, a, b) => {
            expr_names(a, out);
            expr_names(b, out);
        }
        ExprKind::If(c, a, b) => {
            expr_names(c, out);
            expr_names(a, out);
            expr_names(b, out);
        }
        ExprKind::Matrix(r) => r.iter().flatten().for_each(|x| expr_names(x, out)),
        ExprKind::Range(a, s, b) => {
            expr_names(a, out);
            if let Some(s) = s {
                expr_names(s, out);
            }
            expr_names(b, out);
        }
        ExprKind::Comprehension(b, _, r) => {
            expr_names(b, out);
            expr_names(r, out);
        }
        ExprKind::Number(_) | ExprKind::Bool(_) | ExprKind::Str(_) => {}
    }
}
