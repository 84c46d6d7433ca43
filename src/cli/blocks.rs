//! `spindle blocks` (being written).

use super::CliError;

#[derive(clap::Args, Debug)]
pub struct BlocksArgs {}

#[derive(clap::Args, Debug)]
pub struct DocArgs {
    /// Block class name, e.g. Blocks.Continuous.FirstOrder.
    pub block: String,
}

pub fn run_blocks(_a: BlocksArgs) -> Result<(), CliError> {
    Err(CliError::Model("blocks: not implemented yet".into()))
}

pub fn run_doc(_a: DocArgs) -> Result<(), CliError> {
    Err(CliError::Model("doc: not implemented yet".into()))
}
