//! Counters reported with every result.

/// Integrator statistics, cumulative since construction.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Stats {
    pub steps: usize,
    pub error_test_failures: usize,
    pub newton_failures: usize,
    pub newton_iterations: usize,
    pub rhs_evaluations: usize,
    pub jacobian_evaluations: usize,
    pub lu_factorizations: usize,
    pub root_evaluations: usize,
    pub current_order: usize,
    pub current_step: f64,
}
