//! `Blocks.Math.Feedback`: `y = u1 − u2` (reference minus measurement).

use super::common::{any, LinearBlock, Lti};
use crate::block::{Block, BlockType, Feedthrough};
use crate::params::{ParamSpec, Params};

pub const TYPE: BlockType = BlockType {
    name: "Blocks.Math.Feedback",
    description: "Output the difference of the commanded and the feedback signal: y = u1 - u2",
    params: specs,
    build,
};

fn specs() -> Vec<ParamSpec> {
    vec![]
}

fn build(p: &Params) -> Result<Box<dyn Block>, String> {
    Ok(LinearBlock::new(
        TYPE.name,
        p,
        vec![any("u1", "Commanded signal"), any("u2", "Feedback signal")],
        vec![any("y", "Difference u1 - u2")],
        vec![],
        Lti::gain(&[vec![1.0, -1.0]], 2),
        Feedthrough::All,
    ))
}

#[cfg(test)]
mod tests {
    use crate::testbench::{Signal, TestBench};

    #[test]
    fn subtracts() {
        let mut b = TestBench::library("Blocks.Math.Feedback", &[] as &[(&str, f64)]).unwrap();
        b.input("u1", Signal::Constant(5.0));
        b.input("u2", Signal::function(|t| 2.0 * t));
        b.interval(0.1);
        let out = b.run(1.0).unwrap();
        for (t, y) in out.time.iter().zip(out.column("y").unwrap()) {
            assert!((y - (5.0 - 2.0 * t)).abs() < 1e-14);
        }
    }
}
