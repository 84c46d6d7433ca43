//! `Fmi.CoSimulation` blocks: Spindle-exported FMUs imported back into netlists
//! (tests/models/fmu_block/) reproduce the all-native runs within the communication
//! step's error, which is first order in the step (zero-order hold of the outputs, inputs
//! sampled): halving the step halves the error; second order with linear extrapolation.
//! The master's options against closed forms: Gauss–Seidel against Jacobi on a chain
//! (right and left Riemann sums) and in a loop, the extrapolation's error constants, and
//! steps rejected and retaken from the saved FMU state.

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
    fmu_common::worst_at_shared_times(native, imported, 1e-9, |x, y| (x - y).abs())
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
    // The response's period is about 4.4 s: the force held over a step of h = 5 ms
    // delays the response by about h/2, about 0.4 % of the amplitude (0.52 % by the
    // exact zero-order-hold discretisation of this system). Both h and h/2 divide the
    // 10 ms output interval, so every row is a communication point and the error is the
    // hold of the input alone; with a step that does not divide the interval (4 ms) the
    // coarse run's rows would add the hold of the output, and the ratio would be 4.
    assert_first_order(&dir, "MsdNative", "MsdImported", 5e-3, 0.03);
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
        (
            "fmu = \"DrivenMsd.fmu\", communicationStep = 1e-3, order = \"seidel\"",
            "`order` must be \"jacobi\" or \"gaussSeidel\"",
        ),
        (
            "fmu = \"DrivenMsd.fmu\", communicationStep = 1e-3, extrapolation = 2",
            "`extrapolation` must be 0 (hold) or 1 (linear)",
        ),
        (
            "fmu = \"DrivenMsd.fmu\", communicationStep = 1e-3, maxOutputJump = 0",
            "`maxOutputJump` must be a positive number",
        ),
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
fn check_lists_exported_vectors_as_vector_ports() {
    let dir = setup("block-check-vector", &["AmbRigController"]);
    let m = dir.join("AmbRigImported.mo");
    let o = spindle_ok(&["check", m.to_str().unwrap(), "-p", "extrapolation=1"]);
    let text = String::from_utf8_lossy(&o.stdout);
    for line in [
        "extrapolation = 1",
        "input sensorVoltage[4] [V]",
        "input omega [1/s]",
        "output command[4] [V]",
    ] {
        assert!(text.contains(line), "missing {line:?} in:\n{text}");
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

/// The communication points of a block are time events, but the table holds the output
/// grid only: one row per output time (not two per communication point).
#[test]
fn a_co_simulation_model_writes_the_output_grid_only() {
    let dir = scratch("block-grid");
    let m = stair_model(&dir);
    let out = dir.join("stair.csv");
    spindle_ok(&[
        "simulate",
        m.to_str().unwrap(),
        "--stop",
        "2",
        "--interval",
        "0.1",
        "--out",
        out.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&out).unwrap();
    let times: Vec<f64> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(times.len(), 21, "{text}");
    for (k, t) in times.iter().enumerate() {
        assert!(
            (t - 0.1 * k as f64).abs() < 1e-12,
            "row {k} at t = {t}: {text}"
        );
    }
    let (header, rows) = read_csv(&out);
    let col = header.iter().position(|h| h == "counter").unwrap();
    for (t, expected) in [(0.5, 1.0), (1.5, 2.0)] {
        let row = rows.iter().find(|r| (r[0] - t).abs() < 1e-12).unwrap();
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

/// The value at each output time after any event there (the last row of a time).
fn after_events(path: &Path, column: &str) -> Vec<(f64, f64)> {
    let (header, rows) = read_csv(path);
    let col = header
        .iter()
        .position(|h| h == column)
        .unwrap_or_else(|| panic!("no column {column} in {}", path.display()));
    let mut series: Vec<(f64, f64)> = Vec::new();
    for r in rows {
        match series.last_mut() {
            Some(last) if last.0 == r[0] => last.1 = r[col],
            _ => series.push((r[0], r[col])),
        }
    }
    series
}

/// Runs `model` in `dir` with `-p` settings and returns `column` after events.
fn run(dir: &Path, model: &str, params: &[String], column: &str) -> Vec<(f64, f64)> {
    let out = dir.join(format!("{model}-{}.csv", params.join("_")));
    let m = dir.join(format!("{model}.mo"));
    let mut args = vec![
        "simulate".to_string(),
        m.to_string_lossy().into(),
        "--out".into(),
        out.to_string_lossy().into(),
    ];
    for p in params {
        args.extend(["-p".into(), p.clone()]);
    }
    spindle_ok(&args.iter().map(String::as_str).collect::<Vec<_>>());
    after_events(&out, column)
}

const OMEGA: f64 = 2.0 * std::f64::consts::PI;

/// A sine FMU into an integrator FMU, both in the given order; the integrator is
/// declared first, so Gauss–Seidel has to find the signal flow to step it second.
fn chain_model(dir: &Path, order: &str) -> String {
    let name = format!("Chain_{order}");
    let text = format!(
        "model {name} \"sine FMU into integrator FMU\"\n  \
         Fmi.CoSimulation acc(fmu = \"Accumulator.fmu\", communicationStep = 0.01, order = \"{order}\") \"integral\";\n  \
         Fmi.CoSimulation src(fmu = \"SineSource.fmu\", communicationStep = 0.01, order = \"{order}\") \"sine\";\n  \
         output Real y \"the integral\";\nequation\n  connect(src.y, acc.u);\n  connect(acc.y, y);\n  \
         annotation(experiment(StopTime = 1, Interval = 0.01, Tolerance = 1e-9));\nend {name};\n"
    );
    std::fs::write(dir.join(format!("{name}.mo")), text).unwrap();
    name
}

#[test]
fn gauss_seidel_feeds_a_chain_the_same_point_and_jacobi_the_one_before() {
    let dir = setup("block-chain", &["SineSource", "Accumulator"]);
    let h = 0.01;
    let jacobi = run(&dir, &chain_model(&dir, "jacobi"), &[], "y");
    let gs = run(&dir, &chain_model(&dir, "gaussSeidel"), &[], "y");
    assert_eq!(jacobi.len(), 101);
    // The integrator FMU holds its input over each step: Jacobi gives it sin(ω·t_{k-1})
    // (the left Riemann sum of ∫sin), Gauss–Seidel sin(ω·t_k) (the right sum).
    let mut left = 0.0;
    for (k, ((t, yj), (_, yg))) in jacobi.iter().zip(&gs).enumerate() {
        let right = left + h * (OMEGA * t).sin();
        assert!(
            (yj - left).abs() < 1e-9,
            "Jacobi at t = {t}: {yj} vs {left}"
        );
        assert!(
            (yg - right).abs() < 1e-9,
            "Gauss–Seidel at t = {t}: {yg} vs {right}"
        );
        // both are first order, with opposite errors −(h/2)·sin(ωt) and +(h/2)·sin(ωt)
        let exact = (1.0 - (OMEGA * t).cos()) / OMEGA;
        let lead = 0.5 * h * (OMEGA * t).sin();
        assert!((yj - exact + lead).abs() < 0.05 * h, "k = {k}");
        assert!((yg - exact - lead).abs() < 0.05 * h, "k = {k}");
        left = right;
    }
}

#[test]
fn linear_extrapolation_makes_the_held_error_second_order() {
    let dir = setup("block-extrapolation", &["SineSource"]);
    let worst = |h: f64, extrapolation: u8| {
        let y = run(
            &dir,
            "SineIntegrated",
            &[format!("h={h}"), format!("extrapolation={extrapolation}")],
            "y",
        );
        y.iter()
            .map(|(t, y)| (y - (1.0 - (OMEGA * t).cos()) / OMEGA).abs())
            .fold(0.0, f64::max)
    };
    for h in [0.01, 0.005] {
        let (hold, linear) = (worst(h, 0), worst(h, 1));
        println!("h = {h}: error {hold:.4e} held, {linear:.4e} extrapolated");
        // Hold: the left Riemann sum, error (h/2)·max|sin| + O(h²).
        assert!((hold / (0.5 * h) - 1.0).abs() < 0.03, "held: {hold}");
        // Linear: −(5/12)·h²·(ẏ(t) − ẏ(0)) from the extrapolation, plus −ω·h²/2 from the
        // first interval, held for want of a second point: at most ω·h²/2.
        assert!(
            (linear / (0.5 * OMEGA * h * h) - 1.0).abs() < 0.03,
            "linear: {linear}"
        );
    }
}

#[test]
fn exported_mass_spring_damper_alone_equals_the_native_run_at_the_points() {
    let dir = setup("block-msd-alone", &[]);
    export(
        &dir,
        "MassSpringDamper",
        &[&fmu_common::model("models/mass_spring_damper.mo")],
    );
    let native = {
        let out = dir.join("native.csv");
        let m = fmu_common::model("models/mass_spring_damper.mo");
        spindle_ok(&["simulate", &m, "--out", out.to_str().unwrap()]);
        after_events(&out, "x")
    };
    let imported = run(&dir, "MsdWhole", &[], "x");
    let peak = native.iter().map(|(_, x)| x.abs()).fold(0.0, f64::max);
    assert!(peak > 0.5, "the step response moves: {peak}");
    // Without inputs the FMU's outputs at its points are its own integration of the same
    // equations: the runs agree within the solvers' tolerance (rtol 1e-8).
    let worst = max_error(&native, &imported);
    println!("mass-spring-damper alone: {worst:.3e} (peak {peak:.3})");
    assert!(worst < 1e-5 * peak, "{worst}");
}

/// The four sensor positions of a run, after events.
fn positions(dir: &Path, model: &str, params: &[String]) -> Vec<Vec<(f64, f64)>> {
    let first = run(dir, model, params, "sensorPosition[1]");
    let out = dir.join(format!("{model}-{}.csv", params.join("_")));
    let mut all = vec![first];
    for k in 2..=4 {
        all.push(after_events(&out, &format!("sensorPosition[{k}]")));
    }
    all
}

/// `models/amb_rig.mo` run natively for the round trips (20 ms at rtol 1e-8): its four
/// sensor positions.
fn shipped_rig(dir: &Path) -> Vec<Vec<(f64, f64)>> {
    let out = dir.join("amb_rig.csv");
    let rig = fmu_common::model("models/amb_rig.mo");
    spindle_ok(&[
        "simulate",
        &rig,
        "--stop",
        "0.02",
        "--interval",
        "1e-4",
        "--rtol",
        "1e-8",
        "--out",
        out.to_str().unwrap(),
    ]);
    let native: Vec<_> = (1..=4)
        .map(|k| after_events(&out, &format!("sensorPosition[{k}]")))
        .collect();
    native
}

/// `models/amb_rig.mo` exported whole as `AmbRig.fmu` into `dir`, and its native run.
fn exported_rig_and_its_native_run(dir: &Path) -> Vec<Vec<(f64, f64)>> {
    let rig = fmu_common::model("models/amb_rig.mo");
    export(dir, "AmbRig", &[&rig]);
    shipped_rig(dir)
}

fn worst_of(native: &[Vec<(f64, f64)>], other: &[Vec<(f64, f64)>]) -> f64 {
    native
        .iter()
        .zip(other)
        .map(|(a, b)| max_error(a, b))
        .fold(0.0, f64::max)
}

#[test]
fn rig_with_its_controller_imported_reproduces_the_native_rig_first_order_in_the_step() {
    let dir = setup("block-rig", &["AmbRigController"]);
    let native = positions(&dir, "AmbRigNative", &[]);
    // The split netlist is the shipped rig: its run equals `models/amb_rig.mo`'s.
    let shipped = shipped_rig(&dir);
    let peak = peak_of(&native);
    assert!(peak > 1e-6, "the unbalance moves the rotor: {peak} m");
    assert!(worst_of(&native, &shipped) < 1e-4 * peak);
    // The controller rolls off at 3 kHz: a hold of 10 µs is 3 % of that period. The
    // hold of the outputs and of the sampled inputs are each first order in h; linear
    // extrapolation of the outputs, with the inputs held at their estimate at the middle
    // of each step, is second order (the controller has no direct feedthrough).
    for (extrapolation, order) in [(0, 1.8..2.8), (1, 3.5..4.6)] {
        let err = |h: f64| {
            let p = [format!("h={h}"), format!("extrapolation={extrapolation}")];
            worst_of(&native, &positions(&dir, "AmbRigImported", &p))
        };
        let (coarse, fine) = (err(1e-5), err(5e-6));
        println!(
            "rig, controller imported, extrapolation {extrapolation}: {coarse:.3e} m at h = 10 µs, \
             {fine:.3e} m at 5 µs (peak {peak:.3e} m)"
        );
        assert!(coarse < 0.03 * peak, "error {coarse} at h = 10 µs");
        let ratio = coarse / fine;
        assert!(order.contains(&ratio), "ratio {ratio} on halving h");
    }
}

#[test]
fn exported_rig_imported_back_equals_the_native_rig_at_the_points() {
    let dir = setup("block-rig-whole", &[]);
    let native = exported_rig_and_its_native_run(&dir);
    let imported = positions(&dir, "AmbRigWhole", &[]);
    let peak = peak_of(&native);
    // Its spin-speed input keeps its start value, so nothing is sampled: at the points
    // the outputs are the FMU's own integration (rtol 1e-6, the rig's tolerance).
    let worst = worst_of(&native, &imported);
    println!("whole rig imported: {worst:.3e} m (peak {peak:.3e} m)");
    assert!(worst < 1e-3 * peak, "{worst}");
}

/// The peak of a run's sensor positions.
fn peak_of(runs: &[Vec<(f64, f64)>]) -> f64 {
    runs.iter()
        .flatten()
        .map(|(_, x)| x.abs())
        .fold(0.0, f64::max)
}

#[test]
fn rig_with_its_controller_imported_as_model_exchange_equals_the_native_rig() {
    let dir = setup("block-rig-me", &["AmbRigController"]);
    let native = positions(&dir, "AmbRigNative", &[]);
    // The controller's states join the one DAE: no communication step, so the only
    // differences are the integrator's (the same tolerance, block differences of the
    // FMU instead of the controller's own Jacobian).
    let imported = positions(&dir, "AmbRigImportedMe", &[]);
    let peak = peak_of(&native);
    assert!(peak > 1e-6, "the unbalance moves the rotor: {peak} m");
    let worst = worst_of(&native, &imported);
    println!("rig, controller imported as Model Exchange: {worst:.3e} m (peak {peak:.3e} m)");
    assert!(worst < 1e-6 * peak, "{worst} m of {peak} m");
}

#[test]
fn exported_rig_imported_back_as_model_exchange_equals_the_native_rig() {
    let dir = setup("block-rig-whole-me", &[]);
    let native = exported_rig_and_its_native_run(&dir);
    let imported = positions(&dir, "AmbRigWholeMe", &[]);
    let peak = peak_of(&native);
    let worst = worst_of(&native, &imported);
    println!("whole rig imported as Model Exchange: {worst:.3e} m (peak {peak:.3e} m)");
    assert!(worst < 1e-6 * peak, "{worst} m of {peak} m");
}

/// The Reference FMUs' Van der Pol oscillator (forward Euler at a fixed 10 ms inside)
/// as a block stepping every 0.1 s for 10 s: its outputs x0, x1 at the points, and how
/// many steps were rejected.
fn van_der_pol(max_output_jump: Option<f64>) -> (Vec<[f64; 2]>, u64) {
    use spindle::fmu_import::block::{CoSimulationBlock, Master};
    use spindle_components::{Block, Params, SampledSubsystem};
    let path =
        Path::new(fmu_common::WORKSPACE).join("tests/data/fmus/reference-fmus/VanDerPol.fmu");
    let fmu = spindle_fmi::import::Fmu::load(&path).unwrap();
    let master = Master {
        max_output_jump,
        ..Master::default()
    };
    let block =
        CoSimulationBlock::new(&fmu, "vdp", 0.1, master, Params::new(), Vec::new()).unwrap();
    block.sample_inputs(0.0, &[], true).unwrap();
    let mut y = [0.0; 2];
    let mut out = Vec::new();
    for k in 1..=100 {
        let t = k as f64 * 0.1;
        block.advance_sampled(t).unwrap();
        block.outputs_eval(t, &[], &[], &mut y);
        out.push(y);
    }
    (out, block.rejected_steps())
}

#[test]
fn rejected_steps_are_repeated_from_the_saved_state_in_substeps() {
    let (plain, none) = van_der_pol(None);
    let (repeated, rejected) = van_der_pol(Some(0.05));
    assert_eq!(none, 0);
    // The oscillator's limit cycle has |x0| up to 2: steps moving x0 or x1 by more than
    // 0.05 in 0.1 s are many.
    let amplitude = plain.iter().map(|y| y[0].abs()).fold(0.0, f64::max);
    assert!(
        (1.9..2.1).contains(&amplitude),
        "limit cycle amplitude {amplitude}"
    );
    assert!(rejected > 10, "only {rejected} steps rejected");
    // Restored and retaken in substeps, the FMU takes the same Euler steps: the same
    // outputs at every point (a step not rolled back would run ahead).
    for (k, (a, b)) in plain.iter().zip(&repeated).enumerate() {
        assert!(
            (a[0] - b[0]).abs() < 1e-12 && (a[1] - b[1]).abs() < 1e-12,
            "point {k}: {a:?} vs {b:?}"
        );
    }
}

#[test]
fn an_exported_fmu_repeats_rejected_steps_consistently() {
    let dir = setup("block-reject", &["DrivenMsd"]);
    let plain = run(&dir, "MsdImported", &["h=0.004".into()], "x");
    let repeated = run(
        &dir,
        "MsdImported",
        &["h=0.004".into(), "plant.maxOutputJump=1e-4".into()],
        "x",
    );
    // x moves by up to 0.2 m/s · 4 ms = 8e-4 m per step: most steps are rejected and
    // retaken from Spindle's own saved state (the exporter declares canGetAndSetFMUstate);
    // the FMU integrates to its tolerance either way.
    let peak = plain.iter().map(|(_, x)| x.abs()).fold(0.0, f64::max);
    let worst = max_error(&plain, &repeated);
    assert!(worst < 1e-5 * peak, "{worst} (peak {peak})");
}

#[test]
fn an_fmu_ending_the_simulation_is_not_repeated() {
    let dir = scratch("block-stair-reject");
    let m = stair_model(&dir);
    let text = std::fs::read_to_string(&m).unwrap().replace(
        "communicationStep = 0.1",
        "communicationStep = 0.1, maxOutputJump = 1",
    );
    std::fs::write(&m, text).unwrap();
    let o = spindle(&[
        "simulate",
        m.to_str().unwrap(),
        "--out",
        dir.join("s.csv").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("ended the simulation at t = 9"), "{err}");
}

/// The closed loop of LoopNative.mo with both plant and controller as FMUs; the plant is
/// declared first, so in Gauss–Seidel order it steps first (a loop has no signal-flow
/// order) and the controller steps with the plant's position at the same point.
fn loop_of_two_fmus(dir: &Path, order: &str, h: f64) -> String {
    let name = format!("LoopTwo_{order}_{}", (h * 1e6).round());
    let text = format!(
        "model {name} \"plant and controller FMUs in a loop\"\n  \
         Blocks.Sources.Step setpoint(height = 0.1, startTime = 0.2) \"setpoint (m)\";\n  \
         Fmi.CoSimulation plant(fmu = \"DrivenMsd.fmu\", communicationStep = {h}, m = 2, order = \"{order}\") \"plant\";\n  \
         Fmi.CoSimulation ctrl(fmu = \"Controller.fmu\", communicationStep = {h}, order = \"{order}\") \"controller\";\n  \
         output Real x(unit = \"m\") \"position (m)\";\nequation\n  connect(setpoint.y, ctrl.xRef);\n  \
         connect(plant.x, ctrl.x);\n  connect(ctrl.F, plant.F);\n  connect(plant.x, x);\n  \
         annotation(experiment(StopTime = 3, Interval = 0.01, Tolerance = 1e-9));\nend {name};\n"
    );
    std::fs::write(dir.join(format!("{name}.mo")), text).unwrap();
    name
}

#[test]
fn gauss_seidel_in_a_loop_of_two_fmus_shrinks_the_coupling_error() {
    let dir = setup("block-loop-two", &["Controller", "DrivenMsd"]);
    let native = run_x(&dir, "LoopNative", &[]);
    let err = |order: &str, h: f64| {
        max_error(
            &native,
            &run_x(&dir, &loop_of_two_fmus(&dir, order, h), &[]),
        )
    };
    let (j, j2) = (err("jacobi", 2e-3), err("jacobi", 1e-3));
    let (g, g2) = (err("gaussSeidel", 2e-3), err("gaussSeidel", 1e-3));
    println!("loop of two FMUs: Jacobi {j:.3e} / {j2:.3e}, Gauss–Seidel {g:.3e} / {g2:.3e} at h = 2 / 1 ms");
    // Both first order; the controller seeing the plant's new position instead of the
    // one a step old takes one step of delay out of the loop.
    for ratio in [j / j2, g / g2] {
        assert!((1.8..2.2).contains(&ratio), "ratio {ratio}");
    }
    assert!(g < 0.5 * j, "Gauss–Seidel {g} vs Jacobi {j}");
}

#[test]
fn an_array_of_co_simulation_blocks_gives_each_element_its_own_slope() {
    let dir = setup("block-array", &["Ramp"]);
    for (slopes, params) in [
        ([1.0, 2.0, 3.0], vec![]),
        ([1.0, 2.0, -4.0], vec!["ramp[3].k=-4".to_string()]),
    ] {
        for (i, k) in slopes.iter().enumerate() {
            let y = run(&dir, "RampArray", &params, &format!("y[{}]", i + 1));
            assert_eq!(y.len(), 11, "ramp[{}]: one value per point", i + 1);
            for (t, yi) in &y {
                assert!(
                    (yi - k * t).abs() < 1e-9,
                    "ramp[{}] at t = {t}: {yi}, expected {}",
                    i + 1,
                    k * t
                );
            }
        }
    }
}

#[test]
fn an_fmu_instantiable_once_per_process_is_refused_as_an_array() {
    let dir = setup("block-array-once", &["Ramp"]);
    let mut entries = spindle_fmi::archive::read_all(&dir.join("Ramp.fmu")).unwrap();
    let md = entries
        .iter_mut()
        .find(|e| e.path == "modelDescription.xml")
        .unwrap();
    let text = String::from_utf8(md.data.clone()).unwrap().replace(
        "canBeInstantiatedOnlyOncePerProcess=\"false\"",
        "canBeInstantiatedOnlyOncePerProcess=\"true\"",
    );
    assert!(text.contains("canBeInstantiatedOnlyOncePerProcess=\"true\""));
    md.data = text.into_bytes();
    spindle_fmi::archive::pack(&dir.join("Once.fmu"), &entries).unwrap();
    let array = std::fs::read_to_string(dir.join("RampArray.mo")).unwrap();
    let write = |name: &str, text: String| {
        let m = dir.join(format!("{name}.mo"));
        std::fs::write(&m, text.replace("RampArray", name)).unwrap();
        m
    };
    let three = write("OnceThree", array.replace("Ramp.fmu", "Once.fmu"));
    let o = spindle(&["check", three.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "three instances accepted");
    assert!(
        err.contains("canBeInstantiatedOnlyOncePerProcess") && err.contains("OnceThree.mo:4:"),
        "{err}"
    );
    // the file is named once, not once by the loader and again by the language
    let headline = err
        .lines()
        .find(|l| l.starts_with("error:"))
        .unwrap_or_default();
    assert_eq!(headline.matches("Once.fmu").count(), 1, "{err}");
    let one = write(
        "OnceOne",
        array
            .replace("Ramp.fmu", "Once.fmu")
            .replace("ramp[3]", "ramp[1]")
            .replace("k = {1, 2, 3}", "k = {2}")
            .replace("y[3]", "y")
            .replace("y[i]", "y")
            .replace("1:3", "1:1"),
    );
    // One element is one instance: allowed.
    let out = dir.join("OnceOne.csv");
    spindle_ok(&[
        "simulate",
        one.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let y = after_events(&out, "y");
    assert_eq!(y.len(), 11, "one value per point");
    assert!(y.iter().all(|(t, v)| (v - 2.0 * t).abs() < 1e-9), "{y:?}");
}
