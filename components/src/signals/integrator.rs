//! `Blocks.Continuous.Integrator`: `y = y_start + k·∫u dt` (state `x = y`).

use super::common::{any, LinearBlock, Lti};
use crate::block::{Block, BlockType, Feedthrough, StateSpec};
use crate::params::{ParamSpec, Params};
use crate::units::ANY;

pub const TYPE: BlockType = BlockType {
    name: "Blocks.Continuous.Integrator",
    description: "Output the integral of the input signal: der(y) = k*u",
    params: specs,
    build,
};

fn specs() -> Vec<ParamSpec> {
    vec![
        ParamSpec::real("k", "", 1.0, "Integrator gain"),
        ParamSpec::real("y_start", "", 0.0, "Initial value of the output"),
    ]
}

fn build(p: &Params) -> Result<Box<dyn Block>, String> {
    let mut lti = Lti::zeros(1, 1, 1);
    lti.b[0] = p.real("k");
    lti.c[0] = 1.0;
    Ok(LinearBlock::new(
        TYPE.name,
        p,
        vec![any("u", "Input signal")],
        vec![any("y", "Integral of the input times k")],
        vec![StateSpec::new(
            "x",
            ANY,
            "Integrator state (= y)",
            p.real("y_start"),
        )],
        lti,
        Feedthrough::None,
    ))
}

#[cfg(test)]
mod tests {
    use crate::testbench::{Signal, TestBench};

    #[test]
    fn integrates_a_cosine() {
        let mut b = TestBench::library(
            "Blocks.Continuous.Integrator",
            &[("k", 2.0), ("y_start", 1.0)],
        )
        .unwrap();
        b.input("u", Signal::function(|t| (3.0 * t).cos()));
        b.tolerance(1e-10, 1e-12).interval(0.01);
        let out = b.run(2.0).unwrap();
        for (t, y) in out.time.iter().zip(out.column("y").unwrap()) {
            let e = 1.0 + 2.0 / 3.0 * (3.0 * t).sin();
            assert!((y - e).abs() < 1e-7, "t = {t}: {y} vs {e}");
        }
        assert_eq!(out.column("x"), out.column("y"));
    }
}
