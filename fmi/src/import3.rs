//! Driving an FMI 3.0 instance (Co-Simulation or Model Exchange) with the same calls as
//! an FMI 2.0 one, so that [`crate::import::Slave`] hides the version.
//!
//! The description the rest of Spindle sees is the flattened one of
//! [`crate::description3`]: each scalar's value reference is its position, and
//! [`Layout3`] says which FMU variable and element it is. A get or set of some scalars
//! becomes one typed call (`fmi3GetFloat32`, `fmi3SetUInt16`…) per FMI 3.0 type, with
//! each variable's value reference once and room for all its elements. Values are
//! converted to Spindle's three kinds: Float32/Float64 to `f64`, the integer types and
//! Enumeration to `i32` (a value outside 32 bits is a [`CallError`], never wrapped),
//! Boolean to `bool`.
//!
//! Not used: clocks, Scheduled Execution, event mode in Co-Simulation, early return and
//! `intermediateUpdate` (instantiated with those off), Binary variables, configuration
//! mode (structural parameters keep their start values).

use std::cell::Cell;
use std::ffi::CString;
use std::os::raw::c_void;
use std::path::Path;
use std::sync::Arc;

use crate::description3::Layout3;
use crate::import::{
    cstr, load_library, resolve, CallError, EventInfo, Interface, LibraryError, LogMessage,
    LogSink, StepRequest, GUARD, MAX_SERIALIZED_STATE,
};
use crate::tempdir::TempDir;
use crate::types::fmi2Status;
use crate::types3::*;

/// The platform folder of FMI 3.0 binaries for this build (`binaries/<tuple>/`).
pub const PLATFORM3: &str = if cfg!(all(target_arch = "x86_64", target_os = "linux")) {
    "x86_64-linux"
} else if cfg!(all(target_arch = "aarch64", target_os = "linux")) {
    "aarch64-linux"
} else if cfg!(all(target_arch = "x86_64", target_os = "windows")) {
    "x86_64-windows"
} else if cfg!(all(target_arch = "aarch64", target_os = "macos")) {
    "aarch64-darwin"
} else if cfg!(all(target_arch = "x86_64", target_os = "macos")) {
    "x86_64-darwin"
} else {
    "unknown"
};

/// The typed getters and setters, one pair per FMI 3.0 type Spindle exchanges.
#[allow(non_snake_case)]
pub struct Accessors3 {
    pub fmi3GetFloat32: Fmi3GetFn<f32>,
    pub fmi3GetFloat64: Fmi3GetFn<f64>,
    pub fmi3GetInt8: Fmi3GetFn<i8>,
    pub fmi3GetUInt8: Fmi3GetFn<u8>,
    pub fmi3GetInt16: Fmi3GetFn<i16>,
    pub fmi3GetUInt16: Fmi3GetFn<u16>,
    pub fmi3GetInt32: Fmi3GetFn<i32>,
    pub fmi3GetUInt32: Fmi3GetFn<u32>,
    pub fmi3GetInt64: Fmi3GetFn<i64>,
    pub fmi3GetUInt64: Fmi3GetFn<u64>,
    pub fmi3GetBoolean: Fmi3GetFn<fmi3Boolean>,
    pub fmi3SetFloat32: Fmi3SetFn<f32>,
    pub fmi3SetFloat64: Fmi3SetFn<f64>,
    pub fmi3SetInt8: Fmi3SetFn<i8>,
    pub fmi3SetUInt8: Fmi3SetFn<u8>,
    pub fmi3SetInt16: Fmi3SetFn<i16>,
    pub fmi3SetUInt16: Fmi3SetFn<u16>,
    pub fmi3SetInt32: Fmi3SetFn<i32>,
    pub fmi3SetUInt32: Fmi3SetFn<u32>,
    pub fmi3SetInt64: Fmi3SetFn<i64>,
    pub fmi3SetUInt64: Fmi3SetFn<u64>,
    pub fmi3SetBoolean: Fmi3SetFn<fmi3Boolean>,
    pub fmi3SetString: Fmi3SetFn<fmi3String>,
}

/// The Model Exchange entry points.
#[allow(non_snake_case)]
pub struct Me3 {
    pub fmi3InstantiateModelExchange: Fmi3InstantiateModelExchangeFn,
    pub fmi3EnterContinuousTimeMode: Fmi3InstanceFn,
    pub fmi3CompletedIntegratorStep: Fmi3CompletedIntegratorStepFn,
    pub fmi3SetTime: Fmi3SetTimeFn,
    pub fmi3SetContinuousStates: Fmi3SetContinuousStatesFn,
    pub fmi3GetContinuousStateDerivatives: Fmi3GetRealVectorFn,
    pub fmi3GetEventIndicators: Fmi3GetRealVectorFn,
    pub fmi3GetContinuousStates: Fmi3GetRealVectorFn,
    pub fmi3GetNominalsOfContinuousStates: Fmi3GetRealVectorFn,
}

/// The Co-Simulation entry points.
#[allow(non_snake_case)]
pub struct Cs3 {
    pub fmi3InstantiateCoSimulation: Fmi3InstantiateCoSimulationFn,
    pub fmi3DoStep: Fmi3DoStepFn,
}

/// The entry points of an FMI 3.0 binary, resolved: the common ones and those of each
/// interface it was opened for.
#[allow(non_snake_case)]
pub struct Fmu3Library {
    pub fmi3GetVersion: Fmi3GetVersionFn,
    pub fmi3SetDebugLogging: Fmi3SetDebugLoggingFn,
    pub fmi3FreeInstance: Fmi3FreeInstanceFn,
    pub fmi3EnterInitializationMode: Fmi3EnterInitializationModeFn,
    pub fmi3ExitInitializationMode: Fmi3InstanceFn,
    pub fmi3EnterEventMode: Fmi3InstanceFn,
    pub fmi3UpdateDiscreteStates: Fmi3UpdateDiscreteStatesFn,
    pub fmi3Terminate: Fmi3InstanceFn,
    pub fmi3Reset: Fmi3InstanceFn,
    pub fmi3GetFMUState: Fmi3GetFMUStateFn,
    pub fmi3SetFMUState: Fmi3SetFMUStateFn,
    pub fmi3FreeFMUState: Fmi3GetFMUStateFn,
    pub fmi3SerializedFMUStateSize: Fmi3SerializedFMUStateSizeFn,
    pub fmi3SerializeFMUState: Fmi3SerializeFMUStateFn,
    pub fmi3DeserializeFMUState: Fmi3DeserializeFMUStateFn,
    pub values: Accessors3,
    pub cs: Option<Cs3>,
    pub me: Option<Me3>,
    // Last, so that the pointers above are never used after the library is unloaded.
    _lib: libloading::Library,
}

impl Fmu3Library {
    /// Loads a binary and resolves the common functions plus those of Co-Simulation
    /// (`cs`) and Model Exchange (`me`).
    pub fn open_for(path: &Path, cs: bool, me: bool) -> Result<Self, LibraryError> {
        let lib = load_library(path)?;
        let cs = if cs {
            Some(resolve!(lib; Cs3 { fmi3InstantiateCoSimulation, fmi3DoStep }))
        } else {
            None
        };
        let me = if me {
            Some(resolve!(lib; Me3 {
                fmi3InstantiateModelExchange, fmi3EnterContinuousTimeMode,
                fmi3CompletedIntegratorStep, fmi3SetTime, fmi3SetContinuousStates,
                fmi3GetContinuousStateDerivatives, fmi3GetEventIndicators,
                fmi3GetContinuousStates, fmi3GetNominalsOfContinuousStates,
            }))
        } else {
            None
        };
        let values = resolve!(lib; Accessors3 {
            fmi3GetFloat32, fmi3GetFloat64, fmi3GetInt8, fmi3GetUInt8, fmi3GetInt16,
            fmi3GetUInt16, fmi3GetInt32, fmi3GetUInt32, fmi3GetInt64, fmi3GetUInt64,
            fmi3GetBoolean, fmi3SetFloat32, fmi3SetFloat64, fmi3SetInt8, fmi3SetUInt8,
            fmi3SetInt16, fmi3SetUInt16, fmi3SetInt32, fmi3SetUInt32, fmi3SetInt64,
            fmi3SetUInt64, fmi3SetBoolean, fmi3SetString,
        });
        Ok(resolve!(lib; Fmu3Library {
            fmi3GetVersion, fmi3SetDebugLogging, fmi3FreeInstance,
            fmi3EnterInitializationMode, fmi3ExitInitializationMode, fmi3EnterEventMode,
            fmi3UpdateDiscreteStates, fmi3Terminate, fmi3Reset, fmi3GetFMUState,
            fmi3SetFMUState, fmi3FreeFMUState, fmi3SerializedFMUStateSize,
            fmi3SerializeFMUState, fmi3DeserializeFMUState,
        }, values: values, cs: cs, me: me, _lib: lib))
    }

    /// `fmi3GetVersion()`.
    pub fn version(&self) -> String {
        // SAFETY: returns a static C string per the standard (or NULL, which cstr takes).
        unsafe { cstr((self.fmi3GetVersion)()) }
    }
}

/// What the logger callback is handed as `instanceEnvironment`: the sink and the
/// instance's name (FMI 3.0 messages do not carry it).
struct Env3 {
    sink: Arc<LogSink>,
    name: String,
}

/// The FMI 3.0 logger: a fixed-arity C function, so no shim is needed. No panic leaves
/// it.
unsafe extern "C" fn log_message3(
    env: fmi3InstanceEnvironment,
    status: fmi3Status,
    category: fmi3String,
    message: fmi3String,
) {
    if env.is_null() {
        return;
    }
    let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        // SAFETY: `env` is the `Box<Env3>` pointer given at instantiation, owned by the
        // `Slave3` and alive for as long as the instance.
        let env = unsafe { &*(env as *const Env3) };
        // SAFETY: the category and message are C strings (or NULL) valid during the
        // callback, per the standard.
        let (category, message) = unsafe { (cstr(category), cstr(message)) };
        env.sink.push(LogMessage {
            instance: env.name.clone(),
            status: fmi2Status::from_c(status.min(4)).unwrap_or(fmi2Status::fmi2Error),
            category,
            message,
        });
    }));
}

/// What [`instantiate`] needs from the [`crate::import::Fmu`] being instantiated.
pub(crate) struct Instantiation<'a> {
    pub lib: Arc<Fmu3Library>,
    pub layout: Arc<Layout3>,
    pub name: &'a str,
    pub token: &'a CString,
    pub resources: &'a Path,
    pub interface: Interface,
    pub logging_on: bool,
    pub log: Arc<LogSink>,
    pub once_key: Option<String>,
    pub temp: Option<Arc<TempDir>>,
}

/// Creates an instance, or returns the messages it logged when the FMU returned NULL.
pub(crate) fn instantiate(i: Instantiation<'_>) -> Result<Slave3, Vec<LogMessage>> {
    let kept = |log: &LogSink| {
        log.kept
            .lock()
            .map(|v| v.iter().cloned().collect())
            .unwrap_or_default()
    };
    let refuse = |why: &str| {
        vec![LogMessage {
            instance: i.name.to_string(),
            status: fmi2Status::fmi2Error,
            category: "importer".into(),
            message: why.to_string(),
        }]
    };
    let (Ok(cname), Some(res)) = (CString::new(i.name), i.resources.to_str()) else {
        return Err(refuse(
            "the instance name or resource path cannot be given to C",
        ));
    };
    // FMI 3.0 passes the resources folder as a native path ending in a separator.
    let Ok(resources) = CString::new(format!("{res}{}", std::path::MAIN_SEPARATOR)) else {
        return Err(refuse("the resource path contains NUL"));
    };
    let env = Box::new(Env3 {
        sink: i.log.clone(),
        name: i.name.to_string(),
    });
    let env_ptr = &*env as *const Env3 as *mut c_void;
    let logging = fmi3Boolean::from(i.logging_on);
    let c = match i.interface {
        Interface::CoSimulation => match &i.lib.cs {
            // SAFETY: every pointer is valid for the call; the environment box and the
            // log sink outlive the instance (both owned by the returned `Slave3`).
            Some(cs) => unsafe {
                (cs.fmi3InstantiateCoSimulation)(
                    cname.as_ptr(),
                    i.token.as_ptr(),
                    resources.as_ptr(),
                    fmi3False,
                    logging,
                    fmi3False,
                    fmi3False,
                    std::ptr::null(),
                    0,
                    env_ptr,
                    Some(log_message3),
                    std::ptr::null(),
                )
            },
            None => return Err(refuse("the binary has no Co-Simulation entry points")),
        },
        Interface::ModelExchange => match &i.lib.me {
            // SAFETY: as above.
            Some(me) => unsafe {
                (me.fmi3InstantiateModelExchange)(
                    cname.as_ptr(),
                    i.token.as_ptr(),
                    resources.as_ptr(),
                    fmi3False,
                    logging,
                    env_ptr,
                    Some(log_message3),
                )
            },
            None => return Err(refuse("the binary has no Model Exchange entry points")),
        },
    };
    if c.is_null() {
        return Err(kept(&i.log));
    }
    Ok(Slave3 {
        lib: i.lib,
        layout: i.layout,
        c,
        interface: i.interface,
        name: i.name.to_string(),
        time: Cell::new(None),
        experiment: Cell::new((None, 0.0, None)),
        once_key: i.once_key,
        _env: env,
        log: i.log,
        saved: Cell::new(std::ptr::null_mut()),
        _temp: i.temp,
    })
}

/// One FMI 3.0 instance. Its methods are those of the FMI 2.0 [`crate::import::Slave2`],
/// named after the FMI 2.0 calls they stand for.
pub struct Slave3 {
    lib: Arc<Fmu3Library>,
    layout: Arc<Layout3>,
    c: fmi3Instance,
    interface: Interface,
    name: String,
    time: Cell<Option<f64>>,
    /// Tolerance, start and stop time, given to `fmi3EnterInitializationMode`.
    experiment: Cell<(Option<f64>, f64, Option<f64>)>,
    once_key: Option<String>,
    _env: Box<Env3>,
    log: Arc<LogSink>,
    /// The state kept by [`Slave3::save_state`] (null when none), freed on drop.
    saved: Cell<fmi3FMUState>,
    _temp: Option<Arc<TempDir>>,
}

// SAFETY: an FMI instance may be used from any one thread at a time; `Slave3` is not
// `Sync`, and nothing in it is shared with another thread.
unsafe impl Send for Slave3 {}

mod values;

impl Slave3 {
    pub fn component(&self) -> *mut c_void {
        self.c
    }
    pub fn library(&self) -> &Fmu3Library {
        &self.lib
    }
    pub fn interface(&self) -> Interface {
        self.interface
    }
    pub fn name(&self) -> &str {
        &self.name
    }
    pub(crate) fn log(&self) -> &LogSink {
        &self.log
    }
    pub(crate) fn take_log(&self) -> Vec<LogMessage> {
        self.log.take()
    }

    fn check(&self, function: &'static str, s: fmi3Status) -> Result<fmi2Status, CallError> {
        let s = fmi2Status::from_c(s.min(5)).unwrap_or(fmi2Status::fmi2Error);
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

    fn cs(&self, function: &'static str) -> Result<&Cs3, CallError> {
        self.lib
            .cs
            .as_ref()
            .filter(|_| self.interface == Interface::CoSimulation)
            .ok_or_else(|| self.misuse(function, "not a Co-Simulation instance".into()))
    }

    fn me(&self, function: &'static str) -> Result<&Me3, CallError> {
        self.lib
            .me
            .as_ref()
            .filter(|_| self.interface == Interface::ModelExchange)
            .ok_or_else(|| self.misuse(function, "not a Model Exchange instance".into()))
    }

    /// Kept for `fmi3EnterInitializationMode`, which takes what FMI 2.0's
    /// `fmi2SetupExperiment` did.
    pub fn setup_experiment(
        &self,
        tol: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Result<(), CallError> {
        self.time.set(Some(start));
        self.experiment.set((tol, start, stop));
        Ok(())
    }
    pub fn enter_initialization_mode(&self) -> Result<(), CallError> {
        let (tol, start, stop) = self.experiment.get();
        // SAFETY: valid instance; plain values.
        let s = unsafe {
            (self.lib.fmi3EnterInitializationMode)(
                self.c,
                fmi3Boolean::from(tol.is_some()),
                tol.unwrap_or(0.0),
                start,
                fmi3Boolean::from(stop.is_some()),
                stop.unwrap_or(0.0),
            )
        };
        self.check("fmi3EnterInitializationMode", s).map(|_| ())
    }
    fn plain(&self, function: &'static str, f: Fmi3InstanceFn) -> Result<(), CallError> {
        // SAFETY: valid instance; the function takes only it.
        let s = unsafe { f(self.c) };
        self.check(function, s).map(|_| ())
    }
    pub fn exit_initialization_mode(&self) -> Result<(), CallError> {
        self.plain(
            "fmi3ExitInitializationMode",
            self.lib.fmi3ExitInitializationMode,
        )
    }
    pub fn reset(&self) -> Result<(), CallError> {
        self.plain("fmi3Reset", self.lib.fmi3Reset)
    }
    pub fn terminate(&self) -> Result<(), CallError> {
        self.plain("fmi3Terminate", self.lib.fmi3Terminate)
    }

    /// `fmi3DoStep` without early return; `Ok(Some(t))` when the FMU asked to terminate
    /// at its last successful time `t`.
    pub fn do_step_or_terminate(&self, t: f64, h: f64) -> Result<Option<f64>, CallError> {
        let cs = self.cs("fmi3DoStep")?;
        self.time.set(Some(t));
        let (mut event, mut terminate, mut early) = (fmi3False, fmi3False, fmi3False);
        let mut last = t;
        // SAFETY: valid instance and out-pointers.
        let s = unsafe {
            (cs.fmi3DoStep)(
                self.c,
                t,
                h,
                fmi3True,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            )
        };
        let status = self.check("fmi3DoStep", s);
        if terminate != fmi3False && (status.is_ok() || s == 2) {
            let last = if last.is_finite() && last >= t {
                last
            } else {
                t
            };
            self.time.set(Some(last));
            return Ok(Some(last));
        }
        status?;
        self.time.set(Some(t + h));
        Ok(None)
    }
    pub fn do_step(&self, t: f64, h: f64) -> Result<fmi2Status, CallError> {
        match self.do_step_or_terminate(t, h)? {
            None => Ok(fmi2Status::fmi2OK),
            Some(_) => Err(self.misuse("fmi3DoStep", "the FMU terminated the simulation".into())),
        }
    }
    pub fn do_step_status(&self, t: f64, h: f64) -> fmi2Status {
        match self.do_step(t, h) {
            Ok(s) => s,
            Err(e) => e.status,
        }
    }

    // ---- Model Exchange ----

    pub fn enter_event_mode(&self) -> Result<(), CallError> {
        self.me("fmi3EnterEventMode")?;
        self.plain("fmi3EnterEventMode", self.lib.fmi3EnterEventMode)
    }
    pub fn enter_continuous_time_mode(&self) -> Result<(), CallError> {
        let me = self.me("fmi3EnterContinuousTimeMode")?;
        self.plain(
            "fmi3EnterContinuousTimeMode",
            me.fmi3EnterContinuousTimeMode,
        )
    }
    /// `fmi3UpdateDiscreteStates`, reported as FMI 2.0's event info.
    pub fn new_discrete_states(&self) -> Result<EventInfo, CallError> {
        self.me("fmi3UpdateDiscreteStates")?;
        let mut flags = [fmi3False; 5];
        let mut next = 0.0;
        let [a, b, c, d, e] = &mut flags;
        // SAFETY: valid instance and out-pointers.
        let s = unsafe { (self.lib.fmi3UpdateDiscreteStates)(self.c, a, b, c, d, e, &mut next) };
        self.check("fmi3UpdateDiscreteStates", s)?;
        let on = |f: u8| f != fmi3False;
        Ok(EventInfo {
            new_discrete_states_needed: on(flags[0]),
            terminate_simulation: on(flags[1]),
            nominals_of_continuous_states_changed: on(flags[2]),
            values_of_continuous_states_changed: on(flags[3]),
            next_event_time: on(flags[4]).then_some(next),
        })
    }
    pub fn completed_integrator_step(&self) -> Result<StepRequest, CallError> {
        let me = self.me("fmi3CompletedIntegratorStep")?;
        let (mut enter, mut terminate) = (fmi3False, fmi3False);
        // SAFETY: valid instance and out-pointers.
        let s = unsafe {
            (me.fmi3CompletedIntegratorStep)(self.c, fmi3True, &mut enter, &mut terminate)
        };
        self.check("fmi3CompletedIntegratorStep", s)?;
        Ok(StepRequest {
            enter_event_mode: enter != fmi3False,
            terminate_simulation: terminate != fmi3False,
        })
    }
    pub fn set_time(&self, t: f64) -> Result<(), CallError> {
        let me = self.me("fmi3SetTime")?;
        self.time.set(Some(t));
        // SAFETY: valid instance.
        let s = unsafe { (me.fmi3SetTime)(self.c, t) };
        self.check("fmi3SetTime", s).map(|_| ())
    }
    pub fn set_continuous_states(&self, x: &[f64]) -> Result<(), CallError> {
        let me = self.me("fmi3SetContinuousStates")?;
        // SAFETY: `x` has `x.len()` elements, the count passed.
        let s = unsafe { (me.fmi3SetContinuousStates)(self.c, x.as_ptr(), x.len()) };
        self.check("fmi3SetContinuousStates", s).map(|_| ())
    }
    fn get_vector(
        &self,
        function: &'static str,
        pick: fn(&Me3) -> Fmi3GetRealVectorFn,
        out: &mut [f64],
    ) -> Result<(), CallError> {
        let f = pick(self.me(function)?);
        let n = out.len();
        let mut buf = vec![<f64 as values::Elem>::PATTERN; n + GUARD];
        // SAFETY: `buf` has room for `n` values and the guard past them.
        let s = unsafe { f(self.c, buf.as_mut_ptr(), n) };
        self.guard_intact(function, &buf, n)?;
        out.copy_from_slice(&buf[..n]);
        self.check(function, s).map(|_| ())
    }
    pub fn get_derivatives(&self, out: &mut [f64]) -> Result<(), CallError> {
        self.get_vector(
            "fmi3GetContinuousStateDerivatives",
            |m| m.fmi3GetContinuousStateDerivatives,
            out,
        )
    }
    pub fn get_event_indicators(&self, out: &mut [f64]) -> Result<(), CallError> {
        self.get_vector("fmi3GetEventIndicators", |m| m.fmi3GetEventIndicators, out)
    }
    pub fn get_continuous_states(&self, out: &mut [f64]) -> Result<(), CallError> {
        self.get_vector(
            "fmi3GetContinuousStates",
            |m| m.fmi3GetContinuousStates,
            out,
        )
    }
    pub fn get_nominals_of_continuous_states(&self, out: &mut [f64]) -> Result<(), CallError> {
        self.get_vector(
            "fmi3GetNominalsOfContinuousStates",
            |m| m.fmi3GetNominalsOfContinuousStates,
            out,
        )
    }
    /// Never offered for FMI 3.0 (the description says `providesDirectionalDerivative`
    /// is false), so an importer differentiates numerically.
    pub fn get_directional_derivative(
        &self,
        _unknowns: &[u32],
        _knowns: &[u32],
        _dv_known: &[f64],
        _dv_unknown: &mut [f64],
    ) -> Result<(), CallError> {
        Err(self.misuse(
            "fmi3GetDirectionalDerivative",
            "directional derivatives of FMI 3.0 FMUs are not used".into(),
        ))
    }

    // ---- FMU state ----

    /// `fmi3GetFMUState` into the one state this instance keeps. The state pointer never
    /// leaves this instance, so `fmi3SetFMUState` only ever gets a state it made.
    pub fn save_state(&self) -> Result<(), CallError> {
        let mut st = self.saved.get();
        // SAFETY: valid instance; `st` is null or a state this instance got.
        let s = unsafe { (self.lib.fmi3GetFMUState)(self.c, &mut st) };
        self.saved.set(st);
        self.check("fmi3GetFMUState", s).map(|_| ())
    }
    pub fn restore_saved_state(&self) -> Result<(), CallError> {
        let st = self.saved.get();
        if st.is_null() {
            return Err(self.misuse("fmi3SetFMUState", "no state was saved".into()));
        }
        // SAFETY: valid instance and a state it got.
        let s = unsafe { (self.lib.fmi3SetFMUState)(self.c, st) };
        self.check("fmi3SetFMUState", s).map(|_| ())
    }
    /// `fmi3GetFMUState`, then its serialisation (size bounded by
    /// [`MAX_SERIALIZED_STATE`], writes past it caught by a guard), freeing the state.
    pub fn serialize_state(&self) -> Result<Vec<u8>, CallError> {
        let mut st: fmi3FMUState = std::ptr::null_mut();
        // SAFETY: valid instance and out-pointer.
        let s = unsafe { (self.lib.fmi3GetFMUState)(self.c, &mut st) };
        self.check("fmi3GetFMUState", s)?;
        let r = self.serialize(st);
        // SAFETY: `st` is the state this instance just made, freed once.
        unsafe { (self.lib.fmi3FreeFMUState)(self.c, &mut st) };
        r
    }
    fn serialize(&self, st: fmi3FMUState) -> Result<Vec<u8>, CallError> {
        let mut n = 0usize;
        // SAFETY: valid instance, a state it made, an out-pointer.
        let s = unsafe { (self.lib.fmi3SerializedFMUStateSize)(self.c, st, &mut n) };
        self.check("fmi3SerializedFMUStateSize", s)?;
        if n > MAX_SERIALIZED_STATE {
            return Err(self.misuse(
                "fmi3SerializedFMUStateSize",
                format!("the FMU gave a state size of {n} bytes (at most {MAX_SERIALIZED_STATE})"),
            ));
        }
        let mut buf = vec![<u8 as values::Elem>::PATTERN; n + GUARD];
        // SAFETY: `buf` has room for `n` bytes and the guard past them.
        let s = unsafe { (self.lib.fmi3SerializeFMUState)(self.c, st, buf.as_mut_ptr(), n) };
        self.guard_intact("fmi3SerializeFMUState", &buf, n)?;
        self.check("fmi3SerializeFMUState", s)?;
        buf.truncate(n);
        Ok(buf)
    }
    pub fn restore_serialized(&self, bytes: &[u8]) -> Result<(), CallError> {
        if bytes.len() > MAX_SERIALIZED_STATE {
            return Err(self.misuse(
                "fmi3DeserializeFMUState",
                format!("a state of {} bytes is over the limit", bytes.len()),
            ));
        }
        let mut st: fmi3FMUState = std::ptr::null_mut();
        // SAFETY: valid instance, a buffer of `bytes.len()` bytes, an out-pointer.
        let s = unsafe {
            (self.lib.fmi3DeserializeFMUState)(self.c, bytes.as_ptr(), bytes.len(), &mut st)
        };
        self.check("fmi3DeserializeFMUState", s)?;
        // SAFETY: valid instance and the state it just made.
        let s = unsafe { (self.lib.fmi3SetFMUState)(self.c, st) };
        let r = self.check("fmi3SetFMUState", s).map(|_| ());
        // SAFETY: the state made above, freed once.
        unsafe { (self.lib.fmi3FreeFMUState)(self.c, &mut st) };
        r
    }

    fn guard_intact<T: values::Elem>(
        &self,
        function: &'static str,
        buf: &[T],
        n: usize,
    ) -> Result<(), CallError> {
        if buf[n..].iter().all(|&g| g.same(T::PATTERN)) {
            Ok(())
        } else {
            Err(self.misuse(
                function,
                format!("the FMU wrote past the end of the buffer of {n} values it was given"),
            ))
        }
    }
}

impl Drop for Slave3 {
    fn drop(&mut self) {
        let mut st = self.saved.get();
        // SAFETY: the instance is valid and freed exactly once, after its saved state.
        unsafe {
            if !st.is_null() {
                (self.lib.fmi3FreeFMUState)(self.c, &mut st);
            }
            (self.lib.fmi3FreeInstance)(self.c)
        }
        if let Some(key) = &self.once_key {
            crate::import::release_instance(key);
        }
    }
}
