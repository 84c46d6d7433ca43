//! The netlist language: a syntactic subset of Modelica (see `docs/language.md`).
//!
//! text ──[`lexer`]──► tokens ──[`parser`]──► [`ast`] ──[`elaborate`]──► [`elaborate::FlatModel`]
//! ──[`build`]──► `spindle_components::System`.

pub mod ast;
pub mod diagnostics;
pub mod lexer;
pub mod parser;
pub mod source;
