//! `spindle-components`: causal blocks with units, the block library, the [`Assembly`]
//! that wires blocks into one DAE system for `spindle-solver`, the [`Simulation`] driver
//! and the [`TestBench`] for unit-testing one block in isolation.
//!
//! Knows nothing of model text (that is the root crate) nor of FMI.

pub mod assembly;
pub mod block;
pub mod library;
pub mod params;
pub mod simulation;
pub mod testbench;
pub mod units;

pub mod bearings;
pub mod electrical;
pub mod rotors;
pub mod sensors;
pub mod signals;
pub mod vehicle;

pub use assembly::{Assembly, AssemblyError, ParamInfo, PortRef, System, VariableInfo};
pub use block::{Block, BlockJacobian, BlockType, Feedthrough, PortSpec, StateSpec};
pub use params::{ParamKind, ParamSpec, ParamValue, Params};
pub use simulation::{EventRecord, SimError, Simulation, SimulationSnapshot, TimeSeries};
pub use testbench::{BenchError, Complex, Linearization, Signal, TestBench};
pub use units::Dimension;
