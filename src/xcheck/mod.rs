//! `spindle xcheck`: the FMI cross-check of a folder of FMUs, laid out as the Modelica
//! Association's fmi-cross-check repository expects.

pub mod acceptance;
pub mod folder;
