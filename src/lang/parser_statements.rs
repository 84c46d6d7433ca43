//! Algorithm sections and function bodies: assignments `v := e;`, `(a, b) := f(x);`,
//! `if`, `for`, `while` and `when` statements, `break`, `return`, and the calls written
//! as statements (`assert`, `terminate`, `reinit`), as Modelica 3.6 §11.2 writes them.

use super::*;

impl Parser<'_> {
    pub(super) fn statement(&mut self) -> PResult<Statement> {
        let start = self.span();
        if self.is_kw("if") {
            return self.if_statement(start);
        }
        if self.is_kw("for") {
            return self.for_statement(start);
        }
        if self.is_kw("while") {
            return self.while_statement(start);
        }
        if self.is_kw("when") {
            return self.when_statement(start);
        }
        for (kw, make) in [
            ("break", Statement::Break as fn(Span) -> Statement),
            ("return", Statement::Return),
        ] {
            if self.eat_kw(kw) {
                let end = self.opt_annotation_then_semi()?;
                return Ok(make(start.to(end)));
            }
        }
        if self.is_kw("end") || self.is_kw("else") || self.is_kw("elseif") || self.is_kw("elsewhen")
        {
            return Err(self.unexpected("a statement"));
        }
        if self.peek() == &Tok::LParen && self.is_output_list(&Tok::ColonAssign) {
            return self.tuple_assignment(start);
        }
        let target = self.expr()?;
        if self.eat(&Tok::ColonAssign) {
            let value = self.expr()?;
            let end = self.opt_annotation_then_semi()?;
            return Ok(Statement::Assign {
                target,
                value,
                span: start.to(end),
            });
        }
        if self.peek() == &Tok::Assign {
            return Err(self.sm.diag(
                self.span(),
                "an algorithm assigns with `:=`",
                Some(
                    "write `v := expression;`, or move the equation to an `equation` section"
                        .into(),
                ),
            ));
        }
        match target.kind {
            ExprKind::Call(name, args) => {
                let end = self.opt_annotation_then_semi()?;
                Ok(Statement::Call {
                    name,
                    args,
                    span: start.to(end),
                })
            }
            _ => Err(self.unexpected("`:=`")),
        }
    }

    /// Whether the parenthesis here opens `(a, b) :=` (or `(a, b) =` with `then` =
    /// `Tok::Assign`): a comma or an empty slot before the matching `)`, and `then`
    /// after it.
    pub(super) fn is_output_list(&self, then: &Tok) -> bool {
        let mut depth = 0usize;
        let mut comma = false;
        for k in 0.. {
            match self.peek_at(k) {
                Tok::LParen | Tok::LBracket | Tok::LBrace => depth += 1,
                Tok::RParen | Tok::RBracket | Tok::RBrace => {
                    depth = depth.saturating_sub(1);
                    if depth == 0 {
                        return (comma || k == 1) && self.peek_at(k + 1) == then;
                    }
                }
                Tok::Comma if depth == 1 => comma = true,
                Tok::Semi | Tok::Eof => return false,
                _ => {}
            }
        }
        false
    }

    fn tuple_assignment(&mut self, start: Span) -> PResult<Statement> {
        let targets = self.output_list()?;
        self.expect(&Tok::ColonAssign)?;
        let call = self.expr()?;
        if !matches!(call.kind, ExprKind::Call(..)) {
            return Err(self.sm.diag(
                call.span,
                "a list of outputs `(a, b) :=` takes a function call",
                None,
            ));
        }
        let end = self.opt_annotation_then_semi()?;
        Ok(Statement::Tuple {
            targets,
            call,
            span: start.to(end),
        })
    }

    /// `(a, , c)`: the places a function call's outputs go.
    pub(super) fn output_list(&mut self) -> PResult<Vec<Option<Expr>>> {
        self.expect(&Tok::LParen)?;
        let mut targets = Vec::new();
        loop {
            if matches!(self.peek(), Tok::Comma | Tok::RParen) {
                targets.push(None);
            } else {
                targets.push(Some(self.expr()?));
            }
            if !self.eat(&Tok::Comma) {
                break;
            }
        }
        self.expect(&Tok::RParen)?;
        Ok(targets)
    }

    /// The statements up to one of the keywords in `until` (not consumed).
    pub(super) fn statements_until(&mut self, until: &[&str]) -> PResult<Vec<Statement>> {
        let mut body = Vec::new();
        while !until.iter().any(|k| self.is_kw(k)) {
            if self.peek() == &Tok::Eof {
                return Err(self.unexpected(&format!("`{}`", until[until.len() - 1])));
            }
            body.push(self.statement()?);
        }
        Ok(body)
    }

    /// `end <kw>;` closing a compound statement.
    fn end_of(&mut self, kw: &str) -> PResult<Span> {
        self.expect_kw("end")?;
        self.expect_kw(kw)?;
        let end = self.expect(&Tok::Semi)?;
        self.leave();
        Ok(end)
    }

    fn if_statement(&mut self, start: Span) -> PResult<Statement> {
        self.enter()?;
        self.bump();
        let mut branches = Vec::new();
        let mut otherwise = None;
        loop {
            let cond = self.expr()?;
            self.expect_kw("then")?;
            branches.push((cond, self.statements_until(&["elseif", "else", "end"])?));
            if self.eat_kw("elseif") {
                continue;
            }
            if self.eat_kw("else") {
                otherwise = Some(self.statements_until(&["end"])?);
            }
            break;
        }
        let end = self.end_of("if")?;
        Ok(Statement::If {
            branches,
            otherwise,
            span: start.to(end),
        })
    }

    fn for_statement(&mut self, start: Span) -> PResult<Statement> {
        self.enter()?;
        self.bump();
        let var = self.ident("a loop variable")?;
        self.expect_kw("in")?;
        let range = self.expr()?;
        self.expect_kw("loop")?;
        let body = self.statements_until(&["end"])?;
        let end = self.end_of("for")?;
        Ok(Statement::For {
            var,
            range,
            body,
            span: start.to(end),
        })
    }

    fn while_statement(&mut self, start: Span) -> PResult<Statement> {
        self.enter()?;
        self.bump();
        let condition = self.expr()?;
        self.expect_kw("loop")?;
        let body = self.statements_until(&["end"])?;
        let end = self.end_of("while")?;
        Ok(Statement::While {
            condition,
            body,
            span: start.to(end),
        })
    }

    fn when_statement(&mut self, start: Span) -> PResult<Statement> {
        self.enter()?;
        self.bump();
        let mut branches = Vec::new();
        loop {
            let cond = self.expr()?;
            self.expect_kw("then")?;
            branches.push((cond, self.statements_until(&["elsewhen", "end"])?));
            if !self.eat_kw("elsewhen") {
                break;
            }
        }
        let end = self.end_of("when")?;
        Ok(Statement::When {
            branches,
            span: start.to(end),
        })
    }
}
