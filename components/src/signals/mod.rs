//! signals blocks.

use crate::block::BlockType;

/// The block types of this domain, for the library registry.
pub const TYPES: &[BlockType] = &[];
