//! Sensor blocks: position sensors with bandwidth, runout and noise.

use crate::block::BlockType;

pub mod eddy_current;

pub use eddy_current::EddyCurrent;

/// The block types of this domain, for the library registry.
pub const TYPES: &[BlockType] = &[eddy_current::TYPE];
