//! Integrator settings.

/// Absolute tolerance: one for all components, or one per component.
#[derive(Clone, Debug, PartialEq)]
pub enum Tolerance {
    Scalar(f64),
    Vector(Vec<f64>),
}

/// Which linear solver factorises the iteration matrix.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum LinearSolverChoice {
    /// Dense for small or dense systems, sparse otherwise (decided from size and density).
    #[default]
    Auto,
    Dense,
    Sparse,
}

/// Settings of one integration.
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    pub rtol: f64,
    pub atol: Tolerance,
    /// Initial step; `None` lets the integrator estimate it.
    pub h0: Option<f64>,
    /// Largest step allowed (`f64::INFINITY` for none).
    pub h_max: f64,
    /// Highest BDF order used, 1–5.
    pub max_order: usize,
    /// Steps allowed per call that advances the solution (`advance_to`).
    pub max_steps: usize,
    /// Use the system's analytic Jacobian when it provides one.
    pub use_analytic_jacobian: bool,
    pub linear_solver: LinearSolverChoice,
    /// Time tolerance to which roots are located (absolute, seconds of `t`).
    pub root_tol: f64,
    /// Compute consistent algebraic components and `y′` at the start and at every reinit.
    pub consistent_init: bool,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            rtol: 1e-6,
            atol: Tolerance::Scalar(1e-8),
            h0: None,
            h_max: f64::INFINITY,
            max_order: 5,
            max_steps: 500_000,
            use_analytic_jacobian: true,
            linear_solver: LinearSolverChoice::Auto,
            root_tol: 1e-12,
            consistent_init: true,
        }
    }
}
