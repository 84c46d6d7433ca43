//! Parameter expressions evaluated: values, dimensions, built-in functions, errors.

use super::*;
use crate::lang::parser::parse_expr_file;

fn ev(s: &str) -> EResult {
    let mut sm = SourceMap::default();
    let f = sm.add("e", s, None);
    let e = parse_expr_file(&sm, f)?;
    eval(&e, &mut NoEnv, &sm)
}
fn num(s: &str) -> (f64, Option<Dimension>) {
    match ev(s).unwrap() {
        Value {
            v: Val::Num(x),
            dim,
        } => (x, dim),
        other => panic!("{other:?}"),
    }
}

#[test]
fn listings_show_arrays_compactly_and_numbers_short() {
    let c = |p: ParamValue| display_param_compact(&p);
    assert_eq!(c(ParamValue::Vector(vec![0.0; 5])), "fill(0, 5)");
    assert_eq!(c(ParamValue::Vector(vec![1.0, 2.5e-7])), "{1, 2.5e-7}");
    assert_eq!(c(ParamValue::Vector(vec![7.0])), "{7}");
    assert_eq!(c(ParamValue::Vector(vec![])), "{}");
    let long: Vec<f64> = (1..=20).map(f64::from).collect();
    assert_eq!(
        c(ParamValue::Vector(long.clone())),
        "{1, 2, 3, …, 19, 20} (20 elements)"
    );
    assert_eq!(
        c(ParamValue::Matrix(vec![vec![1.0, 2.0], vec![3.0, 1e-300]])),
        "[1, 2; 3, 1e-300]"
    );
    assert_eq!(
        c(ParamValue::Matrix(vec![vec![0.0; 3]; 2])),
        "fill(0, 2, 3)"
    );
    let big = c(ParamValue::Matrix(vec![long; 20]));
    assert!(big.ends_with("] (20×20)"), "{big}");
    assert_eq!(
        big.matches('…').count(),
        6,
        "5 rows shown elided, 15 rows elided: {big}"
    );
    assert_eq!(c(ParamValue::Real(1e300)), "1e300");
    // The full form keeps every element, still in the short number form.
    assert_eq!(
        display_param(&ParamValue::Vector(vec![0.0, 1e-300])),
        "{0, 1e-300}"
    );
}

#[test]
fn arithmetic_with_units() {
    let (x, d) = num("19.6*lb");
    assert!((x - 19.6 * 0.453_592_37).abs() < 1e-12);
    assert_eq!(d, Some(Dimension::MASS));
    let (x, d) = num("6900*lbf/inch");
    assert!((x - 6900.0 * 4.448_221_615_260_5 / 0.0254).abs() < 1e-6);
    assert_eq!(d.unwrap().describe(), "stiffness (N/m)");
    let (x, d) = num("64.8*lb*inch^2");
    assert!((x - 64.8 * 0.453_592_37 * 0.0254 * 0.0254).abs() < 1e-12);
    assert_eq!(d.unwrap().describe(), "moment of inertia (kg.m2)");
    assert_eq!(num("2^3^2").0, 512.0);
    assert_eq!(num("-2^2").0, -4.0);
    assert_eq!(num("max(1, 3) + min(2, -1) + abs(-2) + sqrt(16)").0, 8.0);
    assert_eq!(num("sqrt(4*m^2)"), (2.0, Some(Dimension::LENGTH)));
    assert_eq!(num("1/s").1, Some(Dimension::TIME.powi(-1)));
    assert_eq!(num("if 2 > 1 then 5 else 6").0, 5.0);
    assert!((num("30000*rpm2radps").0 - 3_141.592_653_589_793).abs() < 1e-9);
    assert_eq!(num("{1, 2, 3}[2]").0, 2.0);
    assert_eq!(num("[1, 2; 3, 4][2, 1]").0, 3.0);
    assert_eq!(num("{1, 2} * {3, 4}").0, 11.0);
    assert_eq!(num("1*m + 2").0, 3.0);
    assert_eq!(num("2*in"), num("2*inch"));
    assert!((num("if 1 > 2 then 1 elseif 2 > 1 then 2 else 3").0 - 2.0).abs() < 1e-15);
}

#[test]
fn arrays() {
    assert_eq!(
        ev("2*{1, 2}*mm").unwrap(),
        Value {
            v: Val::Vector(vec![0.002, 0.004]),
            dim: Some(Dimension::LENGTH)
        }
    );
    assert_eq!(
        ev("{{1, 2}, {3, 4}}").unwrap().v,
        Val::Matrix(vec![vec![1.0, 2.0], vec![3.0, 4.0]])
    );
    assert_eq!(ev("1:3").unwrap().v, Val::Vector(vec![1.0, 2.0, 3.0]));
    assert_eq!(
        ev("{i^2 for i in 1:4}").unwrap().v,
        Val::Vector(vec![1.0, 4.0, 9.0, 16.0])
    );
    // A grid of positions from one index: row div(k − 1, 3), column mod(k − 1, 3).
    assert_eq!(
        ev("{{div(k - 1, 3), mod(k - 1, 3)} for k in 1:5}")
            .unwrap()
            .v,
        Val::Matrix(vec![
            vec![0.0, 0.0],
            vec![0.0, 1.0],
            vec![0.0, 2.0],
            vec![1.0, 0.0],
            vec![1.0, 1.0]
        ])
    );
    let v = ev("{2*m*i for i in {1, 3}}").unwrap();
    assert_eq!(v.v, Val::Vector(vec![2.0, 6.0]));
    assert_eq!(v.dim, Some(Dimension::LENGTH));
    // the iterator hides the unit constant `m` inside the constructor only
    assert_eq!(
        ev("{m for m in 1:2}").unwrap().v,
        Val::Vector(vec![1.0, 2.0])
    );
    assert_eq!(ev("{1 for i in 1:0}").unwrap().v, Val::Vector(vec![]));
}

#[test]
fn integer_division_and_remainders_follow_modelica() {
    assert_eq!(num("div(7, 2)").0, 3.0);
    assert_eq!(num("div(-7, 2)").0, -3.0);
    assert_eq!(num("mod(7, 3)").0, 1.0);
    assert_eq!(num("mod(-7, 3)").0, 2.0);
    assert_eq!(num("rem(-7, 3)").0, -1.0);
    assert_eq!(num("integer(2.7)").0, 2.0);
    assert_eq!(num("integer(-2.5)").0, -3.0);
    let (r, d) = num("mod(7*mm, 3*mm)");
    assert!((r - 0.001).abs() < 1e-15 && d == Some(Dimension::LENGTH));
    assert_eq!(num("div(7*mm, 2*mm)"), (3.0, None));
    assert!(ev("mod(1, 0)").unwrap_err().message.contains("by zero"));
    assert!(ev("div(1*m, 2*s)").is_err());
    assert!(ev("{i for i in {{1, 2}, {3, 4}}}").is_err());
}

#[test]
fn errors() {
    let e = ev("1*m + 1*kg").unwrap_err();
    assert_eq!(e.message, "cannot add length (m) and mass (kg)");
    let e = ev("1/0").unwrap_err();
    assert!(e.message.contains("division by zero"));
    assert_eq!(e.column, 3);
    let e = ev("sin(1*m)").unwrap_err();
    assert!(e.message.contains("dimensionless"));
    let e = ev("2*inhc").unwrap_err();
    assert_eq!(e.help.as_deref(), Some("did you mean `inch`?"));
    assert!(ev("sqr(2)").unwrap_err().help.unwrap().contains("sqrt"));
    assert!(ev("{1, 2}[3]").is_err());
    assert!(ev("exp(1000)").is_err());
    assert!(ev("m^0.5").is_err());
    assert!(ev("{1, true}").is_err());
    assert!(ev("1:1e9").is_err());
}
