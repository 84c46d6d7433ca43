//! `Blocks.Math.Add`: `y = k1·u1 + k2·u2`.

use super::common::{any, LinearBlock, Lti};
use crate::block::{Block, BlockType, Feedthrough};
use crate::params::{ParamSpec, Params};

pub const TYPE: BlockType = BlockType {
    name: "Blocks.Math.Add",
    description: "Output the sum of the two inputs: y = k1*u1 + k2*u2",
    params: specs,
    build,
};

fn specs() -> Vec<ParamSpec> {
    vec![
        ParamSpec::real("k1", "", 1.0, "Gain of input signal 1"),
        ParamSpec::real("k2", "", 1.0, "Gain of input signal 2"),
    ]
}

fn build(p: &Params) -> Result<Box<dyn Block>, String> {
    Ok(LinearBlock::new(
        TYPE.name,
        p,
        vec![any("u1", "Input signal 1"), any("u2", "Input signal 2")],
        vec![any("y", "Output signal k1*u1 + k2*u2")],
        vec![],
        Lti::gain(&[vec![p.real("k1"), p.real("k2")]], 2),
        Feedthrough::All,
    ))
}

#[cfg(test)]
mod tests {
    use crate::testbench::{Signal, TestBench};

    #[test]
    fn adds_with_gains() {
        let mut b = TestBench::library("Blocks.Math.Add", &[("k1", 2.0), ("k2", -1.0)]).unwrap();
        b.input("u1", Signal::function(|t| t));
        b.input("u2", Signal::Constant(3.0));
        b.interval(0.1);
        let out = b.run(1.0).unwrap();
        for (t, y) in out.time.iter().zip(out.column("y").unwrap()) {
            assert!((y - (2.0 * t - 3.0)).abs() < 1e-14);
        }
    }
}
