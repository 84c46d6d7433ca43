//! `spindle linearize` (being written).

use super::CliError;

#[derive(clap::Args, Debug)]
pub struct LinearizeArgs {
    /// Model file (.mo).
    pub file: std::path::PathBuf,
}

pub fn run(_a: LinearizeArgs) -> Result<(), CliError> {
    Err(CliError::Model("linearize: not implemented yet".into()))
}
