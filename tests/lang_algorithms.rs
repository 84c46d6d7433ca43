//! Algorithm sections and user functions in the model text (Modelica 3.6 chapters 11
//! and 12), through `model::load_str`: results against closed forms, the statements'
//! order and `if`/`for`/`while` semantics, `when` statements, functions with several
//! outputs, defaults, protected variables and loops, and the located errors.

use spindle::model::load_str;
use spindle_components::{solver_options, Simulation, TimeSeries};

fn run(text: &str, stop: f64, step: f64, vars: &[&str]) -> TimeSeries {
    let model = load_str("alg.mo", text, None, &[]).unwrap_or_else(|d| panic!("{d}"));
    let idx: Vec<usize> = vars
        .iter()
        .map(|n| {
            model
                .system
                .variable_index(n)
                .unwrap_or_else(|| panic!("no variable {n}"))
        })
        .collect();
    let options = solver_options(&model.system, 1e-10);
    let mut sim = Simulation::new(model.system, 0.0, options).unwrap();
    sim.run(stop, step, Some(&idx), None).unwrap()
}

/// The one error of loading `text`: (line, column, message).
fn error(text: &str) -> (usize, usize, String) {
    match load_str("alg.mo", text, None, &[]) {
        Ok(_) => panic!("loaded without errors:\n{text}"),
        Err(d) => {
            assert_eq!(d.0.len(), 1, "{d}");
            let d = &d.0[0];
            assert_eq!(d.file, "alg.mo");
            (d.line, d.column, d.message.clone())
        }
    }
}

const FUNCTIONS: &str = r#"
function poly "Horner's rule"
  input Real c[:] "coefficients, highest power first";
  input Real x;
  output Real y;
protected
  Integer n = size(c, 1);
algorithm
  y := 0;
  for i in 1:n loop
    y := y*x + c[i];
  end for;
end poly;

function stats "mean and largest element"
  input Real u[:];
  output Real mean;
  output Real peak;
algorithm
  mean := sum(u)/size(u, 1);
  peak := u[1];
  for i in 2:size(u, 1) loop
    if u[i] > peak then
      peak := u[i];
    end if;
  end for;
end stats;

function sat "limits u to ±lim"
  input Real u;
  input Real lim = 1;
  output Real y;
algorithm
  if u > lim then
    y := lim;
  elseif u < -lim then
    y := -lim;
  else
    y := u;
  end if;
end sat;

function root "square root by thirty Newton steps"
  input Real a;
  output Real r;
protected
  Integer k;
algorithm
  r := a;
  k := 0;
  while k < 30 loop
    r := 0.5*(r + a/r);
    k := k + 1;
  end while;
end root;

model UseFunctions
  Real x(start = 0, fixed = true);
  output Real p "x^2 - 2x + 3";
  output Real m "mean of x, 2x, 0.5";
  output Real pk "largest of x, 2x, 0.5";
  output Real s "3x - 1.5 limited to ±1";
  output Real s2 "3x - 1.5 limited to ±0.5";
  output Real q "sqrt(2 + x)";
equation
  der(x) = 1;
  p = poly({1, -2, 3}, x);
  (m, pk) = stats({x, 2*x, 0.5});
  s = sat(3*x - 1.5);
  s2 = sat(3*x - 1.5, 0.5);
  q = root(2 + x);
end UseFunctions;
"#;

#[test]
fn functions_with_loops_branches_defaults_and_two_outputs_equal_their_closed_forms() {
    let names = ["p", "m", "pk", "s", "s2", "q"];
    let ts = run(FUNCTIONS, 1.0, 0.01, &names);
    assert!(ts.time.len() >= 101);
    for (i, &t) in ts.time.iter().enumerate() {
        let x = t;
        let want = [
            x * x - 2.0 * x + 3.0,
            (3.0 * x + 0.5) / 3.0,
            (2.0 * x).max(0.5),
            (3.0 * x - 1.5).clamp(-1.0, 1.0),
            (3.0 * x - 1.5).clamp(-0.5, 0.5),
            (2.0 + x).sqrt(),
        ];
        for (k, w) in want.iter().enumerate() {
            let got = ts.columns[k][i];
            assert!(
                (got - w).abs() <= 1e-9 * (1.0 + w.abs()),
                "{} at t = {t}: {got} against {w}",
                names[k]
            );
        }
    }
}

#[test]
fn a_function_in_the_dynamics_integrates_to_its_closed_form() {
    // x' = -x², x(0) = 1: x = 1/(1 + t).
    let src = r#"
model Decay
  function sq
    input Real u;
    output Real y;
  algorithm
    y := u*u;
  end sq;
  output Real x(start = 1, fixed = true);
equation
  der(x) = -sq(x);
end Decay;
"#;
    let ts = run(src, 2.0, 0.1, &["x"]);
    for (i, &t) in ts.time.iter().enumerate() {
        let want = 1.0 / (1.0 + t);
        assert!((ts.columns[0][i] - want).abs() < 1e-7, "t = {t}");
    }
}

const SECTION: &str = r#"
model Section "an algorithm section: statements in order, branches, loops"
  Real x(start = 0, fixed = true);
  output Real y "1 + x + x^2 + x^3, built term by term";
  output Real z "y overwritten: then doubled when x > 0.5";
  output Real w "counts the loop's terms above 0.1";
equation
  der(x) = 1;
algorithm
  y := 1;
  for k in 1:3 loop
    y := y + x^k;
  end for;
  z := y;
  if x > 0.5 then
    z := 2*z;
  end if;
  w := 0;
  for k in 1:3 loop
    if x^k > 0.1 then
      w := w + 1;
    end if;
  end for;
end Section;
"#;

#[test]
fn an_algorithm_section_runs_its_statements_in_order() {
    let ts = run(SECTION, 1.0, 0.01, &["y", "z", "w"]);
    for (i, &x) in ts.time.iter().enumerate() {
        let y = 1.0 + x + x * x + x * x * x;
        let z = if x > 0.5 { 2.0 * y } else { y };
        let w = (1..=3).filter(|&k| x.powi(k) > 0.1).count() as f64;
        // Right at a crossing the value on either side is correct.
        let near = |c: f64| (x - c).abs() < 1e-9;
        assert!((ts.columns[0][i] - y).abs() < 1e-12, "y at {x}");
        if !near(0.5) {
            assert!((ts.columns[1][i] - z).abs() < 1e-12, "z at {x}");
        }
        if !near(0.1) && !near(0.1f64.sqrt()) && !near(0.1f64.cbrt()) {
            assert_eq!(ts.columns[2][i], w, "w at {x}");
        }
    }
}

const SAMPLED: &str = r#"
model Sampled "a when-statement: a counter and a sample-and-hold"
  Real x(start = 0, fixed = true);
  discrete Real held(start = -1, fixed = true) "x at the last sample";
  Integer n(start = 0, fixed = true) "samples so far";
  Integer twice(start = 0, fixed = true) "2 n, from n's new value";
equation
  der(x) = 1;
algorithm
  when sample(0.05, 0.1) then
    n := n + 1;
    held := x;
    twice := 2*n;
  end when;
end Sampled;
"#;

#[test]
fn a_when_statement_counts_and_holds_at_its_events() {
    let names = ["Sampled.held", "Sampled.n", "Sampled.twice"];
    let ts = run(SAMPLED, 1.0, 0.01, &names);
    let mut checked = 0;
    for (i, &t) in ts.time.iter().enumerate() {
        // Samples at 0.05, 0.15, …: n of them by t. At a sample instant the results
        // hold a row before and a row after the event; those are left out.
        let phase = (t - 0.05) / 0.1;
        if (phase - phase.round()).abs() < 1e-6 {
            continue;
        }
        checked += 1;
        let k = (phase.floor() + 1.0).max(0.0);
        let held = if k == 0.0 {
            -1.0
        } else {
            0.05 + 0.1 * (k - 1.0)
        };
        assert_eq!(ts.columns[1][i], k, "n at {t}");
        assert_eq!(ts.columns[2][i], 2.0 * k, "twice at {t}");
        assert!((ts.columns[0][i] - held).abs() < 1e-9, "held at {t}");
    }
    assert!(checked >= 90, "{checked} rows away from the samples");
    let last = ts.time.len() - 1;
    assert_eq!(ts.columns[1][last], 10.0, "ten samples by t = 1");
}

#[test]
fn algorithm_and_function_errors_name_the_place() {
    let while_on_variables = "model M\n  Real x(start = 1, fixed = true);\n  Real y;\nequation\n  der(x) = -x;\nalgorithm\n  y := 0;\n  while y < x loop\n    y := y + 0.1;\n  end while;\nend M;";
    let (l, c, m) = error(while_on_variables);
    assert_eq!((l, c), (8, 9));
    assert!(
        m.contains("while-loop whose condition depends on variables"),
        "{m}"
    );

    let recursive = "function f\n  input Real u;\n  output Real y;\nalgorithm\n  y := f(u);\nend f;\nmodel M\n  Real x(start = 1, fixed = true);\nequation\n  der(x) = f(x);\nend M;";
    let (_, _, m) = error(recursive);
    assert!(m.contains("recursive"), "{m}");

    let unassigned = "function f\n  input Real u;\n  output Real y;\n  output Real z;\nalgorithm\n  y := u;\nend f;\nmodel M\n  Real x(start = 1, fixed = true);\n  Real a;\n  Real b;\nequation\n  der(x) = -x;\n  (a, b) = f(x);\nend M;";
    let (l, c, m) = error(unassigned);
    assert_eq!((l, c), (14, 12));
    assert_eq!(m, "`f` does not assign its output `z`");

    let assigns_input =
        "model M\n  input Real u;\n  Real y;\nalgorithm\n  u := 1;\n  y := 2;\nend M;";
    let (l, c, m) = error(assigns_input);
    assert_eq!((l, c), (5, 3));
    assert!(m.contains("is an input and cannot be assigned"), "{m}");

    let equals_sign = "model M\n  Real y;\nalgorithm\n  y = 2;\nend M;";
    let (l, c, m) = error(equals_sign);
    assert_eq!((l, c), (4, 5));
    assert!(m.contains(":="), "{m}");

    let too_many = "function f\n  input Real u;\n  output Real y;\nalgorithm\n  y := u;\nend f;\nmodel M\n  Real x(start = 1, fixed = true);\nequation\n  der(x) = f(x, 2);\nend M;";
    let (l, c, m) = error(too_many);
    assert_eq!((l, c), (10, 12));
    assert_eq!(m, "`f` takes 1 argument(s), got 2");

    let endless = "function f\n  input Real u;\n  output Real y;\nalgorithm\n  y := u;\n  while true loop\n  end while;\nend f;\nmodel M\n  Real x(start = 1, fixed = true);\nequation\n  der(x) = f(x);\nend M;";
    let (l, c, m) = error(endless);
    assert_eq!((l, c), (6, 9));
    assert!(m.contains("an endless loop"), "{m}");

    let both_places = "model M\n  Real x(start = 0, fixed = true);\n  discrete Real d(start = 0);\nequation\n  der(x) = 1;\nalgorithm\n  d := 1;\n  when x > 0.5 then\n    d := 2;\n  end when;\nend M;";
    let (l, c, m) = error(both_places);
    assert_eq!((l, c), (7, 3));
    assert!(
        m.contains("both inside and outside a when-statement"),
        "{m}"
    );
}

#[test]
fn an_algorithm_of_a_model_that_extends_a_base_runs_in_the_expanded_model() {
    let src = r#"
partial model Clock "a ramp x = t"
  Real x(start = 0, fixed = true);
equation
  der(x) = 1;
end Clock;

model Top
  extends Clock;
  output Real c "x^3 by a loop";
  output Real y "c + 1";
algorithm
  c := 1;
  for i in 1:3 loop
    c := c*x;
  end for;
  y := c + 1;
end Top;
"#;
    let ts = run(src, 1.0, 0.1, &["c", "y"]);
    for (i, &t) in ts.time.iter().enumerate() {
        assert!((ts.columns[0][i] - t * t * t).abs() < 1e-12, "c at {t}");
        assert!(
            (ts.columns[1][i] - t * t * t - 1.0).abs() < 1e-12,
            "y at {t}"
        );
    }
}

#[test]
fn an_initial_algorithm_sets_the_start_from_its_statements_in_order() {
    // x(0) = 3·a = 6, then x' = −x: x = 6 e^(−t); y = 2x throughout.
    let src = "model Init\n  parameter Real a = 2;\n  Real x;\n  output Real y;\ninitial algorithm\n  x := a;\n  x := 3*x;\nequation\n  der(x) = -x;\nalgorithm\n  y := 2*x;\nend Init;\n";
    let ts = run(src, 1.0, 0.1, &["Init.x", "y"]);
    for (i, &t) in ts.time.iter().enumerate() {
        let x = 6.0 * (-t).exp();
        assert!((ts.columns[0][i] - x).abs() < 1e-7, "x at {t}");
        assert!(
            (ts.columns[1][i] - 2.0 * ts.columns[0][i]).abs() < 1e-12,
            "y at {t}"
        );
    }
}
