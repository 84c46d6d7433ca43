//! The generic FMU runtime. This library, built as a cdylib, is the
//! `binaries/linux64/<modelIdentifier>.so` of every FMU that `spindle export` writes:
//! at `fmi2Instantiate` it reads `resources/spindle.json` and the model text next to
//! it, builds the same system as `spindle simulate` (through `model::load_file`), and
//! drives it with `spindle_components::Simulation`, one exact stop per `fmi2DoStep`.
//!
//! - [`layout`]: which variables the FMU has (names, value references) and its
//!   `modelDescription.xml`, shared by the exporter and the runtime;
//! - [`manifest`]: `resources/spindle.json`;
//! - `backend`: what the state machine drives (the real model, or a built-in test model);
//! - `instance`: the Co-Simulation state machine, logging, FMU states;
//! - `ffi`: the 34 `extern "C"` entry points.

pub mod backend;
pub mod bytes;
pub mod ffi;
pub mod instance;
pub mod layout;
pub mod manifest;
pub mod run;
pub mod runtime;

#[cfg(test)]
mod tests;
