//! The FMI 3.0 `modelDescription.xml` an exporter writes: the data model of what Spindle
//! exports (Float64 and Boolean variables, scalars and arrays with fixed `Dimension`s,
//! Model Exchange and Co-Simulation), its writer, and the 3.0 rules it must obey.
//!
//! The element order and attribute names follow the FMI 3.0 schema
//! (`fmi3ModelDescription.xsd`, `fmi3Variable.xsd`, `fmi3InterfaceType.xsd`):
//! `ModelExchange`, `CoSimulation`, `UnitDefinitions`, `LogCategories`,
//! `DefaultExperiment`, `ModelVariables`, `ModelStructure` (`Output`,
//! `ContinuousStateDerivative`, `InitialUnknown`, `EventIndicator`, by value reference).

use std::collections::{BTreeMap, BTreeSet};
use std::io::Cursor;

use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, Event};
use quick_xml::Writer;

use crate::description::{
    format_real, Causality, DefaultExperiment, Initial, UnitDefinition, Variability,
    BASE_UNIT_NAMES,
};

/// The `ModelExchange` or `CoSimulation` element: the capability flags Spindle sets.
#[derive(Clone, Debug, PartialEq)]
pub struct Interface3 {
    pub model_identifier: String,
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
    /// Model Exchange only: whether `fmi3CompletedIntegratorStep` must be called.
    pub needs_completed_integrator_step: bool,
    /// Co-Simulation only.
    pub can_handle_variable_communication_step_size: bool,
}

/// The type element of a variable and its type-specific attributes; `start` holds one
/// value per element (row-major for arrays), or none.
#[derive(Clone, Debug, PartialEq)]
pub enum Type3 {
    Float64 {
        unit: Option<String>,
        nominal: Option<f64>,
        start: Vec<f64>,
        /// Value reference of the state this variable is the derivative of.
        derivative: Option<u32>,
    },
    Int32 {
        start: Vec<i32>,
    },
    Boolean {
        start: Vec<bool>,
    },
}

impl Type3 {
    pub fn element_name(&self) -> &'static str {
        match self {
            Type3::Float64 { .. } => "Float64",
            Type3::Int32 { .. } => "Int32",
            Type3::Boolean { .. } => "Boolean",
        }
    }
    fn start_count(&self) -> usize {
        match self {
            Type3::Float64 { start, .. } => start.len(),
            Type3::Int32 { start } => start.len(),
            Type3::Boolean { start } => start.len(),
        }
    }
}

/// One variable of `ModelVariables`; `dimensions` empty for a scalar.
#[derive(Clone, Debug, PartialEq)]
pub struct Variable3 {
    pub name: String,
    pub value_reference: u32,
    pub description: Option<String>,
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Option<Initial>,
    pub dimensions: Vec<usize>,
    pub ty: Type3,
}

impl Variable3 {
    /// Number of scalar elements (1 for a scalar).
    pub fn element_count(&self) -> usize {
        self.dimensions.iter().product()
    }
}

/// The whole FMI 3.0 `fmiModelDescription` of an export.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelDescription3 {
    pub model_name: String,
    pub instantiation_token: String,
    pub description: Option<String>,
    pub generation_tool: Option<String>,
    pub model_exchange: Option<Interface3>,
    pub co_simulation: Option<Interface3>,
    pub unit_definitions: Vec<UnitDefinition>,
    pub log_categories: Vec<(String, String)>,
    pub default_experiment: Option<DefaultExperiment>,
    pub variables: Vec<Variable3>,
    /// `ModelStructure`, by value reference.
    pub outputs: Vec<u32>,
    pub continuous_state_derivatives: Vec<u32>,
    pub initial_unknowns: Vec<u32>,
    pub event_indicators: Vec<u32>,
}

fn b(v: bool) -> &'static str {
    if v {
        "true"
    } else {
        "false"
    }
}

type W = Writer<Cursor<Vec<u8>>>;

impl ModelDescription3 {
    /// The XML text (UTF-8, two-space indent).
    pub fn to_xml(&self) -> String {
        let mut w = Writer::new_with_indent(Cursor::new(Vec::new()), b' ', 2);
        self.write(&mut w)
            .expect("writing XML into memory cannot fail");
        String::from_utf8(w.into_inner().into_inner()).expect("quick-xml writes UTF-8")
    }

    fn write(&self, w: &mut W) -> std::io::Result<()> {
        w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))?;
        let mut root = BytesStart::new("fmiModelDescription");
        root.push_attribute(("fmiVersion", "3.0"));
        root.push_attribute(("modelName", self.model_name.as_str()));
        root.push_attribute(("instantiationToken", self.instantiation_token.as_str()));
        for (k, v) in [
            ("description", &self.description),
            ("generationTool", &self.generation_tool),
        ] {
            if let Some(v) = v {
                root.push_attribute((k, v.as_str()));
            }
        }
        root.push_attribute(("variableNamingConvention", "structured"));
        w.write_event(Event::Start(root))?;
        if let Some(me) = &self.model_exchange {
            let mut e = interface_element("ModelExchange", me);
            e.push_attribute((
                "needsCompletedIntegratorStep",
                b(me.needs_completed_integrator_step),
            ));
            w.write_event(Event::Empty(e))?;
        }
        if let Some(cs) = &self.co_simulation {
            let mut e = interface_element("CoSimulation", cs);
            e.push_attribute((
                "canHandleVariableCommunicationStepSize",
                b(cs.can_handle_variable_communication_step_size),
            ));
            // no event mode, no early return, no intermediate update
            e.push_attribute(("hasEventMode", "false"));
            e.push_attribute(("mightReturnEarlyFromDoStep", "false"));
            w.write_event(Event::Empty(e))?;
        }
        self.write_units(w)?;
        self.write_log_categories(w)?;
        if let Some(d) = &self.default_experiment {
            let mut e = BytesStart::new("DefaultExperiment");
            let attrs = [
                ("startTime", d.start_time),
                ("stopTime", d.stop_time),
                ("tolerance", d.tolerance),
                ("stepSize", d.step_size),
            ];
            let texts: Vec<(&str, String)> = attrs
                .iter()
                .filter_map(|(k, v)| v.map(|v| (*k, format_real(v))))
                .collect();
            for (k, v) in &texts {
                e.push_attribute((*k, v.as_str()));
            }
            w.write_event(Event::Empty(e))?;
        }
        w.write_event(Event::Start(BytesStart::new("ModelVariables")))?;
        for v in &self.variables {
            write_variable(w, v)?;
        }
        w.write_event(Event::End(BytesEnd::new("ModelVariables")))?;
        self.write_model_structure(w)?;
        w.write_event(Event::End(BytesEnd::new("fmiModelDescription")))?;
        Ok(())
    }

    fn write_units(&self, w: &mut W) -> std::io::Result<()> {
        if self.unit_definitions.is_empty() {
            return Ok(());
        }
        w.write_event(Event::Start(BytesStart::new("UnitDefinitions")))?;
        for u in &self.unit_definitions {
            let mut e = BytesStart::new("Unit");
            e.push_attribute(("name", u.name.as_str()));
            w.write_event(Event::Start(e))?;
            let mut bu = BytesStart::new("BaseUnit");
            let exps: Vec<String> = u.base.iter().map(|x| x.to_string()).collect();
            for (name, (x, s)) in BASE_UNIT_NAMES.iter().zip(u.base.iter().zip(&exps)) {
                if *x != 0 {
                    bu.push_attribute((*name, s.as_str()));
                }
            }
            let (f, o) = (format_real(u.factor), format_real(u.offset));
            if u.factor != 1.0 {
                bu.push_attribute(("factor", f.as_str()));
            }
            if u.offset != 0.0 {
                bu.push_attribute(("offset", o.as_str()));
            }
            w.write_event(Event::Empty(bu))?;
            w.write_event(Event::End(BytesEnd::new("Unit")))?;
        }
        w.write_event(Event::End(BytesEnd::new("UnitDefinitions")))?;
        Ok(())
    }

    fn write_log_categories(&self, w: &mut W) -> std::io::Result<()> {
        if self.log_categories.is_empty() {
            return Ok(());
        }
        w.write_event(Event::Start(BytesStart::new("LogCategories")))?;
        for (name, desc) in &self.log_categories {
            let mut e = BytesStart::new("Category");
            e.push_attribute(("name", name.as_str()));
            e.push_attribute(("description", desc.as_str()));
            w.write_event(Event::Empty(e))?;
        }
        w.write_event(Event::End(BytesEnd::new("LogCategories")))?;
        Ok(())
    }

    fn write_model_structure(&self, w: &mut W) -> std::io::Result<()> {
        w.write_event(Event::Start(BytesStart::new("ModelStructure")))?;
        for (element, vrs) in [
            ("Output", &self.outputs),
            (
                "ContinuousStateDerivative",
                &self.continuous_state_derivatives,
            ),
            ("InitialUnknown", &self.initial_unknowns),
            ("EventIndicator", &self.event_indicators),
        ] {
            for vr in vrs {
                let mut e = BytesStart::new(element);
                let s = vr.to_string();
                e.push_attribute(("valueReference", s.as_str()));
                w.write_event(Event::Empty(e))?;
            }
        }
        w.write_event(Event::End(BytesEnd::new("ModelStructure")))?;
        Ok(())
    }

    /// Breaches of the FMI 3.0 rules this description is subject to (empty: none):
    /// unique names and value references, exactly one independent variable, start
    /// values where the causality requires one and none where `initial` is
    /// `calculated`, one start value per element, units defined, and a
    /// `ModelStructure` that lists exactly the outputs, the state derivatives and the
    /// initial unknowns the rules ask for, by existing value references.
    pub fn check(&self) -> Vec<String> {
        let mut problems = Vec::new();
        let mut names = BTreeSet::new();
        let mut by_vr: BTreeMap<u32, &Variable3> = BTreeMap::new();
        for v in &self.variables {
            if !names.insert(v.name.as_str()) {
                problems.push(format!("the variable name {} is used twice", v.name));
            }
            if let Some(other) = by_vr.insert(v.value_reference, v) {
                problems.push(format!(
                    "{} and {} share the value reference {}",
                    other.name, v.name, v.value_reference
                ));
            }
            problems.extend(self.variable_problems(v));
        }
        let independent = self
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Independent)
            .count();
        if independent != 1 {
            problems.push(format!(
                "exactly one independent variable is required, there are {independent}"
            ));
        }
        problems.extend(self.structure_problems(&by_vr));
        problems
    }

    fn variable_problems(&self, v: &Variable3) -> Vec<String> {
        let mut p = Vec::new();
        let n = v.ty.start_count();
        let calculated = v.initial == Some(Initial::Calculated);
        let needs_start = matches!(v.causality, Causality::Input | Causality::Parameter);
        if (calculated || v.causality == Causality::Independent) && n > 0 {
            p.push(format!("{} is calculated but has a start value", v.name));
        }
        if needs_start && n == 0 {
            p.push(format!(
                "{} has causality {} and no start value",
                v.name, v.causality
            ));
        }
        if n > 0 && n != v.element_count() {
            p.push(format!(
                "{} has {} elements and {n} start values",
                v.name,
                v.element_count()
            ));
        }
        if v.dimensions.contains(&0) {
            p.push(format!("{} has a dimension of size 0", v.name));
        }
        if let Type3::Float64 {
            unit: Some(u),
            nominal,
            ..
        } = &v.ty
        {
            if !self.unit_definitions.iter().any(|d| &d.name == u) {
                p.push(format!("the unit {u} of {} is not defined", v.name));
            }
            if nominal.is_some_and(|x| !(x > 0.0 && x.is_finite())) {
                p.push(format!("the nominal of {} is not positive", v.name));
            }
        }
        p
    }

    /// The value references `ModelStructure` must list as `Output`: every output.
    pub fn expected_outputs(&self) -> BTreeSet<u32> {
        self.variables
            .iter()
            .filter(|v| v.causality == Causality::Output)
            .map(|v| v.value_reference)
            .collect()
    }

    /// The value references `ModelStructure` must list as `InitialUnknown`: outputs
    /// not `exact`, calculated parameters, and the continuous states and their
    /// derivatives whose `initial` is `approx` or `calculated`.
    pub fn expected_initial_unknowns(&self) -> BTreeSet<u32> {
        let by_vr: BTreeMap<u32, &Variable3> = self
            .variables
            .iter()
            .map(|v| (v.value_reference, v))
            .collect();
        let mut expected: BTreeSet<u32> = self
            .variables
            .iter()
            .filter(|v| {
                v.causality == Causality::CalculatedParameter
                    || (v.causality == Causality::Output && v.initial != Some(Initial::Exact))
            })
            .map(|v| v.value_reference)
            .collect();
        for d in self
            .continuous_state_derivatives
            .iter()
            .filter_map(|vr| by_vr.get(vr))
        {
            let state = match &d.ty {
                Type3::Float64 {
                    derivative: Some(s),
                    ..
                } => by_vr.get(s),
                _ => None,
            };
            for v in state.into_iter().chain([d]) {
                if matches!(v.initial, Some(Initial::Approx | Initial::Calculated)) {
                    expected.insert(v.value_reference);
                }
            }
        }
        expected
    }

    /// Lists the outputs and initial unknowns the rules ask for (the state derivatives
    /// and event indicators are the exporter's to list).
    pub fn fill_model_structure(&mut self) {
        self.outputs = self.expected_outputs().into_iter().collect();
        self.initial_unknowns = self.expected_initial_unknowns().into_iter().collect();
    }

    fn structure_problems(&self, by_vr: &BTreeMap<u32, &Variable3>) -> Vec<String> {
        let mut p = Vec::new();
        let listed = |vrs: &[u32]| vrs.iter().copied().collect::<BTreeSet<u32>>();
        if listed(&self.outputs) != self.expected_outputs() {
            p.push("ModelStructure lists not exactly the outputs as Output".into());
        }
        for vr in &self.continuous_state_derivatives {
            let names_state = match by_vr.get(vr).map(|d| &d.ty) {
                Some(Type3::Float64 {
                    derivative: Some(s),
                    ..
                }) => by_vr.contains_key(s),
                _ => false,
            };
            if !names_state {
                p.push(format!(
                    "ContinuousStateDerivative {vr} is not a Float64 variable whose `derivative` names an existing state"
                ));
            }
        }
        if listed(&self.initial_unknowns) != self.expected_initial_unknowns() {
            p.push(
                "ModelStructure lists not exactly the initial unknowns as InitialUnknown".into(),
            );
        }
        for vr in &self.event_indicators {
            if !by_vr.contains_key(vr) {
                p.push(format!("EventIndicator {vr} is no variable"));
            }
        }
        p
    }
}

fn interface_element<'a>(name: &'a str, i: &Interface3) -> BytesStart<'a> {
    let mut e = BytesStart::new(name);
    e.push_attribute(("modelIdentifier", i.model_identifier.as_str()));
    e.push_attribute(("canGetAndSetFMUState", b(i.can_get_and_set_fmu_state)));
    e.push_attribute(("canSerializeFMUState", b(i.can_serialize_fmu_state)));
    e
}

fn write_variable(w: &mut W, v: &Variable3) -> std::io::Result<()> {
    let mut e = BytesStart::new(v.ty.element_name());
    e.push_attribute(("name", v.name.as_str()));
    let vr = v.value_reference.to_string();
    e.push_attribute(("valueReference", vr.as_str()));
    if let Some(d) = &v.description {
        e.push_attribute(("description", d.as_str()));
    }
    e.push_attribute(("causality", v.causality.as_str()));
    e.push_attribute(("variability", v.variability.as_str()));
    if let Some(i) = v.initial {
        e.push_attribute(("initial", i.as_str()));
    }
    let mut texts: Vec<(&str, String)> = Vec::new();
    match &v.ty {
        Type3::Float64 {
            unit,
            nominal,
            start,
            derivative,
        } => {
            if let Some(u) = unit {
                texts.push(("unit", u.clone()));
            }
            if let Some(n) = nominal {
                texts.push(("nominal", format_real(*n)));
            }
            if !start.is_empty() {
                let s: Vec<String> = start.iter().map(|x| format_real(*x)).collect();
                texts.push(("start", s.join(" ")));
            }
            if let Some(d) = derivative {
                texts.push(("derivative", d.to_string()));
            }
        }
        Type3::Int32 { start } => {
            if !start.is_empty() {
                let s: Vec<String> = start.iter().map(i32::to_string).collect();
                texts.push(("start", s.join(" ")));
            }
        }
        Type3::Boolean { start } => {
            if !start.is_empty() {
                let s: Vec<&str> = start.iter().map(|x| b(*x)).collect();
                texts.push(("start", s.join(" ")));
            }
        }
    }
    for (k, t) in &texts {
        e.push_attribute((*k, t.as_str()));
    }
    if v.dimensions.is_empty() {
        return w.write_event(Event::Empty(e));
    }
    w.write_event(Event::Start(e))?;
    for d in &v.dimensions {
        let mut de = BytesStart::new("Dimension");
        let s = d.to_string();
        de.push_attribute(("start", s.as_str()));
        w.write_event(Event::Empty(de))?;
    }
    w.write_event(Event::End(BytesEnd::new(v.ty.element_name())))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scalar(name: &str, vr: u32, causality: Causality, ty: Type3) -> Variable3 {
        Variable3 {
            name: name.into(),
            value_reference: vr,
            description: None,
            causality,
            variability: Variability::Continuous,
            initial: None,
            dimensions: vec![],
            ty,
        }
    }

    fn minimal() -> ModelDescription3 {
        let time = scalar(
            "time",
            0,
            Causality::Independent,
            Type3::Float64 {
                unit: None,
                nominal: None,
                start: vec![],
                derivative: None,
            },
        );
        let mut u = scalar(
            "u",
            1,
            Causality::Input,
            Type3::Float64 {
                unit: None,
                nominal: None,
                start: vec![1.0, 2.5],
                derivative: None,
            },
        );
        u.dimensions = vec![2];
        let mut y = scalar("y", 2, Causality::Output, Type3::Boolean { start: vec![] });
        y.variability = Variability::Discrete;
        y.initial = Some(Initial::Calculated);
        ModelDescription3 {
            model_name: "M".into(),
            instantiation_token: "{t}".into(),
            description: None,
            generation_tool: None,
            model_exchange: None,
            co_simulation: None,
            unit_definitions: vec![],
            log_categories: vec![],
            default_experiment: None,
            variables: vec![time, u, y],
            outputs: vec![2],
            continuous_state_derivatives: vec![],
            initial_unknowns: vec![2],
            event_indicators: vec![],
        }
    }

    #[test]
    fn an_array_input_is_written_with_its_dimension_and_start_list() {
        let md = minimal();
        assert_eq!(md.check(), Vec::<String>::new());
        let xml = md.to_xml();
        assert!(xml.contains(r#"fmiVersion="3.0""#), "{xml}");
        assert!(xml.contains(r#"start="1.0 2.5""#), "{xml}");
        assert!(xml.contains(r#"<Dimension start="2"/>"#), "{xml}");
        assert!(xml.contains(r#"<Output valueReference="2"/>"#), "{xml}");
    }

    #[test]
    fn broken_rules_are_reported() {
        let mut md = minimal();
        md.variables[1].ty = Type3::Float64 {
            unit: Some("m".into()),
            nominal: None,
            start: vec![1.0],
            derivative: None,
        };
        md.variables[2].value_reference = 1;
        md.outputs.clear();
        let p = md.check().join("\n");
        for part in [
            "2 elements and 1 start values",
            "unit m of u is not defined",
            "share the value reference 1",
            "not exactly the outputs",
        ] {
            assert!(p.contains(part), "{part} missing from:\n{p}");
        }
    }
}
