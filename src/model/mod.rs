//! Loading a model: text → parse → elaborate → built [`System`], plus everything the
//! CLI, the analyses and the FMU runtime need to know about it.
//! This is the one path from text to equations.

mod parametric;

use std::path::{Path, PathBuf};

use spindle_components::System;

pub use crate::lang::diagnostics::Diagnostics;
pub use parametric::{LazyModel, ParametricModel};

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
    /// Parameters computed from the top-level ones (model-level names and block
    /// `instance.parameter` paths), re-evaluated whenever those change.
    pub calculated: std::collections::BTreeSet<String>,
    /// The top-level parameters declared `Integer` (their values are whole numbers;
    /// an FMU exports them as integer variables).
    pub integer_parameters: std::collections::BTreeSet<String>,
    pub sources: Vec<SourceFile>,
}

/// Loads and builds the model in `path` with overrides applied. Models used as
/// components are looked for in the same file and as `<Name>.mo` next to it. To build
/// the same model for many parameter sets, load a [`ParametricModel`] once instead.
pub fn load_file(path: &Path, overrides: &[Override]) -> Result<Model, Diagnostics> {
    ParametricModel::load(path)?.instantiate(overrides)
}

/// Loads from text; `file_name` is used in diagnostics, `search_dir` to find other
/// models used as components.
pub fn load_str(
    file_name: &str,
    text: &str,
    search_dir: Option<&Path>,
    overrides: &[Override],
) -> Result<Model, Diagnostics> {
    ParametricModel::from_text(file_name, text, search_dir)?.instantiate(overrides)
}

/// Reads a model file for the loader (`None`: it cannot be read).
pub fn read_model_file(path: &Path) -> Option<String> {
    std::fs::read_to_string(path).ok()
}

impl Model {
    /// Assembles a [`Model`] from an elaborated model and its built system.
    pub fn from_parts(flat: crate::lang::FlatModel, system: System) -> Model {
        let sources = flat
            .sources
            .files
            .iter()
            .enumerate()
            .filter(|(i, f)| *i == 0 || f.path.is_some())
            .map(|(_, f)| SourceFile {
                path: f.path.clone().unwrap_or_else(|| PathBuf::from(&f.name)),
                text: f.text.clone(),
            })
            .collect();
        Model {
            name: flat.name,
            description: flat.description,
            system,
            experiment: flat.experiment,
            parameters: flat.parameters,
            calculated: flat.calculated,
            integer_parameters: Default::default(),
            sources,
        }
    }
}

impl Override {
    /// Parses `name=value` (as given to `-p`); the value is a quantity as the command
    /// line reads them everywhere (`20mm` is `20*(mm)`, [`crate::quantity`]).
    pub fn parse(s: &str) -> Result<Override, String> {
        match s.split_once('=') {
            Some((n, e)) if !n.trim().is_empty() && !e.trim().is_empty() => Ok(Override {
                name: n.trim().to_string(),
                expr: crate::quantity::expression_text(e),
            }),
            _ => Err(format!(
                "expected `name=value` (e.g. `-p rpm=30000`), got `{s}`"
            )),
        }
    }
}
