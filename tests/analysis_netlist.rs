//! The analyses driven from netlists (model text → built System → linearisation), and
//! the `spindle linearize` command line, on models with closed-form answers.

use std::path::{Path, PathBuf};
use std::process::Command;

use spindle::analysis::driver::operating_point;
use spindle::analysis::linearize::{jacobians, OutputSet};
use spindle::analysis::modal::modes;
use spindle::model::{load_file, Override};

fn model(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("models")
        .join(name)
}

fn tmp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("spindle-an-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn mass_spring_damper_netlist_eigenvalues() {
    // m = 2, k = 50, c = 2: ωn = 5, ζ = c/(2·√(k·m)) = 0.1.
    let ov = [("m", "2"), ("k", "50"), ("c", "2")].map(|(n, e)| Override {
        name: n.into(),
        expr: e.into(),
    });
    let mut m = load_file(&model("mass_spring_damper.mo"), &ov).unwrap();
    let op = operating_point(&mut m.system, 0.0).unwrap();
    let lin = jacobians(&mut m.system, 0.0, &op.y, OutputSet::Outputs)
        .unwrap()
        .state_space()
        .unwrap();
    assert_eq!(lin.state_names.len(), 2);
    let md = modes(&lin, None, 1.0).unwrap();
    let l = md.modes.iter().find(|m| m.lambda.im > 0.0).unwrap();
    let (wn, zeta) = (5.0f64, 0.1f64);
    assert!((l.lambda.re + zeta * wn).abs() < 1e-6, "{}", l.lambda);
    assert!((l.lambda.im - wn * (1.0 - zeta * zeta).sqrt()).abs() < 1e-6);
    assert!((l.zeta - zeta).abs() < 1e-7);
    // Steady state under the step force F = 2: x = F/k.
    let ix = lin.output_names.iter().position(|n| n == "x").unwrap();
    let mut out = vec![0.0; lin.output_names.len()];
    spindle::analysis::Plant::eval_outputs(&mut m.system, 0.0, &op.y, &mut out);
    assert!(op.converged);
    assert!((out[ix] - 2.0 / 50.0).abs() < 1e-9, "{}", out[ix]);
}

#[test]
fn algebraic_loop_is_eliminated() {
    // y = K·(r − y) with a first-order reference r: one state, the torn loop variable
    // eliminated; A = −1/T, C = K/(1 + K).
    let mut m = load_file(&model("algebraic_loop.mo"), &[]).unwrap();
    let y0 = spindle::analysis::Plant::initial_values(&m.system);
    let lin = spindle::analysis::linearize(&mut m.system, 0.0, &y0).unwrap();
    assert_eq!(lin.a.nrows(), 1);
    assert_eq!(lin.eliminated.len(), 1);
    assert!((lin.a[(0, 0)] + 4.0).abs() < 1e-7);
    assert!((lin.c[(0, 0)] - 0.8).abs() < 1e-8);
}

#[test]
fn linearize_cli_writes_named_csv() {
    let out = tmp("lin");
    let st = Command::new(env!("CARGO_BIN_EXE_spindle"))
        .args(["linearize"])
        .arg(model("mass_spring_damper.mo"))
        .args(["-p", "k=9", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let a = std::fs::read_to_string(out.join("A.csv")).unwrap();
    let header: Vec<&str> = a.lines().next().unwrap().split(',').collect();
    assert_eq!(header[0], "A");
    assert_eq!(header.len(), 3);
    // The row of der(velocity) holds −k/m = −9 in the column of the position state.
    let pos = header
        .iter()
        .position(|h| h.starts_with("position"))
        .unwrap();
    let row = a
        .lines()
        .find(|l| l.starts_with("der(velocity"))
        .expect("a der(velocity…) row");
    let v: f64 = row.split(',').nth(pos).unwrap().parse().unwrap();
    assert!((v + 9.0).abs() < 1e-6, "{v}");
    for f in ["B.csv", "C.csv", "D.csv"] {
        assert!(out.join(f).exists(), "{f}");
    }
    let c = std::fs::read_to_string(out.join("C.csv")).unwrap();
    assert!(c.lines().any(|l| l.starts_with("x,")));
    let _ = std::fs::remove_dir_all(out);
}

#[test]
fn cli_usage_errors_do_not_panic() {
    let bad = [
        vec!["linearize", "models/mass_spring_damper.mo", "-p", "k"],
        vec![
            "campbell",
            "models/mass_spring_damper.mo",
            "--speed",
            "rpm=0:10",
        ],
        vec![
            "campbell",
            "models/mass_spring_damper.mo",
            "--speed",
            "nosuch=0:10:1",
        ],
        vec![
            "response",
            "models/mass_spring_damper.mo",
            "--speed",
            "m=1:2:1",
        ],
        vec!["linearize", "models/does_not_exist.mo"],
    ];
    for args in bad {
        let st = Command::new(env!("CARGO_BIN_EXE_spindle"))
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .args(&args)
            .output()
            .unwrap();
        let code = st.status.code().unwrap_or(-1);
        assert!(code == 1 || code == 2, "{args:?}: exit {code}");
        let err = String::from_utf8_lossy(&st.stderr);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(!err.trim().is_empty(), "{args:?}: no message");
    }
}
