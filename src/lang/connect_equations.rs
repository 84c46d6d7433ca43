//! Names in the expanded model, equations unrolled, and the connection sets: each
//! connect statement joins connector members as nodes of a union-find; each set then
//! gives its equations (chapter 9.2 of the Modelica specification).

use super::*;

/// `a[i].b.c[j]` as its parts, each with its subscripts; `None` for other expressions.
fn parts(e: &Expr) -> Option<Vec<(String, Vec<Expr>)>> {
    match &e.kind {
        ExprKind::Name(n) => Some(n.split('.').map(|s| (s.to_string(), Vec::new())).collect()),
        ExprKind::Index(b, subs) => {
            let mut p = parts(b)?;
            let last = p.last_mut()?;
            if !last.1.is_empty() {
                return None;
            }
            last.1 = subs.clone();
            Some(p)
        }
        ExprKind::Member(b, f) => {
            let mut p = parts(b)?;
            p.push((f.name.clone(), Vec::new()));
            Some(p)
        }
        _ => None,
    }
}

impl Expander {
    /// `e` in the names of the expanded model: names declared at this level prefixed,
    /// loop variables replaced by their values, subscripts of component arrays
    /// evaluated into the name (`r[i].p.v` → `r[3].p.v`).
    pub(super) fn rename(
        &mut self,
        el: &Elaborator,
        lv: &Level,
        e: &Expr,
    ) -> Result<Expr, Diagnostic> {
        let span = e.span;
        let kind = match &e.kind {
            ExprKind::Name(n) => {
                if let Some((_, v)) = self.loops.iter().rev().find(|(l, _)| l == n) {
                    return Ok(num(*v, span));
                }
                if self.shadow.iter().any(|s| s == n) {
                    return Ok(e.clone());
                }
                return self.reference(el, lv, e);
            }
            ExprKind::Index(..) | ExprKind::Member(..) => return self.reference(el, lv, e),
            ExprKind::Number(_) | ExprKind::Bool(_) | ExprKind::Str(_) => return Ok(e.clone()),
            ExprKind::Call(f, args) => ExprKind::Call(f.clone(), self.rename_all(el, lv, args)?),
            ExprKind::Unary(op, a) => ExprKind::Unary(*op, Box::new(self.rename(el, lv, a)?)),
            ExprKind::Binary(op, a, b) => ExprKind::Binary(
                *op,
                Box::new(self.rename(el, lv, a)?),
                Box::new(self.rename(el, lv, b)?),
            ),
            ExprKind::Array(items) => ExprKind::Array(self.rename_all(el, lv, items)?),
            ExprKind::Tuple(items) => ExprKind::Tuple(
                items
                    .iter()
                    .map(|t| t.as_ref().map(|t| self.rename(el, lv, t)).transpose())
                    .collect::<Result<_, _>>()?,
            ),
            ExprKind::Matrix(rows) => ExprKind::Matrix(
                rows.iter()
                    .map(|r| self.rename_all(el, lv, r))
                    .collect::<Result<_, _>>()?,
            ),
            ExprKind::Range(a, s, b) => ExprKind::Range(
                Box::new(self.rename(el, lv, a)?),
                match s {
                    Some(s) => Some(Box::new(self.rename(el, lv, s)?)),
                    None => None,
                },
                Box::new(self.rename(el, lv, b)?),
            ),
            ExprKind::If(c, a, b) => ExprKind::If(
                Box::new(self.rename(el, lv, c)?),
                Box::new(self.rename(el, lv, a)?),
                Box::new(self.rename(el, lv, b)?),
            ),
            ExprKind::Comprehension(body, it, range) => {
                let range = self.rename(el, lv, range)?;
                self.shadow.push(it.name.clone());
                let body = self.rename(el, lv, body);
                self.shadow.pop();
                ExprKind::Comprehension(Box::new(body?), it.clone(), Box::new(range))
            }
        };
        Ok(Expr { kind, span })
    }

    /// A reference: a name declared at this level becomes the full name of the
    /// expanded model; other names (unit constants, `time`, `pi`) stay.
    fn reference(&mut self, el: &Elaborator, lv: &Level, e: &Expr) -> Result<Expr, Diagnostic> {
        let span = e.span;
        let Some(ps) = parts(e) else {
            return match &e.kind {
                ExprKind::Index(b, subs) => Ok(Expr {
                    kind: ExprKind::Index(
                        Box::new(self.rename(el, lv, b)?),
                        self.rename_all(el, lv, subs)?,
                    ),
                    span,
                }),
                ExprKind::Member(b, f) => Ok(Expr {
                    kind: ExprKind::Member(Box::new(self.rename(el, lv, b)?), f.clone()),
                    span,
                }),
                _ => Ok(e.clone()),
            };
        };
        let declared = lv.names.contains_key(&ps[0].0);
        if !declared && ps.iter().all(|(_, s)| s.is_empty()) {
            return Ok(e.clone());
        }
        let mut path = if declared {
            lv.prefix.clone()
        } else {
            String::new()
        };
        let last = ps.len() - 1;
        for (i, (n, subs)) in ps.iter().enumerate() {
            path.push_str(n);
            if i == last {
                let full = name(path, span);
                if subs.is_empty() {
                    return Ok(full);
                }
                return Ok(Expr {
                    kind: ExprKind::Index(Box::new(full), self.rename_all(el, lv, subs)?),
                    span,
                });
            }
            for s in subs {
                let r = self.rename(el, lv, s)?;
                let v = eval(&r, &mut self.scope, &el.sm)?;
                let k = as_int(&el.sm, s.span, &v, "an index")?;
                path.push_str(&format!("[{k}]"));
            }
            path.push('.');
        }
        Ok(name(path, span))
    }

    /// Appends the expansion of `eq` to `out`: for-loops unrolled, names renamed,
    /// connections recorded in the connection sets (or written as equations between
    /// signals).
    pub(super) fn equation(
        &mut self,
        el: &mut Elaborator,
        lv: &Level,
        eq: &Equation,
        out: &mut Vec<Equation>,
        initial: bool,
        depth: usize,
    ) {
        if depth > MAX_NESTING {
            self.fail(el, eq.span(), "equations nested too deeply", None);
            return;
        }
        let r = match eq {
            Equation::Connect { a, b, span } => {
                if initial || depth > 0 && self.in_branch {
                    self.fail(
                        el,
                        *span,
                        "a connection must be an unconditional equation",
                        None,
                    );
                    return;
                }
                self.connect(el, lv, a, b, *span, out);
                Ok(())
            }
            Equation::For {
                var, range, body, ..
            } => self.unroll(el, lv, var, range, body, out, initial, depth),
            Equation::Simple { lhs, rhs, span } => (|| {
                Ok(Equation::Simple {
                    lhs: self.rename(el, lv, lhs)?,
                    rhs: self.rename(el, lv, rhs)?,
                    span: *span,
                })
            })()
            .map(|e| out.push(e)),
            Equation::Call { name, args, span } => self.rename_all(el, lv, args).map(|args| {
                out.push(Equation::Call {
                    name: name.clone(),
                    args,
                    span: *span,
                })
            }),
            Equation::If {
                branches,
                otherwise,
                span,
            } => self
                .branches(el, lv, branches, initial, depth)
                .map(|branches| {
                    let otherwise = otherwise
                        .as_ref()
                        .map(|body| self.body(el, lv, body, initial, depth));
                    out.push(Equation::If {
                        branches,
                        otherwise,
                        span: *span,
                    })
                }),
            Equation::When { branches, span } => self
                .branches(el, lv, branches, initial, depth)
                .map(|branches| {
                    out.push(Equation::When {
                        branches,
                        span: *span,
                    })
                }),
        };
        if let Err(d) = r {
            self.report(el, d);
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn unroll(
        &mut self,
        el: &mut Elaborator,
        lv: &Level,
        var: &Ident,
        range: &Expr,
        body: &[Equation],
        out: &mut Vec<Equation>,
        initial: bool,
        depth: usize,
    ) -> Result<(), Diagnostic> {
        let range = self.rename(el, lv, range)?;
        let values = super::super::flatten::loop_values(&range, &mut self.scope, &el.sm)?;
        for v in values {
            self.loops.push((var.name.clone(), v));
            for eq in body {
                self.equation(el, lv, eq, out, initial, depth + 1);
            }
            self.loops.pop();
        }
        Ok(())
    }

    fn body(
        &mut self,
        el: &mut Elaborator,
        lv: &Level,
        body: &[Equation],
        initial: bool,
        depth: usize,
    ) -> Vec<Equation> {
        let saved = std::mem::replace(&mut self.in_branch, true);
        let mut out = Vec::new();
        for eq in body {
            self.equation(el, lv, eq, &mut out, initial, depth + 1);
        }
        self.in_branch = saved;
        out
    }

    #[allow(clippy::type_complexity)]
    fn branches(
        &mut self,
        el: &mut Elaborator,
        lv: &Level,
        branches: &[(Expr, Vec<Equation>)],
        initial: bool,
        depth: usize,
    ) -> Result<Vec<(Expr, Vec<Equation>)>, Diagnostic> {
        let mut out = Vec::new();
        for (c, body) in branches {
            let c = self.rename(el, lv, c)?;
            out.push((c, self.body(el, lv, body, initial, depth)));
        }
        Ok(out)
    }
}

impl Expander {
    /// An algorithm section in the names of the expanded model. Loops stay loops (their
    /// statements run in order), so loop variables are left as written.
    pub(super) fn statements(
        &mut self,
        el: &Elaborator,
        lv: &Level,
        body: &[Statement],
        depth: usize,
    ) -> Result<Vec<Statement>, Diagnostic> {
        body.iter()
            .map(|s| self.statement(el, lv, s, depth))
            .collect()
    }

    fn statement(
        &mut self,
        el: &Elaborator,
        lv: &Level,
        s: &Statement,
        depth: usize,
    ) -> Result<Statement, Diagnostic> {
        if depth > MAX_NESTING {
            return Err(el.sm.diag(s.span(), "statements nested too deeply", None));
        }
        let branches = |this: &mut Self, bs: &[(Expr, Vec<Statement>)]| {
            bs.iter()
                .map(|(c, b)| {
                    Ok((
                        this.rename(el, lv, c)?,
                        this.statements(el, lv, b, depth + 1)?,
                    ))
                })
                .collect::<Result<Vec<_>, Diagnostic>>()
        };
        Ok(match s {
            Statement::Assign {
                target,
                value,
                span,
            } => Statement::Assign {
                target: self.rename(el, lv, target)?,
                value: self.rename(el, lv, value)?,
                span: *span,
            },
            Statement::Tuple {
                targets,
                call,
                span,
            } => Statement::Tuple {
                targets: targets
                    .iter()
                    .map(|t| t.as_ref().map(|t| self.rename(el, lv, t)).transpose())
                    .collect::<Result<_, _>>()?,
                call: self.rename(el, lv, call)?,
                span: *span,
            },
            Statement::Call { name, args, span } => Statement::Call {
                name: name.clone(),
                args: self.rename_all(el, lv, args)?,
                span: *span,
            },
            Statement::If {
                branches: bs,
                otherwise,
                span,
            } => Statement::If {
                branches: branches(self, bs)?,
                otherwise: match otherwise {
                    Some(b) => Some(self.statements(el, lv, b, depth + 1)?),
                    None => None,
                },
                span: *span,
            },
            Statement::When { branches: bs, span } => Statement::When {
                branches: branches(self, bs)?,
                span: *span,
            },
            Statement::For {
                var,
                range,
                body,
                span,
            } => {
                let range = self.rename(el, lv, range)?;
                self.shadow.push(var.name.clone());
                let body = self.statements(el, lv, body, depth + 1);
                self.shadow.pop();
                Statement::For {
                    var: var.clone(),
                    range,
                    body: body?,
                    span: *span,
                }
            }
            Statement::While {
                condition,
                body,
                span,
            } => Statement::While {
                condition: self.rename(el, lv, condition)?,
                body: self.statements(el, lv, body, depth + 1)?,
                span: *span,
            },
            Statement::Break(_) | Statement::Return(_) => s.clone(),
        })
    }
}

#[path = "connect_sets.rs"]
mod sets;
