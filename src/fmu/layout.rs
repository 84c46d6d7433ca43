//! The FMU's variables: which model quantities are exposed, under which names and value
//! references, and the `modelDescription.xml` built from them.
//!
//! `spindle export` and the runtime both compute the layout from the same loaded model
//! with [`variables`], so value references agree by construction; the GUID (a hash of
//! every model text, the overrides and the interface) makes the runtime refuse an FMU
//! whose resources were changed after export.

use std::collections::BTreeSet;

use spindle_components::assembly::{ParamInfo, VariableInfo};
use spindle_components::{Dimension, ParamValue};
use spindle_fmi::description::{
    Causality, CoSimulation, DefaultExperiment, Initial, ModelDescription, ModelExchange,
    ScalarVariable, UnitDefinition, Unknown, Variability, VariableType,
};

use crate::model::{Experiment, ModelParameter};

/// Everything about a model the FMU layout needs (filled from a loaded `Model`, or by
/// the runtime's built-in test model).
#[derive(Clone, Debug)]
pub struct ModelView {
    pub name: String,
    pub description: String,
    /// Top-level inputs (one scalar each) with their current values.
    pub inputs: Vec<(VariableInfo, f64)>,
    pub outputs: Vec<VariableInfo>,
    pub params: Vec<ParamInfo>,
    pub model_params: Vec<ModelParameter>,
    /// Model parameter names and block parameter paths computed from model parameters:
    /// exported as `calculatedParameter`, never set on their own.
    pub calculated: BTreeSet<String>,
    /// Model parameters declared `Integer`: exported as integer variables.
    pub integer_params: BTreeSet<String>,
    /// Continuous states with start values.
    pub states: Vec<(VariableInfo, f64)>,
    /// The declared nominal magnitude of each state (same order), exported as the
    /// `nominal` attribute.
    pub state_nominals: Vec<f64>,
    /// Number of zero crossings (Model Exchange event indicators).
    pub event_indicators: usize,
    pub experiment: Experiment,
}

/// Which groups of variables an FMU exposes (`--interface inputs,outputs`): top-level
/// inputs, top-level outputs, parameters (model and block), continuous states.
#[derive(Clone, Debug, PartialEq)]
pub struct Interface {
    pub inputs: bool,
    pub outputs: bool,
    pub parameters: bool,
    pub states: bool,
}

impl Default for Interface {
    fn default() -> Self {
        Self {
            inputs: true,
            outputs: true,
            parameters: true,
            states: true,
        }
    }
}

impl Interface {
    /// Parses `inputs,outputs,parameters,states` (empty: the default, all groups).
    pub fn parse(items: &[String]) -> Result<Self, String> {
        if items.is_empty() {
            return Ok(Self::default());
        }
        let mut i = Self {
            inputs: false,
            outputs: false,
            parameters: false,
            states: false,
        };
        for it in items {
            match it.trim() {
                "inputs" => i.inputs = true,
                "outputs" => i.outputs = true,
                "parameters" => i.parameters = true,
                "states" => i.states = true,
                "" => {}
                other => {
                    let groups = ["inputs", "outputs", "parameters", "states"];
                    return Err(match crate::lang::suggest::did_you_mean(other, groups) {
                        Some(s) => format!("--interface: unknown group `{other}` ({s})"),
                        None => format!(
                            "--interface: unknown group `{other}` (groups: inputs, outputs, parameters, states)"
                        ),
                    });
                }
            }
        }
        Ok(i)
    }
    pub fn to_items(&self) -> Vec<String> {
        [
            (self.inputs, "inputs"),
            (self.outputs, "outputs"),
            (self.parameters, "parameters"),
            (self.states, "states"),
        ]
        .iter()
        .filter(|(on, _)| *on)
        .map(|(_, s)| s.to_string())
        .collect()
    }
}

/// What a variable of the FMU maps to.
#[derive(Clone, Debug, PartialEq)]
pub enum VarKind {
    /// Top-level input `i`.
    Input(usize),
    /// Top-level output `i`.
    Output(usize),
    /// Element `element` (flat, row-major; `None` for scalars) of block parameter `index`
    /// (into `System::parameters()`).
    Param {
        index: usize,
        element: Option<usize>,
    },
    /// Element of a top-level model parameter (changing one rebuilds the model).
    ModelParam {
        index: usize,
        element: Option<usize>,
    },
    /// Continuous state `i`.
    State(usize),
    /// The time derivative of continuous state `i` (`der(name)`).
    Derivative(usize),
}

/// Scalar type of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VarType {
    Real,
    /// A whole number (a model parameter declared `Integer`): FMI 2.0 `Integer`, FMI
    /// 3.0 `Int32`.
    Integer,
    Boolean,
}

/// One scalar variable of the FMU.
#[derive(Clone, Debug, PartialEq)]
pub struct FmuVar {
    pub name: String,
    pub vr: u32,
    pub kind: VarKind,
    pub ty: VarType,
    pub unit: String,
    pub description: String,
    /// Start value (booleans as 0/1); `None` for calculated variables.
    pub start: Option<f64>,
    /// Typical magnitude, for states.
    pub nominal: Option<f64>,
    pub causality: Causality,
    pub variability: Variability,
}

impl FmuVar {
    pub fn tunable(&self) -> bool {
        self.variability == Variability::Tunable
    }
}

/// Scalars of a parameter value with their name suffixes (`""`, `[i]`, `[i,j]`).
pub fn param_elements(v: &ParamValue) -> Vec<(String, Option<usize>, f64)> {
    match v {
        ParamValue::Real(x) => vec![(String::new(), None, *x)],
        ParamValue::Bool(b) => vec![(String::new(), None, f64::from(u8::from(*b)))],
        ParamValue::Vector(xs) => xs
            .iter()
            .enumerate()
            .map(|(i, x)| (format!("[{}]", i + 1), Some(i), *x))
            .collect(),
        ParamValue::Matrix(rows) => {
            let cols = rows.first().map_or(0, Vec::len);
            rows.iter()
                .enumerate()
                .flat_map(|(i, r)| {
                    r.iter().enumerate().map(move |(j, x)| {
                        (format!("[{},{}]", i + 1, j + 1), Some(i * cols + j), *x)
                    })
                })
                .collect()
        }
    }
}

/// Reads one scalar of a parameter value.
pub fn param_element(v: &ParamValue, element: Option<usize>) -> Option<f64> {
    match (v, element) {
        (ParamValue::Real(x), None) => Some(*x),
        (ParamValue::Bool(b), None) => Some(f64::from(u8::from(*b))),
        (ParamValue::Vector(xs), Some(i)) => xs.get(i).copied(),
        (ParamValue::Matrix(rows), Some(k)) => {
            let cols = rows.first().map_or(0, Vec::len);
            if cols == 0 {
                return None;
            }
            rows.get(k / cols).and_then(|r| r.get(k % cols)).copied()
        }
        _ => None,
    }
}

/// A copy of `v` with one scalar replaced.
pub fn with_param_element(v: &ParamValue, element: Option<usize>, x: f64) -> Option<ParamValue> {
    let mut out = v.clone();
    match (&mut out, element) {
        (ParamValue::Real(r), None) => *r = x,
        (ParamValue::Bool(b), None) => *b = x != 0.0,
        (ParamValue::Vector(xs), Some(i)) => *xs.get_mut(i)? = x,
        (ParamValue::Matrix(rows), Some(k)) => {
            let cols = rows.first().map_or(0, Vec::len);
            if cols == 0 {
                return None;
            }
            *rows.get_mut(k / cols)?.get_mut(k % cols)? = x;
        }
        _ => return None,
    }
    Some(out)
}

fn is_bool(v: &ParamValue) -> bool {
    matches!(v, ParamValue::Bool(_))
}

/// `name` as an FMI structured name: unchanged when it is one, else its last part (after
/// the instance path) quoted, so that a block's internal state names (`pre(n)`,
/// `$event1`) are legal: `counter.'pre(n)'`.
pub fn structured_name(name: &str) -> String {
    if spindle_fmi::description::is_structured_name(name) {
        return name.to_string();
    }
    // the last `.` outside parentheses and brackets ends the instance path
    let mut depth = 0i32;
    let mut split = None;
    for (i, c) in name.char_indices() {
        match c {
            '(' | '[' => depth += 1,
            ')' | ']' => depth -= 1,
            '.' if depth == 0 => split = Some(i),
            _ => {}
        }
    }
    let (path, last) = match split {
        Some(i) if spindle_fmi::description::is_structured_name(&name[..i]) => {
            (&name[..=i], &name[i + 1..])
        }
        _ => ("", name),
    };
    let quoted = last.replace('\\', "\\\\").replace('\'', "\\'");
    format!("{path}'{quoted}'")
}

/// A scalar whole number that fits a 32-bit integer variable.
fn is_whole_32(v: &ParamValue) -> bool {
    matches!(v, ParamValue::Real(x) if x.fract() == 0.0 && x.abs() <= f64::from(i32::MAX))
}

/// Causality, variability and start of a parameter scalar: a value computed from model
/// parameters is a `calculatedParameter` (FMI 2.0 gives it no start value); model
/// parameters are fixed because changing one re-evaluates the model.
fn parameter_kind(
    calculated: bool,
    tunable: bool,
    start: f64,
) -> (Causality, Variability, Option<f64>) {
    match (calculated, tunable) {
        (true, _) => (Causality::CalculatedParameter, Variability::Fixed, None),
        (false, true) => (Causality::Parameter, Variability::Tunable, Some(start)),
        (false, false) => (Causality::Parameter, Variability::Fixed, Some(start)),
    }
}

/// The FMU variables of a model, value references `0, 1, 2, …` in this order: inputs,
/// outputs, model parameters, block parameters, states, the states' derivatives.
pub fn variables(view: &ModelView, iface: &Interface) -> Result<Vec<FmuVar>, String> {
    let mut vars = Vec::new();
    let mut push = |name: String,
                    kind: VarKind,
                    ty: VarType,
                    unit: &str,
                    description: &str,
                    start: Option<f64>,
                    causality: Causality,
                    variability: Variability| {
        let vr = vars.len() as u32;
        vars.push(FmuVar {
            name,
            vr,
            kind,
            ty,
            unit: unit.to_string(),
            description: description.to_string(),
            start,
            nominal: None,
            causality,
            variability,
        });
    };
    if iface.inputs {
        for (i, (v, start)) in view.inputs.iter().enumerate() {
            push(
                v.name.clone(),
                VarKind::Input(i),
                VarType::Real,
                &v.unit,
                &v.description,
                Some(*start),
                Causality::Input,
                Variability::Continuous,
            );
        }
    }
    if iface.outputs {
        for (i, v) in view.outputs.iter().enumerate() {
            push(
                v.name.clone(),
                VarKind::Output(i),
                VarType::Real,
                &v.unit,
                &v.description,
                None,
                Causality::Output,
                Variability::Continuous,
            );
        }
    }
    if iface.parameters {
        for (index, p) in view.model_params.iter().enumerate() {
            let ty = if is_bool(&p.value) {
                VarType::Boolean
            } else if view.integer_params.contains(&p.name) && is_whole_32(&p.value) {
                VarType::Integer
            } else {
                VarType::Real
            };
            let calculated = view.calculated.contains(&p.name);
            for (suffix, element, x) in param_elements(&p.value) {
                let (causality, variability, start) = parameter_kind(calculated, false, x);
                push(
                    format!("{}{suffix}", p.name),
                    VarKind::ModelParam { index, element },
                    ty,
                    &p.unit,
                    &p.description,
                    start,
                    causality,
                    variability,
                );
            }
        }
        for (index, p) in view.params.iter().enumerate() {
            let ty = if is_bool(&p.value) {
                VarType::Boolean
            } else {
                VarType::Real
            };
            let calculated = view.calculated.contains(&p.path);
            for (suffix, element, x) in param_elements(&p.value) {
                let (causality, variability, start) = parameter_kind(calculated, p.tunable, x);
                push(
                    format!("{}{suffix}", p.path),
                    VarKind::Param { index, element },
                    ty,
                    &p.unit,
                    &p.description,
                    start,
                    causality,
                    variability,
                );
            }
        }
    }
    if iface.states {
        for (i, (v, _)) in view.states.iter().enumerate() {
            push(
                structured_name(&v.name),
                VarKind::State(i),
                VarType::Real,
                &v.unit,
                &v.description,
                None,
                Causality::Local,
                Variability::Continuous,
            );
        }
        for (i, (v, _)) in view.states.iter().enumerate() {
            push(
                format!("der({})", structured_name(&v.name)),
                VarKind::Derivative(i),
                VarType::Real,
                &per_second(&v.unit),
                &format!("time derivative of {}", v.name),
                None,
                Causality::Local,
                Variability::Continuous,
            );
        }
    }
    for v in &mut vars {
        if let VarKind::State(i) = v.kind {
            v.nominal = view.state_nominals.get(i).copied();
        }
    }
    Ok(vars)
}

/// The unit of a quantity's time derivative: `m` → `m/s`, `m/s` → `m/s2`, `1` → `1/s`.
fn per_second(unit: &str) -> String {
    let u = unit.trim();
    if u.is_empty() || u == "1" {
        return "1/s".into();
    }
    let candidate = match u.split_once('/') {
        None => format!("{u}/s"),
        Some((num, "s")) => format!("{num}/s2"),
        Some((num, den)) => format!("{num}/({den}.s)"),
    };
    match Dimension::parse(&candidate) {
        Ok(_) => candidate,
        // a unit the parser does not read back: its SI form, which it does
        Err(_) => Dimension::parse(u)
            .map(|d| (d / Dimension::parse("s").expect("s is a unit")).si_string())
            .unwrap_or_default(),
    }
}

/// `UnitDefinitions` entry of a Modelica-style SI unit string; `None` for
/// dimensionless `""`/`"1"` (no unit attribute is written then).
pub fn unit_definition(unit: &str) -> Option<UnitDefinition> {
    let u = unit.trim();
    if u.is_empty() || u == "1" {
        return None;
    }
    let d = Dimension::parse(u).ok()?;
    // Dimension order: m, kg, s, A, K, mol, cd. FMI order: kg, m, s, A, K, mol, cd, rad.
    let e = d.0.map(i32::from);
    let (num, den) = match u.split_once('/') {
        Some((n, d)) => (n, d),
        None => (u, ""),
    };
    let count_rad = |s: &str| {
        s.split(['.', '*', '(', ')', ' '])
            .filter(|t| t.starts_with("rad"))
            .map(|t| t[3..].trim_start_matches('^').parse::<i32>().unwrap_or(1))
            .sum::<i32>()
    };
    let rad = count_rad(num) - count_rad(den);
    Some(UnitDefinition {
        name: u.to_string(),
        base: [e[1], e[0], e[2], e[3], e[4], e[5], e[6], rad],
        factor: 1.0,
        offset: 0.0,
    })
}

fn unit_attr(unit: &str) -> Option<String> {
    unit_definition(unit).map(|u| u.name)
}

/// A GUID from the model texts, the overrides and the interface: FNV-1a (128 bit),
/// written in the usual `{8-4-4-4-12}` form.
pub fn guid(parts: &[&str]) -> String {
    let mut h: u128 = 0x6c62272e07bb014262b821756295c58d;
    let prime: u128 = 0x0000000001000000000000000000013B;
    for p in parts {
        for b in p.as_bytes().iter().chain(&[0xff]) {
            h ^= u128::from(*b);
            h = h.wrapping_mul(prime);
        }
    }
    let s = format!("{h:032x}");
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &s[0..8],
        &s[8..12],
        &s[12..16],
        &s[16..20],
        &s[20..32]
    )
}

/// The capability flags this runtime implements.
pub fn co_simulation(model_identifier: &str) -> CoSimulation {
    let mut cs = CoSimulation::new(model_identifier);
    cs.can_handle_variable_communication_step_size = true;
    cs.can_get_and_set_fmu_state = true;
    cs.can_serialize_fmu_state = true;
    // The runtime allocates with Rust's allocator, never through the callbacks.
    cs.can_not_use_memory_management_functions = true;
    cs
}

/// Why an FMU of this model and interface cannot offer Model Exchange, or `None` when it
/// can: an importer integrating the model needs its continuous states as variables.
pub fn model_exchange_refusal(view: &ModelView, iface: &Interface) -> Option<String> {
    (!iface.states && !view.states.is_empty()).then(|| {
        format!(
            "Model Exchange needs the {} continuous states as variables, and --interface leaves out `states`; the FMU offers Co-Simulation only",
            view.states.len()
        )
    })
}

/// The Model Exchange capability flags this runtime implements. Events found by the
/// importer are classified at `fmi2NewDiscreteStates` from the indicators' signs since
/// the last event, so `fmi2CompletedIntegratorStep` is not needed; FMU states are
/// Co-Simulation only.
pub fn model_exchange(model_identifier: &str) -> ModelExchange {
    let mut me = ModelExchange::new(model_identifier);
    me.completed_integrator_step_not_needed = true;
    me.can_not_use_memory_management_functions = true;
    me
}

/// The whole `modelDescription.xml` of an FMU: Co-Simulation always, Model Exchange
/// unless [`model_exchange_refusal`] says why not (then `offer_me` is false).
pub fn model_description(
    view: &ModelView,
    vars: &[FmuVar],
    guid: &str,
    model_identifier: &str,
    offer_me: bool,
) -> ModelDescription {
    let mut md = ModelDescription::new(&view.name, guid);
    if !view.description.is_empty() {
        md.description = Some(view.description.clone());
    }
    md.generation_tool = Some(format!("Spindle {}", env!("CARGO_PKG_VERSION")));
    md.co_simulation = Some(co_simulation(model_identifier));
    if offer_me {
        md.model_exchange = Some(model_exchange(model_identifier));
        md.number_of_event_indicators = view.event_indicators;
    }
    let mut units = BTreeSet::new();
    for v in vars {
        if v.ty == VarType::Real {
            if let Some(u) = unit_definition(&v.unit) {
                if units.insert(u.name.clone()) {
                    md.unit_definitions.push(u);
                }
            }
        }
    }
    md.unit_definitions.sort_by(|a, b| a.name.cmp(&b.name));
    md.log_categories = spindle_fmi::types::LOG_CATEGORIES
        .iter()
        .map(|(n, d)| (n.to_string(), d.to_string()))
        .collect();
    let e = &view.experiment;
    md.default_experiment = Some(DefaultExperiment {
        start_time: Some(e.start),
        stop_time: Some(e.stop),
        tolerance: Some(e.tolerance),
        step_size: Some(e.interval),
    });
    md.variables = vars
        .iter()
        .map(|v| ScalarVariable {
            name: v.name.clone(),
            value_reference: v.vr,
            description: (!v.description.is_empty()).then(|| v.description.clone()),
            causality: v.causality,
            variability: v.variability,
            initial: initial_of(v.causality),
            ty: match v.ty {
                VarType::Real => VariableType::Real {
                    unit: unit_attr(&v.unit),
                    start: v.start,
                    derivative: match v.kind {
                        VarKind::Derivative(i) => state_index(vars, i),
                        _ => None,
                    },
                    nominal: v.nominal,
                },
                VarType::Integer => VariableType::Integer {
                    start: v.start.map(|x| x as i32),
                },
                VarType::Boolean => VariableType::Boolean {
                    start: v.start.map(|x| x != 0.0),
                },
            },
        })
        .collect();
    md.derivatives = vars
        .iter()
        .enumerate()
        .filter(|(_, v)| matches!(v.kind, VarKind::Derivative(_)))
        .map(|(k, _)| Unknown::new(k + 1))
        .collect();
    md.fill_model_structure();
    md
}

/// The `initial` attribute of an exported variable (FMI 2.0 and 3.0 alike): parameters
/// are exact, everything the model computes is calculated, inputs take the default.
pub fn initial_of(causality: Causality) -> Option<Initial> {
    match causality {
        Causality::Parameter => Some(Initial::Exact),
        Causality::CalculatedParameter | Causality::Output | Causality::Local => {
            Some(Initial::Calculated)
        }
        _ => None,
    }
}

/// The 1-based index among `vars` of continuous state `i`.
fn state_index(vars: &[FmuVar], i: usize) -> Option<usize> {
    vars.iter()
        .position(|v| v.kind == VarKind::State(i))
        .map(|k| k + 1)
}

/// `documentation/index.html`: the variables with units and descriptions.
pub fn documentation_html(view: &ModelView, vars: &[FmuVar], guid: &str, offer_me: bool) -> String {
    fn esc(s: &str) -> String {
        s.replace('&', "&amp;")
            .replace('<', "&lt;")
            .replace('>', "&gt;")
            .replace('"', "&quot;")
    }
    let mut h = String::new();
    h.push_str("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">");
    h.push_str(&format!("<title>{}</title>", esc(&view.name)));
    h.push_str("<style>body{font-family:sans-serif}table{border-collapse:collapse}td,th{border:1px solid #999;padding:2px 6px;text-align:left}</style></head><body>\n");
    h.push_str(&format!("<h1>{}</h1>\n", esc(&view.name)));
    if !view.description.is_empty() {
        h.push_str(&format!("<p>{}</p>\n", esc(&view.description)));
    }
    let e = &view.experiment;
    h.push_str(&format!(
        "<p>FMI 2.0 {} FMU exported by Spindle {}. GUID <code>{}</code>. Default experiment: {} s to {} s, communication step {} s, tolerance {}.</p>\n",
        if offer_me { "Model Exchange and Co-Simulation" } else { "Co-Simulation" },
        env!("CARGO_PKG_VERSION"), esc(guid), e.start, e.stop, e.interval, e.tolerance
    ));
    h.push_str("<table><tr><th>name</th><th>value reference</th><th>causality</th><th>variability</th><th>type</th><th>unit</th><th>start</th><th>description</th></tr>\n");
    for v in vars {
        let start = v.start.map_or(String::new(), |s| match v.ty {
            VarType::Boolean => (s != 0.0).to_string(),
            VarType::Real | VarType::Integer => format!("{s}"),
        });
        h.push_str(&format!(
            "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            esc(&v.name),
            v.vr,
            v.causality,
            v.variability,
            match v.ty { VarType::Real => "Real", VarType::Integer => "Integer", VarType::Boolean => "Boolean" },
            esc(&v.unit),
            esc(&start),
            esc(&v.description)
        ));
    }
    h.push_str("</table>\n</body></html>\n");
    h
}
