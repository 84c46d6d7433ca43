//! IDA's Robertson example with both roots, and dense vs sparse LU on a large system.

use spindle_solver::*;

mod problems;
use problems::{bruss_y0, Bruss};

/// idaRoberts_dns: y1′ = −0.04y1 + 1e4 y2 y3, y2′ = 0.04y1 − 1e4 y2 y3 − 3e7 y2²,
/// 0 = y1 + y2 + y3 − 1; roots g1 = y1 − 1e-4, g2 = y3 − 0.01.
struct RobertsDae;

impl DaeSystem for RobertsDae {
    fn size(&self) -> usize {
        3
    }
    fn mass(&self) -> MassMatrix {
        MassMatrix::Diagonal(vec![1.0, 1.0, 0.0])
    }
    fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) {
        f[0] = -0.04 * y[0] + 1e4 * y[1] * y[2];
        f[1] = 0.04 * y[0] - 1e4 * y[1] * y[2] - 3e7 * y[1] * y[1];
        f[2] = y[0] + y[1] + y[2] - 1.0;
    }
    fn jacobian(&mut self, _t: f64, y: &[f64], j: &mut dyn JacobianSink) -> bool {
        j.add(0, 0, -0.04);
        j.add(0, 1, 1e4 * y[2]);
        j.add(0, 2, 1e4 * y[1]);
        j.add(1, 0, 0.04);
        j.add(1, 1, -1e4 * y[2] - 6e7 * y[1]);
        j.add(1, 2, -1e4 * y[1]);
        j.add(2, 0, 1.0);
        j.add(2, 1, 1.0);
        j.add(2, 2, 1.0);
        true
    }
    fn root_count(&self) -> usize {
        2
    }
    fn roots(&mut self, _t: f64, y: &[f64], g: &mut [f64]) {
        g[0] = y[0] - 1e-4;
        g[1] = y[2] - 0.01;
    }
}

#[test]
fn ida_roberts_dns_both_roots_and_final_value() {
    let atol: [f64; 3] = [1e-8, 1e-6, 1e-6];
    let opts = Options {
        rtol: 1e-4,
        atol: Tolerance::Vector(atol.to_vec()),
        ..Default::default()
    };
    let mut s = Bdf::new(RobertsDae, 0.0, &[1.0, 0.0, 0.0], opts).unwrap();
    let mut roots = Vec::new();
    // IDA's output times 0.4, 4, 40, …, 4e10
    let mut tout = 0.4;
    while tout <= 4.0001e10 {
        match s.advance_to(tout).unwrap() {
            StepOutcome::Root(ev) => roots.push(ev),
            StepOutcome::Reached => tout *= 10.0,
            StepOutcome::Stepped => unreachable!(),
        }
    }
    eprintln!("roots: {roots:?}, y(4e10) = {:?}, {:?}", s.y(), s.stats());
    assert_eq!(roots.len(), 2, "{roots:?}");
    // y3 reaches 0.01 rising at 0.26402 (IDA), y1 falls to 1e-4 at 2.0788e7 (IDA)
    assert_eq!(roots[0].fired, vec![1]);
    assert_eq!(roots[0].directions, vec![1]);
    assert!(
        (roots[0].t - 0.26402).abs() / 0.26402 < 1e-3,
        "{:?}",
        roots[0]
    );
    assert_eq!(roots[1].fired, vec![0]);
    assert_eq!(roots[1].directions, vec![-1]);
    assert!(
        (roots[1].t - 2.0788e7).abs() / 2.0788e7 < 1e-2,
        "{:?}",
        roots[1]
    );
    // the root is located on the solution: g vanishes there to the tolerance of y
    assert!((s.t() - 4e10).abs() < 1.0);
    let yref: [f64; 3] = [5.2083474e-08, 2.0833391e-13, 9.9999995e-01];
    for i in 0..3 {
        let tol = 1e-4 * yref[i].abs() + atol[i];
        assert!(
            (s.y()[i] - yref[i]).abs() <= tol,
            "y{} = {:e}, IDA {:e}, tol {tol:e}",
            i + 1,
            s.y()[i],
            yref[i]
        );
    }
    // the algebraic constraint holds at the end
    assert!((s.y().iter().sum::<f64>() - 1.0).abs() < 1e-12);
}

#[test]
fn dense_and_sparse_lu_agree_on_600_unknowns() {
    let n = 300;
    let run = |choice: LinearSolverChoice, analytic: bool| {
        let opts = Options {
            rtol: 1e-6,
            atol: Tolerance::Scalar(1e-6),
            linear_solver: choice,
            use_analytic_jacobian: analytic,
            ..Default::default()
        };
        let mut s = Bdf::new(Bruss { n, alpha: 0.02 }, 0.0, &bruss_y0(n), opts).unwrap();
        assert_eq!(s.advance_to(10.0).unwrap(), StepOutcome::Reached);
        (s.y().to_vec(), s.stats().clone())
    };
    let (yd, sd) = run(LinearSolverChoice::Dense, true);
    let (ys, ss) = run(LinearSolverChoice::Sparse, true);
    let (ya, sa) = run(LinearSolverChoice::Auto, false);
    eprintln!("dense {sd:?}\nsparse {ss:?}\nauto+fd {sa:?}");
    let diff = yd
        .iter()
        .zip(&ys)
        .map(|(a, b)| (a - b).abs() / (1e-6 + 1e-6 * a.abs()))
        .fold(0.0, f64::max);
    assert!(diff < 1.0, "dense and sparse differ by {diff} tolerances");
    let diff = yd
        .iter()
        .zip(&ya)
        .map(|(a, b)| (a - b).abs() / (1e-6 + 1e-6 * a.abs()))
        .fold(0.0, f64::max);
    assert!(
        diff < 10.0,
        "dense/analytic vs sparse/FD differ by {diff} tolerances"
    );
    // coloured FD: the band needs 5 colours, so a Jacobian costs 5 evaluations of f
    assert!(sa.rhs_evaluations <= sa.steps * 4 + 5 * sa.jacobian_evaluations + 50);
}
