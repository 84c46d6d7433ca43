//! User functions (Modelica 3.6 chapter 12): found by name before a model's equations
//! are lowered, then inlined at every call. A call binds the function's inputs to the
//! arguments, runs its algorithm symbolically over them (`flatten_algorithm.rs`) and
//! stands for its outputs' values, so a function costs nothing at run time beyond its
//! expressions, and its Jacobian is derived with the model's. Inputs and outputs are
//! taken as of any unit unless they declare one.

use std::collections::HashMap;

use spindle_components::Dimension;
use spindle_equations::flat;

use super::flatten::Lowerer;
use super::flatten_algorithm::{Frame, Local};
use super::flatten_expr::{Dim, Lowered};
use super::*;

/// Calls nested deeper than this are refused (a recursive function never ends here).
const MAX_CALL_DEPTH: usize = 32;

/// A function definition with its full name (the context of the names it uses).
#[derive(Debug)]
pub(super) struct FunctionInfo {
    pub def: Rc<ModelDef>,
    pub full: String,
}

/// The functions a model can call: by (the calling class's full name, the name as
/// written there).
pub(super) type Functions = HashMap<(String, String), Rc<FunctionInfo>>;

impl Elaborator<'_> {
    /// The user functions that `def` (with full name `ctx`) calls, directly or through
    /// other functions.
    pub(super) fn functions_for(&mut self, def: &ModelDef, ctx: &str) -> Functions {
        let mut out = Functions::new();
        let mut todo = vec![(ctx.to_string(), called_names(def))];
        while let Some((ctx, names)) = todo.pop() {
            for name in names {
                let key = (ctx.clone(), name.clone());
                if out.contains_key(&key) || is_builtin(&name) {
                    continue;
                }
                let Some(entry) = self.resolve_class(&name, &ctx) else {
                    continue;
                };
                if entry.def.kind != ClassKind::Function {
                    continue;
                }
                let info = Rc::new(FunctionInfo {
                    def: entry.def.clone(),
                    full: entry.full.clone(),
                });
                todo.push((entry.full.clone(), called_names(&entry.def)));
                out.insert(key, info);
            }
        }
        out
    }
}

/// Names the language itself defines as functions or operators (the tables the
/// expression lowering uses).
fn is_builtin(name: &str) -> bool {
    super::flatten_expr::OPERATORS
        .iter()
        .any(|(n, _)| *n == name)
        || super::flatten_expr::function(name).is_some()
        || matches!(name, "sum" | "size" | "reinit" | "assert" | "terminate")
}

/// Every name called in `def`'s declarations, equations and algorithms.
fn called_names(def: &ModelDef) -> Vec<String> {
    let mut out = Vec::new();
    let mut visit = |e: &Expr| calls_in(e, &mut out);
    for el in &def.elements {
        match el {
            Element::Variable(v) => {
                v.value.iter().for_each(&mut visit);
                v.attrs.iter().for_each(|m| visit(&m.value));
                v.dims.iter().for_each(&mut visit);
            }
            Element::Parameter(p) => p.value.iter().for_each(&mut visit),
            _ => {}
        }
    }
    for eq in def.equations.iter().chain(&def.initial_equations) {
        equation_exprs(eq, &mut visit);
    }
    for s in def
        .algorithms
        .iter()
        .chain(&def.initial_algorithms)
        .flatten()
    {
        statement_exprs(s, &mut visit);
    }
    out
}

fn calls_in(e: &Expr, out: &mut Vec<String>) {
    match &e.kind {
        ExprKind::Call(f, args) => {
            out.push(f.name.clone());
            args.iter().for_each(|a| calls_in(a, out));
        }
        ExprKind::Index(b, s) => {
            calls_in(b, out);
            s.iter().for_each(|a| calls_in(a, out));
        }
        ExprKind::Unary(_, a) | ExprKind::Member(a, _) => calls_in(a, out),
        ExprKind::Binary(_, a, b) | ExprKind::Comprehension(a, _, b) => {
            calls_in(a, out);
            calls_in(b, out);
        }
        ExprKind::If(c, a, b) => [c, a, b].iter().for_each(|x| calls_in(x, out)),
        ExprKind::Array(v) => v.iter().for_each(|a| calls_in(a, out)),
        ExprKind::Tuple(t) => t.iter().flatten().for_each(|a| calls_in(a, out)),
        ExprKind::Matrix(r) => r.iter().flatten().for_each(|a| calls_in(a, out)),
        ExprKind::Range(a, s, b) => {
            calls_in(a, out);
            s.iter().for_each(|x| calls_in(x, out));
            calls_in(b, out);
        }
        ExprKind::Number(_) | ExprKind::Bool(_) | ExprKind::Str(_) | ExprKind::Name(_) => {}
    }
}

fn equation_exprs(eq: &Equation, f: &mut dyn FnMut(&Expr)) {
    match eq {
        Equation::Connect { .. } => {}
        Equation::Simple { lhs, rhs, .. } => {
            f(lhs);
            f(rhs);
        }
        Equation::Call { args, .. } => args.iter().for_each(f),
        Equation::For { range, body, .. } => {
            f(range);
            body.iter().for_each(|e| equation_exprs(e, f));
        }
        Equation::If {
            branches,
            otherwise,
            ..
        } => {
            for (c, b) in branches {
                f(c);
                b.iter().for_each(|e| equation_exprs(e, f));
            }
            otherwise
                .iter()
                .flatten()
                .for_each(|e| equation_exprs(e, f));
        }
        Equation::When { branches, .. } => {
            for (c, b) in branches {
                f(c);
                b.iter().for_each(|e| equation_exprs(e, f));
            }
        }
    }
}

pub(super) fn statement_exprs(s: &Statement, f: &mut dyn FnMut(&Expr)) {
    match s {
        Statement::Assign { target, value, .. } => {
            f(target);
            f(value);
        }
        Statement::Tuple { targets, call, .. } => {
            targets.iter().flatten().for_each(&mut *f);
            f(call);
        }
        Statement::Call { args, .. } => args.iter().for_each(f),
        Statement::If {
            branches,
            otherwise,
            ..
        } => {
            for (c, b) in branches {
                f(c);
                b.iter().for_each(|s| statement_exprs(s, f));
            }
            otherwise
                .iter()
                .flatten()
                .for_each(|s| statement_exprs(s, f));
        }
        Statement::When { branches, .. } => {
            for (c, b) in branches {
                f(c);
                b.iter().for_each(|s| statement_exprs(s, f));
            }
        }
        Statement::For { range, body, .. } => {
            f(range);
            body.iter().for_each(|s| statement_exprs(s, f));
        }
        Statement::While {
            condition, body, ..
        } => {
            f(condition);
            body.iter().for_each(|s| statement_exprs(s, f));
        }
        Statement::Break(_) | Statement::Return(_) => {}
    }
}

/// How a function declares one of its variables.
struct Declared<'d> {
    decl: &'d VarDecl,
    input: bool,
    output: bool,
}

fn declarations(def: &ModelDef) -> Vec<Declared<'_>> {
    def.elements
        .iter()
        .filter_map(|el| match el {
            Element::Variable(v) => Some(Declared {
                decl: v,
                input: v.dir == Some(Direction::Input),
                output: v.dir == Some(Direction::Output),
            }),
            _ => None,
        })
        .collect()
}

impl Lowerer<'_> {
    /// The user function `name` stands for where the lowering is now.
    pub(super) fn user_function(&self, name: &str) -> Option<Rc<FunctionInfo>> {
        let ctx = self.fn_ctx.last()?;
        self.functions
            .get(&(ctx.clone(), name.to_string()))
            .cloned()
    }

    /// The outputs of `f` called with `args` (at `call`), in declaration order.
    pub(super) fn inline(
        &mut self,
        call: &Expr,
        f: &FunctionInfo,
        args: &[Expr],
    ) -> Result<Vec<Lowered>, Diagnostic> {
        if self.fn_ctx.len() > MAX_CALL_DEPTH {
            return Err(self.sm.diag(
                call.span,
                format!(
                    "calls nested more than {MAX_CALL_DEPTH} deep (is `{}` recursive?)",
                    f.full
                ),
                Some("recursive functions are not supported".into()),
            ));
        }
        let decls = declarations(&f.def);
        let inputs: Vec<&Declared> = decls.iter().filter(|d| d.input).collect();
        if args.len() > inputs.len() {
            return Err(self.sm.diag(
                call.span,
                format!(
                    "`{}` takes {} argument(s), got {}",
                    f.def.name.name,
                    inputs.len(),
                    args.len()
                ),
                None,
            ));
        }
        let mut bound = Vec::new();
        for a in args {
            bound.push(self.expr(a)?);
        }
        if self.frames.is_empty() {
            // A call written in an equation: its own budget of statements.
            self.steps = 0;
        }
        self.frames.push(Frame::Function(HashMap::new()));
        self.fn_ctx.push(f.full.clone());
        let saved_loops = std::mem::take(&mut self.scope.loop_vars);
        let r = self.run_function(call, f, &decls, bound);
        self.scope.loop_vars = saved_loops;
        self.fn_ctx.pop();
        self.frames.pop();
        r
    }

    fn run_function(
        &mut self,
        call: &Expr,
        f: &FunctionInfo,
        decls: &[Declared],
        mut args: Vec<Lowered>,
    ) -> Result<Vec<Lowered>, Diagnostic> {
        args.reverse();
        for d in decls {
            let v = d.decl;
            let dim = self.declared_dim(v);
            let value = if d.input {
                match args.pop() {
                    Some(a) => Some(self.checked_argument(call, f, v, a, dim)?),
                    None => match &v.value {
                        Some(default) => Some(self.expr(default)?),
                        None => {
                            return Err(self.sm.diag(
                                call.span,
                                format!("`{}` needs its input `{}`", f.def.name.name, v.name.name),
                                None,
                            ))
                        }
                    },
                }
            } else {
                match &v.value {
                    Some(b) => Some(self.expr(b)?),
                    None => None,
                }
            };
            let shape = self.declared_shape(v)?;
            if let (Some(val), Some(sh)) = (&value, &shape) {
                if &val.shape != sh {
                    return Err(self.sm.diag(
                        v.span,
                        format!(
                            "`{}` is declared with size {sh:?} but given {}",
                            v.name.name,
                            val.shape_name()
                        ),
                        None,
                    ));
                }
            }
            let local = Local {
                value: value.map(|l| Lowered { dim, ..l }),
                shape: shape.or_else(|| {
                    if v.dims.is_empty() {
                        Some(Vec::new())
                    } else {
                        None
                    }
                }),
                dim,
                input: d.input,
            };
            if let Some(Frame::Function(locals)) = self.frames.last_mut() {
                locals.insert(v.name.name.clone(), local);
            }
        }
        for body in &f.def.algorithms {
            if self.statements(body, 0)? == super::flatten_algorithm::Flow::Break {
                return Err(self
                    .sm
                    .diag(f.def.name.span, "`break` outside a loop", None));
            }
        }
        let Some(Frame::Function(locals)) = self.frames.last() else {
            return Ok(Vec::new());
        };
        let mut outs = Vec::new();
        for d in decls.iter().filter(|d| d.output) {
            let local = &locals[&d.decl.name.name];
            match &local.value {
                Some(v) => outs.push(v.clone()),
                None => {
                    return Err(self.sm.diag(
                        call.span,
                        format!(
                            "`{}` does not assign its output `{}`",
                            f.def.name.name, d.decl.name.name
                        ),
                        None,
                    ))
                }
            }
        }
        Ok(outs)
    }

    /// An argument checked against the input it binds: size and unit.
    fn checked_argument(
        &mut self,
        call: &Expr,
        f: &FunctionInfo,
        v: &VarDecl,
        a: Lowered,
        dim: Dim,
    ) -> Result<Lowered, Diagnostic> {
        if v.dims.is_empty() != a.shape.is_empty() {
            return Err(self.sm.diag(
                call.span,
                format!(
                    "input `{}` of `{}` takes {}, got {}",
                    v.name.name,
                    f.def.name.name,
                    if v.dims.is_empty() {
                        "a scalar"
                    } else {
                        "an array"
                    },
                    a.shape_name()
                ),
                None,
            ));
        }
        if a.dim.agree(dim).is_none() {
            return Err(self.sm.diag(
                call.span,
                format!(
                    "input `{}` of `{}` is in {}, got {}",
                    v.name.name,
                    f.def.name.name,
                    dim.describe(),
                    a.dim.describe()
                ),
                None,
            ));
        }
        Ok(a)
    }

    /// The unit a function variable declares, or any.
    fn declared_dim(&self, v: &VarDecl) -> Dim {
        v.attrs
            .iter()
            .find(|m| m.name.name == "unit")
            .and_then(|m| match &m.value.kind {
                ExprKind::Str(u) => Dimension::parse(u).ok().map(Dim::Known),
                _ => None,
            })
            .unwrap_or(Dim::Any)
    }

    /// The declared shape when every size is known now (`None` with a `:`).
    fn declared_shape(&mut self, v: &VarDecl) -> Result<Option<Vec<usize>>, Diagnostic> {
        let mut shape = Vec::new();
        for d in &v.dims {
            if matches!(&d.kind, ExprKind::Name(n) if n == ":") {
                return Ok(None);
            }
            let l = self.read(d)?;
            let n = match l.items.as_slice() {
                [x] if l.shape.is_empty() => self.fold(x),
                _ => None,
            };
            match n {
                Some(n) if n >= 0.0 && n.fract() == 0.0 => shape.push(n as usize),
                _ => {
                    return Err(self.sm.diag(
                        d.span,
                        "a size must be a whole number known when the function is called",
                        None,
                    ))
                }
            }
        }
        Ok(Some(shape))
    }

    /// Assigns a function's variable (or one element of it).
    pub(super) fn assign_local(&mut self, target: &Expr, value: Lowered) -> Result<(), Diagnostic> {
        let (name, subs) = match &target.kind {
            ExprKind::Name(n) => (n.as_str(), &[][..]),
            ExprKind::Index(b, s) => match &b.kind {
                ExprKind::Name(n) => (n.as_str(), s.as_slice()),
                _ => {
                    return Err(self.sm.diag(
                        target.span,
                        "expected a variable of the function",
                        None,
                    ))
                }
            },
            _ => {
                return Err(self
                    .sm
                    .diag(target.span, "expected a variable of the function", None))
            }
        };
        let index = match subs {
            [] => None,
            [i] => Some(self.index_value(i)?),
            _ => {
                return Err(self.sm.diag(
                    target.span,
                    "only vectors can be assigned element by element",
                    None,
                ))
            }
        };
        let Some(Frame::Function(locals)) = self.frames.last_mut() else {
            return Ok(());
        };
        let Some(local) = locals.get_mut(name) else {
            return Err(self.sm.diag(
                target.span,
                format!("`{name}` is not a variable of this function"),
                None,
            ));
        };
        if local.input {
            return Err(self.sm.diag(
                target.span,
                format!("`{name}` is an input and cannot be assigned"),
                None,
            ));
        }
        let dim = local.dim;
        match index {
            None => {
                if let Some(sh) = &local.shape {
                    if *sh != value.shape {
                        return Err(self.sm.diag(
                            target.span,
                            format!(
                                "`{name}` has size {sh:?}; this assigns {}",
                                value.shape_name()
                            ),
                            None,
                        ));
                    }
                }
                local.value = Some(Lowered { dim, ..value });
            }
            Some(k) => {
                if !value.shape.is_empty() {
                    return Err(self.sm.diag(target.span, "an element takes a scalar", None));
                }
                let n = local
                    .value
                    .as_ref()
                    .map(|v| v.items.len())
                    .or_else(|| local.shape.as_ref().and_then(|s| s.first().copied()));
                let Some(n) = n.filter(|_| local.shape.as_ref().is_none_or(|s| s.len() == 1))
                else {
                    return Err(self.sm.diag(
                        target.span,
                        format!("`{name}` has no size known here"),
                        None,
                    ));
                };
                if k == 0 || k > n {
                    return Err(self.sm.diag(
                        target.span,
                        format!("index {k} is out of range for `{name}` (1..{n})"),
                        None,
                    ));
                }
                let cur = local.value.get_or_insert_with(|| Lowered {
                    shape: vec![n],
                    items: vec![flat::Expr::Const(0.0); n],
                    dim,
                });
                cur.items[k - 1] = value
                    .items
                    .into_iter()
                    .next()
                    .unwrap_or(flat::Expr::Const(0.0));
            }
        }
        Ok(())
    }

    /// A function's variable read by name (`None`: not one, or not in a function).
    pub(super) fn local_value(&self, name: &str, at: &Expr) -> Option<Result<Lowered, Diagnostic>> {
        let Some(Frame::Function(locals)) = self.frames.last() else {
            return None;
        };
        let local = locals.get(name)?;
        Some(local.value.clone().ok_or_else(|| {
            self.sm.diag(
                at.span,
                format!("`{name}` is read before it is assigned"),
                None,
            )
        }))
    }

    /// The elements of a function's variable that `subs` select (none: all).
    pub(super) fn select_local(
        &mut self,
        e: &Expr,
        name: &str,
        whole: Lowered,
        subs: &[Expr],
    ) -> Result<Lowered, Diagnostic> {
        match (whole.shape.len(), subs) {
            (_, []) => Ok(whole),
            (1, [i]) => {
                let k = self.index_value(i)?;
                match whole.items.get(k.wrapping_sub(1)) {
                    Some(x) => Ok(Lowered::scalar(x.clone(), whole.dim)),
                    None => Err(self.err(
                        i,
                        format!(
                            "index {k} is out of range for `{name}` (1..{})",
                            whole.items.len()
                        ),
                        None,
                    )),
                }
            }
            (2, [i, j]) => {
                let (r, c) = (self.index_value(i)?, self.index_value(j)?);
                let cols = whole.shape[1];
                if r == 0 || c == 0 || r > whole.shape[0] || c > cols {
                    return Err(self.err(
                        e,
                        format!("index ({r}, {c}) is out of range for `{name}`"),
                        None,
                    ));
                }
                Ok(Lowered::scalar(
                    whole.items[(r - 1) * cols + c - 1].clone(),
                    whole.dim,
                ))
            }
            (0, _) => Err(self.err(e, format!("`{name}` is a scalar"), None)),
            _ => Err(self.err(
                e,
                format!("`{name}` takes {} subscript(s)", whole.shape.len()),
                None,
            )),
        }
    }

    /// Whether `name` is a variable of the function being run.
    pub(super) fn is_local(&self, name: &str) -> bool {
        matches!(self.frames.last(), Some(Frame::Function(l)) if l.contains_key(name))
    }
}
