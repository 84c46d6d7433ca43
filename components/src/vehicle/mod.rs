//! Vehicle blocks: the vehicle body (frame) and, with the same ground-frame port
//! convention as the 3-D rotors, its support and road inputs.

use crate::block::BlockType;

pub mod frame;
pub mod quarter_car;
pub mod road_iso8608;
pub mod tyre;

pub use frame::Frame;
pub use quarter_car::QuarterCar;
pub use road_iso8608::RoadIso8608;
pub use tyre::Tyre;

/// The block types of this domain, for the library registry.
pub const TYPES: &[BlockType] = &[
    frame::TYPE,
    road_iso8608::TYPE,
    quarter_car::TYPE,
    tyre::TYPE,
];
