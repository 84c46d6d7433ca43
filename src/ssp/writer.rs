//! A model that is a netlist of FMU blocks written as an SSP 1.0 package: the system
//! structure description (a component per FMU block with its connectors, a connection
//! per `connect`, the model's inputs and outputs as the system's connectors, the units
//! of every connector, the default experiment), the FMUs the netlist references copied
//! into `resources/`, and one parameter set `resources/parameters.ssv` with the values
//! of the FMU parameters the netlist sets, in each FMU variable's own unit. The archive
//! is written all or nothing. A netlist holding native blocks is refused.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use spindle_components::units::Dimension;
use spindle_components::{ParamValue, PortRef};
use spindle_fmi::archive::{self, Entry};
use spindle_fmi::description::{ModelDescription, ScalarVariable, VariableType};

use super::package::SSD_NAME;
use super::parameters::BASE_UNITS;
use crate::lang::elaborate::{FlatBlock, FlatModel};
use crate::lang::numfmt::Num;
use crate::lang::Diagnostics;
use crate::model::Override;

const SSD_NS: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
const SSC_NS: &str = "http://ssp-standard.org/SSP1/SystemStructureCommon";
const SSV_NS: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterValues";
const SSV_NAME: &str = "resources/parameters.ssv";
const CO_SIMULATION: &str = "Fmi.CoSimulation";
const MODEL_EXCHANGE: &str = "Fmi.ModelExchange";
/// FMU block modifiers that configure Spindle's master rather than set an FMU variable.
const MASTER_SETTINGS: [&str; 6] = [
    "communicationStep",
    "gaussSeidel",
    "extrapolation",
    "maxOutputJump",
    "isolated",
    "callTimeout",
];

/// What was written.
#[derive(Clone, Debug)]
pub struct Exported {
    pub path: PathBuf,
    pub components: usize,
    pub connections: usize,
    pub parameters: usize,
    pub fmus: usize,
    /// What the package does not carry and how to get it back.
    pub notes: Vec<String>,
}

/// Why a model was not exported.
#[derive(Debug)]
pub enum ExportError {
    /// The model does not load.
    Model(Diagnostics),
    /// It loads but is not a netlist of FMU blocks an SSP can hold.
    Refused(String),
    /// Reading an FMU or writing the package failed.
    Failed(String),
}

/// One FMU block as a component.
struct Part<'a> {
    block: &'a FlatBlock,
    md: ModelDescription,
    resource: String,
}

/// Exports the model in `model` (with `overrides`) as the SSP package `out`.
pub fn export(model: &Path, out: &Path, overrides: &[Override]) -> Result<Exported, ExportError> {
    let text = std::fs::read_to_string(model)
        .map_err(|e| ExportError::Failed(format!("{}: cannot read: {e}", model.display())))?;
    let dir = model
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let (flat, _system) =
        crate::lang::load(&model.display().to_string(), &text, Some(dir), overrides)
            .map_err(ExportError::Model)?;
    let parts = parts(&flat)?;
    let mut notes = Vec::new();
    let steps: Vec<f64> = parts
        .iter()
        .filter_map(|p| match p.block.params.get("communicationStep") {
            Some(ParamValue::Real(h)) => Some(*h),
            _ => None,
        })
        .collect();
    if let Some(h) = steps.first() {
        let same = steps.iter().all(|x| x == h);
        notes.push(if same {
            format!("an SSP does not carry the communication step: run the package with `--interval {}` to step as the netlist does", Num(*h))
        } else {
            "an SSP does not carry the communication steps, which differ between the blocks: the package runs every FMU at one step (`--interval`)".to_string()
        });
    }
    if parts.iter().any(|p| {
        ["gaussSeidel", "extrapolation", "maxOutputJump"]
            .iter()
            .any(|k| p.block.params.contains_key(*k))
    }) {
        notes.push("the master settings (`order`, `extrapolation`, `maxOutputJump`) are not part of the package: it runs Jacobi with held outputs".into());
    }
    let mut units = UnitTable::default();
    let connections = connections(&flat, &parts)?;
    let (ssv, parameters) = parameter_set(&flat, &parts, &mut units)?;
    let ssd = description(&flat, &parts, &connections, parameters > 0, &mut units)?;
    let mut entries = vec![Entry::file(SSD_NAME, ssd)];
    if parameters > 0 {
        entries.push(Entry::file(SSV_NAME, ssv));
    }
    let mut copied = BTreeMap::new();
    for p in &parts {
        if copied.contains_key(&p.resource) {
            continue;
        }
        let path = p.block.fmu.as_ref().expect("parts are FMU blocks");
        let bytes = std::fs::read(path)
            .map_err(|e| ExportError::Failed(format!("{}: cannot read: {e}", path.display())))?;
        copied.insert(p.resource.clone(), ());
        let mut e = Entry::file(&p.resource, bytes);
        // an FMU is already compressed
        e.compress = false;
        entries.push(e);
    }
    spindle_fmi::atomic_file::write(out, |w| {
        let zip = archive::pack_to(std::io::Cursor::new(Vec::new()), &entries)?;
        w.write_all(&zip.into_inner())
    })
    .map_err(|e| ExportError::Failed(format!("{}: cannot write: {e}", out.display())))?;
    Ok(Exported {
        path: out.to_path_buf(),
        components: parts.len(),
        connections: connections.len(),
        parameters,
        fmus: copied.len(),
        notes,
    })
}

/// The FMU blocks of a flat netlist with their descriptions and resource names; a native
/// block, a block inside a sub-model or an array, and a vector top-level port are refused.
fn parts(flat: &FlatModel) -> Result<Vec<Part<'_>>, ExportError> {
    let native: Vec<String> = flat
        .blocks
        .iter()
        .filter(|b| b.type_name != CO_SIMULATION && b.type_name != MODEL_EXCHANGE)
        .map(|b| format!("`{}` ({})", b.name, b.type_name))
        .collect();
    if !native.is_empty() {
        return Err(ExportError::Refused(format!(
            "an SSP holds FMU blocks only; {} native: {} — export each native part as an FMU (`spindle export`) and use it as an Fmi.CoSimulation block",
            if native.len() == 1 { "this block is" } else { "these blocks are" },
            native.join(", ")
        )));
    }
    if flat.blocks.is_empty() {
        return Err(ExportError::Refused(
            "the model has no FMU blocks to export".into(),
        ));
    }
    for io in flat.inputs.iter().chain(&flat.outputs) {
        if io.size != 1 {
            return Err(ExportError::Refused(format!(
                "the top-level port `{}` is a vector: only scalar system connectors are exported",
                io.name
            )));
        }
    }
    let mut used: BTreeMap<String, PathBuf> = BTreeMap::new();
    let mut out = Vec::new();
    for b in &flat.blocks {
        if !b
            .name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_')
        {
            return Err(ExportError::Refused(format!(
                "`{}` is inside a sub-model or an array: only a flat netlist of FMU blocks is exported",
                b.name
            )));
        }
        let path = b.fmu.clone().expect("an FMU block records its file");
        let md = spindle_fmi::import::read_description(&path)
            .map_err(|e| ExportError::Failed(e.to_string()))?;
        let resource = resource_name(&path, &mut used);
        out.push(Part {
            block: b,
            md,
            resource,
        });
    }
    Ok(out)
}

/// `resources/<file name>`, made unique when two different FMUs share a file name.
fn resource_name(path: &Path, used: &mut BTreeMap<String, PathBuf>) -> String {
    let canonical = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
    let stem = path
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("component");
    let safe: String = stem
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "-_.".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect();
    for k in 1.. {
        let name = if k == 1 {
            format!("resources/{safe}.fmu")
        } else {
            format!("resources/{safe}_{k}.fmu")
        };
        match used.get(&name) {
            Some(p) if *p == canonical => return name,
            Some(_) => continue,
            None => {
                used.insert(name.clone(), canonical);
                return name;
            }
        }
    }
    unreachable!("some name is free")
}

/// A connection as (start element, start connector, end element, end connector); the
/// system's own connectors have no element.
type Link = (Option<String>, String, Option<String>, String);

fn connections(flat: &FlatModel, parts: &[Part]) -> Result<Vec<Link>, ExportError> {
    let mut out = Vec::new();
    for c in &flat.connections {
        let from = scalar_ends(&c.from, parts)?;
        let to = scalar_ends(&c.to, parts)?;
        for ((fe, fc), (te, tc)) in from.into_iter().zip(to) {
            out.push((fe, fc, te, tc));
        }
    }
    Ok(out)
}

/// The scalar connectors a port reference covers: `x[k]` for each element of a vector port.
fn scalar_ends(r: &PortRef, parts: &[Part]) -> Result<Vec<(Option<String>, String)>, ExportError> {
    let Some(port) = &r.port else {
        return Ok(vec![(None, r.instance.clone())]);
    };
    let part = parts
        .iter()
        .find(|p| p.block.name == r.instance)
        .ok_or_else(|| ExportError::Refused(format!("`{r}` is not a port of an FMU block")))?;
    let spec = part
        .block
        .inputs
        .iter()
        .chain(&part.block.outputs)
        .find(|s| &s.name == port)
        .ok_or_else(|| ExportError::Refused(format!("`{r}`: no such port")))?;
    let element = Some(r.instance.clone());
    Ok(match (r.element, spec.size) {
        (Some(k), _) => vec![(element, format!("{port}[{}]", k + 1))],
        (None, 1) => vec![(element, port.clone())],
        (None, n) => (1..=n)
            .map(|k| (element.clone(), format!("{port}[{k}]")))
            .collect(),
    })
}

/// Units used by the connectors and parameters, defined once each in `ssd:Units`.
#[derive(Default)]
struct UnitTable {
    units: BTreeMap<String, ([i32; 8], f64, f64)>,
}

impl UnitTable {
    /// The unit of an FMU variable (its own definition, else an SI name), recorded.
    fn of_variable(&mut self, md: &ModelDescription, v: &ScalarVariable) -> Option<String> {
        let VariableType::Real { unit: Some(u), .. } = &v.ty else {
            return None;
        };
        if let Some(d) = md.unit_definitions.iter().find(|d| &d.name == u) {
            self.units
                .entry(u.clone())
                .or_insert((d.base, d.factor, d.offset));
            return Some(u.clone());
        }
        self.of_si(u)
    }

    /// A Spindle SI unit string, recorded with its BaseUnit exponents.
    fn of_si(&mut self, unit: &str) -> Option<String> {
        if unit.is_empty() {
            return None;
        }
        let d = Dimension::parse(unit).ok()?;
        let [m, kg, s, a, k, mol, cd] = d.0.map(i32::from);
        self.units
            .entry(unit.to_string())
            .or_insert(([kg, m, s, a, k, mol, cd, 0], 1.0, 0.0));
        Some(unit.to_string())
    }

    fn xml(&self, out: &mut String, prefix: &str) {
        if self.units.is_empty() {
            return;
        }
        let _ = writeln!(out, "  <{prefix}:Units>");
        for (name, (base, factor, offset)) in &self.units {
            let mut attrs = String::new();
            for (n, e) in BASE_UNITS.iter().zip(base) {
                if *e != 0 {
                    let _ = write!(attrs, " {n}=\"{e}\"");
                }
            }
            if *factor != 1.0 {
                let _ = write!(attrs, " factor=\"{}\"", Num(*factor));
            }
            if *offset != 0.0 {
                let _ = write!(attrs, " offset=\"{}\"", Num(*offset));
            }
            let _ = writeln!(
                out,
                "    <ssc:Unit name=\"{}\">\n      <ssc:BaseUnit{attrs}/>\n    </ssc:Unit>",
                esc(name)
            );
        }
        let _ = writeln!(out, "  </{prefix}:Units>");
    }
}

/// The FMU parameters a block sets (its modifiers other than the master's settings).
fn set_parameters<'a>(p: &'a Part) -> impl Iterator<Item = (&'a String, &'a ParamValue)> + 'a {
    p.block
        .params
        .iter()
        .filter(|(k, _)| !MASTER_SETTINGS.contains(&k.as_str()))
}

/// `parameters.ssv`: every set FMU parameter as `component.variable`, in the variable's
/// own unit; and how many there are.
fn parameter_set(
    flat: &FlatModel,
    parts: &[Part],
    units: &mut UnitTable,
) -> Result<(String, usize), ExportError> {
    let mut body = String::new();
    let mut count = 0;
    let mut set_units = UnitTable::default();
    for p in parts {
        for (name, value) in set_parameters(p) {
            let var = p.md.variable(name).ok_or_else(|| {
                ExportError::Refused(format!(
                    "`{}.{name}` is not a variable of its FMU",
                    p.block.name
                ))
            })?;
            let (element, attrs) = match (&var.ty, value) {
                (VariableType::Real { .. }, ParamValue::Real(si)) => {
                    let raw = crate::fmu_import::fmu_unit_from_si(&p.md, var, *si);
                    let unit = set_units.of_variable(&p.md, var);
                    units.of_variable(&p.md, var);
                    let unit = unit
                        .map(|u| format!(" unit=\"{}\"", esc(&u)))
                        .unwrap_or_default();
                    ("Real", format!("value=\"{}\"{unit}", Num(raw)))
                }
                (VariableType::Integer { .. }, ParamValue::Real(x)) => {
                    ("Integer", format!("value=\"{}\"", *x as i64))
                }
                (VariableType::Boolean { .. }, ParamValue::Bool(b)) => {
                    ("Boolean", format!("value=\"{b}\""))
                }
                (VariableType::Boolean { .. }, ParamValue::Real(x)) => {
                    ("Boolean", format!("value=\"{}\"", *x != 0.0))
                }
                _ => {
                    return Err(ExportError::Refused(format!(
                        "`{}.{name}`: a value of this type cannot be written to a parameter set",
                        p.block.name
                    )))
                }
            };
            let _ = writeln!(
                body,
                "    <ssv:Parameter name=\"{}.{}\">\n      <ssv:{element} {attrs}/>\n    </ssv:Parameter>",
                esc(&p.block.name),
                esc(name)
            );
            count += 1;
        }
    }
    let mut out = String::new();
    let _ = writeln!(out, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
    let _ = writeln!(
        out,
        "<ssv:ParameterSet xmlns:ssv=\"{SSV_NS}\" xmlns:ssc=\"{SSC_NS}\" version=\"1.0\" name=\"{}\">",
        esc(&flat.name)
    );
    let _ = writeln!(out, "  <ssv:Parameters>\n{body}  </ssv:Parameters>");
    set_units.xml(&mut out, "ssv");
    let _ = writeln!(out, "</ssv:ParameterSet>");
    Ok((out, count))
}

/// `SystemStructure.ssd`.
fn description(
    flat: &FlatModel,
    parts: &[Part],
    links: &[Link],
    with_parameters: bool,
    units: &mut UnitTable,
) -> Result<String, ExportError> {
    let mut out = String::new();
    let _ = writeln!(out, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
    let _ = writeln!(
        out,
        "<ssd:SystemStructureDescription xmlns:ssd=\"{SSD_NS}\" xmlns:ssc=\"{SSC_NS}\" xmlns:ssv=\"{SSV_NS}\" version=\"1.0\" name=\"{}\" generationTool=\"Spindle {}\">",
        esc(&flat.name),
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(
        out,
        "  <ssd:System name=\"{}\" description=\"{}\">",
        esc(&flat.name),
        esc(&flat.description)
    );
    let mut system = String::new();
    for (io, kind) in flat
        .inputs
        .iter()
        .map(|i| (i, "input"))
        .chain(flat.outputs.iter().map(|o| (o, "output")))
    {
        let unit = units.of_si(&io.unit);
        connector(
            &mut system,
            "      ",
            &io.name,
            kind,
            "Real",
            unit.as_deref(),
            &io.description,
        );
    }
    if !system.is_empty() {
        let _ = writeln!(out, "    <ssd:Connectors>\n{system}    </ssd:Connectors>");
    }
    if with_parameters {
        let _ = writeln!(
            out,
            "    <ssd:ParameterBindings>\n      <ssd:ParameterBinding source=\"{SSV_NAME}\"/>\n    </ssd:ParameterBindings>"
        );
    }
    let _ = writeln!(out, "    <ssd:Elements>");
    for p in parts {
        component(&mut out, p, units)?;
    }
    let _ = writeln!(out, "    </ssd:Elements>");
    if !links.is_empty() {
        let _ = writeln!(out, "    <ssd:Connections>");
        for (se, sc, ee, ec) in links {
            let start = se
                .as_ref()
                .map(|e| format!(" startElement=\"{}\"", esc(e)))
                .unwrap_or_default();
            let end = ee
                .as_ref()
                .map(|e| format!(" endElement=\"{}\"", esc(e)))
                .unwrap_or_default();
            let _ = writeln!(
                out,
                "      <ssd:Connection{start} startConnector=\"{}\"{end} endConnector=\"{}\"/>",
                esc(sc),
                esc(ec)
            );
        }
        let _ = writeln!(out, "    </ssd:Connections>");
    }
    let _ = writeln!(out, "  </ssd:System>");
    units.xml(&mut out, "ssd");
    let _ = writeln!(
        out,
        "  <ssd:DefaultExperiment startTime=\"{}\" stopTime=\"{}\"/>",
        Num(flat.experiment.start),
        Num(flat.experiment.stop)
    );
    let _ = writeln!(out, "</ssd:SystemStructureDescription>");
    Ok(out)
}

fn component(out: &mut String, p: &Part, units: &mut UnitTable) -> Result<(), ExportError> {
    let b = p.block;
    let implementation = if b.type_name == MODEL_EXCHANGE {
        "ModelExchange"
    } else {
        "CoSimulation"
    };
    let _ = writeln!(
        out,
        "      <ssd:Component name=\"{}\" type=\"application/x-fmu-sharedlibrary\" source=\"{}\" implementation=\"{implementation}\" description=\"{}\">",
        esc(&b.name),
        esc(&p.resource),
        esc(&b.description)
    );
    let _ = writeln!(out, "        <ssd:Connectors>");
    let mut scalars: Vec<(String, &str)> = Vec::new();
    for (specs, kind) in [(&b.inputs, "input"), (&b.outputs, "output")] {
        for s in specs {
            if s.size == 1 {
                scalars.push((s.name.clone(), kind));
            } else {
                scalars.extend((1..=s.size).map(|k| (format!("{}[{k}]", s.name), kind)));
            }
        }
    }
    scalars.extend(set_parameters(p).map(|(n, _)| (n.clone(), "parameter")));
    for (name, kind) in scalars {
        let var = p.md.variable(&name).ok_or_else(|| {
            ExportError::Refused(format!("`{}.{name}` is not a variable of its FMU", b.name))
        })?;
        let ty = match var.ty {
            VariableType::Real { .. } => "Real",
            VariableType::Integer { .. } => "Integer",
            VariableType::Boolean { .. } => "Boolean",
            VariableType::String { .. } => "String",
        };
        let unit = units.of_variable(&p.md, var);
        let description = var.description.clone().unwrap_or_default();
        connector(
            out,
            "          ",
            &name,
            kind,
            ty,
            unit.as_deref(),
            &description,
        );
    }
    let _ = writeln!(out, "        </ssd:Connectors>");
    let _ = writeln!(out, "      </ssd:Component>");
    Ok(())
}

fn connector(
    out: &mut String,
    indent: &str,
    name: &str,
    kind: &str,
    ty: &str,
    unit: Option<&str>,
    description: &str,
) {
    let description = if description.is_empty() {
        String::new()
    } else {
        format!(" description=\"{}\"", esc(description))
    };
    let unit = unit
        .map(|u| format!(" unit=\"{}\"", esc(u)))
        .unwrap_or_default();
    let _ = writeln!(
        out,
        "{indent}<ssd:Connector name=\"{}\" kind=\"{kind}\"{description}>\n{indent}  <ssc:{ty}{unit}/>\n{indent}</ssd:Connector>",
        esc(name)
    );
}

/// Text for an XML attribute value.
fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&apos;")
}
