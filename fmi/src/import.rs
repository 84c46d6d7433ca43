//! Importing an FMI 2.0 or 3.0 FMU (Co-Simulation and Model Exchange): unpack it safely
//! into a private temporary directory, read and check its description, load its binary
//! with libloading and drive instances of it (FMI 3.0 instances in [`crate::import3`]).
//!
//! - [`Fmu::load`] is the one way in for a user's file: every failure is an
//!   [`FmuError`] naming the file (and the archive entry, the missing symbol, the
//!   unsupported version…), never a panic.
//! - `library`: loading a binary, the step both versions share; [`Fmu2Library`] holds
//!   the 25 common entry points, the 9 Co-Simulation ones when the FMU declares
//!   `CoSimulation` and the 10 Model Exchange ones when it declares `ModelExchange`.
//! - `callbacks`: what an instance is given to call back — the logger (a C shim that
//!   formats the FMU's printf-style messages) and the memory functions.
//! - [`Slave`] is one instance of either version ([`Slave2`] or
//!   [`crate::import3::Slave3`]): every call checks the status, and anything worse than
//!   a warning is a [`CallError`] with the function, the status, the simulation time
//!   and the messages the FMU logged.

mod callbacks;
mod errors;
mod library;
mod slave2;

use std::collections::HashMap;
use std::ffi::CString;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

pub(crate) use callbacks::{cstr, LogEnv, LogSink};
pub use callbacks::{LogForwarder, LogMessage, LOG_KEPT};
pub(crate) use errors::fmu_error;
pub use errors::{CallError, FmuError, FmuErrorKind};
pub(crate) use library::{load_library, open_binaries, resolve};
pub use library::{missing_symbols, CsFunctions, Fmu2Library, LibraryError, MeFunctions};
pub(crate) use slave2::GUARD;
pub use slave2::{EventInfo, Slave2, StepRequest, MAX_SERIALIZED_STATE};

use crate::archive::{ArchiveError, Limits};
use crate::description::ModelDescription;
use crate::description3::Layout3;
use crate::import3::{Fmu3Library, PLATFORM3};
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
        let (cs_id, me_id) = (cs_id.as_deref(), me_id.as_deref());
        let binary = if layout.is_some() {
            let (library, me_library) =
                open_binaries(fmu, dir, PLATFORM3, cs_id, me_id, Fmu3Library::open_for)?;
            Binary::Fmi3 {
                library,
                me_library,
            }
        } else {
            let (library, me_library) = open_binaries(
                fmu,
                dir,
                crate::PLATFORM,
                cs_id,
                me_id,
                Fmu2Library::open_for,
            )?;
            Binary::Fmi2 {
                library,
                me_library,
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
        let callbacks = callbacks::fmi2_callbacks(&log_env);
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

/// One instance of the FMU counted under `key` is gone.
pub(crate) fn release_instance(key: &str) {
    live_instances(|live| {
        if let Some(n) = live.get_mut(key) {
            *n = n.saturating_sub(1);
        }
    });
}
