//! Electrical blocks: power amplifiers and coils (and, later, motors).

use crate::block::BlockType;

pub mod pwm_amplifier;

pub use pwm_amplifier::PwmAmplifier;

/// The block types of this domain, for the library registry.
pub const TYPES: &[BlockType] = &[pwm_amplifier::TYPE];
