//! Loading an FMU's binary: the dynamic library opened with libloading and its FMI 2.0
//! entry points resolved ([`Fmu2Library`]); the step both FMI versions share.

use std::fmt;
use std::os::raw::c_void;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::{cstr, fmu_error, FmuError, FmuErrorKind};
use crate::types::*;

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
    let lib = load_library(path).map_err(|e| format!("cannot load {}: {e}", path.display()))?;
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

/// Loads a shared library, with the loader's reason when it refuses.
pub(crate) fn load_library(path: &Path) -> Result<libloading::Library, LibraryError> {
    // SAFETY: loading a shared library runs its initialisers; the caller names the
    // binary of an FMU it is about to use anyway.
    unsafe { libloading::Library::new(path) }.map_err(|e| LibraryError::Load(with_sources(&e)))
}

/// The binary-loading step both FMI versions take: the binary of each model identifier
/// (`binaries/<platform>/<id>.<ext>` in the unpacked `dir`) opened with `open_for`,
/// which resolves that version's entry points for the interfaces it is asked for. One
/// binary when Co-Simulation and Model Exchange share their identifier (the usual
/// case), else the Co-Simulation one first and the Model Exchange one second. Errors
/// name the FMU file and the binary inside it.
pub(crate) fn open_binaries<L>(
    fmu: &Path,
    dir: &Path,
    platform: &str,
    cs_id: Option<&str>,
    me_id: Option<&str>,
    open_for: fn(&Path, bool, bool) -> Result<L, LibraryError>,
) -> Result<(Arc<L>, Option<Arc<L>>), FmuError> {
    // (model identifier, for Co-Simulation, for Model Exchange) of each binary.
    let (first, second) = match (cs_id, me_id) {
        (Some(cs), Some(me)) if cs == me => ((cs, true, true), None),
        (Some(cs), Some(me)) => ((cs, true, false), Some((me, false, true))),
        (Some(cs), None) => ((cs, true, false), None),
        (None, Some(me)) => ((me, false, true), None),
        (None, None) => {
            return Err(fmu_error(
                fmu,
                FmuErrorKind::Description("declares neither CoSimulation nor ModelExchange".into()),
            ))
        }
    };
    let open = |(id, cs, me): (&str, bool, bool)| -> Result<Arc<L>, FmuError> {
        let rel = format!("binaries/{platform}/{id}.{}", crate::LIB_EXTENSION);
        let so: PathBuf = dir.join(&rel);
        if !so.is_file() {
            return Err(fmu_error(fmu, FmuErrorKind::MissingBinary(rel)));
        }
        open_for(&so, cs, me).map(Arc::new).map_err(|e| {
            let kind = match e {
                LibraryError::Load(reason) => FmuErrorKind::LoadBinary {
                    binary: rel.clone(),
                    reason,
                },
                LibraryError::MissingSymbol(symbol) => FmuErrorKind::MissingSymbol {
                    binary: rel.clone(),
                    symbol,
                },
            };
            fmu_error(fmu, kind)
        })
    };
    Ok((open(first)?, second.map(open).transpose()?))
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
        let lib = load_library(path)?;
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
