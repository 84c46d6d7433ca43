//! System Structure and Parameterization (SSP 1.0 and 2.0): reading a package (`.ssp`
//! zip, or a bare `.ssd` next to its resources), running it as a netlist of FMU blocks,
//! and writing a netlist of FMU blocks as an SSP 1.0 package.
//!
//! - `package.rs`: the package on disk: a `.ssp` unpacked with the FMU import's archive
//!   checks, `source` URIs resolved inside it.
//! - `xml.rs`: the XML as a tree with namespaces by URI and line:column per element.
//! - `ssd.rs`: `SystemStructure.ssd` into [`Ssd`] (the supported subset; anything else
//!   refused by name at its position).
//! - `parameters.rs`: parameter sets (`ssv:ParameterSet`, inline or in `.ssv` files),
//!   parameter mappings (`ssm:ParameterMapping`) and units (`ssc:Unit`).
//! - `netlist.rs`: the checks across the system (connector names, directions, units),
//!   then the system as model text of `Fmi.CoSimulation`/`Fmi.ModelExchange` blocks,
//!   elaborated and built like any model file; its diagnostics are mapped back to the
//!   SSP file and position they come from.
//! - `writer.rs`: a model that is a netlist of FMU blocks as an SSP 1.0 package.

mod netlist;
mod package;
mod parameters;
mod ssd;
mod writer;
mod xml;

use std::fmt;

pub use netlist::{check, load, netlist_text, read, LoadError, Netlist, RunSettings};
pub use package::Package;
pub use parameters::{ParamValue, Parameter, Unit, BASE_UNITS};
pub use ssd::{
    Component, Connection, Connector, ConnectorKind, DefaultExperiment, SignalType, Ssd, System,
};
pub use writer::{export, ExportError, Exported};

/// Where something was written: a file inside the package (`SystemStructure.ssd`,
/// `resources/params.ssv`) and a 1-based line and column (0: the file as a whole).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Loc {
    pub file: String,
    pub line: usize,
    pub column: usize,
}

impl Loc {
    /// The file as a whole (no position in it).
    pub fn file(file: &str) -> Loc {
        Loc {
            file: file.to_string(),
            line: 0,
            column: 0,
        }
    }

    pub fn error(&self, message: impl Into<String>) -> SspError {
        SspError {
            loc: self.clone(),
            message: message.into(),
        }
    }
}

impl fmt::Display for Loc {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line == 0 {
            write!(f, "{}", self.file)
        } else {
            write!(f, "{}:{}:{}", self.file, self.line, self.column)
        }
    }
}

/// Why a package cannot be read or run, at the file and position concerned.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SspError {
    pub loc: Loc,
    pub message: String,
}

impl fmt::Display for SspError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.loc, self.message)
    }
}

impl std::error::Error for SspError {}

/// Whether a file is an SSP package or a bare system structure description (by extension).
pub fn is_ssp(path: &std::path::Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("ssp") || e.eq_ignore_ascii_case("ssd"))
}
