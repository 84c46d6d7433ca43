//! `Blocks.Routing.Demux`: splits a vector input `u` of size `sum(n)` into output ports
//! `y1`, `y2`, … of sizes `n[1]`, `n[2]`, ….

use super::common::{any_vec, LinearBlock, Lti};
use super::mux::sizes;
use crate::block::{Block, BlockType, Feedthrough};
use crate::params::{ParamSpec, Params};

pub const TYPE: BlockType = BlockType {
    name: "Blocks.Routing.Demux",
    description: "Split a vector input u into output ports y1, y2, ... of sizes n",
    params: specs,
    build,
};

fn specs() -> Vec<ParamSpec> {
    vec![ParamSpec::vector(
        "n",
        "1",
        vec![1.0, 1.0],
        "Sizes of the output ports y1, y2, ...",
    )
    .range(1.0, 1e6)
    .structural()]
}

fn build(p: &Params) -> Result<Box<dyn Block>, String> {
    let n = sizes(p.vector("n"))?;
    let total: usize = n.iter().sum();
    let outputs = n
        .iter()
        .enumerate()
        .map(|(i, k)| any_vec(&format!("y{}", i + 1), *k, "Part of the input vector"))
        .collect();
    let ident: Vec<Vec<f64>> = (0..total)
        .map(|i| (0..total).map(|j| f64::from(u8::from(i == j))).collect())
        .collect();
    Ok(LinearBlock::new(
        TYPE.name,
        p,
        vec![any_vec("u", total, "Vector to split")],
        outputs,
        vec![],
        Lti::gain(&ident, total),
        Feedthrough::Pairs((0..total).map(|i| (i, i)).collect()),
    ))
}

#[cfg(test)]
mod tests {
    use crate::params::ParamValue;
    use crate::testbench::{Signal, TestBench};

    #[test]
    fn splits() {
        let mut b = TestBench::library(
            "Blocks.Routing.Demux",
            &[("n", ParamValue::Vector(vec![2.0, 1.0]))],
        )
        .unwrap();
        b.input("u[1]", Signal::Constant(1.0));
        b.input("u[2]", Signal::Constant(2.0));
        b.input("u[3]", Signal::function(|t| 3.0 * t));
        b.interval(0.5);
        let out = b.run(1.0).unwrap();
        assert_eq!(out.column("y1[1]").unwrap(), &[1.0, 1.0, 1.0]);
        assert_eq!(out.column("y1[2]").unwrap(), &[2.0, 2.0, 2.0]);
        assert_eq!(out.column("y2").unwrap(), &[0.0, 1.5, 3.0]);
    }
}
