//! `spindle simulate` (being written).

use super::CliError;

#[derive(clap::Args, Debug)]
pub struct SimulateArgs {
    /// Model file (.mo).
    pub file: std::path::PathBuf,
}

pub fn run(_a: SimulateArgs) -> Result<(), CliError> {
    Err(CliError::Model("simulate: not implemented yet".into()))
}
