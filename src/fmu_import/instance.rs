//! "An FMU instance I can call": [`Instance`] is either the in-process
//! [`Slave`] (the FMU's binary loaded into Spindle, fastest) or a [`HostProxy`] (the FMU
//! in a child process, so that a crash, `exit()` or endless loop in it ends that process
//! only). The Co-Simulation block, the Model Exchange block and `simulate FILE.fmu`
//! call it the same way; [`Isolation`] chooses which one is made.

use std::cell::Cell;
use std::time::Duration;

use spindle_fmi::import::{CallError, EventInfo, Fmu, Interface, LogMessage, Slave, StepRequest};
use spindle_fmi::types::fmi2Status;

use super::isolate::HostProxy;

/// The time limit of each FMI call of an isolated FMU when none is given: generous, so
/// that only a call that hangs reaches it.
pub const DEFAULT_CALL_TIMEOUT: Duration = Duration::from_secs(60);

/// Where an FMU instance runs.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Isolation {
    /// In Spindle's process: no overhead per call, but a crashing FMU ends Spindle.
    #[default]
    InProcess,
    /// In a host process of its own; a call that takes longer than `call_timeout`
    /// kills the host and fails like a crash.
    Process { call_timeout: Duration },
}

impl Isolation {
    /// Isolated with the default time limit.
    pub fn process() -> Self {
        Isolation::Process {
            call_timeout: DEFAULT_CALL_TIMEOUT,
        }
    }

    /// Reads a time limit in seconds (a positive finite number).
    pub fn timeout_from_seconds(s: f64) -> Result<Duration, String> {
        if s.is_finite() && s > 0.0 && s <= 1e9 {
            Ok(Duration::from_secs_f64(s))
        } else {
            Err(format!(
                "the call time limit must be a positive number of seconds, not {s}"
            ))
        }
    }
}

thread_local! {
    static DEFAULT_ISOLATION: Cell<Isolation> = const { Cell::new(Isolation::InProcess) };
}

/// The isolation of FMU blocks that do not choose one, on this thread (set by
/// [`with_default_isolation`]; in-process otherwise).
pub fn default_isolation() -> Isolation {
    DEFAULT_ISOLATION.with(Cell::get)
}

/// Runs `f` with `isolation` as the default of the FMU blocks it builds (a study's
/// `fmuIsolation` setting applies to every case loaded on the thread running it).
pub fn with_default_isolation<R>(isolation: Isolation, f: impl FnOnce() -> R) -> R {
    let before = DEFAULT_ISOLATION.with(|d| d.replace(isolation));
    struct Restore(Isolation);
    impl Drop for Restore {
        fn drop(&mut self) {
            DEFAULT_ISOLATION.with(|d| d.set(self.0));
        }
    }
    let _restore = Restore(before);
    f()
}

/// One instance of an imported FMU, in this process or in a host process.
pub enum Instance {
    InProcess(Slave),
    /// Boxed: the proxy's buffers and channel are large beside a `Slave`.
    Isolated(Box<HostProxy>),
}

/// The same call on whichever kind of instance this is.
macro_rules! on_either {
    ($self:ident, $s:ident => $call:expr) => {
        match $self {
            Instance::InProcess($s) => $call,
            Instance::Isolated($s) => $call,
        }
    };
}

impl Instance {
    /// Instantiates `fmu` as `name` for `interface`, where `isolation` says.
    pub fn new(
        fmu: &Fmu,
        name: &str,
        interface: Interface,
        logging: bool,
        isolation: Isolation,
    ) -> Result<Self, String> {
        match isolation {
            Isolation::InProcess => fmu
                .instantiate_as(name, interface, logging)
                .map(Instance::InProcess)
                .map_err(|e| e.to_string()),
            Isolation::Process { call_timeout } => {
                if !fmu.interfaces().contains(&interface) {
                    return Err(format!(
                        "{}: the FMU has no {} interface",
                        fmu.source.display(),
                        interface.name()
                    ));
                }
                HostProxy::spawn(fmu, name, interface, logging, call_timeout)
                    .map(|p| Instance::Isolated(Box::new(p)))
            }
        }
    }

    pub fn name(&self) -> &str {
        on_either!(self, s => s.name())
    }
    pub fn interface(&self) -> Interface {
        on_either!(self, s => s.interface())
    }
    pub fn echo_log(&self, on: bool) {
        on_either!(self, s => s.echo_log(on))
    }
    pub fn take_log(&self) -> Vec<LogMessage> {
        on_either!(self, s => s.take_log())
    }
    pub fn setup_experiment(
        &self,
        tol: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Result<(), CallError> {
        on_either!(self, s => s.setup_experiment(tol, start, stop))
    }
    pub fn enter_initialization_mode(&self) -> Result<(), CallError> {
        on_either!(self, s => s.enter_initialization_mode())
    }
    pub fn exit_initialization_mode(&self) -> Result<(), CallError> {
        on_either!(self, s => s.exit_initialization_mode())
    }
    pub fn terminate(&self) -> Result<(), CallError> {
        on_either!(self, s => s.terminate())
    }
    pub fn reset(&self) -> Result<(), CallError> {
        on_either!(self, s => s.reset())
    }
    pub fn do_step(&self, t: f64, h: f64) -> Result<fmi2Status, CallError> {
        on_either!(self, s => s.do_step(t, h))
    }
    /// `fmi2DoStep`; `Ok(Some(last time))` when the FMU ended the simulation in it.
    pub fn do_step_or_terminate(&self, t: f64, h: f64) -> Result<Option<f64>, CallError> {
        on_either!(self, s => s.do_step_or_terminate(t, h))
    }
    /// Declares the Real variables read after every Co-Simulation step, in that order:
    /// an isolated instance then reads them with the step (no second round trip); for
    /// an in-process one nothing changes.
    pub fn read_after_steps(&self, vrs: &[u32]) {
        if let Instance::Isolated(s) = self {
            s.read_after_steps(vrs)
        }
    }
    pub fn get_real(&self, vrs: &[u32]) -> Result<Vec<f64>, CallError> {
        on_either!(self, s => s.get_real(vrs))
    }
    pub fn get_real_into(&self, vrs: &[u32], out: &mut [f64]) -> Result<(), CallError> {
        on_either!(self, s => s.get_real_into(vrs, out))
    }
    pub fn set_real(&self, vrs: &[u32], values: &[f64]) -> Result<(), CallError> {
        on_either!(self, s => s.set_real(vrs, values))
    }
    pub fn get_integer(&self, vrs: &[u32]) -> Result<Vec<i32>, CallError> {
        on_either!(self, s => s.get_integer(vrs))
    }
    pub fn set_integer(&self, vrs: &[u32], values: &[i32]) -> Result<(), CallError> {
        on_either!(self, s => s.set_integer(vrs, values))
    }
    pub fn get_boolean(&self, vrs: &[u32]) -> Result<Vec<bool>, CallError> {
        on_either!(self, s => s.get_boolean(vrs))
    }
    pub fn set_boolean(&self, vrs: &[u32], values: &[bool]) -> Result<(), CallError> {
        on_either!(self, s => s.set_boolean(vrs, values))
    }
    pub fn set_string(&self, vrs: &[u32], values: &[&str]) -> Result<(), CallError> {
        on_either!(self, s => s.set_string(vrs, values))
    }
    pub fn enter_event_mode(&self) -> Result<(), CallError> {
        on_either!(self, s => s.enter_event_mode())
    }
    pub fn enter_continuous_time_mode(&self) -> Result<(), CallError> {
        on_either!(self, s => s.enter_continuous_time_mode())
    }
    pub fn new_discrete_states(&self) -> Result<EventInfo, CallError> {
        on_either!(self, s => s.new_discrete_states())
    }
    pub fn completed_integrator_step(&self) -> Result<StepRequest, CallError> {
        on_either!(self, s => s.completed_integrator_step())
    }
    pub fn set_time(&self, t: f64) -> Result<(), CallError> {
        on_either!(self, s => s.set_time(t))
    }
    pub fn set_continuous_states(&self, x: &[f64]) -> Result<(), CallError> {
        on_either!(self, s => s.set_continuous_states(x))
    }
    pub fn get_derivatives(&self, out: &mut [f64]) -> Result<(), CallError> {
        on_either!(self, s => s.get_derivatives(out))
    }
    pub fn get_event_indicators(&self, out: &mut [f64]) -> Result<(), CallError> {
        on_either!(self, s => s.get_event_indicators(out))
    }
    pub fn get_continuous_states(&self, out: &mut [f64]) -> Result<(), CallError> {
        on_either!(self, s => s.get_continuous_states(out))
    }
    pub fn get_nominals_of_continuous_states(&self, out: &mut [f64]) -> Result<(), CallError> {
        on_either!(self, s => s.get_nominals_of_continuous_states(out))
    }
    /// Keeps the FMU's state for [`Instance::restore_saved_state`].
    pub fn save_state(&self) -> Result<(), CallError> {
        on_either!(self, s => s.save_state())
    }
    pub fn restore_saved_state(&self) -> Result<(), CallError> {
        on_either!(self, s => s.restore_saved_state())
    }
    pub fn serialize_state(&self) -> Result<Vec<u8>, CallError> {
        on_either!(self, s => s.serialize_state())
    }
    pub fn restore_serialized(&self, bytes: &[u8]) -> Result<(), CallError> {
        on_either!(self, s => s.restore_serialized(bytes))
    }
    /// `fmi2GetDirectionalDerivative`: the unknowns' change for a change of the knowns.
    pub fn get_directional_derivative(
        &self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Result<(), CallError> {
        on_either!(self, s => s.get_directional_derivative(unknowns, knowns, dv_known, dv_unknown))
    }
}
