//! One FMU instance: the Co-Simulation and Model Exchange state machines (those of FMI
//! 2.0, which the FMI 3.0 functions drive too), value references, logging and FMU
//! states, over a [`Backend`]. The Model Exchange calls are in `model_exchange`.

use std::ffi::CString;
use std::os::raw::c_char;

use spindle_fmi::description::{Causality, Variability};
use spindle_fmi::types::*;

use super::backend::{Backend, Factory, StepError};
use super::layout::{self, FmuVar, VarKind, VarType};
use super::layout3::Var3;
pub use super::logging::{log_to, Category, Logger};
pub use super::state::SavedState;

mod model_exchange;
mod values3;

/// The states of the Co-Simulation state machine (FMI 2.0, section 4.2.4) that a
/// synchronous slave can be in, and the two of Model Exchange (section 3.2.3) that
/// Co-Simulation has not: an instance only reaches those of its own interface.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
    EventMode,
    ContinuousTimeMode,
}

impl Mode {
    pub(super) fn code(self) -> u8 {
        self as u8
    }
    pub(super) fn from_code(c: u8) -> Option<Self> {
        use Mode::*;
        [
            Instantiated,
            InitializationMode,
            StepComplete,
            StepFailed,
            Terminated,
            Error,
            EventMode,
            ContinuousTimeMode,
        ]
        .get(usize::from(c))
        .copied()
    }
    pub fn name(self) -> &'static str {
        match self {
            Mode::Instantiated => "Instantiated",
            Mode::InitializationMode => "InitializationMode",
            Mode::StepComplete => "StepComplete",
            Mode::StepFailed => "StepFailed",
            Mode::Terminated => "Terminated",
            Mode::Error => "Error",
            Mode::EventMode => "EventMode",
            Mode::ContinuousTimeMode => "ContinuousTimeMode",
        }
    }
}

/// An FMU instance (what `fmi2Component` points to).
pub struct Instance {
    pub name: CString,
    logger: Logger,
    logging_on: bool,
    /// Enabled categories (by `Category as usize`).
    categories: [bool; 4],
    pub mode: Mode,
    /// Instantiated for Model Exchange (else Co-Simulation).
    model_exchange: bool,
    factory: Factory,
    backend: Box<dyn Backend>,
    vars: Vec<FmuVar>,
    guid: String,
    start_time: f64,
    stop_time: Option<f64>,
    tolerance: Option<f64>,
    time: f64,
    last_successful_time: f64,
    terminated: bool,
    /// The FMI 3.0 variables (empty for an FMI 2.0 instance).
    pub arrays: Vec<Var3>,
    /// Strings handed out by `fmi2GetString`/`fmi2GetStringStatus` (valid until the next call).
    strings: Vec<CString>,
}

fn c_string(s: &str) -> CString {
    CString::new(s.replace('\0', " ")).expect("NULs replaced")
}

/// Outcome of a call that has already logged its reason.
pub type Res<T = ()> = Result<T, fmi2Status>;

impl Instance {
    pub fn new(
        name: &str,
        logger: Logger,
        logging_on: bool,
        guid: String,
        factory: Factory,
        backend: Box<dyn Backend>,
        iface: &layout::Interface,
    ) -> Result<Self, String> {
        let vars = layout::variables(backend.view(), iface)?;
        let start_time = backend.view().experiment.start;
        Ok(Self {
            name: c_string(name),
            logger,
            logging_on,
            categories: [true; 4],
            mode: Mode::Instantiated,
            model_exchange: false,
            factory,
            backend,
            vars,
            guid,
            start_time,
            stop_time: None,
            tolerance: None,
            time: start_time,
            last_successful_time: start_time,
            terminated: false,
            arrays: Vec::new(),
            strings: Vec::new(),
        })
    }

    /// The same instance for Model Exchange: refused with the reason where the FMU
    /// does not offer it ([`layout::model_exchange_refusal`]).
    pub fn for_model_exchange(mut self, iface: &layout::Interface) -> Result<Self, String> {
        if let Some(why) = layout::model_exchange_refusal(self.backend.view(), iface) {
            return Err(why);
        }
        self.model_exchange = true;
        Ok(self)
    }

    /// Sends a message to the importer's logger. Errors are always reported; other
    /// categories only with debug logging on and the category enabled.
    pub fn log(&self, status: fmi2Status, cat: Category, msg: &str) {
        if self.wants(cat) {
            log_to(&self.logger, &self.name, status, cat, msg);
        }
    }

    /// Whether messages of this category reach the logger (so that callers skip
    /// formatting them otherwise).
    pub fn wants(&self, cat: Category) -> bool {
        cat == Category::StatusError
            || (self.logging_on
                && (self.categories[cat as usize] || self.categories[Category::All as usize]))
    }

    /// Logs `msg` as an error and returns `fmi2Error`.
    pub fn fail(&self, msg: &str) -> fmi2Status {
        self.log(fmi2Status::fmi2Error, Category::StatusError, msg);
        fmi2Status::fmi2Error
    }

    /// Logs the call itself under `logAll`.
    pub fn trace(&self, call: &str) {
        if self.logging_on && self.categories[Category::All as usize] {
            log_to(
                &self.logger,
                &self.name,
                fmi2Status::fmi2OK,
                Category::All,
                &format!("{call} (state {})", self.mode.name()),
            );
        }
    }

    /// Refuses a call made in the wrong state.
    pub fn require(&self, call: &str, allowed: &[Mode]) -> Res {
        if allowed.contains(&self.mode) {
            Ok(())
        } else {
            let names: Vec<&str> = allowed.iter().map(|m| m.name()).collect();
            Err(self.fail(&format!(
                "{call} is not allowed in state {}; allowed in: {}",
                self.mode.name(),
                names.join(", ")
            )))
        }
    }

    /// Refuses a function of the other interface.
    pub(super) fn require_interface(&self, call: &str, model_exchange: bool) -> Res {
        if self.model_exchange == model_exchange {
            return Ok(());
        }
        let (function_of, instance_of) = if model_exchange {
            ("Model Exchange", "Co-Simulation")
        } else {
            ("Co-Simulation", "Model Exchange")
        };
        Err(self.fail(&format!(
            "{call} is a {function_of} function; this instance was instantiated for {instance_of}"
        )))
    }

    /// The states in which values can be read.
    fn get_modes(&self) -> &'static [Mode] {
        if self.model_exchange {
            &[
                Mode::InitializationMode,
                Mode::EventMode,
                Mode::ContinuousTimeMode,
                Mode::Terminated,
                Mode::Error,
            ]
        } else {
            &[
                Mode::InitializationMode,
                Mode::StepComplete,
                Mode::StepFailed,
                Mode::Terminated,
                Mode::Error,
            ]
        }
    }

    /// The states in which inputs and parameters can be set.
    fn set_modes(&self) -> &'static [Mode] {
        if self.model_exchange {
            &[
                Mode::Instantiated,
                Mode::InitializationMode,
                Mode::EventMode,
                Mode::ContinuousTimeMode,
            ]
        } else {
            &[
                Mode::Instantiated,
                Mode::InitializationMode,
                Mode::StepComplete,
            ]
        }
    }

    /// Marks the instance unusable after an internal error (e.g. a caught panic).
    pub fn poison(&mut self, msg: &str) -> fmi2Status {
        self.mode = Mode::Error;
        self.fail(msg)
    }

    pub fn set_debug_logging(&mut self, on: bool, categories: &[String]) -> Res {
        let mut cats = [categories.is_empty(); 4];
        for c in categories {
            match LOG_CATEGORIES.iter().position(|(n, _)| n == c) {
                Some(i) => cats[i] = true,
                None => {
                    let names: Vec<&str> = LOG_CATEGORIES.iter().map(|(n, _)| *n).collect();
                    return Err(self.fail(&format!(
                        "fmi2SetDebugLogging: unknown log category {c:?}; the categories are {}",
                        names.join(", ")
                    )));
                }
            }
        }
        self.logging_on = on;
        self.categories = cats;
        Ok(())
    }

    pub fn setup_experiment(&mut self, tol: Option<f64>, start: f64, stop: Option<f64>) -> Res {
        self.require("fmi2SetupExperiment", &[Mode::Instantiated])?;
        if !start.is_finite() {
            return Err(self.fail(&format!(
                "fmi2SetupExperiment: start time {start} is not finite"
            )));
        }
        if let Some(s) = stop {
            if s.is_nan() || s < start {
                return Err(self.fail(&format!(
                    "fmi2SetupExperiment: stop time {s} is before the start time {start}"
                )));
            }
        }
        if let Some(t) = tol {
            if !(t > 0.0 && t < 1.0) {
                return Err(self.fail(&format!(
                    "fmi2SetupExperiment: tolerance {t} must be in (0, 1)"
                )));
            }
        }
        self.tolerance = tol;
        self.start_time = start;
        self.stop_time = stop;
        self.time = start;
        self.last_successful_time = start;
        Ok(())
    }

    pub fn enter_initialization_mode(&mut self) -> Res {
        self.require("fmi2EnterInitializationMode", &[Mode::Instantiated])?;
        self.backend.prepare(self.start_time);
        self.mode = Mode::InitializationMode;
        Ok(())
    }

    pub fn exit_initialization_mode(&mut self) -> Res {
        self.require("fmi2ExitInitializationMode", &[Mode::InitializationMode])?;
        if self.model_exchange {
            if let Err(e) = self.backend.start_model_exchange(self.start_time) {
                self.mode = Mode::Error;
                return Err(self.fail(&format!("initialisation failed: {e}")));
            }
            self.time = self.start_time;
            self.mode = Mode::EventMode;
            return Ok(());
        }
        if let Err(e) = self
            .backend
            .start(self.start_time, self.tolerance, self.stop_time)
        {
            self.mode = Mode::Error;
            return Err(self.fail(&format!("initialisation failed: {e}")));
        }
        self.time = self.start_time;
        self.last_successful_time = self.start_time;
        self.mode = Mode::StepComplete;
        Ok(())
    }

    pub fn terminate(&mut self) -> Res {
        let running: &[Mode] = if self.model_exchange {
            &[Mode::EventMode, Mode::ContinuousTimeMode]
        } else {
            &[Mode::StepComplete, Mode::StepFailed]
        };
        self.require("fmi2Terminate", running)?;
        self.log(
            fmi2Status::fmi2OK,
            Category::Solver,
            &format!("terminated at t = {}: {}", self.time, self.backend.stats()),
        );
        self.mode = Mode::Terminated;
        Ok(())
    }

    pub fn reset(&mut self) -> Res {
        match (self.factory)() {
            Ok(b) => {
                self.backend = b;
                self.start_time = self.backend.view().experiment.start;
                self.stop_time = None;
                self.tolerance = None;
                self.time = self.start_time;
                self.last_successful_time = self.start_time;
                self.terminated = false;
                self.mode = Mode::Instantiated;
                Ok(())
            }
            Err(e) => {
                self.mode = Mode::Error;
                Err(self.fail(&format!("fmi2Reset: rebuilding the model failed: {e}")))
            }
        }
    }

    fn var(&self, call: &str, vr: fmi2ValueReference) -> Res<&FmuVar> {
        match self.vars.get(vr as usize) {
            Some(v) if v.vr == vr => Ok(v),
            _ => Err(self.fail(&format!(
                "{call}: unknown value reference {vr} (this FMU has {} variables, 0…{})",
                self.vars.len(),
                self.vars.len().saturating_sub(1)
            ))),
        }
    }

    fn get_value(&mut self, call: &str, vr: fmi2ValueReference, ty: VarType) -> Res<f64> {
        let v = self.var(call, vr)?;
        let (kind, vty) = (v.kind.clone(), v.ty);
        if vty != ty {
            let v = v.clone();
            return Err(self.fail(&format!(
                "{call}: variable {} (value reference {vr}) is {:?}, not {:?}",
                v.name, v.ty, ty
            )));
        }
        let r = match kind {
            VarKind::Input(i) => Ok(self.backend.input(i)),
            VarKind::Output(i) => self.backend.output(i),
            VarKind::State(i) => self.backend.state(i),
            VarKind::Derivative(i) => self
                .backend
                .derivatives()
                .and_then(|d| d.get(i).copied().ok_or_else(|| format!("no state {i}"))),
            VarKind::Param { index, element } => self
                .backend
                .param(index, element)
                .ok_or_else(|| "no such parameter element".to_string()),
            VarKind::ModelParam { index, element } => self
                .backend
                .model_param(index, element)
                .ok_or_else(|| "no such parameter element".to_string()),
        };
        r.map_err(|e| {
            let name = self.vars[vr as usize].name.clone();
            self.fail(&format!("{call}: {name}: {e}"))
        })
    }

    fn set_value(&mut self, call: &str, vr: fmi2ValueReference, ty: VarType, x: f64) -> Res {
        let v = self.var(call, vr)?.clone();
        if v.ty != ty {
            return Err(self.fail(&format!(
                "{call}: variable {} (value reference {vr}) is {:?}, not {:?}",
                v.name, v.ty, ty
            )));
        }
        let before_init = matches!(self.mode, Mode::Instantiated | Mode::InitializationMode);
        match v.causality {
            Causality::Input => {
                if !x.is_finite() {
                    return Err(self.fail(&format!("{call}: input {} set to {x}", v.name)));
                }
            }
            Causality::Parameter => {
                if !before_init && v.variability != Variability::Tunable {
                    return Err(self.fail(&format!(
                        "{call}: {} is a fixed parameter; it can only be set before fmi2ExitInitializationMode",
                        v.name
                    )));
                }
                if !x.is_finite() {
                    return Err(self.fail(&format!("{call}: parameter {} set to {x}", v.name)));
                }
            }
            Causality::CalculatedParameter => {
                return Err(self.fail(&format!(
                    "{call}: {} is a calculatedParameter, computed from the model's parameters when they are set; set those instead",
                    v.name
                )))
            }
            _ => {
                return Err(self.fail(&format!(
                    "{call}: {} has causality {} and cannot be set",
                    v.name, v.causality
                )))
            }
        }
        let r = match v.kind {
            VarKind::Input(i) => {
                self.backend.set_input(i, x);
                Ok(())
            }
            VarKind::Param { index, element } => {
                self.backend.set_param(index, element, x, !before_init)
            }
            VarKind::ModelParam { index, element } => {
                self.backend.set_model_param(index, element, x)
            }
            _ => Err("not settable".into()),
        };
        r.map_err(|e| self.fail(&format!("{call}: {}: {e}", v.name)))
    }

    pub fn get_real(&mut self, vrs: &[fmi2ValueReference], out: &mut [f64]) -> Res {
        self.require("fmi2GetReal", self.get_modes())?;
        for (vr, o) in vrs.iter().zip(out.iter_mut()) {
            *o = self.get_value("fmi2GetReal", *vr, VarType::Real)?;
        }
        Ok(())
    }

    pub fn get_boolean(&mut self, vrs: &[fmi2ValueReference], out: &mut [fmi2Boolean]) -> Res {
        self.require("fmi2GetBoolean", self.get_modes())?;
        for (vr, o) in vrs.iter().zip(out.iter_mut()) {
            *o = fmi2Boolean::from(self.get_value("fmi2GetBoolean", *vr, VarType::Boolean)? != 0.0);
        }
        Ok(())
    }

    /// `fmi2GetInteger` (FMI 3.0's `fmi3GetInt32` too): the Integer variables.
    pub fn get_integer(&mut self, call: &str, vrs: &[fmi2ValueReference], out: &mut [i32]) -> Res {
        self.require(call, self.get_modes())?;
        for (vr, o) in vrs.iter().zip(out.iter_mut()) {
            // an Integer variable holds a whole number within 32 bits (the layout's rule)
            *o = self.get_value(call, *vr, VarType::Integer)? as i32;
        }
        Ok(())
    }

    /// `fmi2SetInteger` (FMI 3.0's `fmi3SetInt32` too): the Integer variables.
    pub fn set_integer(&mut self, call: &str, vrs: &[fmi2ValueReference], vals: &[i32]) -> Res {
        self.require(call, self.set_modes())?;
        for (vr, x) in vrs.iter().zip(vals) {
            self.set_value(call, *vr, VarType::Integer, f64::from(*x))?;
        }
        Ok(())
    }

    /// This FMU has no String variables: any value reference is unknown.
    pub fn no_such_type(&mut self, call: &str, vrs: &[fmi2ValueReference], get: bool) -> Res {
        let modes = if get {
            self.get_modes()
        } else {
            self.set_modes()
        };
        self.require(call, modes)?;
        match vrs.first() {
            None => Ok(()),
            Some(vr) => Err(self.fail(&format!(
                "{call}: unknown value reference {vr}: this FMU has no variables of that type"
            ))),
        }
    }

    pub fn set_real(&mut self, vrs: &[fmi2ValueReference], vals: &[f64]) -> Res {
        self.require("fmi2SetReal", self.set_modes())?;
        for (vr, x) in vrs.iter().zip(vals) {
            self.set_value("fmi2SetReal", *vr, VarType::Real, *x)?;
        }
        Ok(())
    }

    pub fn set_boolean(&mut self, vrs: &[fmi2ValueReference], vals: &[fmi2Boolean]) -> Res {
        self.require("fmi2SetBoolean", self.set_modes())?;
        for (vr, x) in vrs.iter().zip(vals) {
            self.set_value(
                "fmi2SetBoolean",
                *vr,
                VarType::Boolean,
                f64::from(u8::from(*x != 0)),
            )?;
        }
        Ok(())
    }

    pub fn do_step(&mut self, t: f64, h: f64) -> Res<fmi2Status> {
        self.require_interface("fmi2DoStep", false)?;
        self.require("fmi2DoStep", &[Mode::StepComplete])?;
        if !(h > 0.0 && h.is_finite()) {
            return Err(self.fail(&format!(
                "fmi2DoStep: the communication step size must be positive and finite, got {h}"
            )));
        }
        let eps = (1e-9 * self.time.abs().max(1.0)).min(1e-3 * h);
        if !t.is_finite() || (t - self.time).abs() > eps {
            return Err(self.fail(&format!(
                "fmi2DoStep: the communication point {t} is not the current time {} of the FMU",
                self.time
            )));
        }
        let target = t + h;
        if let Some(stop) = self.stop_time {
            if target > stop + 1e-9 * stop.abs().max(1.0) {
                return Err(self.fail(&format!(
                    "fmi2DoStep: the step to {target} goes past the stop time {stop} given to fmi2SetupExperiment"
                )));
            }
        }
        let result = if target > self.backend.time() {
            self.backend.advance_to(target)
        } else {
            Ok(())
        };
        match result {
            Ok(()) => {
                self.time = target;
                self.last_successful_time = target;
                for e in self.backend.take_events() {
                    self.log(fmi2Status::fmi2OK, Category::Events, &e);
                }
                if self.wants(Category::Solver) {
                    self.log(
                        fmi2Status::fmi2OK,
                        Category::Solver,
                        &format!("step to t = {target}: {}", self.backend.stats()),
                    );
                }
                Ok(fmi2Status::fmi2OK)
            }
            Err(StepError::Discard { message, last_time }) => {
                self.mode = Mode::StepFailed;
                self.terminated = true;
                self.last_successful_time = last_time;
                self.time = last_time;
                self.log(
                    fmi2Status::fmi2Discard,
                    Category::StatusError,
                    &format!(
                        "fmi2DoStep from {t} to {target} failed; the FMU is consistent at t = {last_time} (fmi2LastSuccessfulTime): {message}"
                    ),
                );
                Ok(fmi2Status::fmi2Discard)
            }
            Err(StepError::Error(message)) => {
                self.mode = Mode::Error;
                Err(self.fail(&format!(
                    "fmi2DoStep from {t} to {target} failed: {message}"
                )))
            }
        }
    }

    pub fn get_state(&mut self) -> Res<SavedState> {
        self.require_interface("fmi2GetFMUstate", false)?;
        self.require(
            "fmi2GetFMUstate",
            &[Mode::StepComplete, Mode::StepFailed, Mode::Terminated],
        )?;
        let backend = self
            .backend
            .save()
            .map_err(|e| self.fail(&format!("fmi2GetFMUstate: {e}")))?;
        Ok(SavedState {
            guid: self.guid.clone(),
            mode: self.mode,
            time: self.time,
            last_successful_time: self.last_successful_time,
            terminated: self.terminated,
            backend,
        })
    }

    pub fn set_state(&mut self, s: &SavedState) -> Res {
        self.require_interface("fmi2SetFMUstate", false)?;
        self.require(
            "fmi2SetFMUstate",
            &[
                Mode::StepComplete,
                Mode::StepFailed,
                Mode::Terminated,
                Mode::Error,
            ],
        )?;
        if s.guid != self.guid {
            return Err(self.fail(&format!(
                "fmi2SetFMUstate: the state belongs to another FMU (GUID {}, this one is {})",
                s.guid, self.guid
            )));
        }
        if let Err(e) = self.backend.load(&s.backend) {
            self.mode = Mode::Error;
            return Err(self.fail(&format!("fmi2SetFMUstate: {e}")));
        }
        self.mode = s.mode;
        self.time = s.time;
        self.last_successful_time = s.last_successful_time;
        self.terminated = s.terminated;
        Ok(())
    }

    pub fn get_real_status(&mut self, kind: fmi2StatusKind) -> Res<f64> {
        self.require_interface("fmi2GetRealStatus", false)?;
        self.require(
            "fmi2GetRealStatus",
            &[Mode::StepComplete, Mode::StepFailed, Mode::Terminated],
        )?;
        if kind == fmi2LastSuccessfulTime {
            Ok(self.last_successful_time)
        } else {
            Err(self.fail(&format!(
                "fmi2GetRealStatus: status kind {kind} has no Real value (only fmi2LastSuccessfulTime = 2)"
            )))
        }
    }

    pub fn get_boolean_status(&mut self, kind: fmi2StatusKind) -> Res<bool> {
        self.require_interface("fmi2GetBooleanStatus", false)?;
        self.require(
            "fmi2GetBooleanStatus",
            &[Mode::StepComplete, Mode::StepFailed, Mode::Terminated],
        )?;
        if kind == fmi2Terminated {
            Ok(self.terminated)
        } else {
            Err(self.fail(&format!(
                "fmi2GetBooleanStatus: status kind {kind} has no Boolean value (only fmi2Terminated = 3)"
            )))
        }
    }

    /// Keeps a string alive until the next string-returning call.
    pub fn hold_string(&mut self, s: &str) -> *const c_char {
        self.strings.clear();
        self.strings.push(c_string(s));
        self.strings[0].as_ptr()
    }

    pub fn guid(&self) -> &str {
        &self.guid
    }

    /// The FMU's current time (the communication point, or the time the importer set).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The scalar variables of the FMI 2.0 layout.
    pub fn vars(&self) -> &[FmuVar] {
        &self.vars
    }

    /// The model's number of event indicators.
    pub fn event_indicator_count(&self) -> usize {
        self.backend.view().event_indicators
    }
}
