//! The IVP test set problems at rtol 1e-4 / 1e-6 / 1e-8: accuracy (mescd) must be no
//! worse than SUNDIALS IDA 6.4's on the same row minus 0.5 digit.

mod problems;

use problems::*;
use spindle_solver::*;

const RTOLS: [f64; 3] = [1e-4, 1e-6, 1e-8];

fn solve<S: DaeSystem>(sys: S, p: &Problem, rtol: f64) -> (Vec<f64>, Stats) {
    let mut s = p.start(sys, p.options(rtol));
    assert_eq!(s.advance_to(p.t_end).unwrap(), StepOutcome::Reached);
    assert_eq!(s.t(), p.t_end);
    (s.y().to_vec(), s.stats().clone())
}

fn check<S: DaeSystem>(mk: impl Fn() -> S, p: &Problem) {
    let ida = ida_mescd(p.name);
    let mut bad = Vec::new();
    for (k, &rtol) in RTOLS.iter().enumerate() {
        let (y, st) = solve(mk(), p, rtol);
        let mescd = p.mescd(&y, rtol);
        eprintln!(
            "{} rtol {rtol:e}: mescd {mescd:.2} (IDA {:.2}) scd {:.2} steps {} jac {} lu {} f {}",
            p.name,
            ida[k],
            p.scd(&y),
            st.steps,
            st.jacobian_evaluations,
            st.lu_factorizations,
            st.rhs_evaluations
        );
        if mescd < ida[k] - 0.5 {
            bad.push(format!(
                "rtol {rtol:e}: mescd {mescd:.2} < IDA {:.2} − 0.5",
                ida[k]
            ));
        }
    }
    assert!(bad.is_empty(), "{}: {bad:?}", p.name);
}

#[test]
fn rober_to_1e11() {
    check(|| Rober { analytic: true }, &rober());
}

#[test]
fn hires() {
    check(|| Hires, &problems::hires());
}

#[test]
fn vdpol_mu_1000() {
    check(|| Vdpol { mu: 1000.0 }, &vdpol());
}

#[test]
fn akzo_nobel_dae() {
    check(|| Akzo, &akzo());
}

/// Finite-difference Jacobians (increment scaled to each component's error weight) must
/// stay within 2× of the analytic-Jacobian step count on ROBER.
#[test]
fn rober_fd_jacobian_steps_within_2x_of_analytic() {
    let p = rober();
    for &rtol in &RTOLS {
        let (ya, sa) = solve(Rober { analytic: true }, &p, rtol);
        let (yf, sf) = solve(Rober { analytic: false }, &p, rtol);
        eprintln!(
            "rober rtol {rtol:e}: steps analytic {} fd {} (mescd {:.2} / {:.2})",
            sa.steps,
            sf.steps,
            p.mescd(&ya, rtol),
            p.mescd(&yf, rtol)
        );
        assert!(
            sf.steps <= 2 * sa.steps,
            "fd {} vs analytic {}",
            sf.steps,
            sa.steps
        );
        assert!(p.mescd(&yf, rtol) >= ida_mescd("rober")[0].min(p.mescd(&ya, rtol)) - 0.5);
    }
}
