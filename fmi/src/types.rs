//! The C types of the FMI 2.0 API (`fmi2TypesPlatform.h`, `fmi2FunctionTypes.h`) as Rust
//! declarations, for the exporting runtime and the importer alike.

#![allow(non_camel_case_types, non_upper_case_globals, non_snake_case)]

use std::os::raw::{c_char, c_int, c_uint, c_void};

pub type fmi2Component = *mut c_void;
pub type fmi2ComponentEnvironment = *mut c_void;
pub type fmi2FMUstate = *mut c_void;
pub type fmi2ValueReference = c_uint;
pub type fmi2Real = f64;
pub type fmi2Integer = c_int;
pub type fmi2Boolean = c_int;
pub type fmi2Char = c_char;
pub type fmi2String = *const fmi2Char;
pub type fmi2Byte = c_char;

pub const fmi2True: fmi2Boolean = 1;
pub const fmi2False: fmi2Boolean = 0;

/// `fmi2Status`, returned by every function. A plain C int rather than a Rust enum: an
/// imported FMU may return any value, and an out-of-range enum would be undefined
/// behaviour; values outside 0–5 read as errors ([`fmi2Status::is_ok`] is false).
#[repr(transparent)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct fmi2Status(pub c_int);

#[allow(non_upper_case_globals)]
impl fmi2Status {
    pub const fmi2OK: Self = Self(0);
    pub const fmi2Warning: Self = Self(1);
    pub const fmi2Discard: Self = Self(2);
    pub const fmi2Error: Self = Self(3);
    pub const fmi2Fatal: Self = Self(4);
    pub const fmi2Pending: Self = Self(5);

    /// The status code as the C enum value, if it is one of the six.
    pub fn from_c(v: c_int) -> Option<Self> {
        (0..=5).contains(&v).then_some(Self(v))
    }
    /// OK or warning: the call did what was asked.
    pub fn is_ok(self) -> bool {
        self == Self::fmi2OK || self == Self::fmi2Warning
    }
    /// The name used in log messages and by fmpy (`"fmi2OK"`, …); `"invalid"` for a
    /// value outside the six.
    pub fn name(self) -> &'static str {
        match self.0 {
            0 => "fmi2OK",
            1 => "fmi2Warning",
            2 => "fmi2Discard",
            3 => "fmi2Error",
            4 => "fmi2Fatal",
            5 => "fmi2Pending",
            _ => "invalid fmi2Status",
        }
    }
}

/// `fmi2Type`: which interface an instance is created for.
pub type fmi2Type = c_int;
pub const fmi2ModelExchange: fmi2Type = 0;
pub const fmi2CoSimulation: fmi2Type = 1;

/// `fmi2StatusKind` for the `fmi2Get*Status` functions.
pub type fmi2StatusKind = c_int;
pub const fmi2DoStepStatus: fmi2StatusKind = 0;
pub const fmi2PendingStatus: fmi2StatusKind = 1;
pub const fmi2LastSuccessfulTime: fmi2StatusKind = 2;
pub const fmi2Terminated: fmi2StatusKind = 3;

/// `fmi2CallbackLogger`: a C variadic function. Always call it with the format `"%s"`
/// and the message as the one variadic argument, so that `%` in a message is harmless.
pub type fmi2CallbackLogger = Option<
    unsafe extern "C" fn(
        env: fmi2ComponentEnvironment,
        instance_name: fmi2String,
        status: fmi2Status,
        category: fmi2String,
        message: fmi2String,
        ...
    ),
>;
pub type fmi2CallbackAllocateMemory =
    Option<unsafe extern "C" fn(nobj: usize, size: usize) -> *mut c_void>;
pub type fmi2CallbackFreeMemory = Option<unsafe extern "C" fn(obj: *mut c_void)>;
pub type fmi2StepFinished =
    Option<unsafe extern "C" fn(env: fmi2ComponentEnvironment, status: fmi2Status)>;

/// `fmi2CallbackFunctions`, passed by pointer to `fmi2Instantiate`.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct fmi2CallbackFunctions {
    pub logger: fmi2CallbackLogger,
    pub allocateMemory: fmi2CallbackAllocateMemory,
    pub freeMemory: fmi2CallbackFreeMemory,
    pub stepFinished: fmi2StepFinished,
    pub componentEnvironment: fmi2ComponentEnvironment,
}

/// The C signatures of the 34 entry points (`fmi2FunctionTypes.h`), defined once: the
/// Spindle runtime checks each of its exports against them at compile time and the
/// importer ([`crate::import::Fmu2Library`]) calls through them.
pub type Fmi2GetTypesPlatformFn = unsafe extern "C" fn() -> *const c_char;
pub type Fmi2GetVersionFn = unsafe extern "C" fn() -> *const c_char;
pub type Fmi2SetDebugLoggingFn = unsafe extern "C" fn(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n_categories: usize,
    categories: *const fmi2String,
) -> fmi2Status;
pub type Fmi2InstantiateFn = unsafe extern "C" fn(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    fmu_guid: fmi2String,
    fmu_resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component;
pub type Fmi2FreeInstanceFn = unsafe extern "C" fn(c: fmi2Component);
pub type Fmi2SetupExperimentFn = unsafe extern "C" fn(
    c: fmi2Component,
    tolerance_defined: fmi2Boolean,
    tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> fmi2Status;
/// `fmi2EnterInitializationMode`, `fmi2ExitInitializationMode`, `fmi2Terminate`,
/// `fmi2Reset` and `fmi2CancelStep`: the instance is the only argument.
pub type Fmi2ComponentFn = unsafe extern "C" fn(c: fmi2Component) -> fmi2Status;
pub type Fmi2EnterInitializationModeFn = Fmi2ComponentFn;
pub type Fmi2ExitInitializationModeFn = Fmi2ComponentFn;
pub type Fmi2TerminateFn = Fmi2ComponentFn;
pub type Fmi2ResetFn = Fmi2ComponentFn;
pub type Fmi2CancelStepFn = Fmi2ComponentFn;
/// `fmi2Get<T>`: `nvr` value references in, `nvr` values out.
pub type Fmi2GetFn<T> = unsafe extern "C" fn(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut T,
) -> fmi2Status;
/// `fmi2Set<T>`: `nvr` value references and `nvr` values in.
pub type Fmi2SetFn<T> = unsafe extern "C" fn(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const T,
) -> fmi2Status;
pub type Fmi2GetRealFn = Fmi2GetFn<fmi2Real>;
pub type Fmi2GetIntegerFn = Fmi2GetFn<fmi2Integer>;
pub type Fmi2GetBooleanFn = Fmi2GetFn<fmi2Boolean>;
pub type Fmi2GetStringFn = Fmi2GetFn<fmi2String>;
pub type Fmi2SetRealFn = Fmi2SetFn<fmi2Real>;
pub type Fmi2SetIntegerFn = Fmi2SetFn<fmi2Integer>;
pub type Fmi2SetBooleanFn = Fmi2SetFn<fmi2Boolean>;
pub type Fmi2SetStringFn = Fmi2SetFn<fmi2String>;
pub type Fmi2GetFMUstateFn =
    unsafe extern "C" fn(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status;
pub type Fmi2SetFMUstateFn =
    unsafe extern "C" fn(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status;
pub type Fmi2FreeFMUstateFn =
    unsafe extern "C" fn(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status;
pub type Fmi2SerializedFMUstateSizeFn =
    unsafe extern "C" fn(c: fmi2Component, state: fmi2FMUstate, size: *mut usize) -> fmi2Status;
pub type Fmi2SerializeFMUstateFn = unsafe extern "C" fn(
    c: fmi2Component,
    state: fmi2FMUstate,
    serialized_state: *mut fmi2Byte,
    size: usize,
) -> fmi2Status;
pub type Fmi2DeSerializeFMUstateFn = unsafe extern "C" fn(
    c: fmi2Component,
    serialized_state: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status;
pub type Fmi2GetDirectionalDerivativeFn = unsafe extern "C" fn(
    c: fmi2Component,
    v_unknown_ref: *const fmi2ValueReference,
    n_unknown: usize,
    v_known_ref: *const fmi2ValueReference,
    n_known: usize,
    dv_known: *const fmi2Real,
    dv_unknown: *mut fmi2Real,
) -> fmi2Status;
pub type Fmi2SetRealInputDerivativesFn = unsafe extern "C" fn(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *const fmi2Real,
) -> fmi2Status;
pub type Fmi2GetRealOutputDerivativesFn = unsafe extern "C" fn(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *mut fmi2Real,
) -> fmi2Status;
pub type Fmi2DoStepFn = unsafe extern "C" fn(
    c: fmi2Component,
    current_communication_point: fmi2Real,
    communication_step_size: fmi2Real,
    no_set_fmu_state_prior_to_current_point: fmi2Boolean,
) -> fmi2Status;
/// `fmi2Get<T>Status`: one status value of kind `s` out.
pub type Fmi2GetStatusOfFn<T> =
    unsafe extern "C" fn(c: fmi2Component, s: fmi2StatusKind, value: *mut T) -> fmi2Status;
pub type Fmi2GetStatusFn = Fmi2GetStatusOfFn<fmi2Status>;
pub type Fmi2GetRealStatusFn = Fmi2GetStatusOfFn<fmi2Real>;
pub type Fmi2GetIntegerStatusFn = Fmi2GetStatusOfFn<fmi2Integer>;
pub type Fmi2GetBooleanStatusFn = Fmi2GetStatusOfFn<fmi2Boolean>;
pub type Fmi2GetStringStatusFn = Fmi2GetStatusOfFn<fmi2String>;

/// The 34 functions an FMI 2.0 Co-Simulation FMU exports (the common ones plus the
/// Co-Simulation ones). Importers refuse a binary that lacks any of them.
pub const FMI2_CS_FUNCTIONS: [&str; 34] = [
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];

/// The log categories the Spindle runtime declares in `LogCategories`.
pub const LOG_CATEGORIES: [(&str, &str); 4] = [
    ("logEvents", "Events located and handled inside a step"),
    (
        "logStatusError",
        "Calls that return fmi2Error or fmi2Discard, with the reason",
    ),
    ("logSolver", "Integrator statistics after each step"),
    ("logAll", "Every call"),
];

/// `fmi2EventInfo`, filled by `fmi2NewDiscreteStates` (Model Exchange).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct fmi2EventInfo {
    pub newDiscreteStatesNeeded: fmi2Boolean,
    pub terminateSimulation: fmi2Boolean,
    pub nominalsOfContinuousStatesChanged: fmi2Boolean,
    pub valuesOfContinuousStatesChanged: fmi2Boolean,
    pub nextEventTimeDefined: fmi2Boolean,
    pub nextEventTime: fmi2Real,
}

/// The Model Exchange entry points an importer needs beyond the common ones.
pub const FMI2_ME_FUNCTIONS: [&str; 10] = [
    "fmi2EnterEventMode",
    "fmi2NewDiscreteStates",
    "fmi2EnterContinuousTimeMode",
    "fmi2CompletedIntegratorStep",
    "fmi2SetTime",
    "fmi2SetContinuousStates",
    "fmi2GetDerivatives",
    "fmi2GetEventIndicators",
    "fmi2GetContinuousStates",
    "fmi2GetNominalsOfContinuousStates",
];

pub type Fmi2EnterEventModeFn = Fmi2ComponentFn;
pub type Fmi2EnterContinuousTimeModeFn = Fmi2ComponentFn;
pub type Fmi2NewDiscreteStatesFn =
    unsafe extern "C" fn(c: fmi2Component, info: *mut fmi2EventInfo) -> fmi2Status;
pub type Fmi2CompletedIntegratorStepFn = unsafe extern "C" fn(
    c: fmi2Component,
    no_set_fmu_state_prior_to_current_point: fmi2Boolean,
    enter_event_mode: *mut fmi2Boolean,
    terminate_simulation: *mut fmi2Boolean,
) -> fmi2Status;
pub type Fmi2SetTimeFn = unsafe extern "C" fn(c: fmi2Component, time: fmi2Real) -> fmi2Status;
pub type Fmi2SetContinuousStatesFn =
    unsafe extern "C" fn(c: fmi2Component, x: *const fmi2Real, nx: usize) -> fmi2Status;
/// `fmi2GetDerivatives`, `fmi2GetEventIndicators`, `fmi2GetContinuousStates` and
/// `fmi2GetNominalsOfContinuousStates`: fill `n` reals.
pub type Fmi2GetRealVectorFn =
    unsafe extern "C" fn(c: fmi2Component, out: *mut fmi2Real, n: usize) -> fmi2Status;

#[cfg(test)]
mod tests {
    use super::*;

    /// An imported FMU returning a value outside the six statuses (here -1 and 7) used to
    /// be read into a Rust enum: undefined behaviour. Now it is an int that is not OK.
    #[test]
    fn out_of_range_status_from_an_fmu_is_not_ok() {
        for v in [-1, 7, c_int::MAX] {
            let s = fmi2Status(v);
            assert!(!s.is_ok(), "{v}");
            assert_eq!(fmi2Status::from_c(v), None);
            assert_eq!(s.name(), "invalid fmi2Status");
        }
        assert!(fmi2Status::fmi2OK.is_ok() && fmi2Status::fmi2Warning.is_ok());
        assert!(!fmi2Status::fmi2Discard.is_ok() && !fmi2Status::fmi2Error.is_ok());
        assert_eq!(fmi2Status::from_c(4), Some(fmi2Status::fmi2Fatal));
    }
}
