//! `spindle check` (being written).

use super::CliError;

#[derive(clap::Args, Debug)]
pub struct CheckArgs {
    /// Model file (.mo).
    pub file: std::path::PathBuf,
}

pub fn run(_a: CheckArgs) -> Result<(), CliError> {
    Err(CliError::Model("check: not implemented yet".into()))
}
