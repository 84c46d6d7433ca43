//! The syntax tree of a model file. Every node keeps its [`Span`] for diagnostics.

use super::source::Span;

#[derive(Clone, Debug, PartialEq)]
pub struct Ident {
    pub name: String,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct FileAst {
    /// `within A.B;`: the package the file's classes belong to (empty: top level).
    pub within: String,
    /// The file's classes: models, blocks, connectors and packages.
    pub models: Vec<ModelDef>,
}

/// What a class definition declares.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ClassKind {
    Model,
    Block,
    Connector,
    Package,
    /// `function`: inputs, outputs, protected variables and one algorithm section;
    /// inlined where it is called.
    Function,
}

impl ClassKind {
    pub fn keyword(self) -> &'static str {
        match self {
            ClassKind::Model => "model",
            ClassKind::Block => "block",
            ClassKind::Connector => "connector",
            ClassKind::Package => "package",
            ClassKind::Function => "function",
        }
    }
}

/// `extends Base(mods);`
#[derive(Clone, Debug, PartialEq)]
pub struct Extends {
    pub name: Ident,
    pub mods: Vec<Modifier>,
    pub span: Span,
}

/// `import A.B.C;`, `import D = A.B.C;` or `import A.B.*;`
#[derive(Clone, Debug, PartialEq)]
pub struct Import {
    /// The short name it is known by (`C`, `D`); empty for `A.B.*`.
    pub alias: String,
    /// The full name (`A.B.C`; `A.B` for `A.B.*`).
    pub path: String,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct ModelDef {
    pub name: Ident,
    pub description: String,
    pub elements: Vec<Element>,
    pub equations: Vec<Equation>,
    /// The `initial equation` sections, in order.
    pub initial_equations: Vec<Equation>,
    /// The `algorithm` sections, each one list of statements, in order.
    pub algorithms: Vec<Vec<Statement>>,
    /// The `initial algorithm` sections.
    pub initial_algorithms: Vec<Vec<Statement>>,
    /// `annotation(experiment(StartTime = …, …))`: the named arguments.
    pub experiment: Vec<Modifier>,
    pub kind: ClassKind,
    /// `partial`: a base class, not instantiated itself.
    pub partial: bool,
    pub extends: Vec<Extends>,
    pub imports: Vec<Import>,
    /// Classes defined inside this one (the classes of a package).
    pub classes: Vec<ModelDef>,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParamType {
    Real,
    Integer,
    Boolean,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Element {
    Parameter(ParamDecl),
    Component(ComponentDecl),
    Io(IoDecl),
    Variable(VarDecl),
}

/// `discrete Real name[dims](start = …, unit = …) = binding "description";`: a variable
/// of a model written in equations.
#[derive(Clone, Debug, PartialEq)]
pub struct VarDecl {
    pub ty: ParamType,
    pub discrete: bool,
    /// `flow Real i`: a flow variable of a connector.
    pub flow: bool,
    /// `input Boolean on`: an input or output of another type than `Real`.
    pub dir: Option<Direction>,
    pub name: Ident,
    pub dims: Vec<Expr>,
    /// Attributes such as `start = 1`, `fixed = true`, `unit = "m"`.
    pub attrs: Vec<Modifier>,
    /// A declaration equation `= expr`.
    pub value: Option<Expr>,
    pub description: String,
    pub span: Span,
}

/// `parameter Real name[dims](attrs) = value "description";`
#[derive(Clone, Debug, PartialEq)]
pub struct ParamDecl {
    pub ty: ParamType,
    pub name: Ident,
    pub dims: Vec<Expr>,
    /// Attributes such as `unit = "kg"`.
    pub attrs: Vec<Modifier>,
    pub value: Option<Expr>,
    pub description: String,
    pub span: Span,
}

/// `Library.Block name[dims](mods) "description";`
#[derive(Clone, Debug, PartialEq)]
pub struct ComponentDecl {
    pub type_name: Ident,
    pub name: Ident,
    pub dims: Vec<Expr>,
    pub mods: Vec<Modifier>,
    pub description: String,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    Input,
    Output,
}

/// `input Real u[dims](attrs) "description";`
#[derive(Clone, Debug, PartialEq)]
pub struct IoDecl {
    pub dir: Direction,
    pub name: Ident,
    pub dims: Vec<Expr>,
    pub attrs: Vec<Modifier>,
    pub description: String,
    pub span: Span,
}

/// `each name = value` in a modifier list (also used for attributes and annotation
/// arguments).
#[derive(Clone, Debug, PartialEq)]
pub struct Modifier {
    pub each: bool,
    pub name: Ident,
    pub value: Expr,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Equation {
    Connect {
        a: CompRef,
        b: CompRef,
        span: Span,
    },
    For {
        var: Ident,
        range: Expr,
        body: Vec<Equation>,
        span: Span,
    },
    /// `lhs = rhs;`
    Simple {
        lhs: Expr,
        rhs: Expr,
        span: Span,
    },
    /// A statement-like call: `reinit(x, e);`, `assert(c, "…");`, `terminate("…");`.
    Call {
        name: Ident,
        args: Vec<Expr>,
        span: Span,
    },
    /// `if c1 then … elseif c2 then … else … end if;`
    If {
        branches: Vec<(Expr, Vec<Equation>)>,
        /// The `else` branch; `None` when there is none.
        otherwise: Option<Vec<Equation>>,
        span: Span,
    },
    /// `when c1 then … elsewhen c2 then … end when;`
    When {
        branches: Vec<(Expr, Vec<Equation>)>,
        span: Span,
    },
}

impl Equation {
    pub fn span(&self) -> Span {
        match self {
            Equation::Connect { span, .. }
            | Equation::For { span, .. }
            | Equation::Simple { span, .. }
            | Equation::Call { span, .. }
            | Equation::If { span, .. }
            | Equation::When { span, .. } => *span,
        }
    }
}

/// A statement of an `algorithm` section or a function body (Modelica 3.6 §11.2).
#[derive(Clone, Debug, PartialEq)]
pub enum Statement {
    /// `target := value;`
    Assign {
        target: Expr,
        value: Expr,
        span: Span,
    },
    /// `(a, , c) := f(x);`: the outputs of a function call, in order (`None`: skipped).
    Tuple {
        targets: Vec<Option<Expr>>,
        call: Expr,
        span: Span,
    },
    /// `assert(c, "…");`, `terminate("…");`, `reinit(x, e);`
    Call {
        name: Ident,
        args: Vec<Expr>,
        span: Span,
    },
    If {
        branches: Vec<(Expr, Vec<Statement>)>,
        otherwise: Option<Vec<Statement>>,
        span: Span,
    },
    For {
        var: Ident,
        range: Expr,
        body: Vec<Statement>,
        span: Span,
    },
    While {
        condition: Expr,
        body: Vec<Statement>,
        span: Span,
    },
    When {
        branches: Vec<(Expr, Vec<Statement>)>,
        span: Span,
    },
    Break(Span),
    Return(Span),
}

impl Statement {
    pub fn span(&self) -> Span {
        match self {
            Statement::Assign { span, .. }
            | Statement::Tuple { span, .. }
            | Statement::Call { span, .. }
            | Statement::If { span, .. }
            | Statement::For { span, .. }
            | Statement::While { span, .. }
            | Statement::When { span, .. }
            | Statement::Break(span)
            | Statement::Return(span) => *span,
        }
    }
}

/// One part of a component reference: `name[subscripts]`.
#[derive(Clone, Debug, PartialEq)]
pub struct RefPart {
    pub name: Ident,
    pub subs: Vec<Expr>,
}

/// `a[i].y[2]`.
#[derive(Clone, Debug, PartialEq)]
pub struct CompRef {
    pub parts: Vec<RefPart>,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
    Lt,
    Le,
    Gt,
    Ge,
    Eq,
    Ne,
    And,
    Or,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UnOp {
    Neg,
    Plus,
    Not,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    pub kind: ExprKind,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum ExprKind {
    Number(f64),
    Bool(bool),
    Str(String),
    Name(String),
    Index(Box<Expr>, Vec<Expr>),
    Call(Ident, Vec<Expr>),
    Unary(UnOp, Box<Expr>),
    Binary(BinOp, Box<Expr>, Box<Expr>),
    /// `{a, b, c}`
    Array(Vec<Expr>),
    /// `[a, b; c, d]` (rows)
    Matrix(Vec<Vec<Expr>>),
    /// `start : step : stop` (step optional)
    Range(Box<Expr>, Option<Box<Expr>>, Box<Expr>),
    If(Box<Expr>, Box<Expr>, Box<Expr>),
    /// `{body for var in range}`: an array constructor with an iterator.
    Comprehension(Box<Expr>, Ident, Box<Expr>),
    /// `a[i].b`: a part of an element of an array of components.
    Member(Box<Expr>, Ident),
    /// `(a, , c)`: the left side of `(a, , c) = f(x);`, the outputs of a function call
    /// (`None`: skipped).
    Tuple(Vec<Option<Expr>>),
}
