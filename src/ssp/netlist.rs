//! A system of FMU components as a netlist: the checks across the description
//! (element and connector names, directions, types, units of connected connectors),
//! then model text of `Fmi.CoSimulation` / `Fmi.ModelExchange` blocks, one line per
//! description item, elaborated and built by the language like any model file — so a
//! package runs on exactly the master a netlist of FMU blocks runs on. A diagnostic of
//! that text is reported at the SSP file, line and column its line came from.

use std::collections::BTreeMap;
use std::path::Path;

use spindle_components::units::Dimension;
use spindle_fmi::description::{ModelDescription, VariableType};

use super::package::Package;
use super::parameters::{ParamValue, Parameter, Unit};
use super::ssd::{self, Component, Connection, Connector, ConnectorKind, Ssd};
use super::{Loc, SspError};
use crate::lang::numfmt::Num;
use crate::lang::suggest::did_you_mean;
use crate::lang::Diagnostics;
use crate::model::{Model, Override};

/// The file name the netlist text is elaborated under (never shown: its diagnostics are
/// mapped back to the package's files).
const NETLIST_FILE: &str = "<SSP netlist>";

/// The interval an SSP is run over and its communication step, s; `None`: from the
/// default experiment (start 0, stop start + 1) and (stop − start)/500.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RunSettings {
    pub start: Option<f64>,
    pub stop: Option<f64>,
    pub step: Option<f64>,
}

/// Model text of a system and, for each of its lines, where in the package it came from.
#[derive(Clone, Debug)]
pub struct Netlist {
    pub text: String,
    origins: Vec<Loc>,
}

/// Why a package could not be built into a model.
#[derive(Debug)]
pub enum LoadError {
    /// The package or its description (one error, located).
    Package(SspError),
    /// The netlist built from it, located in the package's files.
    Model(Diagnostics),
}

impl std::fmt::Display for LoadError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LoadError::Package(e) => write!(f, "error: {e}"),
            LoadError::Model(d) => write!(f, "{d}"),
        }
    }
}

impl From<SspError> for LoadError {
    fn from(e: SspError) -> Self {
        LoadError::Package(e)
    }
}

/// Opens, reads, checks and builds a package with `overrides` (`-p component.k=…`).
pub fn load(
    path: &Path,
    run: RunSettings,
    overrides: &[Override],
) -> Result<(Model, Ssd), LoadError> {
    let package = Package::open(path)?;
    let ssd = ssd::read(&package)?;
    let netlist = netlist_text(&ssd, run)?;
    let model =
        crate::model::load_str(NETLIST_FILE, &netlist.text, Some(package.root()), overrides)
            .map_err(|d| LoadError::Model(netlist.locate(d, &package)))?;
    Ok((model, ssd))
}

/// Reads and checks a package's description without building it (`spindle ssp info`).
pub fn read(path: &Path) -> Result<Ssd, SspError> {
    let package = Package::open(path)?;
    let ssd = ssd::read(&package)?;
    check(&ssd)?;
    Ok(ssd)
}

impl Netlist {
    /// Diagnostics of the netlist text moved to the package file and position of the
    /// line they point at (`-p` diagnostics stay on the command line).
    fn locate(&self, d: Diagnostics, package: &Package) -> Diagnostics {
        let source_line = |loc: &Loc| {
            if loc.file == package.ssd_name && loc.line > 0 {
                package
                    .ssd_text
                    .lines()
                    .nth(loc.line - 1)
                    .unwrap_or("")
                    .to_string()
            } else {
                String::new()
            }
        };
        Diagnostics(
            d.0.into_iter()
                .map(|mut x| {
                    if x.file != NETLIST_FILE {
                        return x;
                    }
                    let origin = self
                        .origins
                        .get(x.line.saturating_sub(1))
                        .cloned()
                        .unwrap_or_else(|| Loc::file(&package.ssd_name));
                    x.source_line = source_line(&origin);
                    x.file = origin.file.clone();
                    x.line = origin.line.max(1);
                    x.column = origin.column.max(1);
                    x
                })
                .collect(),
        )
    }

    fn line(&mut self, text: impl AsRef<str>, origin: &Loc) {
        self.text.push_str(text.as_ref());
        self.text.push('\n');
        self.origins.push(origin.clone());
    }
}

/// The system as model text: each component a block with its parameter values as
/// modifiers (each on its own line), the system's connectors as top-level inputs and
/// outputs, each connection a `connect`, the experiment as an annotation.
pub fn netlist_text(ssd: &Ssd, run: RunSettings) -> Result<Netlist, SspError> {
    check(ssd)?;
    let s = &ssd.system;
    let start = run.start.or(ssd.experiment.start).unwrap_or(0.0);
    let stop = run.stop.or(ssd.experiment.stop).unwrap_or(start + 1.0);
    let step = run.step.unwrap_or((stop - start) / 500.0);
    let mut n = Netlist {
        text: String::new(),
        origins: Vec::new(),
    };
    let description = s.description.as_deref().unwrap_or("an SSP system of FMUs");
    n.line(
        format!("model {} \"{}\"", model_name(&s.name), quoted(description)),
        &s.loc,
    );
    let bindings = bindings_by_component(ssd)?;
    for c in &s.components {
        component_lines(&mut n, c, step, bindings.get(c.name.as_str()))?;
    }
    for k in &s.connectors {
        let dir = match k.kind {
            ConnectorKind::Input => "input",
            ConnectorKind::Output => "output",
            // checked: the system's parameter connectors are not connected
            _ => continue,
        };
        let what = k
            .description
            .clone()
            .unwrap_or_else(|| format!("system {dir} `{}`", k.name));
        let unit = si_unit_of(ssd, k)?
            .map(|u| format!("(unit = \"{u}\")"))
            .unwrap_or_default();
        n.line(
            format!("  {dir} Real {}{unit} \"{}\";", k.name, quoted(&what)),
            &k.loc,
        );
    }
    n.line("equation", &s.loc);
    for c in &s.connections {
        n.line(format!("  connect({}, {});", c.start(), c.end()), &c.loc);
    }
    n.line(
        format!(
            "  annotation(experiment(StartTime = {}, StopTime = {}, Interval = {}));",
            Num(start),
            Num(stop),
            Num(step)
        ),
        &s.loc,
    );
    n.line(format!("end {};", model_name(&s.name)), &s.loc);
    Ok(n)
}

fn component_lines(
    n: &mut Netlist,
    c: &Component,
    step: f64,
    bindings: Option<&Vec<Parameter>>,
) -> Result<(), SspError> {
    let md = spindle_fmi::import::read_description(&c.fmu)
        .map_err(|e| c.loc.error(format!("component `{}`: {e}", c.name)))?;
    let me = match c.implementation.as_deref() {
        Some("ModelExchange") => true,
        Some("CoSimulation") => false,
        _ => md.co_simulation.is_none(),
    };
    let class = if me {
        "Fmi.ModelExchange"
    } else {
        "Fmi.CoSimulation"
    };
    n.line(format!("  {class} {}(", c.name), &c.loc);
    let mut mods = vec![(format!("fmu = \"{}\"", quoted(&c.fmu_name)), c.loc.clone())];
    if !me {
        mods.push((format!("communicationStep = {}", Num(step)), c.loc.clone()));
    }
    for p in bindings.into_iter().flatten() {
        mods.push((
            format!("{} = {}", p.name, modifier_value(&md, p)?),
            p.loc.clone(),
        ));
    }
    let last = mods.len() - 1;
    for (i, (m, loc)) in mods.iter().enumerate() {
        let sep = if i == last { ")" } else { "," };
        n.line(format!("    {m}{sep}"), loc);
    }
    let what = c
        .description
        .clone()
        .unwrap_or_else(|| format!("FMU {}", c.fmu_name));
    n.line(format!("    \"{}\";", quoted(&what)), &c.loc);
    Ok(())
}

/// A parameter's value as a modifier: Real in SI (a value converted from a unit the
/// package defines is already; one without a unit, or in the FMU variable's own unit
/// undefined in the package, is in the variable's unit and converted with its definition).
fn modifier_value(md: &ModelDescription, p: &Parameter) -> Result<String, SspError> {
    match &p.value {
        ParamValue::Integer(i) => Ok(i.to_string()),
        ParamValue::Boolean(b) => Ok(b.to_string()),
        ParamValue::Real(x) => {
            if !x.is_finite() {
                return Err(p
                    .loc
                    .error(format!("parameter `{}`: {x} is not finite", p.name)));
            }
            let var = md.variable(&p.name);
            let own_unit = var.and_then(|v| match &v.ty {
                VariableType::Real { unit, .. } => unit.clone(),
                _ => None,
            });
            if p.si {
                return Ok(Num(*x).to_string());
            }
            match (&p.unit, var) {
                (Some(u), _) if own_unit.as_deref() != Some(u.as_str()) => {
                    Err(p.loc.error(format!(
                        "parameter `{}`: unit `{u}` is not defined in ssc:Units",
                        p.name
                    )))
                }
                (_, Some(v)) => Ok(Num(crate::fmu_import::si_from_fmu_unit(md, v, *x)).to_string()),
                // an unknown variable: the language reports it at this line
                (_, None) => Ok(Num(*x).to_string()),
            }
        }
    }
}

/// Every parameter value bound to each component: the component's own bindings, then
/// the system's (`component.connector`), the later of two for one connector winning.
fn bindings_by_component(ssd: &Ssd) -> Result<BTreeMap<&str, Vec<Parameter>>, SspError> {
    let mut out: BTreeMap<&str, Vec<Parameter>> = BTreeMap::new();
    let s = &ssd.system;
    for c in &s.components {
        out.insert(c.name.as_str(), c.bindings.clone());
    }
    for p in &s.bindings {
        let target = p.name.split_once('.').and_then(|(e, rest)| {
            s.components
                .iter()
                .find(|c| c.name == e)
                .map(|c| (c.name.as_str(), rest))
        });
        let Some((component, connector)) = target else {
            return Err(p.loc.error(format!(
                "parameter `{}` names no connector of a component (`component.connector`)",
                p.name
            )));
        };
        let list = out.entry(component).or_default();
        list.push(Parameter {
            name: connector.to_string(),
            ..p.clone()
        });
    }
    for list in out.values_mut() {
        let mut seen = std::collections::BTreeSet::new();
        let mut kept: Vec<Parameter> = list
            .drain(..)
            .rev()
            .filter(|p| seen.insert(p.name.clone()))
            .collect();
        kept.reverse();
        *list = kept;
    }
    Ok(out)
}

/// The checks that need the whole system: names usable in a netlist, connections
/// between existing connectors in the right direction, of one type, in units of equal
/// BaseUnit exponents.
pub fn check(ssd: &Ssd) -> Result<(), SspError> {
    let s = &ssd.system;
    for (i, c) in s.components.iter().enumerate() {
        check_name(&c.name, "component", &c.loc)?;
        if s.components[..i].iter().any(|o| o.name == c.name) {
            return Err(c
                .loc
                .error(format!("component `{}` is declared twice", c.name)));
        }
        for k in &c.connectors {
            check_connector_name(k)?;
            si_unit_of(ssd, k)?;
        }
    }
    for k in &s.connectors {
        check_name(&k.name, "system connector", &k.loc)?;
        si_unit_of(ssd, k)?;
    }
    for c in &s.connections {
        let from = endpoint(ssd, c, true)?;
        let to = endpoint(ssd, c, false)?;
        if from.ty != to.ty {
            return Err(c.loc.error(format!(
                "connection {} → {}: a {} connector to a {} one",
                c.start(),
                c.end(),
                from.ty.as_str(),
                to.ty.as_str()
            )));
        }
        let (a, b) = (unit_of(ssd, from)?, unit_of(ssd, to)?);
        if let (Some((ua, da)), Some((ub, db))) = (&a, &b) {
            if da != db {
                return Err(c.loc.error(format!(
                    "connection {} → {}: unit `{ua}` ({}) does not match unit `{ub}` ({}) — their BaseUnit exponents differ",
                    c.start(),
                    c.end(),
                    exponents_text(*da),
                    exponents_text(*db)
                )));
            }
        }
    }
    Ok(())
}

/// The connector a connection's start (`start = true`) or end names, checked to exist and
/// to be a source (component output, system input) or a sink (component input, system
/// output).
fn endpoint<'a>(ssd: &'a Ssd, c: &Connection, start: bool) -> Result<&'a Connector, SspError> {
    let s = &ssd.system;
    let (element, name) = if start {
        (c.start_element.as_deref(), c.start_connector.as_str())
    } else {
        (c.end_element.as_deref(), c.end_connector.as_str())
    };
    let (connectors, owner) = match element {
        None => (&s.connectors, format!("system `{}`", s.name)),
        Some(e) => match s.components.iter().find(|x| x.name == e) {
            Some(x) => (&x.connectors, format!("component `{e}`")),
            None => {
                let help = did_you_mean(e, s.components.iter().map(|x| x.name.as_str()));
                return Err(c.loc.error(format!(
                    "connection {} → {}: the system has no element `{e}`{}",
                    c.start(),
                    c.end(),
                    help.map(|h| format!(" ({h})")).unwrap_or_default()
                )));
            }
        },
    };
    let Some(k) = connectors.iter().find(|k| k.name == name) else {
        let help = did_you_mean(name, connectors.iter().map(|k| k.name.as_str()));
        return Err(c.loc.error(format!(
            "connection {} → {}: {owner} has no connector `{name}`{}",
            c.start(),
            c.end(),
            help.map(|h| format!(" ({h})")).unwrap_or_default()
        )));
    };
    use ConnectorKind::*;
    let fits = matches!(
        (element.is_none(), start, k.kind),
        (false, true, Output) | (true, true, Input) | (false, false, Input) | (true, false, Output)
    );
    if !fits {
        let role = if start { "start" } else { "end" };
        let kind = k.kind.as_str();
        let expected = match (element.is_none(), start) {
            (false, true) => "a component's output",
            (true, true) => "a system input",
            (false, false) => "a component's input",
            (true, false) => "a system output",
        };
        return Err(c.loc.error(format!(
            "connection {} → {}: the {role} `{}` is a {kind} connector, expected {expected} (parameter connections are not supported)",
            c.start(),
            c.end(),
            name
        )));
    }
    Ok(k)
}

/// The exponents of kg, m, s, A, K, mol, cd of a unit name: from the description's
/// `ssc:Unit`, else read as a Spindle unit (SI names, `mm`, `rpm`, …).
fn exponents_of(units: &[Unit], name: &str, at: &Loc) -> Result<[i32; 7], SspError> {
    if let Some(u) = units.iter().find(|u| u.name == name) {
        return Ok(u.exponents());
    }
    let d = Dimension::parse(name).map_err(|_| {
        at.error(format!(
            "unit `{name}` is neither defined in ssd:Units nor a known unit"
        ))
    })?;
    let [m, kg, s, a, k, mol, cd] = d.0.map(i32::from);
    Ok([kg, m, s, a, k, mol, cd])
}

fn unit_of(ssd: &Ssd, k: &Connector) -> Result<Option<(String, [i32; 7])>, SspError> {
    match &k.unit {
        None => Ok(None),
        Some(u) => Ok(Some((u.clone(), exponents_of(&ssd.units, u, &k.loc)?))),
    }
}

/// The SI unit text of a connector's unit (for the netlist's top-level ports).
fn si_unit_of(ssd: &Ssd, k: &Connector) -> Result<Option<String>, SspError> {
    Ok(unit_of(ssd, k)?
        .map(|(_, [kg, m, s, a, kk, mol, cd])| {
            Dimension([m, kg, s, a, kk, mol, cd].map(|e| e.clamp(-127, 127) as i8)).si_string()
        })
        .filter(|u| !u.is_empty() && u != "1"))
}

fn exponents_text(e: [i32; 7]) -> String {
    let parts: Vec<String> = ["kg", "m", "s", "A", "K", "mol", "cd"]
        .iter()
        .zip(e)
        .filter(|(_, x)| *x != 0)
        .map(|(n, x)| format!("{n}={x}"))
        .collect();
    if parts.is_empty() {
        "dimensionless".into()
    } else {
        parts.join(" ")
    }
}

/// Words the netlist language reserves, which cannot name a component or connector.
const RESERVED: [&str; 24] = [
    "model",
    "end",
    "equation",
    "connect",
    "input",
    "output",
    "parameter",
    "Real",
    "Integer",
    "Boolean",
    "annotation",
    "extends",
    "for",
    "if",
    "then",
    "else",
    "when",
    "and",
    "or",
    "not",
    "true",
    "false",
    "each",
    "import",
];

fn is_identifier(name: &str) -> bool {
    let mut chars = name.chars();
    chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
        && !RESERVED.contains(&name)
}

fn check_name(name: &str, what: &str, at: &Loc) -> Result<(), SspError> {
    if is_identifier(name) {
        Ok(())
    } else {
        Err(at.error(format!(
            "{what} name `{name}` is not supported: names of letters, digits and `_` (not a keyword) are"
        )))
    }
}

/// A connector of a component names an FMU variable: an identifier, or an element
/// `name[k]` of a vector the FMU lists one by one.
fn check_connector_name(k: &Connector) -> Result<(), SspError> {
    let base = match k.name.strip_suffix(']').and_then(|r| r.split_once('[')) {
        Some((base, index)) if index.parse::<usize>().is_ok_and(|i| i > 0) => base,
        _ => k.name.as_str(),
    };
    check_name(base, "connector", &k.loc).map_err(|e| {
        k.loc.error(format!(
            "{} (an FMU variable such as `a.b` or `der(x)` cannot be a port of an FMU block)",
            e.message
        ))
    })
}

fn model_name(name: &str) -> String {
    if is_identifier(name) {
        name.to_string()
    } else {
        "System".to_string()
    }
}

/// Text for inside a model-text string literal.
fn quoted(s: &str) -> String {
    s.replace('\\', "/")
        .replace('"', "'")
        .replace(['\n', '\r'], " ")
}
