//! `spindle export` (being written).

use super::CliError;

#[derive(clap::Args, Debug)]
pub struct ExportArgs {
    /// Model file (.mo).
    pub file: std::path::PathBuf,
}

pub fn run(_a: ExportArgs) -> Result<(), CliError> {
    Err(CliError::Model("export: not implemented yet".into()))
}
