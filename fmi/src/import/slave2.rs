//! One FMI 2.0 instance of an imported FMU ([`Slave2`]): every call's status checked,
//! output buffers guarded, FMU states kept and serialised within bounds.

use std::ffi::CString;
use std::sync::Arc;

use super::callbacks::{LogEnv, LogForwarder, LogMessage, LogSink};
use super::{release_instance, CallError, CsFunctions, Fmu2Library, Interface, MeFunctions};
use crate::tempdir::TempDir;
use crate::types::*;

/// One instance of an imported FMU. Statuses are returned as they are; helpers turn
/// anything worse than a warning into a [`CallError`] carrying the logged messages and
/// the last time the instance was given (`fmi2SetupExperiment`, `fmi2DoStep`,
/// `fmi2SetTime`).
pub struct Slave2 {
    pub(super) lib: Arc<Fmu2Library>,
    pub(super) c: fmi2Component,
    pub(super) interface: Interface,
    pub(super) name: String,
    pub(super) time: std::cell::Cell<Option<f64>>,
    pub(super) once_key: Option<String>,
    pub(super) _callbacks: Box<fmi2CallbackFunctions>,
    /// The logger's environment, at a fixed address for as long as the instance lives.
    pub(super) _log_env: Box<LogEnv>,
    pub(super) log: Arc<LogSink>,
    /// The state kept by [`Slave2::save_state`] (null when none), freed on drop.
    pub(super) saved: std::cell::Cell<fmi2FMUstate>,
    /// The guarded buffers the FMU fills (see [`Slave2::guarded`]).
    pub(super) scratch_real: std::cell::RefCell<Vec<f64>>,
    pub(super) scratch_int: std::cell::RefCell<Vec<i32>>,
    pub(super) _temp: Option<Arc<TempDir>>,
}

// SAFETY: an FMI instance may be used from any one thread at a time.
unsafe impl Send for Slave2 {}

/// Elements past the end of every output buffer handed to an FMU (see
/// [`Slave2::guarded`]).
pub(crate) const GUARD: usize = 16;

/// An element type of FMU output buffers, with the pattern its guard is filled with.
trait Guarded: Copy {
    const PATTERN: Self;
    /// Bit-for-bit equality (a NaN pattern must equal itself).
    fn same(self, other: Self) -> bool;
}

impl Guarded for f64 {
    const PATTERN: f64 = f64::from_bits(0x7ff4_5a5a_5a5a_5a5a);
    fn same(self, other: Self) -> bool {
        self.to_bits() == other.to_bits()
    }
}

impl Guarded for i32 {
    const PATTERN: i32 = 0x5a5a_5a5a;
    fn same(self, other: Self) -> bool {
        self == other
    }
}

/// The largest serialised FMU state accepted, 1 GiB, in either direction (a larger
/// `fmi2SerializedFMUstateSize` is a broken FMU, not a state to allocate).
pub const MAX_SERIALIZED_STATE: usize = 1 << 30;

/// The byte the guard past a serialisation buffer is filled with.
const STATE_GUARD_BYTE: u8 = 0x5a;

/// What `fmi2CompletedIntegratorStep` asks of the importer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StepRequest {
    pub enter_event_mode: bool,
    pub terminate_simulation: bool,
}

/// What `fmi2NewDiscreteStates` reports (`fmi2EventInfo` with Rust types).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EventInfo {
    pub new_discrete_states_needed: bool,
    pub terminate_simulation: bool,
    pub nominals_of_continuous_states_changed: bool,
    pub values_of_continuous_states_changed: bool,
    pub next_event_time: Option<f64>,
}

impl Slave2 {
    pub fn component(&self) -> fmi2Component {
        self.c
    }
    pub fn library(&self) -> &Fmu2Library {
        &self.lib
    }
    pub fn interface(&self) -> Interface {
        self.interface
    }
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Also print every message the FMU logs to standard error as it arrives.
    pub fn echo_log(&self, on: bool) {
        self.log.set_echo(on);
    }
    /// Hand every message the FMU logs from now on to `forward` instead of keeping it.
    pub fn forward_log(&self, forward: LogForwarder) {
        self.log.set_forward(forward);
    }
    /// Messages logged so far (and clears them).
    pub fn take_log(&self) -> Vec<LogMessage> {
        self.log.take()
    }

    fn check(&self, function: &'static str, s: fmi2Status) -> Result<fmi2Status, CallError> {
        if s.is_ok() {
            Ok(s)
        } else {
            Err(CallError {
                instance: self.name.clone(),
                function,
                status: s,
                time: self.time.get(),
                messages: self.take_log(),
                crash: None,
            })
        }
    }

    fn misuse(&self, function: &'static str, why: String) -> CallError {
        CallError {
            instance: self.name.clone(),
            function,
            status: fmi2Status::fmi2Error,
            time: self.time.get(),
            messages: vec![LogMessage {
                instance: self.name.clone(),
                status: fmi2Status::fmi2Error,
                category: "importer".into(),
                message: why,
            }],
            crash: None,
        }
    }

    /// A call that fills `out`, made on a scratch buffer with [`GUARD`] elements past
    /// its end set to a pattern: an FMU that writes more values than it was asked for
    /// (within the guard) gets an error naming the function instead of corrupting
    /// memory unseen. The values are copied to `out` only when the guard is intact.
    fn guarded<T: Guarded>(
        &self,
        function: &'static str,
        scratch: &std::cell::RefCell<Vec<T>>,
        out: &mut [T],
        call: impl FnOnce(*mut T) -> fmi2Status,
    ) -> Result<(), CallError> {
        let Ok(mut buf) = scratch.try_borrow_mut() else {
            return Err(self.misuse(function, "called again from inside the FMU".into()));
        };
        buf.clear();
        buf.resize(out.len() + GUARD, T::PATTERN);
        let s = call(buf.as_mut_ptr());
        if buf[out.len()..].iter().any(|&g| !g.same(T::PATTERN)) {
            return Err(self.misuse(
                function,
                format!(
                    "the FMU wrote past the end of the buffer of {} values it was given",
                    out.len()
                ),
            ));
        }
        out.copy_from_slice(&buf[..out.len()]);
        self.check(function, s).map(|_| ())
    }

    fn cs(&self, function: &'static str) -> Result<&CsFunctions, CallError> {
        self.lib
            .cs
            .as_ref()
            .filter(|_| self.interface == Interface::CoSimulation)
            .ok_or_else(|| self.misuse(function, "not a Co-Simulation instance".into()))
    }

    fn me(&self, function: &'static str) -> Result<&MeFunctions, CallError> {
        self.lib
            .me
            .as_ref()
            .filter(|_| self.interface == Interface::ModelExchange)
            .ok_or_else(|| self.misuse(function, "not a Model Exchange instance".into()))
    }

    fn same_length(
        &self,
        function: &'static str,
        vrs: usize,
        values: usize,
    ) -> Result<(), CallError> {
        if vrs == values {
            Ok(())
        } else {
            Err(self.misuse(
                function,
                format!("{vrs} value references but {values} values"),
            ))
        }
    }

    pub fn setup_experiment(
        &self,
        tol: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Result<(), CallError> {
        self.time.set(Some(start));
        // SAFETY: valid instance.
        let s = unsafe {
            (self.lib.fmi2SetupExperiment)(
                self.c,
                fmi2Boolean::from(tol.is_some()),
                tol.unwrap_or(0.0),
                start,
                fmi2Boolean::from(stop.is_some()),
                stop.unwrap_or(0.0),
            )
        };
        self.check("fmi2SetupExperiment", s).map(|_| ())
    }
    pub fn enter_initialization_mode(&self) -> Result<(), CallError> {
        // SAFETY: valid instance.
        let s = unsafe { (self.lib.fmi2EnterInitializationMode)(self.c) };
        self.check("fmi2EnterInitializationMode", s).map(|_| ())
    }
    pub fn exit_initialization_mode(&self) -> Result<(), CallError> {
        // SAFETY: valid instance.
        let s = unsafe { (self.lib.fmi2ExitInitializationMode)(self.c) };
        self.check("fmi2ExitInitializationMode", s).map(|_| ())
    }
    pub fn do_step(&self, t: f64, h: f64) -> Result<fmi2Status, CallError> {
        let cs = self.cs("fmi2DoStep")?;
        self.time.set(Some(t));
        // SAFETY: valid instance.
        let s = unsafe { (cs.fmi2DoStep)(self.c, t, h, fmi2True) };
        let r = self.check("fmi2DoStep", s);
        if r.is_ok() {
            self.time.set(Some(t + h));
        }
        r
    }
    /// `fmi2DoStep`, where `fmi2Discard` with `fmi2Terminated` true (the FMU ended the
    /// simulation during the step) is not an error but `Ok(Some(last successful time))`.
    pub fn do_step_or_terminate(&self, t: f64, h: f64) -> Result<Option<f64>, CallError> {
        let cs = self.cs("fmi2DoStep")?;
        self.time.set(Some(t));
        // SAFETY: valid instance.
        let s = unsafe { (cs.fmi2DoStep)(self.c, t, h, fmi2True) };
        if s == fmi2Status::fmi2Discard {
            let mut terminated = fmi2False;
            let mut last = t;
            // SAFETY: valid instance and out-pointers.
            let (s1, s2) = unsafe {
                (
                    (cs.fmi2GetBooleanStatus)(self.c, fmi2Terminated, &mut terminated),
                    (cs.fmi2GetRealStatus)(self.c, fmi2LastSuccessfulTime, &mut last),
                )
            };
            if s1.is_ok() && terminated != fmi2False {
                let last = if s2.is_ok() && last.is_finite() {
                    last
                } else {
                    t
                };
                self.time.set(Some(last));
                return Ok(Some(last));
            }
        }
        self.check("fmi2DoStep", s)?;
        self.time.set(Some(t + h));
        Ok(None)
    }
    /// Raw status of `fmi2DoStep`, for tests of refusals.
    pub fn do_step_status(&self, t: f64, h: f64) -> fmi2Status {
        match self.cs("fmi2DoStep") {
            // SAFETY: valid instance.
            Ok(cs) => unsafe { (cs.fmi2DoStep)(self.c, t, h, fmi2True) },
            Err(_) => fmi2Status::fmi2Error,
        }
    }
    pub fn get_real(&self, vrs: &[fmi2ValueReference]) -> Result<Vec<f64>, CallError> {
        let mut out = vec![0.0; vrs.len()];
        self.get_real_into(vrs, &mut out).map(|_| out)
    }
    /// `fmi2GetReal` into a caller's buffer (no allocation per communication step).
    pub fn get_real_into(
        &self,
        vrs: &[fmi2ValueReference],
        out: &mut [f64],
    ) -> Result<(), CallError> {
        self.same_length("fmi2GetReal", vrs.len(), out.len())?;
        self.guarded("fmi2GetReal", &self.scratch_real, out, |p| {
            // SAFETY: `vrs` has `vrs.len()` elements, `p` at least as many.
            unsafe { (self.lib.fmi2GetReal)(self.c, vrs.as_ptr(), vrs.len(), p) }
        })
    }
    pub fn set_real(&self, vrs: &[fmi2ValueReference], values: &[f64]) -> Result<(), CallError> {
        self.same_length("fmi2SetReal", vrs.len(), values.len())?;
        // SAFETY: both buffers have `vrs.len()` elements.
        let s = unsafe { (self.lib.fmi2SetReal)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) };
        self.check("fmi2SetReal", s).map(|_| ())
    }
    pub fn get_integer(&self, vrs: &[fmi2ValueReference]) -> Result<Vec<i32>, CallError> {
        let mut out = vec![0; vrs.len()];
        self.guarded("fmi2GetInteger", &self.scratch_int, &mut out, |p| {
            // SAFETY: `vrs` has `vrs.len()` elements, `p` at least as many.
            unsafe { (self.lib.fmi2GetInteger)(self.c, vrs.as_ptr(), vrs.len(), p) }
        })
        .map(|_| out)
    }
    pub fn set_integer(&self, vrs: &[fmi2ValueReference], values: &[i32]) -> Result<(), CallError> {
        self.same_length("fmi2SetInteger", vrs.len(), values.len())?;
        // SAFETY: both buffers have `vrs.len()` elements.
        let s =
            unsafe { (self.lib.fmi2SetInteger)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) };
        self.check("fmi2SetInteger", s).map(|_| ())
    }
    pub fn get_boolean(&self, vrs: &[fmi2ValueReference]) -> Result<Vec<bool>, CallError> {
        let mut out = vec![fmi2False; vrs.len()];
        self.guarded("fmi2GetBoolean", &self.scratch_int, &mut out, |p| {
            // SAFETY: `vrs` has `vrs.len()` elements, `p` at least as many.
            unsafe { (self.lib.fmi2GetBoolean)(self.c, vrs.as_ptr(), vrs.len(), p) }
        })
        .map(|_| out.iter().map(|&b| b != fmi2False).collect())
    }
    pub fn set_boolean(
        &self,
        vrs: &[fmi2ValueReference],
        values: &[bool],
    ) -> Result<(), CallError> {
        self.same_length("fmi2SetBoolean", vrs.len(), values.len())?;
        let c: Vec<fmi2Boolean> = values.iter().map(|&b| fmi2Boolean::from(b)).collect();
        // SAFETY: both buffers have `vrs.len()` elements.
        let s = unsafe { (self.lib.fmi2SetBoolean)(self.c, vrs.as_ptr(), vrs.len(), c.as_ptr()) };
        self.check("fmi2SetBoolean", s).map(|_| ())
    }
    pub fn set_string(&self, vrs: &[fmi2ValueReference], values: &[&str]) -> Result<(), CallError> {
        self.same_length("fmi2SetString", vrs.len(), values.len())?;
        let owned = values
            .iter()
            .map(|v| CString::new(*v))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|_| self.misuse("fmi2SetString", "a value contains NUL".into()))?;
        let ptrs: Vec<fmi2String> = owned.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: both buffers have `vrs.len()` elements; the strings outlive the call.
        let s = unsafe { (self.lib.fmi2SetString)(self.c, vrs.as_ptr(), vrs.len(), ptrs.as_ptr()) };
        self.check("fmi2SetString", s).map(|_| ())
    }
    /// Raw status of `fmi2SetReal`, for tests of refusals.
    pub fn set_real_status(&self, vrs: &[fmi2ValueReference], values: &[f64]) -> fmi2Status {
        // SAFETY: the runtime reads `vrs.len()` elements of each.
        unsafe {
            (self.lib.fmi2SetReal)(
                self.c,
                vrs.as_ptr(),
                vrs.len().min(values.len()),
                values.as_ptr(),
            )
        }
    }
    pub fn reset(&self) -> Result<(), CallError> {
        // SAFETY: valid instance.
        let s = unsafe { (self.lib.fmi2Reset)(self.c) };
        self.check("fmi2Reset", s).map(|_| ())
    }
    pub fn terminate(&self) -> Result<(), CallError> {
        // SAFETY: valid instance.
        let s = unsafe { (self.lib.fmi2Terminate)(self.c) };
        self.check("fmi2Terminate", s).map(|_| ())
    }

    // ---- Model Exchange ----

    pub fn enter_event_mode(&self) -> Result<(), CallError> {
        let me = self.me("fmi2EnterEventMode")?;
        // SAFETY: valid instance.
        let s = unsafe { (me.fmi2EnterEventMode)(self.c) };
        self.check("fmi2EnterEventMode", s).map(|_| ())
    }
    pub fn enter_continuous_time_mode(&self) -> Result<(), CallError> {
        let me = self.me("fmi2EnterContinuousTimeMode")?;
        // SAFETY: valid instance.
        let s = unsafe { (me.fmi2EnterContinuousTimeMode)(self.c) };
        self.check("fmi2EnterContinuousTimeMode", s).map(|_| ())
    }
    pub fn new_discrete_states(&self) -> Result<EventInfo, CallError> {
        let me = self.me("fmi2NewDiscreteStates")?;
        let mut info = fmi2EventInfo::default();
        // SAFETY: valid instance and out-pointer.
        let s = unsafe { (me.fmi2NewDiscreteStates)(self.c, &mut info) };
        self.check("fmi2NewDiscreteStates", s)?;
        Ok(EventInfo {
            new_discrete_states_needed: info.newDiscreteStatesNeeded != fmi2False,
            terminate_simulation: info.terminateSimulation != fmi2False,
            nominals_of_continuous_states_changed: info.nominalsOfContinuousStatesChanged
                != fmi2False,
            values_of_continuous_states_changed: info.valuesOfContinuousStatesChanged != fmi2False,
            next_event_time: (info.nextEventTimeDefined != fmi2False).then_some(info.nextEventTime),
        })
    }
    pub fn completed_integrator_step(&self) -> Result<StepRequest, CallError> {
        let me = self.me("fmi2CompletedIntegratorStep")?;
        let (mut enter, mut terminate) = (fmi2False, fmi2False);
        // SAFETY: valid instance and out-pointers.
        let s = unsafe {
            (me.fmi2CompletedIntegratorStep)(self.c, fmi2True, &mut enter, &mut terminate)
        };
        self.check("fmi2CompletedIntegratorStep", s)?;
        Ok(StepRequest {
            enter_event_mode: enter != fmi2False,
            terminate_simulation: terminate != fmi2False,
        })
    }
    pub fn set_time(&self, t: f64) -> Result<(), CallError> {
        let me = self.me("fmi2SetTime")?;
        self.time.set(Some(t));
        // SAFETY: valid instance.
        let s = unsafe { (me.fmi2SetTime)(self.c, t) };
        self.check("fmi2SetTime", s).map(|_| ())
    }
    pub fn set_continuous_states(&self, x: &[f64]) -> Result<(), CallError> {
        let me = self.me("fmi2SetContinuousStates")?;
        // SAFETY: `x` has `x.len()` elements.
        let s = unsafe { (me.fmi2SetContinuousStates)(self.c, x.as_ptr(), x.len()) };
        self.check("fmi2SetContinuousStates", s).map(|_| ())
    }
    fn get_vector(
        &self,
        function: &'static str,
        pick: fn(&MeFunctions) -> Fmi2GetRealVectorFn,
        out: &mut [f64],
    ) -> Result<(), CallError> {
        let f = pick(self.me(function)?);
        let n = out.len();
        self.guarded(function, &self.scratch_real, out, |p| {
            // SAFETY: `p` has at least `n` elements.
            unsafe { f(self.c, p, n) }
        })
    }
    pub fn get_derivatives(&self, out: &mut [f64]) -> Result<(), CallError> {
        self.get_vector("fmi2GetDerivatives", |m| m.fmi2GetDerivatives, out)
    }
    /// `fmi2GetDirectionalDerivative`: `dv_unknown = (∂unknowns/∂knowns)·dv_known` at
    /// the instance's current point (value references of Real variables). Only for FMUs
    /// that declare `providesDirectionalDerivative`.
    pub fn get_directional_derivative(
        &self,
        unknowns: &[fmi2ValueReference],
        knowns: &[fmi2ValueReference],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Result<(), CallError> {
        const F: &str = "fmi2GetDirectionalDerivative";
        if dv_known.len() != knowns.len() || dv_unknown.len() != unknowns.len() {
            return Err(self.misuse(
                F,
                format!(
                    "{} seeds for {} knowns, room for {} values of {} unknowns",
                    dv_known.len(),
                    knowns.len(),
                    dv_unknown.len(),
                    unknowns.len()
                ),
            ));
        }
        // SAFETY: valid instance; each pointer has the length passed with it.
        let s = unsafe {
            (self.lib.fmi2GetDirectionalDerivative)(
                self.c,
                unknowns.as_ptr(),
                unknowns.len(),
                knowns.as_ptr(),
                knowns.len(),
                dv_known.as_ptr(),
                dv_unknown.as_mut_ptr(),
            )
        };
        self.check(F, s).map(|_| ())
    }
    pub fn get_event_indicators(&self, out: &mut [f64]) -> Result<(), CallError> {
        self.get_vector("fmi2GetEventIndicators", |m| m.fmi2GetEventIndicators, out)
    }
    pub fn get_continuous_states(&self, out: &mut [f64]) -> Result<(), CallError> {
        self.get_vector(
            "fmi2GetContinuousStates",
            |m| m.fmi2GetContinuousStates,
            out,
        )
    }
    pub fn get_nominals_of_continuous_states(&self, out: &mut [f64]) -> Result<(), CallError> {
        self.get_vector(
            "fmi2GetNominalsOfContinuousStates",
            |m| m.fmi2GetNominalsOfContinuousStates,
            out,
        )
    }
    /// `fmi2GetFMUstate` into the one state this instance keeps (the FMU reuses the
    /// memory of the previous one), for [`Slave2::restore_saved_state`]. Only for FMUs
    /// that declare `canGetAndSetFMUstate`.
    pub fn save_state(&self) -> Result<(), CallError> {
        let mut st = self.saved.get();
        // SAFETY: valid instance; `st` is null or a state this instance got.
        let s = unsafe { (self.lib.fmi2GetFMUstate)(self.c, &mut st) };
        self.saved.set(st);
        self.check("fmi2GetFMUstate", s).map(|_| ())
    }
    /// `fmi2SetFMUstate` with the state of the last [`Slave2::save_state`] (kept, so it
    /// can be restored again).
    pub fn restore_saved_state(&self) -> Result<(), CallError> {
        let st = self.saved.get();
        if st.is_null() {
            return Err(self.misuse("fmi2SetFMUstate", "no state was saved".into()));
        }
        // SAFETY: valid instance and a state it got.
        let s = unsafe { (self.lib.fmi2SetFMUstate)(self.c, st) };
        self.check("fmi2SetFMUstate", s).map(|_| ())
    }
    /// `fmi2GetFMUstate` then its serialisation, freeing the state. The size the FMU
    /// reports is not trusted: over [`MAX_SERIALIZED_STATE`] it is an error, and a
    /// guard past the buffer catches an FMU that writes more than it announced.
    pub fn serialize_state(&self) -> Result<Vec<u8>, CallError> {
        let mut st: fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: valid instance and out-pointer.
        let s = unsafe { (self.lib.fmi2GetFMUstate)(self.c, &mut st) };
        self.check("fmi2GetFMUstate", s)?;
        let r = self.serialize(st);
        // SAFETY: `st` is the state this instance just made, freed once.
        unsafe { (self.lib.fmi2FreeFMUstate)(self.c, &mut st) };
        r
    }
    fn serialize(&self, st: fmi2FMUstate) -> Result<Vec<u8>, CallError> {
        let mut n = 0usize;
        // SAFETY: valid instance, a state it made, an out-pointer.
        let s = unsafe { (self.lib.fmi2SerializedFMUstateSize)(self.c, st, &mut n) };
        self.check("fmi2SerializedFMUstateSize", s)?;
        if n > MAX_SERIALIZED_STATE {
            return Err(self.misuse(
                "fmi2SerializedFMUstateSize",
                format!("the FMU gave a state size of {n} bytes (at most {MAX_SERIALIZED_STATE})"),
            ));
        }
        let mut buf = vec![STATE_GUARD_BYTE; n + GUARD];
        // SAFETY: `buf` has room for `n` bytes and the guard past them.
        let s = unsafe {
            (self.lib.fmi2SerializeFMUstate)(self.c, st, buf.as_mut_ptr() as *mut fmi2Byte, n)
        };
        if buf[n..].iter().any(|&g| g != STATE_GUARD_BYTE) {
            return Err(self.misuse(
                "fmi2SerializeFMUstate",
                format!("the FMU wrote past the end of the buffer of {n} bytes it announced"),
            ));
        }
        self.check("fmi2SerializeFMUstate", s)?;
        buf.truncate(n);
        Ok(buf)
    }
    /// `fmi2DeSerializeFMUstate` then `fmi2SetFMUstate`, freeing the state.
    pub fn restore_serialized(&self, bytes: &[u8]) -> Result<(), CallError> {
        if bytes.len() > MAX_SERIALIZED_STATE {
            return Err(self.misuse(
                "fmi2DeSerializeFMUstate",
                format!("a state of {} bytes is over the limit", bytes.len()),
            ));
        }
        let mut st: fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: valid instance, a buffer of `bytes.len()` bytes, an out-pointer.
        let s = unsafe {
            (self.lib.fmi2DeSerializeFMUstate)(
                self.c,
                bytes.as_ptr() as *const fmi2Byte,
                bytes.len(),
                &mut st,
            )
        };
        self.check("fmi2DeSerializeFMUstate", s)?;
        // SAFETY: valid instance and the state it just made.
        let s = unsafe { (self.lib.fmi2SetFMUstate)(self.c, st) };
        let r = self.check("fmi2SetFMUstate", s).map(|_| ());
        // SAFETY: the state made above, freed once.
        unsafe { (self.lib.fmi2FreeFMUstate)(self.c, &mut st) };
        r
    }
}

impl Drop for Slave2 {
    fn drop(&mut self) {
        let mut st = self.saved.get();
        // SAFETY: the instance is valid and freed exactly once, after its saved state.
        unsafe {
            if !st.is_null() {
                (self.lib.fmi2FreeFMUstate)(self.c, &mut st);
            }
            (self.lib.fmi2FreeInstance)(self.c)
        }
        if let Some(key) = &self.once_key {
            release_instance(key);
        }
    }
}
