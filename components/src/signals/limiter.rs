//! `Blocks.Nonlinear.Limiter`: `y = min(max(u, uMin), uMax)`. Both bounds are
//! zero-crossing functions (`u − uMax`, `u − uMin`), so the integrator stops exactly
//! where the input enters or leaves saturation and restarts past the kink.

use super::common::any;
use crate::block::{Block, BlockJacobian, BlockType, Feedthrough, PortSpec};
use crate::params::{ParamSpec, Params};

pub const TYPE: BlockType = BlockType {
    name: "Blocks.Nonlinear.Limiter",
    description: "Limit the range of a signal: y = min(max(u, uMin), uMax)",
    params: specs,
    build,
};

fn specs() -> Vec<ParamSpec> {
    vec![
        ParamSpec::real("uMax", "", 1.0, "Upper limit of the input signal"),
        ParamSpec::real(
            "uMin",
            "",
            -1.0,
            "Lower limit of the input signal (uMin <= uMax)",
        ),
    ]
}

fn build(p: &Params) -> Result<Box<dyn Block>, String> {
    let (hi, lo) = (p.real("uMax"), p.real("uMin"));
    if lo > hi {
        return Err(format!(
            "uMin: must not exceed uMax (uMin = {lo}, uMax = {hi})"
        ));
    }
    Ok(Box::new(Limiter {
        hi,
        lo,
        params: p.clone(),
        inputs: vec![any("u", "Input signal")],
        outputs: vec![any("y", "Limited signal")],
    }))
}

/// See the module documentation.
pub struct Limiter {
    hi: f64,
    lo: f64,
    params: Params,
    inputs: Vec<PortSpec>,
    outputs: Vec<PortSpec>,
}

impl Block for Limiter {
    fn type_name(&self) -> &str {
        TYPE.name
    }
    fn inputs(&self) -> &[PortSpec] {
        &self.inputs
    }
    fn outputs(&self) -> &[PortSpec] {
        &self.outputs
    }
    fn params(&self) -> &Params {
        &self.params
    }
    fn feedthrough(&self) -> Feedthrough {
        Feedthrough::All
    }
    fn outputs_eval(&self, _t: f64, _x: &[f64], u: &[f64], y: &mut [f64]) {
        y[0] = u[0].clamp(self.lo, self.hi);
    }
    fn jacobian(&self, _t: f64, _x: &[f64], u: &[f64], jac: &mut dyn BlockJacobian) -> bool {
        jac.dy_du(
            0,
            0,
            if u[0] > self.lo && u[0] < self.hi {
                1.0
            } else {
                0.0
            },
        );
        true
    }
    fn zero_crossing_count(&self) -> usize {
        2
    }
    fn zero_crossings(&self, _t: f64, _x: &[f64], u: &[f64], g: &mut [f64]) {
        g[0] = u[0] - self.hi;
        g[1] = u[0] - self.lo;
    }
}

#[cfg(test)]
mod tests {
    use crate::testbench::{Signal, TestBench};
    use std::f64::consts::PI;

    #[test]
    fn clips_exactly_at_the_bounds_with_events_at_the_crossings() {
        let mut b =
            TestBench::library("Blocks.Nonlinear.Limiter", &[("uMax", 1.0), ("uMin", -0.5)])
                .unwrap();
        b.input("u", Signal::sine(2.0, 1.0));
        b.interval(0.001);
        let out = b.run(1.0).unwrap();
        let (u, y) = (out.column("u").unwrap(), out.column("y").unwrap());
        let mut clipped = (0, 0);
        for i in 0..u.len() {
            if u[i] >= 1.0 {
                assert_eq!(y[i], 1.0);
                clipped.0 += 1;
            } else if u[i] <= -0.5 {
                assert_eq!(y[i], -0.5);
                clipped.1 += 1;
            } else {
                assert_eq!(y[i], u[i]);
            }
        }
        assert!(clipped.0 > 100 && clipped.1 > 100, "{clipped:?}");
        // u = 2 sin(2πt) crosses 1 at t = 1/12, 5/12 and -0.5 at 0.5 + a, 1 - a
        let a = (0.25f64).asin() / (2.0 * PI);
        let expect = [1.0 / 12.0, 5.0 / 12.0, 0.5 + a, 1.0 - a];
        let ev: Vec<f64> = b.events().iter().map(|e| e.t).collect();
        assert_eq!(ev.len(), 4, "{ev:?}");
        for (e, x) in ev.iter().zip(expect) {
            assert!((e - x).abs() < 1e-8, "event at {e}, expected {x}");
        }
    }

    #[test]
    fn rejects_crossed_bounds() {
        let e = TestBench::library("Blocks.Nonlinear.Limiter", &[("uMax", -1.0), ("uMin", 1.0)])
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("`uMin`") && e.contains("exceed"), "{e}");
    }
}
