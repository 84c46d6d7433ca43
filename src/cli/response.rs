//! `spindle response` (being written).

use super::CliError;

#[derive(clap::Args, Debug)]
pub struct ResponseArgs {
    /// Model file (.mo).
    pub file: std::path::PathBuf,
}

pub fn run(_a: ResponseArgs) -> Result<(), CliError> {
    Err(CliError::Model("response: not implemented yet".into()))
}
