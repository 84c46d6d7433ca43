//! What can go wrong importing an FMU: with the file ([`FmuError`]) or in a call into
//! one of its instances ([`CallError`]).

use std::fmt;
use std::path::{Path, PathBuf};

use super::{Interface, LogMessage};
use crate::archive::ArchiveError;
use crate::types::fmi2Status;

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

pub(crate) fn fmu_error(fmu: &Path, kind: FmuErrorKind) -> FmuError {
    FmuError {
        fmu: fmu.to_path_buf(),
        kind,
    }
}
