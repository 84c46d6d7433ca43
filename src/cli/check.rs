//! `spindle check FILE`: parse and elaborate only; list what the model contains.

use std::fmt::Write as _;

use spindle_components::ParamValue;

use super::CliError;
use crate::lang::eval::display_param_compact;
use crate::lang::numfmt::Num;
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

/// Width of wrapped text in the report.
const WRAP: usize = 88;

/// Splits `text` into lines of at most `width` characters at spaces (a longer word
/// stays whole).
fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines = Vec::new();
    for para in text.lines() {
        let mut line = String::new();
        for word in para.split_whitespace() {
            if !line.is_empty() && line.chars().count() + 1 + word.chars().count() > width {
                lines.push(std::mem::take(&mut line));
            }
            if !line.is_empty() {
                line.push(' ');
            }
            line.push_str(word);
        }
        lines.push(line);
    }
    lines
}

/// ` [unit]` after a value, as declared (`rad` stays `rad`); nothing for a plain or
/// dimensionless number.
fn unit_suffix(unit: &str) -> String {
    match unit.trim() {
        "" | "1" => String::new(),
        u => format!(" [{u}]"),
    }
}

/// `name = value [unit]` for a listing at `indent`. A matrix too long for one line gets
/// one row per line, aligned under its first row.
fn value_line(indent: usize, name: &str, v: &ParamValue, unit: &str) -> String {
    const WIDE: usize = 72;
    let pad = " ".repeat(indent);
    let one = display_param_compact(v);
    let value = match v {
        ParamValue::Matrix(_) if one.chars().count() > WIDE && one.contains("; ") => {
            let lead = " ".repeat(indent + name.chars().count() + 4);
            one.replace("; ", &format!(";\n{lead}"))
        }
        _ => one,
    };
    format!("{pad}{name} = {value}{}", unit_suffix(unit))
}

/// The report printed by `spindle check`.
pub fn report(flat: &crate::lang::FlatModel, system: &spindle_components::System) -> String {
    let mut s = String::new();
    let head = format!("model {} \"{}\"", flat.name, flat.description);
    if head.chars().count() <= WRAP {
        let _ = writeln!(s, "{head}");
    } else {
        let _ = writeln!(s, "model {}", flat.name);
        for line in wrap(&flat.description, WRAP - 2) {
            let _ = writeln!(s, "  {line}");
        }
    }
    let e = &flat.experiment;
    let _ = writeln!(
        s,
        "experiment: start {} s, stop {} s, interval {} s, tolerance {}",
        Num(e.start),
        Num(e.stop),
        Num(e.interval),
        Num(e.tolerance)
    );
    if !flat.parameters.is_empty() {
        let _ = writeln!(s, "\nmodel parameters ({}):", flat.parameters.len());
        for p in &flat.parameters {
            let _ = writeln!(
                s,
                "{}  {}",
                value_line(2, &p.name, &p.value, &p.unit),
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
                    "{}{given}  {}",
                    value_line(6, spec.name, v, spec.unit),
                    spec.description
                );
            }
        }
        if b.specs.is_empty() {
            external_interface(&mut s, b);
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
                "  {}{size}{}  {}",
                x.name,
                unit_suffix(&x.unit),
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
        let torn = system.torn_signals();
        for (l, signals) in loops.iter().zip(system.algebraic_loop_signals()) {
            let _ = writeln!(s, "  {}", l.join(" → "));
            let cut: Vec<&str> = signals
                .iter()
                .filter(|n| torn.contains(n))
                .map(String::as_str)
                .collect();
            let _ = writeln!(
                s,
                "    through {}; torn at {}",
                signals.join(", "),
                if cut.is_empty() {
                    "an input of the loop".to_string()
                } else {
                    cut.join(", ")
                }
            );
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

/// A block whose interface comes from outside the library (an imported FMU): the values
/// it was given, then its ports, which only it knows.
fn external_interface(s: &mut String, b: &crate::lang::elaborate::FlatBlock) {
    for (name, v) in &b.params {
        let _ = writeln!(s, "{}", value_line(6, name, v, ""));
    }
    let ports = [("input", &b.inputs), ("output", &b.outputs)];
    for (kind, list) in ports {
        for p in list.iter() {
            let size = if p.size > 1 {
                format!("[{}]", p.size)
            } else {
                String::new()
            };
            let _ = writeln!(
                s,
                "      {kind} {}{size}{}  {}",
                p.name,
                unit_suffix(&p.unit),
                p.description
            );
        }
    }
    for x in &b.states {
        let _ = writeln!(
            s,
            "      state {}{}  {}",
            x.name,
            unit_suffix(&x.unit),
            x.description
        );
    }
}
