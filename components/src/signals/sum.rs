//! `Blocks.Math.Sum`: `y = Σ k[i]·u[i]` over a vector input whose size is the length of
//! `k` (use `k = {1, -1, 1}` for signs).

use super::common::{any, any_vec, LinearBlock, Lti};
use crate::block::{Block, BlockType, Feedthrough};
use crate::params::{ParamSpec, Params};

pub const TYPE: BlockType = BlockType {
    name: "Blocks.Math.Sum",
    description: "Output the weighted sum of the elements of the input vector: y = k*u",
    params: specs,
    build,
};

fn specs() -> Vec<ParamSpec> {
    vec![ParamSpec::vector(
        "k",
        "",
        vec![1.0, 1.0],
        "Gains (signs) of the input elements; the input has size(k) elements",
    )]
}

fn build(p: &Params) -> Result<Box<dyn Block>, String> {
    let k = p.vector("k");
    if k.is_empty() {
        return Err("k: needs at least one element".into());
    }
    Ok(LinearBlock::new(
        TYPE.name,
        p,
        vec![any_vec("u", k.len(), "Input signal vector")],
        vec![any("y", "Weighted sum of the inputs")],
        vec![],
        Lti::gain(&[k.to_vec()], k.len()),
        Feedthrough::All,
    ))
}

#[cfg(test)]
mod tests {
    use crate::params::ParamValue;
    use crate::testbench::{Signal, TestBench};

    #[test]
    fn sums_with_signs() {
        let k = ParamValue::Vector(vec![1.0, -1.0, 0.5]);
        let mut b = TestBench::library("Blocks.Math.Sum", &[("k", k)]).unwrap();
        b.input("u[1]", Signal::Constant(1.0));
        b.input("u[2]", Signal::function(|t| t));
        b.input("u[3]", Signal::Constant(4.0));
        b.interval(0.1);
        let out = b.run(1.0).unwrap();
        for (t, y) in out.time.iter().zip(out.column("y").unwrap()) {
            assert!((y - (3.0 - t)).abs() < 1e-14);
        }
    }
}
