//! The registry of live handles: what the importer holds is never a pointer into this
//! library's memory but an opaque number, looked up here on every call.
//!
//! - Every instance and every FMU state gets a fresh handle from one counter, never
//!   reused: a handle of a freed instance (or state) finds nothing, even after another
//!   instance was created, and an instance handle is never taken for a state handle.
//! - A handle not in the registry (NULL, freed, foreign, garbage) is refused with
//!   `fmi2Error` without reading any memory through it.
//! - Each instance sits in its own mutex with the FMU states it made, so a state is
//!   found only through the instance that made it, and a call that arrives while
//!   another call on the same instance is running (from the importer's logger, or from
//!   another thread, both against the standard) is refused instead of aliasing it.
//! - `FreeInstance` takes the instance out of the registry; a call that was running on
//!   it from another thread keeps it alive until that call returns.

use std::collections::HashMap;
use std::os::raw::c_void;
use std::sync::{Arc, Mutex, MutexGuard, TryLockError};

use crate::fmu::instance::{Instance, SavedState};

/// One live instance and the FMU states it made, by handle.
pub(super) struct Entry {
    pub inst: Instance,
    pub states: HashMap<usize, SavedState>,
}

// SAFETY: the only members that are not `Send` are the importer's logger callbacks and
// their environment pointer inside `Instance`. The FMI standard lets the importer call
// an instance from any thread (one call at a time, which the entry's mutex enforces),
// and the callbacks are called on the thread of that call, as the standard expects.
unsafe impl Send for Entry {}

#[derive(Default)]
struct Registry {
    instances: HashMap<usize, Arc<Mutex<Entry>>>,
    /// The last handle handed out (instances and states alike).
    last: usize,
}

static REGISTRY: Mutex<Option<Registry>> = Mutex::new(None);

/// Where handles start, and how far apart they are: they look like aligned addresses
/// to an importer that prints them, and are none of this library's.
const HANDLE_BASE: usize = 0x5000_0000;
const HANDLE_STEP: usize = 16;

/// The registry, locked. Nothing panics while it is held (the closures below only
/// look up, insert and remove), but a poisoned lock is recovered rather than
/// propagated.
fn with_registry<T>(f: impl FnOnce(&mut Registry) -> T) -> T {
    let mut guard = REGISTRY.lock().unwrap_or_else(|e| e.into_inner());
    f(guard.get_or_insert_with(|| Registry {
        last: HANDLE_BASE,
        ..Registry::default()
    }))
}

/// A handle never handed out before (`None` once the counter is exhausted, which
/// takes 2^60 handles).
fn fresh_handle(r: &mut Registry) -> Option<usize> {
    r.last = r.last.checked_add(HANDLE_STEP)?;
    Some(r.last)
}

/// A new handle for an FMU state (never equal to an instance's).
pub(super) fn new_state_handle() -> Option<usize> {
    with_registry(fresh_handle)
}

/// The handle as the C pointer the importer holds.
pub(super) fn to_pointer(handle: usize) -> *mut c_void {
    std::ptr::without_provenance_mut(handle)
}

/// The handle a C pointer from the importer stands for (only its address is used).
pub(super) fn to_handle(p: *mut c_void) -> usize {
    p.addr()
}

/// Registers a new instance and returns its handle as a C pointer (NULL only if the
/// handles are exhausted).
pub(super) fn register_instance(inst: Instance) -> *mut c_void {
    let entry = Arc::new(Mutex::new(Entry {
        inst,
        states: HashMap::new(),
    }));
    with_registry(|r| {
        let Some(h) = fresh_handle(r) else {
            return std::ptr::null_mut();
        };
        r.instances.insert(h, entry);
        to_pointer(h)
    })
}

/// Takes an instance (and the FMU states it made) out of the registry; `None` if `c`
/// is not a live handle (a second free, NULL, garbage).
pub(super) fn unregister_instance(c: *mut c_void) -> Option<Arc<Mutex<Entry>>> {
    with_registry(|r| r.instances.remove(&to_handle(c)))
}

/// Why a handle could not be used.
pub(super) enum Refusal {
    /// Not a live instance handle of this library.
    Unknown,
    /// Another call on the same instance is still running.
    Busy,
}

/// Runs `f` on the entry behind `c`, holding that instance's lock for the call.
pub(super) fn with_entry<T>(c: *mut c_void, f: impl FnOnce(&mut Entry) -> T) -> Result<T, Refusal> {
    let entry =
        with_registry(|r| r.instances.get(&to_handle(c)).cloned()).ok_or(Refusal::Unknown)?;
    let mut guard: MutexGuard<'_, Entry> = match entry.try_lock() {
        Ok(g) => g,
        // Calls catch their panics before the guard is dropped, so a poisoned entry
        // is still consistent (and was put in the error mode by the panicking call).
        Err(TryLockError::Poisoned(p)) => p.into_inner(),
        Err(TryLockError::WouldBlock) => return Err(Refusal::Busy),
    };
    Ok(f(&mut guard))
}
