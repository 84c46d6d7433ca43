//! `spindle blocks` and `spindle doc BLOCK`: generated from the library's declarations.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use spindle_components::{library, BlockType, Dimension, ParamKind, ParamValue, Params};

use super::CliError;
use crate::lang::eval::display_param;
use crate::lang::numfmt::Num;

#[derive(clap::Args, Debug)]
#[command(about = "List the library's blocks")]
pub struct BlocksArgs {
    /// Only blocks whose class name contains this text (case-insensitive).
    pub filter: Option<String>,
}

#[derive(clap::Args, Debug)]
#[command(
    about = "Document one library block, or an FMU as a netlist block: ports, parameters, units, defaults",
    after_help = "Examples:\n  spindle doc Blocks.Continuous.FirstOrder\n  spindle doc BouncingBall.fmu    # as Fmi.ModelExchange (or Fmi.CoSimulation)"
)]
pub struct DocArgs {
    /// Block class name, e.g. Blocks.Continuous.FirstOrder, or an FMU file (FILE.fmu).
    pub block: String,
}

/// A declared unit as shown: as written (`rad` stays `rad`), with the quantity's name
/// where it has one; `unspecified` for `""` (a port of any unit).
fn unit_text(unit: &str) -> String {
    let unit = unit.trim();
    if unit.is_empty() {
        return "unspecified".into();
    }
    match Dimension::parse(unit) {
        Ok(d) if !d.is_dimensionless() => match d.quantity_name() {
            Some(q) => format!("{unit}, {q}"),
            None => unit.to_string(),
        },
        _ => unit.to_string(),
    }
}

/// The `spindle blocks` listing.
pub fn blocks_listing(filter: Option<&str>) -> String {
    let mut s = String::new();
    let f = filter.map(|f| f.to_lowercase());
    let types: Vec<&BlockType> = library::all()
        .filter(|t| f.as_ref().is_none_or(|f| t.name.to_lowercase().contains(f)))
        .collect();
    let width = types.iter().map(|t| t.name.len()).max().unwrap_or(0);
    for t in &types {
        let _ = writeln!(s, "{:width$}  {}", t.name, t.description);
    }
    let _ = writeln!(
        s,
        "\n{} block type(s); `spindle doc <name>` documents one.",
        types.len()
    );
    s
}

/// Parameters with defaults filled in (a stand-in for required ones) to learn ports.
fn sample_params(t: &BlockType) -> Params {
    let mut values = BTreeMap::new();
    for p in (t.params)() {
        let v = p.default.clone().unwrap_or_else(|| {
            let x = if p.min.is_finite() && p.min > 1.0 {
                p.min
            } else if p.max < 1.0 {
                p.max
            } else {
                1.0
            };
            match p.kind {
                ParamKind::Real => ParamValue::Real(x),
                ParamKind::Bool => ParamValue::Bool(false),
                ParamKind::Vector => ParamValue::Vector(vec![x]),
                ParamKind::Matrix => ParamValue::Matrix(vec![vec![x]]),
            }
        });
        values.insert(p.name.to_string(), v);
    }
    Params { values }
}

/// The `spindle doc BLOCK` page.
pub fn doc_page(t: &BlockType) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{}\n  {}\n", t.name, t.description);
    let params = (t.params)();
    let _ = writeln!(s, "parameters ({}):", params.len());
    for p in &params {
        let default = match &p.default {
            Some(v) => format!("default {}", display_param(v)),
            None => "required".to_string(),
        };
        let mut range = String::new();
        if p.min == f64::MIN_POSITIVE {
            range.push_str(", > 0");
        } else if p.min.is_finite() {
            let _ = write!(range, ", ≥ {}", Num(p.min));
        }
        if p.max.is_finite() {
            let _ = write!(range, ", ≤ {}", Num(p.max));
        }
        let kind = match p.kind {
            ParamKind::Real => "Real",
            ParamKind::Bool => "Boolean",
            ParamKind::Vector => "Real[:]",
            ParamKind::Matrix => "Real[:,:]",
        };
        let fixed = if p.tunable { "" } else { ", structural" };
        let _ = writeln!(
            s,
            "  {} : {kind} [{}] {default}{range}{fixed}\n      {}",
            p.name,
            unit_text(p.unit),
            p.description
        );
    }
    match (t.build)(&sample_params(t)).ok() {
        Some(b) => {
            interface_sections(&mut s, b.as_ref());
            let note = if params.iter().any(|p| !p.tunable) {
                "\n(port sizes shown for the default parameters; structural parameters change them)\n"
            } else {
                ""
            };
            s.push_str(note);
        }
        None => {
            let _ = writeln!(
                s,
                "\nports: depend on the parameters (no default instance can be built)"
            );
        }
    }
    usage(&mut s, t.name);
    s
}

/// The ports, states and zero crossings of a built block.
fn interface_sections(s: &mut String, b: &dyn spindle_components::Block) {
    {
        {
            let port_list =
                |s: &mut String, title: &str, ports: &[spindle_components::PortSpec]| {
                    let _ = writeln!(s, "\n{title} ({}):", ports.len());
                    for p in ports {
                        let size = if p.size == 1 {
                            String::new()
                        } else {
                            format!("[{}]", p.size)
                        };
                        let default = match p.default {
                            Some(d) if title == "inputs" => {
                                format!(" (default {} when unconnected)", Num(d))
                            }
                            _ => String::new(),
                        };
                        let _ = writeln!(
                            s,
                            "  {}{size} [{}]{default}\n      {}",
                            p.name,
                            unit_text(&p.unit),
                            p.description
                        );
                    }
                };
            port_list(s, "inputs", b.inputs());
            port_list(s, "outputs", b.outputs());
            if !b.states().is_empty() {
                let _ = writeln!(s, "\nstates ({}):", b.states().len());
                for st in b.states() {
                    let _ = writeln!(
                        s,
                        "  {} [{}] nominal {}\n      {}",
                        st.name,
                        unit_text(&st.unit),
                        Num(st.nominal),
                        st.description
                    );
                }
            }
            let crossings = &b.interface().zero_crossings;
            if !crossings.is_empty() {
                let _ = writeln!(s, "\nzero crossings ({}):", crossings.len());
                for z in crossings {
                    let _ = writeln!(s, "  {}\n      {}", z.name, z.description);
                }
            }
        }
    }
}

/// The usage line of a class: `Class instance(…);`.
fn usage(s: &mut String, class: &str) {
    let short = class.rsplit('.').next().unwrap_or(class);
    let inst = {
        let mut c = short.chars();
        match c.next() {
            Some(f) => f.to_lowercase().collect::<String>() + c.as_str(),
            None => "b".into(),
        }
    };
    let _ = writeln!(s, "\nusage:\n  {class} {inst}(…);");
}

/// The `spindle doc FILE.fmu` page: the FMU as the netlist block it makes
/// (`Fmi.ModelExchange` when it implements Model Exchange, else `Fmi.CoSimulation`),
/// its settable parameters and the interface of an instance.
pub fn fmu_doc_page(path: &std::path::Path) -> Result<String, String> {
    use crate::fmu_import::block::{CoSimulationBlock, Master, CO_SIMULATION};
    use crate::fmu_import::me_block::{ModelExchangeBlock, MODEL_EXCHANGE};
    use spindle_fmi::description::{Causality, VariableType};
    let fmu = spindle_fmi::import::Fmu::load(path).map_err(|e| e.to_string())?;
    let md = &fmu.description;
    let me = md.model_exchange.is_some();
    let (class, block): (&str, Box<dyn spindle_components::Block>) = if me {
        let b = ModelExchangeBlock::new(&fmu, "doc", Params::new(), Vec::new())?;
        (MODEL_EXCHANGE, Box::new(b))
    } else {
        // The step does not change the interface.
        let b = CoSimulationBlock::new(
            &fmu,
            "doc",
            1.0,
            Master::default(),
            Params::new(),
            Vec::new(),
        )?;
        (CO_SIMULATION, Box::new(b))
    };
    let mut s = String::new();
    let about = md.description.as_deref().unwrap_or("an imported FMU");
    let _ = writeln!(s, "{} ({class})\n  {about}\n", md.model_name);
    let params: Vec<_> = md
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Parameter)
        .collect();
    let _ = writeln!(s, "FMU parameters ({}):", params.len());
    for v in params {
        let (kind, start, unit) = match &v.ty {
            VariableType::Real { start, unit, .. } => (
                "Real",
                start.map(|x| Num(x).to_string()),
                unit.clone().unwrap_or_default(),
            ),
            VariableType::Integer { start } => {
                ("Integer", start.map(|x| x.to_string()), String::new())
            }
            VariableType::Boolean { start } => {
                ("Boolean", start.map(|x| x.to_string()), String::new())
            }
            VariableType::String { .. } => ("String", None, String::new()),
        };
        let start = start.map(|x| format!(" start {x}")).unwrap_or_default();
        let _ = writeln!(
            s,
            "  {} : {kind} [{}]{start}\n      {}",
            v.name,
            unit_text(&unit),
            v.description.as_deref().unwrap_or("")
        );
    }
    interface_sections(&mut s, block.as_ref());
    let _ = writeln!(
        s,
        "\nusage:\n  {class} name(fmu = \"{}\"{}, <parameter> = …);",
        path.file_name()
            .map(|f| f.to_string_lossy())
            .unwrap_or_default(),
        if me { "" } else { ", communicationStep = h" }
    );
    Ok(s)
}

pub fn run_blocks(a: BlocksArgs) -> Result<(), CliError> {
    print!("{}", blocks_listing(a.filter.as_deref()));
    Ok(())
}

pub fn run_doc(a: DocArgs) -> Result<(), CliError> {
    if a.block.ends_with(".fmu") {
        let page = fmu_doc_page(std::path::Path::new(&a.block)).map_err(CliError::Model)?;
        print!("{page}");
        return Ok(());
    }
    match library::find(&a.block) {
        Some(t) => {
            print!("{}", doc_page(t));
            Ok(())
        }
        None => {
            let help = crate::lang::suggest::did_you_mean(&a.block, library::all().map(|t| t.name))
                .map(|h| format!("\n  help: {h}"))
                .unwrap_or_default();
            Err(CliError::Usage(format!(
                "error: no block type `{}` in the library{help}\n  (`spindle blocks` lists them)",
                a.block
            )))
        }
    }
}
