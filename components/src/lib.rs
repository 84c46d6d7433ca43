//! `spindle-components`: causal blocks with units, the block library, the [`Assembly`]
//! that wires blocks into one DAE system for `spindle-solver`, the [`Simulation`] driver
//! and the [`TestBench`] for unit-testing one block in isolation.
//!
//! Knows nothing of model text (that is the root crate) nor of FMI.
//!
//! # Building and running a system in code
//!
//! ```
//! use std::collections::BTreeMap;
//! use spindle_components::{Assembly, ParamValue, PortRef, Simulation};
//! use spindle_solver::Options;
//!
//! let mut asm = Assembly::new();
//! asm.add_input("r", 1, "", "reference", 1.0)?;
//! asm.add_output("y", 1, "", "controlled output")?;
//! let k = BTreeMap::from([("k".to_string(), ParamValue::Real(4.0))]);
//! asm.add_from_library("error", "Blocks.Math.Feedback", BTreeMap::new()).unwrap();
//! asm.add_from_library("gain", "Blocks.Math.Gain", k).unwrap();
//! asm.connect(PortRef::top("r"), PortRef::new("error", "u1"))?;
//! asm.connect(PortRef::new("error", "y"), PortRef::new("gain", "u"))?;
//! asm.connect(PortRef::new("gain", "y"), PortRef::new("error", "u2"))?; // algebraic loop
//! asm.connect(PortRef::new("gain", "y"), PortRef::top("y"))?;
//! let system = asm.build().map_err(|e| e[0].clone())?;
//! assert_eq!(system.algebraic_loops().len(), 1);
//! let mut sim = Simulation::new(system, 0.0, Options::default())?;
//! sim.advance_to(1.0)?;
//! assert!((sim.outputs()[0] - 0.8).abs() < 1e-9); // k/(1+k)·r
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # Conventions
//!
//! - Every value is SI. A unit string `""` ([`units::ANY`]) means *unspecified* (the
//!   ports and gains of general signal blocks): it connects to any unit and is not
//!   dimension-checked; `"1"` means dimensionless and is checked.
//! - Variable names: `instance.port` (`instance.port[i]`, 1-based, for vector elements),
//!   `instance.state`, bare names for top-level inputs and outputs.
//! - Events: zero crossings ([`Block::zero_crossings`]) are located by the integrator's
//!   root finder; time events ([`Block::next_time_event`]) are landed on exactly, the
//!   blocks seeing the left limit there; both restart the integrator. [`Simulation::run`]
//!   records a sample just before and just after every event.
//! - Algebraic loops are torn, never rejected; see the CONTRACT in [`assembly`].

// No unsafe code here: the workspace's unsafe code is where it talks to C (FMI,
// signals), in spindle-fmi and the root crate.
#![forbid(unsafe_code)]

pub mod assembly;
pub mod block;
pub(crate) mod body;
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

pub use assembly::{
    Assembly, AssemblyError, EventEffect, ParamInfo, PortRef, System, VariableInfo,
};
pub use block::{
    Block, BlockClass, BlockJacobian, BlockType, EventContinuity, Feedthrough, Interface, PortSpec,
    SampledSubsystem, StateSpec, ZeroCrossingSpec,
};
pub use params::{Param, ParamError, ParamKind, ParamSet, ParamSpec, ParamValue, Params};
pub use simulation::{
    solver_options, EventRecord, SimError, Simulation, SimulationSnapshot, TimeSeries,
};
pub use testbench::{BenchError, Complex, Linearization, Signal, TestBench};
pub use units::Dimension;
