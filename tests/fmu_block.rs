//! `Fmi.CoSimulation` blocks: Spindle-exported FMUs imported back into netlists
//! (tests/models/fmu_block/) reproduce the all-native runs within the communication
//! step's error, which is first order in the step (zero-order hold of the outputs, inputs
//! sampled): halving the step halves the error.

mod fmu_common;
mod venv_common;

use std::path::Path;

use fmu_common::{export, read_csv, scratch, spindle, spindle_ok};

const MODELS: &str = "tests/models/fmu_block";

/// A scratch directory holding the test models and `<name>.fmu` exported from them.
fn setup(test: &str, fmus: &[&str]) -> std::path::PathBuf {
    let dir = scratch(test);
    for e in std::fs::read_dir(Path::new(fmu_common::WORKSPACE).join(MODELS)).unwrap() {
        let p = e.unwrap().path();
        std::fs::copy(&p, dir.join(p.file_name().unwrap())).unwrap();
    }
    for name in fmus {
        let model = dir.join(format!("{name}.mo"));
        export(&dir, name, &[model.to_str().unwrap()]);
    }
    dir
}

/// `x` of a model's run, one value per time (the first row at a repeated event time).
fn run_x(dir: &Path, model: &str, params: &[&str]) -> Vec<(f64, f64)> {
    let out = dir.join(format!("{model}-{}.csv", params.join("_")));
    let m = dir.join(format!("{model}.mo"));
    let mut args = vec![
        "simulate",
        m.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    for p in params {
        args.extend(["-p", p]);
    }
    spindle_ok(&args);
    let (header, rows) = read_csv(&out);
    let col = header.iter().position(|h| h == "x").expect("column x");
    let mut series: Vec<(f64, f64)> = Vec::new();
    for r in rows {
        if series.last().is_none_or(|(t, _)| *t != r[0]) {
            series.push((r[0], r[col]));
        }
    }
    series
}

/// Largest |imported − native| at the native run's output times.
fn max_error(native: &[(f64, f64)], imported: &[(f64, f64)]) -> f64 {
    let mut worst: f64 = 0.0;
    let mut compared = 0;
    for (t, x) in native {
        if let Some((_, y)) = imported.iter().find(|(s, _)| (s - t).abs() < 1e-9) {
            worst = worst.max((x - y).abs());
            compared += 1;
        }
    }
    assert!(
        compared + 1 >= native.len(),
        "only {compared} of {} times compared",
        native.len()
    );
    worst
}

/// Errors at steps h and h/2: their ratio is about 2 (first order), and the error at h
/// stays below the fraction `rel` of the response's peak.
fn assert_first_order(dir: &Path, native: &str, imported: &str, h: f64, rel: f64) {
    let reference = run_x(dir, native, &[]);
    let peak = reference.iter().map(|(_, x)| x.abs()).fold(0.0, f64::max);
    assert!(peak > 0.05, "the reference run moves: peak {peak}");
    let coarse = max_error(&reference, &run_x(dir, imported, &[&format!("h={h}")]));
    let fine = max_error(
        &reference,
        &run_x(dir, imported, &[&format!("h={}", h / 2.0)]),
    );
    println!("{imported}: error {coarse:.3e} at h = {h}, {fine:.3e} at h/2 (peak |x| {peak:.3})");
    assert!(coarse < rel * peak, "error {coarse} at h = {h}");
    let ratio = coarse / fine;
    assert!(
        (1.7..2.3).contains(&ratio),
        "error ratio {ratio} on halving the step"
    );
}

#[test]
fn round_trip_driven_mass_spring_damper_is_first_order_in_the_step() {
    let dir = setup("block-msd", &["DrivenMsd"]);
    // The response's period is about 4.4 s: a hold of h = 4 ms on the output and on the
    // sampled force is each off by about 2π·h/T ≈ 0.6 % of the amplitude.
    assert_first_order(&dir, "MsdNative", "MsdImported", 4e-3, 0.03);
}

#[test]
fn closed_loop_with_imported_controller_reproduces_the_native_loop() {
    let dir = setup("block-loop", &["Controller", "DrivenMsd"]);
    // The loop rings at about 3 Hz: a hold of 2 ms is about 4 % of its period; the delay
    // it adds inside the loop stays within 5 % of the peak.
    assert_first_order(&dir, "LoopNative", "LoopImported", 2e-3, 0.05);
}

#[test]
fn unit_mismatch_on_an_fmu_port_is_a_located_error() {
    let dir = setup("block-units", &["DrivenMsd"]);
    let m = dir.join("UnitMismatch.mo");
    let o = spindle(&["check", m.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("units differ") && err.contains("UnitMismatch.mo:8:3"),
        "{err}"
    );
}

#[test]
fn bad_fmu_block_declarations_are_located_errors() {
    let dir = setup("block-errors", &["DrivenMsd"]);
    let cases = [
        (
            "fmu = \"missing.fmu\", communicationStep = 1e-3",
            "missing.fmu",
        ),
        (
            "fmu = \"DrivenMsd.fmu\", communicationStep = 1e-3, mass = 2",
            "no variable `mass`",
        ),
        (
            "fmu = \"DrivenMsd.fmu\", communicationStep = 1e-3, x = 2",
            "only parameters",
        ),
        (
            "fmu = \"DrivenMsd.fmu\", communicationStep = -1",
            "must be positive",
        ),
        ("fmu = \"DrivenMsd.fmu\"", "needs `communicationStep"),
    ];
    for (k, (mods, expected)) in cases.iter().enumerate() {
        let text = format!(
            "model Bad\n  Blocks.Sources.Constant force(k = 1) \"force\";\n  \
             Fmi.CoSimulation plant({mods}) \"plant\";\n  output Real x \"position\";\n\
             equation\n  connect(force.y, plant.F);\n  connect(plant.x, x);\nend Bad;\n"
        );
        let m = dir.join(format!("Bad{k}.mo"));
        std::fs::write(&m, text).unwrap();
        let o = spindle(&["check", m.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{mods}: accepted");
        assert!(
            err.contains(expected) && err.contains(&format!("Bad{k}.mo:3:")),
            "{mods}: {err}"
        );
    }
}

#[test]
fn check_lists_the_fmu_block_ports_with_their_units() {
    let dir = setup("block-check", &["Controller"]);
    let m = dir.join("LoopImported.mo");
    let o = spindle_ok(&["check", m.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&o.stdout);
    for line in [
        "ctrl: Fmi.CoSimulation",
        "input xRef [m]",
        "input x [m]",
        "output F [N]",
    ] {
        assert!(text.contains(line), "missing {line:?} in:\n{text}");
    }
}

/// The Reference FMUs' Stair: an Integer output counting the seconds (1 on [0, 1), 2 on
/// [1, 2), …), which ends the simulation itself at 9 s (`fmi2DoStep` returns
/// `fmi2Discard` after that).
fn stair_model(dir: &Path) -> std::path::PathBuf {
    let fmu = Path::new(fmu_common::WORKSPACE).join("tests/data/fmus/reference-fmus/Stair.fmu");
    std::fs::copy(fmu, dir.join("Stair.fmu")).unwrap();
    let m = dir.join("StairImported.mo");
    std::fs::write(
        &m,
        "model StairImported \"a counter FMU\"\n  \
         Fmi.CoSimulation stair(fmu = \"Stair.fmu\", communicationStep = 0.1) \"counter\";\n  \
         output Real counter \"count\";\nequation\n  connect(stair.counter, counter);\n  \
         annotation(experiment(StopTime = 12, Interval = 0.5));\nend StairImported;\n",
    )
    .unwrap();
    m
}

#[test]
fn integer_output_is_held_between_communication_points() {
    let dir = scratch("block-stair");
    let m = stair_model(&dir);
    let out = dir.join("stair.csv");
    spindle_ok(&[
        "simulate",
        m.to_str().unwrap(),
        "--stop",
        "5",
        "--out",
        out.to_str().unwrap(),
    ]);
    let (header, rows) = read_csv(&out);
    let col = header.iter().position(|h| h == "counter").unwrap();
    for (t, expected) in [(0.5, 1.0), (1.5, 2.0), (3.5, 4.0), (4.5, 5.0)] {
        let row = rows.iter().find(|r| (r[0] - t).abs() < 1e-9).unwrap();
        assert_eq!(row[col], expected, "counter at t = {t}");
    }
}

#[test]
fn an_fmu_refusing_a_step_stops_the_run_with_the_time_and_the_function() {
    let dir = scratch("block-stair-stop");
    let m = stair_model(&dir);
    let out = dir.join("stair.csv");
    let o = spindle(&[
        "simulate",
        m.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    for part in ["at t = 9 s", "stair", "fmi2DoStep returned fmi2Discard"] {
        assert!(err.contains(part), "missing {part:?} in {err}");
    }
}

#[test]
fn fmu_parameters_can_be_overridden_from_the_command_line() {
    let dir = setup("block-override", &["DrivenMsd"]);
    let native = run_x(&dir, "MsdNative", &["plant.m=4"]);
    let imported = run_x(&dir, "MsdImported", &["plant.m=4", "h=0.002"]);
    let as_given = run_x(&dir, "MsdImported", &["h=0.002"]);
    let peak = native.iter().map(|(_, x)| x.abs()).fold(0.0, f64::max);
    // Within the step's error of the heavier native plant, far from the lighter one.
    assert!(max_error(&native, &imported) < 0.03 * peak);
    assert!(max_error(&native, &as_given) > 0.3 * peak);
    let o = spindle(&[
        "check",
        dir.join("MsdImported.mo").to_str().unwrap(),
        "-p",
        "plant.mass=4",
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("no variable `mass`"));
}

#[test]
fn a_misspelt_fmu_block_type_suggests_it() {
    let dir = scratch("block-typo");
    let m = dir.join("Typo.mo");
    std::fs::write(
        &m,
        "model Typo\n  Fmi.Cosimulation plant(fmu = \"x.fmu\", communicationStep = 1e-3) \"plant\";\nend Typo;\n",
    )
    .unwrap();
    let o = spindle(&["check", m.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("Fmi.CoSimulation") && err.contains("Typo.mo:2:3"),
        "{err}"
    );
}
