//! Loading a model: text → parse → elaborate → built [`System`], plus everything the
//! CLI, the analyses and the FMU runtime need to know about it.
//! This is the one path from text to equations.

use std::path::{Path, PathBuf};

use spindle_components::System;

pub use crate::lang::diagnostics::Diagnostics;

/// The default run, from `annotation(experiment(...))` (fallbacks: 0, 1, stop/500, 1e-6).
#[derive(Clone, Debug, PartialEq)]
pub struct Experiment {
    pub start: f64,
    pub stop: f64,
    pub interval: f64,
    pub tolerance: f64,
}

/// A parameter override from the command line or an FMU: `name` is a dotted path
/// (`rotor.m`, or a top-level model parameter `rpm`), `expr` an expression in the model
/// language that may use unit constants (`20*lb`).
#[derive(Clone, Debug, PartialEq)]
pub struct Override {
    pub name: String,
    pub expr: String,
}

/// One model file read while loading (the main file and every file it uses), so that
/// an FMU can carry them all in `resources/`.
#[derive(Clone, Debug, PartialEq)]
pub struct SourceFile {
    pub path: PathBuf,
    pub text: String,
}

/// A top-level model parameter after evaluation.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelParameter {
    pub name: String,
    pub value: spindle_components::ParamValue,
    pub unit: String,
    pub description: String,
}

/// A loaded, elaborated and built model.
pub struct Model {
    pub name: String,
    pub description: String,
    pub system: System,
    pub experiment: Experiment,
    /// Top-level `parameter` declarations of the main model, evaluated.
    pub parameters: Vec<ModelParameter>,
    pub sources: Vec<SourceFile>,
}

/// Loads and builds the model in `path` with overrides applied.
pub fn load_file(path: &Path, overrides: &[Override]) -> Result<Model, Diagnostics> {
    let _ = (path, overrides);
    todo!("language helper")
}

/// Loads from text; `file_name` is used in diagnostics, `search_dir` to find other
/// models used as components.
pub fn load_str(
    file_name: &str,
    text: &str,
    search_dir: Option<&Path>,
    overrides: &[Override],
) -> Result<Model, Diagnostics> {
    let _ = (file_name, text, search_dir, overrides);
    todo!("language helper")
}
