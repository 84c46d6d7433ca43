//! `Blocks.Math.Gain`: `y = k·u`.

use super::common::{any, LinearBlock, Lti};
use crate::block::{Block, BlockType};
use crate::params::{ParamSpec, Params};

pub const TYPE: BlockType = BlockType {
    name: "Blocks.Math.Gain",
    description: "Output the product of a gain value with the input signal: y = k*u",
    params: specs,
    build,
};

fn specs() -> Vec<ParamSpec> {
    vec![ParamSpec::real(
        "k",
        "",
        1.0,
        "Gain value multiplied with the input signal",
    )]
}

fn build(p: &Params) -> Result<Box<dyn Block>, String> {
    let lti = Lti::gain(&[vec![p.real("k")]], 1);
    Ok(LinearBlock::new(
        TYPE.name,
        p,
        vec![any("u", "Input signal")],
        vec![any("y", "Output signal k*u")],
        vec![],
        lti,
        crate::block::Feedthrough::All,
    ))
}

#[cfg(test)]
mod tests {
    use crate::testbench::{Signal, TestBench};

    #[test]
    fn multiplies() {
        let mut b = TestBench::library("Blocks.Math.Gain", &[("k", -3.0)]).unwrap();
        b.input("u", Signal::function(|t| t * t));
        b.interval(0.1);
        let out = b.run(1.0).unwrap();
        for (t, y) in out.time.iter().zip(out.column("y").unwrap()) {
            assert!((y + 3.0 * t * t).abs() < 1e-14);
        }
    }
}
