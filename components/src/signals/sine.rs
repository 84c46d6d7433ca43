//! `Blocks.Sources.Sine`: `y = offset + amplitude·sin(2π·f·(t − startTime) + phase)` from
//! `startTime` on, `offset` before.

use super::common::any;
use super::source::TimeSource;
use crate::block::{Block, BlockType};
use crate::params::{ParamSpec, Params};

pub const TYPE: BlockType = BlockType {
    name: "Blocks.Sources.Sine",
    description: "Sine wave: offset + amplitude*sin(2*pi*f*(t - startTime) + phase)",
    params: specs,
    build,
};

fn specs() -> Vec<ParamSpec> {
    vec![
        ParamSpec::real("amplitude", "", 1.0, "Amplitude of the sine wave"),
        ParamSpec::real("f", "Hz", 1.0, "Frequency of the sine wave").non_negative(),
        ParamSpec::real("phase", "rad", 0.0, "Phase of the sine wave"),
        ParamSpec::real("offset", "", 0.0, "Offset of the output"),
        ParamSpec::real("startTime", "s", 0.0, "Output = offset before startTime"),
    ]
}

fn build(p: &Params) -> Result<Box<dyn Block>, String> {
    let (a, f, ph, o, t0) = (
        p.real("amplitude"),
        p.real("f"),
        p.real("phase"),
        p.real("offset"),
        p.real("startTime"),
    );
    let w = 2.0 * std::f64::consts::PI * f;
    Ok(TimeSource::boxed(
        TYPE.name,
        p,
        any("y", "Sine signal"),
        Box::new(move |t| {
            if t < t0 {
                o
            } else {
                o + a * (w * (t - t0) + ph).sin()
            }
        }),
        vec![t0],
    ))
}

#[cfg(test)]
mod tests {
    use crate::testbench::TestBench;
    use std::f64::consts::PI;

    #[test]
    fn matches_the_formula() {
        let mut b = TestBench::library(
            "Blocks.Sources.Sine",
            &[
                ("amplitude", 2.0),
                ("f", 3.0),
                ("phase", 0.4),
                ("offset", 0.5),
                ("startTime", 0.1),
            ],
        )
        .unwrap();
        b.interval(0.005);
        let out = b.run(1.0).unwrap();
        for (t, y, before) in super::super::common::samples(&out, "y") {
            let e = if t < 0.1 || before {
                0.5
            } else {
                0.5 + 2.0 * (2.0 * PI * 3.0 * (t - 0.1) + 0.4).sin()
            };
            assert!((y - e).abs() < 1e-12, "t = {t}");
        }
    }
}
