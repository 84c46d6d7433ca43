//! Typed integrator errors: every failure is returned, none panics.

use std::fmt;

/// What went wrong.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SolverErrorKind {
    /// The step size fell below the round-off limit at `t`.
    StepTooSmall,
    /// Too many consecutive local error test failures.
    TooManyErrorTestFailures,
    /// Too many consecutive Newton convergence failures.
    TooManyNewtonFailures,
    /// `f`, the Jacobian or the roots returned NaN or Inf.
    NonFinite,
    /// The iteration matrix `M − h·β·J` is singular.
    SingularMatrix,
    /// `Options::max_steps` steps were taken without reaching the requested time.
    MaxStepsReached,
    /// No consistent initial values for the algebraic components could be found.
    InitialisationFailed,
    /// The caller's input was invalid (wrong length, tout behind t, bad option…).
    InvalidInput,
}

/// A solver error: what, when (`t`), and a human-readable message.
#[derive(Clone, Debug, PartialEq)]
pub struct SolverError {
    pub kind: SolverErrorKind,
    pub t: f64,
    pub message: String,
}

impl SolverError {
    pub fn new(kind: SolverErrorKind, t: f64, message: impl Into<String>) -> Self {
        Self {
            kind,
            t,
            message: message.into(),
        }
    }
}

impl fmt::Display for SolverError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "solver error at t = {:e}: {}", self.t, self.message)
    }
}

impl std::error::Error for SolverError {}
