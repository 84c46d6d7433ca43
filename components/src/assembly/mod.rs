//! The `Assembly`: block instances wired output → input, built into one [`System`]
//! that `spindle-solver` integrates.
//!
//! CONTRACT (shared by the netlist elaborator, the FMU runtime, the analyses and the
//! TestBench — change it only together with them):
//! - every signal is an SI scalar; a vector port of size k is k scalar slots;
//! - an input slot has exactly one driver; an output slot may fan out;
//! - unconnected inputs take their declared default, or are an error;
//! - outputs are evaluated in feedthrough order *element by element*: the feedthrough
//!   graph's nodes are output elements, with an edge from an output element to every
//!   output element of another block that depends directly ([`Feedthrough`]) on the
//!   input it drives. A block whose outputs cannot all be computed at once (a body
//!   whose positions feed a force element whose force feeds the body's acceleration) is
//!   evaluated in several stages, each keeping the outputs that are final there;
//! - algebraic loops (strongly connected components of that element graph) are torn:
//!   the torn input slots become algebraic unknowns of the DAE (mass-matrix row 0,
//!   residual `z − value`), solved by the integrator's Newton iteration, never rejected;
//! - the DAE unknowns are `[block states in block order…, tear variables…]`;
//! - top-level inputs are externally set values (FMU inputs); top-level outputs are
//!   sinks reading one signal each.
//!
//! Details of this implementation (safe to rely on):
//! - `connect` accepts either orientation (`connect(b.u, a.y)` is `connect(a.y, b.u)`),
//!   checks everything at once and changes nothing when it returns an error; `build`
//!   then reports every remaining problem (unconnected inputs, …) together;
//! - a port unit `""` ([`crate::units::ANY`]) is unspecified and connects to any unit;
//! - one tear variable per torn *driver* scalar (an output element feeding back into an
//!   earlier block of its loop); it is named after that output in `unknown_names`;
//! - the signal vector is `[top-level inputs…, block outputs…, defaults…, tears…]`;
//!   evaluation order and every slot index are fixed at build time, `rhs` allocates
//!   nothing.

// Errors name the ports involved and are built once per failed call; boxing them would
// make every match on them clumsier for no measurable gain.
#![allow(clippy::result_large_err)]

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::fmt;
use std::sync::Arc;

use spindle_solver::{DaeSystem, JacobianSink, MassMatrix, SparsityPattern};

use crate::block::{Block, BlockJacobian, BlockType, EventContinuity, Feedthrough};
use crate::library;
use crate::params::{ParamKind, ParamValue};
use crate::units::{self, Dimension};

mod connect;
mod diagnostics;
mod events;
mod jacobian;
mod layout;
mod netlist;
mod open_loop;
mod parameters;
mod plan;
mod schedule;
mod system;
mod tears;

// The rooms share their crate-private items through the parent, so that each reads as
// one job without a long import list.
use events::*;
use jacobian::*;
use layout::*;
use netlist::*;
use plan::*;
use schedule::*;

pub use diagnostics::AssemblyError;
pub use events::EventEffect;
pub use jacobian::BLOCK_FD_MIN_ROW;
pub use netlist::Assembly;
pub use system::System;
pub(crate) use tears::solve_dense;

/// Reference to a port (or one element of it) of a block instance, or to a top-level
/// input/output (then `port` is `None`). `element` is 0-based; `None` means the whole port.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct PortRef {
    pub instance: String,
    pub port: Option<String>,
    pub element: Option<usize>,
}

impl PortRef {
    /// `instance.port` (whole port).
    pub fn new(instance: &str, port: &str) -> Self {
        Self {
            instance: instance.into(),
            port: Some(port.into()),
            element: None,
        }
    }
    /// `instance.port[element]`, 0-based.
    pub fn element(instance: &str, port: &str, element: usize) -> Self {
        Self {
            instance: instance.into(),
            port: Some(port.into()),
            element: Some(element),
        }
    }
    /// A top-level input or output of the assembly.
    pub fn top(name: &str) -> Self {
        Self {
            instance: name.into(),
            port: None,
            element: None,
        }
    }
}

impl fmt::Display for PortRef {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.instance)?;
        if let Some(p) = &self.port {
            write!(f, ".{p}")?;
        }
        if let Some(e) = self.element {
            write!(f, "[{}]", e + 1)?;
        }
        Ok(())
    }
}

/// A top-level parameter as listed by [`System::parameters`].
#[derive(Clone, Debug, PartialEq)]
pub struct ParamInfo {
    /// Dotted path `instance.parameter`.
    pub path: String,
    pub value: ParamValue,
    pub unit: String,
    pub description: String,
    pub tunable: bool,
    /// The block can be rebuilt with a new value ([`System::set_parameter`]): a
    /// library block. Other blocks (compiled equations, FMUs) take their values from
    /// the model that made them.
    pub settable: bool,
}

/// A named scalar variable of the built system (state, block output, top-level input
/// or output) with its unit and description, for result columns and FMU variables.
#[derive(Clone, Debug, PartialEq)]
pub struct VariableInfo {
    /// `instance.port` for scalar ports, `instance.port[i]` (1-based) for vector
    /// elements, `instance.stateName` for states, the bare name for top-level I/O.
    pub name: String,
    pub unit: String,
    pub description: String,
}

/// An opaque label a caller attaches to an instance, a top-level port, a junction or a
/// connection; every error about that item comes back with it (the netlist language
/// passes an index of a source span, and so points at the statement).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Tag(pub u64);

/// An error with the tag of the item it is about and, where there is one, the tag of a
/// second item involved (the first driver of an input that got two).
#[derive(Clone, Debug, PartialEq)]
pub struct Located {
    pub error: AssemblyError,
    pub tag: Option<Tag>,
    pub related: Option<Tag>,
}

impl fmt::Display for Located {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.error.fmt(f)
    }
}
