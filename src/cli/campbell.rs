//! `spindle campbell` (being written).

use super::CliError;

#[derive(clap::Args, Debug)]
pub struct CampbellArgs {
    /// Model file (.mo).
    pub file: std::path::PathBuf,
}

pub fn run(_a: CampbellArgs) -> Result<(), CliError> {
    Err(CliError::Model("campbell: not implemented yet".into()))
}
