//! Running an imported FMU on its own: `spindle simulate FILE.fmu`.
//!
//! [`simulate`] takes a loaded [`Fmu`] and an [`Experiment`] (times, tolerance, start
//! values, inputs, recorded variables) and drives one instance: Co-Simulation by a
//! `fmi2DoStep` loop ([`cs`]), Model Exchange by Spindle's own BDF integrator with the
//! FMU's event indicators as root functions ([`me`]). Results are a [`TimeSeries`] with
//! the variables' modelDescription names. A run that fails midway returns a
//! [`RunError`] holding the rows recorded up to the failure.

pub mod block;
pub mod cs;
pub mod inputs;
pub mod instance;
pub mod isolate;
pub mod me;
pub mod me_block;
mod ports;

pub use ports::{fmu_unit_from_si, si_from_fmu_unit, start_value, unit_dimension};

use spindle_components::TimeSeries;
use spindle_fmi::description::{Causality, ScalarVariable, Variability, VariableType};
use spindle_fmi::import::{CallError, Fmu, Interface};

pub use instance::{Instance, Isolation};
use spindle_fmi::ModelDescription;

pub use inputs::InputTable;

/// What to run: every field left `None` comes from the FMU's `DefaultExperiment`.
#[derive(Clone, Debug)]
pub struct Experiment {
    pub interface: Interface,
    pub start: Option<f64>,
    pub stop: Option<f64>,
    /// Communication step (Co-Simulation) or output interval (Model Exchange).
    pub step: Option<f64>,
    pub rtol: Option<f64>,
    /// Start values `(name, value text)`, set before initialisation.
    pub start_values: Vec<(String, String)>,
    pub input: Option<InputTable>,
    /// Glob patterns of recorded variables (empty: the outputs).
    pub vars: Vec<String>,
    /// Print the FMU's log messages to standard error as they arrive.
    pub echo_log: bool,
    /// `loggingOn` of `fmi2Instantiate`: ask the FMU for its debug messages too.
    pub debug_logging: bool,
    /// Where the instance runs (in a host process: a crash is an error, not the end).
    pub isolation: Isolation,
    /// Set (by a Ctrl-C handler, say) to end the run at the next communication point
    /// or integrator step, with the rows so far ([`RunStats::interrupted`]).
    pub stop_when: Option<&'static std::sync::atomic::AtomicBool>,
}

impl Experiment {
    pub fn new(interface: Interface) -> Self {
        Self {
            interface,
            start: None,
            stop: None,
            step: None,
            rtol: None,
            start_values: Vec::new(),
            input: None,
            vars: Vec::new(),
            echo_log: false,
            debug_logging: false,
            isolation: Isolation::InProcess,
            stop_when: None,
        }
    }
}

/// The times and tolerance a run used, after defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    pub start: f64,
    pub stop: f64,
    pub step: f64,
    pub rtol: f64,
}

/// Defaults as fmpy takes them: `DefaultExperiment`, else start 0, stop start + 1 s,
/// step (stop − start)/500, tolerance 1e-6.
pub fn settings(md: &ModelDescription, e: &Experiment) -> Result<Settings, String> {
    let d = md.default_experiment.clone().unwrap_or_default();
    let start = e.start.or(d.start_time).unwrap_or(0.0);
    let stop = e.stop.or(d.stop_time).unwrap_or(start + 1.0);
    let step = e.step.or(d.step_size).unwrap_or((stop - start) / 500.0);
    let rtol = e.rtol.or(d.tolerance).unwrap_or(1e-6);
    if !(start.is_finite() && stop.is_finite()) || stop <= start {
        return Err(format!(
            "the stop time ({stop} s) must be a finite time after the start time ({start} s)"
        ));
    }
    if !(step.is_finite() && step > 0.0) {
        return Err(format!("the step must be a positive number, got {step}"));
    }
    if (stop - start) / step > 1e7 {
        return Err(format!(
            "a step of {step} s gives more than 10^7 steps from {start} s to {stop} s"
        ));
    }
    if !(rtol.is_finite() && rtol > 0.0 && rtol < 1.0) {
        return Err(format!("the tolerance must be in (0, 1), got {rtol}"));
    }
    Ok(Settings {
        start,
        stop,
        step,
        rtol,
    })
}

/// Counters of a run, for the summary line and the benchmarks.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RunStats {
    /// Communication steps (CS) or accepted integrator steps (ME).
    pub steps: usize,
    /// Model Exchange: derivative evaluations (finite-difference Jacobian columns
    /// included), Jacobians, LU factorisations of the iteration matrix, error-test and
    /// Newton failures of the integrator, events handled.
    pub rhs_evaluations: usize,
    pub jacobian_evaluations: usize,
    pub lu_factorizations: usize,
    pub error_test_failures: usize,
    pub newton_failures: usize,
    pub events: usize,
    /// The FMU asked to terminate before the stop time.
    pub terminated_early: bool,
    /// [`Experiment::stop_when`] ended the run before the stop time.
    pub interrupted: bool,
}

/// A finished run.
#[derive(Clone, Debug)]
pub struct Run {
    pub series: TimeSeries,
    pub settings: Settings,
    pub stats: RunStats,
}

/// A run that could not start (`partial` is `None`) or failed midway (`partial` holds
/// the rows recorded before the failure).
#[derive(Clone, Debug)]
pub struct RunError {
    pub message: String,
    pub partial: Option<TimeSeries>,
}

impl std::fmt::Display for RunError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl RunError {
    fn before_start(message: impl Into<String>) -> Self {
        Self {
            message: message.into(),
            partial: None,
        }
    }
}

/// Runs `fmu` as `experiment` asks.
pub fn simulate(fmu: &Fmu, experiment: &Experiment) -> Result<Run, RunError> {
    let md = &fmu.description;
    let settings = settings(md, experiment).map_err(RunError::before_start)?;
    let recorder = Recorder::new(md, &experiment.vars).map_err(RunError::before_start)?;
    let start_values =
        parse_start_values(md, &experiment.start_values).map_err(RunError::before_start)?;
    let name = md.model_name.clone();
    let slave = Instance::new(
        fmu,
        &name,
        experiment.interface,
        experiment.debug_logging,
        experiment.isolation,
    )
    .map_err(RunError::before_start)?;
    slave.echo_log(experiment.echo_log);
    let setup = Setup {
        slave: &slave,
        settings,
        start_values: &start_values,
        input: experiment.input.as_ref(),
        stop_when: experiment.stop_when,
    };
    let result = match experiment.interface {
        Interface::CoSimulation => cs::run(&setup, recorder),
        Interface::ModelExchange => me::run(&setup, recorder, &me::MeShape::of(md)),
    };
    // Terminate only after a successful run: after fmi2Error only fmi2FreeInstance (on
    // drop) is allowed.
    if result.is_ok() {
        slave.terminate().map_err(|e| RunError {
            message: e.to_string(),
            partial: None,
        })?;
    }
    result.map(|(series, stats)| Run {
        series,
        settings,
        stats,
    })
}

/// What both interfaces need to initialise an instance.
pub(crate) struct Setup<'a> {
    pub slave: &'a Instance,
    pub settings: Settings,
    pub start_values: &'a [StartValue],
    pub input: Option<&'a InputTable>,
    pub stop_when: Option<&'static std::sync::atomic::AtomicBool>,
}

impl Setup<'_> {
    /// Whether [`Experiment::stop_when`] asks the run to end now.
    pub fn stop_requested(&self) -> bool {
        self.stop_when
            .is_some_and(|f| f.load(std::sync::atomic::Ordering::Relaxed))
    }

    /// `fmi2SetupExperiment`, start values, initialisation mode with the inputs at the
    /// start time, exit.
    pub fn initialise(&self, tolerance: Option<f64>) -> Result<(), CallError> {
        let s = self.settings;
        self.slave
            .setup_experiment(tolerance, s.start, Some(s.stop))?;
        for v in self.start_values {
            v.apply(self.slave)?;
        }
        self.slave.enter_initialization_mode()?;
        self.apply_inputs(s.start, true)?;
        self.slave.exit_initialization_mode()
    }

    /// Sets the inputs at `t`; `discrete` includes the held (non-continuous) ones,
    /// which may only change at communication points and events.
    pub fn apply_inputs(&self, t: f64, discrete: bool) -> Result<(), CallError> {
        let Some(table) = self.input else {
            return Ok(());
        };
        for k in 0..table.names.len() {
            if !discrete && !table.continuous[k] {
                continue;
            }
            let vr = [table.value_references[k]];
            let x = table.value(k, t);
            match table.kinds[k] {
                inputs::InputKind::Real => self.slave.set_real(&vr, &[x])?,
                inputs::InputKind::Integer => self.slave.set_integer(&vr, &[x.round() as i32])?,
                inputs::InputKind::Boolean => self.slave.set_boolean(&vr, &[x != 0.0])?,
            }
        }
        Ok(())
    }
}

/// A start value from `-p NAME=VALUE`, typed by the variable.
#[derive(Clone, Debug, PartialEq)]
pub enum StartValue {
    Real(u32, f64),
    Integer(u32, i32),
    Boolean(u32, bool),
    String(u32, String),
}

impl StartValue {
    pub(crate) fn apply(&self, s: &Instance) -> Result<(), CallError> {
        match self {
            StartValue::Real(vr, x) => s.set_real(&[*vr], &[*x]),
            StartValue::Integer(vr, x) => s.set_integer(&[*vr], &[*x]),
            StartValue::Boolean(vr, x) => s.set_boolean(&[*vr], &[*x]),
            StartValue::String(vr, x) => s.set_string(&[*vr], &[x.as_str()]),
        }
    }
}

/// Whether the standard lets an importer set this variable before initialisation:
/// parameters and inputs, and any variable with `initial` exact or approx.
fn settable_before_init(v: &ScalarVariable) -> bool {
    use spindle_fmi::description::Initial;
    if v.variability == Variability::Constant {
        return false;
    }
    matches!(v.causality, Causality::Parameter | Causality::Input)
        || matches!(v.initial, Some(Initial::Exact | Initial::Approx))
}

fn parse_start_values(
    md: &ModelDescription,
    given: &[(String, String)],
) -> Result<Vec<StartValue>, String> {
    given
        .iter()
        .map(|(name, text)| {
            let v = md.variable(name).ok_or_else(|| {
                let help = crate::lang::suggest::did_you_mean(
                    name,
                    md.variables.iter().map(|v| v.name.as_str()),
                )
                .map(|h| format!(" ({h})"))
                .unwrap_or_default();
                format!("-p: the FMU has no variable {name:?}{help}; `spindle fmu info` lists them")
            })?;
            if !settable_before_init(v) {
                return Err(format!(
                    "-p: {name} cannot be set (causality {}, variability {})",
                    v.causality, v.variability
                ));
            }
            let t = text.trim();
            let bad = |what: &str| format!("-p {name}: {t:?} is not {what}");
            let vr = v.value_reference;
            Ok(match v.ty {
                VariableType::Real { .. } => StartValue::Real(
                    vr,
                    t.parse::<f64>()
                        .ok()
                        .filter(|x| x.is_finite())
                        .ok_or_else(|| bad("a finite number"))?,
                ),
                VariableType::Integer { .. } => {
                    StartValue::Integer(vr, t.parse().map_err(|_| bad("an integer"))?)
                }
                VariableType::Boolean { .. } => StartValue::Boolean(
                    vr,
                    match t {
                        "true" | "1" => true,
                        "false" | "0" => false,
                        _ => return Err(bad("true, false, 1 or 0")),
                    },
                ),
                VariableType::String { .. } => StartValue::String(vr, t.to_string()),
            })
        })
        .collect()
}

/// The recorded variables: names in the CSV header, and the value references to read
/// per type at every output point.
pub(crate) struct Recorder {
    names: Vec<String>,
    /// Per column: which typed list it is read from, and its index there.
    slots: Vec<(Kind, usize)>,
    real: Vec<u32>,
    integer: Vec<u32>,
    boolean: Vec<u32>,
    real_buf: Vec<f64>,
    series: TimeSeries,
}

#[derive(Clone, Copy)]
enum Kind {
    Real,
    Integer,
    Boolean,
}

impl Recorder {
    /// The variables matching `patterns` (String variables are not recordable), or the
    /// outputs when there are none.
    pub fn new(md: &ModelDescription, patterns: &[String]) -> Result<Self, String> {
        let recordable = |v: &&ScalarVariable| !matches!(v.ty, VariableType::String { .. });
        let patterns: Vec<&str> = patterns
            .iter()
            .map(|p| p.trim())
            .filter(|p| !p.is_empty())
            .collect();
        let chosen: Vec<&ScalarVariable> = if patterns.is_empty() {
            md.variables
                .iter()
                .filter(recordable)
                .filter(|v| v.causality == Causality::Output)
                .collect()
        } else {
            for p in &patterns {
                if !md
                    .variables
                    .iter()
                    .filter(recordable)
                    .any(|v| crate::variable_selection::glob_match(p, &v.name))
                {
                    return Err(format!(
                        "--vars: `{p}` matches no Real, Integer or Boolean variable of the FMU; `spindle fmu info` lists them"
                    ));
                }
            }
            md.variables
                .iter()
                .filter(recordable)
                .filter(|v| {
                    patterns
                        .iter()
                        .any(|p| crate::variable_selection::glob_match(p, &v.name))
                })
                .collect()
        };
        let mut r = Recorder {
            names: Vec::new(),
            slots: Vec::new(),
            real: Vec::new(),
            integer: Vec::new(),
            boolean: Vec::new(),
            real_buf: Vec::new(),
            series: TimeSeries::default(),
        };
        for v in chosen {
            let (kind, list) = match v.ty {
                VariableType::Real { .. } => (Kind::Real, &mut r.real),
                VariableType::Integer { .. } => (Kind::Integer, &mut r.integer),
                _ => (Kind::Boolean, &mut r.boolean),
            };
            r.slots.push((kind, list.len()));
            list.push(v.value_reference);
            r.names.push(v.name.clone());
        }
        r.real_buf = vec![0.0; r.real.len()];
        r.series.names = r.names.clone();
        r.series.columns = vec![Vec::new(); r.names.len()];
        Ok(r)
    }

    /// The Real variables read at every row, in the order they are read.
    pub fn real_references(&self) -> &[u32] {
        &self.real
    }

    /// Reads every recorded variable and appends a row at `t`.
    pub fn sample(&mut self, slave: &Instance, t: f64) -> Result<(), CallError> {
        slave.get_real_into(&self.real, &mut self.real_buf)?;
        let ints = if self.integer.is_empty() {
            Vec::new()
        } else {
            slave.get_integer(&self.integer)?
        };
        let bools = if self.boolean.is_empty() {
            Vec::new()
        } else {
            slave.get_boolean(&self.boolean)?
        };
        self.series.time.push(t);
        for (k, &(kind, i)) in self.slots.iter().enumerate() {
            let x = match kind {
                Kind::Real => self.real_buf[i],
                Kind::Integer => f64::from(ints[i]),
                Kind::Boolean => f64::from(u8::from(bools[i])),
            };
            self.series.columns[k].push(x);
        }
        Ok(())
    }

    pub fn finish(self) -> TimeSeries {
        self.series
    }

    /// The error of a run that failed after recording began, with what was recorded.
    pub fn failed(self, e: impl std::fmt::Display) -> RunError {
        RunError {
            message: e.to_string(),
            partial: Some(self.series),
        }
    }
}
