//! `spindle check FILE`: parse and elaborate only; list what the model contains.

use std::fmt::Write as _;

use spindle_components::Dimension;

use super::CliError;
use crate::lang::eval::display_param;
use crate::model::Override;

#[derive(clap::Args, Debug)]
#[command(
    about = "Parse and elaborate a model; list blocks, parameters, I/O, states and loops",
    after_help = "Example:\n  spindle check models/mass_spring_damper.mo -p mass.m=2*kg"
)]
pub struct CheckArgs {
    /// Model file (.mo).
    pub file: std::path::PathBuf,
    /// Override a parameter, as for `simulate` (`-p rotor.m=20*lb`). Repeatable.
    #[arg(short = 'p', long = "param", value_name = "NAME=VALUE")]
    pub params: Vec<String>,
}

fn unit_text(unit: &str) -> String {
    match Dimension::parse(unit) {
        Ok(d) if d.is_dimensionless() => "1".into(),
        _ if unit.is_empty() => "1".into(),
        _ => unit.to_string(),
    }
}

/// The report printed by `spindle check`.
pub fn report(flat: &crate::lang::FlatModel, system: &spindle_components::System) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "model {} \"{}\"", flat.name, flat.description);
    let e = &flat.experiment;
    let _ = writeln!(
        s,
        "experiment: start {} s, stop {} s, interval {} s, tolerance {}",
        e.start, e.stop, e.interval, e.tolerance
    );
    if !flat.parameters.is_empty() {
        let _ = writeln!(s, "\nmodel parameters ({}):", flat.parameters.len());
        for p in &flat.parameters {
            let _ = writeln!(
                s,
                "  {} = {} [{}]  {}",
                p.name,
                display_param(&p.value),
                if p.unit.is_empty() { "plain" } else { &p.unit },
                p.description
            );
        }
    }
    let _ = writeln!(s, "\nblocks ({}):", flat.blocks.len());
    for b in &flat.blocks {
        let _ = writeln!(
            s,
            "  {}: {}{}",
            b.name,
            b.type_name,
            if b.description.is_empty() {
                String::new()
            } else {
                format!("  \"{}\"", b.description)
            }
        );
        for spec in &b.specs {
            if let Some(v) = b.params.get(spec.name) {
                let given = if b.param_spans.contains_key(spec.name) {
                    ""
                } else {
                    " (default)"
                };
                let _ = writeln!(
                    s,
                    "      {} = {} [{}]{given}  {}",
                    spec.name,
                    display_param(v),
                    unit_text(spec.unit),
                    spec.description
                );
            }
        }
    }
    let io = |s: &mut String, title: &str, v: &[crate::lang::elaborate::FlatIo]| {
        let _ = writeln!(s, "\n{title} ({}):", v.len());
        for x in v {
            let size = if x.size == 1 {
                String::new()
            } else {
                format!("[{}]", x.size)
            };
            let _ = writeln!(
                s,
                "  {}{size} [{}]  {}",
                x.name,
                unit_text(&x.unit),
                x.description
            );
        }
    };
    io(&mut s, "inputs", &flat.inputs);
    io(&mut s, "outputs", &flat.outputs);
    let _ = writeln!(s, "\nconnections: {}", flat.connections.len());
    let _ = writeln!(s, "continuous states: {}", system.state_count());
    let loops = system.algebraic_loops();
    if loops.is_empty() {
        let _ = writeln!(s, "algebraic loops: none");
    } else {
        let _ = writeln!(
            s,
            "algebraic loops: {} (solved implicitly by the DAE solver)",
            loops.len()
        );
        for l in loops {
            let _ = writeln!(s, "  {}", l.join(" → "));
        }
    }
    s
}

pub fn run(a: CheckArgs) -> Result<(), CliError> {
    let overrides = a
        .params
        .iter()
        .map(|s| Override::parse(s).map_err(|e| CliError::Usage(format!("-p: {e}"))))
        .collect::<Result<Vec<_>, _>>()?;
    if !a.file.exists() {
        return Err(CliError::Usage(format!(
            "{}: no such file",
            a.file.display()
        )));
    }
    let name = a.file.display().to_string();
    let text = std::fs::read_to_string(&a.file)
        .map_err(|e| CliError::Model(format!("cannot read {name}: {e}")))?;
    let dir = a.file.parent().map(|p| {
        if p.as_os_str().is_empty() {
            std::path::Path::new(".")
        } else {
            p
        }
    });
    let (flat, system) = crate::lang::load(&name, &text, dir, &overrides)?;
    print!("{}", report(&flat, &system));
    Ok(())
}
