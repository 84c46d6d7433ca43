//! Elaboration: AST → [`FlatModel`]. Parameters are evaluated (any order, cycles
//! detected) and converted to SI against the declared units, arrays and for-loops
//! expanded, and sub-models flattened with dotted names into one `Assembly`: each block
//! instance, top-level input/output, sub-model input/output (a junction) and connect
//! statement goes to it tagged with its source span. The assembly builds every block
//! once and makes every check on parameters and connections (sizes, units, drivers,
//! unconnected inputs); its errors come back located by those tags. All errors are
//! collected, not just the first, and a failed instance causes no follow-on errors.

use std::collections::{BTreeMap, BTreeSet, HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::rc::Rc;

use spindle_components::assembly::Tag;
use spindle_components::{
    Assembly, BlockType, Dimension, ParamKind, ParamSpec, ParamValue, PortRef, PortSpec, StateSpec,
    System,
};

use super::ast::*;
use super::diagnostics::{Diagnostic, Diagnostics};
use super::eval::{self, as_int, eval, Env, Val, Value};
use super::numfmt::Num;
use super::parsed::{Found, Parsed};
use super::parser::parse_expr_file;
use super::source::{SourceMap, Span};
use super::suggest::did_you_mean;
use crate::model::{Experiment, ModelParameter, Override};

#[path = "connect.rs"]
mod connect;
#[path = "flatten.rs"]
mod flatten;
#[path = "flatten_algorithm.rs"]
mod flatten_algorithm;
#[path = "flatten_equation.rs"]
mod flatten_equation;
#[path = "flatten_expr.rs"]
mod flatten_expr;
#[path = "flatten_function.rs"]
mod flatten_function;
#[path = "flatten_units.rs"]
mod flatten_units;
#[path = "fmu_block.rs"]
mod fmu_block;
#[path = "library.rs"]
pub mod library;

/// Largest number of block instances (and of expanded connections) in one model.
pub const MAX_INSTANCES: usize = 100_000;
/// Deepest nesting of sub-models.
pub const MAX_HIERARCHY: usize = 16;
/// Deepest chain of parameter references (`a = b`, `b = c`, …).
const MAX_PARAM_CHAIN: usize = 200;

/// Where block types come from: the library, or a stand-in in tests.
pub trait Catalog {
    fn type_names(&self) -> Vec<String>;
    fn find(&self, type_name: &str) -> Option<&'static BlockType>;
}

/// The block library of `spindle-components`.
pub struct Library;

impl Catalog for Library {
    fn type_names(&self) -> Vec<String> {
        spindle_components::library::all()
            .map(|t| t.name.to_string())
            .collect()
    }
    fn find(&self, type_name: &str) -> Option<&'static BlockType> {
        spindle_components::library::find(type_name)
    }
}

/// One block instance of the flattened model.
#[derive(Clone, Debug)]
pub struct FlatBlock {
    /// Dotted, with 1-based array indices: `rotor`, `sensor[2]`, `axis.ctrl`.
    pub name: String,
    pub type_name: String,
    pub description: String,
    /// Every parameter the block was built with (defaults included).
    pub params: BTreeMap<String, ParamValue>,
    pub specs: Vec<ParamSpec>,
    pub inputs: Vec<PortSpec>,
    pub outputs: Vec<PortSpec>,
    /// The states (shown by `spindle check` for a block from outside the library).
    pub states: Vec<StateSpec>,
    pub span: Span,
    /// Where each explicitly given parameter value was written.
    pub param_spans: BTreeMap<String, Span>,
    /// The FMU file of an FMU block (`Fmi.CoSimulation`, `Fmi.ModelExchange`).
    pub fmu: Option<std::path::PathBuf>,
}

/// A top-level input or output.
#[derive(Clone, Debug)]
pub struct FlatIo {
    pub name: String,
    pub size: usize,
    pub unit: String,
    pub description: String,
    pub start: f64,
    pub span: Span,
}

/// A resolved connection between scalar slots or whole scalar ports.
#[derive(Clone, Debug)]
pub struct FlatConnection {
    pub from: PortRef,
    pub to: PortRef,
    pub span: Span,
}

/// The elaborated model and its built system.
pub struct FlatModel {
    pub name: String,
    pub description: String,
    pub experiment: Experiment,
    pub parameters: Vec<ModelParameter>,
    pub blocks: Vec<FlatBlock>,
    pub inputs: Vec<FlatIo>,
    pub outputs: Vec<FlatIo>,
    pub connections: Vec<FlatConnection>,
    pub sources: SourceMap,
    pub model_span: Span,
    /// The built system (taken by [`crate::lang::load`]).
    pub system: Option<System>,
    /// Parameters whose value is computed from top-level model parameters: model-level
    /// names (`rpmEnd = rpm`) and block parameter paths (`invMass.k` for `k = 1/m`).
    /// Setting a model parameter re-evaluates them, so they are not set on their own.
    pub calculated: BTreeSet<String>,
    /// The flattened equations of every model instance written in equations, by the
    /// name of the block they compile to.
    pub equations: Vec<(String, spindle_equations::FlatModel)>,
}

impl std::fmt::Debug for FlatModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FlatModel")
            .field("name", &self.name)
            .field("blocks", &self.blocks)
            .field("inputs", &self.inputs)
            .field("outputs", &self.outputs)
            .field("connections", &self.connections)
            .finish_non_exhaustive()
    }
}

/// Elaborates parsed text with `overrides`; models used as components are those of the
/// main file first, then those the loader found for it ([`Parsed`]). Reads no file.
pub fn elaborate(
    catalog: &dyn Catalog,
    parsed: &Parsed,
    overrides: &[Override],
) -> Result<FlatModel, Diagnostics> {
    let (mut e, main) = flatten_text(catalog, parsed, overrides, true)?;
    let (connections, system) = e.assemble();
    e.diags.retain(|d| !d.message.is_empty());
    if !e.diags.is_empty() {
        return Err(Diagnostics(e.diags));
    }
    Ok(FlatModel {
        name: main.name.name.clone(),
        description: main.description.clone(),
        experiment: e.experiment.unwrap_or(Experiment {
            start: 0.0,
            stop: 1.0,
            interval: 1.0 / 500.0,
            tolerance: 1e-6,
        }),
        parameters: e.parameters,
        blocks: e.blocks,
        inputs: e.inputs,
        outputs: e.outputs,
        connections,
        sources: e.sm,
        model_span: main.name.span,
        system,
        calculated: e.calculated,
        equations: e.equation_models,
    })
}

/// The flattened equations of every model instance written in equations in `text`
/// (by block name), before anything is compiled or built; the errors found so far.
pub fn flatten_equations(
    file_name: &str,
    text: &str,
) -> Result<Vec<(String, spindle_equations::FlatModel)>, Diagnostics> {
    let parsed = Parsed::new(file_name, text, None, &|_| None)?;
    let (mut e, _) = flatten_text(&Library, &parsed, &[], false)?;
    e.diags.retain(|d| !d.message.is_empty());
    if !e.diags.is_empty() {
        return Err(Diagnostics(e.diags));
    }
    Ok(e.equation_models)
}

/// Instantiates the main model of parsed text into an elaborator, ready to assemble.
fn flatten_text<'c>(
    catalog: &'c dyn Catalog,
    parsed: &'c Parsed,
    overrides: &[Override],
    compile_equations: bool,
) -> Result<(Elaborator<'c>, Rc<ModelDef>), Diagnostics> {
    let mut e = Elaborator {
        catalog,
        sm: parsed.sm.clone(),
        search_dir: parsed.search_dir.clone(),
        used: &parsed.used,
        models: HashMap::new(),
        missing: HashSet::new(),
        diags: Vec::new(),
        overrides: Vec::new(),
        param_paths: Vec::new(),
        asm: Assembly::new(),
        tags: Vec::new(),
        blocks: Vec::new(),
        inputs: Vec::new(),
        outputs: Vec::new(),
        parameters: Vec::new(),
        calculated: BTreeSet::new(),
        experiment: None,
        stack: Vec::new(),
        instances: 0,
        type_names: catalog.type_names(),
        equation_models: Vec::new(),
        compile_equations,
        classes: Default::default(),
        conn_cache: Default::default(),
        expansion_failed: false,
        expanded_from: Vec::new(),
        unconnected: Vec::new(),
    };
    let Some(main) = e.main_model(&parsed.main, Path::new(&parsed.file_name)) else {
        return Err(Diagnostics(e.diags));
    };
    e.parse_overrides(overrides);
    e.stack.push(main.name.name.clone());
    e.instantiate(
        &main,
        &[String::new()],
        HashMap::new(),
        &HashSet::new(),
        true,
    );
    e.report_unused_overrides();
    Ok((e, main))
}

struct OverrideEntry {
    path: String,
    expr: Expr,
    used: bool,
}

/// A named port as seen from a connect statement.
#[derive(Clone, Debug)]
struct PortView {
    name: String,
    /// `true`: data flows into it from the enclosing scope's point of view (a sink).
    sink: bool,
    /// The whole port in the assembly: a junction or a top-level input/output.
    r: PortRef,
    /// A sub-model's input or output (a junction), not a top-level one.
    junction: bool,
}

#[derive(Clone, Debug)]
enum Entity {
    /// A block instance (array: one flat name per element; `None` for an element that
    /// failed to build and whose ports are unknown).
    Block {
        names: Vec<Option<String>>,
        array: bool,
    },
    /// A sub-model instance (array: one interface per element).
    Model {
        ports: Vec<Vec<PortView>>,
        array: bool,
    },
    /// Own input or output.
    Io(PortView),
    /// A declaration that failed: references to it are silently skipped (and the
    /// other side of such a connection is excused from the unconnected check).
    Broken,
}

/// One side of a connect statement, resolved.
struct End {
    r: PortRef,
    /// Seen from the statement's scope: a sink (`Some(true)`), a source
    /// (`Some(false)`), or a block port the assembly orients (`None`).
    sink: Option<bool>,
    /// A junction: the direction depends on the scope.
    junction: bool,
    shown: String,
    /// Where the port is named.
    span: Span,
}

/// What a tag stands for: where to point, and for an instance where each given
/// parameter value was written.
pub(super) struct TagInfo {
    pub(super) span: Span,
    pub(super) params: BTreeMap<String, Span>,
}

struct Elaborator<'c> {
    catalog: &'c dyn Catalog,
    sm: SourceMap,
    /// Where FMU archives named by the model are looked for.
    search_dir: Option<PathBuf>,
    /// The models the loader found for the component types the main file does not
    /// define.
    used: &'c HashMap<String, Found>,
    models: HashMap<String, Rc<ModelDef>>,
    missing: HashSet<String>,
    diags: Vec<Diagnostic>,
    overrides: Vec<OverrideEntry>,
    param_paths: Vec<String>,
    asm: Assembly,
    /// Indexed by [`Tag`].
    tags: Vec<TagInfo>,
    blocks: Vec<FlatBlock>,
    inputs: Vec<FlatIo>,
    outputs: Vec<FlatIo>,
    parameters: Vec<ModelParameter>,
    calculated: BTreeSet<String>,
    experiment: Option<Experiment>,
    stack: Vec<String>,
    instances: usize,
    type_names: Vec<String>,
    /// The flattened equations of every model instance written in equations, by
    /// block name.
    equation_models: Vec<(String, spindle_equations::FlatModel)>,
    /// Whether flattened equations are compiled into blocks (not when only the
    /// flattening is asked for).
    compile_equations: bool,
    /// Classes by full name (library packages, nested classes).
    classes: library::ClassTable,
    /// Classes analysed for the expansion of connectors.
    conn_cache: connect::Cache,
    /// The expansion of connectors failed: its equations are not compiled.
    expansion_failed: bool,
    /// Models expanded through their connectors, with the full name of the class each
    /// came from (where the names it calls are looked up).
    expanded_from: Vec<(Rc<ModelDef>, String)>,
    /// Connectors of components that are in no connection (full name, where the
    /// component is declared): named when the equations are too few.
    unconnected: Vec<(String, Span)>,
}

// ------------------------------------------------------------------ parameter scope

#[derive(Clone, Debug)]
enum Slot {
    Pending,
    InProgress,
    Done(Value),
    Failed,
}

#[derive(Clone, Debug)]
struct ParamEntry {
    decl: ParamDecl,
    /// Value from the enclosing model's modifier.
    given: Option<Value>,
    /// Expression from `-p` (evaluated in this scope).
    overridden: Option<Expr>,
    slot: Slot,
    /// The value depends on a top-level model parameter (known once evaluated).
    from_model: bool,
}

/// The parameters of one model instance, evaluated lazily so that they may refer to
/// each other in any order.
struct Scope {
    entries: Vec<ParamEntry>,
    index: HashMap<String, usize>,
    loop_vars: Vec<(String, f64)>,
    chain: Vec<String>,
    errors: Vec<Diagnostic>,
    /// The top-level scope: its entries are the model parameters themselves.
    top: bool,
    /// Lookups so far of values that depend on model parameters; an evaluation that
    /// increases it depends on them.
    model_reads: usize,
}

/// An error already reported elsewhere (filtered out at the end).
fn silent() -> Diagnostic {
    Diagnostic {
        file: String::new(),
        line: 0,
        column: 0,
        message: String::new(),
        source_line: String::new(),
        help: None,
    }
}

impl Scope {
    fn force(&mut self, i: usize, at: Span, sm: &SourceMap) -> Result<Value, Diagnostic> {
        match &self.entries[i].slot {
            Slot::Done(v) => return Ok(v.clone()),
            Slot::Failed => return Err(silent()),
            Slot::InProgress => {
                let name = self.entries[i].decl.name.name.clone();
                let start = self.chain.iter().position(|n| *n == name).unwrap_or(0);
                let mut cycle: Vec<String> = self.chain[start..].to_vec();
                cycle.push(name.clone());
                // `rpm = 30000*rpm`: the parameter's name hides the unit constant.
                let hint = super::units::find(&name).map(|_| {
                    format!(
                        "the parameter `{name}` hides the unit `{name}` here; write the value in the parameter's own unit (e.g. `-p {name}=30000`)"
                    )
                });
                return Err(sm.diag(
                    at,
                    format!(
                        "parameter `{name}` depends on itself: {}",
                        cycle.join(" → ")
                    ),
                    hint,
                ));
            }
            Slot::Pending => {}
        }
        if self.chain.len() >= MAX_PARAM_CHAIN {
            return Err(sm.diag(at, "parameter references nested too deeply", None));
        }
        self.entries[i].slot = Slot::InProgress;
        let name = self.entries[i].decl.name.name.clone();
        self.chain.push(name);
        // Loop variables are not visible in parameter declarations.
        let saved_loops = std::mem::take(&mut self.loop_vars);
        let reads_before = self.model_reads;
        let r = self.compute(i, sm);
        self.entries[i].from_model |= self.model_reads > reads_before;
        self.loop_vars = saved_loops;
        self.chain.pop();
        match r {
            Ok(v) => {
                self.entries[i].slot = Slot::Done(v.clone());
                Ok(v)
            }
            Err(d) => {
                self.entries[i].slot = Slot::Failed;
                if !d.message.is_empty() {
                    self.errors.push(d);
                }
                Err(silent())
            }
        }
    }

    fn compute(&mut self, i: usize, sm: &SourceMap) -> Result<Value, Diagnostic> {
        let decl = self.entries[i].decl.clone();
        let mut v = if let Some(e) = self.entries[i].overridden.clone() {
            eval(&e, self, sm)?
        } else if let Some(v) = self.entries[i].given.clone() {
            v
        } else if let Some(e) = &decl.value {
            eval(e, self, sm)?
        } else {
            return Err(sm.diag(
                decl.name.span,
                format!("parameter `{}` has no value", decl.name.name),
                Some(format!(
                    "write `parameter … {} = value;` or give it with `-p`",
                    decl.name.name
                )),
            ));
        };
        // A wrong value given with `-p` is reported at the `-p`, not at the declaration.
        let vspan = self.entries[i]
            .overridden
            .as_ref()
            .or(decl.value.as_ref())
            .map(|e| e.span)
            .unwrap_or(decl.name.span);
        // Declared unit attribute.
        for a in &decl.attrs {
            match a.name.name.as_str() {
                "unit" => {
                    let Val::Str(u) = eval(&a.value, self, sm)?.v else {
                        return Err(sm.diag(a.value.span, "`unit` must be a string", None));
                    };
                    let d = Dimension::parse(&u).map_err(|m| sm.diag(a.value.span, m, None))?;
                    match v.dim {
                        Some(have) if have != d => {
                            return Err(sm.diag(
                                vspan,
                                format!(
                                    "parameter `{}`: expected {}, got {}",
                                    decl.name.name,
                                    d.describe(),
                                    have.describe()
                                ),
                                None,
                            ))
                        }
                        _ => v.dim = Some(d),
                    }
                }
                "min" | "max" | "start" | "fixed" | "quantity" | "displayUnit" => {}
                other => {
                    return Err(sm.diag(
                        a.name.span,
                        format!("unknown attribute `{other}`"),
                        did_you_mean(other, ["unit", "min", "max"]),
                    ))
                }
            }
        }
        match decl.ty {
            ParamType::Boolean => {
                if !matches!(v.v, Val::Bool(_)) {
                    return Err(sm.diag(
                        vspan,
                        format!(
                            "`{}` is Boolean but its value is {}",
                            decl.name.name,
                            v.shape_name()
                        ),
                        None,
                    ));
                }
            }
            ParamType::Integer => {
                as_int(sm, vspan, &v, &format!("`{}`", decl.name.name))?;
            }
            ParamType::Real => {
                if matches!(v.v, Val::Bool(_) | Val::Str(_)) {
                    return Err(sm.diag(
                        vspan,
                        format!(
                            "`{}` is Real but its value is {}",
                            decl.name.name,
                            v.shape_name()
                        ),
                        None,
                    ));
                }
            }
        }
        // Declared array sizes.
        let mut sizes = Vec::new();
        for d in &decl.dims {
            let dv = eval(d, self, sm)?;
            sizes.push((as_int(sm, d.span, &dv, "an array size")?, d.span));
        }
        let shape_ok = match (&v.v, sizes.as_slice()) {
            (_, []) => !matches!(v.v, Val::Vector(_) | Val::Matrix(_)) || decl.dims.is_empty(),
            (Val::Vector(x), [(n, _)]) => x.len() as i64 == *n,
            (Val::Matrix(m), [(r, _), (c, _)]) => {
                m.len() as i64 == *r && m.iter().all(|row| row.len() as i64 == *c)
            }
            _ => false,
        };
        if !shape_ok {
            let want: Vec<String> = sizes.iter().map(|(n, _)| n.to_string()).collect();
            return Err(sm.diag(
                vspan,
                format!(
                    "`{}` is declared [{}] but its value is {}",
                    decl.name.name,
                    want.join(", "),
                    v.shape_name()
                ),
                None,
            ));
        }
        Ok(v)
    }
}

impl Env for Scope {
    fn lookup(
        &mut self,
        name: &str,
        span: Span,
        sm: &SourceMap,
    ) -> Result<Option<Value>, Diagnostic> {
        if let Some((_, v)) = self.loop_vars.iter().rev().find(|(n, _)| n == name) {
            return Ok(Some(Value::num(*v, None)));
        }
        match self.index.get(name) {
            Some(&i) => {
                let v = self.force(i, span, sm)?;
                if self.top || self.entries[i].from_model {
                    self.model_reads += 1;
                }
                Ok(Some(v))
            }
            None => Ok(None),
        }
    }
    fn names(&self) -> Vec<String> {
        self.loop_vars
            .iter()
            .map(|(n, _)| n.clone())
            .chain(self.entries.iter().map(|e| e.decl.name.name.clone()))
            .collect()
    }
}

// ------------------------------------------------------------------ elaborator

/// The part of a modifier value that applies to element `k` of an array of `n`.
fn element_value(v: &Value, k: usize, n: usize, each: bool, kind: Option<ParamKind>) -> Value {
    if each {
        return v.clone();
    }
    let split = match (&v.v, kind) {
        (Val::Vector(x), Some(ParamKind::Real | ParamKind::Bool) | None) if x.len() == n => {
            Some(Val::Num(x[k]))
        }
        (Val::Matrix(m), Some(ParamKind::Vector) | None) if m.len() == n => {
            Some(Val::Vector(m[k].clone()))
        }
        _ => None,
    };
    match split {
        Some(s) => Value { v: s, dim: v.dim },
        None => v.clone(),
    }
}

impl Elaborator<'_> {
    fn err(&mut self, span: Span, msg: impl Into<String>, help: Option<String>) {
        let d = self.sm.diag(span, msg, help);
        self.diags.push(d);
    }

    fn push(&mut self, d: Diagnostic) {
        if !d.message.is_empty() {
            self.diags.push(d);
        }
    }

    /// Finds a model by name: one of the main file's, else one of the file the loader
    /// found for it (`<name>.mo` or the file named in snake case, see [`Parsed`]); every
    /// model of that file becomes known.
    fn find_model(&mut self, name: &str) -> Option<Rc<ModelDef>> {
        if let Some(m) = self.models.get(name) {
            return Some(m.clone());
        }
        if self.missing.contains(name) || name.contains('.') {
            return None;
        }
        match self.used.get(name) {
            Some(Ok(models)) => {
                for m in models {
                    self.models
                        .entry(m.name.name.clone())
                        .or_insert_with(|| Rc::new(m.clone()));
                }
            }
            Some(Err(d)) => self.diags.push(d.clone()),
            None => {}
        }
        let found = self.models.get(name).cloned();
        if found.is_none() {
            self.missing.insert(name.to_string());
        }
        found
    }

    /// Marks and returns the most specific matching `-p` override.
    fn take_override(&mut self, keys: &[String]) -> Option<Expr> {
        for k in keys {
            if let Some(o) = self.overrides.iter_mut().find(|o| o.path == *k) {
                o.used = true;
                return Some(o.expr.clone());
            }
        }
        None
    }

    fn array_sizes(&mut self, dims: &[Expr], scope: &mut Scope) -> Option<Option<usize>> {
        match dims {
            [] => Some(None),
            [d] => {
                let v = eval(d, scope, &self.sm);
                let v = match v {
                    Ok(v) => v,
                    Err(e) => {
                        self.push(e);
                        return None;
                    }
                };
                match as_int(&self.sm, d.span, &v, "an array size") {
                    Ok(n) if (0..=MAX_INSTANCES as i64).contains(&n) => Some(Some(n as usize)),
                    Ok(n) => {
                        self.err(
                            d.span,
                            format!("array size {n} is out of range 0..{MAX_INSTANCES}"),
                            None,
                        );
                        None
                    }
                    Err(e) => {
                        self.push(e);
                        None
                    }
                }
            }
            [_, d, ..] => {
                self.err(
                    d.span,
                    "only one-dimensional arrays of components and signals are supported",
                    None,
                );
                None
            }
        }
    }

    /// Instantiates `def`. `prefixes` are the dotted prefixes under which `-p` may name
    /// this instance's contents (most specific first; `[""]` at top level). Returns the
    /// instance's inputs and outputs.
    fn instantiate(
        &mut self,
        def: &Rc<ModelDef>,
        prefixes: &[String],
        given: HashMap<String, Value>,
        given_from_model: &HashSet<String>,
        top: bool,
    ) -> Vec<PortView> {
        // Connectors, `extends` and components written in the language are expanded
        // into one model written in equations first.
        let expanded = self.expand_connections(def, prefixes, &given, top);
        let def = expanded.as_ref().unwrap_or(def);
        let prefix = prefixes[0].clone();
        // Parameters.
        let mut scope = Scope {
            entries: Vec::new(),
            index: HashMap::new(),
            loop_vars: Vec::new(),
            chain: Vec::new(),
            errors: Vec::new(),
            top,
            model_reads: 0,
        };
        let mut names: HashMap<String, Span> = HashMap::new();
        for el in &def.elements {
            if let Element::Parameter(p) = el {
                if let Some(first) = names.insert(p.name.name.clone(), p.name.span) {
                    self.err(
                        p.name.span,
                        format!("`{}` is declared twice", p.name.name),
                        Some(format!("first declared on line {}", first.line)),
                    );
                    continue;
                }
                let keys: Vec<String> = prefixes
                    .iter()
                    .map(|pre| format!("{pre}{}", p.name.name))
                    .collect();
                self.param_paths.push(keys[0].clone());
                let overridden = self.take_override(&keys);
                scope.index.insert(p.name.name.clone(), scope.entries.len());
                scope.entries.push(ParamEntry {
                    decl: p.clone(),
                    given: given.get(&p.name.name).cloned(),
                    from_model: overridden.is_none() && given_from_model.contains(&p.name.name),
                    overridden,
                    slot: Slot::Pending,
                });
            }
        }
        for i in 0..scope.entries.len() {
            let span = scope.entries[i].decl.name.span;
            let r = scope.force(i, span, &self.sm);
            if let (true, Ok(v)) = (top, r) {
                let decl = &scope.entries[i].decl;
                let unit = decl
                    .attrs
                    .iter()
                    .find(|a| a.name.name == "unit")
                    .and_then(|a| match &a.value.kind {
                        ExprKind::Str(s) => Some(s.clone()),
                        _ => None,
                    })
                    .or_else(|| v.dim.map(|d| d.si_string()))
                    .unwrap_or_default();
                if scope.entries[i].from_model {
                    self.calculated.insert(decl.name.name.clone());
                }
                if let Some(value) = v.to_param() {
                    self.parameters.push(ModelParameter {
                        name: decl.name.name.clone(),
                        value,
                        unit,
                        description: decl.description.clone(),
                    });
                }
            }
        }
        let errs = std::mem::take(&mut scope.errors);
        self.diags.extend(errs);

        if top {
            self.experiment(def, &mut scope);
        }

        // Components, inputs and outputs.
        let mut entities: HashMap<String, Entity> = HashMap::new();
        let mut interface = Vec::new();
        for el in &def.elements {
            let (name, span) = match el {
                Element::Parameter(_) => continue,
                Element::Component(c) => (&c.name.name, c.name.span),
                Element::Io(io) => (&io.name.name, io.name.span),
                Element::Variable(v) => (&v.name.name, v.name.span),
            };
            if let Some(first) = names.insert(name.clone(), span) {
                self.err(
                    span,
                    format!("`{name}` is declared twice"),
                    Some(format!("first declared on line {}", first.line)),
                );
                continue;
            }
            match el {
                Element::Component(c) => {
                    let ent = self.component(c, prefixes, &mut scope);
                    entities.insert(c.name.name.clone(), ent);
                }
                Element::Io(io) => {
                    let ent = self.io(io, &prefix, top, flatten::has_equations(def), &mut scope);
                    if let Entity::Io(pv) = &ent {
                        // Seen from outside, an input is a sink and an output a source.
                        let mut outside = pv.clone();
                        outside.sink = !pv.sink;
                        interface.push(outside);
                    }
                    entities.insert(io.name.name.clone(), ent);
                }
                Element::Parameter(_) | Element::Variable(_) => {}
            }
        }
        let errs = std::mem::take(&mut scope.errors);
        self.diags.extend(errs);

        // Connections, then the model's own equations as one block.
        let mut budget = MAX_INSTANCES;
        for eq in &def.equations {
            self.equation(eq, &entities, &mut scope, &mut budget, 0);
        }
        let errs = std::mem::take(&mut scope.errors);
        self.diags.extend(errs);
        if flatten::has_equations(def) {
            self.equation_block(def, prefixes, &entities, &mut scope);
        }
        interface
    }

    fn experiment(&mut self, def: &ModelDef, scope: &mut Scope) {
        let mut x = Experiment {
            start: 0.0,
            stop: 1.0,
            interval: f64::NAN,
            tolerance: 1e-6,
        };
        let mut spans = HashMap::new();
        const KNOWN: [&str; 4] = ["StartTime", "StopTime", "Interval", "Tolerance"];
        for m in &def.experiment {
            let v = match eval(&m.value, scope, &self.sm) {
                Ok(v) => v,
                Err(d) => {
                    self.push(d);
                    continue;
                }
            };
            let name = m.name.name.as_str();
            if !KNOWN.contains(&name) {
                self.err(
                    m.name.span,
                    format!("unknown experiment setting `{name}`"),
                    did_you_mean(name, KNOWN),
                );
                continue;
            }
            let want = if name == "Tolerance" {
                Dimension::NONE
            } else {
                Dimension::TIME
            };
            let Val::Num(n) = v.v else {
                self.err(m.value.span, format!("`{name}` must be a number"), None);
                continue;
            };
            if let Some(d) = v.dim {
                if d != want {
                    self.err(
                        m.value.span,
                        format!(
                            "`{name}`: expected {}, got {}",
                            want.describe(),
                            d.describe()
                        ),
                        None,
                    );
                    continue;
                }
            }
            spans.insert(name, m.value.span);
            match name {
                "StartTime" => x.start = n,
                "StopTime" => x.stop = n,
                "Interval" => x.interval = n,
                _ => x.tolerance = n,
            }
        }
        let at = |k: &str| spans.get(k).copied().unwrap_or(def.name.span);
        if x.stop <= x.start {
            self.err(
                at("StopTime"),
                format!(
                    "StopTime ({} s) must be after StartTime ({} s)",
                    Num(x.stop),
                    Num(x.start)
                ),
                None,
            );
        }
        if x.interval.is_nan() {
            x.interval = (x.stop - x.start) / 500.0;
        } else if x.interval <= 0.0 {
            self.err(at("Interval"), "Interval must be positive", None);
        }
        if !(x.tolerance > 0.0 && x.tolerance < 1.0) {
            self.err(at("Tolerance"), "Tolerance must be between 0 and 1", None);
        }
        self.experiment = Some(x);
    }

    fn io(
        &mut self,
        io: &IoDecl,
        prefix: &str,
        top: bool,
        equations: bool,
        scope: &mut Scope,
    ) -> Entity {
        let Some(size) = self.array_sizes(&io.dims, scope) else {
            return Entity::Broken;
        };
        let mut unit = None;
        let mut start = 0.0;
        for a in &io.attrs {
            let v = match eval(&a.value, scope, &self.sm) {
                Ok(v) => v,
                Err(d) => {
                    self.push(d);
                    continue;
                }
            };
            match (a.name.name.as_str(), &v.v) {
                ("unit", Val::Str(s)) => match Dimension::parse(s) {
                    Ok(_) => unit = Some(s.clone()),
                    Err(m) => self.err(a.value.span, m, None),
                },
                ("start", Val::Num(x)) if io.dir == Direction::Input => start = *x,
                ("min" | "max" | "quantity" | "displayUnit", _) => {}
                // The attributes of an output as a variable of the model's equations.
                ("start" | "fixed" | "nominal", _) if equations => {}
                (other, _) => self.err(
                    a.name.span,
                    format!("unsupported attribute `{other}` here"),
                    did_you_mean(other, ["unit", "start"]),
                ),
            }
        }
        let n = size.unwrap_or(1);
        let flat = format!("{prefix}{}", io.name.name);
        let unit = unit.unwrap_or_default();
        let tag = Some(self.tag(io.name.span));
        let added = match (top, io.dir) {
            (false, _) => self.asm.add_junction(&flat, n, &unit, tag),
            (true, Direction::Input) => {
                self.asm
                    .add_input_tagged(&flat, n, &unit, &io.description, start, tag)
            }
            (true, Direction::Output) => {
                self.asm
                    .add_output_tagged(&flat, n, &unit, &io.description, tag)
            }
        };
        if let Err(e) = added {
            self.err(io.name.span, e.to_string(), None);
            return Entity::Broken;
        }
        if top {
            let f = FlatIo {
                name: flat.clone(),
                size: n,
                unit,
                description: io.description.clone(),
                start,
                span: io.name.span,
            };
            match io.dir {
                Direction::Input => self.inputs.push(f),
                Direction::Output => self.outputs.push(f),
            }
        }
        Entity::Io(PortView {
            name: io.name.name.clone(),
            // Inside the model, its own input is read (a source), its output written.
            sink: io.dir == Direction::Output,
            r: PortRef::top(&flat),
            junction: !top,
        })
    }

    fn component(&mut self, c: &ComponentDecl, prefixes: &[String], scope: &mut Scope) -> Entity {
        let Some(size) = self.array_sizes(&c.dims, scope) else {
            return Entity::Broken;
        };
        let n = size.unwrap_or(1);
        if self.instances + n > MAX_INSTANCES {
            self.err(
                c.name.span,
                format!("more than {MAX_INSTANCES} component instances"),
                None,
            );
            return Entity::Broken;
        }
        self.instances += n;
        // Modifier values, evaluated in the enclosing scope.
        let mut mods: Vec<(Modifier, Value)> = Vec::new();
        let mut mods_from_model = HashSet::new();
        for m in &c.mods {
            if mods.iter().any(|(x, _)| x.name.name == m.name.name) {
                self.err(
                    m.name.span,
                    format!("`{}` is given twice", m.name.name),
                    None,
                );
                continue;
            }
            let reads_before = scope.model_reads;
            let value = eval(&m.value, scope, &self.sm);
            if scope.model_reads > reads_before {
                mods_from_model.insert(m.name.name.clone());
            }
            match value {
                Ok(v) => mods.push((m.clone(), v)),
                Err(d) => {
                    self.push(d);
                    // Keep the name so that it is not reported as missing.
                    mods.push((m.clone(), Value::num(f64::NAN, None)));
                }
            }
        }
        let errs = std::mem::take(&mut scope.errors);
        self.diags.extend(errs);
        let tname = c.type_name.name.clone();
        if let Some(class) = Self::fmu_class(&tname) {
            return self.fmu_instance(c, prefixes, &mods, size, scope, class);
        }
        if let Some(ty) = self.catalog.find(&tname) {
            let ent = self.block_instances(c, prefixes, ty, &mods, size, scope);
            self.mark_calculated(c, prefixes, size, &mods_from_model);
            return ent;
        }
        if let Some(def) = self.find_model(&tname) {
            return self.sub_instances(c, prefixes, &def, &mods, &mods_from_model, size);
        }
        let mut cands = self.type_names.clone();
        cands.push(crate::fmu_import::block::CO_SIMULATION.to_string());
        cands.push(crate::fmu_import::me_block::MODEL_EXCHANGE.to_string());
        cands.extend(self.models.keys().cloned());
        let help = did_you_mean(&tname, cands.iter().map(String::as_str)).or_else(|| {
            Some("`spindle blocks` lists the library; a model `X` is looked for in this file and in `X.mo` next to it".into())
        });
        self.err(
            c.type_name.span,
            format!("unknown block type `{tname}`"),
            help,
        );
        Entity::Broken
    }

    /// Records the block parameters of `c` given by a modifier that reads model
    /// parameters (a `-p` override of the block parameter itself is its own value).
    fn mark_calculated(
        &mut self,
        c: &ComponentDecl,
        prefixes: &[String],
        size: Option<usize>,
        mods_from_model: &HashSet<String>,
    ) {
        for k in 0..size.unwrap_or(1) {
            let keys = Self::instance_keys(prefixes, &c.name.name, size.map(|_| k));
            for m in mods_from_model {
                let paths: Vec<String> = keys.iter().map(|i| format!("{i}.{m}")).collect();
                if !self.overrides.iter().any(|o| paths.contains(&o.path)) {
                    self.calculated.insert(paths[0].clone());
                }
            }
        }
    }

    fn instance_keys(prefixes: &[String], name: &str, idx: Option<usize>) -> Vec<String> {
        let mut keys = Vec::new();
        for p in prefixes {
            if let Some(k) = idx {
                keys.push(format!("{p}{name}[{}]", k + 1));
            }
            keys.push(format!("{p}{name}"));
        }
        keys
    }

    #[allow(clippy::too_many_arguments)]
    fn block_instances(
        &mut self,
        c: &ComponentDecl,
        prefixes: &[String],
        ty: &'static BlockType,
        mods: &[(Modifier, Value)],
        size: Option<usize>,
        scope: &mut Scope,
    ) -> Entity {
        let specs = (ty.params)();
        let n = size.unwrap_or(1);
        let mut names = Vec::new();
        for k in 0..n {
            let idx = size.map(|_| k);
            let inst_keys = Self::instance_keys(prefixes, &c.name.name, idx);
            let flat = inst_keys[0].clone();
            let tag = self.tag(c.name.span);
            let mut given = BTreeMap::new();
            // Parameters whose value was rejected here (already reported).
            let mut refused: Vec<String> = Vec::new();
            for spec in &specs {
                self.param_paths.push(format!("{flat}.{}", spec.name));
                let keys: Vec<String> = inst_keys
                    .iter()
                    .map(|i| format!("{i}.{}", spec.name))
                    .collect();
                let Some((value, span)) = self.given_value(spec, &keys, mods, k, size, scope)
                else {
                    continue;
                };
                match value.and_then(|v| self.convert_param(&flat, ty.name, spec, &v, span)) {
                    Ok(p) => {
                        given.insert(spec.name.to_string(), p);
                        self.tags[tag.0 as usize]
                            .params
                            .insert(spec.name.to_string(), span);
                    }
                    Err(d) => {
                        self.push(d);
                        refused.push(spec.name.to_string());
                    }
                }
            }
            // Names the type does not declare: the assembly reports them (once, for the
            // first element of an array).
            for (m, v) in mods.iter().filter(|_| k == 0) {
                if specs.iter().all(|s| s.name != m.name.name) {
                    if let Some(p) = v.to_param() {
                        given.insert(m.name.name.clone(), p);
                        self.tags[tag.0 as usize]
                            .params
                            .insert(m.name.name.clone(), m.name.span);
                    }
                }
            }
            let built = self.asm.add_tagged(&flat, ty, given, &refused, tag).is_ok();
            let Some(block) = self.asm.block(&flat) else {
                names.push(None);
                continue;
            };
            names.push(Some(flat.clone()));
            if built {
                self.blocks.push(FlatBlock {
                    name: flat,
                    type_name: ty.name.to_string(),
                    description: c.description.clone(),
                    params: block.params().values.clone(),
                    specs: specs.clone(),
                    inputs: block.inputs().to_vec(),
                    outputs: block.outputs().to_vec(),
                    states: block.states().to_vec(),
                    span: c.name.span,
                    param_spans: self.tags[tag.0 as usize].params.clone(),
                    fmu: None,
                });
            }
        }
        Entity::Block {
            names,
            array: size.is_some(),
        }
    }

    /// The value given for one parameter of element `k` (from `-p`, else a modifier)
    /// and where it was written; `None` when none is given, `Some((Err, _))` when it
    /// failed to evaluate (reported).
    fn given_value(
        &mut self,
        spec: &ParamSpec,
        keys: &[String],
        mods: &[(Modifier, Value)],
        k: usize,
        size: Option<usize>,
        scope: &mut Scope,
    ) -> Option<(Result<Value, Diagnostic>, Span)> {
        if let Some(e) = self.take_override(keys) {
            // Evaluated in the enclosing model's scope.
            let v = eval(&e, scope, &self.sm);
            let errs = std::mem::take(&mut scope.errors);
            self.diags.extend(errs);
            return Some((v, e.span));
        }
        let (m, v) = mods.iter().find(|(m, _)| m.name.name == spec.name)?;
        if matches!(v.v, Val::Num(x) if x.is_nan()) {
            // Failed to evaluate: already reported.
            return Some((Err(silent()), m.value.span));
        }
        let n = size.unwrap_or(1);
        let each = m.each || size.is_none();
        Some((
            Ok(element_value(v, k, n, each, Some(spec.kind))),
            m.value.span,
        ))
    }

    /// The SI value of a parameter in the shape its declaration asks for; a value with
    /// a dimension must have the declared one. (Ranges are checked by the assembly.)
    fn convert_param(
        &self,
        inst: &str,
        type_name: &str,
        spec: &ParamSpec,
        v: &Value,
        span: Span,
    ) -> Result<ParamValue, Diagnostic> {
        let what = format!("parameter `{}` of `{inst}`", spec.name);
        let shape_err = |want: &str| {
            self.sm.diag(
                span,
                format!("{what}: expected {want}, got {}", v.shape_name()),
                None,
            )
        };
        let pv = match (spec.kind, &v.v) {
            (ParamKind::Real, Val::Num(x)) => ParamValue::Real(*x),
            (ParamKind::Bool, Val::Bool(b)) => ParamValue::Bool(*b),
            (ParamKind::Vector, Val::Vector(x)) => ParamValue::Vector(x.clone()),
            (ParamKind::Vector, Val::Matrix(m)) if m.len() == 1 => ParamValue::Vector(m[0].clone()),
            (ParamKind::Vector, Val::Matrix(m)) if m.iter().all(|r| r.len() == 1) => {
                ParamValue::Vector(m.iter().map(|r| r[0]).collect())
            }
            (ParamKind::Matrix, Val::Matrix(m)) => ParamValue::Matrix(m.clone()),
            (ParamKind::Real, _) => return Err(shape_err("a number")),
            (ParamKind::Bool, _) => return Err(shape_err("`true` or `false`")),
            (ParamKind::Vector, _) => {
                let mut d = shape_err("a vector such as `{1, 2}`");
                if matches!(v.v, Val::Num(_)) {
                    d.help = Some("write a one-element vector as `{x}`".into());
                }
                return Err(d);
            }
            (ParamKind::Matrix, _) => {
                let mut d = shape_err("a matrix such as `[1, 2; 3, 4]`");
                if matches!(v.v, Val::Vector(_)) {
                    d.help = Some("write a row as `[1, 2]` and a column as `[1; 2]`".into());
                }
                return Err(d);
            }
        };
        if spec.kind == ParamKind::Bool {
            return Ok(pv);
        }
        // An empty declared unit means "unspecified": not dimension-checked.
        let declared = (!spec.unit.trim().is_empty())
            .then(|| Dimension::parse(spec.unit).ok())
            .flatten();
        match (v.dim, declared) {
            (Some(have), Some(want)) if have != want => Err(self.sm.diag(
                span,
                format!(
                    "{what} ({type_name}): expected {}, got {}",
                    want.describe(),
                    have.describe()
                ),
                Some(format!(
                    "`{}` is in {}; a plain number is taken as SI",
                    spec.name, spec.unit
                )),
            )),
            _ => Ok(pv),
        }
    }

    fn sub_instances(
        &mut self,
        c: &ComponentDecl,
        prefixes: &[String],
        def: &Rc<ModelDef>,
        mods: &[(Modifier, Value)],
        mods_from_model: &HashSet<String>,
        size: Option<usize>,
    ) -> Entity {
        let pnames: Vec<String> = def
            .elements
            .iter()
            .filter_map(|e| match e {
                Element::Parameter(p) => Some(p.name.name.clone()),
                _ => None,
            })
            .collect();
        for (m, _) in mods {
            if !pnames.contains(&m.name.name) {
                let help = did_you_mean(&m.name.name, pnames.iter().map(String::as_str));
                self.err(
                    m.name.span,
                    format!(
                        "model `{}` has no parameter `{}`",
                        def.name.name, m.name.name
                    ),
                    help,
                );
            }
        }
        if self.stack.contains(&def.name.name) {
            self.err(
                c.type_name.span,
                format!(
                    "model `{}` contains itself ({} → {})",
                    def.name.name,
                    self.stack.join(" → "),
                    def.name.name
                ),
                None,
            );
            return Entity::Broken;
        }
        if self.stack.len() >= MAX_HIERARCHY {
            self.err(
                c.type_name.span,
                format!("models nested more than {MAX_HIERARCHY} deep"),
                None,
            );
            return Entity::Broken;
        }
        let n = size.unwrap_or(1);
        let mut all = Vec::new();
        self.stack.push(def.name.name.clone());
        for k in 0..n {
            let idx = size.map(|_| k);
            let keys = Self::instance_keys(prefixes, &c.name.name, idx);
            let sub_prefixes: Vec<String> = keys.iter().map(|k| format!("{k}.")).collect();
            let mut given = HashMap::new();
            for (m, v) in mods {
                if matches!(v.v, Val::Num(x) if x.is_nan()) {
                    continue;
                }
                given.insert(
                    m.name.name.clone(),
                    element_value(v, k, n, m.each || size.is_none(), None),
                );
            }
            let before = self.diags.len();
            let ports = self.instantiate(def, &sub_prefixes, given, mods_from_model, false);
            // Errors inside a sub-model also point at the instance that uses it.
            for d in &mut self.diags[before..] {
                if d.help.is_none() && !d.message.is_empty() {
                    d.help = Some(format!(
                        "in `{}` (model `{}`, line {})",
                        keys[0], def.name.name, c.name.span.line
                    ));
                }
            }
            all.push(ports);
        }
        self.stack.pop();
        Entity::Model {
            ports: all,
            array: size.is_some(),
        }
    }

    fn equation(
        &mut self,
        eq: &Equation,
        entities: &HashMap<String, Entity>,
        scope: &mut Scope,
        budget: &mut usize,
        depth: usize,
    ) {
        match eq {
            Equation::Connect { a, b, span } => {
                if *budget == 0 {
                    return;
                }
                *budget -= 1;
                if *budget == 0 {
                    self.err(
                        *span,
                        format!("more than {MAX_INSTANCES} connections"),
                        None,
                    );
                    return;
                }
                let ra = self.endpoint(a, entities, scope);
                let rb = self.endpoint(b, entities, scope);
                match (ra, rb) {
                    (Some(x), Some(y)) => self.connect(x, y, b.span, *span),
                    // The failed side is reported (or belongs to a failed declaration):
                    // the side that resolved must not be reported as unconnected too.
                    (Some(x), None) | (None, Some(x)) => self.asm.excuse(&x.r),
                    (None, None) => {}
                }
            }
            Equation::For {
                var,
                range,
                body,
                span,
            } => {
                if depth > super::parser::MAX_DEPTH {
                    self.err(*span, "for-loops nested too deeply", None);
                    return;
                }
                let vals = flatten::loop_values(range, scope, &self.sm);
                let vals = match vals {
                    Ok(v) => v,
                    Err(d) => {
                        self.push(d);
                        return;
                    }
                };
                if !body.iter().any(flatten::holds_connect) {
                    // Equations only: expanded with the model's equations.
                    return;
                }
                for x in vals {
                    if *budget == 0 {
                        return;
                    }
                    scope.loop_vars.push((var.name.clone(), x));
                    for e in body {
                        self.equation(e, entities, scope, budget, depth + 1);
                    }
                    scope.loop_vars.pop();
                }
            }
            // The model's own equations: see `flatten`.
            Equation::Simple { .. }
            | Equation::Call { .. }
            | Equation::If { .. }
            | Equation::When { .. } => {}
        }
    }

    fn index_of(&mut self, e: &Expr, scope: &mut Scope, len: usize, what: &str) -> Option<usize> {
        let v = match eval(e, scope, &self.sm) {
            Ok(v) => v,
            Err(d) => {
                self.push(d);
                return None;
            }
        };
        match as_int(&self.sm, e.span, &v, "an index") {
            Ok(i) if i >= 1 && i as usize <= len => Some(i as usize - 1),
            Ok(i) => {
                self.err(
                    e.span,
                    format!("index {i} is out of range for `{what}` (1..{len})"),
                    None,
                );
                None
            }
            Err(d) => {
                self.push(d);
                None
            }
        }
    }

    /// Evaluates a 1-based subscript; the upper bound is checked by whoever knows the
    /// size (the assembly for ports).
    fn subscript(&mut self, e: &Expr, scope: &mut Scope, what: &str) -> Option<usize> {
        let v = match eval(e, scope, &self.sm) {
            Ok(v) => v,
            Err(d) => {
                self.push(d);
                return None;
            }
        };
        match as_int(&self.sm, e.span, &v, "an index") {
            Ok(i) if i >= 1 => Some(i as usize - 1),
            Ok(i) => {
                self.err(
                    e.span,
                    format!("index {i} is out of range for `{what}` (indices start at 1)"),
                    None,
                );
                None
            }
            Err(d) => {
                self.push(d);
                None
            }
        }
    }

    /// Which element of a (possibly array) instance a reference names.
    fn element_of(
        &mut self,
        head: &RefPart,
        array: bool,
        len: usize,
        scope: &mut Scope,
    ) -> Option<usize> {
        let name = &head.name.name;
        match (array, head.subs.as_slice()) {
            (true, [i]) => self.index_of(i, scope, len, name),
            (false, []) => Some(0),
            (true, []) => {
                self.err(
                    head.name.span,
                    format!("`{name}` is an array: write `{name}[i]`"),
                    None,
                );
                None
            }
            (true, _) | (false, _) => {
                self.err(
                    head.name.span,
                    format!("wrong subscripts on `{name}`"),
                    None,
                );
                None
            }
        }
    }

    /// The `.port` part of a reference to a sub-model instance.
    fn port_part<'r>(&mut self, r: &'r CompRef, ports: &[&str]) -> Option<&'r RefPart> {
        let head = &r.parts[0];
        let Some(part) = r.parts.get(1) else {
            self.err(
                r.span,
                format!("connect needs a port: `{}.<port>`", head.name.name),
                Some(format!("its ports are: {}", ports.join(", "))),
            );
            return None;
        };
        (!self.too_deep(r)).then_some(part)
    }

    /// Reports a reference more than one level into an instance.
    fn too_deep(&mut self, r: &CompRef) -> bool {
        let Some(p) = r.parts.get(2) else {
            return false;
        };
        self.err(
            p.name.span,
            "only ports of direct components can be connected; give the sub-model an input or output",
            None,
        );
        true
    }

    /// Resolves one side of a connect to a port of the assembly; `None` after
    /// reporting an error (or for a failed declaration, reported already).
    fn endpoint(
        &mut self,
        r: &CompRef,
        entities: &HashMap<String, Entity>,
        scope: &mut Scope,
    ) -> Option<End> {
        let head = &r.parts[0];
        let Some(ent) = entities.get(&head.name.name) else {
            let is_param = scope.index.contains_key(&head.name.name);
            let help = if is_param {
                Some(format!(
                    "`{}` is a parameter; connect ports such as `block.y`",
                    head.name.name
                ))
            } else {
                did_you_mean(&head.name.name, entities.keys().map(String::as_str))
            };
            self.err(
                head.name.span,
                format!("unknown component `{}`", head.name.name),
                help,
            );
            return None;
        };
        let shown_at = |k: usize, array: bool, port: &str| {
            if array {
                format!("{}[{}].{port}", head.name.name, k + 1)
            } else {
                format!("{}.{port}", head.name.name)
            }
        };
        match ent {
            Entity::Broken => None,
            Entity::Io(pv) => {
                if r.parts.len() > 1 {
                    self.err(
                        r.parts[1].name.span,
                        format!("`{}` is a signal and has no ports", head.name.name),
                        None,
                    );
                    return None;
                }
                let end = End {
                    r: pv.r.clone(),
                    sink: Some(pv.sink),
                    junction: pv.junction,
                    shown: head.name.name.clone(),
                    span: head.name.span,
                };
                self.select(end, &head.subs, scope, head.name.span)
            }
            Entity::Block { names, array } => {
                let k = self.element_of(head, *array, names.len(), scope)?;
                let flat = names[k].clone()?;
                let Some(part) = r.parts.get(1) else {
                    // The assembly explains that a block is connected through a port.
                    return Some(End {
                        r: PortRef::top(&flat),
                        sink: None,
                        junction: false,
                        shown: flat,
                        span: head.name.span,
                    });
                };
                if self.too_deep(r) {
                    return None;
                }
                let port = &part.name.name;
                let sink = self.asm.block(&flat).and_then(|b| {
                    if b.inputs().iter().any(|p| &p.name == port) {
                        Some(true)
                    } else if b.outputs().iter().any(|p| &p.name == port) {
                        Some(false)
                    } else {
                        None
                    }
                });
                let end = End {
                    r: PortRef::new(&flat, port),
                    sink,
                    junction: false,
                    shown: shown_at(k, *array, port),
                    span: part.name.span,
                };
                self.select(end, &part.subs, scope, part.name.span)
            }
            Entity::Model { ports, array } => {
                let k = self.element_of(head, *array, ports.len(), scope)?;
                let inst_ports = &ports[k];
                let names: Vec<&str> = inst_ports.iter().map(|p| p.name.as_str()).collect();
                let part = self.port_part(r, &names)?;
                let Some(pv) = inst_ports.iter().find(|p| p.name == part.name.name) else {
                    // The port that was probably meant is not reported as unconnected.
                    let guess = super::suggest::nearest(&part.name.name, names.iter().copied());
                    if let Some(pv) = inst_ports.iter().find(|p| Some(&p.name) == guess.as_ref()) {
                        self.asm.excuse(&pv.r);
                    }
                    let help = did_you_mean(&part.name.name, names.iter().copied())
                        .or_else(|| Some(format!("its ports are: {}", names.join(", "))));
                    self.err(
                        part.name.span,
                        format!("`{}` has no port `{}`", head.name.name, part.name.name),
                        help,
                    );
                    return None;
                };
                let end = End {
                    r: pv.r.clone(),
                    sink: Some(pv.sink),
                    junction: pv.junction,
                    shown: shown_at(k, *array, &pv.name),
                    span: part.name.span,
                };
                self.select(end, &part.subs, scope, part.name.span)
            }
        }
    }

    fn select(&mut self, end: End, subs: &[Expr], scope: &mut Scope, span: Span) -> Option<End> {
        match subs {
            [] => Some(end),
            [i] => {
                let k = self.subscript(i, scope, &end.shown)?;
                Some(End {
                    r: PortRef {
                        element: Some(k),
                        ..end.r
                    },
                    shown: format!("{}[{}]", end.shown, k + 1),
                    ..end
                })
            }
            _ => {
                self.err(span, format!("`{}` takes one subscript", end.shown), None);
                None
            }
        }
    }

    /// Hands a connection to the assembly, which checks it. Across the boundary of a
    /// sub-model only the statement's scope tells which side is the source, so the
    /// direction is checked here when a junction is involved.
    fn connect(&mut self, a: End, b: End, at_b: Span, span: Span) {
        let (from, to) = if a.junction || b.junction {
            match (a.sink, b.sink) {
                (Some(x), Some(y)) if x == y => {
                    let what = if x { "inputs" } else { "outputs" };
                    self.err(
                        at_b,
                        format!("cannot connect two {what}: `{}` and `{}`", a.shown, b.shown),
                        Some(
                            "connect an output (or a model input) to an input (or a model output)"
                                .into(),
                        ),
                    );
                    self.asm.excuse(&a.r);
                    self.asm.excuse(&b.r);
                    return;
                }
                (Some(true), _) | (_, Some(false)) => (b, a),
                _ => (a, b),
            }
        } else {
            (a, b)
        };
        let tag = self.tag(span);
        // Errors about one side (an unknown port, an index out of range) point at it.
        for end in [&from, &to] {
            let whole = PortRef {
                element: None,
                ..end.r.clone()
            };
            let info = &mut self.tags[tag.0 as usize].params;
            info.insert(end.r.to_string(), end.span);
            info.entry(whole.to_string()).or_insert(end.span);
        }
        // A refused connection is kept by the assembly and reported with its errors.
        let _ = self.asm.connect_tagged(from.r, to.r, tag);
    }
}

impl Elaborator<'_> {
    /// Registers the models of the main file; the main model is the one named like the
    /// file, else the first.
    fn main_model(&mut self, ast: &FileAst, path: &Path) -> Option<Rc<ModelDef>> {
        let stem = path
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("")
            .to_string();
        let mut main = None;
        for m in &ast.models {
            if self.models.contains_key(&m.name.name) {
                self.err(
                    m.name.span,
                    format!("model `{}` is defined twice in this file", m.name.name),
                    None,
                );
                continue;
            }
            let rc = Rc::new(m.clone());
            if m.kind == ClassKind::Function {
                // A function of the file is called by its models, not run.
            } else if m.name.name == stem
                || main.is_none()
                || !ast.models.iter().any(|x| x.name.name == stem)
            {
                main = Some(rc.clone());
            }
            self.models.insert(m.name.name.clone(), rc);
        }
        // A file of functions only: reported as not runnable.
        main.or_else(|| {
            let last = ast.models.last()?;
            self.models.get(&last.name.name).cloned()
        })
    }

    fn parse_overrides(&mut self, overrides: &[Override]) {
        for o in overrides {
            let name = format!("-p {}", o.name);
            let f = self.sm.add(&name, &o.expr, None);
            match parse_expr_file(&self.sm, f) {
                Ok(expr) => self.overrides.push(OverrideEntry {
                    path: o.name.trim().to_string(),
                    expr,
                    used: false,
                }),
                Err(d) => self.diags.push(d),
            }
        }
    }

    fn report_unused_overrides(&mut self) {
        let unused: Vec<(String, Span)> = self
            .overrides
            .iter()
            .filter(|o| !o.used)
            .map(|o| (o.path.clone(), o.expr.span))
            .collect();
        for (path, span) in unused {
            let help = did_you_mean(&path, self.param_paths.iter().map(String::as_str))
                .or_else(|| Some(self.parameters_listed()));
            self.err(
                span,
                format!("`-p {path}`: the model has no parameter `{path}`"),
                help,
            );
        }
    }

    /// What exists when no name is close: the model's own parameters (not those of its
    /// blocks, which may be hundreds), and where to find the rest.
    fn parameters_listed(&self) -> String {
        let own: Vec<&str> = self
            .param_paths
            .iter()
            .map(String::as_str)
            .filter(|p| !p.contains('.'))
            .collect();
        match own.len() {
            0 => "`spindle check` lists the parameters of its blocks".to_string(),
            n if n <= 40 => format!(
                "the model's parameters are {}; `spindle check` lists those of its blocks",
                own.join(", ")
            ),
            _ => "`spindle check` lists the parameters".to_string(),
        }
    }

    /// A new tag for an item written at `span`.
    fn tag(&mut self, span: Span) -> Tag {
        self.tags.push(TagInfo {
            span,
            params: BTreeMap::new(),
        });
        Tag(self.tags.len() as u64 - 1)
    }

    /// The flattened connections, and the built system when the model has no errors;
    /// otherwise the assembly's errors join the others.
    fn assemble(&mut self) -> (Vec<FlatConnection>, Option<System>) {
        self.asm.infer_units();
        for io in self.inputs.iter_mut().chain(self.outputs.iter_mut()) {
            if let Some(u) = self.asm.top_unit(&io.name) {
                io.unit = u.to_string();
            }
        }
        let mut connections: Vec<FlatConnection> = self
            .asm
            .flat_connections()
            .into_iter()
            .map(|(from, to, tag)| FlatConnection {
                from,
                to,
                span: self.span_of_tag(tag),
            })
            .collect();
        connections.sort_by_key(|c| (c.span.file, c.span.start));
        let asm = std::mem::take(&mut self.asm);
        let errors = if self.diags.iter().any(|d| !d.message.is_empty()) {
            asm.check()
        } else {
            match asm.build_tagged() {
                Ok(system) => return (connections, Some(system)),
                Err(errors) => errors,
            }
        };
        for e in &errors {
            let d = super::build::diagnostic(&self.sm, e, |t| self.tag_info(t));
            self.diags.push(d);
        }
        (connections, None)
    }

    fn tag_info(&self, tag: Option<Tag>) -> Option<&TagInfo> {
        tag.and_then(|t| self.tags.get(t.0 as usize))
    }

    fn span_of_tag(&self, tag: Option<Tag>) -> Span {
        self.tag_info(tag).map(|t| t.span).unwrap_or_default()
    }
}

#[cfg(test)]
#[path = "elaborate_tests.rs"]
mod tests;
