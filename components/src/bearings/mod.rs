//! Bearing blocks: magnetic bearings (and, later, catcher and rolling-element bearings).

use crate::block::BlockType;

pub mod magnetic_bearing;

pub use magnetic_bearing::MagneticBearing;

/// The block types of this domain, for the library registry.
pub const TYPES: &[BlockType] = &[magnetic_bearing::TYPE];
