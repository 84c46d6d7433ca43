//! The lexer: model text → tokens with spans. Comments (`//`, `/* */`) and whitespace
//! are skipped. Never panics; an unexpected character, an unterminated string or comment
//! is a diagnostic.

use super::diagnostics::Diagnostic;
use super::source::{FileId, SourceMap, Span};

#[derive(Clone, Debug, PartialEq)]
pub enum Tok {
    Ident(String),
    Number(f64),
    Str(String),
    LParen,
    RParen,
    LBracket,
    RBracket,
    LBrace,
    RBrace,
    Comma,
    Semi,
    Dot,
    Colon,
    /// `:=` of an algorithm statement.
    ColonAssign,
    Assign,
    Plus,
    Minus,
    Star,
    Slash,
    Caret,
    Lt,
    Le,
    Gt,
    Ge,
    EqEq,
    Ne,
    Eof,
}

impl Tok {
    /// How the token reads in an error message.
    pub fn describe(&self) -> String {
        match self {
            Tok::Ident(s) => format!("`{s}`"),
            Tok::Number(n) => format!("number `{}`", super::numfmt::Num(*n)),
            Tok::Str(_) => "a string".into(),
            Tok::Eof => "end of file".into(),
            other => format!("`{}`", other.symbol()),
        }
    }
    pub fn symbol(&self) -> &'static str {
        match self {
            Tok::LParen => "(",
            Tok::RParen => ")",
            Tok::LBracket => "[",
            Tok::RBracket => "]",
            Tok::LBrace => "{",
            Tok::RBrace => "}",
            Tok::Comma => ",",
            Tok::Semi => ";",
            Tok::Dot => ".",
            Tok::Colon => ":",
            Tok::ColonAssign => ":=",
            Tok::Assign => "=",
            Tok::Plus => "+",
            Tok::Minus => "-",
            Tok::Star => "*",
            Tok::Slash => "/",
            Tok::Caret => "^",
            Tok::Lt => "<",
            Tok::Le => "<=",
            Tok::Gt => ">",
            Tok::Ge => ">=",
            Tok::EqEq => "==",
            Tok::Ne => "<>",
            _ => "?",
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Token {
    pub tok: Tok,
    pub span: Span,
}

struct Cursor<'a> {
    text: &'a str,
    pos: usize,
    line: usize,
    col: usize,
    file: FileId,
}

impl Cursor<'_> {
    fn peek(&self) -> Option<char> {
        self.text[self.pos..].chars().next()
    }
    fn peek2(&self) -> Option<char> {
        let mut it = self.text[self.pos..].chars();
        it.next();
        it.next()
    }
    fn bump(&mut self) -> Option<char> {
        let c = self.peek()?;
        self.pos += c.len_utf8();
        if c == '\n' {
            self.line += 1;
            self.col = 1;
        } else {
            self.col += 1;
        }
        Some(c)
    }
    fn here(&self) -> Span {
        Span {
            file: self.file,
            start: self.pos,
            end: self.pos,
            line: self.line,
            column: self.col,
        }
    }
}

/// Splits the text of file `file` into tokens (the last one is [`Tok::Eof`]).
pub fn lex(sm: &SourceMap, file: FileId) -> Result<Vec<Token>, Diagnostic> {
    let text = sm.files[file].text.as_str();
    let mut c = Cursor {
        text,
        pos: 0,
        line: 1,
        col: 1,
        file,
    };
    let mut out = Vec::new();
    loop {
        // Skip whitespace and comments.
        loop {
            match (c.peek(), c.peek2()) {
                (Some(ch), _) if ch.is_whitespace() => {
                    c.bump();
                }
                (Some('/'), Some('/')) => {
                    while let Some(ch) = c.peek() {
                        if ch == '\n' {
                            break;
                        }
                        c.bump();
                    }
                }
                (Some('/'), Some('*')) => {
                    let start = c.here();
                    c.bump();
                    c.bump();
                    loop {
                        match (c.peek(), c.peek2()) {
                            (Some('*'), Some('/')) => {
                                c.bump();
                                c.bump();
                                break;
                            }
                            (Some(_), _) => {
                                c.bump();
                            }
                            (None, _) => {
                                return Err(sm.diag(
                                    start,
                                    "unterminated comment: `/*` has no matching `*/`",
                                    None,
                                ))
                            }
                        }
                    }
                }
                _ => break,
            }
        }
        let mut span = c.here();
        let Some(ch) = c.peek() else {
            out.push(Token {
                tok: Tok::Eof,
                span,
            });
            return Ok(out);
        };
        let tok = if ch.is_ascii_alphabetic() || ch == '_' {
            let start = c.pos;
            while matches!(c.peek(), Some(x) if x.is_ascii_alphanumeric() || x == '_') {
                c.bump();
            }
            Tok::Ident(text[start..c.pos].to_string())
        } else if ch.is_ascii_digit()
            || (ch == '.' && matches!(c.peek2(), Some(d) if d.is_ascii_digit()))
        {
            let start = c.pos;
            while matches!(c.peek(), Some(x) if x.is_ascii_digit()) {
                c.bump();
            }
            if c.peek() == Some('.') {
                c.bump();
                while matches!(c.peek(), Some(x) if x.is_ascii_digit()) {
                    c.bump();
                }
            }
            if matches!(c.peek(), Some('e' | 'E')) {
                let save = (c.pos, c.line, c.col);
                c.bump();
                if matches!(c.peek(), Some('+' | '-')) {
                    c.bump();
                }
                if matches!(c.peek(), Some(x) if x.is_ascii_digit()) {
                    while matches!(c.peek(), Some(x) if x.is_ascii_digit()) {
                        c.bump();
                    }
                } else {
                    // `2e` is not an exponent: leave `e…` to be lexed as a name.
                    (c.pos, c.line, c.col) = save;
                }
            }
            let s = &text[start..c.pos];
            match s.parse::<f64>() {
                Ok(v) if v.is_finite() => Tok::Number(v),
                _ => {
                    span.end = c.pos;
                    return Err(sm.diag(span, format!("invalid number `{s}`"), None));
                }
            }
        } else if ch == '"' {
            c.bump();
            let mut s = String::new();
            loop {
                match c.bump() {
                    Some('"') => break,
                    Some('\\') => match c.bump() {
                        Some('n') => s.push('\n'),
                        Some('t') => s.push('\t'),
                        Some(x) => s.push(x),
                        None => {
                            return Err(sm.diag(span, "unterminated string", None));
                        }
                    },
                    Some(x) => s.push(x),
                    None => return Err(sm.diag(span, "unterminated string", None)),
                }
            }
            Tok::Str(s)
        } else {
            c.bump();
            let two = |c: &mut Cursor, next: char, yes: Tok, no: Tok| {
                if c.peek() == Some(next) {
                    c.bump();
                    yes
                } else {
                    no
                }
            };
            match ch {
                '(' => Tok::LParen,
                ')' => Tok::RParen,
                '[' => Tok::LBracket,
                ']' => Tok::RBracket,
                '{' => Tok::LBrace,
                '}' => Tok::RBrace,
                ',' => Tok::Comma,
                ';' => Tok::Semi,
                '.' => Tok::Dot,
                ':' => two(&mut c, '=', Tok::ColonAssign, Tok::Colon),
                '+' => Tok::Plus,
                '-' => Tok::Minus,
                '*' => Tok::Star,
                '/' => Tok::Slash,
                '^' => Tok::Caret,
                '=' => two(&mut c, '=', Tok::EqEq, Tok::Assign),
                '>' => two(&mut c, '=', Tok::Ge, Tok::Gt),
                '<' => {
                    if c.peek() == Some('>') {
                        c.bump();
                        Tok::Ne
                    } else {
                        two(&mut c, '=', Tok::Le, Tok::Lt)
                    }
                }
                other => {
                    let help = match other {
                        '\'' => Some("quoted identifiers are not supported".to_string()),
                        '#' | '%' => Some("comments start with `//` or `/*`".to_string()),
                        _ => None,
                    };
                    return Err(sm.diag(span, format!("unexpected character `{other}`"), help));
                }
            }
        };
        span.end = c.pos;
        out.push(Token { tok, span });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn toks(s: &str) -> Result<Vec<Tok>, Diagnostic> {
        let mut sm = SourceMap::default();
        let f = sm.add("t.mo", s, None);
        lex(&sm, f).map(|v| v.into_iter().map(|t| t.tok).collect())
    }

    #[test]
    fn lexes_numbers_names_and_operators() {
        let t = toks("k = 1.5e3*lb/ inch^2 // c\n /* x */ a[1].y <> .5 2e").unwrap();
        assert_eq!(
            t,
            vec![
                Tok::Ident("k".into()),
                Tok::Assign,
                Tok::Number(1500.0),
                Tok::Star,
                Tok::Ident("lb".into()),
                Tok::Slash,
                Tok::Ident("inch".into()),
                Tok::Caret,
                Tok::Number(2.0),
                Tok::Ident("a".into()),
                Tok::LBracket,
                Tok::Number(1.0),
                Tok::RBracket,
                Tok::Dot,
                Tok::Ident("y".into()),
                Tok::Ne,
                Tok::Number(0.5),
                Tok::Number(2.0),
                Tok::Ident("e".into()),
                Tok::Eof
            ]
        );
    }

    #[test]
    fn reports_position_of_bad_input() {
        let e = toks("model M\n  x = 3 $\n").unwrap_err();
        assert_eq!((e.line, e.column), (2, 9));
        let e = toks("a /* never closed").unwrap_err();
        assert_eq!((e.line, e.column), (1, 3));
        assert!(toks("\"open").is_err());
        assert!(toks("1e999").is_err());
    }
}
