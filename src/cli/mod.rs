//! The `spindle` command line. One file per subcommand; each defines its clap `Args`
//! and a `run` returning [`CliError`], mapped to the exit status in `main.rs`.

use std::fmt;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};

pub mod blocks;
pub mod campbell;
pub mod check;
pub mod cost;
pub mod export;
pub mod fmu;
pub mod fmu_host;
pub mod interrupt;
pub mod linearize;
pub mod optimize;
pub mod output;
pub use crate::quantity;
pub mod report;
pub mod response;
pub mod results;
pub mod rotor;
pub mod sensitivity;
pub mod simulate;
pub mod simulate_fmu;
pub mod ssp;
pub mod sweep;
pub mod tmm;
pub mod xcheck;

/// Spindle: simulate flywheel machinery built from causal blocks, analyse it, export FMUs.
#[derive(Parser, Debug)]
#[command(name = "spindle", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Simulate a model and write its results as CSV (and optionally a plot).
    Simulate(simulate::SimulateArgs),
    /// Parse and elaborate a model; list blocks, parameters, I/O, states and loops.
    Check(check::CheckArgs),
    /// List the library's blocks.
    Blocks(blocks::BlocksArgs),
    /// Document one library block: ports, parameters, units, defaults.
    Doc(blocks::DocArgs),
    /// Linearise a model at its initial operating point and write A, B, C, D.
    Linearize(linearize::LinearizeArgs),
    /// Campbell diagram and critical speeds over a speed sweep.
    Campbell(campbell::CampbellArgs),
    /// Steady-state synchronous (unbalance) response over a speed sweep.
    Response(response::ResponseArgs),
    /// Export a model (or one library block) as an FMI 2.0 FMU (Model Exchange and Co-Simulation).
    Export(export::ExportArgs),
    /// Inspect an FMI 2.0 or 3.0 FMU: `spindle fmu info FILE.fmu`.
    Fmu(fmu::FmuArgs),
    /// Run every case of a study file in parallel and write one results table.
    Sweep(sweep::SweepArgs),
    /// Mass, inertias, energy, disk stress and rotor count of a flywheel rotor geometry.
    Rotor(rotor::RotorArgs),
    /// Elementary costs C1–C5 and the weighted cost of a simulation result.
    Cost(cost::CostArgs),
    /// Minimise a rotor design's cost over parameters within bounds, subject to constraints.
    Optimize(optimize::OptimizeArgs),
    /// Natural frequencies and mode shapes of a flexible rotor by the transfer-matrix method.
    Tmm(tmm::TmmArgs),
    /// Rotordynamic acceptance (ISO 14839, API 617) as one self-contained HTML report.
    Report(report::ReportArgs),
    /// Sensitivity function, ISO 14839-3 zone and margins of loops opened at block inputs.
    Sensitivity(sensitivity::SensitivityArgs),
    /// Run a folder of FMUs laid out as the FMI cross-check expects; judge each against its reference.
    Xcheck(xcheck::XcheckArgs),
    /// Inspect an SSP package (System Structure and Parameterization).
    Ssp(ssp::SspArgs),
    /// The host process of an isolated FMU (started by Spindle itself).
    #[command(name = "fmu-host", hide = true)]
    FmuHost(fmu_host::FmuHostArgs),
}

/// A failed command: model errors exit with 1, usage errors with 2.
#[derive(Debug)]
pub enum CliError {
    /// The model (or its results) is wrong: diagnostics, solver failure, I/O.
    Model(String),
    /// The command line itself is wrong (bad option value, missing file argument…).
    Usage(String),
    /// Stopped by Ctrl-C after writing what it had (exit status 130).
    Interrupted(String),
}

impl CliError {
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::Model(_) => 1,
            CliError::Usage(_) => 2,
            CliError::Interrupted(_) => interrupt::EXIT_STATUS,
        }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CliError::Model(m) | CliError::Usage(m) | CliError::Interrupted(m) => f.write_str(m),
        }
    }
}

/// Errors in the model are model errors; errors all located in `-p` values (the
/// command line, shown as the pseudo-file `-p NAME`) are usage errors.
impl From<crate::model::Diagnostics> for CliError {
    fn from(d: crate::model::Diagnostics) -> Self {
        let on_command_line = !d.0.is_empty() && d.0.iter().all(|e| e.file.starts_with("-p "));
        if on_command_line {
            CliError::Usage(d.to_string())
        } else {
            CliError::Model(d.to_string())
        }
    }
}

/// Parses the process arguments (exiting with clap's message and status 2 on a usage
/// error). Every option that takes a value accepts a negative number (`--stop -1`),
/// which clap would otherwise read as an unknown option.
pub fn parse() -> Cli {
    fn negative_values(c: clap::Command) -> clap::Command {
        c.mut_args(|a| {
            let takes = a.get_action().takes_values();
            a.allow_negative_numbers(takes)
        })
        .mut_subcommands(negative_values)
    }
    let matches = negative_values(Cli::command()).get_matches();
    Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit())
}

/// Runs one parsed command.
pub fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Simulate(a) => simulate::run(a),
        Command::Check(a) => check::run(a),
        Command::Blocks(a) => blocks::run_blocks(a),
        Command::Doc(a) => blocks::run_doc(a),
        Command::Linearize(a) => linearize::run(a),
        Command::Campbell(a) => campbell::run(a),
        Command::Response(a) => response::run(a),
        Command::Export(a) => export::run(a),
        Command::Fmu(a) => fmu::run(a),
        Command::Ssp(a) => ssp::run(a),
        Command::Sweep(a) => sweep::run(a),
        Command::Rotor(a) => rotor::run(a),
        Command::Cost(a) => cost::run(a),
        Command::Optimize(a) => optimize::run(a),
        Command::Tmm(a) => tmm::run(a),
        Command::Xcheck(a) => xcheck::run(a),
        Command::FmuHost(a) => fmu_host::run(a),
        Command::Sensitivity(a) => sensitivity::run(a),
        Command::Report(a) => report::run(a),
    }
}
