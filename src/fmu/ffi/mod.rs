//! The exported C API: the FMI 2.0 functions (`fmi2`) and the FMI 3.0 functions
//! (`fmi3`) of one library. The standard lets one binary carry both: every FMI 3.0
//! symbol is prefixed `fmi3`, every 2.0 one `fmi2`, and an FMU's `modelDescription.xml`
//! says which version it is. Both drive the same [`Instance`].
//!
//! This module is the one implementation behind both: the frame every call runs in
//! (the handle looked up in the registry of live handles, `registry.rs`, panics
//! caught, the instance poisoned on a panic), the checked conversion of the importer's
//! pointers,
//! and each operation the two versions share (logging, freeing, FMU states, the Model
//! Exchange vectors). `fmi2.rs` and `fmi3.rs` only convert their version's argument and
//! status types and name the call; each export is checked at compile time against its
//! C signature. Nothing is ever written to stdout.
//!
//! The functions are `unsafe extern "C"`: their pointer arguments carry the FMI
//! standard's contract, which Rust cannot check, so safe Rust cannot call them (and the
//! module is private: they are reached only through the library's dynamic symbol table).
//! References made from the importer's pointers borrow from the [`Call`] frame of one
//! call and cannot outlive it.

mod abi3;
mod fmi2;
mod fmi3;
mod registry;

use std::cell::{Cell, RefCell};
use std::collections::HashMap;
use std::ffi::CStr;
use std::marker::PhantomData;
use std::os::raw::{c_char, c_void};
use std::panic::{self, AssertUnwindSafe};
use std::sync::Once;

use spindle_fmi::types::fmi2Status;

use super::instance::{Instance, SavedState};
use registry::{register_instance, to_handle, to_pointer, Entry};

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

/// `fmi2FreeInstance` / `fmi3FreeInstance`: takes the instance and the FMU states it
/// made out of the registry and frees them. A second free of the same handle, or a
/// pointer that was never ours, is ignored.
fn free_instance(c: *mut c_void) {
    if let Some(entry) = registry::unregister_instance(c) {
        let _ = guarded(|| drop(entry));
    }
}

/// The common frame of every instance function: `f` gets the instance and the call
/// frame that borrows of the arguments are tied to.
fn with_instance(
    c: *mut c_void,
    call: &str,
    f: impl FnOnce(&mut Instance, Call<'_>) -> Result<fmi2Status, fmi2Status>,
) -> fmi2Status {
    with_entry(c, call, |entry, frame| f(&mut entry.inst, frame))
}

/// [`with_instance`] for the functions that also reach the instance's FMU states. A
/// handle that is not a live instance of ours, or an instance already in a call, gets
/// `fmi2Error` (no logger is known for the one, the other's is busy).
fn with_entry(
    c: *mut c_void,
    call: &str,
    f: impl FnOnce(&mut Entry, Call<'_>) -> Result<fmi2Status, fmi2Status>,
) -> fmi2Status {
    let r = registry::with_entry(c, |entry| {
        let frame = Call(PhantomData);
        let r = guarded(|| {
            entry.inst.trace(call);
            f(entry, frame)
        });
        match r {
            Ok(Ok(s)) | Ok(Err(s)) => s,
            Err(panic) => entry
                .inst
                .poison(&format!("{call}: internal error (panic: {panic})")),
        }
    });
    r.unwrap_or(fmi2Status::fmi2Error)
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
    // SAFETY: per this function's contract.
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
    // SAFETY: per this function's contract.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// Writes `v` through an out-pointer, refusing null.
///
/// # Safety
/// `p` is null or valid for one write of `T`.
unsafe fn put<T>(
    inst: &Instance,
    call: &str,
    what: &str,
    p: *mut T,
    v: T,
) -> Result<(), fmi2Status> {
    if p.is_null() {
        return Err(inst.fail(&format!("{call}: {what} is NULL")));
    }
    // SAFETY: non-null and valid per this function's contract.
    unsafe { p.write(v) };
    Ok(())
}

/// An FMI string argument, copied.
///
/// # Safety
/// `p` is null or a NUL-terminated string valid for the call.
unsafe fn str_arg(p: *const c_char) -> Option<String> {
    if p.is_null() {
        None
    } else {
        // SAFETY: per this function's contract.
        Some(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
    }
}

/// `fmi2SetDebugLogging` / `fmi3SetDebugLogging`.
///
/// # Safety
/// `categories` points to `n` C strings when non-null.
unsafe fn set_debug_logging(
    c: *mut c_void,
    call: &str,
    on: bool,
    n: usize,
    categories: *const *const c_char,
) -> fmi2Status {
    with_instance(c, call, |inst, frame| {
        // SAFETY: `categories` has `n` entries, per this function's contract.
        let cats = unsafe { slice(frame, inst, call, "categories", categories, n) }?;
        let mut names = Vec::with_capacity(cats.len());
        for &p in cats {
            // SAFETY: every category name is a C string, per the standard.
            match unsafe { str_arg(p) } {
                Some(s) => names.push(s),
                None => return Err(inst.fail(&format!("{call}: a category name is NULL"))),
            }
        }
        ok(inst.set_debug_logging(on, &names))
    })
}

/// A refusal of a function this FMU does not offer, with the reason.
fn unsupported(c: *mut c_void, call: &str, why: &str) -> fmi2Status {
    with_instance(c, call, |inst, _| {
        Err(inst.fail(&format!("{call} is not supported: {why}")))
    })
}

// ---------------------------------------------------------------------------------
// FMU states, shared by both versions.

/// The largest serialized FMU state this library writes or reads, 1 GiB.
const MAX_SERIALIZED_STATE: usize = 1 << 30;

/// The saved state behind a state handle, if this instance made it and it was not
/// freed since.
fn saved<'e>(
    inst: &Instance,
    states: &'e mut HashMap<usize, SavedState>,
    call: &str,
    s: *mut c_void,
) -> Result<&'e mut SavedState, fmi2Status> {
    if s.is_null() {
        return Err(inst.fail(&format!("{call}: the FMU state is NULL")));
    }
    states.get_mut(&to_handle(s)).ok_or_else(|| {
        inst.fail(&format!(
            "{call}: the FMU state {s:p} was not made by this instance, or was freed"
        ))
    })
}

/// Puts `s` into `*out`: over the state already there (which must be one of this
/// instance's), or as a new state with a fresh handle.
///
/// # Safety
/// `out` is null or valid for reading and writing one pointer.
unsafe fn store_state(
    entry: &mut Entry,
    call: &str,
    out: *mut *mut c_void,
    s: SavedState,
) -> Result<fmi2Status, fmi2Status> {
    if out.is_null() {
        return Err(entry
            .inst
            .fail(&format!("{call}: the FMU state pointer is NULL")));
    }
    // SAFETY: non-null and valid per this function's contract.
    let old = unsafe { *out };
    if old.is_null() {
        let Some(h) = registry::new_state_handle() else {
            return Err(entry
                .inst
                .fail(&format!("{call}: no FMU state handle is left")));
        };
        entry.states.insert(h, s);
        // SAFETY: as above.
        unsafe { *out = to_pointer(h) };
    } else {
        *saved(&entry.inst, &mut entry.states, call, old)? = s;
    }
    Ok(fmi2Status::fmi2OK)
}

/// `fmi2GetFMUstate` / `fmi3GetFMUState`.
///
/// # Safety
/// `out` is null or valid for reading and writing one pointer.
unsafe fn get_state(c: *mut c_void, call: &str, out: *mut *mut c_void) -> fmi2Status {
    with_entry(c, call, |entry, _| {
        let s = entry.inst.get_state()?;
        // SAFETY: per this function's contract.
        unsafe { store_state(entry, call, out, s) }
    })
}

/// `fmi2SetFMUstate` / `fmi3SetFMUState`.
fn set_state(c: *mut c_void, call: &str, s: *mut c_void) -> fmi2Status {
    with_entry(c, call, |entry, _| {
        let s = saved(&entry.inst, &mut entry.states, call, s)?;
        ok(entry.inst.set_state(s))
    })
}

/// `fmi2FreeFMUstate` / `fmi3FreeFMUState`; `*p == NULL` is a no-op, as the standard says.
///
/// # Safety
/// `p` is null or valid for reading and writing one pointer.
unsafe fn free_state(c: *mut c_void, call: &str, p: *mut *mut c_void) -> fmi2Status {
    with_entry(c, call, |entry, _| {
        if p.is_null() {
            return Err(entry
                .inst
                .fail(&format!("{call}: the FMU state pointer is NULL")));
        }
        // SAFETY: non-null and valid per this function's contract.
        let s = unsafe { *p };
        if s.is_null() {
            return Ok(fmi2Status::fmi2OK);
        }
        saved(&entry.inst, &mut entry.states, call, s)?;
        entry.states.remove(&to_handle(s));
        // SAFETY: as above.
        unsafe { *p = std::ptr::null_mut() };
        Ok(fmi2Status::fmi2OK)
    })
}

/// The serialized form of the state behind `s`, refused when over
/// [`MAX_SERIALIZED_STATE`].
fn serialized(entry: &mut Entry, call: &str, s: *mut c_void) -> Result<Vec<u8>, fmi2Status> {
    let bytes = saved(&entry.inst, &mut entry.states, call, s)?.to_bytes();
    if bytes.len() > MAX_SERIALIZED_STATE {
        return Err(entry.inst.fail(&format!(
            "{call}: the state needs {} bytes, over the limit of {MAX_SERIALIZED_STATE}",
            bytes.len()
        )));
    }
    Ok(bytes)
}

/// `fmi2SerializedFMUstateSize` / `fmi3SerializedFMUStateSize`.
///
/// # Safety
/// `size` is null or valid for one write.
unsafe fn serialized_size(
    c: *mut c_void,
    call: &str,
    s: *mut c_void,
    size: *mut usize,
) -> fmi2Status {
    with_entry(c, call, |entry, _| {
        let n = serialized(entry, call, s)?.len();
        // SAFETY: per this function's contract.
        unsafe { put(&entry.inst, call, "size", size, n) }?;
        Ok(fmi2Status::fmi2OK)
    })
}

/// `fmi2SerializeFMUstate` / `fmi3SerializeFMUState`.
///
/// # Safety
/// `buf` is null or has `size` writable bytes.
unsafe fn serialize(
    c: *mut c_void,
    call: &str,
    s: *mut c_void,
    buf: *mut u8,
    size: usize,
) -> fmi2Status {
    with_entry(c, call, |entry, frame| {
        let bytes = serialized(entry, call, s)?;
        let inst = &entry.inst;
        if size < bytes.len() {
            return Err(inst.fail(&format!(
                "{call}: the buffer has {size} bytes, the state needs {} (see fmi2SerializedFMUstateSize)",
                bytes.len()
            )));
        }
        // SAFETY: the buffer has `size` ≥ `bytes.len()` writable bytes.
        let out = unsafe { slice_mut(frame, inst, call, "the buffer", buf, bytes.len()) }?;
        out.copy_from_slice(&bytes);
        Ok(fmi2Status::fmi2OK)
    })
}

/// `fmi2DeSerializeFMUstate` / `fmi3DeserializeFMUState`: the bytes must carry this
/// library's header (magic, version, their own length) and this FMU's GUID.
///
/// # Safety
/// `buf` is null or has `size` readable bytes; `out` is null or valid for reading and
/// writing one pointer.
unsafe fn deserialize(
    c: *mut c_void,
    call: &str,
    buf: *const u8,
    size: usize,
    out: *mut *mut c_void,
) -> fmi2Status {
    with_entry(c, call, |entry, frame| {
        let inst = &entry.inst;
        if size > MAX_SERIALIZED_STATE {
            return Err(inst.fail(&format!(
                "{call}: {size} bytes is over the limit of {MAX_SERIALIZED_STATE} for a state"
            )));
        }
        // SAFETY: `size` readable bytes, per this function's contract.
        let bytes = unsafe { slice(frame, inst, call, "the buffer", buf, size) }?;
        let s = SavedState::from_bytes(bytes).map_err(|e| inst.fail(&format!("{call}: {e}")))?;
        if s.guid != inst.guid() {
            return Err(inst.fail(&format!(
                "{call}: the state belongs to another FMU (GUID {})",
                s.guid
            )));
        }
        // SAFETY: per this function's contract.
        unsafe { store_state(entry, call, out, s) }
    })
}

// ---------------------------------------------------------------------------------
// Model Exchange vectors, shared by both versions.

/// The common frame of the functions that fill an array of `n` reals (states,
/// derivatives, event indicators, nominals).
///
/// # Safety
/// `out` points to `n` writable reals when non-null.
unsafe fn fill_reals(
    c: *mut c_void,
    call: &str,
    out: *mut f64,
    n: usize,
    fill: fn(&mut Instance, &mut [f64]) -> Result<(), fmi2Status>,
) -> fmi2Status {
    with_instance(c, call, |inst, frame| {
        // SAFETY: per this function's contract.
        let values = unsafe { slice_mut(frame, inst, call, "the output array", out, n) }?;
        ok(fill(inst, values))
    })
}

/// `fmi2SetContinuousStates` / `fmi3SetContinuousStates`.
///
/// # Safety
/// `x` points to `n` reals when non-null.
unsafe fn set_continuous_states(c: *mut c_void, call: &str, x: *const f64, n: usize) -> fmi2Status {
    with_instance(c, call, |inst, frame| {
        // SAFETY: per this function's contract.
        let xs = unsafe { slice(frame, inst, call, "the states", x, n) }?;
        ok(inst.set_continuous_states(xs))
    })
}

/// `fmi2CompletedIntegratorStep` / `fmi3CompletedIntegratorStep`; `B` is the version's
/// Boolean type.
///
/// # Safety
/// `enter_event_mode` and `terminate` are null or valid for one write.
unsafe fn completed_integrator_step<B>(
    c: *mut c_void,
    call: &str,
    enter_event_mode: *mut B,
    terminate: *mut B,
    boolean: fn(bool) -> B,
) -> fmi2Status {
    with_instance(c, call, |inst, _| {
        let (event, stop) = inst.completed_integrator_step()?;
        // SAFETY: per this function's contract.
        unsafe {
            put(
                inst,
                call,
                "enterEventMode",
                enter_event_mode,
                boolean(event),
            )?;
            put(inst, call, "terminateSimulation", terminate, boolean(stop))?;
        }
        Ok(fmi2Status::fmi2OK)
    })
}
