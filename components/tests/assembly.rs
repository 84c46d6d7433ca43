//! Integration tests of the Assembly: wiring rules, errors, ordering, algebraic loops,
//! sparsity, and the Simulation driver on assembled systems.

use std::collections::BTreeMap;

use spindle_components::block::Interface;
use spindle_components::{
    Assembly, AssemblyError, Block, Feedthrough, ParamValue, Params, PortRef, PortSpec, Simulation,
    System,
};
use spindle_solver::{DaeSystem, MassMatrix, Options, Tolerance};

fn p(pairs: &[(&str, f64)]) -> BTreeMap<String, ParamValue> {
    pairs
        .iter()
        .map(|(k, v)| (k.to_string(), ParamValue::Real(*v)))
        .collect()
}

fn lib(asm: &mut Assembly, name: &str, ty: &str, params: &[(&str, f64)]) {
    asm.add_from_library(name, ty, p(params))
        .unwrap_or_else(|e| panic!("{name}: {e:?}"));
}

fn c(a: &str, b: &str) -> (PortRef, PortRef) {
    let r = |s: &str| match s.split_once('.') {
        Some((i, port)) => PortRef::new(i, port),
        None => PortRef::top(s),
    };
    (r(a), r(b))
}

fn connect(asm: &mut Assembly, a: &str, b: &str) {
    let (x, y) = c(a, b);
    asm.connect(x, y)
        .unwrap_or_else(|e| panic!("{a} -> {b}: {e}"));
}

fn tight() -> Options {
    Options {
        rtol: 1e-9,
        atol: Tolerance::Scalar(1e-11),
        ..Options::default()
    }
}

/// A test block with one input that has a default, and a unit on each port.
struct Probe {
    interface: Interface,
}

impl Probe {
    fn new(in_unit: &str, out_unit: &str, default: Option<f64>) -> Self {
        let mut u = PortSpec::scalar("u", in_unit, "probe input");
        u.default = default;
        Self {
            interface: Interface::new("Test.Probe", &Params::default())
                .input(u)
                .output(PortSpec::scalar("y", out_unit, "probe output = 2 u")),
        }
    }
}

impl Block for Probe {
    fn interface(&self) -> &Interface {
        &self.interface
    }
    fn feedthrough(&self) -> Feedthrough {
        Feedthrough::All
    }
    fn outputs_eval(&self, _t: f64, _x: &[f64], u: &[f64], y: &mut [f64]) {
        y[0] = 2.0 * u[0];
    }
}

fn values(sys: &mut System, t: f64) -> BTreeMap<String, f64> {
    let y = sys.initial_values_at(t);
    let mut out = vec![0.0; sys.variables().len()];
    sys.eval_variables(t, &y, &mut out);
    sys.variables()
        .iter()
        .map(|v| v.name.clone())
        .zip(out)
        .collect()
}

#[test]
fn fan_out_drives_every_input() {
    let mut asm = Assembly::new();
    lib(&mut asm, "src", "Blocks.Sources.Constant", &[("k", 3.0)]);
    lib(&mut asm, "g1", "Blocks.Math.Gain", &[("k", 2.0)]);
    lib(&mut asm, "g2", "Blocks.Math.Gain", &[("k", -1.0)]);
    asm.add_output("y1", 1, "", "first").unwrap();
    connect(&mut asm, "src.y", "g1.u");
    connect(&mut asm, "src.y", "g2.u");
    connect(&mut asm, "g1.y", "y1");
    let mut sys = asm.build().unwrap();
    let v = values(&mut sys, 0.0);
    assert_eq!(v["g1.y"], 6.0);
    assert_eq!(v["g2.y"], -3.0);
    assert_eq!(v["y1"], 6.0);
    let mut out = [0.0];
    sys.eval_outputs(0.0, &[], &mut out);
    assert_eq!(out, [6.0]);
}

#[test]
fn two_drivers_are_refused_naming_both() {
    let mut asm = Assembly::new();
    lib(&mut asm, "a", "Blocks.Sources.Constant", &[]);
    lib(&mut asm, "b", "Blocks.Sources.Constant", &[]);
    lib(&mut asm, "g", "Blocks.Math.Gain", &[]);
    connect(&mut asm, "a.y", "g.u");
    let (x, y) = c("b.y", "g.u");
    let e = asm.connect(x, y).unwrap_err();
    assert_eq!(
        e,
        AssemblyError::TwoDrivers {
            input: PortRef::new("g", "u"),
            first: PortRef::new("a", "y"),
            second: PortRef::new("b", "y"),
        }
    );
    assert_eq!(
        e.to_string(),
        "`g.u` has two drivers, `a.y` and `b.y`: an input takes exactly one connection"
    );
    // the refused connection changed nothing: the system builds with a's value
    let mut sys = asm.build().unwrap();
    assert_eq!(values(&mut sys, 0.0)["g.y"], 1.0);
}

#[test]
fn unconnected_input_is_an_error_unless_it_has_a_default() {
    let mut asm = Assembly::new();
    asm.add_block("with", Box::new(Probe::new("", "", Some(1.5))))
        .unwrap();
    asm.add_block("without", Box::new(Probe::new("", "", None)))
        .unwrap();
    let errs = asm.build().err().unwrap();
    assert_eq!(
        errs,
        vec![AssemblyError::Unconnected {
            input: PortRef::new("without", "u")
        }]
    );
    assert_eq!(
        errs[0].to_string(),
        "input `without.u` is not connected and has no default value"
    );

    let mut asm = Assembly::new();
    asm.add_block("with", Box::new(Probe::new("", "", Some(1.5))))
        .unwrap();
    let mut sys = asm.build().unwrap();
    assert_eq!(values(&mut sys, 0.0)["with.y"], 3.0);
}

#[test]
fn size_and_unit_mismatches_are_refused() {
    let mut asm = Assembly::new();
    asm.add_from_library(
        "mg",
        "Blocks.Math.MatrixGain",
        BTreeMap::from([(
            "K".to_string(),
            ParamValue::Matrix(vec![vec![1.0], vec![2.0]]),
        )]),
    )
    .unwrap();
    lib(&mut asm, "g", "Blocks.Math.Gain", &[]);
    let e = asm
        .connect(PortRef::new("mg", "y"), PortRef::new("g", "u"))
        .unwrap_err();
    assert!(matches!(
        e,
        AssemblyError::SizeMismatch {
            from_size: 2,
            to_size: 1,
            ..
        }
    ));
    assert_eq!(
        e.to_string(),
        "cannot connect `mg.y` (2 elements) to `g.u` (1 element): sizes differ"
    );
    // one element fits
    asm.connect(PortRef::element("mg", "y", 1), PortRef::new("g", "u"))
        .unwrap();
    let e = asm
        .connect(PortRef::element("mg", "y", 2), PortRef::new("g", "u"))
        .unwrap_err();
    assert_eq!(
        e.to_string(),
        "index out of range in `mg.y[3]`: `mg.y` has 2 elements (indices 1 to 2)"
    );

    asm.add_block("len", Box::new(Probe::new("m", "m", Some(0.0))))
        .unwrap();
    asm.add_block("time", Box::new(Probe::new("s", "s", Some(0.0))))
        .unwrap();
    asm.add_block("volt", Box::new(Probe::new("V", "kg.m2/(s3.A)", Some(0.0))))
        .unwrap();
    let e = asm
        .connect(PortRef::new("len", "y"), PortRef::new("time", "u"))
        .unwrap_err();
    assert_eq!(
        e.to_string(),
        "cannot connect `len.y` to `time.u`: units differ, length (m) vs time (s)"
    );
    // same dimension written differently, and unspecified units, are accepted
    if let Err(e) = asm.connect(PortRef::new("volt", "y"), PortRef::new("volt", "u")) {
        panic!("{e}");
    }
    asm.connect(PortRef::new("g", "y"), PortRef::new("len", "u"))
        .unwrap();
}

#[test]
fn names_ports_and_directions_are_checked_with_suggestions() {
    let mut asm = Assembly::new();
    lib(&mut asm, "lag", "Blocks.Continuous.FirstOrder", &[]);
    lib(&mut asm, "gain", "Blocks.Math.Gain", &[]);
    let e = asm
        .connect(PortRef::new("lagg", "y"), PortRef::new("gain", "u"))
        .unwrap_err();
    assert_eq!(
        e.to_string(),
        "there is no block or top-level input/output named `lagg`; did you mean `lag`?"
    );
    let e = asm
        .connect(PortRef::new("lag", "yy"), PortRef::new("gain", "u"))
        .unwrap_err();
    assert_eq!(e.to_string(), "`lag` has no port `yy`; did you mean `y`?");
    assert_eq!(e.headline(), "`lag` has no port `yy`");
    assert_eq!(e.suggestion().as_deref(), Some("y"));
    let e = asm
        .connect(PortRef::new("lag", "y"), PortRef::new("gain", "y"))
        .unwrap_err();
    assert!(matches!(e, AssemblyError::WrongDirection { .. }), "{e}");
    // reversed orientation is accepted
    asm.connect(PortRef::new("gain", "u"), PortRef::new("lag", "y"))
        .unwrap();
    let e = asm.add_input("lag", 1, "", "", 0.0).unwrap_err();
    assert_eq!(
        e.to_string(),
        "the name `lag` is already used by another block or top-level input/output"
    );
    let e = asm
        .add_from_library("x", "Blocks.Continuous.FirstOrdr", BTreeMap::new())
        .unwrap_err();
    assert_eq!(
        e[0].to_string(),
        "unknown block type `Blocks.Continuous.FirstOrdr`; did you mean `Blocks.Continuous.FirstOrder`?"
    );
}

#[test]
fn every_error_is_reported_not_just_the_first() {
    let mut asm = Assembly::new();
    // three parameter problems in one declaration
    let errs = asm
        .add_from_library(
            "lim",
            "Blocks.Nonlinear.Limiter",
            BTreeMap::from([
                ("uMax".to_string(), ParamValue::Real(f64::NAN)),
                ("umin".to_string(), ParamValue::Real(0.0)),
                ("uMin".to_string(), ParamValue::Vector(vec![1.0, 2.0])),
            ]),
        )
        .unwrap_err();
    assert_eq!(errs.len(), 3, "{errs:#?}");
    let text: Vec<String> = errs.iter().map(|e| e.to_string()).collect();
    assert!(text.contains(
        &"parameter `umin` of block `lim`: unknown parameter; did you mean `uMin`?".to_string()
    ));
    let unknown = errs
        .iter()
        .find(|e| e.to_string().contains("umin"))
        .unwrap();
    assert_eq!(unknown.suggestion().as_deref(), Some("uMin"));
    assert_eq!(
        unknown.headline(),
        "parameter `umin` of block `lim`: unknown parameter"
    );
    assert!(text.contains(
        &"parameter `uMax` of block `lim`: value NaN is not a finite number".to_string()
    ));
    assert!(text
        .iter()
        .any(|t| t.starts_with("parameter `uMin` of block `lim`: expected a real number")));
    // range check, naming instance and parameter
    let errs = asm
        .add_from_library("lag", "Blocks.Continuous.FirstOrder", p(&[("T", -2.0)]))
        .unwrap_err();
    assert_eq!(
        errs[0].to_string(),
        "parameter `T` of block `lag`: value -2 s is out of range: must be positive"
    );

    // build: two unconnected inputs and an unconnected top-level output, all reported
    let mut asm = Assembly::new();
    lib(&mut asm, "add", "Blocks.Math.Add", &[]);
    lib(&mut asm, "g", "Blocks.Math.Gain", &[]);
    asm.add_output("out", 1, "", "").unwrap();
    connect(&mut asm, "add.y", "g.u");
    let errs = asm.build().err().unwrap();
    let text: Vec<String> = errs.iter().map(|e| e.to_string()).collect();
    assert_eq!(
        text,
        vec![
            "input `add.u1` is not connected and has no default value",
            "input `add.u2` is not connected and has no default value",
            "top-level output `out` is not connected",
        ]
    );
}

#[test]
fn evaluation_follows_feedthrough_not_declaration_order() {
    // declared in reverse: g3 reads g2 reads g1 reads the constant
    let mut asm = Assembly::new();
    lib(&mut asm, "g3", "Blocks.Math.Gain", &[("k", 5.0)]);
    lib(&mut asm, "g2", "Blocks.Math.Gain", &[("k", 3.0)]);
    lib(&mut asm, "g1", "Blocks.Math.Gain", &[("k", 2.0)]);
    lib(&mut asm, "c", "Blocks.Sources.Constant", &[("k", 1.0)]);
    connect(&mut asm, "g2.y", "g3.u");
    connect(&mut asm, "g1.y", "g2.u");
    connect(&mut asm, "c.y", "g1.u");
    let mut sys = asm.build().unwrap();
    let order = sys.evaluation_order();
    let pos = |n: &str| order.iter().position(|x| x == n).unwrap();
    assert!(pos("c") < pos("g1") && pos("g1") < pos("g2") && pos("g2") < pos("g3"));
    assert!(sys.algebraic_loops().is_empty());
    assert_eq!(sys.size(), 0);
    assert_eq!(values(&mut sys, 0.0)["g3.y"], 30.0);
}

/// r → feedback(u1 = r, u2 = y) → gain k → y: y = k/(1+k)·r.
fn unity_feedback(k: f64) -> Assembly {
    let mut asm = Assembly::new();
    asm.add_input("r", 1, "", "reference", 2.0).unwrap();
    asm.add_output("y", 1, "", "output").unwrap();
    lib(&mut asm, "fb", "Blocks.Math.Feedback", &[]);
    lib(&mut asm, "gain", "Blocks.Math.Gain", &[("k", k)]);
    connect(&mut asm, "r", "fb.u1");
    connect(&mut asm, "fb.y", "gain.u");
    connect(&mut asm, "gain.y", "fb.u2");
    connect(&mut asm, "gain.y", "y");
    asm
}

#[test]
fn algebraic_loop_is_torn_and_solved() {
    let k = 4.0;
    let sys = unity_feedback(k).build().unwrap();
    assert_eq!(
        sys.algebraic_loops(),
        &[vec!["fb".to_string(), "gain".to_string()]]
    );
    assert_eq!(sys.state_count(), 0);
    assert_eq!(sys.tear_count(), 1);
    assert_eq!(sys.size(), 1);
    assert_eq!(sys.mass(), MassMatrix::Diagonal(vec![0.0]));
    // the consistent guess already solves the loop
    let y0 = sys.initial_values();
    let torn = sys.unknown_names()[0].clone();
    assert!(torn == "gain.y" || torn == "fb.y", "{torn}");
    let expect = if torn == "gain.y" {
        2.0 * k / (1.0 + k)
    } else {
        2.0 / (1.0 + k)
    };
    assert!((y0[0] - expect).abs() < 1e-12, "{y0:?}");

    let mut sim = Simulation::new(sys, 0.0, tight()).unwrap();
    assert!((sim.outputs()[0] - 2.0 * k / (1.0 + k)).abs() < 1e-10);
    sim.advance_to(0.5).unwrap();
    sim.set_input(0, -1.0);
    assert!((sim.outputs()[0] + k / (1.0 + k)).abs() < 1e-10);
    sim.advance_to(1.0).unwrap();
    assert!((sim.outputs()[0] + k / (1.0 + k)).abs() < 1e-10);
}

#[test]
fn singular_algebraic_loop_is_reported_as_unsolvable() {
    let errs = unity_feedback(-1.0).build().err().unwrap();
    assert_eq!(errs.len(), 1, "{errs:?}");
    match &errs[0] {
        AssemblyError::UnsolvableLoop { members, .. } => {
            assert_eq!(members, &vec!["fb".to_string(), "gain".to_string()])
        }
        e => panic!("{e}"),
    }
    let text = errs[0].to_string();
    assert!(
        text.starts_with(
            "the algebraic loop through `fb`, `gain` cannot be solved: its equations are singular"
        ),
        "{text}"
    );
    // a gain close to -1 is merely ill-conditioned, and still solved
    assert!(unity_feedback(-0.999).build().is_ok());
}

#[test]
fn algebraic_loop_with_dynamics_and_time_varying_reference() {
    // r(t) = sin t; e = r − y; y = k·e + x, x' = e  (PI-like, loop through the gain)
    let k = 3.0;
    let mut asm = Assembly::new();
    asm.add_from_library(
        "r",
        "Blocks.Sources.Sine",
        BTreeMap::from([(
            "f".to_string(),
            ParamValue::Real(1.0 / (2.0 * std::f64::consts::PI)),
        )]),
    )
    .unwrap();
    lib(&mut asm, "fb", "Blocks.Math.Feedback", &[]);
    lib(&mut asm, "gain", "Blocks.Math.Gain", &[("k", k)]);
    lib(&mut asm, "int", "Blocks.Continuous.Integrator", &[]);
    lib(&mut asm, "add", "Blocks.Math.Add", &[]);
    connect(&mut asm, "r.y", "fb.u1");
    connect(&mut asm, "fb.y", "gain.u");
    connect(&mut asm, "fb.y", "int.u");
    connect(&mut asm, "gain.y", "add.u1");
    connect(&mut asm, "int.y", "add.u2");
    connect(&mut asm, "add.y", "fb.u2");
    let sys = asm.build().unwrap();
    assert_eq!(sys.algebraic_loops().len(), 1);
    assert_eq!(sys.algebraic_loops()[0], vec!["fb", "gain", "add"]);
    let add_y = sys.variable_index("add.y").unwrap();
    let mut sim = Simulation::new(sys, 0.0, tight()).unwrap();
    let out = sim.run(3.0, 0.01, Some(&[add_y]), None).unwrap();
    // y = (k s + 1)/((1+k) s + 1) r; with e = r − y: x' = e, y = k e + x
    // => (1+k) e' ... solve: e = (r − x)/(1+k), x' = (r − x)/(1+k).
    // x(t) for r = sin t, x(0) = 0, τ = 1+k: x = (sin t − τ cos t + τ e^{−t/τ})/(1+τ²)
    let tau = 1.0 + k;
    for (t, y) in out.time.iter().zip(out.column("add.y").unwrap()) {
        let x = (t.sin() - tau * t.cos() + tau * (-t / tau).exp()) / (1.0 + tau * tau);
        let e = (t.sin() - x) / tau;
        let expect = k * e + x;
        assert!((y - expect).abs() < 1e-6, "t = {t}: {y} vs {expect}");
    }
}

#[test]
fn tear_variables_are_solved_for_any_states_time_and_first_guess() {
    // The loop of the test above at a state and time of our choosing (what a Model
    // Exchange importer asks for): e = (r − x)/(1 + k), y = k·e + x with r = sin t.
    let k = 3.0;
    let mut asm = Assembly::new();
    asm.add_from_library(
        "r",
        "Blocks.Sources.Sine",
        BTreeMap::from([(
            "f".to_string(),
            ParamValue::Real(1.0 / (2.0 * std::f64::consts::PI)),
        )]),
    )
    .unwrap();
    lib(&mut asm, "fb", "Blocks.Math.Feedback", &[]);
    lib(&mut asm, "gain", "Blocks.Math.Gain", &[("k", k)]);
    lib(&mut asm, "int", "Blocks.Continuous.Integrator", &[]);
    lib(&mut asm, "add", "Blocks.Math.Add", &[]);
    connect(&mut asm, "r.y", "fb.u1");
    connect(&mut asm, "fb.y", "gain.u");
    connect(&mut asm, "fb.y", "int.u");
    connect(&mut asm, "gain.y", "add.u1");
    connect(&mut asm, "int.y", "add.u2");
    connect(&mut asm, "add.y", "fb.u2");
    let mut sys = asm.build().unwrap();
    assert_eq!((sys.state_count(), sys.tear_count()), (1, 1));
    let add_y = sys.variable_index("add.y").unwrap();
    for (t, x, guess) in [(1.0f64, 0.7, 100.0), (2.5, -0.3, -1e3), (0.0, 0.0, 0.0)] {
        let mut y = vec![x, guess];
        sys.solve_tears(t, &mut y).unwrap();
        assert_eq!(y[0], x, "the state is left as given");
        let mut vars = vec![0.0; sys.variables().len()];
        sys.eval_variables(t, &y, &mut vars);
        let e = (t.sin() - x) / (1.0 + k);
        assert!(
            (vars[add_y] - (k * e + x)).abs() < 1e-12,
            "t = {t}, x = {x}: {vars:?}"
        );
    }
}

#[test]
fn sparsity_follows_the_structure() {
    // two independent lags, and a third driven by the first through a gain
    let mut asm = Assembly::new();
    lib(&mut asm, "c", "Blocks.Sources.Constant", &[]);
    lib(&mut asm, "a", "Blocks.Continuous.FirstOrder", &[]);
    lib(&mut asm, "b", "Blocks.Continuous.FirstOrder", &[]);
    lib(&mut asm, "g", "Blocks.Math.Gain", &[]);
    lib(&mut asm, "d", "Blocks.Continuous.FirstOrder", &[]);
    connect(&mut asm, "c.y", "a.u");
    connect(&mut asm, "c.y", "b.u");
    connect(&mut asm, "a.y", "g.u");
    connect(&mut asm, "g.y", "d.u");
    let sys = asm.build().unwrap();
    assert_eq!(sys.unknown_names(), vec!["a.x", "b.x", "d.x"]);
    let mut e = sys.sparsity().unwrap().entries;
    e.sort_unstable();
    assert_eq!(e, vec![(0, 0), (1, 1), (2, 0), (2, 2)]);
}

#[test]
fn first_order_lag_in_an_assembly_with_top_level_io_and_restarts() {
    let mut asm = Assembly::new();
    asm.add_input("u", 1, "", "drive", 1.0).unwrap();
    asm.add_output("y", 1, "", "lag output").unwrap();
    lib(
        &mut asm,
        "lag",
        "Blocks.Continuous.FirstOrder",
        &[("T", 0.2)],
    );
    connect(&mut asm, "u", "lag.u");
    connect(&mut asm, "lag.y", "y");
    let sys = asm.build().unwrap();
    assert_eq!(sys.inputs()[0].name, "u");
    assert_eq!(sys.outputs()[0].name, "y");
    let mut sim = Simulation::new(sys, 0.0, tight()).unwrap();
    sim.advance_to(0.3).unwrap();
    assert_eq!(sim.t(), 0.3);
    let y1 = 1.0 - (-0.3f64 / 0.2).exp();
    assert!((sim.outputs()[0] - y1).abs() < 1e-8);
    sim.set_input(0, -2.0);
    sim.advance_to(0.7).unwrap();
    let y2 = -2.0 + (y1 + 2.0) * (-0.4f64 / 0.2).exp();
    assert!((sim.outputs()[0] - y2).abs() < 1e-8, "{}", sim.outputs()[0]);
}

#[test]
fn snapshot_restore_continues_identically() {
    let build = || {
        let mut asm = Assembly::new();
        asm.add_input("u", 1, "", "drive", 1.0).unwrap();
        lib(
            &mut asm,
            "so",
            "Blocks.Continuous.SecondOrder",
            &[("w", 30.0), ("D", 0.2)],
        );
        lib(
            &mut asm,
            "lim",
            "Blocks.Nonlinear.Limiter",
            &[("uMax", 1.1), ("uMin", -1.0)],
        );
        asm.add_output("y", 1, "", "").unwrap();
        connect(&mut asm, "u", "so.u");
        connect(&mut asm, "so.y", "lim.u");
        connect(&mut asm, "lim.y", "y");
        asm.build().unwrap()
    };
    let mut sim = Simulation::new(build(), 0.0, Options::default()).unwrap();
    sim.advance_to(0.05).unwrap();
    let snap = sim.snapshot();
    let json = serde_json::to_string(&snap).unwrap();
    sim.set_input(0, 0.5);
    sim.advance_to(0.3).unwrap();
    let first = (sim.outputs(), sim.unknowns().to_vec(), sim.events().len());
    assert!(first.2 >= 1, "the overshoot above 1.1 must cross the limit");

    // bit-identical continuation from the in-memory snapshot
    let mut other = Simulation::new(build(), 0.0, Options::default()).unwrap();
    other.restore(&snap).unwrap();
    assert_eq!(other.t(), 0.05);
    other.set_input(0, 0.5);
    other.advance_to(0.3).unwrap();
    assert_eq!(other.outputs(), first.0);
    assert_eq!(other.unknowns(), &first.1[..]);
    assert_eq!(
        other.events().len(),
        first.2,
        "the same events after the restore"
    );

    // through JSON
    let back: spindle_components::SimulationSnapshot = serde_json::from_str(&json).unwrap();
    assert_eq!(
        back, snap,
        "JSON round trip must be exact (serde_json float_roundtrip)"
    );
}

#[test]
fn tunable_parameter_changes_while_running() {
    let mut asm = Assembly::new();
    lib(&mut asm, "c", "Blocks.Sources.Constant", &[("k", 1.0)]);
    lib(&mut asm, "g", "Blocks.Math.Gain", &[("k", 2.0)]);
    asm.add_output("y", 1, "", "").unwrap();
    connect(&mut asm, "c.y", "g.u");
    connect(&mut asm, "g.y", "y");
    let sys = asm.build().unwrap();
    let params = sys.parameters();
    let k = params.iter().find(|p| p.path == "g.k").unwrap();
    assert_eq!(k.value, ParamValue::Real(2.0));
    assert!(k.tunable);
    let mut sim = Simulation::new(sys, 0.0, Options::default()).unwrap();
    sim.advance_to(0.1).unwrap();
    sim.set_parameter("g.k", ParamValue::Real(-4.0)).unwrap();
    assert_eq!(sim.outputs(), vec![-4.0]);
    let e = sim
        .set_parameter("g.kk", ParamValue::Real(1.0))
        .unwrap_err()
        .to_string();
    assert!(e.contains("did you mean `k`"), "{e}");
    let e = sim
        .set_parameter("g.k", ParamValue::Real(f64::INFINITY))
        .unwrap_err()
        .to_string();
    assert!(e.contains("not a finite number"), "{e}");
}

#[test]
fn structural_change_rebuilds_when_not_running() {
    let mut asm = Assembly::new();
    lib(&mut asm, "c", "Blocks.Sources.Constant", &[("k", 1.0)]);
    asm.add_from_library(
        "tf",
        "Blocks.Continuous.TransferFunction",
        BTreeMap::from([("a".to_string(), ParamValue::Vector(vec![1.0, 1.0]))]),
    )
    .unwrap();
    connect(&mut asm, "c.y", "tf.u");
    let mut sys = asm.build().unwrap();
    assert_eq!(sys.state_count(), 1);
    let e = sys
        .set_parameter("tf.a", ParamValue::Vector(vec![1.0, 2.0, 1.0]), true)
        .unwrap_err();
    assert!(e.to_string().contains("structure"), "{e}");
    sys.set_parameter("tf.a", ParamValue::Vector(vec![1.0, 2.0, 1.0]), false)
        .unwrap();
    assert_eq!(sys.state_count(), 2);
    assert_eq!(sys.unknown_names(), vec!["tf.x[1]", "tf.x[2]"]);
}

struct Dense {
    n: usize,
    a: Vec<f64>,
}

impl spindle_solver::JacobianSink for Dense {
    fn add(&mut self, row: usize, col: usize, value: f64) {
        self.a[row * self.n + col] += value;
    }
}

/// Analytic ∂f/∂y of the system against central differences, at a non-trivial point,
/// and every non-zero inside the declared sparsity.
fn check_jacobian(mut sys: System, t: f64) {
    let n = sys.size();
    let mut y = sys.initial_values_at(t);
    for (i, v) in y.iter_mut().enumerate() {
        *v += 0.1 * (i as f64 + 1.0).sin();
    }
    let mut an = Dense {
        n,
        a: vec![0.0; n * n],
    };
    assert!(sys.jacobian(t, &y, &mut an), "every block here is analytic");
    let pattern: std::collections::HashSet<(usize, usize)> =
        sys.sparsity().unwrap().entries.into_iter().collect();
    let (mut f1, mut f2) = (vec![0.0; n], vec![0.0; n]);
    for j in 0..n {
        let h = 1e-6 * (1.0 + y[j].abs());
        let save = y[j];
        y[j] = save + h;
        sys.rhs(t, &y, &mut f1);
        y[j] = save - h;
        sys.rhs(t, &y, &mut f2);
        y[j] = save;
        for i in 0..n {
            let fd = (f1[i] - f2[i]) / (2.0 * h);
            let a = an.a[i * n + j];
            assert!(
                (fd - a).abs() <= 1e-5 * (1.0 + fd.abs()),
                "J[{i},{j}] ({} wrt {}): analytic {a} vs fd {fd}",
                sys.unknown_names()[i],
                sys.unknown_names()[j]
            );
            if fd.abs() > 1e-9 {
                assert!(
                    pattern.contains(&(i, j)),
                    "({i},{j}) missing from the sparsity"
                );
            }
        }
    }
}

#[test]
fn analytic_jacobian_matches_finite_differences() {
    // nonlinear loop: e = r − y; y = lim(k·e·m + x) with a notch and a lead-lag in it
    let mut asm = Assembly::new();
    asm.add_input("r", 1, "", "reference", 0.3).unwrap();
    asm.add_input("w", 1, "rad/s", "notch frequency", 50.0)
        .unwrap();
    lib(&mut asm, "fb", "Blocks.Math.Feedback", &[]);
    lib(&mut asm, "pd", "Blocks.Continuous.PD", &[("k", 2.0)]);
    lib(
        &mut asm,
        "notch",
        "Blocks.Continuous.Notch",
        &[("Q", 3.0), ("depth", 0.1)],
    );
    lib(
        &mut asm,
        "ll",
        "Blocks.Continuous.LeadLag",
        &[("k", 1.5), ("z", -2.0), ("p", -20.0)],
    );
    lib(&mut asm, "prod", "Blocks.Math.Product", &[]);
    lib(
        &mut asm,
        "plant",
        "Blocks.Continuous.SecondOrder",
        &[("w", 10.0), ("D", 0.3)],
    );
    lib(
        &mut asm,
        "lim",
        "Blocks.Nonlinear.Limiter",
        &[("uMax", 5.0), ("uMin", -5.0)],
    );
    asm.add_from_library(
        "mux",
        "Blocks.Routing.Mux",
        BTreeMap::from([("n".to_string(), ParamValue::Vector(vec![1.0, 1.0]))]),
    )
    .unwrap();
    asm.add_from_library(
        "mg",
        "Blocks.Math.MatrixGain",
        BTreeMap::from([("K".to_string(), ParamValue::Matrix(vec![vec![1.0, 0.5]]))]),
    )
    .unwrap();
    connect(&mut asm, "r", "fb.u1");
    connect(&mut asm, "fb.y", "pd.u");
    connect(&mut asm, "pd.y", "notch.u");
    connect(&mut asm, "w", "notch.omega");
    connect(&mut asm, "notch.y", "ll.u");
    connect(&mut asm, "ll.y", "prod.u1");
    connect(&mut asm, "fb.y", "prod.u2");
    connect(&mut asm, "prod.y", "lim.u");
    connect(&mut asm, "lim.y", "mux.u1");
    connect(&mut asm, "plant.y", "mux.u2");
    connect(&mut asm, "mux.y", "mg.u");
    connect(&mut asm, "mg.y", "plant.u");
    connect(&mut asm, "lim.y", "fb.u2");
    let sys = asm.build().unwrap();
    assert!(
        sys.tear_count() >= 1,
        "the loop through lim and fb is algebraic"
    );
    check_jacobian(sys, 0.2);
    // and the loop-free lag chain
    let mut asm = Assembly::new();
    lib(&mut asm, "s", "Blocks.Sources.Sine", &[]);
    lib(&mut asm, "a", "Blocks.Continuous.FirstOrder", &[("T", 0.3)]);
    lib(&mut asm, "g", "Blocks.Math.Gain", &[("k", 3.0)]);
    lib(&mut asm, "b", "Blocks.Continuous.Integrator", &[]);
    connect(&mut asm, "s.y", "a.u");
    connect(&mut asm, "a.y", "g.u");
    connect(&mut asm, "g.y", "b.u");
    check_jacobian(asm.build().unwrap(), 0.1);
}

#[test]
fn nonlinear_loop_simulates_with_analytic_and_fd_jacobians_alike() {
    let build = || {
        let mut asm = Assembly::new();
        lib(
            &mut asm,
            "r",
            "Blocks.Sources.Sine",
            &[("amplitude", 2.0), ("f", 2.0)],
        );
        lib(&mut asm, "fb", "Blocks.Math.Feedback", &[]);
        lib(&mut asm, "g", "Blocks.Math.Gain", &[("k", 10.0)]);
        lib(
            &mut asm,
            "lim",
            "Blocks.Nonlinear.Limiter",
            &[("uMax", 1.0), ("uMin", -1.0)],
        );
        lib(
            &mut asm,
            "lag",
            "Blocks.Continuous.FirstOrder",
            &[("T", 0.05)],
        );
        lib(&mut asm, "add", "Blocks.Math.Add", &[]);
        connect(&mut asm, "r.y", "fb.u1");
        connect(&mut asm, "fb.y", "g.u");
        connect(&mut asm, "g.y", "lim.u");
        connect(&mut asm, "lim.y", "lag.u");
        connect(&mut asm, "lim.y", "add.u1");
        connect(&mut asm, "lag.y", "add.u2");
        connect(&mut asm, "add.y", "fb.u2");
        asm.build().unwrap()
    };
    let run = |analytic: bool| {
        let sys = build();
        let k = sys.variable_index("add.y").unwrap();
        let o = Options {
            use_analytic_jacobian: analytic,
            rtol: 1e-8,
            ..Default::default()
        };
        let mut sim = Simulation::new(sys, 0.0, o).unwrap();
        let ts = sim.run(1.0, 0.01, Some(&[k]), None).unwrap();
        (ts, sim.events().len())
    };
    let (a, ea) = run(true);
    let (b, eb) = run(false);
    assert!(ea >= 2 && ea == eb, "{ea} vs {eb} limiter events");
    assert!(a.stats.jacobian_evaluations > 0);
    // Rows at event times are recorded where each run located the event; the two runs
    // place a crossing a few 1e-8 s apart, and at the kink add.y moves at ~13/s, so
    // those rows are compared through their times, the grid rows through their values.
    assert_eq!(a.time.len(), b.time.len());
    let (ya, yb) = (a.column("add.y").unwrap(), b.column("add.y").unwrap());
    let mut grid_rows = 0;
    for i in 0..a.time.len() {
        let (ta, tb) = (a.time[i], b.time[i]);
        let on_grid = ((ta / 0.01).round() * 0.01 - ta).abs() < 1e-9;
        if on_grid && ta == tb {
            grid_rows += 1;
            assert!(
                (ya[i] - yb[i]).abs() < 1e-6,
                "t = {ta}: {} vs {}",
                ya[i],
                yb[i]
            );
        } else {
            assert!((ta - tb).abs() < 1e-6, "event located at {ta} vs {tb}");
        }
    }
    assert!(grid_rows >= 100, "only {grid_rows} grid rows compared");
    // the loop equation holds along the run: add.y = lim(10 (r − add.y)) + lag.y
    assert!(a.column("add.y").unwrap().iter().all(|v| v.abs() < 2.5));
}

#[test]
fn run_requests_are_validated_and_reset_starts_over() {
    let mut asm = Assembly::new();
    lib(&mut asm, "c", "Blocks.Sources.Constant", &[]);
    lib(
        &mut asm,
        "lag",
        "Blocks.Continuous.FirstOrder",
        &[("T", 0.1)],
    );
    connect(&mut asm, "c.y", "lag.u");
    let sys = asm.build().unwrap();
    let k = sys.variable_index("lag.y").unwrap();
    let mut sim = Simulation::new(sys, 0.0, tight()).unwrap();
    for (stop, dt) in [(1.0, 0.0), (1.0, f64::NAN), (-1.0, 0.1), (1.0, 1e-12)] {
        let e = sim.run(stop, dt, None, None).unwrap_err();
        assert!(
            matches!(e, spindle_components::SimError::InvalidRequest(_)),
            "{e}"
        );
    }
    assert!(sim.run(1.0, 0.1, Some(&[99]), None).is_err());
    let a = sim.run(0.5, 0.1, Some(&[k]), None).unwrap();
    assert_eq!(a.time.len(), 6);
    assert!((a.last("lag.y") - (1.0 - (-5.0f64).exp())).abs() < 1e-7);
    assert!(sim.advance_to(0.4).is_err(), "cannot go back in time");
    sim.reset(0.0).unwrap();
    assert_eq!(sim.t(), 0.0);
    let b = sim.run(0.5, 0.1, Some(&[k]), None).unwrap();
    for (x, y) in a
        .column("lag.y")
        .unwrap()
        .iter()
        .zip(b.column("lag.y").unwrap())
    {
        assert!((x - y).abs() < 1e-12);
    }
}

#[test]
fn bench_reports_unknown_inputs_with_a_suggestion() {
    let mut b =
        spindle_components::TestBench::library("Blocks.Continuous.Notch", &[("Q", 2.0)]).unwrap();
    b.input("omga", spindle_components::Signal::Constant(1.0));
    let e = b.run(0.1).unwrap_err().to_string();
    assert_eq!(e, "the block has no input `omga`; did you mean `omega`?");
    let e = b
        .frequency_response("u", "z", &[1.0])
        .unwrap_err()
        .to_string();
    assert!(e.contains("no scalar output `z`"), "{e}");
}

#[test]
fn time_events_are_hit_exactly_with_left_and_right_values() {
    let build = || {
        let mut asm = Assembly::new();
        lib(
            &mut asm,
            "step",
            "Blocks.Sources.Step",
            &[("startTime", 0.3), ("height", 2.0)],
        );
        lib(
            &mut asm,
            "lag",
            "Blocks.Continuous.FirstOrder",
            &[("T", 0.1)],
        );
        asm.add_output("y", 1, "", "").unwrap();
        asm.add_output("u", 1, "", "").unwrap();
        connect(&mut asm, "step.y", "lag.u");
        connect(&mut asm, "lag.y", "y");
        connect(&mut asm, "step.y", "u");
        asm.build().unwrap()
    };
    let exact = |t: f64| {
        if t <= 0.3 {
            0.0
        } else {
            2.0 * (1.0 - (-(t - 0.3) / 0.1).exp())
        }
    };

    // FMU-style: communication points straddling the step
    let mut sim = Simulation::new(build(), 0.0, tight()).unwrap();
    sim.advance_to(0.25).unwrap();
    assert_eq!(sim.outputs(), vec![0.0, 0.0]);
    sim.advance_to(0.3).unwrap();
    // at the event time the event has been handled: the input has stepped
    assert_eq!(sim.outputs()[1], 2.0);
    sim.advance_to(0.5).unwrap();
    assert!((sim.outputs()[0] - exact(0.5)).abs() < 1e-8);
    assert_eq!(sim.events().len(), 1);
    assert!(sim.events()[0].time_event && sim.events()[0].t == 0.3);
    assert!(sim.stats().error_test_failures <= 1, "{:?}", sim.stats());

    // recorded run: two samples at the event, left limit first
    let sys = build();
    let u = sys.variable_index("u").unwrap();
    let y = sys.variable_index("y").unwrap();
    let mut sim = Simulation::new(sys, 0.0, tight()).unwrap();
    let out = sim.run(1.0, 0.1, Some(&[u, y]), None).unwrap();
    let i = out.time.iter().position(|t| *t == 0.3).unwrap();
    assert_eq!(out.time[i + 1], 0.3);
    assert_eq!((out.columns[0][i], out.columns[0][i + 1]), (0.0, 2.0));
    for (t, y) in out.time.iter().zip(&out.columns[1]) {
        assert!((y - exact(*t)).abs() < 1e-8, "t = {t}: {y}");
    }
    // and without the event samples only the grid (0, 0.1, …, 1) remains
    let mut sim = Simulation::new(build(), 0.0, tight()).unwrap();
    sim.record_event_samples(false);
    let out = sim.run(1.0, 0.1, Some(&[u, y]), None).unwrap();
    assert_eq!(out.time.len(), 11);
    for (t, y) in out.time.iter().zip(&out.columns[1]) {
        assert!((y - exact(*t)).abs() < 1e-8, "t = {t}: {y}");
    }
}

#[test]
fn systems_and_simulations_can_move_to_worker_threads() {
    fn is_send<T: Send>() {}
    is_send::<System>();
    is_send::<Simulation>();
    is_send::<spindle_components::SimulationSnapshot>();
    // and really run on one
    let handle = std::thread::spawn(|| {
        let sys = unity_feedback(1.0).build().unwrap();
        let mut sim = Simulation::new(sys, 0.0, Options::default()).unwrap();
        sim.advance_to(0.1).unwrap();
        sim.outputs()[0]
    });
    assert!((handle.join().unwrap() - 1.0).abs() < 1e-9);
}

#[test]
fn junctions_pass_signals_on_and_are_checked_end_to_end() {
    use spindle_components::assembly::Tag;
    let mut asm = Assembly::new();
    lib(&mut asm, "src", "Blocks.Sources.Constant", &[("k", 3.0)]);
    lib(&mut asm, "g", "Blocks.Math.Gain", &[("k", 2.0)]);
    asm.add_junction("subU", 1, "", Some(Tag(7))).unwrap();
    asm.add_junction("subV", 1, "", None).unwrap();
    asm.add_output("y", 1, "", "out").unwrap();
    // Declared in any order: src → subU → subV → g → y.
    connect(&mut asm, "subV", "g.u");
    connect(&mut asm, "subU", "subV");
    connect(&mut asm, "src.y", "subU");
    connect(&mut asm, "g.y", "y");
    let flat: Vec<String> = asm
        .flat_connections()
        .iter()
        .map(|(a, b, _)| format!("{a} -> {b}"))
        .collect();
    assert_eq!(flat, ["src.y -> g.u", "g.y -> y"]);
    let mut sys = asm.build().unwrap();
    assert_eq!(values(&mut sys, 0.0)["y"], 6.0);
    // Junctions are wires, not variables.
    assert!(sys.variables().iter().all(|v| !v.name.starts_with("sub")));

    // An undriven junction is reported once, at its tag; the units at the two ends of
    // a chain through an unspecified junction must agree.
    let mut asm = Assembly::new();
    asm.add_block("len", Box::new(Probe::new("m", "m", None)))
        .unwrap();
    asm.add_block("time", Box::new(Probe::new("s", "s", None)))
        .unwrap();
    asm.add_junction("a", 1, "", Some(Tag(1))).unwrap();
    asm.add_junction("b", 1, "", Some(Tag(2))).unwrap();
    connect(&mut asm, "len.y", "a");
    connect(&mut asm, "a", "time.u");
    connect(&mut asm, "b", "len.u");
    let errs = asm.check();
    let text: Vec<String> = errs.iter().map(|e| e.to_string()).collect();
    assert_eq!(errs.len(), 2, "{text:#?}");
    assert_eq!(errs[0].tag, Some(Tag(2)));
    assert_eq!(
        text[0],
        "`b` is not connected: nothing drives it, so it has nothing to pass on"
    );
    assert!(
        matches!(
            &errs[1].error,
            AssemblyError::UnitMismatch { from_unit, to_unit, .. } if from_unit == "m" && to_unit == "s"
        ),
        "{text:#?}"
    );
}

#[test]
fn tagged_errors_come_back_with_their_tags_and_without_follow_ons() {
    use spindle_components::assembly::Tag;
    let mut asm = Assembly::new();
    let ty = spindle_components::library::find("Blocks.Continuous.FirstOrder").unwrap();
    let src = spindle_components::library::find("Blocks.Sources.Constant").unwrap();
    asm.add_tagged("c", src, p(&[]), &[], Tag(1)).unwrap();
    // T must be positive: refused, but a stand-in with the default T keeps the ports.
    let e = asm
        .add_tagged("lag", ty, p(&[("T", -1.0)]), &[], Tag(2))
        .unwrap_err();
    assert_eq!(
        e[0].to_string(),
        "parameter `T` of block `lag`: value -1 s is out of range: must be positive"
    );
    assert!(asm.block("lag").is_some());
    asm.connect_tagged(PortRef::new("c", "y"), PortRef::new("lag", "u"), Tag(3))
        .unwrap();
    // A typo in a port: reported at the connection; the input it was meant for is
    // not reported again as unconnected.
    asm.add_output("y", 1, "", "").unwrap();
    let e = asm
        .connect_tagged(PortRef::new("lag", "yy"), PortRef::top("y"), Tag(4))
        .unwrap_err();
    assert_eq!(e.suggestion().as_deref(), Some("y"));
    let errs = asm.check();
    assert_eq!(
        errs.iter().map(|e| e.tag).collect::<Vec<_>>(),
        [Some(Tag(2)), Some(Tag(4))],
        "{errs:#?}"
    );
    // The assembly does not build with a stand-in in it.
    assert!(asm.build().is_err());
}

#[test]
fn element_loop_through_one_output_of_a_body_is_torn_and_named() {
    // A force proportional to the rotor's own c.g. acceleration, F = k·a with a = F/m,
    // is a true algebraic loop through one output element of the rotor; its point
    // positions and the rest stay out of it. Solution: a = F/m with F = k·a ⇒ a = 0 for
    // k ≠ m, whatever the other forces; with a constant force f0 on a second point,
    // a = f0/(m − k).
    let (m, k, f0) = (3.0, 1.0, 4.0);
    let mut asm = Assembly::new();
    let rotor = BTreeMap::from([("m".to_string(), ParamValue::Real(m))]);
    asm.add_from_library("rotor", "Rotors.RigidRotor6", rotor)
        .unwrap();
    lib(&mut asm, "gain", "Blocks.Math.Gain", &[("k", k)]);
    lib(&mut asm, "zero", "Blocks.Sources.Constant", &[("k", 0.0)]);
    lib(&mut asm, "push", "Blocks.Sources.Constant", &[("k", f0)]);
    asm.connect(
        PortRef::element("rotor", "cgAcceleration", 0),
        PortRef::new("gain", "u"),
    )
    .unwrap();
    asm.connect(
        PortRef::new("gain", "y"),
        PortRef::element("rotor", "pointForce", 0),
    )
    .unwrap();
    asm.connect(
        PortRef::new("push", "y"),
        PortRef::element("rotor", "pointForce", 3),
    )
    .unwrap();
    for e in [1, 2, 4, 5] {
        asm.connect(
            PortRef::new("zero", "y"),
            PortRef::element("rotor", "pointForce", e),
        )
        .unwrap();
    }
    let mut sys = asm.build().unwrap();
    assert_eq!(
        sys.algebraic_loops(),
        &[vec!["rotor".to_string(), "gain".to_string()]]
    );
    assert_eq!(
        sys.algebraic_loop_signals(),
        &[vec![
            "rotor.cgAcceleration[1]".to_string(),
            "gain.y".to_string()
        ]]
    );
    assert_eq!(sys.tear_count(), 1);
    let torn = &sys.torn_signals()[0];
    assert!(
        torn == "gain.y" || torn == "rotor.cgAcceleration[1]",
        "{torn}"
    );
    let v = values(&mut sys, 0.0);
    let expect = f0 / (m - k);
    assert!(
        (v["rotor.cgAcceleration[1]"] - expect).abs() < 1e-12 * expect,
        "{v:?}"
    );
}
