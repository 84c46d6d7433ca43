//! `spindle ssp info FILE.ssp`: what an SSP package declares (components, connectors with
//! units, connections, parameter bindings, default experiment), read and checked without
//! loading any FMU binary. Also how a package's load error becomes a CLI error.

use std::fmt::Write as _;
use std::path::PathBuf;

use super::CliError;
use crate::lang::numfmt::Num;
use crate::ssp::{Connector, LoadError, ParamValue, Parameter, Ssd};

#[derive(clap::Args, Debug)]
#[command(about = "Inspect an SSP 1.0 or 2.0 package (.ssp, or a bare .ssd)")]
pub struct SspArgs {
    #[command(subcommand)]
    pub command: SspCommand,
}

#[derive(clap::Subcommand, Debug)]
pub enum SspCommand {
    /// Components, connectors with units, connections, parameter bindings and the
    /// default experiment; the package is checked as `simulate` checks it.
    Info(InfoArgs),
}

#[derive(clap::Args, Debug)]
pub struct InfoArgs {
    /// The package (.ssp) or system structure description (.ssd).
    pub file: PathBuf,
}

pub fn run(a: SspArgs) -> Result<(), CliError> {
    match a.command {
        SspCommand::Info(i) => info(i),
    }
}

/// A package that cannot be read is a model error (its message names the file inside it).
pub fn load_error(e: LoadError) -> CliError {
    match e {
        LoadError::Package(e) => CliError::Model(format!("error: {e}")),
        LoadError::Model(d) => d.into(),
    }
}

fn info(a: InfoArgs) -> Result<(), CliError> {
    if !a.file.is_file() {
        return Err(CliError::Usage(format!(
            "{}: no such file",
            a.file.display()
        )));
    }
    let ssd = crate::ssp::read(&a.file).map_err(|e| CliError::Model(format!("error: {e}")))?;
    print!("{}", render(&ssd));
    Ok(())
}

fn render(ssd: &Ssd) -> String {
    let s = &ssd.system;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "SSP {} system structure `{}`, system `{}`",
        ssd.version, ssd.name, s.name
    );
    let e = &ssd.experiment;
    let _ = writeln!(
        out,
        "default experiment: start {}, stop {}",
        e.start
            .map_or("(not given)".into(), |x| format!("{} s", Num(x))),
        e.stop
            .map_or("(not given)".into(), |x| format!("{} s", Num(x)))
    );
    let _ = writeln!(out, "\ncomponents ({}):", s.components.len());
    for c in &s.components {
        let _ = writeln!(
            out,
            "  {}: FMU {} (implementation {})",
            c.name,
            c.fmu_name,
            c.implementation.as_deref().unwrap_or("any")
        );
    }
    let _ = writeln!(out, "\nconnectors:");
    let _ = writeln!(out, "  {:<28} {:<20} {:<8} unit", "name", "kind", "type");
    let system = s.connectors.iter().map(|k| (k.name.clone(), k));
    let components = s.components.iter().flat_map(|c| {
        c.connectors
            .iter()
            .map(move |k| (format!("{}.{}", c.name, k.name), k))
    });
    for (name, k) in system.chain(components) {
        connector_row(&mut out, &name, k);
    }
    let _ = writeln!(out, "\nconnections ({}):", s.connections.len());
    for c in &s.connections {
        let _ = writeln!(out, "  {} -> {}", c.start(), c.end());
    }
    let bound: Vec<(String, &Parameter)> = s
        .components
        .iter()
        .flat_map(|c| {
            c.bindings
                .iter()
                .map(move |p| (format!("{}.{}", c.name, p.name), p))
        })
        .chain(s.bindings.iter().map(|p| (p.name.clone(), p)))
        .collect();
    let _ = writeln!(out, "\nparameter bindings ({}):", bound.len());
    for (name, p) in bound {
        let value = match &p.value {
            ParamValue::Real(x) => Num(*x).to_string(),
            ParamValue::Integer(i) => i.to_string(),
            ParamValue::Boolean(b) => b.to_string(),
        };
        let unit = p
            .unit
            .as_deref()
            .map(|u| format!(" {u}"))
            .unwrap_or_default();
        let _ = writeln!(out, "  {name} = {value}{unit}  ({})", p.loc.file);
    }
    if !ssd.units.is_empty() {
        let _ = writeln!(out, "\nunits:");
        for u in &ssd.units {
            let base: Vec<String> = crate::ssp::BASE_UNITS
                .iter()
                .zip(u.base)
                .filter(|(_, e)| *e != 0)
                .map(|(n, e)| format!("{n}={e}"))
                .collect();
            let _ = writeln!(
                out,
                "  {}: {} factor {} offset {}",
                u.name,
                if base.is_empty() {
                    "dimensionless".into()
                } else {
                    base.join(" ")
                },
                Num(u.factor),
                Num(u.offset)
            );
        }
    }
    out
}

fn connector_row(out: &mut String, name: &str, k: &Connector) {
    let _ = writeln!(
        out,
        "  {:<28} {:<20} {:<8} {}",
        name,
        k.kind.as_str(),
        k.ty.as_str(),
        k.unit.as_deref().unwrap_or("")
    );
}
