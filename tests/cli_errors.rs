//! End-to-end: exit statuses and diagnostics of the command line.

mod cli_common;
use cli_common::*;

fn write_model(dir: &std::path::Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

#[test]
fn exit_codes() {
    let o = spindle(&["check", "models/first_order.mo"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stdout(&o).contains("continuous states: 1"));
    // Usage errors: unknown option, missing file, bad -p.
    assert_eq!(spindle(&["simulate", "--bogus"]).status.code(), Some(2));
    assert_eq!(
        spindle(&["simulate", "no/such/file.mo"]).status.code(),
        Some(2)
    );
    assert_eq!(
        spindle(&["simulate", "models/first_order.mo", "-p", "T"])
            .status
            .code(),
        Some(2)
    );
    assert_eq!(spindle(&["doc", "Blocks.Math.Gian"]).status.code(), Some(2));
    for sub in ["simulate", "check", "blocks", "doc"] {
        let o = spindle(&[sub, "--help"]);
        assert_eq!(o.status.code(), Some(0));
        assert!(stdout(&o).contains("Usage"), "{sub} --help");
    }
}

#[test]
fn diagnostic_has_position_caret_and_suggestion() {
    let dir = scratch("diag");
    let f = write_model(
        &dir,
        "typo.mo",
        "model Typo\n  Blocks.Continuous.FirstOrdr lag(T = 1);\n  Blocks.Sources.Step step(hieght = 1);\nend Typo;\n",
    );
    let o = spindle(&["check", &f]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    // Both errors are reported, each with file:line:column, the line and a caret.
    assert!(
        e.contains("unknown block type `Blocks.Continuous.FirstOrdr`"),
        "{e}"
    );
    assert!(e.contains("typo.mo:2:3"), "{e}");
    assert!(
        e.contains("2 |   Blocks.Continuous.FirstOrdr lag(T = 1);"),
        "{e}"
    );
    assert!(e.contains("  |   ^"), "{e}");
    assert!(
        e.contains("did you mean `Blocks.Continuous.FirstOrder`?"),
        "{e}"
    );
    assert!(e.contains("has no parameter `hieght`"), "{e}");
    assert!(e.contains("typo.mo:3:28"), "{e}");
    assert!(e.contains("did you mean `height`?"), "{e}");
}

#[test]
fn unit_mismatch_is_explained() {
    let dir = scratch("units");
    let f = write_model(
        &dir,
        "units.mo",
        "model Units\n  Blocks.Sources.Step step;\n  Blocks.Continuous.FirstOrder lag(T = 2*mm);\nequation\n  connect(step.y, lag.u);\nend Units;\n",
    );
    let o = spindle(&["simulate", &f]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(e.contains("expected time (s), got length (m)"), "{e}");
    assert!(e.contains("units.mo:3:40"), "{e}");
    // The same through -p.
    let o = spindle(&["simulate", "models/first_order.mo", "-p", "lag.T=3*kg"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("expected time (s), got mass (kg)"),
        "{}",
        stderr(&o)
    );
    let o = spindle(&["simulate", "models/first_order.mo", "-p", "lag.TT=3"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("did you mean `lag.T`?"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn no_result_file_is_left_on_failure() {
    let dir = scratch("nofile");
    let out = dir.join("result.csv");
    // A model error: nothing may be written.
    let bad = write_model(
        &dir,
        "bad.mo",
        "model Bad\n  Blocks.Math.Gain g(k = );\nend Bad;\n",
    );
    let o = spindle(&["simulate", &bad, "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(!out.exists());
    // A failure while writing (the target is a directory): no temporary file is left.
    let target = dir.join("adir");
    std::fs::create_dir(&target).unwrap();
    let o = spindle(&[
        "simulate",
        "models/first_order.mo",
        "--out",
        target.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    assert!(names.iter().all(|n| !n.ends_with(".tmp")), "{names:?}");
}

#[test]
fn blocks_and_doc_come_from_the_library() {
    let o = spindle(&["blocks"]);
    assert_eq!(o.status.code(), Some(0));
    let s = stdout(&o);
    for t in spindle_components::library::all() {
        assert!(s.contains(t.name), "{} missing", t.name);
    }
    let o = spindle(&["doc", "Blocks.Continuous.FirstOrder"]);
    assert_eq!(o.status.code(), Some(0));
    let s = stdout(&o);
    let ty = spindle_components::library::find("Blocks.Continuous.FirstOrder").unwrap();
    for p in (ty.params)() {
        assert!(
            s.contains(p.name) && s.contains(p.description),
            "{}",
            p.name
        );
    }
    assert!(s.contains("inputs (1)") && s.contains("outputs (1)"), "{s}");
    let o = spindle(&["doc", "FirstOrder"]);
    assert!(
        stderr(&o).contains("did you mean `Blocks.Continuous.FirstOrder`?"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn hierarchy_across_files() {
    let dir = scratch("hier");
    write_model(
        &dir,
        "Lag2.mo",
        "model Lag2 \"two lags in series\"\n  parameter Real T = 1*s;\n  input Real u;\n  output Real y;\n  Blocks.Continuous.FirstOrder a(T = T);\n  Blocks.Continuous.FirstOrder b(T = T);\nequation\n  connect(u, a.u);\n  connect(a.y, b.u);\n  connect(b.y, y);\nend Lag2;\n",
    );
    let top = write_model(
        &dir,
        "top.mo",
        "model Top\n  Blocks.Sources.Step step;\n  Lag2 lags(T = 0.1*s);\n  output Real y;\nequation\n  connect(step.y, lags.u);\n  connect(lags.y, y);\n  annotation(experiment(StopTime = 1));\nend Top;\n",
    );
    let out = dir.join("r.csv");
    let o = spindle(&[
        "simulate",
        &top,
        "--out",
        out.to_str().unwrap(),
        "--vars",
        "y,lags.*.y",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (h, rows) = read_csv(&out);
    assert_eq!(h, ["time", "lags.a.y", "lags.b.y", "y"]);
    for r in &rows {
        // Two equal lags: y = 1 − (1 + t/T)·exp(−t/T).
        let t = r[0] / 0.1;
        let exact = 1.0 - (1.0 + t) * (-t).exp();
        assert!(
            (r[3] - exact).abs() < 1e-4,
            "t = {}: {} vs {exact}",
            r[0],
            r[3]
        );
    }
}
