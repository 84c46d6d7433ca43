//! The callbacks an imported FMI 2.0 instance is given: the logger (formatted in C,
//! `src/logger_shim.c`, then kept in a [`LogSink`]) and the memory functions.

use std::collections::VecDeque;
use std::ffi::CStr;
use std::fmt;
use std::os::raw::{c_char, c_int, c_void};
use std::sync::{Arc, Mutex};

use crate::types::*;

/// A string from the FMU, copied (NULL is the empty string).
///
/// # Safety
/// `p` is NULL or points to a NUL-terminated string that stays valid during the call.
pub(crate) unsafe fn cstr(p: *const c_char) -> String {
    if p.is_null() {
        String::new()
    } else {
        // SAFETY: non-null, and NUL-terminated per this function's contract.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

/// A message the FMU sent to the logger.
#[derive(Clone, Debug, PartialEq)]
pub struct LogMessage {
    pub instance: String,
    pub status: fmi2Status,
    pub category: String,
    pub message: String,
}

impl fmt::Display for LogMessage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "[{}] {} {}: {}",
            self.instance,
            self.status.name(),
            self.category,
            self.message
        )
    }
}

/// Where an instance's log messages go: kept (the most recent [`LOG_KEPT`]) for error
/// reports, and echoed to standard error when asked; or, once a forwarder is set, handed
/// to it as they arrive and not kept.
pub(crate) struct LogSink {
    pub(crate) kept: Mutex<VecDeque<LogMessage>>,
    echo: std::sync::atomic::AtomicBool,
    forward: Mutex<Option<LogForwarder>>,
}

/// A receiver of every message an instance logs, called during the FMI call that logs.
pub type LogForwarder = Box<dyn Fn(&LogMessage) + Send>;

/// How many messages an instance keeps for its next error report; a chatty FMU cannot
/// grow memory without bound.
pub const LOG_KEPT: usize = 200;

impl LogSink {
    pub(crate) fn new() -> Arc<Self> {
        Arc::new(LogSink {
            kept: Mutex::new(VecDeque::new()),
            echo: std::sync::atomic::AtomicBool::new(false),
            forward: Mutex::new(None),
        })
    }
    pub(crate) fn set_echo(&self, on: bool) {
        self.echo.store(on, std::sync::atomic::Ordering::Relaxed);
    }
    pub(crate) fn set_forward(&self, forward: LogForwarder) {
        if let Ok(mut f) = self.forward.lock() {
            *f = Some(forward);
        }
    }
    /// Messages kept so far (and clears them).
    pub(crate) fn take(&self) -> Vec<LogMessage> {
        self.kept
            .lock()
            .map(|mut v| v.drain(..).collect())
            .unwrap_or_default()
    }
    pub(crate) fn push(&self, m: LogMessage) {
        if let Ok(forward) = self.forward.lock() {
            if let Some(f) = forward.as_ref() {
                f(&m);
                return;
            }
        }
        if self.echo.load(std::sync::atomic::Ordering::Relaxed) {
            eprintln!("{m}");
        }
        if let Ok(mut v) = self.kept.lock() {
            if v.len() == LOG_KEPT {
                v.pop_front();
            }
            v.push_back(m);
        }
    }
}

/// What an FMI 2.0 instance's `componentEnvironment` points to: the C logger
/// (`logger_shim.c`) reads `deliver` (its first field, the only one C knows) and hands
/// it each formatted message; `sink` is where [`deliver_log`] puts it.
#[repr(C)]
pub(crate) struct LogEnv {
    deliver: DeliverFn,
    sink: Arc<LogSink>,
}

/// The fixed-arity receiver of a message the C logger has formatted.
type DeliverFn = unsafe extern "C" fn(
    env: *const LogEnv,
    instance: fmi2String,
    status: c_int,
    category: fmi2String,
    message: fmi2String,
    truncated: c_int,
);

extern "C" {
    /// The `fmi2CallbackLogger` handed to FMUs, defined in C (`src/logger_shim.c`)
    /// because it is variadic: it formats `message` and its arguments with `vsnprintf`
    /// and calls the environment's `deliver` with the text.
    fn spindle_fmi2_logger(
        env: fmi2ComponentEnvironment,
        instance: fmi2String,
        status: fmi2Status,
        category: fmi2String,
        message: fmi2String,
        ...
    );
    /// The longest message the C logger delivers, its terminating NUL included.
    fn spindle_fmi_log_max() -> usize;
}

impl LogEnv {
    pub(super) fn new(sink: Arc<LogSink>) -> Box<Self> {
        Box::new(LogEnv {
            deliver: deliver_log,
            sink,
        })
    }
    /// The `componentEnvironment` to hand the FMU with the C logger.
    fn as_environment(&self) -> fmi2ComponentEnvironment {
        self as *const LogEnv as *mut c_void
    }
}

/// The callbacks an FMI 2.0 instance is given: the C logger with `env` as its
/// environment, and the C allocator.
pub(super) fn fmi2_callbacks(env: &LogEnv) -> Box<fmi2CallbackFunctions> {
    Box::new(fmi2CallbackFunctions {
        logger: Some(spindle_fmi2_logger),
        allocateMemory: Some(libc_calloc),
        freeMemory: Some(libc_free),
        stepFinished: None,
        componentEnvironment: env.as_environment(),
    })
}

/// Receives a message the C logger formatted (NULL when the FMU passed a NULL message,
/// which is kept as an empty one). No panic leaves this function.
unsafe extern "C" fn deliver_log(
    env: *const LogEnv,
    instance: fmi2String,
    status: c_int,
    category: fmi2String,
    message: fmi2String,
    truncated: c_int,
) {
    if env.is_null() {
        return;
    }
    let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        // SAFETY: `env` is the `LogEnv` installed by `instantiate_as`, owned by the
        // instance and alive until after `fmi2FreeInstance` returns.
        let env = unsafe { &*env };
        // SAFETY: the C logger passes the FMU's instance name and category (C strings
        // or NULL, per the standard) and its own formatted, NUL-terminated buffer.
        let (instance, category, mut message) =
            unsafe { (cstr(instance), cstr(category), cstr(message)) };
        if truncated != 0 {
            // SAFETY: a constant of the C logger, no argument.
            let max = unsafe { spindle_fmi_log_max() };
            message.push_str(&format!(" … (message cut at {} bytes)", max - 1));
        }
        env.sink.push(LogMessage {
            instance,
            // Taken as a plain int: an out-of-range status from a faulty FMU must not
            // become an invalid status.
            status: fmi2Status::from_c(status).unwrap_or(fmi2Status::fmi2Error),
            category,
            message,
        });
    }));
}

unsafe extern "C" fn libc_calloc(n: usize, size: usize) -> *mut c_void {
    extern "C" {
        fn calloc(n: usize, size: usize) -> *mut c_void;
    }
    // SAFETY: plain C allocation.
    unsafe { calloc(n, size) }
}

unsafe extern "C" fn libc_free(p: *mut c_void) {
    extern "C" {
        fn free(p: *mut c_void);
    }
    // SAFETY: `p` came from `libc_calloc` (or is null).
    unsafe { free(p) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::ffi::CString;

    /// A sink and the environment the C logger is given, as `instantiate_as` makes them.
    fn logger_env() -> (Arc<LogSink>, Box<LogEnv>) {
        let sink = LogSink::new();
        let env = LogEnv::new(sink.clone());
        (sink, env)
    }

    #[test]
    fn the_c_logger_formats_printf_style_messages() {
        let (sink, env) = logger_env();
        // SAFETY: the C logger called as an FMU calls it: a live environment, C strings,
        // and arguments of the types the format names.
        unsafe {
            spindle_fmi2_logger(
                env.as_environment(),
                c"inst".as_ptr(),
                fmi2Status::fmi2Warning,
                c"logAll".as_ptr(),
                c"x = %g, n = %d, name = %s, 100%%".as_ptr(),
                1.5f64,
                42 as c_int,
                c"abc".as_ptr(),
            );
            spindle_fmi2_logger(
                env.as_environment(),
                c"inst".as_ptr(),
                fmi2Status::fmi2OK,
                c"logAll".as_ptr(),
                std::ptr::null(),
            );
        }
        let log = sink.take();
        assert_eq!(log.len(), 2);
        assert_eq!(log[0].message, "x = 1.5, n = 42, name = abc, 100%");
        assert_eq!(log[0].instance, "inst");
        assert_eq!(log[0].category, "logAll");
        assert_eq!(log[0].status, fmi2Status::fmi2Warning);
        assert_eq!(log[1].message, "", "a NULL message is kept as an empty one");
    }

    #[test]
    fn long_messages_are_formatted_whole_and_overlong_ones_cut() {
        let (sink, env) = logger_env();
        // SAFETY: the C logger's contract, as above.
        let max = unsafe { spindle_fmi_log_max() };
        let medium = CString::new("m".repeat(5000)).unwrap();
        let huge = CString::new("h".repeat(max + 100)).unwrap();
        for text in [&medium, &huge] {
            // SAFETY: as above; one `%s` and one string argument.
            unsafe {
                spindle_fmi2_logger(
                    env.as_environment(),
                    c"inst".as_ptr(),
                    fmi2Status::fmi2OK,
                    c"logAll".as_ptr(),
                    c"<%s>".as_ptr(),
                    text.as_ptr(),
                );
            }
        }
        let log = sink.take();
        assert_eq!(log[0].message, format!("<{}>", "m".repeat(5000)));
        let (kept, note) = log[1].message.split_at(max - 1);
        assert_eq!(kept, format!("<{}", "h".repeat(max - 2)));
        assert_eq!(note, format!(" … (message cut at {} bytes)", max - 1));
    }
}
