//! Every diagnostic of a model written in equations, through `model::load_str`: located
//! at file:line:column with the line shown, with the expected text.

use spindle::model::load_str;

/// The errors of loading `text`: (line, column, message, help) each.
fn errors(text: &str) -> Vec<(usize, usize, String, Option<String>)> {
    match load_str("m.mo", text, None, &[]) {
        Ok(_) => panic!("loaded without errors:\n{text}"),
        Err(d) => {
            d.0.iter()
                .map(|d| {
                    assert_eq!(d.file, "m.mo");
                    let line = text.lines().nth(d.line - 1).unwrap_or("");
                    assert_eq!(d.source_line, line, "the line is shown");
                    (d.line, d.column, d.message.clone(), d.help.clone())
                })
                .collect()
        }
    }
}

/// The one error of `text`: (line, column, message).
fn error(text: &str) -> (usize, usize, String) {
    let e = errors(text);
    assert_eq!(e.len(), 1, "{e:?}");
    (e[0].0, e[0].1, e[0].2.clone())
}

#[test]
fn a_dimension_mismatch_is_located_at_the_equation() {
    let src = "model M\n  parameter Real m(unit = \"kg\") = 1 \"mass\";\n  parameter Real c(unit = \"N.s/m\") = 1 \"damping\";\n  Real x(unit = \"m\") \"position\";\n  Real v(unit = \"m/s\") \"velocity\";\nequation\n  der(x) = v;\n  m*der(v) = -c*x;\nend M;";
    assert_eq!(
        error(src),
        (
            8,
            3,
            "the two sides of this equation have different units: force (N) and m.kg/s".to_string()
        )
    );
    let src = "model M\n  Real x(unit = \"m\");\nequation\n  der(x) = 1 + x;\nend M;";
    assert_eq!(
        error(src),
        (
            4,
            3,
            "the two sides of this equation have different units: velocity (m/s) and length (m)"
                .to_string()
        )
    );
    let src = "model M\n  Real x(unit = \"m\");\n  Real t(unit = \"s\");\nequation\n  der(x) = 0;\n  t = x + time;\nend M;";
    assert_eq!(
        error(src),
        (6, 7, "cannot add length (m) and time (s)".to_string())
    );
}

#[test]
fn an_under_determined_system_names_the_variables_without_equations() {
    let src =
        "model M\n  Real x;\n  Real y;\n  Real z;\nequation\n  der(x) = -x;\n  z = 2*x;\nend M;";
    let e = errors(src);
    assert_eq!(e.len(), 1, "{e:?}");
    assert_eq!((e[0].0, e[0].1), (3, 8));
    assert_eq!(e[0].2, "no equation determines `y`");
}

#[test]
fn an_over_determined_system_names_the_equations_without_variables() {
    let src =
        "model M\n  Real x;\n  Real y;\nequation\n  der(x) = -x;\n  y = 2*x;\n  y = 3;\nend M;";
    let e = errors(src);
    assert_eq!(e.len(), 1, "{e:?}");
    assert_eq!(e[0].0, 7, "{e:?}");
    assert!(e[0].2.contains("determines `y`"), "{e:?}");
    assert!(
        e[0].3
            .as_deref()
            .unwrap_or("")
            .contains("see also line:column 6:3"),
        "{e:?}"
    );
}

#[test]
fn names_subscripts_and_calls_are_checked() {
    let cases = [
        ("model M\n  Real speed;\nequation\n  der(speed) = -sped;\nend M;", (4, 17), "unknown name `sped`"),
        ("model M\n  Real x[2];\nequation\n  der(x[3]) = 0;\n  der(x[1]) = 0;\n  der(x[2]) = 0;\nend M;", (4, 9), "index 3 is out of range for `x` (1..2)"),
        ("model M\n  Real x;\nequation\n  der(x) = f(x);\nend M;", (4, 12), "function `f` is not supported in equations"),
        ("model M\n  Real x;\nequation\n  der(x + 1) = 0;\nend M;", (4, 7), "`der` takes a variable"),
        ("model M\n  Real x;\nequation\n  der(x) = 0;\n  when x > 1 then\n    reinit(x, 0);\n    when x > 2 then\n    end when;\n  end when;\nend M;", (7, 5), "when-clauses cannot be nested"),
        ("model M\n  Real x;\nequation\n  der(x) = 0;\n  terminate(\"stop\");\nend M;", (5, 3), "`terminate` is only allowed inside a when-clause"),
        ("model M\n  Real x(start = \"a\");\nequation\n  der(x) = 0;\nend M;", (2, 18), "`start` must be a number, got a string"),
        ("model M\n  Real x[2];\nequation\n  der(x) = {1, 2, 3};\nend M;", (4, 3), "the two sides of this equation differ in size: a vector of 2 elements and a vector of 3 elements"),
    ];
    for (src, at, msg) in cases {
        let (line, col, m) = error(src);
        assert_eq!(((line, col), m.as_str()), (at, msg), "{src}");
    }
}

#[test]
fn if_equations_with_unequal_branches_are_located() {
    let src = "model M\n  Real x;\n  Real y;\nequation\n  der(x) = 1;\n  if x > 1 then\n    y = 1;\n  elseif x > 0 then\n    y = 2;\n  end if;\nend M;";
    let e = errors(src);
    assert_eq!(e.len(), 1, "{e:?}");
    assert_eq!((e[0].0, e[0].1), (6, 3));
    assert_eq!(
        e[0].2,
        "the branches of this if-equation have different numbers of equations (1, 1, 0)"
    );
    assert_eq!(
        e[0].3.as_deref(),
        Some("without `else`, the missing branch has no equations; add an `else` branch")
    );
}

#[test]
fn what_spindle_does_not_support_is_named() {
    let cases = [
        (
            "model M\n  Real x;\nalgorithm\n  x := 1;\n  external \"C\";\nend M;",
            (5, 3),
            "external functions are not supported",
        ),
        (
            "model M\n  record R end R;\nend M;",
            (2, 3),
            "`record` definitions are not supported",
        ),
        (
            "model M\n  parameter SI.Mass m = 1;\nend M;",
            (2, 13),
            "declarations of type `SI.Mass` are not supported: only `Real`, `Integer` and `Boolean`",
        ),
        (
            "function f\n  input Real u;\nend f;",
            (1, 10),
            "`f` is a function, not a model that can be run",
        ),
    ];
    for (src, at, msg) in cases {
        let (line, col, m) = error(src);
        assert_eq!(((line, col), m.as_str()), (at, msg), "{src}");
    }
}

#[test]
fn misused_connectors_and_base_classes_are_located() {
    let cases = [
        (
            "model M\n  extends Base;\nend M;",
            (2, 11),
            "unknown class `Base`",
        ),
        (
            "connector Pin\n  flow Real i;\nend Pin;",
            (1, 11),
            "`Pin` is a connector, not a model that can be run",
        ),
        (
            "model M\n  flow Real i;\nend M;",
            (2, 3),
            "`flow` variables belong in a connector",
        ),
    ];
    for (src, at, msg) in cases {
        let (line, col, m) = error(src);
        assert_eq!(((line, col), m.as_str()), (at, msg), "{src}");
    }
}

#[test]
fn ports_of_components_are_checked_and_a_failure_causes_no_follow_on_errors() {
    // `pointForce` is a port of Rotors.RigidRotor6, not of RigidRotor4: one error, and the
    // rotor's inputs are not reported as unconnected as well.
    let src = "model M\n  Rotors.RigidRotor4 rotor;\n  parameter Real k(unit = \"N/m\") = 1e6;\nequation\n  rotor.pointForce[1] = -k*rotor.bearingPosition[1];\nend M;";
    let e = errors(src);
    assert_eq!(e.len(), 1, "{e:?}");
    assert_eq!(
        (e[0].0, e[0].1, e[0].2.as_str()),
        (5, 3, "`rotor` has no port `pointForce`")
    );
    assert!(
        e[0].3
            .as_deref()
            .unwrap_or("")
            .starts_with("its ports are: omega, fBearing"),
        "{e:?}"
    );
}

#[test]
fn a_unit_mismatch_at_a_connection_of_an_equation_block_is_located() {
    let src = "block Lag\n  parameter Real T(unit = \"s\") = 1;\n  input Real u(unit = \"m\");\n  output Real y(unit = \"m\");\nequation\n  T*der(y) = u - y;\nend Lag;\n\nmodel M\n  Blocks.Sources.Constant c(k = 1);\n  Lag lag;\n  Rotors.RigidRotor4 rotor;\nequation\n  connect(rotor.omega, lag.y);\n  connect(c.y, lag.u);\nend M;";
    let e = errors(src);
    let unit = e
        .iter()
        .find(|e| e.2.contains("units differ"))
        .unwrap_or_else(|| panic!("{e:?}"));
    assert_eq!(
        (unit.0, unit.1, unit.2.as_str()),
        (
            14,
            3,
            "cannot connect `lag.y` to `rotor.omega`: units differ, length (m) vs frequency (1/s)"
        ),
        "{e:?}"
    );
}

#[test]
fn empty_and_long_arrays_load_without_deep_expressions() {
    // An empty array and a scalar broadcast over it; a sum over 1000 elements (a
    // balanced tree of additions, not a chain 1000 deep).
    let src = "model M\n  Real e[0];\n  Real x[1000](each start = 1);\n  output Real s;\nequation\n  der(e) = 2*e;\n  der(x) = -x;\n  s = sum(x);\nend M;";
    let m = load_str("m.mo", src, None, &[]).unwrap_or_else(|d| panic!("{d}"));
    assert_eq!(m.system.state_count(), 1000);
    let mut sys = m.system;
    let y0 = sys.initial_values();
    let mut out = vec![0.0; sys.outputs().len()];
    sys.eval_outputs(0.0, &y0, &mut out);
    assert_eq!(out, [1000.0]);
}
