//! Source files and spans: every token and AST node remembers where it came from so that
//! diagnostics can name file, line and column and show the line with a caret.

use super::diagnostics::Diagnostic;

/// Index of a file in a [`SourceMap`].
pub type FileId = usize;

/// A region of one source file: byte offsets plus the 1-based line and column (in
/// characters) of its start.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Span {
    pub file: FileId,
    pub start: usize,
    pub end: usize,
    pub line: usize,
    pub column: usize,
}

impl Span {
    /// The smallest span covering `self` and `other` (same file assumed).
    pub fn to(self, other: Span) -> Span {
        if other.file != self.file || other.end < self.start {
            return self;
        }
        Span {
            end: other.end.max(self.end),
            ..self
        }
    }
}

/// One file known to the loader.
#[derive(Clone, Debug)]
pub struct Source {
    /// Name used in diagnostics (the path as given, or e.g. `-p rotor.m`).
    pub name: String,
    pub text: String,
    /// Real path on disk, when read from one (for [`crate::model::SourceFile`]).
    pub path: Option<std::path::PathBuf>,
}

/// Every file read during one load.
#[derive(Clone, Debug, Default)]
pub struct SourceMap {
    pub files: Vec<Source>,
}

impl SourceMap {
    pub fn add(&mut self, name: &str, text: &str, path: Option<std::path::PathBuf>) -> FileId {
        self.files.push(Source {
            name: name.to_string(),
            text: text.to_string(),
            path,
        });
        self.files.len() - 1
    }

    /// A diagnostic pointing at `span`.
    pub fn diag(&self, span: Span, message: impl Into<String>, help: Option<String>) -> Diagnostic {
        let (file, line_text) = match self.files.get(span.file) {
            Some(f) => (
                f.name.clone(),
                f.text
                    .lines()
                    .nth(span.line.saturating_sub(1))
                    .unwrap_or("")
                    .trim_end_matches('\r')
                    .to_string(),
            ),
            None => (String::from("<unknown>"), String::new()),
        };
        Diagnostic {
            file,
            line: span.line.max(1),
            column: span.column.max(1),
            message: message.into(),
            source_line: line_text,
            help,
        }
    }
}
