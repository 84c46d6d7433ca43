//! The generic FMU runtime. This library, built as a cdylib, is the
//! `binaries/linux64/<modelIdentifier>.so` of every FMU that `spindle export` writes:
//! at `fmi2Instantiate` it reads `resources/spindle.json` and the model text next to
//! it, builds the same system as `spindle simulate` (through `model::load_file`), and
//! drives it with `spindle_components::Simulation` (see `run` for how a step is taken),
//! or, for Model Exchange, evaluates it where the importer asks (`model_exchange`).
//!
//! - `layout`: which variables the FMU has (names, value references) and its
//!   `modelDescription.xml`, shared by the exporter and the runtime;
//! - `manifest`: `resources/spindle.json`;
//! - `check`: `spindle export --check`, the FMU checked as an importer would;
//! - `backend`: what the state machine drives (the real model, or a built-in test model);
//! - `run`: exact stops, and integrating ahead while the master only steps;
//! - `model_exchange`: the model evaluated at the importer's times and states (Model
//!   Exchange): algebraic loops solved in each evaluation, events classified;
//! - `instance`: the Co-Simulation and Model Exchange state machines, logging, FMU states;
//! - `bytes`: the exact binary encoding of FMU states;
//! - `ffi` (private): the 44 `unsafe extern "C"` entry points, reached only through
//!   the library's dynamic symbol table.

pub mod backend;
pub mod bytes;
pub mod check;
mod ffi;
pub mod instance;
pub mod layout;
pub mod manifest;
pub mod model_exchange;
pub mod run;
pub mod runtime;

#[cfg(test)]
mod tests;
