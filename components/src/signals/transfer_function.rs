//! `Blocks.Continuous.TransferFunction`: `y = b(s)/a(s)·u` with `b` and `a` the
//! coefficients in descending powers of s (`b = {2, 1}`, `a = {1, 3, 2}` is
//! `(2s + 1)/(s² + 3s + 2)`). Must be proper (`size(b) ≤ size(a)`, `a[1] ≠ 0`). Realised
//! in controllable canonical form with states `x[1..n]`, `n = size(a) − 1`; direct
//! feedthrough exactly when `size(b) = size(a)` (a biproper function).

use super::common::{any, state_vector, LinearBlock, Lti};
use crate::block::{Block, BlockType, Feedthrough};
use crate::params::{ParamSpec, Params};

pub const TYPE: BlockType = BlockType {
    name: "Blocks.Continuous.TransferFunction",
    description: "Linear transfer function y = b(s)/a(s)*u, coefficients in descending powers of s",
    params: specs,
    build,
};

fn specs() -> Vec<ParamSpec> {
    vec![
        ParamSpec::vector(
            "b",
            "",
            vec![1.0],
            "Numerator coefficients, descending powers of s",
        ),
        ParamSpec::vector(
            "a",
            "",
            vec![1.0, 1.0],
            "Denominator coefficients, descending powers of s (a[1] must not be 0)",
        ),
        ParamSpec::vector(
            "x_start",
            "",
            vec![],
            "Initial state values (empty: all zero), size(a) - 1 elements",
        ),
    ]
}

fn build(p: &Params) -> Result<Box<dyn Block>, String> {
    let (b, a) = (p.vector("b"), p.vector("a"));
    let lti = Lti::from_tf(b, a)?;
    let x0 = p.vector("x_start");
    let start = match x0.len() {
        0 => vec![0.0; lti.n],
        n if n == lti.n => x0.to_vec(),
        n => {
            return Err(format!(
                "x_start: has {n} elements but the transfer function has {} states",
                lti.n
            ))
        }
    };
    let ft = if b.len() == a.len() {
        Feedthrough::All
    } else {
        Feedthrough::None
    };
    Ok(LinearBlock::new(
        TYPE.name,
        p,
        vec![any("u", "Input signal")],
        vec![any("y", "Output signal")],
        state_vector("x", &start, "State of the controllable canonical form"),
        lti,
        ft,
    ))
}

#[cfg(test)]
mod tests {
    use super::super::common::{cdiv, poly_jw};
    use crate::params::ParamValue;
    use crate::testbench::{Signal, TestBench};
    use std::f64::consts::PI;

    fn bench(b: Vec<f64>, a: Vec<f64>) -> TestBench {
        TestBench::library(
            "Blocks.Continuous.TransferFunction",
            &[("b", ParamValue::Vector(b)), ("a", ParamValue::Vector(a))],
        )
        .unwrap()
    }

    #[test]
    fn gain_and_phase_match_the_rational_function() {
        let (b, a) = (vec![3.0, 20.0, 500.0], vec![2.0, 10.0, 300.0, 1000.0]);
        let tb = bench(b.clone(), a.clone());
        let freqs = [0.1, 1.0, 3.0, 10.0, 100.0];
        let h = tb.frequency_response("u", "y", &freqs).unwrap();
        for (f, h) in freqs.iter().zip(&h) {
            let w = 2.0 * PI * f;
            let e = cdiv(poly_jw(&b, w), poly_jw(&a, w));
            let (em, ep) = ((e.0 * e.0 + e.1 * e.1).sqrt(), e.1.atan2(e.0));
            assert!(
                (h.norm() / em - 1.0).abs() < 1e-6,
                "|H| at {f} Hz: {} vs {em}",
                h.norm()
            );
            assert!(
                (h.arg() - ep).abs() < 1e-6,
                "arg H at {f} Hz: {} vs {ep}",
                h.arg()
            );
        }
    }

    #[test]
    fn biproper_function_has_feedthrough_and_matches_in_time() {
        // (s + 3)/(s + 1) = 1 + 2/(s + 1): step response 3 - 2 exp(-t)
        let mut tb = bench(vec![1.0, 3.0], vec![1.0, 1.0]);
        tb.input("u", Signal::step(0.0, 1.0));
        tb.tolerance(1e-10, 1e-12).interval(0.01);
        let out = tb.run(3.0).unwrap();
        for (t, y) in out.time.iter().zip(out.column("y").unwrap()) {
            let e = 3.0 - 2.0 * (-t).exp();
            assert!((y - e).abs() < 1e-6, "t = {t}: {y} vs {e}");
        }
    }

    #[test]
    fn improper_function_is_rejected_naming_b() {
        let e = TestBench::library(
            "Blocks.Continuous.TransferFunction",
            &[
                ("b", ParamValue::Vector(vec![1.0, 0.0, 0.0])),
                ("a", ParamValue::Vector(vec![1.0, 1.0])),
            ],
        )
        .err()
        .unwrap()
        .to_string();
        assert!(e.contains("`b`") && e.contains("proper"), "{e}");
    }
}
