//! What the Assembly needs from `spindle-solver`, as minimal systems: every torn
//! algebraic loop is an index-1 DAE `M = diag(1…, 0…)` whose algebraic part depends on
//! time through sources, and every event restarts the integrator there.

use spindle_solver::{Bdf, DaeSystem, MassMatrix, Options, StepOutcome};

/// y0′ = −y0, 0 = z − 25·sin t, from y = (0, 0): the algebraic unknown moves at once.
struct TimeDependentAlgebraic;

impl DaeSystem for TimeDependentAlgebraic {
    fn size(&self) -> usize {
        2
    }
    fn mass(&self) -> MassMatrix {
        MassMatrix::Diagonal(vec![1.0, 0.0])
    }
    fn rhs(&mut self, t: f64, y: &[f64], f: &mut [f64]) {
        f[0] = -y[0];
        f[1] = y[1] - 25.0 * t.sin();
    }
}

#[test]
fn time_dependent_algebraic_equation_integrates_from_rest() {
    let mut b = Bdf::new(TimeDependentAlgebraic, 0.0, &[0.0, 0.0], Options::default())
        .expect("consistent start");
    let r = b.advance_to(1.0);
    assert_eq!(r, Ok(StepOutcome::Reached), "{r:?}");
    assert!((b.y()[1] - 25.0 * 1f64.sin()).abs() < 1e-6, "{:?}", b.y());
    // and again after a restart in the middle of the motion
    let y = b.y().to_vec();
    b.reinit(1.0, &y).unwrap();
    assert_eq!(b.advance_to(2.0), Ok(StepOutcome::Reached));
    assert!((b.y()[1] - 25.0 * 2f64.sin()).abs() < 1e-6, "{:?}", b.y());
}
