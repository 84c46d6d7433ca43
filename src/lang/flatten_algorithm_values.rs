//! The values an algorithm computes: bounded in size (large ones get intermediate
//! variables), joined after branches, substituted for the variables they stand for,
//! and folded to numbers where they read no variable.

use std::collections::HashMap;

use spindle_equations::flat::{self, VarId, Variability};

use super::super::flatten::Lowerer;
use super::super::flatten_expr::Lowered;
use super::super::*;
use super::{Frame, MAX_NODES, SHARED_ABOVE};

impl Lowerer<'_> {
    /// `value` with each large element replaced by an intermediate variable (outside
    /// branches only: a branch's value may be undefined where the branch is not taken).
    pub(super) fn bounded(
        &mut self,
        mut value: Lowered,
        span: Span,
    ) -> Result<Lowered, Diagnostic> {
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
    pub(super) fn bound_frame(&mut self, span: Span) -> Result<(), Diagnostic> {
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
}

/// `then` where `cond` holds, `otherwise` elsewhere.
pub(super) fn join(cond: &flat::Expr, then: Frame, otherwise: Frame) -> Frame {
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
pub(in super::super) fn substitute(
    e: &flat::Expr,
    values: &HashMap<VarId, flat::Expr>,
) -> flat::Expr {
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
pub(super) fn fold(e: &flat::Expr, param: &dyn Fn(flat::ParamId) -> Option<f64>) -> Option<f64> {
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
