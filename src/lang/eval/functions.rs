//! The built-in functions of parameter expressions (`sqrt`, `sin`, `fill`, `zeros`, …):
//! argument counts and kinds checked, dimensions carried through.

use super::*;

pub(super) fn call(
    sm: &SourceMap,
    fspan: Span,
    name: &str,
    args: Vec<Value>,
    arg_exprs: &[Expr],
) -> EResult {
    let nargs = |n: usize| -> Result<(), Diagnostic> {
        if args.len() == n {
            Ok(())
        } else {
            Err(err(
                sm,
                fspan,
                format!("`{name}` takes {n} argument(s), got {}", args.len()),
            ))
        }
    };
    let aspan = |i: usize| arg_exprs.get(i).map(|e| e.span).unwrap_or(fspan);
    let dimensionless = |i: usize| -> Result<(), Diagnostic> {
        match args[i].dim {
            Some(d) if !d.is_dimensionless() => Err(err(
                sm,
                aspan(i),
                format!(
                    "`{name}` needs a dimensionless argument, got {}",
                    d.describe()
                ),
            )),
            _ => Ok(()),
        }
    };
    let unary = |f: fn(f64) -> f64, keep_dim: bool| -> EResult {
        nargs(1)?;
        if !keep_dim {
            dimensionless(0)?;
        }
        let v = map(&args[0].v, f).ok_or_else(|| {
            err(
                sm,
                aspan(0),
                format!("`{name}` needs a number, got {}", args[0].shape_name()),
            )
        })?;
        Ok(Value {
            v,
            dim: if keep_dim { args[0].dim } else { None },
        })
    };
    let count = |i: usize| -> Result<usize, Diagnostic> {
        let n = as_int(sm, aspan(i), &args[i], "a size")?;
        if n < 0 || n as usize > MAX_ARRAY {
            return Err(err(
                sm,
                aspan(i),
                format!("size {n} is out of range 0..{MAX_ARRAY}"),
            ));
        }
        Ok(n as usize)
    };
    match name {
        "sin" => unary(f64::sin, false),
        "cos" => unary(f64::cos, false),
        "tan" => unary(f64::tan, false),
        "asin" => unary(f64::asin, false),
        "acos" => unary(f64::acos, false),
        "atan" => unary(f64::atan, false),
        "sinh" => unary(f64::sinh, false),
        "cosh" => unary(f64::cosh, false),
        "tanh" => unary(f64::tanh, false),
        "exp" => unary(f64::exp, false),
        "log" => unary(f64::ln, false),
        "log10" => unary(f64::log10, false),
        "abs" => unary(f64::abs, true),
        "floor" => unary(f64::floor, true),
        "integer" => {
            let mut v = unary(f64::floor, false)?;
            v.dim = None;
            Ok(v)
        }
        "div" | "mod" | "rem" => {
            nargs(2)?;
            let dim = add_dims(
                sm,
                fspan,
                args[0].dim,
                args[1].dim,
                &format!("take `{name}` of"),
            )?;
            let (Val::Num(x), Val::Num(y)) = (&args[0].v, &args[1].v) else {
                return Err(err(sm, fspan, format!("`{name}` needs two numbers")));
            };
            if *y == 0.0 {
                return Err(err(sm, aspan(1), format!("`{name}` by zero")));
            }
            // Modelica's definitions: div truncates towards zero, mod takes the sign of
            // the divisor, rem that of the dividend.
            Ok(match name {
                "div" => Value::num((x / y).trunc(), None),
                "mod" => Value::num(x - (x / y).floor() * y, dim),
                _ => Value::num(x - (x / y).trunc() * y, dim),
            })
        }
        "ceil" => unary(f64::ceil, true),
        "sign" => {
            let mut v = unary(
                |x| {
                    if x > 0.0 {
                        1.0
                    } else if x < 0.0 {
                        -1.0
                    } else {
                        0.0
                    }
                },
                true,
            )?;
            v.dim = None;
            Ok(v)
        }
        "sqrt" => {
            nargs(1)?;
            let dim = match args[0].dim {
                Some(d) => Some(d.sqrt().ok_or_else(|| {
                    err(
                        sm,
                        aspan(0),
                        format!("the square root of {} has no unit", d.describe()),
                    )
                })?),
                None => None,
            };
            let v = map(&args[0].v, f64::sqrt).ok_or_else(|| {
                err(
                    sm,
                    aspan(0),
                    format!("`sqrt` needs a number, got {}", args[0].shape_name()),
                )
            })?;
            Ok(Value { v, dim })
        }
        "atan2" => {
            nargs(2)?;
            add_dims(sm, fspan, args[0].dim, args[1].dim, "take atan2 of")?;
            match (&args[0].v, &args[1].v) {
                (Val::Num(y), Val::Num(x)) => Ok(Value::num(y.atan2(*x), None)),
                _ => Err(err(sm, fspan, "`atan2` needs two numbers")),
            }
        }
        "min" | "max" => {
            let is_min = name == "min";
            let pick = |a: f64, b: f64| if is_min { a.min(b) } else { a.max(b) };
            match args.as_slice() {
                [Value {
                    v: Val::Vector(xs),
                    dim,
                }] if !xs.is_empty() => Ok(Value::num(xs.iter().copied().fold(xs[0], pick), *dim)),
                [a, b] => {
                    let dim = add_dims(sm, fspan, a.dim, b.dim, &format!("take `{name}` of"))?;
                    match (&a.v, &b.v) {
                        (Val::Num(x), Val::Num(y)) => Ok(Value::num(pick(*x, *y), dim)),
                        _ => Err(err(
                            sm,
                            fspan,
                            format!("`{name}` needs two numbers or one vector"),
                        )),
                    }
                }
                _ => Err(err(
                    sm,
                    fspan,
                    format!("`{name}` needs two numbers or one vector"),
                )),
            }
        }
        "sum" => {
            nargs(1)?;
            match &args[0].v {
                Val::Vector(xs) => Ok(Value::num(xs.iter().sum(), args[0].dim)),
                Val::Matrix(m) => Ok(Value::num(m.iter().flatten().sum(), args[0].dim)),
                Val::Num(x) => Ok(Value::num(*x, args[0].dim)),
                _ => Err(err(sm, aspan(0), "`sum` needs an array")),
            }
        }
        "size" => {
            let n = match &args.first().map(|a| &a.v) {
                Some(Val::Vector(xs)) if args.len() == 1 => xs.len(),
                Some(Val::Vector(xs))
                    if args.len() == 2 && as_int(sm, aspan(1), &args[1], "a dimension")? == 1 =>
                {
                    xs.len()
                }
                Some(Val::Matrix(m)) if args.len() == 2 => {
                    match as_int(sm, aspan(1), &args[1], "a dimension")? {
                        1 => m.len(),
                        2 => m.first().map(|r| r.len()).unwrap_or(0),
                        _ => return Err(err(sm, aspan(1), "a matrix has dimensions 1 and 2")),
                    }
                }
                _ => return Err(err(sm, fspan, "`size(v)` or `size(A, i)` needs an array")),
            };
            Ok(Value::num(n as f64, None))
        }
        "zeros" | "ones" => {
            let fill = if name == "zeros" { 0.0 } else { 1.0 };
            match args.len() {
                1 => Ok(Value::plain(Val::Vector(vec![fill; count(0)?]))),
                2 => {
                    let (r, c) = (count(0)?, count(1)?);
                    if r.saturating_mul(c) > MAX_ARRAY {
                        return Err(err(sm, fspan, "matrix too large"));
                    }
                    Ok(Value::plain(Val::Matrix(vec![vec![fill; c]; r])))
                }
                _ => Err(err(sm, fspan, format!("`{name}` takes 1 or 2 sizes"))),
            }
        }
        "fill" => {
            nargs(2)?;
            let Val::Num(x) = args[0].v else {
                return Err(err(sm, aspan(0), "`fill` needs a number to repeat"));
            };
            Ok(Value {
                v: Val::Vector(vec![x; count(1)?]),
                dim: args[0].dim,
            })
        }
        "identity" => {
            nargs(1)?;
            let n = count(0)?;
            if n.saturating_mul(n) > MAX_ARRAY {
                return Err(err(sm, fspan, "matrix too large"));
            }
            Ok(Value::plain(Val::Matrix(
                (0..n)
                    .map(|i| (0..n).map(|j| f64::from(u8::from(i == j))).collect())
                    .collect(),
            )))
        }
        _ => Err(sm.diag(
            fspan,
            format!("unknown function `{name}`"),
            did_you_mean(name, FUNCTIONS.iter().copied()).or_else(|| {
                Some(
                    "user `function`s are computed in equations and algorithms, not in parameter values (yet)"
                        .into(),
                )
            }),
        )),
    }
}
