//! `modelDescription.xml` of FMI 2.0: a data model and its checks (here), a writer
//! (`description/writer.rs`, quick-xml) and a reader (`description/reader.rs`).
//!
//! Modelled: `ModelExchange`, `CoSimulation`,
//! `UnitDefinitions`, `TypeDefinitions` (`SimpleType`s), `LogCategories`, `DefaultExperiment`,
//! `ModelVariables` (Real, Integer, Boolean, String) and `ModelStructure` (`Outputs`,
//! `Derivatives`, `InitialUnknowns`).
//! The reader resolves each variable's `declaredType`: a Real variable without its own
//! `unit` or `nominal` takes the type's (FMI 2.0: the variable's attributes override the
//! type's), so consumers see the effective values.
//! [`ModelDescription::check`] applies the standard's consistency rules so that an
//! exporter finds its own mistakes before an importer does.

use std::collections::{BTreeSet, HashMap, HashSet};
use std::fmt;

use quick_xml::events::BytesStart;

mod reader;
mod writer;

/// `causality` of a scalar variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
    Independent,
}

/// `variability` of a scalar variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

/// `initial` of a scalar variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

macro_rules! str_enum {
    ($t:ty { $($v:ident => $s:literal),* $(,)? }) => {
        impl $t {
            pub fn as_str(self) -> &'static str {
                match self { $(Self::$v => $s),* }
            }
            pub fn parse(s: &str) -> Option<Self> {
                match s { $($s => Some(Self::$v),)* _ => None }
            }
        }
        impl fmt::Display for $t {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(self.as_str())
            }
        }
    };
}

str_enum!(Causality {
    Parameter => "parameter",
    CalculatedParameter => "calculatedParameter",
    Input => "input",
    Output => "output",
    Local => "local",
    Independent => "independent",
});
str_enum!(Variability {
    Constant => "constant",
    Fixed => "fixed",
    Tunable => "tunable",
    Discrete => "discrete",
    Continuous => "continuous",
});
str_enum!(Initial {
    Exact => "exact",
    Approx => "approx",
    Calculated => "calculated",
});

/// The type element of a scalar variable, with its type-specific attributes.
#[derive(Clone, Debug, PartialEq)]
pub enum VariableType {
    Real {
        /// The variable's own unit, else (when read) that of its `declaredType`.
        unit: Option<String>,
        start: Option<f64>,
        /// 1-based index of the state this variable is the derivative of.
        derivative: Option<usize>,
        /// Typical magnitude (positive): importers scale tolerances and iteration
        /// variables by it. The variable's own, else (when read) its `declaredType`'s.
        nominal: Option<f64>,
    },
    Integer {
        start: Option<i32>,
    },
    Boolean {
        start: Option<bool>,
    },
    String {
        start: Option<String>,
    },
}

impl VariableType {
    pub fn type_name(&self) -> &'static str {
        match self {
            VariableType::Real { .. } => "Real",
            VariableType::Integer { .. } => "Integer",
            VariableType::Boolean { .. } => "Boolean",
            VariableType::String { .. } => "String",
        }
    }
    fn has_start(&self) -> bool {
        match self {
            VariableType::Real { start, .. } => start.is_some(),
            VariableType::Integer { start } => start.is_some(),
            VariableType::Boolean { start } => start.is_some(),
            VariableType::String { start } => start.is_some(),
        }
    }
}

/// One `ScalarVariable`.
#[derive(Clone, Debug, PartialEq)]
pub struct ScalarVariable {
    pub name: String,
    pub value_reference: u32,
    pub description: Option<String>,
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Option<Initial>,
    pub ty: VariableType,
}

/// The `CoSimulation` element: model identifier and capability flags.
#[derive(Clone, Debug, PartialEq)]
pub struct CoSimulation {
    pub model_identifier: String,
    pub needs_execution_tool: bool,
    pub can_handle_variable_communication_step_size: bool,
    pub can_interpolate_inputs: bool,
    pub max_output_derivative_order: u32,
    pub can_run_asynchronuously: bool,
    pub can_be_instantiated_only_once_per_process: bool,
    pub can_not_use_memory_management_functions: bool,
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
    pub provides_directional_derivative: bool,
}

impl CoSimulation {
    /// All flags false (the standard's defaults).
    pub fn new(model_identifier: &str) -> Self {
        Self {
            model_identifier: model_identifier.into(),
            needs_execution_tool: false,
            can_handle_variable_communication_step_size: false,
            can_interpolate_inputs: false,
            max_output_derivative_order: 0,
            can_run_asynchronuously: false,
            can_be_instantiated_only_once_per_process: false,
            can_not_use_memory_management_functions: false,
            can_get_and_set_fmu_state: false,
            can_serialize_fmu_state: false,
            provides_directional_derivative: false,
        }
    }
}

/// The `ModelExchange` element: model identifier and capability flags.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelExchange {
    pub model_identifier: String,
    pub needs_execution_tool: bool,
    pub completed_integrator_step_not_needed: bool,
    pub can_be_instantiated_only_once_per_process: bool,
    pub can_not_use_memory_management_functions: bool,
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
    pub provides_directional_derivative: bool,
}

impl ModelExchange {
    /// All flags false (the standard's defaults).
    pub fn new(model_identifier: &str) -> Self {
        Self {
            model_identifier: model_identifier.into(),
            needs_execution_tool: false,
            completed_integrator_step_not_needed: false,
            can_be_instantiated_only_once_per_process: false,
            can_not_use_memory_management_functions: false,
            can_get_and_set_fmu_state: false,
            can_serialize_fmu_state: false,
            provides_directional_derivative: false,
        }
    }
}

/// Exponents of the SI base units in the order of the FMI `BaseUnit` attributes.
pub const BASE_UNIT_NAMES: [&str; 8] = ["kg", "m", "s", "A", "K", "mol", "cd", "rad"];

/// One `Unit` of `UnitDefinitions`: `value_SI = factor * value + offset`.
#[derive(Clone, Debug, PartialEq)]
pub struct UnitDefinition {
    pub name: String,
    /// Exponents of kg, m, s, A, K, mol, cd, rad.
    pub base: [i32; 8],
    pub factor: f64,
    pub offset: f64,
}

/// One `SimpleType` of `TypeDefinitions`: a named type variables refer to by `declaredType`.
#[derive(Clone, Debug, PartialEq)]
pub struct SimpleType {
    pub name: String,
    pub description: Option<String>,
    pub kind: SimpleTypeKind,
}

/// The type element of a `SimpleType`, with the attributes it passes on to variables.
#[derive(Clone, Debug, PartialEq)]
pub enum SimpleTypeKind {
    Real {
        quantity: Option<String>,
        unit: Option<String>,
        display_unit: Option<String>,
        nominal: Option<f64>,
    },
    Integer {
        quantity: Option<String>,
    },
    Boolean,
    String,
    Enumeration {
        quantity: Option<String>,
        items: Vec<EnumerationItem>,
    },
}

impl SimpleTypeKind {
    /// The element name (`Real`, `Integer`, `Boolean`, `String`, `Enumeration`).
    pub fn element_name(&self) -> &'static str {
        match self {
            SimpleTypeKind::Real { .. } => "Real",
            SimpleTypeKind::Integer { .. } => "Integer",
            SimpleTypeKind::Boolean => "Boolean",
            SimpleTypeKind::String => "String",
            SimpleTypeKind::Enumeration { .. } => "Enumeration",
        }
    }
}

/// One `Item` of an `Enumeration` type.
#[derive(Clone, Debug, PartialEq)]
pub struct EnumerationItem {
    pub name: String,
    pub value: i32,
    pub description: Option<String>,
}

/// `DefaultExperiment`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DefaultExperiment {
    pub start_time: Option<f64>,
    pub stop_time: Option<f64>,
    pub tolerance: Option<f64>,
    pub step_size: Option<f64>,
}

/// One `Unknown` of `ModelStructure`; `index` is 1-based into `ModelVariables`.
/// `dependencies: None` means "depends on all knowns" (the attribute is absent).
#[derive(Clone, Debug, PartialEq)]
pub struct Unknown {
    pub index: usize,
    pub dependencies: Option<Vec<usize>>,
    pub dependencies_kind: Option<Vec<String>>,
}

impl Unknown {
    pub fn new(index: usize) -> Self {
        Self {
            index,
            dependencies: None,
            dependencies_kind: None,
        }
    }
}

/// The whole `fmiModelDescription`.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelDescription {
    pub fmi_version: String,
    pub model_name: String,
    pub guid: String,
    pub description: Option<String>,
    pub author: Option<String>,
    pub version: Option<String>,
    pub generation_tool: Option<String>,
    pub generation_date_and_time: Option<String>,
    pub variable_naming_convention: String,
    pub number_of_event_indicators: usize,
    pub co_simulation: Option<CoSimulation>,
    pub model_exchange: Option<ModelExchange>,
    pub unit_definitions: Vec<UnitDefinition>,
    pub type_definitions: Vec<SimpleType>,
    /// (name, description)
    pub log_categories: Vec<(String, String)>,
    pub default_experiment: Option<DefaultExperiment>,
    pub variables: Vec<ScalarVariable>,
    pub outputs: Vec<Unknown>,
    pub derivatives: Vec<Unknown>,
    pub initial_unknowns: Vec<Unknown>,
}

/// A malformed or unreadable `modelDescription.xml`.
#[derive(Clone, Debug, PartialEq)]
pub struct XmlError(pub String);

impl fmt::Display for XmlError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "modelDescription.xml: {}", self.0)
    }
}

impl std::error::Error for XmlError {}

/// Formats a real so that it reads back bit for bit and is a valid `xs:double`.
pub fn format_real(v: f64) -> String {
    if v.is_nan() {
        "NaN".into()
    } else if v == f64::INFINITY {
        "INF".into()
    } else if v == f64::NEG_INFINITY {
        "-INF".into()
    } else if v == 0.0 || (1e-4..1e15).contains(&v.abs()) {
        format!("{v:?}")
    } else {
        format!("{v:e}")
    }
}

pub(crate) fn parse_real(s: &str) -> Result<f64, XmlError> {
    match s.trim() {
        "INF" => Ok(f64::INFINITY),
        "-INF" => Ok(f64::NEG_INFINITY),
        "NaN" => Ok(f64::NAN),
        t => t
            .parse()
            .map_err(|_| XmlError(format!("`{s}` is not a real number"))),
    }
}

fn b(v: bool) -> &'static str {
    if v {
        "true"
    } else {
        "false"
    }
}

pub(crate) fn parse_bool(s: &str) -> Result<bool, XmlError> {
    match s.trim() {
        "true" | "1" => Ok(true),
        "false" | "0" => Ok(false),
        _ => Err(XmlError(format!("`{s}` is not a boolean"))),
    }
}

/// Adds an optional attribute.
fn push(e: &mut BytesStart<'_>, name: &str, value: &Option<String>) {
    if let Some(v) = value {
        e.push_attribute((name, v.as_str()));
    }
}

fn join_indices(v: &[usize]) -> String {
    v.iter()
        .map(|i| i.to_string())
        .collect::<Vec<_>>()
        .join(" ")
}

impl ModelDescription {
    /// An empty FMI 2.0 description with structured naming.
    pub fn new(model_name: &str, guid: &str) -> Self {
        Self {
            fmi_version: "2.0".into(),
            model_name: model_name.into(),
            guid: guid.into(),
            description: None,
            author: None,
            version: None,
            generation_tool: None,
            generation_date_and_time: None,
            variable_naming_convention: "structured".into(),
            number_of_event_indicators: 0,
            co_simulation: None,
            model_exchange: None,
            unit_definitions: Vec::new(),
            type_definitions: Vec::new(),
            log_categories: Vec::new(),
            default_experiment: None,
            variables: Vec::new(),
            outputs: Vec::new(),
            derivatives: Vec::new(),
            initial_unknowns: Vec::new(),
        }
    }

    /// Checks what an importer follows blindly: every `ModelStructure` index and every
    /// `derivative` attribute names an existing variable (1-based). The first problem found, as a sentence.
    pub fn check_references(&self) -> Result<(), String> {
        let n = self.variables.len();
        let lists = [
            ("Outputs", &self.outputs),
            ("Derivatives", &self.derivatives),
            ("InitialUnknowns", &self.initial_unknowns),
        ];
        for (list, unknowns) in lists {
            for u in unknowns {
                if u.index == 0 || u.index > n {
                    return Err(format!(
                        "ModelStructure/{list}: Unknown index {} refers to no variable (there are {n})",
                        u.index
                    ));
                }
                for d in u.dependencies.iter().flatten() {
                    if *d == 0 || *d > n {
                        return Err(format!(
                            "ModelStructure/{list}: dependency {d} of Unknown {} refers to no variable (there are {n})",
                            u.index
                        ));
                    }
                }
            }
        }
        for v in &self.variables {
            if let VariableType::Real {
                derivative: Some(d),
                ..
            } = v.ty
            {
                if d == 0 || d > n {
                    return Err(format!(
                        "variable {}: derivative=\"{d}\" refers to no variable (there are {n})",
                        v.name
                    ));
                }
            }
        }
        Ok(())
    }

    /// The 1-based index of a variable by name.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.variables
            .iter()
            .position(|v| v.name == name)
            .map(|i| i + 1)
    }

    pub fn variable(&self, name: &str) -> Option<&ScalarVariable> {
        self.variables.iter().find(|v| v.name == name)
    }

    /// The `InitialUnknowns` the standard requires (section 2.2.8): outputs with
    /// `initial` approx or calculated, calculated parameters, and the states and
    /// derivatives of `Derivatives` with `initial` approx or calculated — sorted by index.
    pub fn required_initial_unknowns(&self) -> Vec<usize> {
        let mut set = BTreeSet::new();
        for (i, v) in self.variables.iter().enumerate() {
            let init = v
                .initial
                .or_else(|| default_initial(v.causality, v.variability));
            let approx_or_calc = matches!(init, Some(Initial::Approx | Initial::Calculated));
            if (v.causality == Causality::Output && approx_or_calc)
                || v.causality == Causality::CalculatedParameter
            {
                set.insert(i + 1);
            }
        }
        for d in &self.derivatives {
            let der = &self.variables[d.index - 1];
            let mut both = vec![d.index];
            if let VariableType::Real {
                derivative: Some(s),
                ..
            } = der.ty
            {
                both.push(s);
            }
            for k in both {
                let v = &self.variables[k - 1];
                let init = v
                    .initial
                    .or_else(|| default_initial(v.causality, v.variability));
                if matches!(init, Some(Initial::Approx | Initial::Calculated)) {
                    set.insert(k);
                }
            }
        }
        set.into_iter().collect()
    }

    /// Fills `outputs` (every output, no dependency information: "depends on all") and
    /// `initial_unknowns` from the variables, following the standard's rules.
    pub fn fill_model_structure(&mut self) {
        self.outputs = self
            .variables
            .iter()
            .enumerate()
            .filter(|(_, v)| v.causality == Causality::Output)
            .map(|(i, _)| Unknown::new(i + 1))
            .collect();
        self.initial_unknowns = self
            .required_initial_unknowns()
            .into_iter()
            .map(Unknown::new)
            .collect();
    }

    /// The standard's consistency rules that importers check: unique names, unique
    /// value references per type, legal causality/variability/initial combinations,
    /// start values where required and absent where forbidden, units defined,
    /// `Outputs` complete, `InitialUnknowns` exactly the required set. Empty = valid.
    pub fn check(&self) -> Vec<String> {
        let mut problems = Vec::new();
        if self.fmi_version != "2.0" {
            problems.push(format!("fmiVersion is {:?}, not \"2.0\"", self.fmi_version));
        }
        let mut names = HashSet::new();
        let mut vrs: HashMap<(&str, u32), &str> = HashMap::new();
        let units: HashSet<&str> = self
            .unit_definitions
            .iter()
            .map(|u| u.name.as_str())
            .collect();
        for t in &self.type_definitions {
            if let SimpleTypeKind::Real { unit: Some(u), .. } = &t.kind {
                if !units.contains(u.as_str()) {
                    problems.push(format!("unit {u:?} of type {:?} is not defined", t.name));
                }
            }
        }
        for v in &self.variables {
            if !names.insert(v.name.as_str()) {
                problems.push(format!("variable name {:?} is not unique", v.name));
            }
            if self.variable_naming_convention == "structured" && !is_structured_name(&v.name) {
                problems.push(format!("{:?} is not a legal structured name", v.name));
            }
            if let Some(other) = vrs.insert((v.ty.type_name(), v.value_reference), &v.name) {
                problems.push(format!(
                    "{} variables {:?} and {:?} share value reference {}",
                    v.ty.type_name(),
                    other,
                    v.name,
                    v.value_reference
                ));
            }
            let init = v
                .initial
                .or_else(|| default_initial(v.causality, v.variability));
            if !legal_combination(v.causality, v.variability, init) {
                problems.push(format!(
                    "{:?}: causality={} variability={} initial={:?} is not allowed",
                    v.name, v.causality, v.variability, init
                ));
            }
            let needs_start = matches!(init, Some(Initial::Exact | Initial::Approx))
                || v.causality == Causality::Input;
            if needs_start && !v.ty.has_start() {
                problems.push(format!("{:?} needs a start value", v.name));
            }
            if init == Some(Initial::Calculated) && v.ty.has_start() {
                problems.push(format!("{:?} is calculated but has a start value", v.name));
            }
            if let VariableType::Real {
                nominal: Some(n), ..
            } = v.ty
            {
                if !(n > 0.0 && n.is_finite()) {
                    problems.push(format!("nominal {n} of {:?} is not positive", v.name));
                }
            }
            if let VariableType::Real {
                unit: Some(u),
                derivative,
                ..
            } = &v.ty
            {
                if !units.contains(u.as_str()) {
                    problems.push(format!("unit {u:?} of {:?} is not defined", v.name));
                }
                if let Some(d) = derivative {
                    if *d == 0 || *d > self.variables.len() {
                        problems.push(format!("{:?}: derivative index {d} out of range", v.name));
                    }
                }
            }
        }
        let n = self.variables.len();
        for (list, what) in [
            (&self.outputs, "Outputs"),
            (&self.derivatives, "Derivatives"),
            (&self.initial_unknowns, "InitialUnknowns"),
        ] {
            for u in list.iter() {
                if u.index == 0 || u.index > n {
                    problems.push(format!("{what}: index {} out of range", u.index));
                }
                if let Some(d) = &u.dependencies {
                    if d.iter().any(|&i| i == 0 || i > n) {
                        problems.push(format!(
                            "{what}: a dependency of {} is out of range",
                            u.index
                        ));
                    }
                    if let Some(k) = &u.dependencies_kind {
                        if k.len() != d.len() {
                            problems.push(format!(
                                "{what}: dependencies and dependenciesKind of {} differ in length",
                                u.index
                            ));
                        }
                    }
                } else if u.dependencies_kind.is_some() {
                    problems.push(format!("{what}: dependenciesKind without dependencies"));
                }
            }
            if list.windows(2).any(|w| w[0].index >= w[1].index) {
                problems.push(format!("{what} must be sorted by index without repeats"));
            }
        }
        if problems.iter().any(|p| p.contains("out of range")) {
            return problems;
        }
        let expected_outputs: Vec<usize> = self
            .variables
            .iter()
            .enumerate()
            .filter(|(_, v)| v.causality == Causality::Output)
            .map(|(i, _)| i + 1)
            .collect();
        let outputs: Vec<usize> = self.outputs.iter().map(|u| u.index).collect();
        if outputs != expected_outputs {
            problems.push(format!(
                "Outputs lists {outputs:?}, expected every output variable {expected_outputs:?}"
            ));
        }
        let expected = self.required_initial_unknowns();
        let actual: Vec<usize> = self.initial_unknowns.iter().map(|u| u.index).collect();
        if actual != expected {
            problems.push(format!(
                "InitialUnknowns lists {actual:?}, expected {expected:?}"
            ));
        }
        problems
    }
}

/// The `initial` the standard assumes when the attribute is absent (table in 2.2.7).
pub fn default_initial(c: Causality, v: Variability) -> Option<Initial> {
    use Causality as C;
    use Variability as V;
    match (c, v) {
        (C::Independent, _) => None,
        (C::Parameter, _) => Some(Initial::Exact),
        (C::CalculatedParameter, _) => Some(Initial::Calculated),
        (C::Input, _) => None,
        (_, V::Constant) => Some(Initial::Exact),
        (C::Output, _) | (C::Local, _) => Some(Initial::Calculated),
    }
}

fn legal_combination(c: Causality, v: Variability, i: Option<Initial>) -> bool {
    use Causality as C;
    use Initial as I;
    use Variability as V;
    matches!(
        (c, v, i),
        (C::Parameter, V::Fixed | V::Tunable, Some(I::Exact))
            | (
                C::CalculatedParameter,
                V::Fixed | V::Tunable,
                Some(I::Calculated | I::Approx)
            )
            | (C::Input, V::Discrete | V::Continuous, None)
            | (C::Output, V::Constant, Some(I::Exact))
            | (C::Output, V::Discrete | V::Continuous, Some(_))
            | (C::Local, V::Constant, Some(I::Exact))
            | (
                C::Local,
                V::Fixed | V::Tunable,
                Some(I::Calculated | I::Approx)
            )
            | (C::Local, V::Discrete | V::Continuous, Some(_))
            | (C::Independent, V::Continuous, None)
    )
}

/// Whether `name` follows `variableNamingConvention="structured"`: dotted parts, each
/// an identifier or a quoted identifier (`'pre(x)'`: any printable characters but `'`
/// and `\`, which are escaped as `\'` and `\\`), optionally followed by `[i,j,…]` with
/// unsigned integers; or `der(name)`, `der(name, order)`.
pub fn is_structured_name(name: &str) -> bool {
    let inner = name
        .strip_prefix("der(")
        .and_then(|s| s.strip_suffix(')'))
        .map(|s| match s.rsplit_once(',') {
            Some((n, order)) if order.trim().chars().all(|c| c.is_ascii_digit()) => n,
            _ => s,
        })
        .unwrap_or(name);
    let mut rest = inner;
    loop {
        let Some(after) = structured_part(rest) else {
            return false;
        };
        match after.strip_prefix('.') {
            Some(next) => rest = next,
            None => return after.is_empty(),
        }
    }
}

/// The text after one part of a structured name at the start of `s` (an identifier or a
/// quoted one, with an optional index), if there is one.
fn structured_part(s: &str) -> Option<&str> {
    let after = if let Some(q) = s.strip_prefix('\'') {
        let mut chars = q.char_indices();
        let mut len = 0;
        let end = loop {
            match chars.next()? {
                (i, '\'') if len > 0 => break i + 1,
                (_, '\\') => {
                    let (_, c) = chars.next()?;
                    if !matches!(
                        c,
                        '\'' | '"' | '?' | '\\' | 'a' | 'b' | 'f' | 'n' | 'r' | 't' | 'v'
                    ) {
                        return None;
                    }
                }
                (_, c) if c == '\'' || c.is_control() => return None,
                _ => {}
            }
            len += 1;
        };
        &q[end..]
    } else {
        let mut chars = s.char_indices();
        match chars.next() {
            Some((_, c)) if c == '_' || c.is_ascii_alphabetic() => {}
            _ => return None,
        }
        let end = chars
            .find(|(_, c)| !(*c == '_' || c.is_ascii_alphanumeric()))
            .map_or(s.len(), |(i, _)| i);
        &s[end..]
    };
    let Some(index) = after.strip_prefix('[') else {
        return Some(after);
    };
    let close = index.find(']')?;
    let digits_ok = index[..close].split(',').all(|n| {
        let n = n.trim();
        !n.is_empty() && n.chars().all(|c| c.is_ascii_digit())
    });
    digits_ok.then_some(&index[close + 1..])
}
