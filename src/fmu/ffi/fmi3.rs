//! The FMI 3.0 functions: all 75 of `fmi3Functions.h`. Model Exchange and
//! Co-Simulation are implemented (without event mode in Co-Simulation, early return or
//! intermediate update); the functions of what this FMU does not declare — clocks,
//! Scheduled Execution, configuration mode, derivatives, the types it has no variables
//! of — refuse with the reason through the logger. Each converts its arguments and
//! hands the work to the shared implementation in the parent module or to the
//! [`Instance`].

#![allow(non_snake_case)]

use std::os::raw::c_char;

use spindle_fmi::types::fmi2Status;

use super::abi3::*;
use super::*;
use crate::fmu::instance::{log_to, Category, Logger};

/// # Safety
/// The FMI 3.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

/// # Safety
/// The FMI 3.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    instance: fmi3Instance,
    loggingOn: fmi3Boolean,
    nCategories: usize,
    categories: *const fmi3String,
) -> fmi3Status {
    // SAFETY: `categories` has `nCategories` C strings, per the standard.
    unsafe {
        set_debug_logging(
            instance,
            "fmi3SetDebugLogging",
            loggingOn != 0,
            nCategories,
            categories,
        )
    }
    .into()
}

/// What both instantiation functions share: the strings checked, the model built, the
/// instance registered; `refusal` is a reason to refuse found in the arguments only
/// one of them has.
///
/// # Safety
/// The string arguments are C strings or NULL.
#[allow(clippy::too_many_arguments)]
unsafe fn instantiate(
    call: &str,
    instanceName: fmi3String,
    instantiationToken: fmi3String,
    resourcePath: fmi3String,
    loggingOn: fmi3Boolean,
    environment: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
    model_exchange: bool,
    refusal: Option<String>,
) -> fmi3Instance {
    let logger = Logger::Fmi3 {
        environment,
        log_message: logMessage,
    };
    // SAFETY: a C string or NULL, per this function's contract.
    let name = unsafe { str_arg(instanceName) };
    let cname = std::ffi::CString::new(name.clone().unwrap_or_default()).unwrap_or_default();
    let fail = |msg: &str| {
        log_to(
            &logger,
            &cname,
            fmi2Status::fmi2Error,
            Category::StatusError,
            &format!("{call}: {msg}"),
        );
        std::ptr::null_mut()
    };
    let Some(name) = name else {
        return fail("instanceName is NULL");
    };
    if let Some(why) = refusal {
        return fail(&why);
    }
    // SAFETY: a C string or NULL, per this function's contract.
    let Some(token) = (unsafe { str_arg(instantiationToken) }) else {
        return fail("instantiationToken is NULL");
    };
    // SAFETY: a C string or NULL, per this function's contract.
    let Some(resources) = (unsafe { str_arg(resourcePath) }) else {
        return fail("resourcePath is NULL (this FMU reads its model from resources/)");
    };
    let r = guarded(|| {
        crate::fmu::runtime::create(
            &name,
            logger,
            loggingOn != 0,
            &token,
            &resources,
            model_exchange,
        )
    });
    match r {
        Ok(Ok(inst)) => register_instance(inst),
        Ok(Err(msg)) => fail(&msg),
        Err(panic) => fail(&format!("internal error (panic: {panic})")),
    }
}

/// # Safety
/// The FMI 3.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    instanceName: fmi3String,
    instantiationToken: fmi3String,
    resourcePath: fmi3String,
    _visible: fmi3Boolean,
    loggingOn: fmi3Boolean,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
) -> fmi3Instance {
    // SAFETY: the strings are C strings or NULL, per the standard.
    unsafe {
        instantiate(
            "fmi3InstantiateModelExchange",
            instanceName,
            instantiationToken,
            resourcePath,
            loggingOn,
            instanceEnvironment,
            logMessage,
            true,
            None,
        )
    }
}

/// # Safety
/// The FMI 3.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    instanceName: fmi3String,
    instantiationToken: fmi3String,
    resourcePath: fmi3String,
    _visible: fmi3Boolean,
    loggingOn: fmi3Boolean,
    eventModeUsed: fmi3Boolean,
    _earlyReturnAllowed: fmi3Boolean,
    _requiredIntermediateVariables: *const fmi3ValueReference,
    nRequiredIntermediateVariables: usize,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
    _intermediateUpdate: fmi3UnusedCallback,
) -> fmi3Instance {
    // Early return is allowed but never taken: every step reaches its end.
    let refusal = if eventModeUsed != 0 {
        Some("eventModeUsed is true, but this FMU has no event mode in Co-Simulation (hasEventMode is false)".to_string())
    } else if nRequiredIntermediateVariables > 0 {
        Some(format!(
            "{nRequiredIntermediateVariables} intermediate variables were required, but this FMU provides no intermediate update (providesIntermediateUpdate is false)"
        ))
    } else {
        None
    };
    // SAFETY: the strings are C strings or NULL, per the standard.
    unsafe {
        instantiate(
            "fmi3InstantiateCoSimulation",
            instanceName,
            instantiationToken,
            resourcePath,
            loggingOn,
            instanceEnvironment,
            logMessage,
            false,
            refusal,
        )
    }
}

/// # Safety
/// The FMI 3.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
    instanceName: fmi3String,
    _instantiationToken: fmi3String,
    _resourcePath: fmi3String,
    _visible: fmi3Boolean,
    _loggingOn: fmi3Boolean,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
    _clockUpdate: fmi3UnusedCallback,
    _lockPreemption: fmi3UnusedCallback,
    _unlockPreemption: fmi3UnusedCallback,
) -> fmi3Instance {
    // SAFETY: the strings are C strings or NULL, per the standard.
    unsafe {
        instantiate(
            "fmi3InstantiateScheduledExecution",
            instanceName,
            std::ptr::null(),
            std::ptr::null(),
            0,
            instanceEnvironment,
            logMessage,
            false,
            Some(
                "this FMU offers Model Exchange and Co-Simulation, not Scheduled Execution".into(),
            ),
        )
    }
}

/// # Safety
/// The FMI 3.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3FreeInstance(instance: fmi3Instance) {
    free_instance(instance)
}

/// # Safety
/// The FMI 3.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    instance: fmi3Instance,
    toleranceDefined: fmi3Boolean,
    tolerance: fmi3Float64,
    startTime: fmi3Float64,
    stopTimeDefined: fmi3Boolean,
    stopTime: fmi3Float64,
) -> fmi3Status {
    with_instance(instance, "fmi3EnterInitializationMode", |inst, _| {
        inst.setup_experiment(
            (toleranceDefined != 0).then_some(tolerance),
            startTime,
            (stopTimeDefined != 0).then_some(stopTime),
        )?;
        ok(inst.enter_initialization_mode())
    })
    .into()
}

/// The functions that take only the instance and call one method of it.
macro_rules! instance_calls {
    ($( $name:ident => $method:ident; )*) => { $(
        /// # Safety
        /// The FMI 3.0 contract of this function: pointers valid as the standard describes.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(instance: fmi3Instance) -> fmi3Status {
            with_instance(instance, stringify!($name), |inst, _| ok(inst.$method())).into()
        }
    )* };
}

instance_calls! {
    fmi3ExitInitializationMode => exit_initialization_mode;
    fmi3EnterEventMode => enter_event_mode;
    fmi3Terminate => terminate;
    fmi3Reset => reset;
    fmi3EnterContinuousTimeMode => enter_continuous_time_mode;
}

/// # Safety
/// The FMI 3.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetFloat64(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *mut fmi3Float64,
    nValues: usize,
) -> fmi3Status {
    let call = "fmi3GetFloat64";
    with_instance(instance, call, |inst, frame| {
        // SAFETY: `valueReferences` has `nValueReferences` elements, per the standard.
        let vrs = unsafe {
            slice(
                frame,
                inst,
                call,
                "valueReferences",
                valueReferences,
                nValueReferences,
            )
        }?;
        // SAFETY: `values` has `nValues` elements, per the standard.
        let out = unsafe { slice_mut(frame, inst, call, "values", values, nValues) }?;
        ok(inst.get_float64(vrs, out))
    })
    .into()
}

/// # Safety
/// The FMI 3.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetFloat64(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *const fmi3Float64,
    nValues: usize,
) -> fmi3Status {
    let call = "fmi3SetFloat64";
    with_instance(instance, call, |inst, frame| {
        // SAFETY: `valueReferences` has `nValueReferences` elements, per the standard.
        let vrs = unsafe {
            slice(
                frame,
                inst,
                call,
                "valueReferences",
                valueReferences,
                nValueReferences,
            )
        }?;
        // SAFETY: `values` has `nValues` elements, per the standard.
        let vals = unsafe { slice(frame, inst, call, "values", values, nValues) }?;
        ok(inst.set_float64(vrs, vals))
    })
    .into()
}

/// # Safety
/// The FMI 3.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetInt32(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *mut fmi3Int32,
    nValues: usize,
) -> fmi3Status {
    let call = "fmi3GetInt32";
    with_instance(instance, call, |inst, frame| {
        // SAFETY: `valueReferences` has `nValueReferences` elements, per the standard.
        let vrs = unsafe {
            slice(
                frame,
                inst,
                call,
                "valueReferences",
                valueReferences,
                nValueReferences,
            )
        }?;
        // SAFETY: `values` has `nValues` elements, per the standard.
        let out = unsafe { slice_mut(frame, inst, call, "values", values, nValues) }?;
        ok(inst.get_int32(vrs, out))
    })
    .into()
}

/// # Safety
/// The FMI 3.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetInt32(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *const fmi3Int32,
    nValues: usize,
) -> fmi3Status {
    let call = "fmi3SetInt32";
    with_instance(instance, call, |inst, frame| {
        // SAFETY: `valueReferences` has `nValueReferences` elements, per the standard.
        let vrs = unsafe {
            slice(
                frame,
                inst,
                call,
                "valueReferences",
                valueReferences,
                nValueReferences,
            )
        }?;
        // SAFETY: `values` has `nValues` elements, per the standard.
        let vals = unsafe { slice(frame, inst, call, "values", values, nValues) }?;
        ok(inst.set_int32(vrs, vals))
    })
    .into()
}

/// # Safety
/// The FMI 3.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetBoolean(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *mut fmi3Boolean,
    nValues: usize,
) -> fmi3Status {
    let call = "fmi3GetBoolean";
    with_instance(instance, call, |inst, frame| {
        // SAFETY: `valueReferences` has `nValueReferences` elements, per the standard.
        let vrs = unsafe {
            slice(
                frame,
                inst,
                call,
                "valueReferences",
                valueReferences,
                nValueReferences,
            )
        }?;
        // SAFETY: `values` has `nValues` one-byte elements, per the standard.
        let out = unsafe { slice_mut(frame, inst, call, "values", values, nValues) }?;
        ok(inst.get_boolean3(vrs, out))
    })
    .into()
}

/// # Safety
/// The FMI 3.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetBoolean(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *const fmi3Boolean,
    nValues: usize,
) -> fmi3Status {
    let call = "fmi3SetBoolean";
    with_instance(instance, call, |inst, frame| {
        // SAFETY: `valueReferences` has `nValueReferences` elements, per the standard.
        let vrs = unsafe {
            slice(
                frame,
                inst,
                call,
                "valueReferences",
                valueReferences,
                nValueReferences,
            )
        }?;
        // SAFETY: `values` has `nValues` one-byte elements, per the standard.
        let vals = unsafe { slice(frame, inst, call, "values", values, nValues) }?;
        ok(inst.set_boolean3(vrs, vals))
    })
    .into()
}

/// The common frame of the get and set functions of a type this FMU has no variables
/// of: the value references are read (to name the first in the refusal), the values
/// are never touched.
///
/// # Safety
/// `vrs` points to `n` value references when non-null.
unsafe fn absent_type(
    instance: fmi3Instance,
    call: &str,
    vrs: *const u32,
    n: usize,
    get: bool,
) -> fmi3Status {
    with_instance(instance, call, |inst, frame| {
        // SAFETY: per this function's contract.
        let vrs = unsafe { slice(frame, inst, call, "valueReferences", vrs, n) }?;
        ok(inst.no_such_type3(call, vrs, get))
    })
    .into()
}

/// The getters and setters of the types this FMU declares no variables of (the
/// element types only matter for the signature the importer calls).
macro_rules! absent_types {
    ($( $get:ident, $set:ident: $t:ty; )*) => { $(
        /// # Safety
        /// The FMI 3.0 contract of this function: pointers valid as the standard describes.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $get(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            _values: *mut $t,
            _nValues: usize,
        ) -> fmi3Status {
            // SAFETY: `valueReferences` has `nValueReferences` elements, per the standard.
            unsafe { absent_type(instance, stringify!($get), valueReferences, nValueReferences, true) }
        }

        /// # Safety
        /// The FMI 3.0 contract of this function: pointers valid as the standard describes.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $set(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            _values: *const $t,
            _nValues: usize,
        ) -> fmi3Status {
            // SAFETY: `valueReferences` has `nValueReferences` elements, per the standard.
            unsafe { absent_type(instance, stringify!($set), valueReferences, nValueReferences, false) }
        }
    )* };
}

absent_types! {
    fmi3GetFloat32, fmi3SetFloat32: fmi3Float32;
    fmi3GetInt8, fmi3SetInt8: fmi3Int8;
    fmi3GetUInt8, fmi3SetUInt8: fmi3UInt8;
    fmi3GetInt16, fmi3SetInt16: fmi3Int16;
    fmi3GetUInt16, fmi3SetUInt16: fmi3UInt16;
    fmi3GetUInt32, fmi3SetUInt32: fmi3UInt32;
    fmi3GetInt64, fmi3SetInt64: fmi3Int64;
    fmi3GetUInt64, fmi3SetUInt64: fmi3UInt64;
    fmi3GetString, fmi3SetString: fmi3String;
}

/// # Safety
/// The FMI 3.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetBinary(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    _valueSizes: *mut usize,
    _values: *mut fmi3Binary,
    _nValues: usize,
) -> fmi3Status {
    // SAFETY: `valueReferences` has `nValueReferences` elements, per the standard.
    unsafe {
        absent_type(
            instance,
            "fmi3GetBinary",
            valueReferences,
            nValueReferences,
            true,
        )
    }
}

/// # Safety
/// The FMI 3.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetBinary(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    _valueSizes: *const usize,
    _values: *const fmi3Binary,
    _nValues: usize,
) -> fmi3Status {
    // SAFETY: `valueReferences` has `nValueReferences` elements, per the standard.
    unsafe {
        absent_type(
            instance,
            "fmi3SetBinary",
            valueReferences,
            nValueReferences,
            false,
        )
    }
}

/// The functions of what this FMU does not declare, with the reason each refuses.
macro_rules! unsupported_calls {
    ($( $name:ident ( $($arg:ident : $t:ty),* ) => $why:literal; )*) => { $(
        /// # Safety
        /// The FMI 3.0 contract of this function: pointers valid as the standard describes.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(instance: fmi3Instance, $($arg: $t),*) -> fmi3Status {
            unsupported(instance, stringify!($name), $why).into()
        }
    )* };
}

unsupported_calls! {
    fmi3GetClock(_vrs: *const fmi3ValueReference, _n: usize, _values: *mut fmi3Clock)
        => "this FMU has no clocks";
    fmi3SetClock(_vrs: *const fmi3ValueReference, _n: usize, _values: *const fmi3Clock)
        => "this FMU has no clocks";
    fmi3GetNumberOfVariableDependencies(_vr: fmi3ValueReference, _n: *mut usize)
        => "providesPerElementDependencies is false: the dependencies are those of modelDescription.xml";
    fmi3GetVariableDependencies(_dependent: fmi3ValueReference, _ed: *mut usize, _independents: *mut fmi3ValueReference, _ei: *mut usize, _kinds: *mut fmi3DependencyKind, _n: usize)
        => "providesPerElementDependencies is false: the dependencies are those of modelDescription.xml";
    fmi3GetDirectionalDerivative(_unknowns: *const fmi3ValueReference, _nu: usize, _knowns: *const fmi3ValueReference, _nk: usize, _seed: *const fmi3Float64, _ns: usize, _sensitivity: *mut fmi3Float64, _nsens: usize)
        => "providesDirectionalDerivatives is false";
    fmi3GetAdjointDerivative(_unknowns: *const fmi3ValueReference, _nu: usize, _knowns: *const fmi3ValueReference, _nk: usize, _seed: *const fmi3Float64, _ns: usize, _sensitivity: *mut fmi3Float64, _nsens: usize)
        => "providesAdjointDerivatives is false";
    fmi3EnterConfigurationMode() => "this FMU has no structural parameters";
    fmi3ExitConfigurationMode() => "this FMU has no structural parameters";
    fmi3GetIntervalDecimal(_vrs: *const fmi3ValueReference, _n: usize, _intervals: *mut fmi3Float64, _qualifiers: *mut fmi3IntervalQualifier)
        => "this FMU has no clocks";
    fmi3GetIntervalFraction(_vrs: *const fmi3ValueReference, _n: usize, _counters: *mut fmi3UInt64, _resolutions: *mut fmi3UInt64, _qualifiers: *mut fmi3IntervalQualifier)
        => "this FMU has no clocks";
    fmi3GetShiftDecimal(_vrs: *const fmi3ValueReference, _n: usize, _shifts: *mut fmi3Float64)
        => "this FMU has no clocks";
    fmi3GetShiftFraction(_vrs: *const fmi3ValueReference, _n: usize, _counters: *mut fmi3UInt64, _resolutions: *mut fmi3UInt64)
        => "this FMU has no clocks";
    fmi3SetIntervalDecimal(_vrs: *const fmi3ValueReference, _n: usize, _intervals: *const fmi3Float64)
        => "this FMU has no clocks";
    fmi3SetIntervalFraction(_vrs: *const fmi3ValueReference, _n: usize, _counters: *const fmi3UInt64, _resolutions: *const fmi3UInt64)
        => "this FMU has no clocks";
    fmi3SetShiftDecimal(_vrs: *const fmi3ValueReference, _n: usize, _shifts: *const fmi3Float64)
        => "this FMU has no clocks";
    fmi3SetShiftFraction(_vrs: *const fmi3ValueReference, _n: usize, _counters: *const fmi3UInt64, _resolutions: *const fmi3UInt64)
        => "this FMU has no clocks";
    fmi3EvaluateDiscreteStates() => "providesEvaluateDiscreteStates is false";
    fmi3EnterStepMode()
        => "this FMU has no event mode in Co-Simulation (hasEventMode is false): after fmi3ExitInitializationMode it is in Step Mode";
    fmi3GetOutputDerivatives(_vrs: *const fmi3ValueReference, _n: usize, _orders: *const fmi3Int32, _values: *mut fmi3Float64, _nv: usize)
        => "maxOutputDerivativeOrder is 0";
    fmi3ActivateModelPartition(_clock: fmi3ValueReference, _time: fmi3Float64)
        => "this FMU offers Model Exchange and Co-Simulation, not Scheduled Execution";
}

// ---------------------------------------------------------------------------------
// FMU states.

/// # Safety
/// The FMI 3.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetFMUState(
    instance: fmi3Instance,
    FMUState: *mut fmi3FMUState,
) -> fmi3Status {
    // SAFETY: `FMUState` is a valid in-out pointer, per the standard.
    unsafe { get_state(instance, "fmi3GetFMUState", FMUState) }.into()
}

/// # Safety
/// The FMI 3.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetFMUState(
    instance: fmi3Instance,
    FMUState: fmi3FMUState,
) -> fmi3Status {
    set_state(instance, "fmi3SetFMUState", FMUState).into()
}

/// # Safety
/// The FMI 3.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3FreeFMUState(
    instance: fmi3Instance,
    FMUState: *mut fmi3FMUState,
) -> fmi3Status {
    // SAFETY: `FMUState` is a valid in-out pointer, per the standard.
    unsafe { free_state(instance, "fmi3FreeFMUState", FMUState) }.into()
}

/// # Safety
/// The FMI 3.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
    instance: fmi3Instance,
    FMUState: fmi3FMUState,
    size: *mut usize,
) -> fmi3Status {
    // SAFETY: `size` is a valid out-pointer, per the standard.
    unsafe { serialized_size(instance, "fmi3SerializedFMUStateSize", FMUState, size) }.into()
}

/// # Safety
/// The FMI 3.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SerializeFMUState(
    instance: fmi3Instance,
    FMUState: fmi3FMUState,
    serializedState: *mut fmi3Byte,
    size: usize,
) -> fmi3Status {
    // SAFETY: the buffer has `size` writable bytes, per the standard.
    unsafe {
        serialize(
            instance,
            "fmi3SerializeFMUState",
            FMUState,
            serializedState,
            size,
        )
    }
    .into()
}

/// # Safety
/// The FMI 3.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3DeserializeFMUState(
    instance: fmi3Instance,
    serializedState: *const fmi3Byte,
    size: usize,
    FMUState: *mut fmi3FMUState,
) -> fmi3Status {
    // SAFETY: the buffer has `size` readable bytes and `FMUState` is a valid in-out
    // pointer, per the standard.
    unsafe {
        deserialize(
            instance,
            "fmi3DeserializeFMUState",
            serializedState,
            size,
            FMUState,
        )
    }
    .into()
}

// ---------------------------------------------------------------------------------
// Co-Simulation.

/// # Safety
/// The FMI 3.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn fmi3DoStep(
    instance: fmi3Instance,
    currentCommunicationPoint: fmi3Float64,
    communicationStepSize: fmi3Float64,
    _noSetFMUStatePriorToCurrentPoint: fmi3Boolean,
    eventHandlingNeeded: *mut fmi3Boolean,
    terminateSimulation: *mut fmi3Boolean,
    earlyReturn: *mut fmi3Boolean,
    lastSuccessfulTime: *mut fmi3Float64,
) -> fmi3Status {
    let call = "fmi3DoStep";
    with_instance(instance, call, |inst, _| {
        let outs = [eventHandlingNeeded, terminateSimulation, earlyReturn];
        if outs.iter().any(|p| p.is_null()) || lastSuccessfulTime.is_null() {
            return Err(inst.fail(
                "fmi3DoStep: eventHandlingNeeded, terminateSimulation, earlyReturn or lastSuccessfulTime is NULL",
            ));
        }
        let status = inst.do_step(currentCommunicationPoint, communicationStepSize)?;
        // SAFETY: the four out-pointers are valid, per the standard, and were checked
        // non-null above. No event handling, no early return; a failed step ends the
        // simulation.
        unsafe {
            *eventHandlingNeeded = fmi3False;
            *terminateSimulation = boolean(inst.terminated());
            *earlyReturn = fmi3False;
            *lastSuccessfulTime = inst.last_successful_time();
        }
        Ok(status)
    })
    .into()
}

// ---------------------------------------------------------------------------------
// Model Exchange.

/// # Safety
/// The FMI 3.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
    instance: fmi3Instance,
    discreteStatesNeedUpdate: *mut fmi3Boolean,
    terminateSimulation: *mut fmi3Boolean,
    nominalsOfContinuousStatesChanged: *mut fmi3Boolean,
    valuesOfContinuousStatesChanged: *mut fmi3Boolean,
    nextEventTimeDefined: *mut fmi3Boolean,
    nextEventTime: *mut fmi3Float64,
) -> fmi3Status {
    let call = "fmi3UpdateDiscreteStates";
    with_instance(instance, call, |inst, _| {
        let mut info = spindle_fmi::types::fmi2EventInfo::default();
        inst.new_discrete_states(&mut info)?;
        let flags = [
            (
                "discreteStatesNeedUpdate",
                discreteStatesNeedUpdate,
                info.newDiscreteStatesNeeded,
            ),
            (
                "terminateSimulation",
                terminateSimulation,
                info.terminateSimulation,
            ),
            (
                "nominalsOfContinuousStatesChanged",
                nominalsOfContinuousStatesChanged,
                info.nominalsOfContinuousStatesChanged,
            ),
            (
                "valuesOfContinuousStatesChanged",
                valuesOfContinuousStatesChanged,
                info.valuesOfContinuousStatesChanged,
            ),
            (
                "nextEventTimeDefined",
                nextEventTimeDefined,
                info.nextEventTimeDefined,
            ),
        ];
        for (what, p, v) in flags {
            // SAFETY: a valid out-pointer, per the standard (`put` refuses NULL).
            unsafe { put(inst, call, what, p, boolean(v != 0)) }?;
        }
        // SAFETY: as above.
        unsafe {
            put(
                inst,
                call,
                "nextEventTime",
                nextEventTime,
                info.nextEventTime,
            )
        }?;
        Ok(fmi2Status::fmi2OK)
    })
    .into()
}

/// # Safety
/// The FMI 3.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3CompletedIntegratorStep(
    instance: fmi3Instance,
    _noSetFMUStatePriorToCurrentPoint: fmi3Boolean,
    enterEventMode: *mut fmi3Boolean,
    terminateSimulation: *mut fmi3Boolean,
) -> fmi3Status {
    // SAFETY: both are valid out-pointers, per the standard.
    unsafe {
        completed_integrator_step(
            instance,
            "fmi3CompletedIntegratorStep",
            enterEventMode,
            terminateSimulation,
            boolean,
        )
    }
    .into()
}

/// # Safety
/// The FMI 3.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetTime(instance: fmi3Instance, time: fmi3Float64) -> fmi3Status {
    with_instance(instance, "fmi3SetTime", |inst, _| ok(inst.set_time(time))).into()
}

/// # Safety
/// The FMI 3.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetContinuousStates(
    instance: fmi3Instance,
    continuousStates: *const fmi3Float64,
    nContinuousStates: usize,
) -> fmi3Status {
    // SAFETY: `continuousStates` has `nContinuousStates` elements, per the standard.
    unsafe {
        set_continuous_states(
            instance,
            "fmi3SetContinuousStates",
            continuousStates,
            nContinuousStates,
        )
    }
    .into()
}

/// The Model Exchange functions that fill an array of reals.
macro_rules! real_vectors {
    ($( $name:ident => $method:ident; )*) => { $(
        /// # Safety
        /// The FMI 3.0 contract of this function: pointers valid as the standard describes.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(instance: fmi3Instance, values: *mut fmi3Float64, n: usize) -> fmi3Status {
            // SAFETY: `values` has `n` elements, per the standard.
            unsafe { fill_reals(instance, stringify!($name), values, n, Instance::$method) }.into()
        }
    )* };
}

real_vectors! {
    fmi3GetContinuousStateDerivatives => get_derivatives;
    fmi3GetEventIndicators => get_event_indicators;
    fmi3GetContinuousStates => get_continuous_states;
    fmi3GetNominalsOfContinuousStates => get_nominals;
}

/// The Model Exchange functions that report a count.
macro_rules! counts {
    ($( $name:ident => $method:ident; )*) => { $(
        /// # Safety
        /// The FMI 3.0 contract of this function: pointers valid as the standard describes.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(instance: fmi3Instance, n: *mut usize) -> fmi3Status {
            let call = stringify!($name);
            with_instance(instance, call, |inst, _| {
                let count = inst.$method();
                // SAFETY: a valid out-pointer, per the standard (`put` refuses NULL).
                unsafe { put(inst, call, "the count", n, count) }?;
                Ok(fmi2Status::fmi2OK)
            })
            .into()
        }
    )* };
}

counts! {
    fmi3GetNumberOfEventIndicators => event_indicator_count;
    fmi3GetNumberOfContinuousStates => continuous_state_count;
}
