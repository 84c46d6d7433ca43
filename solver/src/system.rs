//! The problem abstraction: what a system must tell the integrator.

/// Constant mass matrix `M` of `M·y′ = f(t, y)`.
#[derive(Clone, Debug, PartialEq)]
pub enum MassMatrix {
    /// `M = I`: an explicit ODE.
    Identity,
    /// `M = diag(d)`; a zero entry marks an algebraic equation (semi-explicit DAE).
    Diagonal(Vec<f64>),
    /// General constant `M` as (row, column, value) triplets (duplicates are summed).
    Sparse(Vec<(usize, usize, f64)>),
}

/// Structural non-zeros of `∂f/∂y` as (row, column) pairs. Entries not listed are
/// promised to be zero for every `t` and `y`; the integrator relies on that to colour
/// finite-difference Jacobians and to choose sparse LU.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SparsityPattern {
    pub n: usize,
    pub entries: Vec<(usize, usize)>,
}

/// Receives the entries of `∂f/∂y` from [`DaeSystem::jacobian`].
pub trait JacobianSink {
    /// Adds `value` to entry (`row`, `col`). Adding to an entry outside the declared
    /// sparsity pattern is a logic error of the system (debug-asserted by the integrator).
    fn add(&mut self, row: usize, col: usize, value: f64);
}

/// A system `M·y′ = f(t, y)` with optional analytic Jacobian, sparsity and root functions.
///
/// Methods take `&mut self` so that implementations can keep scratch buffers without
/// interior mutability; they must nevertheless be pure functions of their arguments
/// (the integrator calls them in any order, and repeats them).
pub trait DaeSystem {
    /// Number of unknowns `n`.
    fn size(&self) -> usize;

    /// The constant mass matrix. Called once per (re)initialisation.
    fn mass(&self) -> MassMatrix {
        MassMatrix::Identity
    }

    /// Evaluates `f(t, y)` into `f` (length `n`). Non-finite values are detected by the
    /// integrator and reported as an error, never propagated.
    fn rhs(&mut self, t: f64, y: &[f64], f: &mut [f64]);

    /// Writes the analytic `∂f/∂y` into `jac` and returns `true`, or returns `false`
    /// (the default) to let the integrator use coloured finite differences.
    fn jacobian(&mut self, _t: f64, _y: &[f64], _jac: &mut dyn JacobianSink) -> bool {
        false
    }

    /// Structural non-zeros of `∂f/∂y`; `None` means dense.
    fn sparsity(&self) -> Option<SparsityPattern> {
        None
    }

    /// Number of root functions `g(t, y)`.
    fn root_count(&self) -> usize {
        0
    }

    /// Evaluates the root functions into `g` (length [`DaeSystem::root_count`]).
    fn roots(&mut self, _t: f64, _y: &[f64], _g: &mut [f64]) {}
}
