//! The C types of the FMI 3.0 API (`fmi3PlatformTypes.h`, `fmi3FunctionTypes.h`) that
//! the importer calls, as Rust declarations.
//!
//! Statuses and Booleans coming back from an FMU are taken as plain integers
//! (`c_int`, `u8`): a faulty FMU may return any bit pattern, and reading one into a Rust
//! enum or `bool` that does not allow it would be undefined behaviour.

#![allow(non_camel_case_types, non_upper_case_globals, non_snake_case)]

use std::os::raw::{c_char, c_int, c_void};

pub type fmi3Instance = *mut c_void;
pub type fmi3InstanceEnvironment = *mut c_void;
pub type fmi3FMUState = *mut c_void;
pub type fmi3ValueReference = u32;
/// `fmi3Boolean` is C's `bool`: one byte, read as non-zero = true.
pub type fmi3Boolean = u8;
pub type fmi3String = *const c_char;
pub type fmi3Byte = u8;
/// `fmi3Status` as the C enum's integer (0 OK … 4 Fatal, the same codes as FMI 2.0).
pub type fmi3Status = c_int;

pub const fmi3True: fmi3Boolean = 1;
pub const fmi3False: fmi3Boolean = 0;

/// `fmi3LogMessageCallback`: fixed arity (unlike FMI 2.0's variadic logger).
pub type Fmi3LogMessageCallback = unsafe extern "C" fn(
    env: fmi3InstanceEnvironment,
    status: fmi3Status,
    category: fmi3String,
    message: fmi3String,
);

pub type Fmi3GetVersionFn = unsafe extern "C" fn() -> *const c_char;
pub type Fmi3SetDebugLoggingFn =
    unsafe extern "C" fn(fmi3Instance, fmi3Boolean, usize, *const fmi3String) -> fmi3Status;
pub type Fmi3InstantiateModelExchangeFn = unsafe extern "C" fn(
    instance_name: fmi3String,
    instantiation_token: fmi3String,
    resource_path: fmi3String,
    visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    env: fmi3InstanceEnvironment,
    log_message: Option<Fmi3LogMessageCallback>,
) -> fmi3Instance;
/// The last argument is the `fmi3IntermediateUpdateCallback`, always NULL here.
pub type Fmi3InstantiateCoSimulationFn = unsafe extern "C" fn(
    instance_name: fmi3String,
    instantiation_token: fmi3String,
    resource_path: fmi3String,
    visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    event_mode_used: fmi3Boolean,
    early_return_allowed: fmi3Boolean,
    required_intermediate_variables: *const fmi3ValueReference,
    n_required_intermediate_variables: usize,
    env: fmi3InstanceEnvironment,
    log_message: Option<Fmi3LogMessageCallback>,
    intermediate_update: *const c_void,
) -> fmi3Instance;
pub type Fmi3FreeInstanceFn = unsafe extern "C" fn(fmi3Instance);
pub type Fmi3EnterInitializationModeFn = unsafe extern "C" fn(
    fmi3Instance,
    tolerance_defined: fmi3Boolean,
    tolerance: f64,
    start_time: f64,
    stop_time_defined: fmi3Boolean,
    stop_time: f64,
) -> fmi3Status;
pub type Fmi3InstanceFn = unsafe extern "C" fn(fmi3Instance) -> fmi3Status;
pub type Fmi3GetFn<T> = unsafe extern "C" fn(
    fmi3Instance,
    vrs: *const fmi3ValueReference,
    n_vrs: usize,
    values: *mut T,
    n_values: usize,
) -> fmi3Status;
pub type Fmi3SetFn<T> = unsafe extern "C" fn(
    fmi3Instance,
    vrs: *const fmi3ValueReference,
    n_vrs: usize,
    values: *const T,
    n_values: usize,
) -> fmi3Status;
pub type Fmi3GetFMUStateFn = unsafe extern "C" fn(fmi3Instance, *mut fmi3FMUState) -> fmi3Status;
pub type Fmi3SetFMUStateFn = unsafe extern "C" fn(fmi3Instance, fmi3FMUState) -> fmi3Status;
pub type Fmi3SerializedFMUStateSizeFn =
    unsafe extern "C" fn(fmi3Instance, fmi3FMUState, *mut usize) -> fmi3Status;
pub type Fmi3SerializeFMUStateFn =
    unsafe extern "C" fn(fmi3Instance, fmi3FMUState, *mut fmi3Byte, usize) -> fmi3Status;
pub type Fmi3DeserializeFMUStateFn =
    unsafe extern "C" fn(fmi3Instance, *const fmi3Byte, usize, *mut fmi3FMUState) -> fmi3Status;
pub type Fmi3UpdateDiscreteStatesFn = unsafe extern "C" fn(
    fmi3Instance,
    discrete_states_need_update: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    nominals_of_continuous_states_changed: *mut fmi3Boolean,
    values_of_continuous_states_changed: *mut fmi3Boolean,
    next_event_time_defined: *mut fmi3Boolean,
    next_event_time: *mut f64,
) -> fmi3Status;
pub type Fmi3CompletedIntegratorStepFn = unsafe extern "C" fn(
    fmi3Instance,
    no_set_fmu_state_prior_to_current_point: fmi3Boolean,
    enter_event_mode: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
) -> fmi3Status;
pub type Fmi3SetTimeFn = unsafe extern "C" fn(fmi3Instance, f64) -> fmi3Status;
pub type Fmi3SetContinuousStatesFn =
    unsafe extern "C" fn(fmi3Instance, *const f64, usize) -> fmi3Status;
pub type Fmi3GetRealVectorFn = unsafe extern "C" fn(fmi3Instance, *mut f64, usize) -> fmi3Status;
pub type Fmi3DoStepFn = unsafe extern "C" fn(
    fmi3Instance,
    current_communication_point: f64,
    communication_step_size: f64,
    no_set_fmu_state_prior_to_current_point: fmi3Boolean,
    event_handling_needed: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    early_return: *mut fmi3Boolean,
    last_successful_time: *mut f64,
) -> fmi3Status;

/// The 75 functions every FMI 3.0 binary exports (`fmi3Functions.h`), whatever
/// interfaces it offers: functions of an interface it lacks are still present and
/// return an error.
pub const FMI3_FUNCTIONS: [&str; 75] = [
    // Inquire version numbers, logging, instantiation.
    "fmi3GetVersion",
    "fmi3SetDebugLogging",
    "fmi3InstantiateModelExchange",
    "fmi3InstantiateCoSimulation",
    "fmi3InstantiateScheduledExecution",
    "fmi3FreeInstance",
    // Initialisation, events, termination.
    "fmi3EnterInitializationMode",
    "fmi3ExitInitializationMode",
    "fmi3EnterEventMode",
    "fmi3Terminate",
    "fmi3Reset",
    // Getting and setting values.
    "fmi3GetFloat32",
    "fmi3GetFloat64",
    "fmi3GetInt8",
    "fmi3GetUInt8",
    "fmi3GetInt16",
    "fmi3GetUInt16",
    "fmi3GetInt32",
    "fmi3GetUInt32",
    "fmi3GetInt64",
    "fmi3GetUInt64",
    "fmi3GetBoolean",
    "fmi3GetString",
    "fmi3GetBinary",
    "fmi3GetClock",
    "fmi3SetFloat32",
    "fmi3SetFloat64",
    "fmi3SetInt8",
    "fmi3SetUInt8",
    "fmi3SetInt16",
    "fmi3SetUInt16",
    "fmi3SetInt32",
    "fmi3SetUInt32",
    "fmi3SetInt64",
    "fmi3SetUInt64",
    "fmi3SetBoolean",
    "fmi3SetString",
    "fmi3SetBinary",
    "fmi3SetClock",
    // Dependencies, FMU state, derivatives.
    "fmi3GetNumberOfVariableDependencies",
    "fmi3GetVariableDependencies",
    "fmi3GetFMUState",
    "fmi3SetFMUState",
    "fmi3FreeFMUState",
    "fmi3SerializedFMUStateSize",
    "fmi3SerializeFMUState",
    "fmi3DeserializeFMUState",
    "fmi3GetDirectionalDerivative",
    "fmi3GetAdjointDerivative",
    // Configuration mode and clocks.
    "fmi3EnterConfigurationMode",
    "fmi3ExitConfigurationMode",
    "fmi3GetIntervalDecimal",
    "fmi3GetIntervalFraction",
    "fmi3GetShiftDecimal",
    "fmi3GetShiftFraction",
    "fmi3SetIntervalDecimal",
    "fmi3SetIntervalFraction",
    "fmi3SetShiftDecimal",
    "fmi3SetShiftFraction",
    "fmi3EvaluateDiscreteStates",
    "fmi3UpdateDiscreteStates",
    // Model Exchange.
    "fmi3EnterContinuousTimeMode",
    "fmi3CompletedIntegratorStep",
    "fmi3SetTime",
    "fmi3SetContinuousStates",
    "fmi3GetContinuousStateDerivatives",
    "fmi3GetEventIndicators",
    "fmi3GetContinuousStates",
    "fmi3GetNominalsOfContinuousStates",
    "fmi3GetNumberOfEventIndicators",
    "fmi3GetNumberOfContinuousStates",
    // Co-Simulation and Scheduled Execution.
    "fmi3EnterStepMode",
    "fmi3GetOutputDerivatives",
    "fmi3DoStep",
    "fmi3ActivateModelPartition",
];
