//! Connectors and connections, with the meaning of the Modelica 3.6 specification,
//! chapter 9. A model that uses connectors (or `extends`) is expanded here into one
//! model written in equations before it is instantiated: every component written in the
//! language is inlined with its instance name as prefix (`r[3].p.v`), `extends` merged,
//! for-loops unrolled, and `connect` statements between connectors replaced by the
//! equations of their connection sets. What stays are the model's library blocks, its
//! own inputs and outputs and its causal sub-models, which `elaborate` handles as for
//! any model; the expanded equations compile into one block.
//!
//! Connection sets: every connector member takes part in a connection as an *inside*
//! element (a connector of a component, seen from the level where the `connect` is
//! written) or an *outside* one (the level's own connector). A connection set gets
//! `a₁ = a₂ = …` for potentials (and causal `input`/`output` members) and
//! `Σ inside − Σ outside = 0` for flows; a flow of an inside connector that is in no
//! connection is zero.

use super::library::ClassEntry;
use super::*;

/// How deep `extends` and component nesting may go.
const MAX_NESTING: usize = 32;

/// A class with its `extends` merged: every element with the class it was written in
/// (type names in it are looked up from there).
pub(super) struct Merged {
    pub entry: Rc<ClassEntry>,
    pub elements: Vec<(Element, Rc<ClassEntry>)>,
    pub equations: Vec<Equation>,
    pub initial: Vec<Equation>,
    pub algorithms: Vec<Vec<Statement>>,
    pub initial_algorithms: Vec<Vec<Statement>>,
}

/// What a component's type is.
#[derive(Clone)]
enum Kind {
    /// A block of the Rust library, an FMU, or a causal sub-model kept as a component
    /// at the top level.
    Opaque,
    Connector(Rc<Merged>),
    /// A class written in the language, inlined.
    Inlined(Rc<Merged>),
    /// Unknown (reported).
    Broken,
}

/// One member of a connector: a scalar or an array element.
#[derive(Clone, Debug, PartialEq)]
struct Member {
    name: String,
    size: Option<usize>,
    flow: bool,
    dir: Option<Direction>,
    unit: String,
}

/// A connector instance: its full path, its members, and whether it is the own
/// connector of the top-level model (outside only).
struct ConnInst {
    path: String,
    class: String,
    members: Vec<Member>,
    top: bool,
    span: Span,
}

/// One side of a connect statement, resolved.
enum End {
    Connector {
        inst: usize,
        outside: bool,
    },
    /// A member of a connector (or one element of an array member).
    Member(MemberEnd),
    /// A variable of the expanded model, an input or output of it, or a port of a
    /// component kept as it is (a library block, a sub-model).
    Signal(Expr),
}

/// A connector member named in a connect statement.
struct MemberEnd {
    /// Its full name (`r.p.v`, `c.x[2]`).
    name: String,
    flow: bool,
    size: Option<usize>,
    outside: bool,
}

/// A node of the union-find: one scalar connector member as inside or outside element.
struct Node {
    var: Expr,
    flow: bool,
    outside: bool,
    span: Span,
}

/// The names a class declares at one level of the expansion, and how to prefix them.
struct Level {
    prefix: String,
    /// Declared names and, for components, their kind and array size.
    names: HashMap<String, Option<(Kind, Option<usize>)>>,
    /// The span in the top-level model that stands for everything of this level.
    span: Span,
    top: bool,
}

/// The expansion of one model.
struct Expander {
    scope: Scope,
    elements: Vec<Element>,
    equations: Vec<Equation>,
    initial: Vec<Equation>,
    algorithms: Vec<Vec<Statement>>,
    initial_algorithms: Vec<Vec<Statement>>,
    conns: Vec<ConnInst>,
    conn_by_path: HashMap<String, usize>,
    nodes: Vec<Node>,
    node_by_key: HashMap<(String, bool), usize>,
    parent: Vec<usize>,
    loops: Vec<(String, f64)>,
    /// Iterator names of array comprehensions being renamed (they stay as written).
    shadow: Vec<String>,
    /// Inside an if- or when-branch, where no connection may be written.
    in_branch: bool,
    /// The prefixes under which `-p` names the top-level model's contents.
    prefixes: Vec<String>,
    /// The variables of the expanded model (connector members included).
    var_names: HashSet<String>,
    failed: bool,
}

/// The cached analysis of classes.
#[derive(Default)]
pub(super) struct Cache {
    merged: HashMap<String, Rc<Merged>>,
    expandable: HashMap<String, bool>,
}

impl Elaborator<'_> {
    /// When `def` uses connectors or `extends`: the model with its components written
    /// in the language inlined and its connections as equations (`None`: nothing to
    /// expand). After errors the expanded model is not compiled.
    pub(super) fn expand_connections(
        &mut self,
        def: &Rc<ModelDef>,
        prefixes: &[String],
        given: &HashMap<String, Value>,
        top: bool,
    ) -> Option<Rc<ModelDef>> {
        let ctx = self.context_of(def);
        if top && def.kind != ClassKind::Model && def.kind != ClassKind::Block {
            self.err(
                def.name.span,
                format!(
                    "`{}` is a {}, not a model that can be run",
                    def.name.name,
                    def.kind.keyword()
                ),
                None,
            );
            return Some(Rc::new(empty_like(def)));
        }
        if top && def.partial {
            self.err(
                def.name.span,
                format!("`{}` is partial and cannot be run", def.name.name),
                Some("a partial model is a base for `extends`".into()),
            );
            return Some(Rc::new(empty_like(def)));
        }
        let entry = self.class(&ctx)?;
        if !self.expandable(&entry, 0) {
            self.refuse_acausal_declarations(def);
            return None;
        }
        let Some(merged) = self.merged(&entry, 0) else {
            // Reported; nothing of the model is compiled.
            self.expansion_failed = true;
            return Some(Rc::new(empty_like(def)));
        };
        let before = self.diags.len();
        let mut x = Expander {
            scope: Scope {
                entries: Vec::new(),
                index: HashMap::new(),
                loop_vars: Vec::new(),
                chain: Vec::new(),
                errors: Vec::new(),
                top,
                model_reads: 0,
            },
            elements: Vec::new(),
            equations: Vec::new(),
            initial: Vec::new(),
            algorithms: Vec::new(),
            initial_algorithms: Vec::new(),
            conns: Vec::new(),
            conn_by_path: HashMap::new(),
            nodes: Vec::new(),
            node_by_key: HashMap::new(),
            parent: Vec::new(),
            loops: Vec::new(),
            shadow: Vec::new(),
            in_branch: false,
            prefixes: Vec::new(),
            var_names: HashSet::new(),
            failed: false,
        };
        x.top_parameters(self, &merged, prefixes, given);
        let mut instances = 0;
        x.level(
            self,
            &merged,
            "",
            &[],
            def.name.span,
            true,
            0,
            &mut instances,
        );
        x.connection_equations(self);
        let failed = x.failed || self.diags[before..].iter().any(|d| !d.message.is_empty());
        let mut out = empty_like(def);
        out.elements = x.elements;
        out.equations = x.equations;
        out.initial_equations = x.initial;
        out.algorithms = x.algorithms;
        out.initial_algorithms = x.initial_algorithms;
        if failed {
            // Nothing is compiled; the signals of the model are not reported as
            // unconnected as well.
            out.equations.clear();
            out.initial_equations.clear();
            out.algorithms.clear();
            out.initial_algorithms.clear();
            self.expansion_failed = true;
        }
        let out = Rc::new(out);
        self.expanded_from.push((out.clone(), ctx));
        Some(out)
    }

    /// The full name of the class `def` is, or was expanded from.
    pub(super) fn source_context(&mut self, def: &Rc<ModelDef>) -> String {
        match self.expanded_from.iter().find(|(d, _)| Rc::ptr_eq(d, def)) {
            Some((_, ctx)) => ctx.clone(),
            None => self.context_of(def),
        }
    }

    /// `flow` outside a connector, and Boolean or Integer inputs of a model that is not
    /// expanded, are errors.
    fn refuse_acausal_declarations(&mut self, def: &ModelDef) {
        for el in &def.elements {
            if let Element::Variable(v) = el {
                if v.flow {
                    self.err(
                        v.span,
                        "`flow` variables belong in a connector",
                        Some("declare `connector C  Real v;  flow Real i;  end C;` and use `C c;` here".into()),
                    );
                } else if v.dir.is_some() {
                    self.err(
                        v.span,
                        "only `Real` inputs and outputs are ports of a model",
                        Some("Boolean and Integer inputs are members of components with connectors (`Ideal.IdealClosingSwitch`)".into()),
                    );
                }
            }
        }
    }

    /// Whether instances of `entry` are expanded: a connector, or a class that uses
    /// `extends`, connectors or components that are expanded.
    fn expandable(&mut self, entry: &Rc<ClassEntry>, depth: usize) -> bool {
        if let Some(&b) = self.conn_cache.expandable.get(&entry.full) {
            return b;
        }
        // A class that contains itself is reported elsewhere.
        self.conn_cache.expandable.insert(entry.full.clone(), false);
        let def = entry.def.clone();
        let mut b = def.kind == ClassKind::Connector || !def.extends.is_empty();
        if !b && depth < MAX_NESTING {
            for el in &def.elements {
                match el {
                    Element::Variable(v) if v.flow || v.dir.is_some() => b = true,
                    Element::Component(c) => {
                        if self.catalog.find(&c.type_name.name).is_some()
                            || Self::fmu_class(&c.type_name.name).is_some()
                        {
                            continue;
                        }
                        if let Some(e) = self.resolve_class(&c.type_name.name, &entry.full) {
                            if e.def.kind == ClassKind::Connector || self.expandable(&e, depth + 1)
                            {
                                b = true;
                            }
                        }
                    }
                    _ => {}
                }
                if b {
                    break;
                }
            }
        }
        self.conn_cache.expandable.insert(entry.full.clone(), b);
        b
    }

    /// `entry` with its base classes merged in, bases first.
    fn merged(&mut self, entry: &Rc<ClassEntry>, depth: usize) -> Option<Rc<Merged>> {
        if let Some(m) = self.conn_cache.merged.get(&entry.full) {
            return Some(m.clone());
        }
        let def = entry.def.clone();
        let mut m = Merged {
            entry: entry.clone(),
            elements: Vec::new(),
            equations: Vec::new(),
            initial: Vec::new(),
            algorithms: Vec::new(),
            initial_algorithms: Vec::new(),
        };
        for ext in &def.extends {
            if depth >= MAX_NESTING {
                self.err(ext.span, "`extends` nested too deeply (or a cycle)", None);
                return None;
            }
            let Some(base) = self.resolve_class(&ext.name.name, &entry.full) else {
                self.err(
                    ext.name.span,
                    format!("unknown class `{}`", ext.name.name),
                    None,
                );
                return None;
            };
            if base.def.kind == ClassKind::Package {
                self.err(ext.name.span, format!("`{}` is a package", base.full), None);
                return None;
            }
            let b = self.merged(&base, depth + 1)?;
            let mut elements = b.elements.clone();
            for md in &ext.mods {
                let slot = elements.iter_mut().find_map(|(e, _)| match e {
                    Element::Parameter(p) if p.name.name == md.name.name => Some(p),
                    _ => None,
                });
                match slot {
                    Some(p) => p.value = Some(md.value.clone()),
                    None => self.err(
                        md.name.span,
                        format!("`{}` has no parameter `{}`", base.full, md.name.name),
                        None,
                    ),
                }
            }
            m.elements.extend(elements);
            m.equations.extend(b.equations.iter().cloned());
            m.initial.extend(b.initial.iter().cloned());
            m.algorithms.extend(b.algorithms.iter().cloned());
            m.initial_algorithms
                .extend(b.initial_algorithms.iter().cloned());
        }
        for el in &def.elements {
            let name = element_name(el);
            if m.elements.iter().any(|(e, _)| element_name(e) == name) {
                self.err(
                    element_span(el),
                    format!("`{name}` is declared twice (also in a base class)"),
                    None,
                );
                continue;
            }
            m.elements.push((el.clone(), entry.clone()));
        }
        m.equations.extend(def.equations.iter().cloned());
        m.initial.extend(def.initial_equations.iter().cloned());
        m.algorithms.extend(def.algorithms.iter().cloned());
        m.initial_algorithms
            .extend(def.initial_algorithms.iter().cloned());
        let m = Rc::new(m);
        self.conn_cache.merged.insert(entry.full.clone(), m.clone());
        Some(m)
    }

    /// What the type of component `c`, declared in class `ctx`, is.
    fn kind_of(&mut self, c: &ComponentDecl, ctx: &Rc<ClassEntry>, top: bool) -> Kind {
        let tname = &c.type_name.name;
        if self.catalog.find(tname).is_some() || Self::fmu_class(tname).is_some() {
            return Kind::Opaque;
        }
        let Some(e) = self.resolve_class(tname, &ctx.full) else {
            if top {
                // Reported by the instantiation, with suggestions.
                return Kind::Opaque;
            }
            self.err(c.type_name.span, format!("unknown class `{tname}`"), None);
            return Kind::Broken;
        };
        if e.def.partial {
            self.err(
                c.type_name.span,
                format!("`{}` is partial and cannot be instantiated", e.full),
                Some("extend it in a model of your own".into()),
            );
            return Kind::Broken;
        }
        if matches!(e.def.kind, ClassKind::Package | ClassKind::Function) {
            self.err(
                c.type_name.span,
                format!("`{}` is a {}", e.full, e.def.kind.keyword()),
                None,
            );
            return Kind::Broken;
        }
        if top && !self.expandable(&e, 0) {
            return Kind::Opaque;
        }
        match self.merged(&e, 0) {
            Some(m) if e.def.kind == ClassKind::Connector => Kind::Connector(m),
            Some(m) => Kind::Inlined(m),
            None => Kind::Broken,
        }
    }
}

/// A copy of `def` without elements and equations.
fn empty_like(def: &ModelDef) -> ModelDef {
    ModelDef {
        elements: Vec::new(),
        equations: Vec::new(),
        initial_equations: Vec::new(),
        algorithms: Vec::new(),
        initial_algorithms: Vec::new(),
        extends: Vec::new(),
        classes: Vec::new(),
        kind: ClassKind::Model,
        partial: false,
        ..def.clone()
    }
}

fn element_name(el: &Element) -> &str {
    match el {
        Element::Parameter(p) => &p.name.name,
        Element::Component(c) => &c.name.name,
        Element::Io(io) => &io.name.name,
        Element::Variable(v) => &v.name.name,
    }
}

fn element_span(el: &Element) -> Span {
    match el {
        Element::Parameter(p) => p.name.span,
        Element::Component(c) => c.name.span,
        Element::Io(io) => io.name.span,
        Element::Variable(v) => v.name.span,
    }
}

fn num(x: f64, span: Span) -> Expr {
    Expr {
        kind: ExprKind::Number(x),
        span,
    }
}

fn name(n: String, span: Span) -> Expr {
    Expr {
        kind: ExprKind::Name(n),
        span,
    }
}

/// `sum of items` as a balanced tree (no deep recursion for a node of 10⁴ pins).
fn balanced_sum(mut items: Vec<Expr>, span: Span) -> Expr {
    if items.is_empty() {
        return num(0.0, span);
    }
    while items.len() > 1 {
        let mut next = Vec::with_capacity(items.len().div_ceil(2));
        let mut it = items.into_iter();
        while let Some(a) = it.next() {
            match it.next() {
                Some(b) => next.push(Expr {
                    kind: ExprKind::Binary(BinOp::Add, Box::new(a), Box::new(b)),
                    span,
                }),
                None => next.push(a),
            }
        }
        items = next;
    }
    items.pop().unwrap_or_else(|| num(0.0, span))
}

#[path = "connect_expand.rs"]
mod expand;
