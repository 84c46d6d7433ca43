//! Flattening a model written in equations: its variables, its own `input`s and
//! `output`s read or determined by equations, the ports of its components that the
//! equations read or determine, and its equations (arrays and for-loops expanded,
//! if-equations as if-expressions, dimensions checked) become one
//! [`spindle_equations::FlatModel`]. The equation compiler turns that into a block, added
//! to the assembly under the instance's name (the model's name at top level) and wired
//! to the model's signals and to the components' ports. Every item carries an `Origin`,
//! an index into the spans kept here, so that the compiler's errors point at the text.

use std::collections::{BTreeSet, HashMap};

use spindle_equations::flat::{self, Causality, ScalarType, Variability};

use super::flatten_equation::equation_names;
use super::flatten_expr::Dim;
use super::*;

/// Whether a model has anything for the equation compiler: variables, or equations
/// other than connections.
pub(super) fn has_equations(def: &ModelDef) -> bool {
    def.elements
        .iter()
        .any(|e| matches!(e, Element::Variable(_)))
        || !def.initial_equations.is_empty()
        || !def.algorithms.is_empty()
        || !def.initial_algorithms.is_empty()
        || def.equations.iter().any(holds_equation)
}

/// Whether `eq` is (or a for-loop holds) something other than a connection.
fn holds_equation(eq: &Equation) -> bool {
    match eq {
        Equation::Connect { .. } => false,
        Equation::For { body, .. } => body.iter().any(holds_equation),
        _ => true,
    }
}

/// Whether `eq` is (or a for-loop holds) a connection.
pub(super) fn holds_connect(eq: &Equation) -> bool {
    match eq {
        Equation::Connect { .. } => true,
        Equation::For { body, .. } => body.iter().any(holds_connect),
        _ => false,
    }
}

/// The values a for-loop's range takes (`a:b`, `a:s:b` or a vector), evaluated now.
pub(super) fn loop_values(
    range: &Expr,
    env: &mut dyn eval::Env,
    sm: &SourceMap,
) -> Result<Vec<f64>, Diagnostic> {
    match &range.kind {
        ExprKind::Range(a, st, b) => {
            let av = eval(a, env, sm)?;
            let sv = match st {
                Some(s) => Some(eval(s, env, sm)?),
                None => None,
            };
            let bv = eval(b, env, sm)?;
            eval::range_values(sm, range.span, &av, sv.as_ref(), &bv)
        }
        _ => match eval(range, env, sm)? {
            Value {
                v: Val::Vector(v), ..
            } => Ok(v),
            v => Err(sm.diag(
                range.span,
                format!(
                    "a for-loop needs a range `1:n` or a vector, got {}",
                    v.shape_name()
                ),
                None,
            )),
        },
    }
}

/// A variable (or a component's port) as the equations see it: its element variables.
#[derive(Clone, Debug)]
pub(super) struct VarRef {
    pub name: String,
    pub ids: Vec<flat::VarId>,
    pub array: bool,
    pub dim: Dim,
}

/// A port of a component that the equations may read (an output of it) or determine
/// (an input of it).
#[derive(Clone, Debug)]
pub(super) struct ComponentPort {
    pub name: String,
    pub size: usize,
    pub unit: String,
    pub description: String,
    /// An input of the component: the equations determine it.
    pub input: bool,
    pub r: PortRef,
}

/// A signal between the equation block and the rest of the model: the block's port
/// `port` and the other end, the block's input when `read`.
pub(super) struct Link {
    pub port: String,
    pub other: PortRef,
    pub read: bool,
    pub span: Span,
}

/// The state of lowering one model's equations.
pub(super) struct Lowerer<'a> {
    pub sm: &'a SourceMap,
    pub scope: &'a mut Scope,
    pub fm: flat::FlatModel,
    /// Indexed by `Origin`.
    pub origins: Vec<Span>,
    pub vars: HashMap<String, VarRef>,
    /// The components of the model by element name (`rotor`, `bearing[2]`), with their
    /// ports.
    pub components: HashMap<String, Vec<ComponentPort>>,
    /// The model's sub-model instances (their ports are connected, not read).
    pub submodels: BTreeSet<String>,
    pub params: HashMap<String, flat::ParamId>,
    pub links: Vec<Link>,
    pub errors: Vec<Diagnostic>,
    /// The user functions the model calls, and the full name of the class whose names
    /// are being lowered (the model, then each function called).
    pub functions: super::flatten_function::Functions,
    pub fn_ctx: Vec<String>,
    /// The algorithm sections and function calls running, innermost last.
    pub frames: Vec<super::flatten_algorithm::Frame>,
    /// Statements run so far (a bound against endless loops).
    pub steps: usize,
    /// Intermediate variables made for large values so far.
    pub intermediates: usize,
    /// Conditions of the if-branches being run.
    pub guards: Vec<flat::Expr>,
    /// Inside a when-statement: its actions so far, and the variables it assigns.
    pub when_actions: Option<Vec<flat::WhenAction>>,
    pub when_assigned: Option<std::collections::BTreeMap<flat::VarId, Span>>,
}

impl Lowerer<'_> {
    pub(super) fn origin(&mut self, span: Span) -> flat::Origin {
        self.origins.push(span);
        (self.origins.len() - 1) as flat::Origin
    }

    /// A scalar parameter read by name: listed once in the IR.
    pub(super) fn parameter(
        &mut self,
        name: &str,
        value: f64,
        dim: Option<spindle_components::Dimension>,
        e: &Expr,
    ) -> flat::Expr {
        if let Some(id) = self.params.get(name) {
            return flat::Expr::Param(*id);
        }
        let Some(&i) = self.scope.index.get(name) else {
            // A unit constant.
            return flat::Expr::Const(value);
        };
        let description = self.scope.entries[i].decl.description.clone();
        let origin = self.origin(e.span);
        let id = flat::ParamId(self.fm.parameters.len() as u32);
        self.fm.parameters.push(flat::Parameter {
            name: name.to_string(),
            value,
            unit: dim.map(|d| d.si_string()).unwrap_or_default(),
            description,
            origin,
        });
        self.params.insert(name.to_string(), id);
        flat::Expr::Param(id)
    }

    /// Declares the scalar variables of one declared name (`x`, or `x[1]`…`x[n]`).
    #[allow(clippy::too_many_arguments)]
    fn declare(
        &mut self,
        name: &str,
        size: Option<usize>,
        template: flat::Variable,
        starts: &[f64],
        dim: Dim,
    ) -> Vec<flat::VarId> {
        let n = size.unwrap_or(1);
        let mut ids = Vec::with_capacity(n);
        for k in 0..n {
            let id = flat::VarId(self.fm.variables.len() as u32);
            let full = match size {
                Some(_) => format!("{name}[{}]", k + 1),
                None => name.to_string(),
            };
            let start = starts.get(k).or(starts.first()).copied().or(template.start);
            self.fm.variables.push(flat::Variable {
                name: full,
                start,
                ..template.clone()
            });
            ids.push(id);
        }
        self.vars.insert(
            name.to_string(),
            VarRef {
                name: name.to_string(),
                ids: ids.clone(),
                array: size.is_some(),
                dim,
            },
        );
        ids
    }

    /// A port of a component (all its elements), as variables of the IR: an output of
    /// the component is read (an input of the IR), an input of it is determined (an
    /// output of the IR). Each element is its own scalar port, connected once.
    pub(super) fn component_port(
        &mut self,
        e: &Expr,
        component: String,
        port: &str,
    ) -> Result<VarRef, Diagnostic> {
        let ports = self.components.get(&component).cloned().unwrap_or_default();
        let Some(p) = ports.iter().find(|p| p.name == port) else {
            let names: Vec<&str> = ports.iter().map(|p| p.name.as_str()).collect();
            let help = did_you_mean(port, names.iter().copied())
                .or_else(|| Some(format!("its ports are: {}", names.join(", "))));
            return Err(self
                .sm
                .diag(e.span, format!("`{component}` has no port `{port}`"), help));
        };
        let name = format!("{component}.{port}");
        if let Some(v) = self.vars.get(&name) {
            return Ok(v.clone());
        }
        let origin = self.origin(e.span);
        let (causality, read) = if p.input {
            (Causality::Output, false)
        } else {
            (Causality::Input, true)
        };
        let template = flat::Variable {
            name: String::new(),
            ty: ScalarType::Real,
            causality,
            variability: Variability::Continuous,
            start: None,
            fixed: None,
            nominal: None,
            unit: p.unit.clone(),
            description: p.description.clone(),
            origin,
        };
        let size = (p.size > 1).then_some(p.size);
        let ids = self.declare(&name, size, template, &[], Dim::of_unit(&p.unit));
        for (k, id) in ids.iter().enumerate() {
            let var = &self.fm.variables[id.0 as usize];
            let port_name = var.name.clone();
            let other = PortRef {
                element: size.map(|_| k),
                ..p.r.clone()
            };
            let fp = flat::Port {
                name: port_name.clone(),
                elements: vec![*id],
                unit: p.unit.clone(),
                description: p.description.clone(),
                origin,
            };
            if read {
                self.fm.inputs.push(fp);
            } else {
                self.fm.outputs.push(fp);
            }
            self.links.push(Link {
                port: port_name,
                other,
                read,
                span: e.span,
            });
        }
        Ok(self.vars[&name].clone())
    }
}

impl Elaborator<'_> {
    /// Compiles the flattened equations of one model instance into a block named
    /// `name`, adds it to the assembly and connects its ports. After errors in the
    /// equations nothing is compiled, and the signals the block would have driven are
    /// not reported as unconnected.
    fn add_equation_block(
        &mut self,
        def: &ModelDef,
        name: &str,
        fm: flat::FlatModel,
        origins: &[Span],
        links: Vec<Link>,
        failed: bool,
    ) {
        let compiled = if failed || !self.compile_equations {
            None
        } else {
            match spindle_equations::compile(&fm) {
                Ok(c) => Some(c),
                Err(errors) => {
                    for e in &errors {
                        let d = self.compile_diagnostic(e, origins);
                        self.diags.push(d);
                    }
                    self.name_unconnected_connectors(&errors);
                    None
                }
            }
        };
        self.equation_models.push((name.to_string(), fm));
        let Some(compiled) = compiled else {
            for l in &links {
                self.asm.excuse(&l.other);
            }
            return;
        };
        let places: Vec<String> = origins.iter().map(|s| self.place(*s)).collect();
        let locate: spindle_equations::Locator =
            std::sync::Arc::new(move |o| places.get(o as usize).cloned().unwrap_or_default());
        let block = compiled.with_locator(locate).block();
        let tag = self.tag(def.name.span);
        let interface = block.interface().clone();
        if let Err(e) = self.asm.add_block_tagged(name, block, tag) {
            self.err(def.name.span, e.to_string(), None);
            return;
        }
        self.blocks.push(FlatBlock {
            name: name.to_string(),
            type_name: def.name.name.clone(),
            description: def.description.clone(),
            params: interface.params.values.clone(),
            specs: Vec::new(),
            inputs: interface.inputs.clone(),
            outputs: interface.outputs.clone(),
            states: interface.states.clone(),
            span: def.name.span,
            param_spans: BTreeMap::new(),
            fmu: None,
        });
        for l in links {
            let own = PortRef::new(name, &l.port);
            let (from, to) = if l.read {
                (l.other, own)
            } else {
                (own, l.other)
            };
            let tag = self.tag(l.span);
            // A refused connection is reported with the assembly's errors.
            let _ = self.asm.connect_tagged(from, to, tag);
        }
    }

    /// When the equations are too few: the connectors in no connection whose members
    /// the compiler's messages name, located where their component is declared.
    fn name_unconnected_connectors(&mut self, errors: &[spindle_equations::CompileError]) {
        let unconnected = std::mem::take(&mut self.unconnected);
        for (path, span) in unconnected {
            let named = format!("`{path}.");
            let hit = errors
                .iter()
                .any(|e| e.message.starts_with("no equation") && e.message.contains(&named));
            if hit {
                self.err(
                    span,
                    format!("connector `{path}` is connected to nothing, so no equation determines its potential"),
                    Some("connect it (a pin to a `Ground` if it is the reference)".into()),
                );
            }
        }
    }

    /// `file:line:column` of a span, for run-time messages.
    fn place(&self, span: Span) -> String {
        let d = self.sm.diag(span, "", None);
        format!("{}:{}:{}", d.file, d.line, d.column)
    }

    /// A compiler error at the first item it names; the others are listed in the help.
    fn compile_diagnostic(
        &self,
        e: &spindle_equations::CompileError,
        origins: &[Span],
    ) -> Diagnostic {
        let span_of = |o: &flat::Origin| origins.get(*o as usize).copied().unwrap_or_default();
        let at = e.origins.first().map(span_of).unwrap_or_default();
        let others: Vec<String> = e
            .origins
            .iter()
            .skip(1)
            .map(|o| {
                let s = span_of(o);
                format!("{}:{}", s.line, s.column)
            })
            .collect();
        let mut help = e.help.clone();
        if !others.is_empty() {
            let also = format!("see also line:column {}", others.join(", "));
            help = Some(match help {
                Some(h) => format!("{h}; {also}"),
                None => also,
            });
        }
        self.sm.diag(at, e.message.clone(), help)
    }
}

/// The attributes a variable declaration may carry, the first ones read here.
const VARIABLE_ATTRIBUTES: [&str; 9] = [
    "start",
    "fixed",
    "nominal",
    "unit",
    "min",
    "max",
    "displayUnit",
    "quantity",
    "stateSelect",
];

/// A variable's attributes as written.
#[derive(Default)]
struct Attributes {
    start: Vec<f64>,
    fixed: Option<bool>,
    nominal: Option<f64>,
    unit: String,
}

impl Elaborator<'_> {
    /// Flattens the equations of `def` (instantiated under `prefixes[0]`), compiles
    /// them and adds the block to the assembly, wired to the model's signals and
    /// components.
    pub(super) fn equation_block(
        &mut self,
        def: &Rc<ModelDef>,
        prefixes: &[String],
        entities: &HashMap<String, Entity>,
        scope: &mut Scope,
    ) {
        let prefix = &prefixes[0];
        let block_name = if prefix.is_empty() {
            def.name.name.clone()
        } else {
            prefix.trim_end_matches('.').to_string()
        };
        let components = self.component_ports(entities);
        let ctx = self.source_context(def);
        let functions = self.functions_for(def, &ctx);
        let mut low = Lowerer {
            sm: &self.sm,
            scope,
            fm: flat::FlatModel {
                name: def.name.name.clone(),
                description: def.description.clone(),
                ..Default::default()
            },
            origins: Vec::new(),
            vars: HashMap::new(),
            components,
            submodels: entities
                .iter()
                .filter(|(_, e)| matches!(e, Entity::Model { .. }))
                .map(|(n, _)| n.clone())
                .collect(),
            params: HashMap::new(),
            links: Vec::new(),
            errors: Vec::new(),
            functions,
            fn_ctx: vec![ctx],
            frames: Vec::new(),
            steps: 0,
            intermediates: 0,
            guards: Vec::new(),
            when_actions: None,
            when_assigned: None,
        };
        low.fm.origin = low.origin(def.name.span);
        let mut bindings = Vec::new();
        for el in &def.elements {
            match el {
                Element::Variable(v) => {
                    if let Some(b) = low.variable(v) {
                        bindings.push(b);
                    }
                }
                Element::Io(io) => low.signal(def, io, entities),
                _ => {}
            }
        }
        low.lower_model(def, &bindings);
        let Lowerer {
            fm,
            origins,
            links,
            errors,
            ..
        } = low;
        let failed = !errors.is_empty() || !scope.errors.is_empty() || self.expansion_failed;
        if failed {
            self.excuse_component_inputs(def, entities);
        }
        self.diags.extend(errors);
        let errs = std::mem::take(&mut scope.errors);
        self.diags.extend(errs);
        self.add_equation_block(def, &block_name, fm, &origins, links, failed);
    }

    /// After errors in the equations: the inputs of the components they name are not
    /// reported as unconnected as well (the equations may have been meant to drive them).
    fn excuse_component_inputs(&mut self, def: &ModelDef, entities: &HashMap<String, Entity>) {
        let names = equation_names(def);
        for (name, ent) in entities {
            let Entity::Block { names: flat, .. } = ent else {
                continue;
            };
            if !names
                .iter()
                .any(|n| n.split(['.', '[']).next() == Some(name.as_str()))
            {
                continue;
            }
            for f in flat.iter().flatten() {
                let inputs: Vec<String> = self
                    .asm
                    .block(f)
                    .map(|b| b.inputs().iter().map(|p| p.name.clone()).collect())
                    .unwrap_or_default();
                for p in inputs {
                    self.asm.excuse(&PortRef::new(f, &p));
                }
            }
        }
    }

    /// The ports of the model's components by element name.
    fn component_ports(
        &self,
        entities: &HashMap<String, Entity>,
    ) -> HashMap<String, Vec<ComponentPort>> {
        let mut out = HashMap::new();
        for (name, ent) in entities {
            let Entity::Block { names, array } = ent else {
                continue;
            };
            for (k, flat_name) in names.iter().enumerate() {
                let Some(flat_name) = flat_name else { continue };
                let Some(b) = self.asm.block(flat_name) else {
                    continue;
                };
                let key = if *array {
                    format!("{name}[{}]", k + 1)
                } else {
                    name.clone()
                };
                let port = |p: &PortSpec, input: bool| ComponentPort {
                    name: p.name.clone(),
                    size: p.size,
                    unit: p.unit.clone(),
                    description: p.description.clone(),
                    input,
                    r: PortRef::new(flat_name, &p.name),
                };
                let ports = b
                    .inputs()
                    .iter()
                    .map(|p| port(p, true))
                    .chain(b.outputs().iter().map(|p| port(p, false)))
                    .collect();
                out.insert(key, ports);
            }
        }
        out
    }
}

impl Lowerer<'_> {
    fn error(&mut self, span: Span, msg: impl Into<String>, help: Option<String>) {
        let d = self.sm.diag(span, msg, help);
        self.errors.push(d);
    }

    /// The size of a declared array (`None`: a scalar); `None` after reporting why not.
    fn size(&mut self, dims: &[Expr]) -> Option<Option<usize>> {
        let d = match dims {
            [] => return Some(None),
            [d] => d,
            [_, d, ..] => {
                self.error(
                    d.span,
                    "only one-dimensional arrays of variables are supported",
                    None,
                );
                return None;
            }
        };
        let n =
            eval(d, self.scope, self.sm).and_then(|v| as_int(self.sm, d.span, &v, "an array size"));
        match n {
            Ok(n) if (0..=MAX_INSTANCES as i64).contains(&n) => Some(Some(n as usize)),
            Ok(n) => {
                self.error(
                    d.span,
                    format!("array size {n} is out of range 0..{MAX_INSTANCES}"),
                    None,
                );
                None
            }
            Err(e) => {
                self.errors.push(e);
                None
            }
        }
    }

    /// Declares the variables of `v`; its declaration equation, if any, with its span.
    fn variable(&mut self, v: &VarDecl) -> Option<(String, Expr, Span)> {
        let size = self.size(&v.dims)?;
        let a = self.attributes(&v.attrs, v.ty);
        let ty = match v.ty {
            ParamType::Real => ScalarType::Real,
            ParamType::Integer => ScalarType::Integer,
            ParamType::Boolean => ScalarType::Boolean,
        };
        let variability = if v.discrete || ty != ScalarType::Real {
            Variability::Discrete
        } else {
            Variability::Continuous
        };
        let origin = self.origin(v.name.span);
        let template = flat::Variable {
            name: String::new(),
            ty,
            causality: Causality::Local,
            variability,
            start: None,
            fixed: a.fixed,
            nominal: a.nominal,
            unit: a.unit.clone(),
            description: v.description.clone(),
            origin,
        };
        let dim = Dim::of_unit(&a.unit);
        self.declare(&v.name.name, size, template, &a.start, dim);
        v.value.clone().map(|e| (v.name.name.clone(), e, v.span))
    }

    /// Reads the attributes of a variable: `start` (a value or one per element),
    /// `fixed`, `nominal` (SI), `unit`; `min`, `max`, … are accepted and not used.
    fn attributes(&mut self, attrs: &[Modifier], ty: ParamType) -> Attributes {
        let mut out = Attributes::default();
        for a in attrs {
            let name = a.name.name.as_str();
            if !VARIABLE_ATTRIBUTES.contains(&name) {
                self.error(
                    a.name.span,
                    format!("unknown attribute `{name}`"),
                    did_you_mean(name, VARIABLE_ATTRIBUTES),
                );
                continue;
            }
            if matches!(
                name,
                "min" | "max" | "displayUnit" | "quantity" | "stateSelect"
            ) {
                continue;
            }
            let v = match eval(&a.value, self.scope, self.sm) {
                Ok(v) => v,
                Err(d) => {
                    self.errors.push(d);
                    continue;
                }
            };
            let bad = |what: &str| format!("`{name}` must be {what}, got {}", v.shape_name());
            match (name, &v.v) {
                ("start", Val::Num(x)) => out.start = vec![*x],
                ("start", Val::Bool(b)) if ty == ParamType::Boolean => {
                    out.start = vec![if *b { 1.0 } else { 0.0 }]
                }
                ("start", Val::Vector(x)) => out.start = x.clone(),
                ("fixed", Val::Bool(b)) => out.fixed = Some(*b),
                ("nominal", Val::Num(x)) if *x > 0.0 => out.nominal = Some(*x),
                ("unit", Val::Str(s)) => match Dimension::parse(s) {
                    Ok(_) => out.unit = s.clone(),
                    Err(m) => self.error(a.value.span, m, None),
                },
                ("start", _) => self.error(a.value.span, bad("a number"), None),
                ("fixed", _) => self.error(a.value.span, bad("`true` or `false`"), None),
                ("nominal", _) => self.error(a.value.span, bad("a positive number"), None),
                _ => self.error(a.value.span, bad("a string such as \"m/s\""), None),
            }
        }
        out
    }

    /// The model's own input or output, when its equations read or determine it: a
    /// port of the equation block, wired to the model's signal of the same name.
    fn signal(&mut self, def: &ModelDef, io: &IoDecl, entities: &HashMap<String, Entity>) {
        if !equation_names(def).contains(&io.name.name) {
            return;
        }
        let Some(Entity::Io(pv)) = entities.get(&io.name.name) else {
            return;
        };
        let size = match self.size(&io.dims) {
            Some(s) => s,
            None => return,
        };
        let input = io.dir == Direction::Input;
        // An input's `start` is the value of the model's signal, not of a variable.
        let attrs: Vec<Modifier> = io
            .attrs
            .iter()
            .filter(|m| !(input && m.name.name == "start"))
            .cloned()
            .collect();
        let a = self.attributes(&attrs, ParamType::Real);
        let origin = self.origin(io.name.span);
        let template = flat::Variable {
            name: String::new(),
            ty: ScalarType::Real,
            causality: if input {
                Causality::Input
            } else {
                Causality::Output
            },
            variability: Variability::Continuous,
            start: None,
            fixed: a.fixed,
            nominal: a.nominal,
            unit: a.unit.clone(),
            description: io.description.clone(),
            origin,
        };
        let ids = self.declare(
            &io.name.name,
            size,
            template,
            &a.start,
            Dim::of_unit(&a.unit),
        );
        let port = flat::Port {
            name: io.name.name.clone(),
            elements: ids,
            unit: a.unit,
            description: io.description.clone(),
            origin,
        };
        if input {
            self.fm.inputs.push(port);
        } else {
            self.fm.outputs.push(port);
        }
        self.links.push(Link {
            port: io.name.name.clone(),
            other: pv.r.clone(),
            read: input,
            span: io.name.span,
        });
    }
}

#[cfg(test)]
#[path = "flatten_tests.rs"]
mod tests;
