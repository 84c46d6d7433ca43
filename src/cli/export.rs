//! `spindle export`: packs a model (or one library block) as an FMI 2.0 (or, with
//! `--fmi 3`, FMI 3.0) Model Exchange and Co-Simulation FMU through [`crate::export`], reports what it wrote and, with
//! `--check`, checks it as an importer would.

use std::path::{Path, PathBuf};
use std::time::Instant;

use super::CliError;
use crate::export::{self, model_identifier, ExportError, Request, Source};
use crate::model::Override;

#[derive(clap::Args, Debug)]
#[command(
    about = "Export a model (or one library block) as an FMI 2.0 (or 3.0) FMU for Model Exchange and Co-Simulation",
    after_help = "The FMU's binary is Spindle's generic runtime library, copied, not compiled: \
$SPINDLE_FMU_RUNTIME if set; else the portable build (glibc 2.17 baseline, no debug \
information) in target/x86_64-unknown-linux-gnu/fmu/, made by `cargo zigbuild \
--profile fmu --lib --target x86_64-unknown-linux-gnu.2.17`, unless a source file is newer \
than it; else, with a warning, libspindle.so next to this executable or in deps/ next to \
it, the newer of the two (this machine's glibc, with debug line tables).\n\n\
Examples:\n  spindle export models/amb_rig.mo -o amb_rig.fmu\n  \
spindle export models/mass_spring_damper.mo -o msd.fmu -p m=2 --interface inputs,outputs\n  \
spindle export --block Sensors.EddyCurrent -o sensor.fmu\n  \
spindle export models/mass_spring_damper.mo --fmi 3 -o msd3.fmu\n  \
spindle export --ssp system.ssp netlist_of_fmus.mo"
)]
pub struct ExportArgs {
    /// Model file (.mo); not with --block.
    #[arg(required_unless_present_any = ["block", "builtin_test_model"], conflicts_with = "block")]
    pub file: Option<PathBuf>,
    /// The FMU to write (`NAME.fmu`; NAME, made a C identifier, is the modelIdentifier).
    #[arg(
        short = 'o',
        long = "out",
        value_name = "NAME.fmu",
        required_unless_present = "ssp"
    )]
    pub out: Option<PathBuf>,
    /// Instead of an FMU, write the model — a netlist of FMU blocks — as an SSP 1.0
    /// package: the system structure, the FMUs it uses and a parameter set.
    #[arg(long, value_name = "OUT.ssp", conflicts_with_all = ["out", "block", "builtin_test_model", "interface", "check", "fmi"])]
    pub ssp: Option<PathBuf>,
    /// Override a parameter before export, e.g. `-p rotor.m=20*lb`. Repeatable.
    #[arg(short = 'p', long = "param", value_name = "NAME=VALUE")]
    pub params: Vec<String>,
    /// Variable groups the FMU exposes, comma-separated, from inputs, outputs,
    /// parameters, states (default: all four). Model Exchange needs the states: a
    /// model with states exported without them is a Co-Simulation FMU only.
    #[arg(long, value_name = "GROUPS", value_delimiter = ',')]
    pub interface: Vec<String>,
    /// Export one library block with default parameters (its ports become the FMU's
    /// inputs and outputs), e.g. `Sensors.EddyCurrent`.
    #[arg(long, value_name = "CLASS")]
    pub block: Option<String>,
    /// After writing, check the FMU as an importer would: the functions the standard
    /// requires exported (34 + 10 for FMI 2.0, 75 for FMI 3.0), the glibc versions the
    /// binary needs, modelDescription.xml against the version's rules, and every
    /// settable parameter set, initialised and read back.
    #[arg(long)]
    pub check: bool,
    /// FMI version of the FMU: 2 (FMI 2.0) or 3 (FMI 3.0: vector ports and parameter
    /// arrays become array variables with dimensions; same runtime, same resources).
    #[arg(long, value_name = "VERSION", default_value_t = 2, value_parser = clap::value_parser!(u8).range(2..=3))]
    pub fmi: u8,
    /// (Testing) export the runtime's built-in oscillator instead of a model.
    #[arg(long, hide = true)]
    pub builtin_test_model: bool,
}

pub fn run(a: ExportArgs) -> Result<(), CliError> {
    let t_start = Instant::now();
    let overrides = a
        .params
        .iter()
        .map(|s| Override::parse(s).map_err(|e| CliError::Usage(format!("-p: {e}"))))
        .collect::<Result<Vec<_>, _>>()?;
    if let Some(ssp) = &a.ssp {
        let file = a
            .file
            .as_deref()
            .expect("clap requires FILE without --block");
        return export_ssp(file, ssp, &overrides, t_start);
    }
    let out = a.out.clone().expect("clap requires -o without --ssp");
    let source = if a.builtin_test_model {
        Source::BuiltinOscillator
    } else if let Some(class) = &a.block {
        Source::Block(class.clone())
    } else {
        Source::File(a.file.clone().expect("clap requires FILE without --block"))
    };
    if out.extension().and_then(|e| e.to_str()) == Some("fmu") {
        super::output::prepare_file("-o", &out)?;
    }
    let request = Request {
        source,
        out: out.clone(),
        overrides,
        interface: a.interface.clone(),
        fmi: a.fmi,
    };
    let done = export::export(&request).map_err(|e| match e {
        ExportError::Usage(m) => CliError::Usage(m),
        ExportError::Model(d) => CliError::from(d),
        ExportError::Failed(m) => CliError::Model(m),
    })?;
    for w in &done.warnings {
        eprintln!("warning: {w}");
    }
    for n in &done.notes {
        eprintln!("note: {n}");
    }
    eprintln!(
        "wrote {} (FMI {}.0 {}; {} inputs, {} outputs, {} parameters, {} calculated parameters, {} states, {} event indicators; GUID {}) in {:.2} s",
        done.path.display(),
        a.fmi,
        if done.model_exchange { "Model Exchange and Co-Simulation" } else { "Co-Simulation" },
        done.inputs,
        done.outputs,
        done.parameters,
        done.calculated_parameters,
        done.states,
        done.event_indicators,
        done.guid,
        t_start.elapsed().as_secs_f64()
    );
    if a.check {
        check_exported(&out)?;
    }
    Ok(())
}

/// `--ssp`: a netlist of FMU blocks as an SSP package.
fn export_ssp(
    model: &Path,
    out: &Path,
    overrides: &[Override],
    t_start: Instant,
) -> Result<(), CliError> {
    super::output::prepare_file("--ssp", out)?;
    let done = crate::ssp::export(model, out, overrides).map_err(|e| match e {
        crate::ssp::ExportError::Model(d) => CliError::from(d),
        crate::ssp::ExportError::Refused(m) => {
            CliError::Model(format!("error: {}: {m}", model.display()))
        }
        crate::ssp::ExportError::Failed(m) => CliError::Model(format!("error: {m}")),
    })?;
    for n in &done.notes {
        eprintln!("note: {n}");
    }
    eprintln!(
        "wrote {} (SSP 1.0; {} components, {} FMUs, {} connections, {} parameter values) in {:.2} s",
        done.path.display(),
        done.components,
        done.fmus,
        done.connections,
        done.parameters,
        t_start.elapsed().as_secs_f64()
    );
    Ok(())
}

/// `--check`: prints each finding; any failure makes the command fail.
fn check_exported(fmu: &Path) -> Result<(), CliError> {
    let scratch = std::env::temp_dir().join(format!(
        "spindle-export-check-{}-{}",
        std::process::id(),
        model_identifier(fmu)
    ));
    let report = crate::fmu::check::check(fmu, &scratch);
    for p in &report.passed {
        eprintln!("check: ok: {p}");
    }
    for w in &report.warnings {
        eprintln!("check: warning: {w}");
    }
    if report.failures.is_empty() {
        eprintln!(
            "check: {} passed, {} warnings",
            report.passed.len(),
            report.warnings.len()
        );
        Ok(())
    } else {
        Err(CliError::Model(format!(
            "{} fails the import checks:\n  {}",
            fmu.display(),
            report.failures.join("\n  ")
        )))
    }
}
