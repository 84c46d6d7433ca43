//! The `Assembly`: block instances wired output → input, built into one [`System`]
//! that `spindle-solver` integrates.
//!
//! CONTRACT (shared by the netlist elaborator, the FMU runtime, the analyses and the
//! TestBench — change it only together with them):
//! - every signal is an SI scalar; a vector port of size k is k scalar slots;
//! - an input slot has exactly one driver; an output slot may fan out;
//! - unconnected inputs take their declared default, or are an error;
//! - outputs are evaluated in feedthrough order; algebraic loops (strongly connected
//!   components of the feedthrough graph) are torn: the torn input slots become
//!   algebraic unknowns of the DAE (mass-matrix row 0, residual `z − value`), solved by
//!   the integrator's Newton iteration, never rejected;
//! - the DAE unknowns are `[block states in block order…, tear variables…]`;
//! - top-level inputs are externally set values (FMU inputs); top-level outputs are
//!   sinks reading one signal each.

use std::collections::BTreeMap;
use std::fmt;

use spindle_solver::{DaeSystem, JacobianSink, MassMatrix, SparsityPattern};

use crate::block::Block;
use crate::params::ParamValue;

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

/// What is wrong with an assembly. Each error carries the names involved so that the
/// netlist elaborator can point at the offending statement.
#[derive(Clone, Debug, PartialEq)]
pub enum AssemblyError {
    DuplicateName {
        name: String,
    },
    UnknownInstance {
        name: String,
        suggestion: Option<String>,
    },
    UnknownPort {
        instance: String,
        port: String,
        suggestion: Option<String>,
    },
    ElementOutOfRange {
        port: PortRef,
        size: usize,
    },
    SizeMismatch {
        from: PortRef,
        from_size: usize,
        to: PortRef,
        to_size: usize,
    },
    UnitMismatch {
        from: PortRef,
        from_unit: String,
        to: PortRef,
        to_unit: String,
    },
    /// Connecting an input to an input or an output to an output.
    WrongDirection {
        from: PortRef,
        to: PortRef,
    },
    TwoDrivers {
        input: PortRef,
        first: PortRef,
        second: PortRef,
    },
    Unconnected {
        input: PortRef,
    },
    /// An algebraic loop that cannot be torn (e.g. a loop with no element to solve for).
    UnsolvableLoop {
        members: Vec<String>,
        reason: String,
    },
    Parameter {
        instance: String,
        parameter: String,
        message: String,
    },
    UnknownBlockType {
        name: String,
        suggestion: Option<String>,
    },
}

impl fmt::Display for AssemblyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let _ = f;
        todo!("components helper: human-readable message for {self:?}")
    }
}

impl std::error::Error for AssemblyError {}

/// A top-level parameter as listed by [`System::parameters`].
#[derive(Clone, Debug, PartialEq)]
pub struct ParamInfo {
    /// Dotted path `instance.parameter`.
    pub path: String,
    pub value: ParamValue,
    pub unit: String,
    pub description: String,
    pub tunable: bool,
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

/// Blocks being wired. Call [`Assembly::build`] to check everything and get a [`System`].
#[derive(Default)]
pub struct Assembly {
    _private: (),
}

impl Assembly {
    pub fn new() -> Self {
        todo!()
    }

    /// Adds an already-built block under an instance name.
    pub fn add_block(&mut self, name: &str, block: Box<dyn Block>) -> Result<(), AssemblyError> {
        todo!("{name} {}", block.type_name())
    }

    /// Builds a library block from user parameter values (SI; missing ones take their
    /// defaults; kinds, ranges and finiteness checked) and adds it.
    pub fn add_from_library(
        &mut self,
        name: &str,
        type_name: &str,
        params: BTreeMap<String, ParamValue>,
    ) -> Result<(), Vec<AssemblyError>> {
        todo!("{name} {type_name} {params:?}")
    }

    /// Declares a top-level input of `size` scalars (an FMU input), initially `start`.
    pub fn add_input(
        &mut self,
        name: &str,
        size: usize,
        unit: &str,
        description: &str,
        start: f64,
    ) -> Result<(), AssemblyError> {
        todo!("{name} {size} {unit} {description} {start}")
    }

    /// Declares a top-level output of `size` scalars (an FMU output).
    pub fn add_output(
        &mut self,
        name: &str,
        size: usize,
        unit: &str,
        description: &str,
    ) -> Result<(), AssemblyError> {
        todo!("{name} {size} {unit} {description}")
    }

    /// Wires an output (or top-level input) to an input (or top-level output). Whole
    /// ports must agree in size; units must agree in dimension.
    pub fn connect(&mut self, from: PortRef, to: PortRef) -> Result<(), AssemblyError> {
        todo!("{from} {to}")
    }

    /// Checks everything and returns the system, or every error found (not just the first).
    pub fn build(self) -> Result<System, Vec<AssemblyError>> {
        todo!()
    }
}

/// A built assembly: one DAE system `M·y′ = f(t, y)` plus named inputs, outputs,
/// variables and parameters.
pub struct System {
    _private: (),
}

impl System {
    /// Names of the DAE unknowns (states, then tear variables).
    pub fn unknown_names(&self) -> Vec<String> {
        todo!()
    }
    /// Number of continuous block states (the leading unknowns).
    pub fn state_count(&self) -> usize {
        todo!()
    }
    /// Start values of the unknowns (block state starts; tear variables from a
    /// consistent guess).
    pub fn initial_values(&self) -> Vec<f64> {
        todo!()
    }

    pub fn inputs(&self) -> &[VariableInfo] {
        todo!()
    }
    pub fn set_input(&mut self, index: usize, value: f64) {
        todo!("{index} {value}")
    }
    pub fn input_values(&self) -> &[f64] {
        todo!()
    }

    pub fn outputs(&self) -> &[VariableInfo] {
        todo!()
    }
    /// Top-level outputs at (t, y).
    pub fn eval_outputs(&mut self, t: f64, y: &[f64], out: &mut [f64]) {
        todo!("{t} {y:?} {out:?}")
    }

    /// Every recordable scalar: states, every block output element, top-level I/O.
    pub fn variables(&self) -> &[VariableInfo] {
        todo!()
    }
    /// Values of [`System::variables`] at (t, y), same order.
    pub fn eval_variables(&mut self, t: f64, y: &[f64], out: &mut [f64]) {
        todo!("{t} {y:?} {out:?}")
    }

    /// Every parameter of every instance.
    pub fn parameters(&self) -> Vec<ParamInfo> {
        todo!()
    }
    /// Changes one parameter (`instance.parameter`) by rebuilding that block with the new
    /// value; refused for non-tunable (structural) parameters when `running`.
    pub fn set_parameter(
        &mut self,
        path: &str,
        value: ParamValue,
        running: bool,
    ) -> Result<(), AssemblyError> {
        todo!("{path} {value:?} {running}")
    }

    /// Algebraic loops found at build time, as lists of instance names.
    pub fn algebraic_loops(&self) -> &[Vec<String>] {
        todo!()
    }

    /// Applies block event handlers for the fired zero-crossing indices (global
    /// numbering as in [`DaeSystem::roots`]); returns `true` if `y` changed.
    pub fn handle_events(&mut self, t: f64, y: &mut [f64], fired: &[usize]) -> bool {
        todo!("{t} {y:?} {fired:?}")
    }
}

impl DaeSystem for System {
    fn size(&self) -> usize {
        todo!()
    }
    fn mass(&self) -> MassMatrix {
        todo!()
    }
    fn rhs(&mut self, t: f64, y: &[f64], f: &mut [f64]) {
        todo!("{t} {y:?} {f:?}")
    }
    fn jacobian(&mut self, t: f64, y: &[f64], jac: &mut dyn JacobianSink) -> bool {
        let _ = (t, y, jac);
        todo!()
    }
    fn sparsity(&self) -> Option<SparsityPattern> {
        todo!()
    }
    fn root_count(&self) -> usize {
        todo!()
    }
    fn roots(&mut self, t: f64, y: &[f64], g: &mut [f64]) {
        todo!("{t} {y:?} {g:?}")
    }
}
