//! The FMI 2.0 functions: the 34 of Co-Simulation and the 10 that only Model Exchange
//! has. Each converts its arguments and hands the work to the shared implementation
//! in the parent module or to the [`Instance`]; see there for the frame every call
//! runs in.

#![allow(non_snake_case)]

use std::os::raw::c_char;

use spindle_fmi::types::*;

use super::*;
use crate::fmu::instance::{log_to, Category, Logger};

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    loggingOn: fmi2Boolean,
    nCategories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    // SAFETY: `categories` has `nCategories` C strings, per the standard.
    unsafe {
        set_debug_logging(
            c,
            "fmi2SetDebugLogging",
            loggingOn != 0,
            nCategories,
            categories,
        )
    }
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Instantiate(
    instanceName: fmi2String,
    fmuType: fmi2Type,
    fmuGUID: fmi2String,
    fmuResourceLocation: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    loggingOn: fmi2Boolean,
) -> fmi2Component {
    if functions.is_null() {
        return std::ptr::null_mut();
    }
    // SAFETY: non-null pointer to the importer's callback struct; copied, not kept.
    let callbacks = unsafe { *functions };
    // SAFETY: the string arguments are C strings or NULL, per this function's contract.
    let name = unsafe { str_arg(instanceName) }.unwrap_or_default();
    let cname = std::ffi::CString::new(name.clone()).unwrap_or_default();
    let fail = |msg: &str| {
        log_to(
            &Logger::Fmi2(callbacks),
            &cname,
            fmi2Status::fmi2Error,
            Category::StatusError,
            msg,
        );
        std::ptr::null_mut()
    };
    if instanceName.is_null() {
        return fail("fmi2Instantiate: instanceName is NULL");
    }
    let model_exchange = match fmuType {
        t if t == fmi2ModelExchange => true,
        t if t == fmi2CoSimulation => false,
        other => {
            return fail(&format!(
                "fmi2Instantiate: fmuType {other} is neither fmi2ModelExchange (0) nor fmi2CoSimulation (1)"
            ))
        }
    };
    // SAFETY: a C string or NULL, per this function's contract.
    let Some(guid) = (unsafe { str_arg(fmuGUID) }) else {
        return fail("fmi2Instantiate: fmuGUID is NULL");
    };
    // SAFETY: a C string or NULL, per this function's contract.
    let Some(location) = (unsafe { str_arg(fmuResourceLocation) }) else {
        return fail("fmi2Instantiate: fmuResourceLocation is NULL");
    };
    let r = guarded(|| {
        crate::fmu::runtime::create(
            &name,
            Logger::Fmi2(callbacks),
            loggingOn != 0,
            &guid,
            &location,
            model_exchange,
        )
    });
    match r {
        Ok(Ok(inst)) => register_instance(inst),
        Ok(Err(msg)) => fail(&format!("fmi2Instantiate: {msg}")),
        Err(panic) => fail(&format!("fmi2Instantiate: internal error (panic: {panic})")),
    }
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    free_instance(c)
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: fmi2Component,
    toleranceDefined: fmi2Boolean,
    tolerance: fmi2Real,
    startTime: fmi2Real,
    stopTimeDefined: fmi2Boolean,
    stopTime: fmi2Real,
) -> fmi2Status {
    with_instance(c, "fmi2SetupExperiment", |inst, _| {
        ok(inst.setup_experiment(
            (toleranceDefined != 0).then_some(tolerance),
            startTime,
            (stopTimeDefined != 0).then_some(stopTime),
        ))
    })
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
    with_instance(c, "fmi2EnterInitializationMode", |inst, _| {
        ok(inst.enter_initialization_mode())
    })
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
    with_instance(c, "fmi2ExitInitializationMode", |inst, _| {
        ok(inst.exit_initialization_mode())
    })
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    with_instance(c, "fmi2Terminate", |inst, _| ok(inst.terminate()))
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    with_instance(c, "fmi2Reset", |inst, _| ok(inst.reset()))
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    with_instance(c, "fmi2GetReal", |inst, frame| {
        // SAFETY: `vr` has `nvr` elements, per the standard.
        let vrs = unsafe { slice(frame, inst, "fmi2GetReal", "vr", vr, nvr) }?;
        // SAFETY: `value` has `nvr` elements, per the standard.
        let out = unsafe { slice_mut(frame, inst, "fmi2GetReal", "value", value, nvr) }?;
        ok(inst.get_real(vrs, out))
    })
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    with_instance(c, "fmi2GetInteger", |inst, frame| {
        // SAFETY: `vr` has `nvr` elements, per the standard.
        let vrs = unsafe { slice(frame, inst, "fmi2GetInteger", "vr", vr, nvr) }?;
        // SAFETY: `value` has `nvr` elements, per the standard.
        let out = unsafe { slice_mut(frame, inst, "fmi2GetInteger", "value", value, nvr) }?;
        ok(inst.get_integer("fmi2GetInteger", vrs, out))
    })
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    with_instance(c, "fmi2GetBoolean", |inst, frame| {
        // SAFETY: `vr` has `nvr` elements, per the standard.
        let vrs = unsafe { slice(frame, inst, "fmi2GetBoolean", "vr", vr, nvr) }?;
        // SAFETY: `value` has `nvr` elements, per the standard.
        let out = unsafe { slice_mut(frame, inst, "fmi2GetBoolean", "value", value, nvr) }?;
        ok(inst.get_boolean(vrs, out))
    })
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    with_instance(c, "fmi2GetString", |inst, frame| {
        // SAFETY: `vr` has `nvr` elements, per the standard.
        let vrs = unsafe { slice(frame, inst, "fmi2GetString", "vr", vr, nvr) }?;
        // SAFETY: `value` has `nvr` elements, per the standard.
        let _ = unsafe { slice_mut(frame, inst, "fmi2GetString", "value", value, nvr) }?;
        ok(inst.no_such_type("fmi2GetString", vrs, true))
    })
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    with_instance(c, "fmi2SetReal", |inst, frame| {
        // SAFETY: `vr` has `nvr` elements, per the standard.
        let vrs = unsafe { slice(frame, inst, "fmi2SetReal", "vr", vr, nvr) }?;
        // SAFETY: `value` has `nvr` elements, per the standard.
        let vals = unsafe { slice(frame, inst, "fmi2SetReal", "value", value, nvr) }?;
        ok(inst.set_real(vrs, vals))
    })
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    with_instance(c, "fmi2SetInteger", |inst, frame| {
        // SAFETY: `vr` has `nvr` elements, per the standard.
        let vrs = unsafe { slice(frame, inst, "fmi2SetInteger", "vr", vr, nvr) }?;
        // SAFETY: `value` has `nvr` elements, per the standard.
        let vals = unsafe { slice(frame, inst, "fmi2SetInteger", "value", value, nvr) }?;
        ok(inst.set_integer("fmi2SetInteger", vrs, vals))
    })
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    with_instance(c, "fmi2SetBoolean", |inst, frame| {
        // SAFETY: `vr` has `nvr` elements, per the standard.
        let vrs = unsafe { slice(frame, inst, "fmi2SetBoolean", "vr", vr, nvr) }?;
        // SAFETY: `value` has `nvr` elements, per the standard.
        let vals = unsafe { slice(frame, inst, "fmi2SetBoolean", "value", value, nvr) }?;
        ok(inst.set_boolean(vrs, vals))
    })
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    with_instance(c, "fmi2SetString", |inst, frame| {
        // SAFETY: `vr` has `nvr` elements, per the standard.
        let vrs = unsafe { slice(frame, inst, "fmi2SetString", "vr", vr, nvr) }?;
        // SAFETY: `value` has `nvr` elements, per the standard.
        let _ = unsafe { slice(frame, inst, "fmi2SetString", "value", value, nvr) }?;
        ok(inst.no_such_type("fmi2SetString", vrs, false))
    })
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetFMUstate(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    // SAFETY: `state` is a valid in-out pointer, per the standard.
    unsafe { get_state(c, "fmi2GetFMUstate", state) }
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    set_state(c, "fmi2SetFMUstate", state)
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeFMUstate(
    c: fmi2Component,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: `state` is a valid in-out pointer, per the standard.
    unsafe { free_state(c, "fmi2FreeFMUstate", state) }
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    // SAFETY: `size` is a valid out-pointer, per the standard.
    unsafe { serialized_size(c, "fmi2SerializedFMUstateSize", state, size) }
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    state: fmi2FMUstate,
    serializedState: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    // SAFETY: the buffer has `size` writable bytes, per the standard.
    unsafe {
        serialize(
            c,
            "fmi2SerializeFMUstate",
            state,
            serializedState.cast(),
            size,
        )
    }
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    serializedState: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: the buffer has `size` readable bytes and `state` is a valid in-out
    // pointer, per the standard.
    unsafe {
        deserialize(
            c,
            "fmi2DeSerializeFMUstate",
            serializedState.cast(),
            size,
            state,
        )
    }
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: fmi2Component,
    _vUnknown_ref: *const fmi2ValueReference,
    _nUnknown: usize,
    _vKnown_ref: *const fmi2ValueReference,
    _nKnown: usize,
    _dvKnown: *const fmi2Real,
    _dvUnknown: *mut fmi2Real,
) -> fmi2Status {
    unsupported(
        c,
        "fmi2GetDirectionalDerivative",
        "providesDirectionalDerivative is false",
    )
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *const fmi2Real,
) -> fmi2Status {
    unsupported(
        c,
        "fmi2SetRealInputDerivatives",
        "canInterpolateInputs is false (inputs are held constant over a step)",
    )
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2Status {
    unsupported(
        c,
        "fmi2GetRealOutputDerivatives",
        "maxOutputDerivativeOrder is 0",
    )
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DoStep(
    c: fmi2Component,
    currentCommunicationPoint: fmi2Real,
    communicationStepSize: fmi2Real,
    _noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
) -> fmi2Status {
    with_instance(c, "fmi2DoStep", |inst, _| {
        inst.do_step(currentCommunicationPoint, communicationStepSize)
    })
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
    unsupported(
        c,
        "fmi2CancelStep",
        "steps are synchronous (canRunAsynchronuously is false), there is never a step to cancel",
    )
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    let _ = value;
    with_instance(c, "fmi2GetStatus", |inst, _| {
        Err(inst.fail(&format!(
            "fmi2GetStatus({s}) is not supported: fmi2DoStep never returns fmi2Pending (steps are synchronous)"
        )))
    })
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    with_instance(c, "fmi2GetRealStatus", |inst, _| {
        if value.is_null() {
            return Err(inst.fail("fmi2GetRealStatus: value is NULL"));
        }
        let v = inst.get_real_status(s)?;
        // SAFETY: valid out-pointer.
        unsafe { *value = v };
        Ok(fmi2Status::fmi2OK)
    })
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Integer,
) -> fmi2Status {
    let _ = value;
    with_instance(c, "fmi2GetIntegerStatus", |inst, _| {
        Err(inst.fail(&format!(
            "fmi2GetIntegerStatus({s}) is not supported: FMI 2.0 defines no Integer status"
        )))
    })
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    with_instance(c, "fmi2GetBooleanStatus", |inst, _| {
        if value.is_null() {
            return Err(inst.fail("fmi2GetBooleanStatus: value is NULL"));
        }
        let v = inst.get_boolean_status(s)?;
        // SAFETY: valid out-pointer.
        unsafe { *value = fmi2Boolean::from(v) };
        Ok(fmi2Status::fmi2OK)
    })
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2String,
) -> fmi2Status {
    with_instance(c, "fmi2GetStringStatus", |inst, _| {
        if value.is_null() {
            return Err(inst.fail("fmi2GetStringStatus: value is NULL"));
        }
        if s == fmi2PendingStatus {
            return Err(inst.fail("fmi2GetStringStatus(fmi2PendingStatus) is not supported: steps are synchronous, nothing is ever pending"));
        }
        let _ = inst.hold_string("");
        Err(inst.fail(&format!(
            "fmi2GetStringStatus: status kind {s} has no String value"
        )))
    })
}

// ---------------------------------------------------------------------------------
// Model Exchange.

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterEventMode(c: fmi2Component) -> fmi2Status {
    with_instance(c, "fmi2EnterEventMode", |inst, _| {
        ok(inst.enter_event_mode())
    })
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2NewDiscreteStates(
    c: fmi2Component,
    eventInfo: *mut fmi2EventInfo,
) -> fmi2Status {
    with_instance(c, "fmi2NewDiscreteStates", |inst, _| {
        if eventInfo.is_null() {
            return Err(inst.fail("fmi2NewDiscreteStates: fmi2EventInfo is NULL"));
        }
        let mut info = fmi2EventInfo::default();
        inst.new_discrete_states(&mut info)?;
        // SAFETY: a valid out-pointer, per the standard.
        unsafe { *eventInfo = info };
        Ok(fmi2Status::fmi2OK)
    })
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(c: fmi2Component) -> fmi2Status {
    with_instance(c, "fmi2EnterContinuousTimeMode", |inst, _| {
        ok(inst.enter_continuous_time_mode())
    })
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
    c: fmi2Component,
    _noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
    enterEventMode: *mut fmi2Boolean,
    terminateSimulation: *mut fmi2Boolean,
) -> fmi2Status {
    // SAFETY: both are valid out-pointers, per the standard.
    unsafe {
        completed_integrator_step(
            c,
            "fmi2CompletedIntegratorStep",
            enterEventMode,
            terminateSimulation,
            fmi2Boolean::from,
        )
    }
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetTime(c: fmi2Component, time: fmi2Real) -> fmi2Status {
    with_instance(c, "fmi2SetTime", |inst, _| ok(inst.set_time(time)))
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetContinuousStates(
    c: fmi2Component,
    x: *const fmi2Real,
    nx: usize,
) -> fmi2Status {
    // SAFETY: `x` has `nx` elements, per the standard.
    unsafe { set_continuous_states(c, "fmi2SetContinuousStates", x, nx) }
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetDerivatives(
    c: fmi2Component,
    derivatives: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    // SAFETY: `derivatives` has `nx` elements per the standard.
    unsafe {
        fill_reals(
            c,
            "fmi2GetDerivatives",
            derivatives,
            nx,
            Instance::get_derivatives,
        )
    }
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetEventIndicators(
    c: fmi2Component,
    eventIndicators: *mut fmi2Real,
    ni: usize,
) -> fmi2Status {
    // SAFETY: `eventIndicators` has `ni` elements per the standard.
    unsafe {
        fill_reals(
            c,
            "fmi2GetEventIndicators",
            eventIndicators,
            ni,
            Instance::get_event_indicators,
        )
    }
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetContinuousStates(
    c: fmi2Component,
    x: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    // SAFETY: `x` has `nx` elements per the standard.
    unsafe {
        fill_reals(
            c,
            "fmi2GetContinuousStates",
            x,
            nx,
            Instance::get_continuous_states,
        )
    }
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(
    c: fmi2Component,
    x_nominal: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    // SAFETY: `x_nominal` has `nx` elements per the standard.
    unsafe {
        fill_reals(
            c,
            "fmi2GetNominalsOfContinuousStates",
            x_nominal,
            nx,
            Instance::get_nominals,
        )
    }
}

// Each export has exactly the C signature that `spindle-fmi` defines for it (and that
// its importer calls through): a mismatch is a compile error here, not a crash in an
// importer.
const _: Fmi2GetTypesPlatformFn = fmi2GetTypesPlatform;
const _: Fmi2GetVersionFn = fmi2GetVersion;
const _: Fmi2SetDebugLoggingFn = fmi2SetDebugLogging;
const _: Fmi2InstantiateFn = fmi2Instantiate;
const _: Fmi2FreeInstanceFn = fmi2FreeInstance;
const _: Fmi2SetupExperimentFn = fmi2SetupExperiment;
const _: Fmi2EnterInitializationModeFn = fmi2EnterInitializationMode;
const _: Fmi2ExitInitializationModeFn = fmi2ExitInitializationMode;
const _: Fmi2TerminateFn = fmi2Terminate;
const _: Fmi2ResetFn = fmi2Reset;
const _: Fmi2GetRealFn = fmi2GetReal;
const _: Fmi2GetIntegerFn = fmi2GetInteger;
const _: Fmi2GetBooleanFn = fmi2GetBoolean;
const _: Fmi2GetStringFn = fmi2GetString;
const _: Fmi2SetRealFn = fmi2SetReal;
const _: Fmi2SetIntegerFn = fmi2SetInteger;
const _: Fmi2SetBooleanFn = fmi2SetBoolean;
const _: Fmi2SetStringFn = fmi2SetString;
const _: Fmi2GetFMUstateFn = fmi2GetFMUstate;
const _: Fmi2SetFMUstateFn = fmi2SetFMUstate;
const _: Fmi2FreeFMUstateFn = fmi2FreeFMUstate;
const _: Fmi2SerializedFMUstateSizeFn = fmi2SerializedFMUstateSize;
const _: Fmi2SerializeFMUstateFn = fmi2SerializeFMUstate;
const _: Fmi2DeSerializeFMUstateFn = fmi2DeSerializeFMUstate;
const _: Fmi2GetDirectionalDerivativeFn = fmi2GetDirectionalDerivative;
const _: Fmi2SetRealInputDerivativesFn = fmi2SetRealInputDerivatives;
const _: Fmi2GetRealOutputDerivativesFn = fmi2GetRealOutputDerivatives;
const _: Fmi2DoStepFn = fmi2DoStep;
const _: Fmi2CancelStepFn = fmi2CancelStep;
const _: Fmi2GetStatusFn = fmi2GetStatus;
const _: Fmi2GetRealStatusFn = fmi2GetRealStatus;
const _: Fmi2GetIntegerStatusFn = fmi2GetIntegerStatus;
const _: Fmi2GetBooleanStatusFn = fmi2GetBooleanStatus;
const _: Fmi2GetStringStatusFn = fmi2GetStringStatus;
const _: Fmi2EnterEventModeFn = fmi2EnterEventMode;
const _: Fmi2NewDiscreteStatesFn = fmi2NewDiscreteStates;
const _: Fmi2EnterContinuousTimeModeFn = fmi2EnterContinuousTimeMode;
const _: Fmi2CompletedIntegratorStepFn = fmi2CompletedIntegratorStep;
const _: Fmi2SetTimeFn = fmi2SetTime;
const _: Fmi2SetContinuousStatesFn = fmi2SetContinuousStates;
const _: Fmi2GetRealVectorFn = fmi2GetDerivatives;
const _: Fmi2GetRealVectorFn = fmi2GetEventIndicators;
const _: Fmi2GetRealVectorFn = fmi2GetContinuousStates;
const _: Fmi2GetRealVectorFn = fmi2GetNominalsOfContinuousStates;
