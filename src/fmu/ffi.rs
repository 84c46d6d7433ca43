//! The exported FMI 2.0 functions: the 34 of Co-Simulation and the 10 that only Model
//! Exchange has. Each one checks its pointers, runs
//! inside `catch_unwind` (a panic becomes `fmi2Error` and puts the instance in the error
//! state, never unwinds into the importer), and reports every refusal through the
//! importer's logger. Nothing is ever written to stdout.
//!
//! The functions are `unsafe extern "C"`: their pointer arguments carry the FMI
//! standard's contract, which Rust cannot check, so safe Rust cannot call them (and the
//! module is private: they are reached only through the library's dynamic symbol table).
//! Each export is checked at compile time against the signature `spindle-fmi` defines
//! for it, the one the importer calls through. References made from the importer's
//! pointers borrow from the [`Call`] frame of one call and cannot outlive it.

#![allow(non_snake_case)]

use std::cell::{Cell, RefCell};
use std::ffi::CStr;
use std::marker::PhantomData;
use std::os::raw::c_char;
use std::panic::{self, AssertUnwindSafe};
use std::sync::Once;

use spindle_fmi::types::*;

use super::instance::{log_to, Category, Instance, SavedState, MAGIC};

thread_local! {
    static IN_FMI_CALL: Cell<u32> = const { Cell::new(0) };
    static LAST_PANIC: RefCell<String> = const { RefCell::new(String::new()) };
}

/// Installs (once) a panic hook that stays silent inside FMI calls and keeps the
/// message for the logger; outside FMI calls the previous hook runs as before.
fn install_panic_hook() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let previous = panic::take_hook();
        panic::set_hook(Box::new(move |info| {
            if IN_FMI_CALL.with(Cell::get) > 0 {
                let msg = if let Some(s) = info.payload().downcast_ref::<&str>() {
                    s.to_string()
                } else if let Some(s) = info.payload().downcast_ref::<String>() {
                    s.clone()
                } else {
                    "unknown panic".to_string()
                };
                let loc = info
                    .location()
                    .map(|l| format!(" at {}:{}", l.file(), l.line()))
                    .unwrap_or_default();
                LAST_PANIC.with(|p| *p.borrow_mut() = format!("{msg}{loc}"));
            } else {
                previous(info);
            }
        }));
    });
}

/// Runs `f` with panics caught; `Err` carries the panic message.
fn guarded<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    install_panic_hook();
    IN_FMI_CALL.with(|c| c.set(c.get() + 1));
    let r = panic::catch_unwind(AssertUnwindSafe(f));
    IN_FMI_CALL.with(|c| c.set(c.get() - 1));
    r.map_err(|_| LAST_PANIC.with(|p| std::mem::take(&mut *p.borrow_mut())))
}

/// One FMI call, as a lifetime: slices and references made from the importer's raw
/// pointers carry it, and [`with_instance`] hands each call a fresh one that its result
/// cannot mention, so that none can outlive the call that received the pointer.
#[derive(Clone, Copy)]
struct Call<'call>(PhantomData<fn(&'call ()) -> &'call ()>);

/// A component pointer checked to be one of ours and alive.
struct Live(*mut Instance);

/// The instance behind a component pointer, if it is one of ours and alive.
///
/// # Safety
/// `c` is null or a pointer returned by `fmi2Instantiate` (possibly freed: the magic
/// number is cleared on free, which catches most double frees), and the importer makes
/// one call at a time on it, as the standard requires.
unsafe fn live(c: fmi2Component) -> Option<Live> {
    if c.is_null() || !(c as usize).is_multiple_of(std::mem::align_of::<Instance>()) {
        return None;
    }
    let ptr = c as *mut Instance;
    // SAFETY: per the contract above; the field is read without making a reference.
    (unsafe { (*ptr).magic } == MAGIC).then_some(Live(ptr))
}

/// The common frame of every instance function: `f` gets the instance and the call
/// frame that borrows of the arguments are tied to.
fn with_instance(
    live: Option<Live>,
    call: &str,
    f: impl FnOnce(&mut Instance, Call<'_>) -> Result<fmi2Status, fmi2Status>,
) -> fmi2Status {
    let Some(Live(ptr)) = live else {
        return fmi2Status::fmi2Error;
    };
    let frame = Call(PhantomData);
    let r = guarded(|| {
        // SAFETY: `live` checked the pointer; nothing else refers to the instance
        // during this call.
        let inst = unsafe { &mut *ptr };
        inst.trace(call);
        f(inst, frame)
    });
    // SAFETY: as above; the closure's borrow has ended.
    let inst = unsafe { &mut *ptr };
    match r {
        Ok(Ok(s)) | Ok(Err(s)) => s,
        Err(panic) => inst.poison(&format!("{call}: internal error (panic: {panic})")),
    }
}

fn ok(r: Result<(), fmi2Status>) -> Result<fmi2Status, fmi2Status> {
    r.map(|()| fmi2Status::fmi2OK)
}

/// A slice from a C array for the duration of `_call`, refusing null with n > 0.
///
/// # Safety
/// `p` points to `n` valid elements when non-null, unchanged during the call.
unsafe fn slice<'call, T>(
    _call: Call<'call>,
    inst: &Instance,
    call: &str,
    what: &str,
    p: *const T,
    n: usize,
) -> Result<&'call [T], fmi2Status> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(inst.fail(&format!(
            "{call}: {what} is NULL but {n} elements were announced"
        )));
    }
    // SAFETY: per the contract.
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

/// A writable slice from a C array for the duration of `_call`.
///
/// # Safety
/// `p` points to `n` writable elements when non-null, not otherwise referred to during
/// the call.
unsafe fn slice_mut<'call, T>(
    _call: Call<'call>,
    inst: &Instance,
    call: &str,
    what: &str,
    p: *mut T,
    n: usize,
) -> Result<&'call mut [T], fmi2Status> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(inst.fail(&format!(
            "{call}: {what} is NULL but {n} elements were announced"
        )));
    }
    // SAFETY: per the contract.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// An FMI string argument, copied.
///
/// # Safety
/// `p` is null or a NUL-terminated string valid for the call.
unsafe fn str_arg(p: *const c_char) -> Option<String> {
    if p.is_null() {
        None
    } else {
        // SAFETY: per the contract.
        Some(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
    }
}

// ---------------------------------------------------------------------------------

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
    with_instance(unsafe { live(c) }, "fmi2SetDebugLogging", |inst, frame| {
        // SAFETY: `categories` has `nCategories` entries.
        let cats = unsafe {
            slice(
                frame,
                inst,
                "fmi2SetDebugLogging",
                "categories",
                categories,
                nCategories,
            )
        }?;
        let mut names = Vec::with_capacity(cats.len());
        for &p in cats {
            // SAFETY: every category name is a C string, per the standard.
            match unsafe { str_arg(p) } {
                Some(s) => names.push(s),
                None => return Err(inst.fail("fmi2SetDebugLogging: a category name is NULL")),
            }
        }
        ok(inst.set_debug_logging(loggingOn != 0, &names))
    })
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
            &callbacks,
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
    let Some(guid) = (unsafe { str_arg(fmuGUID) }) else {
        return fail("fmi2Instantiate: fmuGUID is NULL");
    };
    let Some(location) = (unsafe { str_arg(fmuResourceLocation) }) else {
        return fail("fmi2Instantiate: fmuResourceLocation is NULL");
    };
    let r = guarded(|| {
        super::runtime::create(
            &name,
            callbacks,
            loggingOn != 0,
            &guid,
            &location,
            model_exchange,
        )
    });
    match r {
        Ok(Ok(inst)) => Box::into_raw(Box::new(inst)) as fmi2Component,
        Ok(Err(msg)) => fail(&format!("fmi2Instantiate: {msg}")),
        Err(panic) => fail(&format!("fmi2Instantiate: internal error (panic: {panic})")),
    }
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    // SAFETY: `c` is what `fmi2Instantiate` returned, per this function's contract.
    let Some(Live(ptr)) = (unsafe { live(c) }) else {
        return;
    };
    // SAFETY: the pointer came from `Box::into_raw` in `fmi2Instantiate`; the magic
    // number is cleared before the memory is released.
    let _ = guarded(|| {
        let mut inst = unsafe { Box::from_raw(ptr) };
        inst.magic = 0;
        drop(inst)
    });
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
    with_instance(unsafe { live(c) }, "fmi2SetupExperiment", |inst, _| {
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
    with_instance(
        unsafe { live(c) },
        "fmi2EnterInitializationMode",
        |inst, _| ok(inst.enter_initialization_mode()),
    )
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
    with_instance(
        unsafe { live(c) },
        "fmi2ExitInitializationMode",
        |inst, _| ok(inst.exit_initialization_mode()),
    )
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    with_instance(unsafe { live(c) }, "fmi2Terminate", |inst, _| {
        ok(inst.terminate())
    })
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    with_instance(unsafe { live(c) }, "fmi2Reset", |inst, _| ok(inst.reset()))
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
    with_instance(unsafe { live(c) }, "fmi2GetReal", |inst, frame| {
        // SAFETY: arrays of `nvr` elements per the standard.
        let vrs = unsafe { slice(frame, inst, "fmi2GetReal", "vr", vr, nvr) }?;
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
    with_instance(unsafe { live(c) }, "fmi2GetInteger", |inst, frame| {
        // SAFETY: arrays of `nvr` elements per the standard.
        let vrs = unsafe { slice(frame, inst, "fmi2GetInteger", "vr", vr, nvr) }?;
        let _ = unsafe { slice_mut(frame, inst, "fmi2GetInteger", "value", value, nvr) }?;
        ok(inst.no_such_type("fmi2GetInteger", vrs, true))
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
    with_instance(unsafe { live(c) }, "fmi2GetBoolean", |inst, frame| {
        // SAFETY: arrays of `nvr` elements per the standard.
        let vrs = unsafe { slice(frame, inst, "fmi2GetBoolean", "vr", vr, nvr) }?;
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
    with_instance(unsafe { live(c) }, "fmi2GetString", |inst, frame| {
        // SAFETY: arrays of `nvr` elements per the standard.
        let vrs = unsafe { slice(frame, inst, "fmi2GetString", "vr", vr, nvr) }?;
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
    with_instance(unsafe { live(c) }, "fmi2SetReal", |inst, frame| {
        // SAFETY: arrays of `nvr` elements per the standard.
        let vrs = unsafe { slice(frame, inst, "fmi2SetReal", "vr", vr, nvr) }?;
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
    with_instance(unsafe { live(c) }, "fmi2SetInteger", |inst, frame| {
        // SAFETY: arrays of `nvr` elements per the standard.
        let vrs = unsafe { slice(frame, inst, "fmi2SetInteger", "vr", vr, nvr) }?;
        let _ = unsafe { slice(frame, inst, "fmi2SetInteger", "value", value, nvr) }?;
        ok(inst.no_such_type("fmi2SetInteger", vrs, false))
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
    with_instance(unsafe { live(c) }, "fmi2SetBoolean", |inst, frame| {
        // SAFETY: arrays of `nvr` elements per the standard.
        let vrs = unsafe { slice(frame, inst, "fmi2SetBoolean", "vr", vr, nvr) }?;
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
    with_instance(unsafe { live(c) }, "fmi2SetString", |inst, frame| {
        // SAFETY: arrays of `nvr` elements per the standard.
        let vrs = unsafe { slice(frame, inst, "fmi2SetString", "vr", vr, nvr) }?;
        let _ = unsafe { slice(frame, inst, "fmi2SetString", "value", value, nvr) }?;
        ok(inst.no_such_type("fmi2SetString", vrs, false))
    })
}

/// The saved state behind an `fmi2FMUstate`, for the duration of `_call`.
///
/// # Safety
/// `s` is null or a state made by this library and not yet freed.
unsafe fn saved<'call>(_call: Call<'call>, s: fmi2FMUstate) -> Option<&'call mut SavedState> {
    // SAFETY: per the contract.
    (!s.is_null()).then(|| unsafe { &mut *(s as *mut SavedState) })
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetFMUstate(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    with_instance(unsafe { live(c) }, "fmi2GetFMUstate", |inst, frame| {
        if state.is_null() {
            return Err(inst.fail("fmi2GetFMUstate: FMUstate is NULL"));
        }
        let s = inst.get_state()?;
        // SAFETY: `state` is a valid out-pointer; a non-null value in it is a state
        // previously returned by this function, to be overwritten.
        unsafe {
            match saved(frame, *state) {
                Some(old) => *old = s,
                None => *state = Box::into_raw(Box::new(s)) as fmi2FMUstate,
            }
        }
        Ok(fmi2Status::fmi2OK)
    })
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    with_instance(unsafe { live(c) }, "fmi2SetFMUstate", |inst, frame| {
        // SAFETY: `state` is null or one of ours.
        match unsafe { saved(frame, state) } {
            Some(s) => ok(inst.set_state(s)),
            None => Err(inst.fail("fmi2SetFMUstate: FMUstate is NULL")),
        }
    })
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeFMUstate(
    c: fmi2Component,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    with_instance(unsafe { live(c) }, "fmi2FreeFMUstate", |inst, _| {
        if state.is_null() {
            return Err(inst.fail("fmi2FreeFMUstate: FMUstate is NULL"));
        }
        // SAFETY: `*state` is null or a state from `fmi2GetFMUstate`/`fmi2DeSerializeFMUstate`.
        unsafe {
            if !(*state).is_null() {
                drop(Box::from_raw(*state as *mut SavedState));
                *state = std::ptr::null_mut();
            }
        }
        Ok(fmi2Status::fmi2OK)
    })
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    with_instance(
        unsafe { live(c) },
        "fmi2SerializedFMUstateSize",
        |inst, frame| {
            if size.is_null() {
                return Err(inst.fail("fmi2SerializedFMUstateSize: size is NULL"));
            }
            // SAFETY: `state` is null or ours; `size` is a valid out-pointer.
            match unsafe { saved(frame, state) } {
                Some(s) => unsafe { *size = s.to_bytes().len() },
                None => return Err(inst.fail("fmi2SerializedFMUstateSize: FMUstate is NULL")),
            }
            Ok(fmi2Status::fmi2OK)
        },
    )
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
    with_instance(
        unsafe { live(c) },
        "fmi2SerializeFMUstate",
        |inst, frame| {
            // SAFETY: `state` is null or ours.
            let Some(s) = (unsafe { saved(frame, state) }) else {
                return Err(inst.fail("fmi2SerializeFMUstate: FMUstate is NULL"));
            };
            let bytes = s.to_bytes();
            if size < bytes.len() {
                return Err(inst.fail(&format!(
                "fmi2SerializeFMUstate: the buffer has {size} bytes, the state needs {} (see fmi2SerializedFMUstateSize)",
                bytes.len()
            )));
            }
            // SAFETY: the buffer has `size` ≥ `bytes.len()` writable bytes.
            let out = unsafe {
                slice_mut(
                    frame,
                    inst,
                    "fmi2SerializeFMUstate",
                    "serializedState",
                    serializedState as *mut u8,
                    bytes.len(),
                )
            }?;
            out.copy_from_slice(&bytes);
            Ok(fmi2Status::fmi2OK)
        },
    )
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
    with_instance(
        unsafe { live(c) },
        "fmi2DeSerializeFMUstate",
        |inst, frame| {
            if state.is_null() {
                return Err(inst.fail("fmi2DeSerializeFMUstate: FMUstate is NULL"));
            }
            // SAFETY: `size` readable bytes.
            let bytes = unsafe {
                slice(
                    frame,
                    inst,
                    "fmi2DeSerializeFMUstate",
                    "serializedState",
                    serializedState as *const u8,
                    size,
                )
            }?;
            let s = SavedState::from_bytes(bytes)
                .map_err(|e| inst.fail(&format!("fmi2DeSerializeFMUstate: {e}")))?;
            if s.guid != inst.guid() {
                return Err(inst.fail(&format!(
                    "fmi2DeSerializeFMUstate: the state belongs to another FMU (GUID {})",
                    s.guid
                )));
            }
            // SAFETY: valid out-pointer; an old state in it is replaced (freed).
            unsafe {
                match saved(frame, *state) {
                    Some(old) => *old = s,
                    None => *state = Box::into_raw(Box::new(s)) as fmi2FMUstate,
                }
            }
            Ok(fmi2Status::fmi2OK)
        },
    )
}

fn unsupported(live: Option<Live>, call: &str, why: &str) -> fmi2Status {
    with_instance(live, call, |inst, _| {
        Err(inst.fail(&format!("{call} is not supported: {why}")))
    })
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
        unsafe { live(c) },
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
        unsafe { live(c) },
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
        unsafe { live(c) },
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
    with_instance(unsafe { live(c) }, "fmi2DoStep", |inst, _| {
        inst.do_step(currentCommunicationPoint, communicationStepSize)
    })
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
    unsupported(
        unsafe { live(c) },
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
    with_instance(unsafe { live(c) }, "fmi2GetStatus", |inst, _| {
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
    with_instance(unsafe { live(c) }, "fmi2GetRealStatus", |inst, _| {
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
    with_instance(unsafe { live(c) }, "fmi2GetIntegerStatus", |inst, _| {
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
    with_instance(unsafe { live(c) }, "fmi2GetBooleanStatus", |inst, _| {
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
    with_instance(unsafe { live(c) }, "fmi2GetStringStatus", |inst, _| {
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
    with_instance(unsafe { live(c) }, "fmi2EnterEventMode", |inst, _| {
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
    with_instance(unsafe { live(c) }, "fmi2NewDiscreteStates", |inst, _| {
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
    with_instance(
        unsafe { live(c) },
        "fmi2EnterContinuousTimeMode",
        |inst, _| ok(inst.enter_continuous_time_mode()),
    )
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
    with_instance(
        unsafe { live(c) },
        "fmi2CompletedIntegratorStep",
        |inst, _| {
            if enterEventMode.is_null() || terminateSimulation.is_null() {
                return Err(inst.fail(
                    "fmi2CompletedIntegratorStep: enterEventMode or terminateSimulation is NULL",
                ));
            }
            let (event, terminate) = inst.completed_integrator_step()?;
            // SAFETY: valid out-pointers, checked non-null above.
            unsafe {
                *enterEventMode = fmi2Boolean::from(event);
                *terminateSimulation = fmi2Boolean::from(terminate);
            }
            Ok(fmi2Status::fmi2OK)
        },
    )
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetTime(c: fmi2Component, time: fmi2Real) -> fmi2Status {
    with_instance(unsafe { live(c) }, "fmi2SetTime", |inst, _| {
        ok(inst.set_time(time))
    })
}

/// # Safety
/// The FMI 2.0 contract of this function: pointers valid as the standard describes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetContinuousStates(
    c: fmi2Component,
    x: *const fmi2Real,
    nx: usize,
) -> fmi2Status {
    with_instance(
        unsafe { live(c) },
        "fmi2SetContinuousStates",
        |inst, frame| {
            // SAFETY: `x` has `nx` elements per the standard.
            let xs = unsafe { slice(frame, inst, "fmi2SetContinuousStates", "x", x, nx) }?;
            ok(inst.set_continuous_states(xs))
        },
    )
}

/// The common frame of the four functions that fill an array of `n` reals.
///
/// # Safety
/// `out` points to `n` writable reals when non-null.
unsafe fn fill_reals(
    c: fmi2Component,
    call: &'static str,
    out: *mut fmi2Real,
    n: usize,
    fill: fn(&mut Instance, &mut [f64]) -> Result<(), fmi2Status>,
) -> fmi2Status {
    with_instance(unsafe { live(c) }, call, |inst, frame| {
        // SAFETY: per this function's contract.
        let values = unsafe { slice_mut(frame, inst, call, "the output array", out, n) }?;
        ok(fill(inst, values))
    })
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
