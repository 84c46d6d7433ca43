//! `spindle`: the netlist language, model loading, analyses, the command line and the
//! generic FMU runtime (this library is also built as the cdylib that every exported
//! FMU carries as `binaries/linux64/<modelIdentifier>.so`).

pub mod analysis;
pub mod cli;
pub mod export;
pub mod fmu;
pub mod fmu_import;
pub mod lang;
pub mod model;
pub mod plot;
pub mod quantity;
pub mod report;
pub mod result_file;
pub mod ssp;
pub mod study;
pub mod variable_selection;
pub mod xcheck;
