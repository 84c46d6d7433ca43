//! The causal block abstraction.
//!
//! A block has input ports, output ports, parameters, continuous states and
//! (optionally) zero-crossing functions. All signals are SI scalars; a vector port of
//! size k is k consecutive scalar slots. Inputs and outputs of a block are passed as
//! one flat slice each, in port order (`u = [port0[0..k0], port1[0..k1], …]`).

use crate::params::{ParamSpec, Params};

/// Declaration of one port.
#[derive(Clone, Debug, PartialEq)]
pub struct PortSpec {
    /// lowerCamel name (`u`, `y`, `flange_a`, `sensorPosition`).
    pub name: String,
    /// Number of scalar elements (1 for a scalar port).
    pub size: usize,
    /// SI unit string as understood by [`crate::units::Dimension::parse`].
    pub unit: String,
    pub description: String,
    /// Value used when an input is left unconnected; `None` makes connecting it compulsory.
    /// (Ignored for outputs.)
    pub default: Option<f64>,
}

impl PortSpec {
    pub fn scalar(name: &str, unit: &str, description: &str) -> Self {
        Self::vector(name, 1, unit, description)
    }
    pub fn vector(name: &str, size: usize, unit: &str, description: &str) -> Self {
        Self {
            name: name.into(),
            size,
            unit: unit.into(),
            description: description.into(),
            default: None,
        }
    }
    pub fn with_default(mut self, value: f64) -> Self {
        self.default = Some(value);
        self
    }
}

/// Declaration of one continuous state.
#[derive(Clone, Debug, PartialEq)]
pub struct StateSpec {
    pub name: String,
    pub unit: String,
    pub description: String,
    pub start: f64,
}

impl StateSpec {
    pub fn new(name: &str, unit: &str, description: &str, start: f64) -> Self {
        Self {
            name: name.into(),
            unit: unit.into(),
            description: description.into(),
            start,
        }
    }
}

/// Which outputs depend directly (algebraically) on which inputs, element by element.
#[derive(Clone, Debug, PartialEq)]
pub enum Feedthrough {
    /// No output depends directly on any input (pure state-output block).
    None,
    /// Every output depends on every input.
    All,
    /// Explicit (output element, input element) pairs in flat indexing.
    Pairs(Vec<(usize, usize)>),
}

/// Receives partial derivatives from [`Block::jacobian`]: rows are outputs then state
/// derivatives, columns are inputs then states (all in flat indexing).
pub trait BlockJacobian {
    /// ∂y[out]/∂u[inp]
    fn dy_du(&mut self, out: usize, inp: usize, v: f64);
    /// ∂y[out]/∂x[state]
    fn dy_dx(&mut self, out: usize, state: usize, v: f64);
    /// ∂ẋ[der]/∂u[inp]
    fn dx_du(&mut self, der: usize, inp: usize, v: f64);
    /// ∂ẋ[der]/∂x[state]
    fn dx_dx(&mut self, der: usize, state: usize, v: f64);
}

/// A causal block. Implementations are plain data plus these pure functions; anything
/// derived from parameters is computed once when the block is built.
pub trait Block: Send + Sync {
    /// Library class name, e.g. `Blocks.Continuous.FirstOrder`.
    fn type_name(&self) -> &str;

    fn inputs(&self) -> &[PortSpec];
    fn outputs(&self) -> &[PortSpec];
    fn states(&self) -> &[StateSpec] {
        &[]
    }

    /// The parameters the block was built with (SI values), for listing and for FMU
    /// variables. Changing a parameter rebuilds the block from its type with new `Params`.
    fn params(&self) -> &Params;

    fn feedthrough(&self) -> Feedthrough;

    /// y = g(t, x, u)
    fn outputs_eval(&self, t: f64, x: &[f64], u: &[f64], y: &mut [f64]);

    /// ẋ = f(t, x, u); blocks without states keep the default.
    fn derivatives(&self, _t: f64, _x: &[f64], _u: &[f64], _dx: &mut [f64]) {}

    /// Analytic partial derivatives; return `false` (default) for finite differences.
    fn jacobian(&self, _t: f64, _x: &[f64], _u: &[f64], _jac: &mut dyn BlockJacobian) -> bool {
        false
    }

    /// Number of zero-crossing functions. At a crossing the simulation stops, locates the
    /// time, and restarts the integrator (a block's outputs may have a kink or jump there).
    fn zero_crossing_count(&self) -> usize {
        0
    }

    fn zero_crossings(&self, _t: f64, _x: &[f64], _u: &[f64], _g: &mut [f64]) {}

    /// Called at a located crossing of function `index`; may modify the block's states
    /// (e.g. a bounce). Return `true` if `x` was changed.
    fn on_event(&self, _index: usize, _t: f64, _x: &mut [f64], _u: &[f64]) -> bool {
        false
    }

    /// The first time strictly after `t` at which the outputs jump or kink as a known
    /// function of time (a step, a ramp's corner, a table breakpoint), or `None`.
    /// The simulation stops exactly there — evaluating the block at that instant with
    /// its left limit (`t` just below the event) — and restarts the integrator, so a
    /// time event costs no failed steps and no root search.
    fn next_time_event(&self, _t: f64) -> Option<f64> {
        None
    }
}

/// A block type in the library: its declaration and how to build an instance.
pub struct BlockType {
    /// Modelica-style dotted class name, e.g. `Blocks.Continuous.FirstOrder`.
    pub name: &'static str,
    pub description: &'static str,
    pub params: fn() -> Vec<ParamSpec>,
    /// Builds an instance from validated parameters (every declared parameter present,
    /// SI, within range). Returns a message for inconsistencies between parameters.
    pub build: fn(&Params) -> Result<Box<dyn Block>, String>,
}
