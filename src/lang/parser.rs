//! Recursive-descent parser: tokens → [`FileAst`]. Stops at the first syntax error
//! (with its position); nesting is limited so that no input can exhaust the stack.

use super::ast::*;
use super::diagnostics::Diagnostic;
use super::lexer::{lex, Tok, Token};
use super::source::{FileId, SourceMap, Span};

#[path = "parser_equations.rs"]
mod equations;
#[path = "parser_statements.rs"]
mod statements;

/// Deepest nesting of expressions / for-loops accepted.
pub const MAX_DEPTH: usize = 32;

const KEYWORDS: &[&str] = &[
    "model",
    "block",
    "end",
    "parameter",
    "constant",
    "input",
    "output",
    "equation",
    "connect",
    "for",
    "in",
    "loop",
    "if",
    "then",
    "else",
    "elseif",
    "and",
    "or",
    "not",
    "true",
    "false",
    "annotation",
    "within",
    "import",
    "each",
    "final",
    "public",
    "protected",
    "when",
    "elsewhen",
    "discrete",
    "initial",
    "algorithm",
    "while",
    "break",
    "return",
    "extends",
    "flow",
];

/// Class kinds and sections of Modelica that the language does not support, with what to
/// write instead.
const UNSUPPORTED_CLASSES: &[&str] = &["record", "type", "class", "operator"];

/// The left-associative levels of binary operators, loosest first.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Level {
    Or,
    And,
    Sum,
    Product,
}

pub fn is_keyword(s: &str) -> bool {
    KEYWORDS.contains(&s)
}

type PResult<T> = Result<T, Diagnostic>;

/// Parses file `file` of the source map.
pub fn parse_file(sm: &SourceMap, file: FileId) -> PResult<FileAst> {
    let toks = lex(sm, file)?;
    let mut p = Parser {
        sm,
        toks,
        pos: 0,
        depth: 0,
        in_function: false,
    };
    p.file()
}

/// Parses one expression filling the whole of file `file` (used for `-p name=expr`).
pub fn parse_expr_file(sm: &SourceMap, file: FileId) -> PResult<Expr> {
    let toks = lex(sm, file)?;
    let mut p = Parser {
        sm,
        toks,
        pos: 0,
        depth: 0,
        in_function: false,
    };
    let e = p.expr()?;
    if p.peek() != &Tok::Eof {
        return Err(p.unexpected("end of the expression"));
    }
    Ok(e)
}

/// The part of a class being read.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Section {
    Declarations,
    Equation,
    InitialEquation,
    Algorithm,
    InitialAlgorithm,
}

/// Appends `s` to the algorithm section being read (the last one).
fn push_statement(sections: &mut [Vec<Statement>], s: Statement) {
    if let Some(last) = sections.last_mut() {
        last.push(s);
    }
}

struct Parser<'a> {
    sm: &'a SourceMap,
    toks: Vec<Token>,
    pos: usize,
    depth: usize,
    /// Inside a `function`: inputs and outputs are variables with optional defaults,
    /// and a subscript may be `:`.
    in_function: bool,
}

impl Parser<'_> {
    fn peek(&self) -> &Tok {
        &self.toks[self.pos.min(self.toks.len() - 1)].tok
    }
    fn peek_at(&self, k: usize) -> &Tok {
        &self.toks[(self.pos + k).min(self.toks.len() - 1)].tok
    }
    fn span(&self) -> Span {
        self.toks[self.pos.min(self.toks.len() - 1)].span
    }
    fn prev_span(&self) -> Span {
        self.toks[self.pos.saturating_sub(1).min(self.toks.len() - 1)].span
    }
    fn bump(&mut self) -> Token {
        let t = self.toks[self.pos.min(self.toks.len() - 1)].clone();
        if self.pos < self.toks.len() - 1 {
            self.pos += 1;
        }
        t
    }
    fn is_kw(&self, kw: &str) -> bool {
        matches!(self.peek(), Tok::Ident(s) if s == kw)
    }
    fn eat_kw(&mut self, kw: &str) -> bool {
        if self.is_kw(kw) {
            self.bump();
            true
        } else {
            false
        }
    }
    fn eat(&mut self, t: &Tok) -> bool {
        if self.peek() == t {
            self.bump();
            true
        } else {
            false
        }
    }
    fn unexpected(&self, wanted: &str) -> Diagnostic {
        self.sm.diag(
            self.span(),
            format!("expected {wanted}, found {}", self.peek().describe()),
            None,
        )
    }
    fn expect(&mut self, t: &Tok) -> PResult<Span> {
        if self.peek() == t {
            Ok(self.bump().span)
        } else {
            let wanted = format!("`{}`", t.symbol());
            // A missing `;` is best reported right after the previous token.
            if *t == Tok::Semi && self.pos > 0 {
                let prev = self.prev_span();
                let mut at = prev;
                at.column = prev.column + (prev.end - prev.start).max(1);
                let same_line = self.span().line == prev.line;
                if !same_line {
                    return Err(self.sm.diag(
                        at,
                        format!("expected `;`, found {}", self.peek().describe()),
                        Some("add `;` at the end of this line".into()),
                    ));
                }
            }
            Err(self.unexpected(&wanted))
        }
    }
    fn expect_kw(&mut self, kw: &str) -> PResult<Span> {
        if self.is_kw(kw) {
            Ok(self.bump().span)
        } else {
            Err(self.unexpected(&format!("`{kw}`")))
        }
    }
    fn ident(&mut self, what: &str) -> PResult<Ident> {
        match self.peek().clone() {
            Tok::Ident(s) if !is_keyword(&s) => {
                let span = self.bump().span;
                Ok(Ident { name: s, span })
            }
            _ => Err(self.unexpected(what)),
        }
    }
    fn enter(&mut self) -> PResult<()> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return Err(self.sm.diag(
                self.span(),
                format!("nested too deeply (more than {MAX_DEPTH} levels)"),
                None,
            ));
        }
        Ok(())
    }
    fn leave(&mut self) {
        self.depth -= 1;
    }

    fn file(&mut self) -> PResult<FileAst> {
        let mut models = Vec::new();
        let mut within = String::new();
        let mut imports = Vec::new();
        loop {
            if self.eat_kw("within") {
                if self.peek() != &Tok::Semi {
                    within = self.dotted_name("a package name")?.name;
                }
                self.expect(&Tok::Semi)?;
                continue;
            }
            if self.is_kw("import") {
                imports.push(self.import()?);
                continue;
            }
            if self.peek() == &Tok::Eof {
                break;
            }
            if self.class_start().is_some() {
                models.push(self.model()?);
            } else if let Some(kind) = self.unsupported_class() {
                return Err(self.sm.diag(
                    self.span(),
                    format!("`{kind}` definitions are not supported"),
                    Some(
                        "a file holds `model`, `block`, `connector` and `package` definitions"
                            .into(),
                    ),
                ));
            } else {
                return Err(self.unexpected("`model`"));
            }
        }
        if models.is_empty() {
            return Err(self.sm.diag(
                self.span(),
                "no model in this file",
                Some("a model file starts with `model Name \"description\"`".into()),
            ));
        }
        // Imports at the top of a file hold for each of its classes.
        for m in &mut models {
            m.imports.splice(0..0, imports.iter().cloned());
        }
        Ok(FileAst { within, models })
    }

    fn unsupported_class(&self) -> Option<&'static str> {
        UNSUPPORTED_CLASSES.iter().copied().find(|k| self.is_kw(k))
    }

    /// The kind of class definition starting here (after an optional `partial`).
    fn class_start(&self) -> Option<ClassKind> {
        let prefix = |t: &Tok| matches!(t, Tok::Ident(s) if matches!(s.as_str(), "partial" | "encapsulated" | "pure" | "impure"));
        let mut k = 0;
        while prefix(self.peek_at(k)) {
            k += 1;
        }
        match self.peek_at(k) {
            Tok::Ident(s) if s == "model" => Some(ClassKind::Model),
            Tok::Ident(s) if s == "block" => Some(ClassKind::Block),
            Tok::Ident(s) if s == "connector" => Some(ClassKind::Connector),
            Tok::Ident(s) if s == "package" => Some(ClassKind::Package),
            Tok::Ident(s) if s == "function" => Some(ClassKind::Function),
            _ => None,
        }
    }

    /// `A.B.C` as one identifier spanning the whole name.
    fn dotted_name(&mut self, what: &str) -> PResult<Ident> {
        let mut id = self.ident(what)?;
        while self.peek() == &Tok::Dot && matches!(self.peek_at(1), Tok::Ident(_)) {
            self.bump();
            let part = self.ident(what)?;
            id.name.push('.');
            id.name.push_str(&part.name);
            id.span = id.span.to(part.span);
        }
        Ok(id)
    }

    /// `import A.B.C;`, `import D = A.B.C;`, `import A.B.*;`
    fn import(&mut self) -> PResult<Import> {
        let start = self.bump().span;
        let first = self.dotted_name("a class name")?;
        let (alias, path) = if self.eat(&Tok::Assign) {
            (first.name, self.dotted_name("a class name")?.name)
        } else if self.peek() == &Tok::Dot {
            self.bump();
            self.expect(&Tok::Star)?;
            (String::new(), first.name)
        } else {
            let short = first.name.rsplit('.').next().unwrap_or("").to_string();
            (short, first.name)
        };
        let end = self.expect(&Tok::Semi)?;
        Ok(Import {
            alias,
            path,
            span: start.to(end),
        })
    }

    fn description(&mut self) -> PResult<String> {
        let mut s = String::new();
        if let Tok::Str(t) = self.peek().clone() {
            self.bump();
            s.push_str(&t);
            while self.peek() == &Tok::Plus {
                self.bump();
                match self.peek().clone() {
                    Tok::Str(t) => {
                        self.bump();
                        s.push_str(&t);
                    }
                    _ => return Err(self.unexpected("a string")),
                }
            }
        }
        Ok(s)
    }

    fn model(&mut self) -> PResult<ModelDef> {
        let start = self.span();
        let mut partial = false;
        while let Some(p) = ["partial", "encapsulated", "pure", "impure"]
            .into_iter()
            .find(|k| self.is_kw(k))
        {
            partial |= p == "partial";
            self.bump();
        }
        let kind = self.class_start().unwrap_or(ClassKind::Model);
        self.bump(); // model | block | connector | package | function
        let outer_function = std::mem::replace(&mut self.in_function, kind == ClassKind::Function);
        let def = self.class_body(start, partial, kind);
        self.in_function = outer_function;
        def
    }

    /// A class after its keyword: name, description, sections, `end Name;`.
    fn class_body(&mut self, start: Span, partial: bool, kind: ClassKind) -> PResult<ModelDef> {
        let name = self.ident("a model name")?;
        let description = self.description()?;
        let mut classes = Vec::new();
        let mut extends = Vec::new();
        let mut imports = Vec::new();
        let mut elements = Vec::new();
        let mut equations = Vec::new();
        let mut initial_equations = Vec::new();
        let mut algorithms: Vec<Vec<Statement>> = Vec::new();
        let mut initial_algorithms: Vec<Vec<Statement>> = Vec::new();
        let mut experiment = Vec::new();
        let mut section = Section::Declarations;
        loop {
            if self.peek() == &Tok::Eof {
                return Err(self.sm.diag(
                    self.span(),
                    format!("missing `end {};`", name.name),
                    Some(format!(
                        "model `{}` starts here: line {}",
                        name.name, start.line
                    )),
                ));
            }
            if self.is_kw("end") && !matches!(self.peek_at(1), Tok::Ident(s) if s == "for") {
                break;
            }
            if let Some(next) = self.section_start() {
                match next {
                    Section::Algorithm => algorithms.push(Vec::new()),
                    Section::InitialAlgorithm => initial_algorithms.push(Vec::new()),
                    _ => {}
                }
                section = next;
                continue;
            }
            if self.is_kw("external") {
                return Err(self.sm.diag(
                    self.span(),
                    "external functions are not supported",
                    Some("write the function's body as an `algorithm` section".into()),
                ));
            }
            self.refuse_unsupported_section()?;
            if self.is_kw("import") {
                imports.push(self.import()?);
                continue;
            }
            let declaring = section == Section::Declarations;
            if declaring && self.class_start().is_some() {
                self.enter()?;
                let class = self.model();
                self.leave();
                classes.push(class?);
                continue;
            }
            if declaring && self.is_kw("extends") {
                extends.push(self.extends()?);
                continue;
            }
            if self.is_kw("annotation") {
                let mut exp = self.annotation()?;
                if !exp.is_empty() {
                    experiment.append(&mut exp);
                }
                self.expect(&Tok::Semi)?;
                continue;
            }
            match section {
                Section::Equation => equations.push(self.equation()?),
                Section::InitialEquation => initial_equations.push(self.equation()?),
                Section::Algorithm => push_statement(&mut algorithms, self.statement()?),
                Section::InitialAlgorithm => {
                    push_statement(&mut initial_algorithms, self.statement()?)
                }
                Section::Declarations => elements.push(self.element()?),
            }
        }
        self.expect_kw("end")?;
        let end_name = self.ident("the model name after `end`")?;
        if end_name.name != name.name {
            return Err(self.sm.diag(
                end_name.span,
                format!(
                    "`end {}` does not match `model {}`",
                    end_name.name, name.name
                ),
                Some(format!("write `end {};`", name.name)),
            ));
        }
        let end = self.expect(&Tok::Semi)?;
        Ok(ModelDef {
            name,
            description,
            elements,
            equations,
            initial_equations,
            algorithms,
            initial_algorithms,
            experiment,
            kind,
            partial,
            extends,
            imports,
            classes,
            span: start.to(end),
        })
    }

    /// `extends Base(mods) [annotation];`
    fn extends(&mut self) -> PResult<Extends> {
        let start = self.bump().span;
        let name = self.dotted_name("a class name")?;
        let mods = self.modifiers()?;
        let end = self.opt_annotation_then_semi()?;
        Ok(Extends {
            name,
            mods,
            span: start.to(end),
        })
    }

    /// A located error for the class kinds a model may not contain here.
    fn refuse_unsupported_section(&self) -> PResult<()> {
        match self.unsupported_class() {
            Some(kind) => Err(self.sm.diag(
                self.span(),
                format!("`{kind}` definitions are not supported"),
                Some("define models, blocks, connectors, packages and functions".into()),
            )),
            None => Ok(()),
        }
    }

    /// The section keyword here (consumed), if any.
    fn section_start(&mut self) -> Option<Section> {
        let initial = self.is_kw("initial");
        let at = |p: &Self, k: usize, kw: &str| matches!(p.peek_at(k), Tok::Ident(s) if s == kw);
        let (next, len) = if at(self, 0, "equation") {
            (Section::Equation, 1)
        } else if at(self, 0, "algorithm") {
            (Section::Algorithm, 1)
        } else if initial && at(self, 1, "equation") {
            (Section::InitialEquation, 2)
        } else if initial && at(self, 1, "algorithm") {
            (Section::InitialAlgorithm, 2)
        } else if at(self, 0, "public") || at(self, 0, "protected") {
            (Section::Declarations, 1)
        } else {
            return None;
        };
        for _ in 0..len {
            self.bump();
        }
        Some(next)
    }

    /// `annotation(...)`: returns the arguments of `experiment(...)` if present; every
    /// other annotation is skipped (balanced parentheses).
    fn annotation(&mut self) -> PResult<Vec<Modifier>> {
        self.expect_kw("annotation")?;
        self.expect(&Tok::LParen)?;
        let mut exp = Vec::new();
        loop {
            if self.eat(&Tok::RParen) {
                break;
            }
            if self.is_kw("experiment") && self.peek_at(1) == &Tok::LParen {
                self.bump();
                self.bump();
                if !self.eat(&Tok::RParen) {
                    loop {
                        exp.push(self.modifier()?);
                        if self.eat(&Tok::Comma) {
                            continue;
                        }
                        self.expect(&Tok::RParen)?;
                        break;
                    }
                }
            } else {
                self.skip_annotation_item()?;
            }
            if !self.eat(&Tok::Comma) {
                self.expect(&Tok::RParen)?;
                break;
            }
        }
        Ok(exp)
    }

    /// Skips tokens up to the next `,` or `)` at nesting level 0.
    fn skip_annotation_item(&mut self) -> PResult<()> {
        let mut level = 0usize;
        loop {
            match self.peek() {
                Tok::Eof => return Err(self.unexpected("`)` closing the annotation")),
                Tok::LParen | Tok::LBrace | Tok::LBracket => level += 1,
                Tok::RParen | Tok::RBrace | Tok::RBracket => {
                    if level == 0 {
                        return Ok(());
                    }
                    level -= 1;
                }
                Tok::Comma if level == 0 => return Ok(()),
                _ => {}
            }
            self.bump();
        }
    }

    fn opt_annotation_then_semi(&mut self) -> PResult<Span> {
        if self.is_kw("annotation") {
            self.annotation()?;
        }
        self.expect(&Tok::Semi)
    }

    fn subscripts(&mut self) -> PResult<Vec<Expr>> {
        let mut v = Vec::new();
        if self.eat(&Tok::LBracket) {
            loop {
                if self.in_function
                    && self.peek() == &Tok::Colon
                    && matches!(self.peek_at(1), Tok::Comma | Tok::RBracket)
                {
                    // `u[:]`: a size the call decides.
                    let span = self.bump().span;
                    v.push(Expr {
                        kind: ExprKind::Name(":".into()),
                        span,
                    });
                } else {
                    v.push(self.expr()?);
                }
                if self.eat(&Tok::Comma) {
                    continue;
                }
                self.expect(&Tok::RBracket)?;
                break;
            }
        }
        Ok(v)
    }

    fn modifier(&mut self) -> PResult<Modifier> {
        let start = self.span();
        let each = self.eat_kw("each");
        self.eat_kw("final");
        let name = self.ident("a parameter name")?;
        if self.peek() == &Tok::LParen {
            return Err(self.sm.diag(
                self.span(),
                "nested modifiers `p(…)` are not supported",
                Some(format!("write `{} = value`", name.name)),
            ));
        }
        self.expect(&Tok::Assign)?;
        let value = self.expr()?;
        let span = start.to(value.span);
        Ok(Modifier {
            each,
            name,
            value,
            span,
        })
    }

    fn modifiers(&mut self) -> PResult<Vec<Modifier>> {
        let mut v = Vec::new();
        if self.eat(&Tok::LParen) {
            if self.eat(&Tok::RParen) {
                return Ok(v);
            }
            loop {
                v.push(self.modifier()?);
                if self.eat(&Tok::Comma) {
                    continue;
                }
                self.expect(&Tok::RParen)?;
                break;
            }
        }
        Ok(v)
    }

    fn element(&mut self) -> PResult<Element> {
        let start = self.span();
        self.eat_kw("final");
        if self.is_kw("parameter") || self.is_kw("constant") {
            self.bump();
            let ty = match self.peek() {
                Tok::Ident(s) if s == "Real" => ParamType::Real,
                Tok::Ident(s) if s == "Integer" => ParamType::Integer,
                Tok::Ident(s) if s == "Boolean" => ParamType::Boolean,
                _ => return Err(self.unsupported_type()),
            };
            self.bump();
            let mut dims = self.subscripts()?;
            let name = self.ident("a parameter name")?;
            dims.extend(self.subscripts()?);
            let attrs = self.modifiers()?;
            let value = if self.eat(&Tok::Assign) {
                Some(self.expr()?)
            } else {
                None
            };
            let description = self.description()?;
            let end = self.opt_annotation_then_semi()?;
            return Ok(Element::Parameter(ParamDecl {
                ty,
                name,
                dims,
                attrs,
                value,
                description,
                span: start.to(end),
            }));
        }
        if self.is_kw("input") || self.is_kw("output") {
            let dir = if self.eat_kw("input") {
                Direction::Input
            } else {
                self.bump();
                Direction::Output
            };
            let in_function = self.in_function;
            if let Some(ty) = self
                .scalar_type()
                .filter(|t| *t != ParamType::Real || in_function)
            {
                self.bump();
                let mut v = self.variable(start, ty, false)?;
                v.dir = Some(dir);
                return Ok(Element::Variable(v));
            }
            if !self.eat_kw("Real") {
                return Err(self.unsupported_type());
            }
            let mut dims = self.subscripts()?;
            let name = self.ident("a name")?;
            dims.extend(self.subscripts()?);
            let attrs = self.modifiers()?;
            if self.peek() == &Tok::Assign {
                return Err(self.sm.diag(
                    self.span(),
                    "a top-level input or output cannot have a value",
                    Some("use `start = …` in parentheses for an input's initial value".into()),
                ));
            }
            let description = self.description()?;
            let end = self.opt_annotation_then_semi()?;
            return Ok(Element::Io(IoDecl {
                dir,
                name,
                dims,
                attrs,
                description,
                span: start.to(end),
            }));
        }
        if self.eat_kw("flow") {
            if !self.eat_kw("Real") {
                return Err(self.unexpected("`Real` (a flow variable is a Real)"));
            }
            let mut v = self.variable(start, ParamType::Real, false)?;
            v.flow = true;
            return Ok(Element::Variable(v));
        }
        let discrete = self.eat_kw("discrete");
        if let Some(ty) = self.scalar_type() {
            self.bump();
            return self.variable(start, ty, discrete).map(Element::Variable);
        }
        if discrete {
            return Err(self.unexpected("`Real`, `Integer` or `Boolean`"));
        }
        // Component: Type.Name inst[dims](mods) "description";
        let first = match self.peek().clone() {
            Tok::Ident(s) if !is_keyword(&s) => s,
            _ => {
                return Err(self.unexpected(
                    "a declaration (`parameter`, `input`, `output`, a component) or `equation`",
                ))
            }
        };
        let tspan = self.bump().span;
        let mut tname = first;
        let mut tend = tspan;
        while self.peek() == &Tok::Dot {
            self.bump();
            let part = self.ident("a class name after `.`")?;
            tname.push('.');
            tname.push_str(&part.name);
            tend = part.span;
        }
        let type_name = Ident {
            name: tname,
            span: tspan.to(tend),
        };
        let mut dims = self.subscripts()?;
        let name = self.ident("an instance name")?;
        dims.extend(self.subscripts()?);
        let mods = self.modifiers()?;
        let description = self.description()?;
        let end = self.opt_annotation_then_semi()?;
        Ok(Element::Component(ComponentDecl {
            type_name,
            name,
            dims,
            mods,
            description,
            span: start.to(end),
        }))
    }

    /// The error for a declaration whose type is not `Real`, `Integer` or `Boolean`.
    fn unsupported_type(&self) -> Diagnostic {
        match self.peek() {
            Tok::Ident(s) if !is_keyword(s) => self.sm.diag(
                self.span(),
                format!(
                    "declarations of type `{}` are not supported: only `Real`, `Integer` and `Boolean`",
                    self.dotted_name_here(s)
                ),
                Some("write the unit as an attribute, e.g. `parameter Real m(unit = \"kg\")`; `type` definitions and `Modelica.Units.SI` are not supported yet".into()),
            ),
            _ => self.unexpected("`Real`, `Integer` or `Boolean`"),
        }
    }

    /// The dotted name starting with `first` here, read without consuming it.
    fn dotted_name_here(&self, first: &str) -> String {
        let mut name = first.to_string();
        let mut k = 1;
        while self.peek_at(k) == &Tok::Dot {
            let Tok::Ident(part) = self.peek_at(k + 1) else {
                break;
            };
            name.push('.');
            name.push_str(part);
            k += 2;
        }
        name
    }

    /// `Real`, `Integer` or `Boolean` (not followed by `.`, which would name a class).
    fn scalar_type(&self) -> Option<ParamType> {
        if self.peek_at(1) == &Tok::Dot {
            return None;
        }
        match self.peek() {
            Tok::Ident(s) if s == "Real" => Some(ParamType::Real),
            Tok::Ident(s) if s == "Integer" => Some(ParamType::Integer),
            Tok::Ident(s) if s == "Boolean" => Some(ParamType::Boolean),
            _ => None,
        }
    }

    /// After the type: `x[dims](attrs) = binding "description";`.
    fn variable(&mut self, start: Span, ty: ParamType, discrete: bool) -> PResult<VarDecl> {
        let mut dims = self.subscripts()?;
        let name = self.ident("a variable name")?;
        dims.extend(self.subscripts()?);
        let attrs = self.modifiers()?;
        let value = if self.eat(&Tok::Assign) {
            Some(self.expr()?)
        } else {
            None
        };
        let description = self.description()?;
        let end = self.opt_annotation_then_semi()?;
        Ok(VarDecl {
            ty,
            discrete,
            flow: false,
            dir: None,
            name,
            dims,
            attrs,
            value,
            description,
            span: start.to(end),
        })
    }

    fn comp_ref(&mut self) -> PResult<CompRef> {
        let start = self.span();
        let mut parts = Vec::new();
        loop {
            let name = self.ident("a component or port name")?;
            let subs = self.subscripts()?;
            parts.push(RefPart { name, subs });
            if !self.eat(&Tok::Dot) {
                break;
            }
        }
        Ok(CompRef {
            parts,
            span: start.to(self.prev_span()),
        })
    }

    // ---------------------------------------------------------------- expressions

    pub fn expr(&mut self) -> PResult<Expr> {
        self.enter()?;
        let r = self.expr_inner();
        self.leave();
        r
    }

    fn expr_inner(&mut self) -> PResult<Expr> {
        if self.is_kw("if") {
            let start = self.bump().span;
            let c = self.expr()?;
            self.expect_kw("then")?;
            let a = self.expr()?;
            let b = if self.is_kw("elseif") {
                // `elseif` is `else if`.
                self.toks[self.pos].tok = Tok::Ident("if".into());
                self.expr()?
            } else {
                self.expect_kw("else")?;
                self.expr()?
            };
            let span = start.to(b.span);
            return Ok(Expr {
                kind: ExprKind::If(Box::new(c), Box::new(a), Box::new(b)),
                span,
            });
        }
        let a = self.binary(Level::Or)?;
        if self.eat(&Tok::Colon) {
            let b = self.binary(Level::Or)?;
            if self.eat(&Tok::Colon) {
                let c = self.binary(Level::Or)?;
                let span = a.span.to(c.span);
                return Ok(Expr {
                    kind: ExprKind::Range(Box::new(a), Some(Box::new(b)), Box::new(c)),
                    span,
                });
            }
            let span = a.span.to(b.span);
            return Ok(Expr {
                kind: ExprKind::Range(Box::new(a), None, Box::new(b)),
                span,
            });
        }
        Ok(a)
    }

    fn bin(op: BinOp, a: Expr, b: Expr) -> Expr {
        let span = a.span.to(b.span);
        Expr {
            kind: ExprKind::Binary(op, Box::new(a), Box::new(b)),
            span,
        }
    }

    /// The operator of `level` at the cursor, if any.
    fn binary_op(&self, level: Level) -> Option<BinOp> {
        Some(match (level, self.peek()) {
            (Level::Or, _) if self.is_kw("or") => BinOp::Or,
            (Level::And, _) if self.is_kw("and") => BinOp::And,
            (Level::Sum, Tok::Plus) => BinOp::Add,
            (Level::Sum, Tok::Minus) => BinOp::Sub,
            (Level::Product, Tok::Star) => BinOp::Mul,
            (Level::Product, Tok::Slash) => BinOp::Div,
            _ => return None,
        })
    }

    /// One left-associative level of binary operators (`a op b op c` is
    /// `(a op b) op c`); each operator deepens the nesting count.
    fn binary(&mut self, level: Level) -> PResult<Expr> {
        let mut a = match level {
            // A sum may start with a sign: `-a^2*3 + 1` is `(-(a^2*3)) + 1`.
            Level::Sum => self.signed(Self::term)?,
            _ => self.operand(level)?,
        };
        let d0 = self.depth;
        while let Some(op) = self.binary_op(level) {
            self.bump();
            self.enter()?;
            let b = self.operand(level)?;
            a = Self::bin(op, a, b);
        }
        self.depth = d0;
        Ok(a)
    }

    /// An operand of `level`: the next tighter level.
    fn operand(&mut self, level: Level) -> PResult<Expr> {
        match level {
            Level::Or => self.binary(Level::And),
            Level::And => self.not_expr(),
            Level::Sum => self.term(),
            Level::Product => self.factor(),
        }
    }

    fn term(&mut self) -> PResult<Expr> {
        self.binary(Level::Product)
    }

    /// `-x`, `+x` or `x`, with `x` parsed by `operand`.
    fn signed(&mut self, operand: fn(&mut Self) -> PResult<Expr>) -> PResult<Expr> {
        if !matches!(self.peek(), Tok::Minus | Tok::Plus) {
            return operand(self);
        }
        let t = self.bump();
        let e = operand(self)?;
        let span = t.span.to(e.span);
        let op = if t.tok == Tok::Minus {
            UnOp::Neg
        } else {
            UnOp::Plus
        };
        Ok(Expr {
            kind: ExprKind::Unary(op, Box::new(e)),
            span,
        })
    }

    fn not_expr(&mut self) -> PResult<Expr> {
        if self.is_kw("not") {
            let start = self.bump().span;
            self.enter()?;
            let e = self.not_expr();
            self.leave();
            let e = e?;
            let span = start.to(e.span);
            return Ok(Expr {
                kind: ExprKind::Unary(UnOp::Not, Box::new(e)),
                span,
            });
        }
        self.relation()
    }

    /// `a < b` and the like: not associative.
    fn relation(&mut self) -> PResult<Expr> {
        let a = self.binary(Level::Sum)?;
        let op = match self.peek() {
            Tok::Lt => BinOp::Lt,
            Tok::Le => BinOp::Le,
            Tok::Gt => BinOp::Gt,
            Tok::Ge => BinOp::Ge,
            Tok::EqEq => BinOp::Eq,
            Tok::Ne => BinOp::Ne,
            _ => return Ok(a),
        };
        self.bump();
        let b = self.binary(Level::Sum)?;
        Ok(Self::bin(op, a, b))
    }

    /// `a ^ b`, right-associative, the exponent possibly signed (`2^-1`).
    fn factor(&mut self) -> PResult<Expr> {
        let a = self.primary()?;
        if self.eat(&Tok::Caret) {
            self.enter()?;
            let b = self.signed(Self::factor);
            self.leave();
            let b = b?;
            return Ok(Self::bin(BinOp::Pow, a, b));
        }
        Ok(a)
    }

    fn expr_list(&mut self, close: &Tok) -> PResult<Vec<Expr>> {
        let mut v = Vec::new();
        if self.eat(close) {
            return Ok(v);
        }
        loop {
            v.push(self.expr()?);
            if self.eat(&Tok::Comma) {
                continue;
            }
            self.expect(close)?;
            return Ok(v);
        }
    }

    /// After `{`: a list `a, b, c}` or an iterator `body for i in range}`.
    fn array_body(&mut self) -> PResult<ExprKind> {
        if self.peek() == &Tok::RBrace {
            return self.expr_list(&Tok::RBrace).map(ExprKind::Array);
        }
        let first = self.expr()?;
        if self.eat_kw("for") {
            let var = self.ident("a loop variable")?;
            self.expect_kw("in")?;
            let range = self.expr()?;
            self.expect(&Tok::RBrace)?;
            return Ok(ExprKind::Comprehension(
                Box::new(first),
                var,
                Box::new(range),
            ));
        }
        let mut items = vec![first];
        if self.eat(&Tok::Comma) {
            items.extend(self.expr_list(&Tok::RBrace)?);
        } else {
            self.expect(&Tok::RBrace)?;
        }
        Ok(ExprKind::Array(items))
    }

    fn primary(&mut self) -> PResult<Expr> {
        let t = self.peek().clone();
        let start = self.span();
        let e = match t {
            Tok::Number(v) => {
                self.bump();
                Expr {
                    kind: ExprKind::Number(v),
                    span: start,
                }
            }
            Tok::Str(s) => {
                self.bump();
                Expr {
                    kind: ExprKind::Str(s),
                    span: start,
                }
            }
            Tok::Ident(s) if s == "true" || s == "false" => {
                self.bump();
                Expr {
                    kind: ExprKind::Bool(s == "true"),
                    span: start,
                }
            }
            // `in` is also the unit constant inch; `initial()` is a built-in call.
            Tok::Ident(s)
                if !is_keyword(&s)
                    || s == "in"
                    || (s == "initial" && self.peek_at(1) == &Tok::LParen) =>
            {
                self.bump();
                let mut name = s;
                let mut end = start;
                while self.peek() == &Tok::Dot && matches!(self.peek_at(1), Tok::Ident(_)) {
                    self.bump();
                    let part = self.ident("a name after `.`")?;
                    name.push('.');
                    name.push_str(&part.name);
                    end = part.span;
                }
                let id = Ident {
                    name: name.clone(),
                    span: start.to(end),
                };
                if self.eat(&Tok::LParen) {
                    self.enter()?;
                    let args = self.expr_list(&Tok::RParen);
                    self.leave();
                    let args = args?;
                    Expr {
                        kind: ExprKind::Call(id, args),
                        span: start.to(self.prev_span()),
                    }
                } else {
                    Expr {
                        kind: ExprKind::Name(name),
                        span: start.to(end),
                    }
                }
            }
            Tok::LParen => {
                self.bump();
                let e = self.expr()?;
                self.expect(&Tok::RParen)?;
                Expr {
                    kind: e.kind,
                    span: start.to(self.prev_span()),
                }
            }
            Tok::LBrace => {
                self.bump();
                self.enter()?;
                let kind = self.array_body();
                self.leave();
                Expr {
                    kind: kind?,
                    span: start.to(self.prev_span()),
                }
            }
            Tok::LBracket => {
                self.bump();
                self.enter()?;
                let rows = self.matrix_rows();
                self.leave();
                Expr {
                    kind: ExprKind::Matrix(rows?),
                    span: start.to(self.prev_span()),
                }
            }
            _ => return Err(self.unexpected("a value")),
        };
        self.postfix(e)
    }

    /// Subscripts `e[i]` and, after them, parts of an array element `e[i].y[2]`.
    fn postfix(&mut self, mut e: Expr) -> PResult<Expr> {
        let d0 = self.depth;
        loop {
            if matches!(self.peek(), Tok::LBracket | Tok::Dot) {
                // Each part nests the expression one level deeper.
                self.enter()?;
            }
            if self.peek() == &Tok::LBracket {
                let subs = self.subscripts()?;
                let span = e.span.to(self.prev_span());
                e = Expr {
                    kind: ExprKind::Index(Box::new(e), subs),
                    span,
                };
            } else if matches!(e.kind, ExprKind::Index(..))
                && self.peek() == &Tok::Dot
                && matches!(self.peek_at(1), Tok::Ident(_))
            {
                self.bump();
                let part = self.ident("a name after `.`")?;
                let span = e.span.to(part.span);
                e = Expr {
                    kind: ExprKind::Member(Box::new(e), part),
                    span,
                };
            } else {
                self.depth = d0;
                return Ok(e);
            }
        }
    }

    fn matrix_rows(&mut self) -> PResult<Vec<Vec<Expr>>> {
        let mut rows = vec![Vec::new()];
        if self.eat(&Tok::RBracket) {
            return Ok(Vec::new());
        }
        loop {
            let e = self.expr()?;
            if let Some(r) = rows.last_mut() {
                r.push(e);
            }
            match self.peek() {
                Tok::Comma => {
                    self.bump();
                }
                Tok::Semi => {
                    self.bump();
                    rows.push(Vec::new());
                }
                Tok::RBracket => {
                    self.bump();
                    return Ok(rows);
                }
                _ => return Err(self.unexpected("`,`, `;` or `]`")),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> PResult<FileAst> {
        let mut sm = SourceMap::default();
        let f = sm.add("t.mo", s, None);
        parse_file(&sm, f)
    }

    #[test]
    fn parses_a_model_with_everything() {
        let src = r#"
within Foo;
model M "a model"
  parameter Real k = 2*lb/inch^2 "gain" annotation(Evaluate = true);
  parameter Real v[3] = {1, 2, 3};
  parameter Boolean b = true;
  parameter Real A[2, 2] = [1, 2; 3, 4];
  input Real u "in";
  output Real y[2] "out";
  Blocks.Math.Gain g[2](each k = -k^2, q = {1, 2}) "gains";
equation
  connect(u, g[1].u);
  for i in 1:2 loop
    connect(g[i].y, y[i]);
  end for;
  annotation(experiment(StartTime = 0, StopTime = 2*s, Interval = 1e-3), Documentation(info = "<html/>"));
end M;
"#;
        let f = parse(src).unwrap();
        let m = &f.models[0];
        assert_eq!(m.name.name, "M");
        assert_eq!(m.description, "a model");
        assert_eq!(m.elements.len(), 7);
        assert_eq!(m.equations.len(), 2);
        assert_eq!(m.experiment.len(), 3);
        match &m.elements[6] {
            Element::Component(c) => {
                assert_eq!(c.type_name.name, "Blocks.Math.Gain");
                assert_eq!(c.mods.len(), 2);
                assert!(c.mods[0].each);
                assert_eq!((c.name.span.line, c.name.span.column), (10, 20));
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn precedence_is_modelica_like() {
        let mut sm = SourceMap::default();
        let f = sm.add("e", "-a^2*3 + 1", None);
        let e = parse_expr_file(&sm, f).unwrap();
        // (-(a^2*3)) + 1
        match e.kind {
            ExprKind::Binary(BinOp::Add, l, _) => match l.kind {
                ExprKind::Unary(UnOp::Neg, inner) => {
                    assert!(matches!(inner.kind, ExprKind::Binary(BinOp::Mul, _, _)))
                }
                other => panic!("{other:?}"),
            },
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn errors_have_positions() {
        let e = parse("model M\n  parameter Real k = ;\nend M;").unwrap_err();
        assert_eq!((e.line, e.column), (2, 22));
        let e = parse("model M\n  parameter Real k = 1\nend M;").unwrap_err();
        assert_eq!(e.line, 2);
        assert!(e.message.contains("`;`"));
        let e = parse("model M\nend N;").unwrap_err();
        assert!(e.message.contains("does not match"));
        assert!(parse("model M\n").is_err());
        assert!(parse("").is_err());
    }

    #[test]
    fn deep_nesting_is_an_error_not_a_crash() {
        let src = format!(
            "model M parameter Real k = {}1{}; end M;",
            "(".repeat(10000),
            ")".repeat(10000)
        );
        let e = parse(&src).unwrap_err();
        assert!(e.message.contains("nested too deeply"), "{}", e.message);
        let src = format!(
            "model M parameter Real k = 1{}; end M;",
            "+1".repeat(100000)
        );
        assert!(parse(&src).is_err());
        let src = format!("model M parameter Real k = {}; end M;", "{".repeat(100000));
        assert!(parse(&src).is_err());
        let src = format!("model M parameter Real k = {}1; end M;", "-2^".repeat(5000));
        assert!(parse(&src).is_err());
        let src = format!(
            "model M parameter Real k = {}1; end M;",
            "not ".repeat(5000)
        );
        assert!(parse(&src).is_err());
    }
}
