//! The equation compiler.
//!
//! The language flattens a model written in equations (hierarchy resolved, arrays and
//! `for` loops expanded, `if`-equations turned into `if`-expressions, parameters
//! evaluated in SI) into a [`FlatModel`]: scalar variables and residual equations, with
//! an opaque [`Origin`] on every item that the language maps back to file, line and
//! column. This crate turns that into a causal block of the components crate
//! ([`Compiled::block`]), which the `Assembly` wires with library blocks into one DAE.
//!
//! It knows nothing of the model text: errors name [`Origin`]s, never positions.
//!
//! # Where things are
//!
//! - [`flat`]: the input, the flat IR.
//! - `lower`: the IR as one hash-consed expression graph (`dag`), variable roles,
//!   event-generating relations.
//! - `structure`: incidence, maximum matching (MC21 augmenting paths after a greedy
//!   start) and the sorted strongly connected components (Tarjan), both iterative;
//!   the structural error sets.
//! - `causalize`: components to a program — linear ones solved symbolically, the rest
//!   torn and solved by Newton inside the evaluation — and the plan of the exact
//!   Jacobian.
//! - `index`: index reduction (Pantelides' algorithm, dummy derivatives by a static
//!   pivoted state selection).
//! - `diff`: symbolic differentiation on the graph. `tape`: the instruction tape.
//! - `instance`: the [`EquationBlock`] (evaluation, Newton, Jacobian by forward
//!   propagation through the components, the implicit function theorem in loops).
//! - `events`: held relations, `when` clauses, `sample()`.
//! - `init`: the initialisation (initial equations, `fixed` starts) solved once per
//!   instance.

// No unsafe code here: the workspace's unsafe code is where it talks to C (FMI,
// signals), in spindle-fmi and the root crate.
#![forbid(unsafe_code)]

pub mod flat;

mod causalize;
mod compile;
mod dag;
mod diff;
mod event_iteration;
mod events;
mod index;
mod init;
mod instance;
mod linalg;
mod lower;
mod structure;
mod tape;

pub use compile::CompileError;
pub use flat::{
    BinOp, Causality, Equation, Expr, FlatModel, Function, Origin, ParamId, Parameter, Port,
    ScalarType, VarId, Variability, Variable, WhenAction, WhenBranch, WhenClause,
};
pub use instance::{EquationBlock, Locator};

use std::sync::Arc;

/// The value of built-in function `f` at `args`, as compiled models evaluate it.
pub fn eval_function(f: Function, args: &[f64]) -> f64 {
    tape::apply(lower::function_op(f).0, args)
}

/// The value of `a op b`, as compiled models evaluate it (relations give 0 or 1).
pub fn eval_binary(op: BinOp, a: f64, b: f64) -> f64 {
    tape::apply(lower::binary_op(op), &[a, b])
}

/// A compiled model: instantiate it as many times as needed, with the parameter
/// values it was flattened with or with new ones.
#[derive(Clone)]
pub struct Compiled {
    model: Arc<compile::Model>,
    /// The initialisation system, when the model has initial equations.
    init: Option<Arc<compile::Model>>,
    /// The block state start values with the flat model's parameter values.
    x0: Vec<f64>,
    locate: Locator,
}

/// Compiles a flat model into a block, or returns every error found. With initial
/// equations, the initialisation is compiled and solved too (with the flat model's
/// parameter values), so that its failure is reported here.
pub fn compile(model: &FlatModel) -> Result<Compiled, Vec<CompileError>> {
    let sim = compile::compile_model(model, compile::Mode::Simulation)?;
    let init = if model.initial_equations.is_empty() {
        None
    } else {
        let init = compile::compile_model(model, compile::Mode::Initialization)?;
        init::check_independent_of_inputs(&init)?;
        Some(Arc::new(init))
    };
    let mut c = Compiled {
        x0: Vec::new(),
        model: Arc::new(sim),
        init,
        locate: Arc::new(|o| format!("(origin {o})")),
    };
    let params: Vec<f64> = model.parameters.iter().map(|p| p.value).collect();
    c.x0 = c.start_values(&params).map_err(|e| vec![e])?;
    c.instance().check_samples().map_err(|e| vec![e])?;
    Ok(c)
}

/// Sizes of a compiled model, for reports and benchmarks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Summary {
    /// Equations after index reduction, unknowns solved at every evaluation, states.
    pub equations: usize,
    pub unknowns: usize,
    pub states: usize,
    /// Sorted components, of which solved by Newton (nonlinear or algebraic loops).
    pub components: usize,
    pub newton_components: usize,
    /// The unknowns Newton iterates on, over all its components (after tearing).
    pub newton_unknowns: usize,
    /// Instructions of the evaluation, of the Jacobian's partial derivatives, and the
    /// non-zeros of the unknowns' total derivatives.
    pub instructions: usize,
    pub jacobian_instructions: usize,
    pub jacobian_nonzeros: usize,
}

impl Compiled {
    /// The sizes of the compiled model.
    pub fn summary(&self) -> Summary {
        let m = &self.model;
        let p = &m.program;
        Summary {
            equations: m.equation_origins.len(),
            unknowns: m.unknown_nodes.len(),
            states: m.n_states,
            components: p.components.len(),
            newton_components: p.newton.len(),
            newton_unknowns: p.newton.iter().map(|n| n.tears.len()).sum(),
            instructions: p.tape.len() + p.extra_tape.len(),
            jacobian_instructions: p.jac_tape.len(),
            jacobian_nonzeros: p.pattern.cols.len(),
        }
    }

    /// How run-time messages name an origin (by default `(origin N)`); the language
    /// gives file:line:column.
    pub fn with_locator(mut self, locate: Locator) -> Self {
        self.locate = locate;
        self
    }

    /// A block instance with the parameter values of the flat model.
    pub fn block(&self) -> Box<dyn spindle_components::Block> {
        Box::new(self.instance())
    }

    /// As [`Compiled::block`], as its concrete type.
    pub fn instance(&self) -> EquationBlock {
        let params: Vec<f64> = self.model.flat.parameters.iter().map(|p| p.value).collect();
        // the flat model's own values were checked by `compile`
        self.instantiate_unchecked(&params)
    }

    /// An instance with some parameters changed (SI values by name); an unknown name
    /// or a non-finite value is an error.
    pub fn instantiate(&self, changes: &[(&str, f64)]) -> Result<EquationBlock, CompileError> {
        let flat = &self.model.flat;
        let mut params: Vec<f64> = flat.parameters.iter().map(|p| p.value).collect();
        for &(name, value) in changes {
            let Some(i) = flat.parameters.iter().position(|p| p.name == name) else {
                return Err(CompileError::new(
                    format!("`{}` has no parameter `{name}`", flat.name),
                    vec![flat.origin],
                ));
            };
            if !value.is_finite() {
                return Err(CompileError::new(
                    format!("parameter `{name}` = {value} is not finite"),
                    vec![flat.parameters[i].origin],
                ));
            }
            params[i] = value;
        }
        let x0 = self.start_values(&params)?;
        let b = EquationBlock::new(
            Arc::clone(&self.model),
            &params,
            &x0,
            Arc::clone(&self.locate),
        );
        b.check_samples()?;
        Ok(b)
    }

    fn instantiate_unchecked(&self, params: &[f64]) -> EquationBlock {
        EquationBlock::new(
            Arc::clone(&self.model),
            params,
            &self.x0,
            Arc::clone(&self.locate),
        )
    }

    /// The block state start values for these parameter values: the initialisation
    /// solved when the model has initial equations, else the `start` attributes.
    fn start_values(&self, params: &[f64]) -> Result<Vec<f64>, CompileError> {
        let x0 = self.model.start_values();
        match &self.init {
            None => Ok(x0),
            Some(init) => init::solve(init, &self.model, params, x0, &self.locate),
        }
    }
}
