//! Evaluating parameter expressions to SI values with dimensions.
//!
//! A value's dimension is `None` for a plain number (no unit constant involved): it is
//! accepted for any parameter and taken as SI. `Some(d)` is checked against the unit a
//! block declares.

use spindle_components::{Dimension, ParamValue};

use super::ast::{BinOp, Expr, ExprKind, UnOp};
use super::diagnostics::Diagnostic;
use super::numfmt::{num, Num};
use super::source::{SourceMap, Span};
use super::suggest::did_you_mean;
use super::units;

mod functions;
use functions::call;

/// Largest array an expression may build (`1:n`, `zeros(n)`).
pub const MAX_ARRAY: usize = 100_000;

#[derive(Clone, Debug, PartialEq)]
pub enum Val {
    Num(f64),
    Bool(bool),
    Str(String),
    Vector(Vec<f64>),
    Matrix(Vec<Vec<f64>>),
}

#[derive(Clone, Debug, PartialEq)]
pub struct Value {
    pub v: Val,
    pub dim: Option<Dimension>,
}

impl Value {
    pub fn num(x: f64, dim: Option<Dimension>) -> Self {
        Value {
            v: Val::Num(x),
            dim,
        }
    }
    pub fn plain(v: Val) -> Self {
        Value { v, dim: None }
    }

    /// "a scalar", "a vector of 3 elements", …
    pub fn shape_name(&self) -> String {
        match &self.v {
            Val::Num(_) => "a number".into(),
            Val::Bool(_) => "a Boolean".into(),
            Val::Str(_) => "a string".into(),
            Val::Vector(v) => format!("a vector of {} elements", v.len()),
            Val::Matrix(m) => format!(
                "a {}×{} matrix",
                m.len(),
                m.first().map(|r| r.len()).unwrap_or(0)
            ),
        }
    }

    /// "length (m)" or "a plain number (no unit)".
    pub fn dim_name(&self) -> String {
        match self.dim {
            Some(d) => d.describe(),
            None => "a plain number (no unit)".into(),
        }
    }

    pub fn to_param(&self) -> Option<ParamValue> {
        Some(match &self.v {
            Val::Num(x) => ParamValue::Real(*x),
            Val::Bool(b) => ParamValue::Bool(*b),
            Val::Vector(v) => ParamValue::Vector(v.clone()),
            Val::Matrix(m) => ParamValue::Matrix(m.clone()),
            Val::Str(_) => return None,
        })
    }

    /// Human-readable value: `0.5`, `{1, 2}`, `true`.
    pub fn display(&self) -> String {
        display_param(&match self.to_param() {
            Some(p) => p,
            None => {
                return match &self.v {
                    Val::Str(s) => format!("\"{s}\""),
                    other => format!("{other:?}"),
                }
            }
        })
    }
}

/// A parameter value in full, as it could be written in a model: `0.5`, `{1, 2}`,
/// `{{1, 2}, {3, 4}}`, `true`; numbers in their shortest round-trip form.
pub fn display_param(p: &ParamValue) -> String {
    fn list(v: &[f64]) -> String {
        let items: Vec<String> = v.iter().map(|x| num(*x)).collect();
        format!("{{{}}}", items.join(", "))
    }
    match p {
        ParamValue::Real(x) => num(*x),
        ParamValue::Bool(b) => format!("{b}"),
        ParamValue::Vector(v) => list(v),
        ParamValue::Matrix(m) => {
            let rows: Vec<String> = m.iter().map(|r| list(r)).collect();
            format!("{{{}}}", rows.join(", "))
        }
    }
}

/// Vectors longer than this are shown elided by [`display_param_compact`].
const COMPACT_MAX: usize = 8;

/// A parameter value for listings: like [`display_param`] but short for large arrays:
/// equal elements as `fill(x, n)` (`fill(x, r, c)`), long vectors elided
/// (`{1, 2, 3, …, 19, 20} (20 elements)`), matrices as `[a, b; c, d]`, elided to their
/// first and last rows beyond eight.
pub fn display_param_compact(p: &ParamValue) -> String {
    fn uniform(v: &[f64]) -> Option<f64> {
        let first = *v.first()?;
        (v.len() > 1 && v.iter().all(|x| x.to_bits() == first.to_bits())).then_some(first)
    }
    fn items(v: &[f64]) -> String {
        if v.len() <= COMPACT_MAX {
            let all: Vec<String> = v.iter().map(|x| num(*x)).collect();
            return all.join(", ");
        }
        let head: Vec<String> = v[..3].iter().map(|x| num(*x)).collect();
        let tail: Vec<String> = v[v.len() - 2..].iter().map(|x| num(*x)).collect();
        format!("{}, …, {}", head.join(", "), tail.join(", "))
    }
    match p {
        ParamValue::Vector(v) => match uniform(v) {
            Some(x) => format!("fill({}, {})", num(x), v.len()),
            None if v.len() > COMPACT_MAX => format!("{{{}}} ({} elements)", items(v), v.len()),
            None => format!("{{{}}}", items(v)),
        },
        ParamValue::Matrix(m) => {
            let cols = m.first().map_or(0, Vec::len);
            let rectangular = m.iter().all(|r| r.len() == cols);
            let flat: Vec<f64> = m.iter().flatten().copied().collect();
            if let (true, Some(x)) = (rectangular, uniform(&flat)) {
                return format!("fill({}, {}, {})", num(x), m.len(), cols);
            }
            let rows: Vec<String> = if m.len() <= COMPACT_MAX {
                m.iter().map(|r| items(r)).collect()
            } else {
                let mut r: Vec<String> = m[..3].iter().map(|r| items(r)).collect();
                r.push("…".into());
                r.extend(m[m.len() - 2..].iter().map(|r| items(r)));
                r
            };
            let size = if rectangular && (m.len() > COMPACT_MAX || cols > COMPACT_MAX) {
                format!(" ({}×{cols})", m.len())
            } else {
                String::new()
            };
            format!("[{}]{size}", rows.join("; "))
        }
        other => display_param(other),
    }
}

/// Where names in expressions are looked up (parameters, loop variables). Unit
/// constants are the fallback.
pub trait Env {
    /// `Ok(None)` when the name is not known here.
    fn lookup(
        &mut self,
        name: &str,
        span: Span,
        sm: &SourceMap,
    ) -> Result<Option<Value>, Diagnostic>;
    /// Names known here, for suggestions.
    fn names(&self) -> Vec<String>;
}

/// An environment with no names (only unit constants).
pub struct NoEnv;

impl Env for NoEnv {
    fn lookup(&mut self, _: &str, _: Span, _: &SourceMap) -> Result<Option<Value>, Diagnostic> {
        Ok(None)
    }
    fn names(&self) -> Vec<String> {
        Vec::new()
    }
}

type EResult = Result<Value, Diagnostic>;

/// An environment with one more name: the iterator of an array constructor, a plain
/// number that hides a parameter or unit constant of the same name.
struct Bound<'a> {
    inner: &'a mut dyn Env,
    name: &'a str,
    value: f64,
}

impl Env for Bound<'_> {
    fn lookup(
        &mut self,
        name: &str,
        span: Span,
        sm: &SourceMap,
    ) -> Result<Option<Value>, Diagnostic> {
        if name == self.name {
            return Ok(Some(Value::num(self.value, None)));
        }
        self.inner.lookup(name, span, sm)
    }
    fn names(&self) -> Vec<String> {
        let mut n = self.inner.names();
        n.push(self.name.to_string());
        n
    }
}

fn err(sm: &SourceMap, span: Span, msg: impl Into<String>) -> Diagnostic {
    sm.diag(span, msg, None)
}

fn add_dims(
    sm: &SourceMap,
    span: Span,
    a: Option<Dimension>,
    b: Option<Dimension>,
    what: &str,
) -> Result<Option<Dimension>, Diagnostic> {
    match (a, b) {
        (None, x) | (x, None) => Ok(x),
        (Some(x), Some(y)) if x == y => Ok(Some(x)),
        (Some(x), Some(y)) => Err(err(
            sm,
            span,
            format!("cannot {what} {} and {}", x.describe(), y.describe()),
        )),
    }
}

fn mul_dims(a: Option<Dimension>, b: Option<Dimension>) -> Option<Dimension> {
    match (a, b) {
        (None, None) => None,
        (Some(x), None) | (None, Some(x)) => Some(x),
        (Some(x), Some(y)) => Some(x * y),
    }
}

fn div_dims(a: Option<Dimension>, b: Option<Dimension>) -> Option<Dimension> {
    match (a, b) {
        (None, None) => None,
        (Some(x), None) => Some(x),
        (None, Some(y)) => Some(y.powi(-1)),
        (Some(x), Some(y)) => Some(x / y),
    }
}

fn finite(sm: &SourceMap, span: Span, v: Value) -> EResult {
    let ok = match &v.v {
        Val::Num(x) => x.is_finite(),
        Val::Vector(xs) => xs.iter().all(|x| x.is_finite()),
        Val::Matrix(m) => m.iter().flatten().all(|x| x.is_finite()),
        _ => true,
    };
    if ok {
        Ok(v)
    } else {
        Err(err(sm, span, "the result is not a finite number"))
    }
}

/// Applies `f` element by element.
fn map(v: &Val, f: impl Fn(f64) -> f64) -> Option<Val> {
    Some(match v {
        Val::Num(x) => Val::Num(f(*x)),
        Val::Vector(xs) => Val::Vector(xs.iter().map(|x| f(*x)).collect()),
        Val::Matrix(m) => Val::Matrix(
            m.iter()
                .map(|r| r.iter().map(|x| f(*x)).collect())
                .collect(),
        ),
        _ => return None,
    })
}

/// Element-wise combination with scalar broadcasting; `None` on a shape mismatch.
fn zip(a: &Val, b: &Val, f: impl Fn(f64, f64) -> f64) -> Option<Val> {
    Some(match (a, b) {
        (Val::Num(x), Val::Num(y)) => Val::Num(f(*x, *y)),
        (Val::Num(x), other) => map(other, |y| f(*x, y))?,
        (other, Val::Num(y)) => map(other, |x| f(x, *y))?,
        (Val::Vector(xs), Val::Vector(ys)) if xs.len() == ys.len() => {
            Val::Vector(xs.iter().zip(ys).map(|(x, y)| f(*x, *y)).collect())
        }
        (Val::Matrix(a), Val::Matrix(b))
            if a.len() == b.len() && a.iter().zip(b).all(|(r, s)| r.len() == s.len()) =>
        {
            Val::Matrix(
                a.iter()
                    .zip(b)
                    .map(|(r, s)| r.iter().zip(s).map(|(x, y)| f(*x, *y)).collect())
                    .collect(),
            )
        }
        _ => return None,
    })
}

fn product(a: &Val, b: &Val) -> Option<Val> {
    match (a, b) {
        (Val::Vector(x), Val::Vector(y)) if x.len() == y.len() => {
            Some(Val::Num(x.iter().zip(y).map(|(a, b)| a * b).sum()))
        }
        (Val::Matrix(m), Val::Vector(v)) if m.iter().all(|r| r.len() == v.len()) => {
            Some(Val::Vector(
                m.iter()
                    .map(|r| r.iter().zip(v).map(|(a, b)| a * b).sum())
                    .collect(),
            ))
        }
        (Val::Vector(v), Val::Matrix(m)) if m.len() == v.len() => {
            let cols = m.first().map(|r| r.len()).unwrap_or(0);
            if m.iter().any(|r| r.len() != cols) {
                return None;
            }
            Some(Val::Vector(
                (0..cols)
                    .map(|j| (0..v.len()).map(|i| v[i] * m[i][j]).sum())
                    .collect(),
            ))
        }
        (Val::Matrix(a), Val::Matrix(b)) => {
            let n = b.len();
            let cols = b.first().map(|r| r.len()).unwrap_or(0);
            if a.iter().any(|r| r.len() != n) || b.iter().any(|r| r.len() != cols) {
                return None;
            }
            Some(Val::Matrix(
                a.iter()
                    .map(|r| {
                        (0..cols)
                            .map(|j| (0..n).map(|k| r[k] * b[k][j]).sum())
                            .collect()
                    })
                    .collect(),
            ))
        }
        _ => zip(a, b, |x, y| x * y),
    }
}

/// The integer value of `v` (plain or dimensionless, integral).
pub fn as_int(sm: &SourceMap, span: Span, v: &Value, what: &str) -> Result<i64, Diagnostic> {
    match (&v.v, v.dim) {
        (Val::Num(x), d) if d.is_none_or(|d| d.is_dimensionless()) => {
            if x.fract() == 0.0 && x.abs() < 1e15 {
                Ok(*x as i64)
            } else {
                Err(err(
                    sm,
                    span,
                    format!("{what} must be an integer, got {}", Num(*x)),
                ))
            }
        }
        (Val::Num(_), _) => Err(err(
            sm,
            span,
            format!("{what} must be a plain integer, got {}", v.dim_name()),
        )),
        _ => Err(err(
            sm,
            span,
            format!("{what} must be an integer, got {}", v.shape_name()),
        )),
    }
}

fn as_bool(sm: &SourceMap, span: Span, v: &Value) -> Result<bool, Diagnostic> {
    match v.v {
        Val::Bool(b) => Ok(b),
        _ => Err(err(
            sm,
            span,
            format!("expected a Boolean, got {}", v.shape_name()),
        )),
    }
}

/// Values of a range `a:b` or `a:step:b` (at most [`MAX_ARRAY`] of them).
pub fn range_values(
    sm: &SourceMap,
    span: Span,
    a: &Value,
    step: Option<&Value>,
    b: &Value,
) -> Result<Vec<f64>, Diagnostic> {
    let (Val::Num(a0), Val::Num(b0)) = (&a.v, &b.v) else {
        return Err(err(sm, span, "range bounds must be numbers"));
    };
    let st = match step {
        Some(Value { v: Val::Num(s), .. }) => *s,
        Some(_) => return Err(err(sm, span, "range step must be a number")),
        None => 1.0,
    };
    if st == 0.0 || !st.is_finite() {
        return Err(err(sm, span, "range step must not be zero"));
    }
    let n = ((b0 - a0) / st).floor();
    if n.is_nan() || n < 0.0 {
        return Ok(Vec::new());
    }
    if n >= MAX_ARRAY as f64 {
        return Err(err(
            sm,
            span,
            format!("range has more than {MAX_ARRAY} elements"),
        ));
    }
    Ok((0..=n as usize).map(|k| a0 + k as f64 * st).collect())
}

const FUNCTIONS: &[&str] = &[
    "sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sinh", "cosh", "tanh", "sqrt", "exp",
    "log", "log10", "abs", "sign", "min", "max", "floor", "ceil", "sum", "size", "zeros", "ones",
    "fill", "identity", "div", "mod", "rem", "integer",
];

/// Evaluates `e` in `env`.
pub fn eval(e: &Expr, env: &mut dyn Env, sm: &SourceMap) -> EResult {
    let span = e.span;
    let v = match &e.kind {
        ExprKind::Number(x) => Value::num(*x, None),
        ExprKind::Bool(b) => Value::plain(Val::Bool(*b)),
        ExprKind::Str(s) => Value::plain(Val::Str(s.clone())),
        ExprKind::Name(n) => {
            if let Some(v) = env.lookup(n, span, sm)? {
                v
            } else if let Some(u) = units::find(n) {
                Value::num(u.factor, u.dimension())
            } else {
                let names = env.names();
                let cands = names
                    .iter()
                    .map(String::as_str)
                    .chain(units::UNITS.iter().map(|u| u.name));
                return Err(sm.diag(span, format!("unknown name `{n}`"), did_you_mean(n, cands)));
            }
        }
        ExprKind::Unary(op, a) => {
            let v = eval(a, env, sm)?;
            match op {
                UnOp::Plus => v,
                UnOp::Neg => Value {
                    v: map(&v.v, |x| -x).ok_or_else(|| {
                        err(sm, span, format!("cannot negate {}", v.shape_name()))
                    })?,
                    dim: v.dim,
                },
                UnOp::Not => Value::plain(Val::Bool(!as_bool(sm, a.span, &v)?)),
            }
        }
        ExprKind::Binary(op, a, b) => {
            let x = eval(a, env, sm)?;
            let y = eval(b, env, sm)?;
            binary(sm, span, *op, x, y, b.span)?
        }
        ExprKind::If(c, a, b) => {
            let cv = eval(c, env, sm)?;
            if as_bool(sm, c.span, &cv)? {
                eval(a, env, sm)?
            } else {
                eval(b, env, sm)?
            }
        }
        ExprKind::Range(a, st, b) => {
            let av = eval(a, env, sm)?;
            let sv = match st {
                Some(s) => Some(eval(s, env, sm)?),
                None => None,
            };
            let bv = eval(b, env, sm)?;
            let vals = range_values(sm, span, &av, sv.as_ref(), &bv)?;
            Value {
                v: Val::Vector(vals),
                dim: add_dims(sm, span, av.dim, bv.dim, "make a range of")?,
            }
        }
        ExprKind::Tuple(_) => {
            return Err(err(
                sm,
                span,
                "a list of outputs `(a, b)` is only the left side of `= f(…)`",
            ))
        }
        ExprKind::Comprehension(body, var, range) => {
            let values = match eval(range, env, sm)? {
                Value {
                    v: Val::Vector(v), ..
                } => v,
                Value { v: Val::Num(x), .. } => vec![x],
                other => {
                    return Err(err(
                        sm,
                        range.span,
                        format!(
                            "an array constructor iterates over a range `1:n` or a vector, got {}",
                            other.shape_name()
                        ),
                    ))
                }
            };
            let mut vals = Vec::with_capacity(values.len());
            for x in values {
                let mut bound = Bound {
                    inner: &mut *env,
                    name: &var.name,
                    value: x,
                };
                vals.push((eval(body, &mut bound, sm)?, body.span));
            }
            if vals.is_empty() {
                return Ok(Value::plain(Val::Vector(Vec::new())));
            }
            array_of(sm, span, vals)?
        }
        ExprKind::Array(items) => {
            let vals = items
                .iter()
                .map(|i| eval(i, env, sm).map(|v| (v, i.span)))
                .collect::<Result<Vec<_>, _>>()?;
            array_of(sm, span, vals)?
        }
        ExprKind::Matrix(rows) => {
            let mut out = Vec::new();
            let mut dim = None;
            let mut width = None;
            for row in rows {
                let mut r = Vec::new();
                for item in row {
                    let v = eval(item, env, sm)?;
                    dim = add_dims(sm, item.span, dim, v.dim, "mix")?;
                    match v.v {
                        Val::Num(x) => r.push(x),
                        Val::Vector(xs) => r.extend(xs),
                        _ => {
                            return Err(err(
                                sm,
                                item.span,
                                format!("matrix elements must be numbers, got {}", v.shape_name()),
                            ))
                        }
                    }
                }
                if *width.get_or_insert(r.len()) != r.len() {
                    return Err(err(sm, span, "matrix rows have different lengths"));
                }
                out.push(r);
            }
            Value {
                v: Val::Matrix(out),
                dim,
            }
        }
        ExprKind::Index(base, subs) => {
            let b = eval(base, env, sm)?;
            let mut idx = Vec::new();
            for s in subs {
                let v = eval(s, env, sm)?;
                idx.push((as_int(sm, s.span, &v, "an index")?, s.span));
            }
            index(sm, span, b, &idx)?
        }
        ExprKind::Member(_, part) => {
            return Err(err(
                sm,
                part.span,
                "a port of a component is not a value here (only in equations)",
            ))
        }
        ExprKind::Call(f, args) => {
            let vals = args
                .iter()
                .map(|a| eval(a, env, sm))
                .collect::<Result<Vec<_>, _>>()?;
            call(sm, f.span, &f.name, vals, args)?
        }
    };
    finite(sm, span, v)
}

fn array_of(sm: &SourceMap, span: Span, vals: Vec<(Value, Span)>) -> EResult {
    let mut dim = None;
    for (v, s) in &vals {
        dim = add_dims(sm, *s, dim, v.dim, "mix")?;
    }
    if vals.iter().all(|(v, _)| matches!(v.v, Val::Num(_))) {
        return Ok(Value {
            v: Val::Vector(
                vals.iter()
                    .map(|(v, _)| if let Val::Num(x) = v.v { x } else { 0.0 })
                    .collect(),
            ),
            dim,
        });
    }
    if vals.iter().all(|(v, _)| matches!(v.v, Val::Vector(_))) {
        let rows: Vec<Vec<f64>> = vals
            .into_iter()
            .map(|(v, _)| {
                if let Val::Vector(x) = v.v {
                    x
                } else {
                    Vec::new()
                }
            })
            .collect();
        if rows.iter().any(|r| r.len() != rows[0].len()) {
            return Err(err(sm, span, "matrix rows have different lengths"));
        }
        return Ok(Value {
            v: Val::Matrix(rows),
            dim,
        });
    }
    Err(err(
        sm,
        span,
        "array elements must be all numbers (a vector) or all vectors of one length (a matrix)",
    ))
}

fn index(sm: &SourceMap, span: Span, b: Value, idx: &[(i64, Span)]) -> EResult {
    let pick = |len: usize, (i, s): (i64, Span)| -> Result<usize, Diagnostic> {
        if i >= 1 && (i as usize) <= len {
            Ok(i as usize - 1)
        } else {
            Err(err(
                sm,
                s,
                format!("index {i} is out of range 1..{len} (indices start at 1)"),
            ))
        }
    };
    let v = match (&b.v, idx) {
        (Val::Vector(xs), [i]) => Val::Num(xs[pick(xs.len(), *i)?]),
        (Val::Matrix(m), [i]) => Val::Vector(m[pick(m.len(), *i)?].clone()),
        (Val::Matrix(m), [i, j]) => {
            let r = &m[pick(m.len(), *i)?];
            Val::Num(r[pick(r.len(), *j)?])
        }
        _ => {
            return Err(err(
                sm,
                span,
                format!(
                    "cannot index {} with {} subscripts",
                    b.shape_name(),
                    idx.len()
                ),
            ))
        }
    };
    Ok(Value { v, dim: b.dim })
}

fn binary(sm: &SourceMap, span: Span, op: BinOp, x: Value, y: Value, rspan: Span) -> EResult {
    let shape_err = |what: &str| {
        err(
            sm,
            span,
            format!("cannot {what} {} and {}", x.shape_name(), y.shape_name()),
        )
    };
    Ok(match op {
        BinOp::Add | BinOp::Sub => {
            let dim = add_dims(
                sm,
                span,
                x.dim,
                y.dim,
                if op == BinOp::Add { "add" } else { "subtract" },
            )?;
            let v = if op == BinOp::Add {
                zip(&x.v, &y.v, |a, b| a + b)
            } else {
                zip(&x.v, &y.v, |a, b| a - b)
            };
            Value {
                v: v.ok_or_else(|| shape_err("add"))?,
                dim,
            }
        }
        BinOp::Mul => Value {
            v: product(&x.v, &y.v).ok_or_else(|| shape_err("multiply"))?,
            dim: mul_dims(x.dim, y.dim),
        },
        BinOp::Div => {
            let Val::Num(d) = y.v else {
                return Err(shape_err("divide"));
            };
            if d == 0.0 {
                return Err(err(sm, rspan, "division by zero"));
            }
            Value {
                v: map(&x.v, |a| a / d).ok_or_else(|| shape_err("divide"))?,
                dim: div_dims(x.dim, y.dim),
            }
        }
        BinOp::Pow => {
            let Val::Num(p) = y.v else {
                return Err(shape_err("raise"));
            };
            if y.dim.is_some_and(|d| !d.is_dimensionless()) {
                return Err(err(
                    sm,
                    rspan,
                    format!("an exponent must be dimensionless, got {}", y.dim_name()),
                ));
            }
            let dim = match x.dim {
                Some(d) if !d.is_dimensionless() => {
                    if p.fract() != 0.0 || p.abs() > 20.0 {
                        return Err(err(
                            sm,
                            rspan,
                            format!(
                                "a quantity with a unit ({}) can only be raised to a small integer power",
                                d.describe()
                            ),
                        ));
                    }
                    let pi = p as i8;
                    if d.0.iter().any(|e| (*e as i32 * pi as i32).abs() > 100) {
                        return Err(err(sm, span, "unit exponent too large"));
                    }
                    Some(d.powi(pi))
                }
                d => d,
            };
            let Val::Num(b) = x.v else {
                return Err(shape_err("raise"));
            };
            Value::num(b.powf(p), dim)
        }
        BinOp::Lt | BinOp::Le | BinOp::Gt | BinOp::Ge | BinOp::Eq | BinOp::Ne => {
            if let (Val::Bool(a), Val::Bool(b)) = (&x.v, &y.v) {
                return Ok(Value::plain(Val::Bool(match op {
                    BinOp::Eq => a == b,
                    BinOp::Ne => a != b,
                    _ => return Err(shape_err("compare")),
                })));
            }
            add_dims(sm, span, x.dim, y.dim, "compare")?;
            let (Val::Num(a), Val::Num(b)) = (&x.v, &y.v) else {
                return Err(shape_err("compare"));
            };
            Value::plain(Val::Bool(match op {
                BinOp::Lt => a < b,
                BinOp::Le => a <= b,
                BinOp::Gt => a > b,
                BinOp::Ge => a >= b,
                BinOp::Eq => a == b,
                _ => a != b,
            }))
        }
        BinOp::And | BinOp::Or => {
            let (a, b) = (as_bool(sm, span, &x)?, as_bool(sm, rspan, &y)?);
            Value::plain(Val::Bool(if op == BinOp::And { a && b } else { a || b }))
        }
    })
}

#[cfg(test)]
#[path = "eval_tests.rs"]
mod tests;
