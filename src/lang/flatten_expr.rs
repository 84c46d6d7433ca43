//! Expressions of a model's equations to scalar expressions of the flat IR, with their
//! physical dimension checked on the way (Modelica's rules: terms of a sum, the sides of
//! a relation and the branches of an `if` agree; `sin`, `exp`, … take dimensionless
//! arguments). A part that reads no variable is evaluated here, in SI, like a parameter
//! value. Arrays are expanded: a vector variable becomes its element variables.

use spindle_components::Dimension;
use spindle_equations::flat::{self, BinOp as FBin, Function};

use super::flatten::Lowerer;
pub(super) use super::flatten_units::Dim;
use super::*;

/// A lowered expression: a scalar (`shape` empty), a vector (`[n]`) or a matrix
/// (`[rows, columns]`), its elements in row-major order.
#[derive(Clone, Debug)]
pub(super) struct Lowered {
    pub shape: Vec<usize>,
    pub items: Vec<flat::Expr>,
    pub dim: Dim,
}

impl Lowered {
    pub(super) fn scalar(e: flat::Expr, dim: Dim) -> Lowered {
        Lowered {
            shape: Vec::new(),
            items: vec![e],
            dim,
        }
    }
    fn map(self, f: impl Fn(flat::Expr) -> flat::Expr) -> Lowered {
        Lowered {
            items: self.items.into_iter().map(f).collect(),
            ..self
        }
    }
    pub(super) fn shape_name(&self) -> String {
        match self.shape.as_slice() {
            [] => "a scalar".into(),
            [n] => format!("a vector of {n} elements"),
            s => format!("a {}×{} matrix", s[0], s[1]),
        }
    }
}

type LResult = Result<Lowered, Diagnostic>;

fn bx(e: flat::Expr) -> Box<flat::Expr> {
    Box::new(e)
}

pub(super) fn binary(op: FBin, a: flat::Expr, b: flat::Expr) -> flat::Expr {
    flat::Expr::Binary(op, bx(a), bx(b))
}

/// The built-in functions of one argument or two that map to the IR's, and whether the
/// result keeps the argument's dimension.
pub(super) fn function(name: &str) -> Option<(Function, usize)> {
    Some(match name {
        "sin" => (Function::Sin, 1),
        "cos" => (Function::Cos, 1),
        "tan" => (Function::Tan, 1),
        "asin" => (Function::Asin, 1),
        "acos" => (Function::Acos, 1),
        "atan" => (Function::Atan, 1),
        "atan2" => (Function::Atan2, 2),
        "sinh" => (Function::Sinh, 1),
        "cosh" => (Function::Cosh, 1),
        "tanh" => (Function::Tanh, 1),
        "exp" => (Function::Exp, 1),
        "log" => (Function::Log, 1),
        "log10" => (Function::Log10, 1),
        "sqrt" => (Function::Sqrt, 1),
        "abs" => (Function::Abs, 1),
        "sign" => (Function::Sign, 1),
        "min" => (Function::Min, 2),
        "max" => (Function::Max, 2),
        "floor" => (Function::Floor, 1),
        "ceil" => (Function::Ceil, 1),
        "integer" => (Function::Integer, 1),
        "mod" => (Function::Mod, 2),
        "rem" => (Function::Rem, 2),
        "div" => (Function::Div, 2),
        _ => return None,
    })
}

/// The built-in operators of equations, with the number of arguments they take.
pub(super) const OPERATORS: &[(&str, usize)] = &[
    ("der", 1),
    ("pre", 1),
    ("edge", 1),
    ("change", 1),
    ("initial", 0),
    ("noEvent", 1),
    ("smooth", 2),
    ("sample", 2),
];

impl Lowerer<'_> {
    pub(super) fn err(&self, e: &Expr, msg: impl Into<String>, help: Option<String>) -> Diagnostic {
        self.sm.diag(e.span, msg, help)
    }

    /// Lowers `e`.
    pub(super) fn expr(&mut self, e: &Expr) -> LResult {
        if !self.reads_variables(e) {
            return self.constant(e);
        }
        match &e.kind {
            ExprKind::Name(_) | ExprKind::Index(..) | ExprKind::Member(..) => self.reference(e),
            ExprKind::Unary(op, a) => {
                let a = self.expr(a)?;
                Ok(match op {
                    UnOp::Plus => a,
                    UnOp::Neg => a.map(|x| flat::Expr::Neg(bx(x))),
                    UnOp::Not => Lowered {
                        dim: Dim::Number,
                        ..a.map(|x| flat::Expr::Not(bx(x)))
                    },
                })
            }
            ExprKind::Binary(op, a, b) => {
                let (x, y) = (self.expr(a)?, self.expr(b)?);
                self.binary(e, *op, x, y, b)
            }
            ExprKind::If(c, a, b) => {
                let c = self.scalar(c, "an if-condition")?;
                let (x, y) = (self.expr(a)?, self.expr(b)?);
                let Some(dim) = x.dim.agree(y.dim) else {
                    return Err(self.err(
                        e,
                        format!(
                            "the branches of this if-expression have different units: {} and {}",
                            x.dim.describe(),
                            y.dim.describe()
                        ),
                        None,
                    ));
                };
                if x.shape != y.shape {
                    return Err(self.err(
                        e,
                        format!(
                            "the branches of this if-expression differ in size: {} and {}",
                            x.shape_name(),
                            y.shape_name()
                        ),
                        None,
                    ));
                }
                let items = x
                    .items
                    .into_iter()
                    .zip(y.items)
                    .map(|(p, q)| flat::Expr::If(bx(c.clone()), bx(p), bx(q)))
                    .collect();
                Ok(Lowered {
                    shape: x.shape,
                    items,
                    dim,
                })
            }
            ExprKind::Call(f, args) => self.call(e, &f.name, args),
            ExprKind::Array(items) => self.array(e, items),
            _ => Err(self.err(
                e,
                "this kind of expression is not supported with variables",
                Some("write it element by element, or with a for-loop".into()),
            )),
        }
    }

    /// `e` as one scalar expression.
    pub(super) fn scalar(&mut self, e: &Expr, what: &str) -> Result<flat::Expr, Diagnostic> {
        let l = self.expr(e)?;
        self.single(e, l, what)
    }

    fn single(&self, e: &Expr, l: Lowered, what: &str) -> Result<flat::Expr, Diagnostic> {
        if !l.shape.is_empty() {
            return Err(self.err(
                e,
                format!("{what} must be a scalar, got {}", l.shape_name()),
                None,
            ));
        }
        Ok(l.items.into_iter().next().unwrap_or(flat::Expr::Const(0.0)))
    }

    /// Whether `e` reads a variable (or `time`, or a port of a component).
    pub(super) fn reads_variables(&self, e: &Expr) -> bool {
        match &e.kind {
            ExprKind::Name(n) => self.is_variable_name(n),
            ExprKind::Member(..) => true,
            ExprKind::Call(f, args) => {
                OPERATORS.iter().any(|(n, _)| *n == f.name)
                    || self.user_function(&f.name).is_some()
                    || args.iter().any(|a| self.reads_variables(a))
            }
            ExprKind::Index(b, s) => {
                self.reads_variables(b) || s.iter().any(|a| self.reads_variables(a))
            }
            ExprKind::Unary(_, a) => self.reads_variables(a),
            ExprKind::Binary(_, a, b) => self.reads_variables(a) || self.reads_variables(b),
            ExprKind::If(c, a, b) => {
                self.reads_variables(c) || self.reads_variables(a) || self.reads_variables(b)
            }
            ExprKind::Array(v) => v.iter().any(|a| self.reads_variables(a)),
            ExprKind::Tuple(_) => true,
            ExprKind::Matrix(r) => r.iter().flatten().any(|a| self.reads_variables(a)),
            ExprKind::Range(a, s, b) => {
                self.reads_variables(a)
                    || s.as_ref().is_some_and(|s| self.reads_variables(s))
                    || self.reads_variables(b)
            }
            ExprKind::Comprehension(b, _, r) => self.reads_variables(b) || self.reads_variables(r),
            ExprKind::Number(_) | ExprKind::Bool(_) | ExprKind::Str(_) => false,
        }
    }

    fn is_variable_name(&self, n: &str) -> bool {
        if self.scope.loop_vars.iter().any(|(v, _)| v == n) {
            return false;
        }
        if matches!(
            self.frames.last(),
            Some(super::flatten_algorithm::Frame::Function(_))
        ) {
            // A function sees its own variables only.
            return self.is_local(n);
        }
        let head = n.split('.').next().unwrap_or(n);
        n == "time"
            || self.vars.contains_key(n)
            || self.components.contains_key(head)
            || self.submodels.contains(head)
    }

    /// A part without variables, evaluated now: a parameter read by name stays a
    /// parameter of the IR, anything else becomes constants.
    fn constant(&mut self, e: &Expr) -> LResult {
        let v = eval(e, self.scope, self.sm).map_err(|d| {
            if let ExprKind::Name(n) = &e.kind {
                if !self.scope.index.contains_key(n) && super::super::units::find(n).is_none() {
                    return self.unknown_name(e, n);
                }
            }
            d
        })?;
        let dim = match v.dim {
            Some(d) => Dim::Known(d),
            None if mentions_names(e) => Dim::Any,
            None => Dim::Number,
        };
        let one = |x: f64| flat::Expr::Const(x);
        Ok(match v.v {
            Val::Num(x) => match &e.kind {
                ExprKind::Name(n) => Lowered::scalar(self.parameter(n, x, v.dim, e), dim),
                _ => Lowered::scalar(one(x), dim),
            },
            Val::Bool(b) => Lowered::scalar(one(if b { 1.0 } else { 0.0 }), Dim::Number),
            Val::Vector(xs) => Lowered {
                shape: vec![xs.len()],
                items: xs.into_iter().map(one).collect(),
                dim,
            },
            Val::Matrix(m) => Lowered {
                shape: vec![m.len(), m.first().map_or(0, Vec::len)],
                items: m.into_iter().flatten().map(one).collect(),
                dim,
            },
            Val::Str(_) => {
                return Err(self.err(e, "a string is not a value in an equation", None));
            }
        })
    }

    fn unknown_name(&self, e: &Expr, n: &str) -> Diagnostic {
        let mut names: Vec<String> = self.vars.keys().cloned().collect();
        names.extend(self.components.keys().cloned());
        names.extend(Env::names(&*self.scope));
        names.push("time".into());
        self.err(
            e,
            format!("unknown name `{n}`"),
            did_you_mean(n, names.iter().map(String::as_str)),
        )
    }

    /// A variable, an element of one, or a port (element) of a component.
    fn reference(&mut self, e: &Expr) -> LResult {
        let (base, subs) = match &e.kind {
            ExprKind::Index(b, s) => (b.as_ref(), s.as_slice()),
            _ => (e, &[][..]),
        };
        let whole = match &base.kind {
            ExprKind::Name(n) if n == "time" => {
                if !subs.is_empty() {
                    return Err(self.err(e, "`time` is a scalar", None));
                }
                return Ok(Lowered::scalar(
                    flat::Expr::Time,
                    Dim::Known(Dimension::TIME),
                ));
            }
            ExprKind::Name(n) if self.is_local(n) => {
                let whole = self.local_value(n, base).unwrap_or_else(|| Err(self.unknown_name(base, n)))?;
                return self.select_local(e, n, whole, subs);
            }
            ExprKind::Name(n) => match self.vars.get(n) {
                Some(v) => v.clone(),
                None => match n.split_once('.') {
                    Some((head, port)) if self.components.contains_key(head) => {
                        self.component_port(base, head.to_string(), port)?
                    }
                    Some((head, _)) if self.submodels.contains(head) => {
                        return Err(self.err(
                            base,
                            format!("the ports of sub-model `{head}` cannot be read or determined in equations"),
                            Some("connect them to an input or output of this model with `connect`".into()),
                        ))
                    }
                    _ => return Err(self.unknown_name(base, n)),
                },
            },
            ExprKind::Member(inner, port) => {
                let ExprKind::Index(head, isubs) = &inner.kind else {
                    return Err(self.err(e, "expected a port of a component", None));
                };
                let ExprKind::Name(h) = &head.kind else {
                    return Err(self.err(e, "expected a port of a component", None));
                };
                let [i] = isubs.as_slice() else {
                    return Err(self.err(inner, format!("`{h}` takes one subscript"), None));
                };
                let k = self.index_value(i)?;
                let key = format!("{h}[{k}]");
                if !self.components.contains_key(&key) {
                    return Err(self.err(
                        inner,
                        format!("`{key}` is not a component of this model"),
                        None,
                    ));
                }
                self.component_port(base, key, &port.name)?
            }
            _ => return Err(self.err(e, "expected a variable", None)),
        };
        self.select(e, whole, subs)
    }

    /// The elements `subs` select (none: all).
    fn select(&mut self, e: &Expr, whole: super::flatten::VarRef, subs: &[Expr]) -> LResult {
        let dim = whole.dim;
        let to_expr = |ids: Vec<flat::VarId>| ids.into_iter().map(flat::Expr::Var).collect();
        match (whole.array, subs) {
            (false, []) => Ok(Lowered::scalar(flat::Expr::Var(whole.ids[0]), dim)),
            (true, []) => Ok(Lowered {
                shape: vec![whole.ids.len()],
                items: to_expr(whole.ids),
                dim,
            }),
            (true, [i]) => {
                let k = self.index_value(i)?;
                match whole.ids.get(k.wrapping_sub(1)) {
                    Some(id) => Ok(Lowered::scalar(flat::Expr::Var(*id), dim)),
                    None => Err(self.err(
                        i,
                        format!(
                            "index {k} is out of range for `{}` (1..{})",
                            whole.name,
                            whole.ids.len()
                        ),
                        None,
                    )),
                }
            }
            (false, _) => Err(self.err(e, format!("`{}` is a scalar", whole.name), None)),
            (true, _) => Err(self.err(e, format!("`{}` takes one subscript", whole.name), None)),
        }
    }

    /// A 1-based index evaluated now (loop variables and parameters).
    pub(super) fn index_value(&mut self, i: &Expr) -> Result<usize, Diagnostic> {
        let k = if self.reads_variables(i) {
            // A function's variables are often known numbers at a call (loop counters).
            let (_, known) = self.read_scalar(i, "an index")?;
            match known {
                Some(x) if x.fract() == 0.0 && x.abs() < 1e15 => x as i64,
                _ => return Err(self.err(i, "an index must not depend on variables", None)),
            }
        } else {
            let v = eval(i, self.scope, self.sm)?;
            as_int(self.sm, i.span, &v, "an index")?
        };
        if k < 1 {
            return Err(self.err(
                i,
                format!("index {k} is out of range (indices start at 1)"),
                None,
            ));
        }
        Ok(k as usize)
    }

    fn binary(&mut self, e: &Expr, op: BinOp, x: Lowered, y: Lowered, at_b: &Expr) -> LResult {
        let fop = |op: BinOp| match op {
            BinOp::Add => FBin::Add,
            BinOp::Sub => FBin::Sub,
            BinOp::Mul => FBin::Mul,
            BinOp::Div => FBin::Div,
            BinOp::Pow => FBin::Pow,
            BinOp::Lt => FBin::Lt,
            BinOp::Le => FBin::Le,
            BinOp::Gt => FBin::Gt,
            BinOp::Ge => FBin::Ge,
            BinOp::Eq => FBin::Eq,
            BinOp::Ne => FBin::Ne,
            BinOp::And => FBin::And,
            BinOp::Or => FBin::Or,
        };
        match op {
            BinOp::Add
            | BinOp::Sub
            | BinOp::Lt
            | BinOp::Le
            | BinOp::Gt
            | BinOp::Ge
            | BinOp::Eq
            | BinOp::Ne => {
                let Some(dim) = x.dim.agree(y.dim) else {
                    let verb = if matches!(op, BinOp::Add | BinOp::Sub) {
                        "add"
                    } else {
                        "compare"
                    };
                    return Err(self.err(
                        e,
                        format!(
                            "cannot {verb} {} and {}",
                            x.dim.describe(),
                            y.dim.describe()
                        ),
                        None,
                    ));
                };
                let dim = if matches!(op, BinOp::Add | BinOp::Sub) {
                    dim
                } else {
                    Dim::Number
                };
                self.elementwise(e, fop(op), x, y, dim)
            }
            BinOp::And | BinOp::Or => self.elementwise(e, fop(op), x, y, Dim::Number),
            BinOp::Mul => self.product(e, x, y),
            BinOp::Div => {
                if !y.shape.is_empty() {
                    return Err(self.err(at_b, "only division by a scalar is supported", None));
                }
                let dim = x.dim.mul(y.dim.inv());
                self.elementwise(e, FBin::Div, x, y, dim)
            }
            BinOp::Pow => self.power(e, x, y, at_b),
        }
    }

    /// Element by element, a scalar on either side broadcast.
    fn elementwise(&self, e: &Expr, op: FBin, x: Lowered, y: Lowered, dim: Dim) -> LResult {
        let shape = match (x.shape.is_empty(), y.shape.is_empty()) {
            (_, true) => x.shape.clone(),
            (true, false) => y.shape.clone(),
            (false, false) if x.shape == y.shape => x.shape.clone(),
            _ => {
                return Err(self.err(
                    e,
                    format!(
                        "sizes do not match: {} and {}",
                        x.shape_name(),
                        y.shape_name()
                    ),
                    None,
                ))
            }
        };
        let n: usize = shape.iter().product();
        let pick = |l: &Lowered, k: usize| l.items[if l.items.len() == 1 { 0 } else { k }].clone();
        let items = (0..n)
            .map(|k| binary(op, pick(&x, k), pick(&y, k)))
            .collect();
        Ok(Lowered { shape, items, dim })
    }

    /// `*`: scalar × anything, vector · vector, matrix × vector.
    fn product(&self, e: &Expr, x: Lowered, y: Lowered) -> LResult {
        let dim = x.dim.mul(y.dim);
        match (x.shape.as_slice(), y.shape.as_slice()) {
            ([], _) | (_, []) => self.elementwise(e, FBin::Mul, x, y, dim),
            ([n], [m]) if n == m => {
                let terms = x
                    .items
                    .into_iter()
                    .zip(y.items)
                    .map(|(a, b)| binary(FBin::Mul, a, b));
                Ok(Lowered::scalar(sum(terms), dim))
            }
            ([r, c], [m]) if c == m => {
                let items = (0..*r)
                    .map(|i| {
                        sum((0..*c).map(|j| {
                            binary(FBin::Mul, x.items[i * c + j].clone(), y.items[j].clone())
                        }))
                    })
                    .collect();
                Ok(Lowered {
                    shape: vec![*r],
                    items,
                    dim,
                })
            }
            _ => Err(self.err(
                e,
                format!("cannot multiply {} by {}", x.shape_name(), y.shape_name()),
                None,
            )),
        }
    }

    fn power(&self, e: &Expr, x: Lowered, y: Lowered, at_b: &Expr) -> LResult {
        if !x.shape.is_empty() || !y.shape.is_empty() {
            return Err(self.err(e, "`^` takes scalars", None));
        }
        let exponent = match &y.items[0] {
            flat::Expr::Const(p) => Some(*p),
            _ => None,
        };
        let dim = match (x.dim, exponent) {
            (Dim::Known(d), _) if d.is_dimensionless() => Dim::Known(d),
            (Dim::Known(d), Some(p)) if p.fract() == 0.0 && p.abs() <= 16.0 => {
                Dim::Known(d.powi(p as i8))
            }
            (Dim::Known(d), Some(p)) if (2.0 * p).fract() == 0.0 && p.abs() <= 8.0 => {
                match d.powi((2.0 * p) as i8).sqrt() {
                    Some(r) => Dim::Known(r),
                    None => {
                        return Err(self.err(
                            e,
                            format!("{} to the power {p} has no unit", d.describe()),
                            None,
                        ))
                    }
                }
            }
            (Dim::Known(d), _) => {
                return Err(self.err(
                    at_b,
                    format!("the exponent of {} must be a constant number", d.describe()),
                    None,
                ))
            }
            (other, _) => other,
        };
        if !y.dim.dimensionless() {
            return Err(self.err(
                at_b,
                format!(
                    "an exponent must be dimensionless, got {}",
                    y.dim.describe()
                ),
                None,
            ));
        }
        Ok(Lowered::scalar(
            binary(FBin::Pow, x.items[0].clone(), y.items[0].clone()),
            dim,
        ))
    }

    fn array(&mut self, e: &Expr, items: &[Expr]) -> LResult {
        let mut parts = Vec::new();
        for i in items {
            parts.push(self.expr(i)?);
        }
        let mut dim = Dim::Number;
        for p in &parts {
            dim = dim.agree(p.dim).ok_or_else(|| {
                self.err(e, "the elements of this array have different units", None)
            })?;
        }
        let inner = parts.first().map(|p| p.shape.clone()).unwrap_or_default();
        if inner.len() > 1 || parts.iter().any(|p| p.shape != inner) {
            return Err(self.err(e, "the elements of this array differ in size", None));
        }
        let mut shape = vec![parts.len()];
        shape.extend(inner);
        Ok(Lowered {
            shape,
            items: parts.into_iter().flat_map(|p| p.items).collect(),
            dim,
        })
    }

    fn call(&mut self, e: &Expr, name: &str, args: &[Expr]) -> LResult {
        let want = |n: usize| -> Result<(), Diagnostic> {
            if args.len() == n {
                Ok(())
            } else {
                Err(self.err(
                    e,
                    format!("`{name}` takes {n} argument(s), got {}", args.len()),
                    None,
                ))
            }
        };
        if let Some((_, n)) = OPERATORS.iter().find(|(o, _)| *o == name) {
            want(*n)?;
            return self.operator(name, args);
        }
        if let Some(f) = self.user_function(name) {
            let outs = self.inline(e, &f, args)?;
            return outs.into_iter().next().ok_or_else(|| {
                self.err(
                    e,
                    format!("`{name}` has no output to stand for a value"),
                    None,
                )
            });
        }
        if name == "size" {
            want(2)?;
            let a = self.expr(&args[0])?;
            let k = self.index_value(&args[1])?;
            let n = a.shape.get(k.wrapping_sub(1)).copied().ok_or_else(|| {
                self.err(e, format!("`size(…, {k})` of {}", a.shape_name()), None)
            })?;
            return Ok(Lowered::scalar(flat::Expr::Const(n as f64), Dim::Number));
        }
        if name == "sum" {
            want(1)?;
            let a = self.expr(&args[0])?;
            return Ok(Lowered::scalar(sum(a.items.into_iter()), a.dim));
        }
        if matches!(name, "reinit" | "assert" | "terminate") {
            return Err(self.err(
                e,
                format!("`{name}(…)` is an equation of its own, not a value"),
                None,
            ));
        }
        let Some((f, n)) = function(name) else {
            return Err(self.err(
                e,
                format!("function `{name}` is not supported in equations"),
                Some(
                    "define it as a `function`; the built-in ones are listed in docs/language.md"
                        .into(),
                ),
            ));
        };
        want(n)?;
        let mut lowered = Vec::new();
        for a in args {
            lowered.push(self.expr(a)?);
        }
        let dim = self.function_dim(e, name, &lowered)?;
        // Element by element over a vector argument.
        let shape = lowered
            .iter()
            .find(|l| !l.shape.is_empty())
            .map(|l| l.shape.clone())
            .unwrap_or_default();
        let len: usize = shape.iter().product();
        if lowered
            .iter()
            .any(|l| !l.shape.is_empty() && l.shape != shape)
        {
            return Err(self.err(e, format!("the arguments of `{name}` differ in size"), None));
        }
        let items = (0..len)
            .map(|k| {
                let a = lowered
                    .iter()
                    .map(|l| l.items[if l.items.len() == 1 { 0 } else { k }].clone())
                    .collect();
                flat::Expr::Call(f, a)
            })
            .collect();
        Ok(Lowered { shape, items, dim })
    }

    fn function_dim(&self, e: &Expr, name: &str, args: &[Lowered]) -> Result<Dim, Diagnostic> {
        let a = args[0].dim;
        let agree = || {
            a.agree(args[1].dim).ok_or_else(|| {
                self.err(
                    e,
                    format!(
                        "the arguments of `{name}` have different units: {} and {}",
                        a.describe(),
                        args[1].dim.describe()
                    ),
                    None,
                )
            })
        };
        Ok(match name {
            "abs" | "floor" | "ceil" | "integer" => a,
            "min" | "max" | "mod" | "rem" => agree()?,
            "div" | "atan2" => {
                agree()?;
                Dim::Number
            }
            "sign" => Dim::Number,
            "sqrt" => match a {
                Dim::Known(d) => match d.sqrt() {
                    Some(r) => Dim::Known(r),
                    None => {
                        return Err(self.err(
                            e,
                            format!("`sqrt` of {} has no unit", d.describe()),
                            None,
                        ))
                    }
                },
                other => other,
            },
            _ => {
                if !a.dimensionless() {
                    return Err(self.err(
                        e,
                        format!(
                            "`{name}` needs a dimensionless argument, got {}",
                            a.describe()
                        ),
                        None,
                    ));
                }
                Dim::Number
            }
        })
    }

    /// `der`, `pre`, `edge`, `change`, `initial`, `noEvent`, `smooth`, `sample`.
    fn operator(&mut self, name: &str, args: &[Expr]) -> LResult {
        let vars = |this: &mut Self| -> Result<(Vec<flat::VarId>, Lowered), Diagnostic> {
            let l = this.expr(&args[0])?;
            let ids = l
                .items
                .iter()
                .map(|x| match *x {
                    flat::Expr::Var(v) => Some(v),
                    _ => None,
                })
                .collect::<Option<Vec<_>>>()
                .ok_or_else(|| this.err(&args[0], format!("`{name}` takes a variable"), None))?;
            Ok((ids, l))
        };
        match name {
            "der" => {
                let (ids, l) = vars(self)?;
                let dim = l.dim.mul(Dim::Known(Dimension::TIME).inv());
                Ok(Lowered {
                    items: ids.into_iter().map(flat::Expr::Der).collect(),
                    dim,
                    ..l
                })
            }
            "pre" => {
                let (ids, l) = vars(self)?;
                Ok(Lowered {
                    items: ids.into_iter().map(flat::Expr::Pre).collect(),
                    ..l
                })
            }
            // edge(b) = b and not pre(b); change(v) = v <> pre(v).
            "edge" | "change" => {
                let (ids, l) = vars(self)?;
                let items = ids
                    .into_iter()
                    .map(|v| {
                        let (x, p) = (flat::Expr::Var(v), flat::Expr::Pre(v));
                        if name == "edge" {
                            binary(FBin::And, x, flat::Expr::Not(bx(p)))
                        } else {
                            binary(FBin::Ne, x, p)
                        }
                    })
                    .collect();
                Ok(Lowered {
                    items,
                    dim: Dim::Number,
                    ..l
                })
            }
            "initial" => Ok(Lowered::scalar(flat::Expr::Initial, Dim::Number)),
            "noEvent" => Ok(self.expr(&args[0])?.map(|x| flat::Expr::NoEvent(bx(x)))),
            "smooth" => {
                let p = self.index_value(&args[0]).or_else(|_| {
                    let v = eval(&args[0], self.scope, self.sm)?;
                    as_int(self.sm, args[0].span, &v, "the order of `smooth`")
                        .map(|k| k.max(0) as usize)
                })?;
                let p = u32::try_from(p).unwrap_or(u32::MAX);
                Ok(self.expr(&args[1])?.map(|x| flat::Expr::Smooth(p, bx(x))))
            }
            _ => {
                let start = self.scalar(&args[0], "the start of `sample`")?;
                let interval = self.scalar(&args[1], "the interval of `sample`")?;
                Ok(Lowered::scalar(
                    flat::Expr::Sample(bx(start), bx(interval)),
                    Dim::Number,
                ))
            }
        }
    }
}

/// `a + b + …` (0 for no terms), as a balanced tree: a sum of n terms nests log₂ n
/// deep, so that long vectors make no deep expressions.
pub(super) fn sum(terms: impl Iterator<Item = flat::Expr>) -> flat::Expr {
    balanced(terms.collect(), FBin::Add).unwrap_or(flat::Expr::Const(0.0))
}

/// `op` over `items` as a balanced tree; `None` for no items.
pub(super) fn balanced(mut items: Vec<flat::Expr>, op: FBin) -> Option<flat::Expr> {
    while items.len() > 1 {
        let mut next = Vec::with_capacity(items.len().div_ceil(2));
        let mut it = items.into_iter();
        while let Some(a) = it.next() {
            next.push(match it.next() {
                Some(b) => binary(op, a, b),
                None => a,
            });
        }
        items = next;
    }
    items.pop()
}

/// Whether `e` names anything (a parameter or unit constant): its value without a
/// unit is then of unspecified dimension rather than a plain number.
fn mentions_names(e: &Expr) -> bool {
    match &e.kind {
        ExprKind::Name(_) | ExprKind::Member(..) => true,
        ExprKind::Call(_, a) | ExprKind::Array(a) => a.iter().any(mentions_names),
        ExprKind::Tuple(t) => t.iter().flatten().any(mentions_names),
        ExprKind::Index(b, s) => mentions_names(b) || s.iter().any(mentions_names),
        ExprKind::Unary(_, a) => mentions_names(a),
        ExprKind::Binary(_, a, b) => mentions_names(a) || mentions_names(b),
        ExprKind::If(c, a, b) => mentions_names(c) || mentions_names(a) || mentions_names(b),
        ExprKind::Matrix(r) => r.iter().flatten().any(mentions_names),
        ExprKind::Range(a, s, b) => {
            mentions_names(a) || s.as_deref().is_some_and(mentions_names) || mentions_names(b)
        }
        ExprKind::Comprehension(b, _, r) => mentions_names(b) || mentions_names(r),
        ExprKind::Number(_) | ExprKind::Bool(_) | ExprKind::Str(_) => false,
    }
}
