//! `Blocks.Sources.Constant`: `y = k`.

use super::common::any;
use super::source::TimeSource;
use crate::block::{Block, BlockType};
use crate::params::{ParamSpec, Params};

pub const TYPE: BlockType = BlockType {
    name: "Blocks.Sources.Constant",
    description: "Constant output signal y = k",
    params: specs,
    build,
};

fn specs() -> Vec<ParamSpec> {
    vec![ParamSpec::real("k", "", 1.0, "Constant output value")]
}

fn build(p: &Params) -> Result<Box<dyn Block>, String> {
    let k = p.real("k");
    Ok(TimeSource::boxed(
        TYPE.name,
        p,
        any("y", "Constant output signal"),
        Box::new(move |_| k),
        vec![],
    ))
}

#[cfg(test)]
mod tests {
    use crate::testbench::TestBench;

    #[test]
    fn holds_its_value() {
        let mut b = TestBench::library("Blocks.Sources.Constant", &[("k", 2.5)]).unwrap();
        let out = b.run(1.0).unwrap();
        let y = out.column("y").unwrap();
        assert!(y.len() > 10);
        assert!(y.iter().all(|v| *v == 2.5));
    }
}
