//! Flattening to the IR: what each construct becomes, and the located errors.

use spindle_equations::flat::{BinOp, Causality, Expr, FlatModel, Variability, WhenAction};

use crate::lang::elaborate::flatten_equations;

fn flat(text: &str) -> FlatModel {
    match flatten_equations("t.mo", text) {
        Ok(mut v) => {
            assert_eq!(v.len(), 1, "{v:?}");
            v.remove(0).1
        }
        Err(d) => panic!("{d}"),
    }
}

/// The one error of `text`: (line, column, message).
fn error(text: &str) -> (usize, usize, String) {
    let d = flatten_equations("t.mo", text).expect_err("an error");
    assert_eq!(d.0.len(), 1, "{d}");
    let d = &d.0[0];
    (d.line, d.column, d.message.clone())
}

fn var(m: &FlatModel, name: &str) -> u32 {
    m.variables
        .iter()
        .position(|v| v.name == name)
        .unwrap_or_else(|| panic!("no variable {name}")) as u32
}

#[test]
fn variables_carry_their_attributes_in_si() {
    let m = flat(
        "model M\n  parameter Real x0 = 2*mm;\n  Real x(start = x0, fixed = true, nominal = 1e-6, unit = \"m\") \"position\";\n  discrete Real d;\n  Integer n;\n  Boolean b(start = true);\n  Real v[2](start = {1, 2});\nequation\n  der(x) = 0;\n  d = 1; n = 2; b = true;\n  der(v) = {0, 0};\nend M;",
    );
    let x = &m.variables[var(&m, "x") as usize];
    assert_eq!(x.start, Some(2e-3));
    assert_eq!(x.fixed, Some(true));
    assert_eq!(x.nominal, Some(1e-6));
    assert_eq!((x.unit.as_str(), x.description.as_str()), ("m", "position"));
    assert_eq!(x.causality, Causality::Local);
    assert_eq!(x.variability, Variability::Continuous);
    for d in ["d", "n", "b"] {
        assert_eq!(
            m.variables[var(&m, d) as usize].variability,
            Variability::Discrete
        );
    }
    assert_eq!(m.variables[var(&m, "b") as usize].start, Some(1.0));
    assert_eq!(m.variables[var(&m, "v[2]") as usize].start, Some(2.0));
    // der(v) = {0, 0} is two scalar equations.
    assert_eq!(m.equations.len(), 6);
    assert_eq!(
        m.equations[5].lhs,
        Expr::Der(spindle_equations::VarId(var(&m, "v[2]")))
    );
}

#[test]
fn parameters_read_by_name_stay_parameters_and_the_rest_is_evaluated() {
    let m = flat("model M\n  parameter Real k(unit = \"1/s\") = 2;\n  Real x;\nequation\n  der(x) = -k*x + 3*k;\nend M;");
    assert_eq!(m.parameters.len(), 1);
    assert_eq!(
        (m.parameters[0].name.as_str(), m.parameters[0].value),
        ("k", 2.0)
    );
    assert_eq!(m.parameters[0].unit, "1/s");
    let x = spindle_equations::VarId(0);
    let k = Expr::Param(spindle_equations::ParamId(0));
    // `-k*x` is `-(k*x)`; `3*k` reads no variable and is evaluated.
    let want = Expr::Binary(
        BinOp::Add,
        Box::new(Expr::Neg(Box::new(Expr::Binary(
            BinOp::Mul,
            Box::new(k),
            Box::new(Expr::Var(x)),
        )))),
        Box::new(Expr::Const(6.0)),
    );
    assert_eq!(m.equations[0].rhs, want);
}

#[test]
fn for_loops_and_array_equations_expand_to_scalars() {
    let m = flat("model M\n  parameter Integer n = 3;\n  parameter Real A[2, 2] = [0, 1; -1, 0];\n  Real x[n];\n  Real z[2];\nequation\n  for i in 1:n loop\n    der(x[i]) = -i*x[i];\n  end for;\n  der(z) = A*z;\nend M;");
    assert_eq!(m.variables.len(), 5);
    assert_eq!(m.equations.len(), 5);
    // der(x[3]) = -(3*x[3])
    assert_eq!(
        m.equations[2].rhs,
        Expr::Neg(Box::new(Expr::Binary(
            BinOp::Mul,
            Box::new(Expr::Const(3.0)),
            Box::new(Expr::Var(spindle_equations::VarId(2)))
        )))
    );
    // der(z[2]) = A[2, 1]*z[1] + A[2, 2]*z[2]
    let z = |k| Box::new(Expr::Var(spindle_equations::VarId(k)));
    assert_eq!(
        m.equations[4].rhs,
        Expr::Binary(
            BinOp::Add,
            Box::new(Expr::Binary(BinOp::Mul, Box::new(Expr::Const(-1.0)), z(3))),
            Box::new(Expr::Binary(BinOp::Mul, Box::new(Expr::Const(0.0)), z(4))),
        )
    );
}

#[test]
fn if_equations_become_one_if_expression_per_equation() {
    let m = flat("model M\n  Real x; Real y;\nequation\n  if time < 1 then\n    y = 1;\n    der(x) = 0;\n  else\n    y = 2;\n    der(x) = y;\n  end if;\nend M;");
    assert_eq!(m.equations.len(), 2);
    let Expr::If(c, a, b) = &m.equations[0].rhs else {
        panic!("{:?}", m.equations[0]);
    };
    assert_eq!(
        **c,
        Expr::Binary(BinOp::Lt, Box::new(Expr::Time), Box::new(Expr::Const(1.0)))
    );
    assert_eq!((&**a, &**b), (&Expr::Const(1.0), &Expr::Const(2.0)));
    // A condition on parameters picks its branch now, even with unequal counts.
    let m = flat("model M\n  parameter Boolean on = false;\n  Real x;\nequation\n  if on then\n    der(x) = 1;\n    assert(x < 2, \"x\");\n  else\n    der(x) = 2;\n  end if;\nend M;");
    assert_eq!(
        (m.equations.len(), m.equations[0].rhs.clone()),
        (1, Expr::Const(2.0))
    );
}

#[test]
fn when_clauses_lower_edge_pre_and_reinit() {
    let m = flat("model M\n  Real h(start = 1); Real v;\n  Boolean down;\nequation\n  der(h) = v; der(v) = -9.81;\n  down = h < 0;\n  when {edge(down), h < -1} then\n    reinit(v, -0.8*pre(v));\n  elsewhen time > 5 then\n    terminate(\"done\");\n  end when;\nend M;");
    assert_eq!(m.when_clauses.len(), 1);
    let w = &m.when_clauses[0];
    assert_eq!(w.branches.len(), 2);
    let down = spindle_equations::VarId(var(&m, "down"));
    let edge = Expr::Binary(
        BinOp::And,
        Box::new(Expr::Var(down)),
        Box::new(Expr::Not(Box::new(Expr::Pre(down)))),
    );
    let Expr::Binary(BinOp::Or, first, _) = &w.branches[0].condition else {
        panic!("{:?}", w.branches[0].condition);
    };
    assert_eq!(**first, edge);
    assert!(matches!(&w.branches[0].actions[0], WhenAction::Reinit { var, .. } if var.0 == 1));
    assert!(
        matches!(&w.branches[1].actions[0], WhenAction::Terminate { message, .. } if message == "done")
    );
}

#[test]
fn assert_outside_when_is_checked_when_its_condition_fails() {
    let m = flat("model M\n  Real x(start = 0);\nequation\n  der(x) = 1;\n  assert(x < 2, \"too far\");\nend M;");
    let b = &m.when_clauses[0].branches[0];
    assert!(matches!(b.condition, Expr::Not(_)));
    assert!(matches!(&b.actions[0], WhenAction::Assert { message, .. } if message == "too far"));
}

#[test]
fn initial_equations_and_declaration_equations() {
    let m = flat("model M\n  Real x; Real y = 2*x;\ninitial equation\n  x = 3;\nequation\n  der(x) = -x;\nend M;");
    assert_eq!(m.initial_equations.len(), 1);
    assert_eq!(m.equations.len(), 2);
}

#[test]
fn inputs_outputs_and_component_ports_become_ports() {
    let m = flat("model M\n  input Real u(unit = \"N\");\n  output Real y;\n  output Real z;\n  Blocks.Math.Gain g(k = 2);\n  Real x;\nequation\n  der(x) = u - x;\n  y = x + g.y;\n  g.u = x;\n  connect(g.y, z);\nend M;");
    let names =
        |ps: &[spindle_equations::Port]| ps.iter().map(|p| p.name.clone()).collect::<Vec<_>>();
    assert_eq!(names(&m.inputs), ["u", "g.y"]);
    assert_eq!(names(&m.outputs), ["y", "g.u"]);
    assert_eq!(m.inputs[0].unit, "N");
    assert_eq!(
        m.variables[var(&m, "g.u") as usize].causality,
        Causality::Output
    );
    assert_eq!(
        m.variables[var(&m, "g.y") as usize].causality,
        Causality::Input
    );
}

#[test]
fn dimension_errors_are_located_at_the_equation() {
    let src = "model M\n  parameter Real m(unit = \"kg\") = 1;\n  Real x(unit = \"m\");\n  Real v(unit = \"m/s\");\nequation\n  der(x) = v;\n  m*der(v) = x;\nend M;";
    let (line, col, msg) = error(src);
    assert_eq!((line, col), (7, 3));
    assert_eq!(
        msg,
        "the two sides of this equation have different units: force (N) and length (m)"
    );
    let (line, col, msg) =
        error("model M\n  Real x(unit = \"m\");\nequation\n  der(x) = x + time;\nend M;");
    assert_eq!((line, col), (4, 12));
    assert_eq!(msg, "cannot add length (m) and time (s)");
    let (_, _, msg) =
        error("model M\n  Real x(unit = \"m\");\nequation\n  der(x) = sin(x);\nend M;");
    assert!(
        msg.contains("`sin` needs a dimensionless argument, got length (m)"),
        "{msg}"
    );
}

#[test]
fn unequal_if_branches_are_a_located_error() {
    let (line, col, msg) = error("model M\n  Real x; Real y;\nequation\n  der(x) = 1;\n  if x > 1 then\n    y = 1;\n  else\n  end if;\nend M;");
    assert_eq!((line, col), (5, 3));
    assert_eq!(
        msg,
        "the branches of this if-equation have different numbers of equations (1, 0)"
    );
}

#[test]
fn unknown_names_and_misuse_are_located() {
    let (line, col, msg) = error("model M\n  Real speed;\nequation\n  der(speed) = -sped;\nend M;");
    assert_eq!((line, col, msg.as_str()), (4, 17, "unknown name `sped`"));
    let (line, _, msg) =
        error("model M\n  Real x;\nequation\n  der(x) = 1;\n  reinit(x, 0);\nend M;");
    assert_eq!(
        (line, msg.as_str()),
        (5, "`reinit` is only allowed inside a when-clause")
    );
    let (_, _, msg) = error("model M\n  Real x;\nequation\n  der(x) = myFunction(x);\nend M;");
    assert_eq!(msg, "function `myFunction` is not supported in equations");
    let (_, _, msg) = error("model M\n  Real x;\nequation\n  der(2*x) = 1;\nend M;");
    assert_eq!(msg, "`der` takes a variable");
    let (line, col, msg) = error("model M\n  Real x(strat = 1);\nequation\n  der(x) = 1;\nend M;");
    assert_eq!(
        (line, col, msg.as_str()),
        (2, 10, "unknown attribute `strat`")
    );
}

#[test]
fn unsupported_modelica_is_a_located_error() {
    let cases = [
        (
            "model M\n  Real x;\nalgorithm\n  x := sqrt(x);\n  external \"C\";\nend M;",
            (5, 3),
            "external functions are not supported",
        ),
        (
            "model M\n  record R end R;\nend M;",
            (2, 3),
            "`record` definitions are not supported",
        ),
    ];
    for (src, at, msg) in cases {
        let (line, col, m) = error(src);
        assert_eq!(((line, col), m.as_str()), (at, msg), "{src}");
    }
}
