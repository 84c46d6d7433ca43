//! Importing an FMI 2.0 or 3.0 FMU (Co-Simulation and Model Exchange): unpack it safely
//! into a private temporary directory, read and check its description, load its binary
//! with libloading and drive instances of it (FMI 3.0 instances in [`crate::import3`]).
//!
//! - [`Fmu::load`] is the one way in for a user's file: every failure is an
//!   [`FmuError`] naming the file (and the archive entry, the missing symbol, the
//!   unsupported version…), never a panic.
//! - [`Fmu2Library`] holds the 25 common entry points, the 9 Co-Simulation ones when the
//!   FMU declares `CoSimulation` and the 10 Model Exchange ones when it declares
//!   `ModelExchange`.
//! - [`Slave`] is one instance of either version ([`Slave2`] or
//!   [`crate::import3::Slave3`]): every call checks the status, and anything worse than
//!   a warning is a [`CallError`] with the function, the status, the simulation time
//!   and the messages the FMU logged.

use std::collections::{HashMap, VecDeque};
use std::ffi::{CStr, CString};
use std::fmt;
use std::os::raw::{c_char, c_int, c_void};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use crate::archive::{ArchiveError, Limits};
use crate::description::ModelDescription;
use crate::description3::Layout3;
use crate::import3::Fmu3Library;
pub use crate::slave::Slave;
use crate::tempdir::TempDir;
use crate::types::*;

/// Which FMI interface an instance is created for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Interface {
    CoSimulation,
    ModelExchange,
}

impl Interface {
    pub fn name(self) -> &'static str {
        match self {
            Interface::CoSimulation => "Co-Simulation",
            Interface::ModelExchange => "Model Exchange",
        }
    }
    fn fmi2_type(self) -> fmi2Type {
        match self {
            Interface::CoSimulation => fmi2CoSimulation,
            Interface::ModelExchange => fmi2ModelExchange,
        }
    }
}

/// A failed call into an instance: `function` returned `status` (worse than
/// `fmi2Warning`) at simulation time `time`, after logging `messages`.
#[derive(Clone, Debug, PartialEq)]
pub struct CallError {
    pub instance: String,
    pub function: &'static str,
    pub status: fmi2Status,
    pub time: Option<f64>,
    pub messages: Vec<LogMessage>,
    /// Set when the call never returned: the process running the FMU died or was
    /// killed during it (how, in words: "was killed by signal 11 (SIGSEGV)").
    pub crash: Option<String>,
}

impl fmt::Display for CallError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.crash {
            Some(how) => write!(f, "{} did not return: {how}", self.function)?,
            None => write!(f, "{} returned {}", self.function, self.status.name())?,
        }
        if let Some(t) = self.time {
            write!(f, " at t = {t} s")?;
        }
        write!(f, " (instance {:?})", self.instance)?;
        if self.messages.is_empty() {
            f.write_str("; the FMU logged no message")
        } else {
            for m in &self.messages {
                write!(f, "\n  {m}")?;
            }
            Ok(())
        }
    }
}

impl std::error::Error for CallError {}

impl From<CallError> for String {
    fn from(e: CallError) -> String {
        e.to_string()
    }
}

/// What went wrong with an FMU file.
#[derive(Clone, Debug, PartialEq)]
pub enum FmuErrorKind {
    /// The archive was refused (path, symlink, size, truncation) or could not be unpacked.
    Archive(ArchiveError),
    /// `modelDescription.xml` is missing or cannot be read.
    NoDescription(String),
    /// `modelDescription.xml` does not parse, or refers to variables that do not exist.
    Description(String),
    /// `fmiVersion` is neither 2.0 nor 3.0.
    UnsupportedVersion(String),
    /// The FMU needs a feature this importer does not implement (FMI 3.0 clocks,
    /// Scheduled Execution only).
    Unsupported(String),
    /// The FMU does not offer the interface asked for.
    NoInterface(Interface),
    /// No binary for this platform at this path inside the FMU.
    MissingBinary(String),
    /// The binary exists but the dynamic loader refused it.
    LoadBinary { binary: String, reason: String },
    /// The binary lacks an entry point its declared interfaces require.
    MissingSymbol {
        binary: String,
        symbol: &'static str,
    },
    /// A second instance of an FMU that declares `canBeInstantiatedOnlyOncePerProcess`.
    OnlyOncePerProcess,
    /// `fmi2Instantiate` returned NULL.
    Instantiate {
        instance: String,
        messages: Vec<LogMessage>,
    },
    /// An argument the caller passed cannot be given to C (a NUL in a name…).
    Argument(String),
}

/// An error about one FMU file; its message starts with the file's path.
#[derive(Clone, Debug, PartialEq)]
pub struct FmuError {
    pub fmu: PathBuf,
    pub kind: FmuErrorKind,
}

impl fmt::Display for FmuError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: ", self.fmu.display())?;
        match &self.kind {
            FmuErrorKind::Archive(e) => write!(f, "unsafe or damaged FMU archive: {e}"),
            FmuErrorKind::NoDescription(e) => write!(f, "cannot read modelDescription.xml: {e}"),
            FmuErrorKind::Description(e) => write!(f, "modelDescription.xml: {e}"),
            FmuErrorKind::UnsupportedVersion(v) => write!(
                f,
                "fmiVersion {v:?} is not supported (this importer reads FMI 2.0 and 3.0)"
            ),
            FmuErrorKind::Unsupported(why) => write!(f, "not supported: {why}"),
            FmuErrorKind::NoInterface(i) => {
                write!(f, "the FMU has no {} interface", i.name())
            }
            FmuErrorKind::MissingBinary(p) => write!(
                f,
                "no binary for this platform: the FMU has no {p} (it may have been built for another operating system)"
            ),
            FmuErrorKind::LoadBinary { binary, reason } => {
                write!(f, "cannot load {binary}: {reason}")
            }
            FmuErrorKind::MissingSymbol { binary, symbol } => write!(
                f,
                "{binary} does not export {symbol}, which its declared interface requires"
            ),
            FmuErrorKind::OnlyOncePerProcess => f.write_str(
                "the FMU declares canBeInstantiatedOnlyOncePerProcess and an instance of it already exists",
            ),
            FmuErrorKind::Instantiate { instance, messages } => {
                write!(f, "instantiating {instance:?} returned NULL")?;
                for m in messages {
                    write!(f, "\n  {m}")?;
                }
                Ok(())
            }
            FmuErrorKind::Argument(e) => f.write_str(e),
        }
    }
}

impl std::error::Error for FmuError {}

impl From<FmuError> for String {
    fn from(e: FmuError) -> String {
        e.to_string()
    }
}

fn fmu_error(fmu: &Path, kind: FmuErrorKind) -> FmuError {
    FmuError {
        fmu: fmu.to_path_buf(),
        kind,
    }
}

/// The 9 entry points only Co-Simulation has.
#[allow(non_snake_case)]
pub struct CsFunctions {
    pub fmi2SetRealInputDerivatives: Fmi2SetRealInputDerivativesFn,
    pub fmi2GetRealOutputDerivatives: Fmi2GetRealOutputDerivativesFn,
    pub fmi2DoStep: Fmi2DoStepFn,
    pub fmi2CancelStep: Fmi2CancelStepFn,
    pub fmi2GetStatus: Fmi2GetStatusFn,
    pub fmi2GetRealStatus: Fmi2GetRealStatusFn,
    pub fmi2GetIntegerStatus: Fmi2GetIntegerStatusFn,
    pub fmi2GetBooleanStatus: Fmi2GetBooleanStatusFn,
    pub fmi2GetStringStatus: Fmi2GetStringStatusFn,
}

/// The 10 entry points only Model Exchange has.
#[allow(non_snake_case)]
pub struct MeFunctions {
    pub fmi2EnterEventMode: Fmi2EnterEventModeFn,
    pub fmi2NewDiscreteStates: Fmi2NewDiscreteStatesFn,
    pub fmi2EnterContinuousTimeMode: Fmi2EnterContinuousTimeModeFn,
    pub fmi2CompletedIntegratorStep: Fmi2CompletedIntegratorStepFn,
    pub fmi2SetTime: Fmi2SetTimeFn,
    pub fmi2SetContinuousStates: Fmi2SetContinuousStatesFn,
    pub fmi2GetDerivatives: Fmi2GetRealVectorFn,
    pub fmi2GetEventIndicators: Fmi2GetRealVectorFn,
    pub fmi2GetContinuousStates: Fmi2GetRealVectorFn,
    pub fmi2GetNominalsOfContinuousStates: Fmi2GetRealVectorFn,
}

/// The entry points of an FMI 2.0 binary, resolved: the 25 common ones, and those of
/// each interface it was opened for.
#[allow(non_snake_case)]
pub struct Fmu2Library {
    pub fmi2GetTypesPlatform: Fmi2GetTypesPlatformFn,
    pub fmi2GetVersion: Fmi2GetVersionFn,
    pub fmi2SetDebugLogging: Fmi2SetDebugLoggingFn,
    pub fmi2Instantiate: Fmi2InstantiateFn,
    pub fmi2FreeInstance: Fmi2FreeInstanceFn,
    pub fmi2SetupExperiment: Fmi2SetupExperimentFn,
    pub fmi2EnterInitializationMode: Fmi2EnterInitializationModeFn,
    pub fmi2ExitInitializationMode: Fmi2ExitInitializationModeFn,
    pub fmi2Terminate: Fmi2TerminateFn,
    pub fmi2Reset: Fmi2ResetFn,
    pub fmi2GetReal: Fmi2GetRealFn,
    pub fmi2GetInteger: Fmi2GetIntegerFn,
    pub fmi2GetBoolean: Fmi2GetBooleanFn,
    pub fmi2GetString: Fmi2GetStringFn,
    pub fmi2SetReal: Fmi2SetRealFn,
    pub fmi2SetInteger: Fmi2SetIntegerFn,
    pub fmi2SetBoolean: Fmi2SetBooleanFn,
    pub fmi2SetString: Fmi2SetStringFn,
    pub fmi2GetFMUstate: Fmi2GetFMUstateFn,
    pub fmi2SetFMUstate: Fmi2SetFMUstateFn,
    pub fmi2FreeFMUstate: Fmi2FreeFMUstateFn,
    pub fmi2SerializedFMUstateSize: Fmi2SerializedFMUstateSizeFn,
    pub fmi2SerializeFMUstate: Fmi2SerializeFMUstateFn,
    pub fmi2DeSerializeFMUstate: Fmi2DeSerializeFMUstateFn,
    pub fmi2GetDirectionalDerivative: Fmi2GetDirectionalDerivativeFn,
    pub cs: Option<CsFunctions>,
    pub me: Option<MeFunctions>,
    // Last, so that the pointers above are never used after the library is unloaded.
    _lib: libloading::Library,
}

/// The names of the 34 Co-Simulation functions that `path` does not export (empty: all
/// present).
pub fn missing_symbols(path: &Path) -> Result<Vec<&'static str>, String> {
    // SAFETY: loading a shared library runs its initialisers; the caller names a binary
    // it trusts (an FMU it is about to use anyway).
    let lib = unsafe { libloading::Library::new(path) }
        .map_err(|e| format!("cannot load {}: {e}", path.display()))?;
    Ok(FMI2_CS_FUNCTIONS
        .iter()
        .copied()
        .filter(|name| {
            // SAFETY: only the presence of the symbol is checked; nothing is called.
            unsafe { lib.get::<*const c_void>(name.as_bytes()) }.is_err()
        })
        .collect())
}

/// Why a binary could not be opened: the loader refused it, or a symbol is missing.
#[derive(Clone, Debug, PartialEq)]
pub enum LibraryError {
    Load(String),
    MissingSymbol(&'static str),
}

impl fmt::Display for LibraryError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LibraryError::Load(e) => f.write_str(e),
            LibraryError::MissingSymbol(s) => write!(f, "missing {s}"),
        }
    }
}

impl From<LibraryError> for String {
    fn from(e: LibraryError) -> String {
        e.to_string()
    }
}

macro_rules! resolve {
    ($lib:ident; $ty:ident { $($name:ident),* $(,)? } $(, $rest:ident: $val:expr)*) => {{
        $ty {
            // SAFETY: each symbol is the FMI function of that name, whose C
            // signature the field's type spells out.
            $($name: unsafe {
                *$lib
                    .get(concat!(stringify!($name), "\0").as_bytes())
                    .map_err(|_| LibraryError::MissingSymbol(stringify!($name)))?
            },)*
            $($rest: $val,)*
        }
    }};
}

pub(crate) use resolve;

impl Fmu2Library {
    /// Loads a Co-Simulation binary and resolves all 34 functions.
    pub fn open(path: &Path) -> Result<Self, LibraryError> {
        Self::open_for(path, true, false)
    }

    /// Loads a binary and resolves the common functions plus those of Co-Simulation
    /// (`cs`) and Model Exchange (`me`).
    pub fn open_for(path: &Path, cs: bool, me: bool) -> Result<Self, LibraryError> {
        // SAFETY: see `missing_symbols`.
        let lib = unsafe { libloading::Library::new(path) }
            .map_err(|e| LibraryError::Load(with_sources(&e)))?;
        let cs = if cs {
            Some(resolve!(lib; CsFunctions {
                fmi2SetRealInputDerivatives, fmi2GetRealOutputDerivatives, fmi2DoStep,
                fmi2CancelStep, fmi2GetStatus, fmi2GetRealStatus, fmi2GetIntegerStatus,
                fmi2GetBooleanStatus, fmi2GetStringStatus,
            }))
        } else {
            None
        };
        let me = if me {
            Some(resolve!(lib; MeFunctions {
                fmi2EnterEventMode, fmi2NewDiscreteStates, fmi2EnterContinuousTimeMode,
                fmi2CompletedIntegratorStep, fmi2SetTime, fmi2SetContinuousStates,
                fmi2GetDerivatives, fmi2GetEventIndicators, fmi2GetContinuousStates,
                fmi2GetNominalsOfContinuousStates,
            }))
        } else {
            None
        };
        Ok(resolve!(lib; Fmu2Library {
            fmi2GetTypesPlatform, fmi2GetVersion, fmi2SetDebugLogging, fmi2Instantiate,
            fmi2FreeInstance, fmi2SetupExperiment, fmi2EnterInitializationMode,
            fmi2ExitInitializationMode, fmi2Terminate, fmi2Reset, fmi2GetReal, fmi2GetInteger,
            fmi2GetBoolean, fmi2GetString, fmi2SetReal, fmi2SetInteger, fmi2SetBoolean,
            fmi2SetString, fmi2GetFMUstate, fmi2SetFMUstate, fmi2FreeFMUstate,
            fmi2SerializedFMUstateSize, fmi2SerializeFMUstate, fmi2DeSerializeFMUstate,
            fmi2GetDirectionalDerivative,
        }, cs: cs, me: me, _lib: lib))
    }

    /// `fmi2GetVersion()`.
    pub fn version(&self) -> String {
        // SAFETY: returns a static C string per the standard.
        unsafe { cstr((self.fmi2GetVersion)()) }
    }
}

/// An error's message followed by its sources' (libloading's own says only "dlopen
/// failed"; the loader's reason is its source).
fn with_sources(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut cur = e.source();
    while let Some(c) = cur {
        s.push_str(&format!(": {c}"));
        cur = c.source();
    }
    s
}

pub(crate) fn cstr(p: *const c_char) -> String {
    if p.is_null() {
        String::new()
    } else {
        // SAFETY: a non-null FMI string is NUL-terminated.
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
    fn new() -> Arc<Self> {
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
    fn new(sink: Arc<LogSink>) -> Box<Self> {
        Box::new(LogEnv {
            deliver: deliver_log,
            sink,
        })
    }
    /// The `componentEnvironment` to hand the FMU with [`fmi2_logger`].
    fn as_environment(&self) -> fmi2ComponentEnvironment {
        self as *const LogEnv as *mut c_void
    }
}

/// The logger to put into `fmi2CallbackFunctions`, with a [`LogEnv`] as environment.
fn fmi2_logger() -> fmi2CallbackLogger {
    Some(spindle_fmi2_logger)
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
        let mut message = cstr(message);
        if truncated != 0 {
            // SAFETY: a constant of the C logger, no argument.
            let max = unsafe { spindle_fmi_log_max() };
            message.push_str(&format!(" … (message cut at {} bytes)", max - 1));
        }
        env.sink.push(LogMessage {
            instance: cstr(instance),
            // Taken as a plain int: an out-of-range status from a faulty FMU must not
            // become an invalid status.
            status: fmi2Status::from_c(status).unwrap_or(fmi2Status::fmi2Error),
            category: cstr(category),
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

/// An unpacked FMU: its directory, description and loaded binaries.
pub struct Fmu {
    /// The FMU file it came from (its path names it in every error).
    pub source: PathBuf,
    pub dir: PathBuf,
    pub description: ModelDescription,
    /// Where each scalar of `description` lives in an FMI 3.0 FMU (`None` for 2.0).
    pub layout3: Option<Arc<Layout3>>,
    /// The loaded binaries.
    pub binary: Binary,
    /// The private directory holding `dir`, when [`Fmu::load`] made it; instances keep
    /// it alive so their resources stay readable.
    temp: Option<Arc<TempDir>>,
}

/// The loaded binaries of an FMU, by FMI version.
pub enum Binary {
    Fmi2 {
        /// The binary of the Co-Simulation interface if the FMU has one, else of Model
        /// Exchange.
        library: Arc<Fmu2Library>,
        /// The Model Exchange binary when its model identifier differs from the
        /// Co-Simulation one (usually both are the same file, and this is `None`).
        me_library: Option<Arc<Fmu2Library>>,
    },
    Fmi3 {
        library: Arc<Fmu3Library>,
        me_library: Option<Arc<Fmu3Library>>,
    },
}

impl Fmu {
    /// The FMI 2.0 binary (of Co-Simulation if the FMU has it), `None` for FMI 3.0.
    pub fn library(&self) -> Option<&Arc<Fmu2Library>> {
        match &self.binary {
            Binary::Fmi2 { library, .. } => Some(library),
            Binary::Fmi3 { .. } => None,
        }
    }

    /// A handle that keeps the unpacked directory in place (when [`Fmu::load`] made
    /// it), for an instance of the FMU that lives elsewhere (another process).
    pub fn keep_unpacked(&self) -> Option<Arc<TempDir>> {
        self.temp.clone()
    }
}

/// Live instances per FMU (model identifier and GUID), for
/// `canBeInstantiatedOnlyOncePerProcess`.
static LIVE_INSTANCES: Mutex<Option<HashMap<String, usize>>> = Mutex::new(None);

fn live_instances<R>(f: impl FnOnce(&mut HashMap<String, usize>) -> R) -> R {
    let mut guard = LIVE_INSTANCES
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    f(guard.get_or_insert_with(HashMap::new))
}

/// Reads and checks `modelDescription.xml` of an FMU file without unpacking the rest
/// or loading its binary (what `spindle fmu info` shows).
pub fn read_description(fmu: &Path) -> Result<ModelDescription, FmuError> {
    let bytes = crate::archive::read_entry(fmu, "modelDescription.xml").map_err(|e| {
        let kind = if fmu.is_file() {
            FmuErrorKind::NoDescription(e.to_string())
        } else {
            FmuErrorKind::Archive(ArchiveError {
                entry: None,
                reason: format!("cannot open: {e}"),
            })
        };
        fmu_error(fmu, kind)
    })?;
    parse_description(fmu, &bytes).map(|(md, _)| md)
}

/// [`read_description`] with, for an FMI 3.0 FMU, where each scalar lives in it.
pub fn read_description_with_layout(
    fmu: &Path,
) -> Result<(ModelDescription, Option<Layout3>), FmuError> {
    let bytes = crate::archive::read_entry(fmu, "modelDescription.xml")
        .map_err(|e| fmu_error(fmu, FmuErrorKind::NoDescription(e.to_string())))?;
    parse_description(fmu, &bytes)
}

/// Reads a description of either version: FMI 3.0 ones come with their [`Layout3`].
fn parse_description(
    fmu: &Path,
    bytes: &[u8],
) -> Result<(ModelDescription, Option<Layout3>), FmuError> {
    let text = std::str::from_utf8(bytes)
        .map_err(|e| fmu_error(fmu, FmuErrorKind::Description(format!("not UTF-8: {e}"))))?;
    let version = crate::description3::fmi_version(text)
        .map_err(|e| fmu_error(fmu, FmuErrorKind::Description(e.0)))?;
    let (md, layout) = if version == "2.0" || version.starts_with("2.0.") {
        let md = ModelDescription::from_xml(text)
            .map_err(|e| fmu_error(fmu, FmuErrorKind::Description(e.0)))?;
        (md, None)
    } else if version.starts_with("3.") {
        let (md, layout) = crate::description3::from_xml3(text)
            .map_err(|e| fmu_error(fmu, FmuErrorKind::Description(e.0)))?;
        (md, Some(layout))
    } else {
        return Err(fmu_error(fmu, FmuErrorKind::UnsupportedVersion(version)));
    };
    if md.co_simulation.is_none() && md.model_exchange.is_none() {
        let kind = if layout.as_ref().is_some_and(|l| l.scheduled_execution) {
            FmuErrorKind::Unsupported(
                "the FMU offers only Scheduled Execution; Spindle runs FMI 3.0 Co-Simulation and Model Exchange"
                    .to_string(),
            )
        } else {
            FmuErrorKind::Description("declares neither CoSimulation nor ModelExchange".to_string())
        };
        return Err(fmu_error(fmu, kind));
    }
    md.check_references()
        .map_err(|e| fmu_error(fmu, FmuErrorKind::Description(e)))?;
    Ok((md, layout))
}

/// Refuses the FMI 3.0 features this importer does not implement.
fn refuse_unsupported(fmu: &Path, layout: &Layout3) -> Result<(), FmuError> {
    if !layout.clocks.is_empty() {
        return Err(fmu_error(
            fmu,
            FmuErrorKind::Unsupported(format!(
                "the FMU has clocks ({}); Spindle imports FMI 3.0 FMUs without clocks",
                layout.clocks.join(", ")
            )),
        ));
    }
    Ok(())
}

impl Fmu {
    /// Unpacks `fmu` into a private temporary directory (removed when the FMU and all
    /// its instances are dropped), checks its description and loads its binaries.
    pub fn load(fmu: &Path) -> Result<Self, FmuError> {
        let temp = TempDir::new("spindle-fmu").map_err(|e| {
            fmu_error(
                fmu,
                FmuErrorKind::Archive(ArchiveError {
                    entry: None,
                    reason: format!("cannot create a temporary directory: {e}"),
                }),
            )
        })?;
        crate::archive::extract(fmu, temp.path(), &Limits::default())
            .map_err(|e| fmu_error(fmu, FmuErrorKind::Archive(e)))?;
        let dir = temp.path().to_path_buf();
        let mut f = Self::open_unpacked(fmu, &dir)?;
        f.temp = Some(Arc::new(temp));
        Ok(f)
    }

    /// Unpacks `fmu` into `dir` (with the same checks as [`Fmu::load`]) and loads it;
    /// `dir` is left in place.
    pub fn open(fmu: &Path, dir: &Path) -> Result<Self, FmuError> {
        crate::archive::extract(fmu, dir, &Limits::default())
            .map_err(|e| fmu_error(fmu, FmuErrorKind::Archive(e)))?;
        Self::open_unpacked(fmu, dir)
    }

    /// Loads an already unpacked FMU.
    pub fn open_dir(dir: &Path) -> Result<Self, FmuError> {
        Self::open_unpacked(dir, dir)
    }

    fn open_unpacked(fmu: &Path, dir: &Path) -> Result<Self, FmuError> {
        let bytes = std::fs::read(dir.join("modelDescription.xml"))
            .map_err(|e| fmu_error(fmu, FmuErrorKind::NoDescription(e.to_string())))?;
        let (description, layout) = parse_description(fmu, &bytes)?;
        if let Some(layout) = &layout {
            refuse_unsupported(fmu, layout)?;
        }
        let cs_id = description
            .co_simulation
            .as_ref()
            .map(|c| c.model_identifier.clone());
        let me_id = description
            .model_exchange
            .as_ref()
            .map(|m| m.model_identifier.clone());
        let platform = if layout.is_some() {
            crate::import3::PLATFORM3
        } else {
            crate::PLATFORM
        };
        // (binary path inside the FMU, path on disk) of a model identifier.
        let binary_of = |id: &str| -> Result<(String, PathBuf), FmuError> {
            let rel = format!("binaries/{platform}/{id}.{}", crate::LIB_EXTENSION);
            let so = dir.join(&rel);
            if so.is_file() {
                Ok((rel, so))
            } else {
                Err(fmu_error(fmu, FmuErrorKind::MissingBinary(rel)))
            }
        };
        let library_error = |rel: &str, e: LibraryError| {
            let kind = match e {
                LibraryError::Load(reason) => FmuErrorKind::LoadBinary {
                    binary: rel.to_string(),
                    reason,
                },
                LibraryError::MissingSymbol(symbol) => FmuErrorKind::MissingSymbol {
                    binary: rel.to_string(),
                    symbol,
                },
            };
            fmu_error(fmu, kind)
        };
        // Which binaries to open, and for which interfaces: (id, cs, me).
        let shared = cs_id.is_some() && cs_id == me_id;
        let (first, second) = match (&cs_id, &me_id) {
            (Some(cs), _) if shared => ((cs.clone(), true, true), None),
            (Some(cs), Some(me)) => ((cs.clone(), true, false), Some((me.clone(), false, true))),
            (Some(cs), None) => ((cs.clone(), true, false), None),
            (None, Some(me)) => ((me.clone(), false, true), None),
            (None, None) => unreachable!("parse_description requires an interface"),
        };
        let binary = if layout.is_some() {
            let open = |(id, cs, me): (String, bool, bool)| -> Result<Arc<Fmu3Library>, FmuError> {
                let (rel, so) = binary_of(&id)?;
                Fmu3Library::open_for(&so, cs, me)
                    .map(Arc::new)
                    .map_err(|e| library_error(&rel, e))
            };
            Binary::Fmi3 {
                library: open(first)?,
                me_library: second.map(open).transpose()?,
            }
        } else {
            let open = |(id, cs, me): (String, bool, bool)| -> Result<Arc<Fmu2Library>, FmuError> {
                let (rel, so) = binary_of(&id)?;
                Fmu2Library::open_for(&so, cs, me)
                    .map(Arc::new)
                    .map_err(|e| library_error(&rel, e))
            };
            Binary::Fmi2 {
                library: open(first)?,
                me_library: second.map(open).transpose()?,
            }
        };
        Ok(Self {
            source: fmu.to_path_buf(),
            dir: dir.to_path_buf(),
            description,
            layout3: layout.map(Arc::new),
            binary,
            temp: None,
        })
    }

    /// The interfaces the FMU offers.
    pub fn interfaces(&self) -> Vec<Interface> {
        let mut v = Vec::new();
        if self.description.co_simulation.is_some() {
            v.push(Interface::CoSimulation);
        }
        if self.description.model_exchange.is_some() {
            v.push(Interface::ModelExchange);
        }
        v
    }

    /// The value reference of a variable by name.
    pub fn vr(&self, name: &str) -> Option<fmi2ValueReference> {
        self.description.variable(name).map(|v| v.value_reference)
    }

    /// `file:///…/resources` of this unpacked FMU.
    pub fn resource_uri(&self) -> String {
        crate::uri::path_to_file_uri(&self.dir.join("resources"))
    }

    fn only_once(&self, interface: Interface) -> bool {
        match interface {
            Interface::CoSimulation => self
                .description
                .co_simulation
                .as_ref()
                .is_some_and(|c| c.can_be_instantiated_only_once_per_process),
            Interface::ModelExchange => self
                .description
                .model_exchange
                .as_ref()
                .is_some_and(|m| m.can_be_instantiated_only_once_per_process),
        }
    }

    /// Creates a Co-Simulation instance.
    pub fn instantiate(&self, name: &str, logging_on: bool) -> Result<Slave, FmuError> {
        self.instantiate_as(name, Interface::CoSimulation, logging_on)
    }

    /// Creates an instance for `interface`. Its log messages are kept for error reports
    /// and, after [`Slave::echo_log`], also printed to standard error.
    pub fn instantiate_as(
        &self,
        name: &str,
        interface: Interface,
        logging_on: bool,
    ) -> Result<Slave, FmuError> {
        let err = |kind| fmu_error(&self.source, kind);
        if !self.interfaces().contains(&interface) {
            return Err(err(FmuErrorKind::NoInterface(interface)));
        }
        let key = format!(
            "{}\u{0}{}",
            self.description.model_name, self.description.guid
        );
        let counted = self.only_once(interface);
        if counted {
            let refused = live_instances(|live| {
                let n = live.entry(key.clone()).or_insert(0);
                if *n > 0 {
                    true
                } else {
                    *n += 1;
                    false
                }
            });
            if refused {
                return Err(err(FmuErrorKind::OnlyOncePerProcess));
            }
        }
        let release = |counted: bool| {
            if counted {
                live_instances(|live| {
                    if let Some(n) = live.get_mut(&key) {
                        *n = n.saturating_sub(1);
                    }
                });
            }
        };
        let c_args = (|| {
            Ok::<_, FmuError>((
                CString::new(name).map_err(|_| {
                    err(FmuErrorKind::Argument("instance name contains NUL".into()))
                })?,
                CString::new(self.description.guid.clone())
                    .map_err(|_| err(FmuErrorKind::Argument("GUID contains NUL".into())))?,
                CString::new(self.resource_uri())
                    .map_err(|_| err(FmuErrorKind::Argument("path contains NUL".into())))?,
            ))
        })();
        let (cname, guid, uri) = match c_args {
            Ok(a) => a,
            Err(e) => {
                release(counted);
                return Err(e);
            }
        };
        let log = LogSink::new();
        let lib = match &self.binary {
            Binary::Fmi2 {
                library,
                me_library,
            } => match interface {
                Interface::ModelExchange => me_library.as_ref().unwrap_or(library),
                Interface::CoSimulation => library,
            }
            .clone(),
            Binary::Fmi3 {
                library,
                me_library,
            } => {
                let library = match interface {
                    Interface::ModelExchange => me_library.as_ref().unwrap_or(library),
                    Interface::CoSimulation => library,
                };
                let layout = self.layout3.clone().unwrap_or_default();
                return crate::import3::instantiate(crate::import3::Instantiation {
                    lib: library.clone(),
                    layout,
                    name,
                    token: &guid,
                    resources: &self.dir.join("resources"),
                    interface,
                    logging_on,
                    log,
                    once_key: counted.then_some(key.clone()),
                    temp: self.temp.clone(),
                })
                .map(Slave::Fmi3)
                .map_err(|messages| {
                    release(counted);
                    err(FmuErrorKind::Instantiate {
                        instance: name.to_string(),
                        messages,
                    })
                });
            }
        };
        let log_env = LogEnv::new(log.clone());
        let callbacks = Box::new(fmi2CallbackFunctions {
            logger: fmi2_logger(),
            allocateMemory: Some(libc_calloc),
            freeMemory: Some(libc_free),
            stepFinished: None,
            componentEnvironment: log_env.as_environment(),
        });
        // SAFETY: every pointer is valid for the call; the callbacks and the log sink
        // outlive the instance (both are owned by the returned `Slave`).
        let c = unsafe {
            (lib.fmi2Instantiate)(
                cname.as_ptr(),
                interface.fmi2_type(),
                guid.as_ptr(),
                uri.as_ptr(),
                &*callbacks,
                fmi2False,
                fmi2Boolean::from(logging_on),
            )
        };
        if c.is_null() {
            release(counted);
            let messages = log
                .kept
                .lock()
                .map(|v| v.iter().cloned().collect())
                .unwrap_or_default();
            return Err(err(FmuErrorKind::Instantiate {
                instance: name.to_string(),
                messages,
            }));
        }
        Ok(Slave::Fmi2(Slave2 {
            lib,
            c,
            interface,
            name: name.to_string(),
            time: std::cell::Cell::new(None),
            once_key: counted.then_some(key),
            _callbacks: callbacks,
            _log_env: log_env,
            log,
            saved: std::cell::Cell::new(std::ptr::null_mut()),
            scratch_real: Default::default(),
            scratch_int: Default::default(),
            _temp: self.temp.clone(),
        }))
    }
}

/// One instance of an imported FMU. Statuses are returned as they are; helpers turn
/// anything worse than a warning into a [`CallError`] carrying the logged messages and
/// the last time the instance was given (`fmi2SetupExperiment`, `fmi2DoStep`,
/// `fmi2SetTime`).
pub struct Slave2 {
    lib: Arc<Fmu2Library>,
    c: fmi2Component,
    interface: Interface,
    name: String,
    time: std::cell::Cell<Option<f64>>,
    once_key: Option<String>,
    _callbacks: Box<fmi2CallbackFunctions>,
    /// The logger's environment, at a fixed address for as long as the instance lives.
    _log_env: Box<LogEnv>,
    log: Arc<LogSink>,
    /// The state kept by [`Slave2::save_state`] (null when none), freed on drop.
    saved: std::cell::Cell<fmi2FMUstate>,
    /// The guarded buffers the FMU fills (see [`Slave2::guarded`]).
    scratch_real: std::cell::RefCell<Vec<f64>>,
    scratch_int: std::cell::RefCell<Vec<i32>>,
    _temp: Option<Arc<TempDir>>,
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
        self.log
            .echo
            .store(on, std::sync::atomic::Ordering::Relaxed);
    }
    /// Hand every message the FMU logs from now on to `forward` instead of keeping it.
    pub fn forward_log(&self, forward: LogForwarder) {
        if let Ok(mut f) = self.log.forward.lock() {
            *f = Some(forward);
        }
    }
    /// Messages logged so far (and clears them).
    pub fn take_log(&self) -> Vec<LogMessage> {
        self.log
            .kept
            .lock()
            .map(|mut v| v.drain(..).collect())
            .unwrap_or_default()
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

/// One instance of the FMU counted under `key` is gone.
pub(crate) fn release_instance(key: &str) {
    live_instances(|live| {
        if let Some(n) = live.get_mut(key) {
            *n = n.saturating_sub(1);
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;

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
