//! FMUs exported by `spindle export`, run by fmpy (installed with pip into
//! `target/fmpy-venv` when missing): validation, results equal to `spindle simulate`,
//! the low-level API (instances, reset, FMU states, step sizes, refused calls, a resource
//! path with a space), and a single library block exported on its own.

mod fmu_common;
mod venv_common;

use std::path::Path;

use fmu_common::*;

/// Largest |fmu − native| / max|native| over the named columns, at the FMU's
/// communication points. At an event `spindle simulate` also writes rows at the event
/// time (the values just before and just after it); those are not communication points
/// and are skipped, and where an event falls on a grid point its value after the event
/// is the one compared.
fn max_relative_difference(fmu_csv: &Path, native_csv: &Path, columns: &[&str]) -> f64 {
    let (fh, frows) = read_csv(fmu_csv);
    let (nh, nrows) = read_csv(native_csv);
    let ft = fh.iter().position(|h| h == "time").unwrap();
    let nt = nh.iter().position(|h| h == "time").unwrap();
    let mut by_time = std::collections::HashMap::new();
    for (i, r) in nrows.iter().enumerate() {
        // Times as the result table writes them (fmpy writes the floating-point k·h).
        by_time.insert(spindle::result_file::table_time(r[nt]).to_bits(), i); // the last row at a time wins
    }
    let matched: Vec<(&Vec<f64>, &Vec<f64>)> = frows
        .iter()
        .map(|a| {
            let i = by_time
                .get(&spindle::result_file::table_time(a[ft]).to_bits())
                .unwrap_or_else(|| panic!("native result has no row at t = {}", a[ft]));
            (a, &nrows[*i])
        })
        .collect();
    assert!(
        nrows.len() - frows.len() <= 2 * (nrows.len() - by_time.len()) + 2 * 16,
        "the native result has {} rows, the FMU {}: more than event rows apart",
        nrows.len(),
        frows.len()
    );
    let mut worst: f64 = 0.0;
    for c in columns {
        let fi = fh
            .iter()
            .position(|h| h == c)
            .unwrap_or_else(|| panic!("fmpy result lacks {c}: {fh:?}"));
        let ni = nh
            .iter()
            .position(|h| h == c)
            .unwrap_or_else(|| panic!("native result lacks {c}: {nh:?}"));
        let scale = nrows.iter().map(|r| r[ni].abs()).fold(0.0, f64::max);
        assert!(scale > 0.0, "{c} is identically zero: a useless comparison");
        let d = matched
            .iter()
            .map(|(a, b)| (a[fi] - b[ni]).abs())
            .fold(0.0, f64::max);
        worst = worst.max(d / scale);
    }
    worst
}

fn simulate_with_fmpy(fmu: &Path, out: &Path, starts: &[&str]) -> serde_json::Value {
    simulate_with_fmpy_env(fmu, out, starts, &[])
}

fn simulate_with_fmpy_env(
    fmu: &Path,
    out: &Path,
    starts: &[&str],
    env: &[(&str, &str)],
) -> serde_json::Value {
    let mut args = vec![fmu.to_str().unwrap(), out.to_str().unwrap()];
    args.extend_from_slice(starts);
    let o = run_fmpy_env("simulate.py", &args, env);
    assert!(
        o.status.success(),
        "fmpy simulate failed:\n{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    let stdout = String::from_utf8_lossy(&o.stdout);
    let line = stdout
        .lines()
        .last()
        .expect("simulate.py prints a JSON line");
    let v: serde_json::Value = serde_json::from_str(line).unwrap();
    assert_eq!(
        v["problems"],
        serde_json::json!([]),
        "fmpy.validate_fmu found problems: {}",
        v["problems"]
    );
    v
}

fn matches_native(model_rel: &str, name: &str, columns: &[&str]) -> f64 {
    let dir = scratch(&format!("fmpy-{name}"));
    let fmu = export(&dir, name, &[&model(model_rel)]);
    let fcsv = dir.join("fmpy.csv");
    simulate_with_fmpy(&fmu, &fcsv, &[]);
    let ncsv = dir.join("native.csv");
    spindle_ok(&[
        "simulate",
        &model(model_rel),
        "--out",
        ncsv.to_str().unwrap(),
    ]);
    let d = max_relative_difference(&fcsv, &ncsv, columns);
    let _ = std::fs::remove_dir_all(&dir);
    d
}

#[test]
fn test_rig_fmu_is_valid_and_matches_spindle_simulate() {
    // Inputs at their start values, outputs, states, a limiter with events.
    // fmpy gives the FMU its stop time and steps on the grid t0 + k·h without touching
    // anything: the FMU then integrates freely like `spindle simulate` (see
    // src/fmu/run.rs) and the results are the native ones bit for bit — far inside the
    // required 1e-6.
    let d = matches_native(
        "tests/models/fmu_test_rig.mo",
        "rig",
        &["x", "v", "xf", "xd"],
    );
    assert_eq!(d, 0.0, "FMU vs native: max relative difference {d:e}");
}

/// The largest difference of `columns` between two results at the times both have (the
/// output grid; event instants differ between tolerances), relative to each column's
/// largest magnitude in `reference_csv`.
fn deviation_on_common_times(csv: &Path, reference_csv: &Path, columns: &[&str]) -> f64 {
    let (h, rows) = read_csv(csv);
    let (rh, rrows) = read_csv(reference_csv);
    let col = |h: &[String], c: &str| h.iter().position(|x| x == c).unwrap();
    let by_time: std::collections::HashMap<u64, usize> = rrows
        .iter()
        .enumerate()
        .map(|(i, r)| {
            (
                spindle::result_file::table_time(r[col(&rh, "time")]).to_bits(),
                i,
            )
        })
        .collect();
    let pairs: Vec<(&Vec<f64>, &Vec<f64>)> = rows
        .iter()
        .filter_map(|r| {
            by_time
                .get(&spindle::result_file::table_time(r[col(&h, "time")]).to_bits())
                .map(|&i| (r, &rrows[i]))
        })
        .collect();
    assert!(
        pairs.len() >= 400,
        "only {} common output times",
        pairs.len()
    );
    let mut worst: f64 = 0.0;
    for c in columns {
        let (i, ri) = (col(&h, c), col(&rh, c));
        let scale = rrows.iter().map(|r| r[ri].abs()).fold(0.0, f64::max);
        let d = pairs
            .iter()
            .map(|(a, b)| (a[i] - b[ri]).abs())
            .fold(0.0, f64::max);
        worst = worst.max(d / scale);
    }
    worst
}

#[test]
fn exact_stops_at_every_communication_point_match_native_to_1e_6() {
    // With SPINDLE_FMU_EXACT_STEPS set the runtime never integrates ahead: every
    // fmi2DoStep ends with an exact stop at t + h, the semantics any master gets as soon
    // as it interacts. That differs from the free-running native integration only by the
    // integration error (Tolerance = 1e-8 in this model), so both are measured against a
    // tight native reference (1e-12): the exact-stop result within 1e-6 of it, and the
    // two runs apart by no more than their two errors together.
    let dir = scratch("fmpy-exact");
    let m = model("tests/models/fmu_test_rig.mo");
    let fmu = export(&dir, "rig", &[&m]);
    let fcsv = dir.join("fmpy.csv");
    simulate_with_fmpy_env(&fmu, &fcsv, &[], &[("SPINDLE_FMU_EXACT_STEPS", "1")]);
    let ncsv = dir.join("native.csv");
    spindle_ok(&["simulate", &m, "--out", ncsv.to_str().unwrap()]);
    let rcsv = dir.join("reference.csv");
    spindle_ok(&[
        "simulate",
        &m,
        "--tol",
        "1e-12",
        "--out",
        rcsv.to_str().unwrap(),
    ]);
    let columns = ["x", "v", "xf", "xd"];
    let exact_error = deviation_on_common_times(&fcsv, &rcsv, &columns);
    let native_error = deviation_on_common_times(&ncsv, &rcsv, &columns);
    let d = max_relative_difference(&fcsv, &ncsv, &columns);
    assert!(
        exact_error <= 1e-6,
        "exact stops vs the 1e-12 reference: max relative difference {exact_error:e}"
    );
    assert!(
        d <= exact_error + native_error,
        "exact stops vs native {d:e}: more than their errors {exact_error:e} + {native_error:e}"
    );
    assert!(
        d > 0.0,
        "exact stops should not be the free-running result: was the variable ignored?"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn shipped_models_run_in_fmpy_like_natively() {
    let mut ran = 0;
    for m in ["models/mass_spring_damper.mo", "models/amb_rig.mo"] {
        if !Path::new(&model(m)).exists() {
            continue;
        }
        let dir = scratch("outputs");
        let fmu = export(&dir, "probe", &[&model(m)]);
        let xml = spindle_fmi::archive::read_entry(&fmu, "modelDescription.xml").unwrap();
        let md =
            spindle_fmi::ModelDescription::from_xml(std::str::from_utf8(&xml).unwrap()).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
        let cols: Vec<String> = md
            .variables
            .iter()
            .filter(|v| v.causality == spindle_fmi::description::Causality::Output)
            .map(|v| v.name.clone())
            .collect();
        assert!(!cols.is_empty(), "{m} has no outputs");
        let refs: Vec<&str> = cols.iter().map(String::as_str).collect();
        let name = Path::new(m).file_stem().unwrap().to_str().unwrap();
        let d = matches_native(m, name, &refs);
        assert_eq!(d, 0.0, "{m}: FMU vs native max relative difference {d:e}");
        ran += 1;
    }
    assert!(ran >= 1, "no shipped model found to export");
}

#[test]
fn low_level_api_through_fmpy() {
    let dir = scratch("fmpy-lowlevel");
    let fmu = export(&dir, "rig", &[&model("tests/models/fmu_test_rig.mo")]);
    let work = dir.join("work");
    std::fs::create_dir_all(&work).unwrap();
    let o = run_fmpy(
        "lowlevel.py",
        &[fmu.to_str().unwrap(), work.to_str().unwrap()],
    );
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "the Python process died (status {:?}):\n{stdout}\n{}",
        o.status,
        String::from_utf8_lossy(&o.stderr)
    );
    let line = stdout
        .lines()
        .last()
        .expect("lowlevel.py prints a JSON line");
    let results: Vec<serde_json::Value> = serde_json::from_str(line).unwrap();
    let failed: Vec<String> = results
        .iter()
        .filter(|r| r["ok"] != serde_json::Value::Bool(true))
        .map(|r| format!("{}: {}", r["check"], r["detail"]))
        .collect();
    assert!(failed.is_empty(), "failed checks:\n{}", failed.join("\n"));
    for want in [
        "two instances differ",
        "interleaved b equals b alone (bitwise)",
        "reset and rerun identical (bitwise)",
        "state restore repeats steps bit for bit",
        "state moves between instances bit for bit",
        "variable step sizes reach the same state",
        "doStep before exitInitializationMode",
        "set fixed parameter after initialization",
        "unknown value reference (get)",
        "step size zero",
        "negative step size",
        "communication point is not the current time",
        "resource path with a space",
        "script ran to the end",
    ] {
        assert!(
            results.iter().any(|r| r["check"] == want),
            "check {want:?} did not run"
        );
    }
    // Nothing but the JSON line reaches stdout: the FMU prints nothing.
    assert_eq!(
        stdout.trim().lines().count(),
        1,
        "unexpected stdout: {stdout}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn single_library_block_exports_validates_and_simulates() {
    let dir = scratch("fmpy-block");
    let fmu = export(&dir, "sensor", &["--block", "Sensors.EddyCurrent"]);
    let csv = dir.join("sensor.csv");
    // A constant displacement of 10 µm: after 1 s the first-order lag (3 kHz) has settled
    // at gain·x with the default gain of 200 V/inch.
    let v = simulate_with_fmpy(&fmu, &csv, &["u=1e-5"]);
    assert_eq!(v["columns"], serde_json::json!(["time", "y"]));
    let (_, rows) = read_csv(&csv);
    let last = rows.last().unwrap();
    let expect = 200.0 / 0.0254 * 1e-5;
    assert!((last[0] - 1.0).abs() < 1e-12);
    assert!(
        (last[1] - expect).abs() <= 1e-9 * expect,
        "y(1) = {} V, expected {expect} V",
        last[1]
    );
    // The first sample is the initial output (0 V), not the settled value.
    assert_eq!(rows[0][1], 0.0);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Runs `tests/fmpy/parameters.py` on `fmu` (results to `csv`) and returns its JSON line.
fn set_parameters_with_fmpy(fmu: &Path, csv: &Path, args: &[&str]) -> serde_json::Value {
    let mut all = vec![fmu.to_str().unwrap(), csv.to_str().unwrap()];
    all.extend_from_slice(args);
    let o = run_fmpy("parameters.py", &all);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "parameters.py failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_str(stdout.lines().last().expect("a JSON line")).unwrap()
}

/// Exports `model_rel`, sets `NAME=VALUE` through fmpy's low-level API before
/// initialisation (after trying each of `refuse`), and compares every output with
/// `spindle simulate -p NAME=VALUE`. Returns the largest relative difference and the
/// script's report.
fn fmu_parameter_matches_native_override(
    model_rel: &str,
    name: &str,
    assignment: &str,
    extra: &[&str],
) -> (f64, serde_json::Value) {
    let dir = scratch(&format!("fmpy-param-{name}"));
    let fmu = export(&dir, name, &[&model(model_rel)]);
    let xml = spindle_fmi::archive::read_entry(&fmu, "modelDescription.xml").unwrap();
    let md = spindle_fmi::ModelDescription::from_xml(std::str::from_utf8(&xml).unwrap()).unwrap();
    let outputs: Vec<String> = md
        .variables
        .iter()
        .filter(|v| v.causality == spindle_fmi::description::Causality::Output)
        .map(|v| v.name.clone())
        .collect();
    let fcsv = dir.join("fmpy.csv");
    let mut args = vec![assignment];
    args.extend_from_slice(extra);
    let report = set_parameters_with_fmpy(&fmu, &fcsv, &args);
    let ncsv = dir.join("native.csv");
    spindle_ok(&[
        "simulate",
        &model(model_rel),
        "-p",
        assignment,
        "--out",
        ncsv.to_str().unwrap(),
    ]);
    let columns: Vec<&str> = outputs.iter().map(String::as_str).collect();
    let d = max_relative_difference(&fcsv, &ncsv, &columns);
    let _ = std::fs::remove_dir_all(&dir);
    (d, report)
}

#[test]
fn rig_fmu_with_rpm_set_before_initialisation_equals_native_override() {
    // `rpm` is the start value of the input `omega` and the value of `rpmEnd`: setting
    // it through FMI re-evaluates both, as `-p rpm=20000` does at load time.
    let (d, report) = fmu_parameter_matches_native_override(
        "models/amb_rig.mo",
        "amb_rig",
        "rpm=20000",
        &["--refuse=rpmEnd", "--read=omega", "--read=rpmEnd"],
    );
    assert!(d <= 1e-12, "FMU vs native -p rpm=20000: {d:e}");
    let omega = report["read"]["omega"].as_f64().unwrap();
    assert!(
        (omega - 20000.0 * 2.0 * std::f64::consts::PI / 60.0).abs() < 1e-9,
        "omega = {omega} rad/s"
    );
    assert_eq!(report["read"]["rpmEnd"].as_f64(), Some(20000.0));
    // Setting the calculated parameter failed with fmi2Error and a logged reason, and
    // the instance went on to run the whole experiment.
    let refused = &report["refused"][0];
    assert_eq!(refused["status"], 3, "{refused}");
    let log = refused["log"].to_string();
    assert!(
        log.contains("rpmEnd")
            && log.contains("calculatedParameter")
            && log.contains("logStatusError"),
        "{log}"
    );
    assert!(report["rows"].as_u64().unwrap() > 1000);
}

#[test]
fn mass_spring_damper_fmu_with_m_set_equals_native_override() {
    // `invMass.k = 1/m` follows `m`; setting `invMass.k` itself is refused.
    let (d, report) = fmu_parameter_matches_native_override(
        "models/mass_spring_damper.mo",
        "msd",
        "m=2",
        &[
            "--refuse=invMass.k",
            "--refuse=force.height",
            "--read=invMass.k",
        ],
    );
    assert!(d <= 1e-12, "FMU vs native -p m=2: {d:e}");
    assert_eq!(report["read"]["invMass.k"].as_f64(), Some(0.5));
    for r in report["refused"].as_array().unwrap() {
        assert_eq!(r["status"], 3, "{r}");
    }
}
