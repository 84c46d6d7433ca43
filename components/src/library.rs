//! The block library registry: every block type, by Modelica-style class name.
//! `spindle blocks` and `spindle doc` are generated from this, never from a copy.

use crate::block::BlockType;

/// All block types, grouped by domain module.
pub fn all() -> impl Iterator<Item = &'static BlockType> {
    [
        crate::signals::TYPES,
        crate::rotors::TYPES,
        crate::bearings::TYPES,
        crate::sensors::TYPES,
        crate::electrical::TYPES,
        crate::vehicle::TYPES,
    ]
    .into_iter()
    .flatten()
}

/// The block type with this exact class name.
pub fn find(name: &str) -> Option<&'static BlockType> {
    all().find(|t| t.name == name)
}
