//! Equation sections: `connect`, `for`, `lhs = rhs`, `if`- and `when`-equations, and the
//! calls written as equations (`reinit`, `assert`, `terminate`).

use super::*;

impl Parser<'_> {
    pub(super) fn equation(&mut self) -> PResult<Equation> {
        let start = self.span();
        if self.eat_kw("connect") {
            self.expect(&Tok::LParen)?;
            let a = self.comp_ref()?;
            self.expect(&Tok::Comma)?;
            let b = self.comp_ref()?;
            self.expect(&Tok::RParen)?;
            let end = self.opt_annotation_then_semi()?;
            return Ok(Equation::Connect {
                a,
                b,
                span: start.to(end),
            });
        }
        if self.eat_kw("for") {
            self.enter()?;
            let var = self.ident("a loop variable")?;
            self.expect_kw("in")?;
            let range = self.expr()?;
            self.expect_kw("loop")?;
            let mut body = Vec::new();
            while !self.is_kw("end") {
                if self.peek() == &Tok::Eof {
                    return Err(self.unexpected("`end for;`"));
                }
                body.push(self.equation()?);
            }
            self.expect_kw("end")?;
            self.expect_kw("for")?;
            let end = self.expect(&Tok::Semi)?;
            self.leave();
            return Ok(Equation::For {
                var,
                range,
                body,
                span: start.to(end),
            });
        }
        if self.is_kw("if") {
            return self.if_equation(start);
        }
        if self.is_kw("when") {
            return self.when_equation(start);
        }
        if self.is_kw("end") || self.is_kw("else") || self.is_kw("elseif") || self.is_kw("elsewhen")
        {
            return Err(self.unexpected("an equation"));
        }
        let lhs = if self.peek() == &Tok::LParen && self.is_output_list(&Tok::Assign) {
            let targets = self.output_list()?;
            Expr {
                kind: ExprKind::Tuple(targets),
                span: start.to(self.prev_span()),
            }
        } else {
            self.expr()?
        };
        if self.eat(&Tok::Assign) {
            let rhs = self.expr()?;
            let end = self.opt_annotation_then_semi()?;
            return Ok(Equation::Simple {
                lhs,
                rhs,
                span: start.to(end),
            });
        }
        match lhs.kind {
            ExprKind::Call(name, args) => {
                let end = self.opt_annotation_then_semi()?;
                Ok(Equation::Call {
                    name,
                    args,
                    span: start.to(end),
                })
            }
            _ => Err(self.unexpected("`=`")),
        }
    }

    /// The equations up to one of the keywords in `until` (not consumed).
    fn equations_until(&mut self, until: &[&str]) -> PResult<Vec<Equation>> {
        let mut body = Vec::new();
        while !until.iter().any(|k| self.is_kw(k)) {
            if self.peek() == &Tok::Eof {
                return Err(self.unexpected(&format!("`{}`", until[until.len() - 1])));
            }
            body.push(self.equation()?);
        }
        Ok(body)
    }

    fn if_equation(&mut self, start: Span) -> PResult<Equation> {
        self.enter()?;
        self.bump();
        let mut branches = Vec::new();
        let mut otherwise = None;
        loop {
            let cond = self.expr()?;
            self.expect_kw("then")?;
            let body = self.equations_until(&["elseif", "else", "end"])?;
            branches.push((cond, body));
            if self.eat_kw("elseif") {
                continue;
            }
            if self.eat_kw("else") {
                otherwise = Some(self.equations_until(&["end"])?);
            }
            break;
        }
        self.expect_kw("end")?;
        self.expect_kw("if")?;
        let end = self.expect(&Tok::Semi)?;
        self.leave();
        Ok(Equation::If {
            branches,
            otherwise,
            span: start.to(end),
        })
    }

    fn when_equation(&mut self, start: Span) -> PResult<Equation> {
        self.enter()?;
        self.bump();
        let mut branches = Vec::new();
        loop {
            let cond = self.expr()?;
            self.expect_kw("then")?;
            let body = self.equations_until(&["elsewhen", "end"])?;
            branches.push((cond, body));
            if !self.eat_kw("elsewhen") {
                break;
            }
        }
        self.expect_kw("end")?;
        self.expect_kw("when")?;
        let end = self.expect(&Tok::Semi)?;
        self.leave();
        Ok(Equation::When {
            branches,
            span: start.to(end),
        })
    }
}
