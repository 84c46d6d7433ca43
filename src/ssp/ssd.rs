//! `SystemStructure.ssd` read into [`Ssd`]: one `ssd:System` of FMU components, their
//! and the system's connectors, connections, parameter bindings (inline or `.ssv`
//! files, with `prefix` and `ssm` mappings), units and the default experiment. Layout
//! and annotations are skipped; every other feature is refused by name, at its position.

use std::path::PathBuf;

use super::package::Package;
use super::parameters::{self, ParamValue, Parameter, Unit};
use super::xml::{self, Element, Ns};
use super::{Loc, SspError};

/// The component type of an FMU.
const FMU_TYPE: &str = "application/x-fmu-sharedlibrary";

/// A system structure description.
#[derive(Clone, Debug)]
pub struct Ssd {
    pub name: String,
    /// `1.0` or `2.0` as the file declares it.
    pub version: String,
    pub system: System,
    pub units: Vec<Unit>,
    pub experiment: DefaultExperiment,
}

/// `ssd:DefaultExperiment`, s.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DefaultExperiment {
    pub start: Option<f64>,
    pub stop: Option<f64>,
}

#[derive(Clone, Debug)]
pub struct System {
    pub name: String,
    pub description: Option<String>,
    pub connectors: Vec<Connector>,
    pub components: Vec<Component>,
    pub connections: Vec<Connection>,
    /// The system's parameter values, named `component.connector`, SI where a unit was given.
    pub bindings: Vec<Parameter>,
    pub loc: Loc,
}

/// An FMU component.
#[derive(Clone, Debug)]
pub struct Component {
    pub name: String,
    pub description: Option<String>,
    /// The `source` attribute as written, the FMU's name inside the package and its file.
    pub source: String,
    pub fmu_name: String,
    pub fmu: PathBuf,
    /// `implementation`: `CoSimulation`, `ModelExchange` or `any` (absent).
    pub implementation: Option<String>,
    pub connectors: Vec<Connector>,
    /// Parameter values bound on the component, named by its connectors.
    pub bindings: Vec<Parameter>,
    pub loc: Loc,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ConnectorKind {
    Input,
    Output,
    Parameter,
    CalculatedParameter,
}

impl ConnectorKind {
    pub fn as_str(self) -> &'static str {
        match self {
            ConnectorKind::Input => "input",
            ConnectorKind::Output => "output",
            ConnectorKind::Parameter => "parameter",
            ConnectorKind::CalculatedParameter => "calculatedParameter",
        }
    }
}

/// The type of a connector's values.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SignalType {
    Real,
    Integer,
    Boolean,
}

impl SignalType {
    pub fn as_str(self) -> &'static str {
        match self {
            SignalType::Real => "Real",
            SignalType::Integer => "Integer",
            SignalType::Boolean => "Boolean",
        }
    }
}

#[derive(Clone, Debug)]
pub struct Connector {
    pub name: String,
    pub kind: ConnectorKind,
    pub ty: SignalType,
    pub unit: Option<String>,
    pub description: Option<String>,
    pub loc: Loc,
}

/// `startElement.startConnector → endElement.endConnector`; no element: the system's own.
#[derive(Clone, Debug)]
pub struct Connection {
    pub start_element: Option<String>,
    pub start_connector: String,
    pub end_element: Option<String>,
    pub end_connector: String,
    pub loc: Loc,
}

impl Connection {
    pub fn start(&self) -> String {
        dotted(self.start_element.as_deref(), &self.start_connector)
    }
    pub fn end(&self) -> String {
        dotted(self.end_element.as_deref(), &self.end_connector)
    }
}

fn dotted(element: Option<&str>, connector: &str) -> String {
    match element {
        Some(e) => format!("{e}.{connector}"),
        None => connector.to_string(),
    }
}

fn unsupported(e: &Element, what: &str) -> SspError {
    e.error(format!("<{}> is not supported{what}", e.qname))
}

/// Reads the package's description, the parameter files it binds and its units.
pub fn read(package: &Package) -> Result<Ssd, SspError> {
    let root = xml::parse(&package.ssd_name, &package.ssd_text)?;
    if !root.is(Ns::Ssd, "SystemStructureDescription") {
        return Err(root.error(format!(
            "<{}> is not an SSP 1.0 or 2.0 ssd:SystemStructureDescription (namespace http://ssp-standard.org/SSP1/ or SSP2/SystemStructureDescription)",
            root.qname
        )));
    }
    let mut units = Vec::new();
    let mut experiment = DefaultExperiment::default();
    let mut system_el = None;
    for c in &root.children {
        match (c.ns, c.name.as_str()) {
            (Ns::Ssd, "System") => system_el = Some(c),
            (Ns::Ssd, "Units") => units = parameters::read_units(c)?,
            (Ns::Ssd, "DefaultExperiment") => {
                experiment = DefaultExperiment {
                    start: c.number("startTime")?,
                    stop: c.number("stopTime")?,
                }
            }
            (Ns::Ssd | Ns::Ssc, "Annotations" | "MetaData" | "Signature") | (Ns::Other, _) => {}
            _ => return Err(unsupported(c, "")),
        }
    }
    let Some(system_el) = system_el else {
        return Err(root.error("the description has no ssd:System"));
    };
    let mut system = read_system(package, system_el)?;
    // values in a unit their parameter set does not define may be in the description's
    system.bindings = to_si(std::mem::take(&mut system.bindings), &units);
    for c in &mut system.components {
        c.bindings = to_si(std::mem::take(&mut c.bindings), &units);
    }
    Ok(Ssd {
        name: root.required("name")?.to_string(),
        version: root.attr("version").unwrap_or("1.0").to_string(),
        system,
        units,
        experiment,
    })
}

fn read_system(package: &Package, s: &Element) -> Result<System, SspError> {
    let mut system = System {
        name: s.required("name")?.to_string(),
        description: s.attr("description").map(String::from),
        connectors: Vec::new(),
        components: Vec::new(),
        connections: Vec::new(),
        bindings: Vec::new(),
        loc: s.loc.clone(),
    };
    for c in &s.children {
        match (c.ns, c.name.as_str()) {
            (Ns::Ssd, "Connectors") => system.connectors = read_connectors(c)?,
            (Ns::Ssd, "ParameterBindings") => system.bindings = read_bindings(package, c)?,
            (Ns::Ssd, "Elements") => {
                for e in &c.children {
                    match (e.ns, e.name.as_str()) {
                        (Ns::Ssd, "Component") => {
                            system.components.push(read_component(package, e)?)
                        }
                        (Ns::Ssd, "System") => {
                            return Err(e.error(format!(
                                "the nested ssd:System `{}` is not supported (one system of FMU components is)",
                                e.attr("name").unwrap_or("")
                            )))
                        }
                        (Ns::Other, _) => {}
                        _ => return Err(unsupported(e, " as an element of a system")),
                    }
                }
            }
            (Ns::Ssd, "Connections") => {
                for e in c.children_named(Ns::Ssd, "Connection") {
                    system.connections.push(read_connection(e)?);
                }
            }
            (Ns::Ssd, "SignalDictionaries") => {
                return Err(
                    c.error("ssd:SignalDictionaries (signal dictionaries, ssb:) are not supported")
                )
            }
            (
                Ns::Ssd,
                "Annotations" | "SystemGeometry" | "GraphicalElements" | "ElementGeometry",
            )
            | (Ns::Other, _) => {}
            _ => return Err(unsupported(c, " in a system")),
        }
    }
    Ok(system)
}

fn read_component(package: &Package, e: &Element) -> Result<Component, SspError> {
    let name = e.required("name")?.to_string();
    let ty = e.attr("type").unwrap_or(FMU_TYPE);
    if ty != FMU_TYPE {
        return Err(e.error(format!(
            "component `{name}` has type {ty:?}: only FMUs ({FMU_TYPE}) are supported"
        )));
    }
    let source = e.required("source")?.to_string();
    let (fmu_name, fmu) = package.resolve(&source, &e.loc)?;
    let implementation = e.attr("implementation").map(String::from);
    if let Some(i) = implementation.as_deref() {
        if !matches!(i, "any" | "CoSimulation" | "ModelExchange") {
            return Err(e.error(format!(
                "component `{name}`: implementation {i:?} is not supported (any, CoSimulation or ModelExchange)"
            )));
        }
    }
    let mut component = Component {
        name,
        description: e.attr("description").map(String::from),
        source,
        fmu_name,
        fmu,
        implementation,
        connectors: Vec::new(),
        bindings: Vec::new(),
        loc: e.loc.clone(),
    };
    for c in &e.children {
        match (c.ns, c.name.as_str()) {
            (Ns::Ssd, "Connectors") => component.connectors = read_connectors(c)?,
            (Ns::Ssd, "ParameterBindings") => component.bindings = read_bindings(package, c)?,
            (Ns::Ssd, "Annotations" | "ElementGeometry") | (Ns::Other, _) => {}
            _ => return Err(unsupported(c, " in a component")),
        }
    }
    Ok(component)
}

fn read_connectors(list: &Element) -> Result<Vec<Connector>, SspError> {
    let mut out = Vec::new();
    for c in list.children_named(Ns::Ssd, "Connector") {
        let name = c.required("name")?.to_string();
        let kind = match c.required("kind")? {
            "input" => ConnectorKind::Input,
            "output" => ConnectorKind::Output,
            "parameter" => ConnectorKind::Parameter,
            "calculatedParameter" => ConnectorKind::CalculatedParameter,
            other => {
                return Err(c.error(format!(
                    "connector `{name}`: kind {other:?} is not supported (input, output, parameter, calculatedParameter)"
                )))
            }
        };
        let mut ty = None;
        let mut unit = None;
        for t in &c.children {
            match (t.ns, t.name.as_str()) {
                (Ns::Ssc, _) if t.child(Ns::Ssc, "Dimension").is_some() => {
                    return Err(t.error(format!(
                        "connector `{name}`: array connectors (ssc:Dimension) are not supported"
                    )))
                }
                (Ns::Ssc, "Real" | "Float64" | "Float32") => {
                    ty = Some(SignalType::Real);
                    unit = t.attr("unit").map(String::from);
                }
                (Ns::Ssc, "Integer" | "Int8" | "Int16" | "Int32" | "Int64" | "UInt8" | "UInt16"
                | "UInt32" | "UInt64") => ty = Some(SignalType::Integer),
                (Ns::Ssc, "Boolean") => ty = Some(SignalType::Boolean),
                (Ns::Ssd | Ns::Ssc, "ConnectorGeometry" | "Annotations") | (Ns::Other, _) => {}
                _ => {
                    return Err(t.error(format!(
                        "connector `{name}`: <{}> is not supported (ssc:Real, ssc:Integer and ssc:Boolean are)",
                        t.qname
                    )))
                }
            }
        }
        if out.iter().any(|o: &Connector| o.name == name) {
            return Err(c.error(format!("connector `{name}` is declared twice")));
        }
        out.push(Connector {
            name,
            kind,
            // SSP 1.0 leaves the type to the FMU when it is omitted; Real is the only
            // type that can carry a unit, the one unconnected connectors most often have
            ty: ty.unwrap_or(SignalType::Real),
            unit,
            description: c.attr("description").map(String::from),
            loc: c.loc.clone(),
        });
    }
    Ok(out)
}

fn read_connection(e: &Element) -> Result<Connection, SspError> {
    if let Some(t) = e.children.iter().find(|c| {
        c.ns == Ns::Ssc
            || (c.ns == Ns::Ssd && c.name != "ConnectionGeometry" && c.name != "Annotations")
    }) {
        return Err(t.error(format!(
            "<{}> on a connection is not supported (connections pass values unchanged)",
            t.qname
        )));
    }
    Ok(Connection {
        start_element: e.attr("startElement").map(String::from),
        start_connector: e.required("startConnector")?.to_string(),
        end_element: e.attr("endElement").map(String::from),
        end_connector: e.required("endConnector")?.to_string(),
        loc: e.loc.clone(),
    })
}

/// The parameters of every binding of a `ParameterBindings` element, prefixes removed
/// and mappings applied, each keeping the unit its value was given in.
fn read_bindings(package: &Package, list: &Element) -> Result<Vec<Parameter>, SspError> {
    let mut out = Vec::new();
    for b in list.children_named(Ns::Ssd, "ParameterBinding") {
        if let Some(t) = b.attr("type") {
            if t != "application/x-ssp-parameter-set" {
                return Err(b.error(format!("parameter binding of type {t:?} is not supported")));
            }
        }
        if b.attr("sourceBase").is_some_and(|s| s != "SSD") {
            return Err(b.error(
                "sourceBase=\"component\" is not supported (sources relative to the package are)",
            ));
        }
        let (params, units) = match (b.attr("source"), b.child(Ns::Ssd, "ParameterValues")) {
            (Some(src), _) => {
                let (name, text) = package.read_source(src, &b.loc)?;
                let root = xml::parse(&name, &text)?;
                parameters::read_parameter_set(&root)?
            }
            (None, Some(values)) => match values.children.first() {
                Some(set) => parameters::read_parameter_set(set)?,
                None => return Err(values.error("ssd:ParameterValues holds no ssv:ParameterSet")),
            },
            (None, None) => {
                return Err(
                    b.error("the parameter binding has neither `source` nor ssd:ParameterValues")
                )
            }
        };
        let mapping = match b.child(Ns::Ssd, "ParameterMapping") {
            None => Vec::new(),
            Some(m) => match m.attr("source") {
                Some(src) => {
                    let (name, text) = package.read_source(src, &m.loc)?;
                    parameters::read_mapping(&xml::parse(&name, &text)?)?
                }
                None => match m.children.first() {
                    Some(inner) => parameters::read_mapping(inner)?,
                    None => Vec::new(),
                },
            },
        };
        let prefix = b.attr("prefix").unwrap_or("");
        let mut params = to_si(params, &units);
        for p in &mut params {
            if let Some((_, target, _)) = mapping.iter().find(|(s, _, _)| *s == p.name) {
                p.name = target.clone();
            }
            if let Some(rest) = p.name.strip_prefix(prefix) {
                p.name = rest.to_string();
            }
        }
        out.extend(params);
    }
    Ok(out)
}

/// Real values given in a unit `units` defines, converted to SI (`SI = factor·x +
/// offset`; the unit is then cleared). A unit not among them stays, for the description's
/// units or, last, the FMU variable's own unit.
fn to_si(params: Vec<Parameter>, units: &[Unit]) -> Vec<Parameter> {
    params
        .into_iter()
        .map(|mut p| {
            if let (ParamValue::Real(x), Some(u)) = (&p.value, &p.unit) {
                if let Some(d) = units.iter().find(|d| &d.name == u) {
                    p.value = ParamValue::Real(d.factor * x + d.offset);
                    p.unit = None;
                    p.si = true;
                }
            }
            p
        })
        .collect()
}
