//! A model written in equations exported as an FMU: it passes `fmpy.validate_fmu` and
//! fmpy's runs match `spindle simulate`, as Co-Simulation (bit for bit: the FMU runs the
//! same integration) and as Model Exchange on fmpy's CVode (both sides at rtol 1e-10).

mod fmu_common;
mod venv_common;

use std::path::Path;

use fmu_common::*;

/// fmpy's run of `fmu` into `out` (extra arguments for simulate.py); the validation
/// problems must be none.
fn fmpy_run(fmu: &Path, out: &Path, extra: &[&str]) {
    let mut args = vec![fmu.to_str().unwrap(), out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = run_fmpy("simulate.py", &args);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "fmpy failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_str(stdout.lines().last().unwrap()).unwrap();
    assert_eq!(v["problems"], serde_json::json!([]), "fmpy.validate_fmu");
}

/// Largest |fmpy − native| of `columns` relative to each native column's range, at
/// every fmpy row (the native run writes the same grid, no events in this model).
fn difference(fmpy_csv: &Path, native_csv: &Path, columns: &[&str]) -> f64 {
    let (fh, frows) = read_csv(fmpy_csv);
    let (nh, nrows) = read_csv(native_csv);
    assert_eq!(frows.len(), nrows.len(), "same output grid");
    let col = |h: &[String], c: &str| {
        h.iter()
            .position(|x| x == c)
            .unwrap_or_else(|| panic!("no {c} in {h:?}"))
    };
    let mut worst: f64 = 0.0;
    for c in columns {
        let (fi, ni) = (col(&fh, c), col(&nh, c));
        let (lo, hi) = nrows.iter().fold((f64::MAX, f64::MIN), |(lo, hi), r| {
            (lo.min(r[ni]), hi.max(r[ni]))
        });
        assert!(hi > lo, "{c} is constant: a useless comparison");
        for (a, b) in frows.iter().zip(&nrows) {
            // fmpy writes the floating-point k·h, Spindle the grid decimals.
            assert_eq!(
                spindle::result_file::table_time(a[0]),
                spindle::result_file::table_time(b[0]),
                "same times"
            );
            worst = worst.max((a[fi] - b[ni]).abs() / (hi - lo));
        }
    }
    worst
}

#[test]
fn forced_oscillator_in_equations_as_an_fmu_matches_spindle_simulate_in_fmpy() {
    let dir = scratch("equations-fmu");
    let m = model("models/forced_oscillator.mo");
    let fmu = export(&dir, "oscillator", &[&m]);
    let columns = ["x", "F"];

    let cs = dir.join("cs.csv");
    fmpy_run(&fmu, &cs, &[]);
    let native = dir.join("native.csv");
    spindle_ok(&["simulate", &m, "--out", native.to_str().unwrap()]);
    let d = difference(&cs, &native, &columns);
    assert_eq!(d, 0.0, "Co-Simulation vs native: {d:e} of the range");

    let me = dir.join("me.csv");
    fmpy_run(&fmu, &me, &["--model-exchange", "--rtol=1e-10"]);
    let tight = dir.join("native_tight.csv");
    spindle_ok(&[
        "simulate",
        &m,
        "--rtol",
        "1e-10",
        "--out",
        tight.to_str().unwrap(),
    ]);
    let d = difference(&me, &tight, &columns);
    assert!(
        d < 1e-6,
        "Model Exchange (CVode) vs native: {d:e} of the range"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
