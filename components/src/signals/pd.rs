//! `Blocks.Continuous.PD`: proportional-derivative controller with a first-order
//! roll-off on the derivative, in the parametrisation of Modelica's PID:
//! `y = k·(1 + Td·s/(1 + s·Td/Nd))·u`. Realisation: `ẋ = (u − x)/Tf` with
//! `Tf = Td/Nd`, `y = k·u + k·Nd·(u − x)`. For the magnetic-bearing form with both terms
//! rolled off see `Blocks.Continuous.PDRollOff`.

use super::common::{any, LinearBlock, Lti};
use crate::block::{Block, BlockType, Feedthrough, StateSpec};
use crate::params::{ParamSpec, Params};
use crate::units::ANY;

pub const TYPE: BlockType = BlockType {
    name: "Blocks.Continuous.PD",
    description: "PD controller with filtered derivative: y = k*(1 + Td*s/(1 + s*Td/Nd))*u",
    params: specs,
    build,
};

fn specs() -> Vec<ParamSpec> {
    vec![
        ParamSpec::real("k", "", 1.0, "Gain of the controller"),
        ParamSpec::real("Td", "s", 0.1, "Time constant of the derivative block").positive(),
        ParamSpec::real(
            "Nd",
            "1",
            10.0,
            "The higher Nd, the more ideal the derivative block (roll-off at Nd/Td)",
        )
        .positive(),
    ]
}

fn build(p: &Params) -> Result<Box<dyn Block>, String> {
    let (k, td, nd) = (p.real("k"), p.real("Td"), p.real("Nd"));
    let tf = td / nd;
    let mut lti = Lti::zeros(1, 1, 1);
    lti.a[0] = -1.0 / tf;
    lti.b[0] = 1.0 / tf;
    lti.c[0] = -k * nd;
    lti.d[0] = k * (1.0 + nd);
    Ok(LinearBlock::new(
        TYPE.name,
        p,
        vec![any("u", "Control error")],
        vec![any("y", "Controller output")],
        vec![StateSpec::new("x", ANY, "Derivative filter state", 0.0)],
        lti,
        Feedthrough::All,
    ))
}

#[cfg(test)]
mod tests {
    use crate::testbench::{Signal, TestBench};

    #[test]
    fn step_response() {
        let (k, td, nd) = (2.0, 0.05, 5.0);
        let mut b = TestBench::library("Blocks.Continuous.PD", &[("k", k), ("Td", td), ("Nd", nd)])
            .unwrap();
        b.input("u", Signal::step(0.0, 1.0));
        b.tolerance(1e-10, 1e-12).interval(0.001);
        let out = b.run(0.1).unwrap();
        for (t, y) in out.time.iter().zip(out.column("y").unwrap()) {
            let e = k + k * nd * (-t * nd / td).exp();
            assert!((y - e).abs() < 1e-6, "t = {t}: {y} vs {e}");
        }
    }
}
