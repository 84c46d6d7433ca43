//! FMI 3.0 exports (`spindle export --fmi 3`) run by fmpy: the archive's 3.0 layout,
//! vector ports as array variables with their dimension, fmpy's validation, Co-Simulation
//! and Model Exchange results against `spindle simulate` (and the mass–spring–damper
//! against its closed-form step response), and the 3.0 low-level API (FMU states,
//! serialisation, `fmi3DoStep`'s flags, refused calls).

mod fmu_common;
mod venv_common;

use std::path::{Path, PathBuf};

use fmu_common::*;

/// Exports `model_rel` as an FMI 3.0 FMU `dir/name.fmu`.
fn export3(dir: &Path, name: &str, model_rel: &str) -> PathBuf {
    export(dir, name, &[&model(model_rel), "--fmi", "3"])
}

/// Validates and simulates `fmu` with `tests/fmpy/simulate.py` (options `extra`), the
/// result to `out`; returns the script's JSON line after checking that fmpy's
/// validation found nothing.
fn fmpy_run(fmu: &Path, out: &Path, extra: &[&str]) -> serde_json::Value {
    let mut args = vec![fmu.to_str().unwrap(), out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = run_fmpy("simulate.py", &args);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "fmpy failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value =
        serde_json::from_str(stdout.lines().last().expect("a JSON line")).unwrap();
    assert_eq!(
        v["problems"],
        serde_json::json!([]),
        "fmpy.validate_fmu found problems"
    );
    v
}

/// Largest |fmpy − native| over `columns`, relative to each column's range in the
/// native result, at fmpy's output times. A native row is matched by time (the last
/// row at a time: the value after an event); fmpy rows at its own events (two rows at
/// one time) may lack a native row and are skipped, every other one must have one.
fn max_difference_relative_to_range(fmpy_csv: &Path, native_csv: &Path, columns: &[&str]) -> f64 {
    let (fh, frows) = read_csv(fmpy_csv);
    let (nh, nrows) = read_csv(native_csv);
    let col = |h: &[String], c: &str| {
        h.iter()
            .position(|x| x == c)
            .unwrap_or_else(|| panic!("no column {c} in {h:?}"))
    };
    let (ft, nt) = (col(&fh, "time"), col(&nh, "time"));
    let stop = nrows.last().unwrap()[nt];
    let at_event = |k: usize| {
        let t = frows[k][ft];
        (k > 0 && frows[k - 1][ft] == t) || frows.get(k + 1).is_some_and(|r| r[ft] == t)
    };
    let mut worst: f64 = 0.0;
    for c in columns {
        let (fi, ni) = (col(&fh, c), col(&nh, c));
        let (lo, hi) = nrows.iter().fold((f64::MAX, f64::MIN), |(lo, hi), r| {
            (lo.min(r[ni]), hi.max(r[ni]))
        });
        assert!(hi > lo, "{c} is constant: a useless comparison");
        for (k, r) in frows.iter().enumerate() {
            let n = nrows.partition_point(|n| n[nt] <= r[ft] + 1e-9 * stop);
            let found = n > 0 && (nrows[n - 1][nt] - r[ft]).abs() <= 1e-9 * stop;
            if !found {
                assert!(at_event(k), "native result has no row at t = {}", r[ft]);
                continue;
            }
            worst = worst.max((r[fi] - nrows[n - 1][ni]).abs() / (hi - lo));
        }
    }
    worst
}

/// The FMU's outputs as CSV columns: a scalar by its name, an array element as
/// `name[i]`, read from the 2.0 layout's scalar names that the native result uses too.
fn output_columns(model_rel: &str, dir: &Path) -> Vec<String> {
    let fmu2 = export(dir, "layout2", &[&model(model_rel)]);
    let xml = spindle_fmi::archive::read_entry(&fmu2, "modelDescription.xml").unwrap();
    let md = spindle_fmi::ModelDescription::from_xml(std::str::from_utf8(&xml).unwrap()).unwrap();
    md.variables
        .iter()
        .filter(|v| v.causality == spindle_fmi::description::Causality::Output)
        .map(|v| v.name.clone())
        .collect()
}

/// Co-Simulation in fmpy (one `fmi3DoStep` per output interval) against
/// `spindle simulate`, over every output; returns the largest difference relative to
/// range and fmpy's columns.
fn co_simulation_against_native(model_rel: &str, name: &str) -> (f64, Vec<String>) {
    let dir = scratch(&format!("fmi3-cs-{name}"));
    let fmu = export3(&dir, name, model_rel);
    let csv = dir.join("fmpy.csv");
    let v = fmpy_run(&fmu, &csv, &[]);
    let native = dir.join("native.csv");
    spindle_ok(&[
        "simulate",
        &model(model_rel),
        "--out",
        native.to_str().unwrap(),
    ]);
    let columns = output_columns(model_rel, &dir);
    let refs: Vec<&str> = columns.iter().map(String::as_str).collect();
    let d = max_difference_relative_to_range(&csv, &native, &refs);
    eprintln!("{model_rel}: fmpy FMI 3.0 Co-Simulation vs spindle simulate, {d:e} of the range");
    let fmpy_columns = v["columns"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_str().unwrap().to_string())
        .collect();
    let _ = std::fs::remove_dir_all(&dir);
    (d, fmpy_columns)
}

/// Model Exchange in fmpy (CVode) against `spindle simulate`, both at rtol 1e-10;
/// returns the largest difference relative to range and fmpy's rows.
fn model_exchange_against_native(
    model_rel: &str,
    name: &str,
    columns: &[&str],
) -> (f64, Vec<Vec<f64>>) {
    let dir = scratch(&format!("fmi3-me-{name}"));
    let fmu = export3(&dir, name, model_rel);
    let csv = dir.join("fmpy.csv");
    fmpy_run(&fmu, &csv, &["--model-exchange", "--rtol=1e-10"]);
    let native = dir.join("native.csv");
    spindle_ok(&[
        "simulate",
        &model(model_rel),
        "--rtol",
        "1e-10",
        "--out",
        native.to_str().unwrap(),
    ]);
    let d = max_difference_relative_to_range(&csv, &native, columns);
    eprintln!("{model_rel}: fmpy FMI 3.0 Model Exchange vs spindle simulate, {d:e} of the range");
    let rows = read_csv(&csv).1;
    let _ = std::fs::remove_dir_all(&dir);
    (d, rows)
}

#[test]
fn fmi3_export_has_the_3_0_layout_and_vector_ports_as_arrays() {
    let dir = scratch("fmi3-layout");
    let fmu = export3(&dir, "amb_rig", "models/amb_rig.mo");
    let entries = spindle_fmi::archive::read_all(&fmu).unwrap();
    let names: Vec<&str> = entries.iter().map(|e| e.path.as_str()).collect();
    for want in [
        "modelDescription.xml",
        "binaries/x86_64-linux/amb_rig.so",
        "resources/spindle.json",
        "documentation/index.html",
    ] {
        assert!(names.contains(&want), "{want} missing from {names:?}");
    }
    assert!(
        !names.iter().any(|n| n.starts_with("binaries/linux64")),
        "an FMI 2.0 platform folder in a 3.0 FMU: {names:?}"
    );
    let xml = spindle_fmi::archive::read_entry(&fmu, "modelDescription.xml").unwrap();
    let xml = String::from_utf8(xml).unwrap();
    assert!(xml.contains(r#"fmiVersion="3.0""#), "{xml}");
    assert!(xml.contains("<ModelExchange ") && xml.contains("<CoSimulation "));
    // The 4-element output port is one Float64 array variable with its dimension.
    let at = xml
        .find(r#"<Float64 name="sensorVoltage""#)
        .expect("sensorVoltage is one variable");
    let element = &xml[at..at
        + xml[at..]
            .find("</Float64>")
            .expect("an element with children")];
    assert!(element.contains(r#"causality="output""#), "{element}");
    assert!(element.contains(r#"unit="V""#), "{element}");
    assert!(element.contains(r#"<Dimension start="4"/>"#), "{element}");
    assert!(
        !xml.contains(r#"name="sensorVoltage[1]""#),
        "no scalar elements"
    );
    assert!(xml.contains(r#"<Float64 name="time" valueReference="0""#));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn mass_spring_damper_and_rigs_as_fmi3_co_simulation_match_native() {
    for (m, name) in [
        ("models/mass_spring_damper.mo", "msd"),
        ("tests/models/fmu_test_rig.mo", "rig"),
        ("models/amb_rig.mo", "amb_rig"),
    ] {
        let (d, columns) = co_simulation_against_native(m, name);
        // fmpy passes the stop time and steps on the output grid without touching the
        // inputs: the runtime integrates freely, as `spindle simulate` does, and the
        // results are the native ones bit for bit (as for the 2.0 export).
        assert_eq!(d, 0.0, "{m}: FMI 3.0 CS vs native, {d:e} of the range");
        if name == "amb_rig" {
            for k in 1..=4 {
                let c = format!("sensorVoltage[{k}]");
                assert!(columns.contains(&c), "{c} missing from fmpy's {columns:?}");
            }
        }
    }
}

#[test]
fn mass_spring_damper_as_fmi3_model_exchange_matches_native_and_the_closed_form() {
    let (d, rows) =
        model_exchange_against_native("models/mass_spring_damper.mo", "msd", &["x", "v"]);
    assert!(d < 1e-6, "fmpy FMI 3.0 ME vs native: {d:e} of the range");
    // The step response in the model's header: m = 1, k = 4, c = 0.8, F = 2.
    let (m, k, c, f) = (1.0f64, 4.0f64, 0.8f64, 2.0f64);
    let wn = (k / m).sqrt();
    let zeta = c / (2.0 * (k * m).sqrt());
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    let x = |t: f64| {
        f / k
            * (1.0
                - (-zeta * wn * t).exp()
                    * ((wd * t).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * t).sin()))
    };
    let worst = rows
        .iter()
        .map(|r| (r[1] - x(r[0])).abs())
        .fold(0.0, f64::max);
    assert!(
        worst < 1e-6 * f / k,
        "ME result vs closed form: {worst:e} m"
    );
    assert_eq!(rows.last().unwrap()[0], 10.0, "ran to the stop time");
}

#[test]
fn test_rig_with_events_as_fmi3_model_exchange_matches_native() {
    // Limiter and dead zone: each corner crossing is an event fmpy locates through the
    // event indicators array and handles in Event Mode (fmi3UpdateDiscreteStates).
    let (d, rows) = model_exchange_against_native(
        "tests/models/fmu_test_rig.mo",
        "rig",
        &["x", "v", "xf", "xd"],
    );
    assert!(d < 1e-6, "fmpy FMI 3.0 ME vs native: {d:e} of the range");
    let xd: Vec<f64> = rows.iter().map(|r| r[4]).collect();
    let inside = xd.iter().filter(|v| **v == 0.0).count();
    assert!(
        inside > 0 && inside < xd.len(),
        "the run should cross the dead zone's corners"
    );
}

#[test]
fn fmi3_low_level_api_through_fmpy() {
    for (m, name) in [
        ("tests/models/fmu_test_rig.mo", "rig"),
        ("models/amb_rig.mo", "amb_rig"),
    ] {
        let dir = scratch(&format!("fmi3-lowlevel-{name}"));
        let fmu = export3(&dir, name, m);
        let work = dir.join("work");
        std::fs::create_dir_all(&work).unwrap();
        let o = run_fmpy(
            "lowlevel3.py",
            &[fmu.to_str().unwrap(), work.to_str().unwrap()],
        );
        let stdout = String::from_utf8_lossy(&o.stdout);
        assert!(
            o.status.success(),
            "{m}: the Python process died (status {:?}):\n{stdout}\n{}",
            o.status,
            String::from_utf8_lossy(&o.stderr)
        );
        let line = stdout
            .lines()
            .last()
            .expect("lowlevel3.py prints a JSON line");
        let results: Vec<serde_json::Value> = serde_json::from_str(line).unwrap();
        let failed: Vec<String> = results
            .iter()
            .filter(|r| r["ok"] != serde_json::Value::Bool(true))
            .map(|r| format!("{}: {}", r["check"], r["detail"]))
            .collect();
        assert!(
            failed.is_empty(),
            "{m}: failed checks:\n{}",
            failed.join("\n")
        );
        for want in [
            "state restore repeats steps bit for bit",
            "serialized state moves between instances bit for bit",
            "doStep: no event handling, no early return, lastSuccessfulTime at the step's end",
            "unknown value reference (get)",
            "nValues that is not the arrays' size",
            "time cannot be set",
            "event mode in Co-Simulation",
            "Model Exchange: states and derivatives are finite",
            "script ran to the end",
        ] {
            assert!(
                results.iter().any(|r| r["check"] == want),
                "{m}: check {want:?} did not run"
            );
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// `export --fmi 3 --check` reads the 3.0 export as an importer would: the 75 functions
/// of the standard's `fmi3Functions.h` (the list agrees with what the Reference FMUs'
/// 3.0 binaries export), the 3.0 description, every settable parameter set, initialised
/// and read back through the 3.0 API; a binary that lacks functions fails, naming them.
#[test]
fn export_check_covers_fmi3() {
    let dir = scratch("export3-check");
    let rig = model("tests/models/fmu_test_rig.mo");
    let out = dir.join("rig3.fmu");
    let o = spindle_ok(&[
        "export",
        &rig,
        "--fmi",
        "3",
        "-o",
        out.to_str().unwrap(),
        "--check",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("exports all 75 FMI 3.0 functions"), "{err}");
    assert!(err.contains("reads as FMI 3.0"), "{err}");
    let xml = spindle_fmi::archive::read_entry(&out, "modelDescription.xml").unwrap();
    let (md, _) = spindle_fmi::description3::from_xml3(std::str::from_utf8(&xml).unwrap()).unwrap();
    let settable = md
        .variables
        .iter()
        .filter(|v| v.causality == spindle_fmi::description::Causality::Parameter)
        .count();
    assert!(settable > 0);
    assert!(
        err.contains(&format!(
            "all {settable} settable parameters were set, initialised and read back unchanged"
        )),
        "{err}"
    );

    // The list itself, against an independent 3.0 binary.
    let reference =
        std::path::Path::new(WORKSPACE).join("tests/data/fmus/reference-fmus-3/BouncingBall.fmu");
    let so = spindle_fmi::archive::read_entry(&reference, "binaries/x86_64-linux/BouncingBall.so")
        .unwrap();
    let mut exported: Vec<String> = spindle_fmi::elf::inspect(&so)
        .unwrap()
        .exported_functions
        .into_iter()
        .filter(|f| f.starts_with("fmi3"))
        .collect();
    exported.sort();
    let mut listed: Vec<String> = spindle_fmi::FMI3_FUNCTIONS
        .iter()
        .map(|f| f.to_string())
        .collect();
    listed.sort();
    assert_eq!(listed, exported);

    // A binary without the 3.0 functions (the FMI 2.0 Reference BouncingBall's) in place
    // of the export's fails the check, naming what is missing.
    let mut entries = spindle_fmi::archive::read_all(&out).unwrap();
    let stub = spindle_fmi::archive::read_entry(
        &std::path::Path::new(WORKSPACE).join("tests/data/fmus/reference-fmus/BouncingBall.fmu"),
        "binaries/linux64/BouncingBall.so",
    )
    .unwrap();
    for e in &mut entries {
        if e.path.starts_with("binaries/") {
            e.data = stub.clone(); // an FMI 2.0 binary: no fmi3 function at all
        }
    }
    let broken = dir.join("broken3.fmu");
    spindle_fmi::archive::pack(&broken, &entries).unwrap();
    let report = spindle::fmu::check::check(&broken, &dir.join("scratch"));
    assert!(
        report
            .failures
            .iter()
            .any(|f| f.contains("binaries/x86_64-linux/rig3.so")
                && f.contains("does not export fmi3GetVersion")),
        "{report:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The library rotor `Rotors.RigidRotor4` exported on its own as FMI 3.0: its vector
/// ports (`fBearing[4]` in, `bearingPosition[4]`… out) are array variables with their
/// `Dimension`, fmpy validates the FMU, and fmpy's runs — the spin speed and the force
/// array set as inputs and the initial tilt as a parameter, all from fmpy — equal the
/// same rotor driven by constant sources in a native netlist
/// (`tests/models/rigid_rotor4_driven.mo`, the unbalance and the offset given with `-p`
/// at export).
#[test]
fn array_port_block_as_fmi3_matches_the_block_in_a_native_netlist() {
    let dir = scratch("fmi3-block-rotor");
    let fmu = export(
        &dir,
        "rotor4",
        &[
            "--block",
            "Rotors.RigidRotor4",
            "--fmi",
            "3",
            "-p",
            "e=2e-5",
            "-p",
            "y0=1e-4",
        ],
    );
    let xml = spindle_fmi::archive::read_entry(&fmu, "modelDescription.xml").unwrap();
    let (_, layout) =
        spindle_fmi::description3::from_xml3(std::str::from_utf8(&xml).unwrap()).unwrap();
    let arrays: Vec<(&str, &[usize])> = layout
        .arrays
        .iter()
        .map(|(name, _, dims)| (name.as_str(), dims.as_slice()))
        .collect();
    assert!(arrays.contains(&("fBearing", &[4][..])), "{arrays:?}");
    let xml = String::from_utf8(xml).unwrap();
    for (name, causality, n) in [
        ("fBearing", "input", 4),
        ("bearingPosition", "output", 4),
        ("sensorVelocity", "output", 4),
        ("cgAngle", "output", 2),
    ] {
        let at = xml
            .find(&format!(r#"<Float64 name="{name}""#))
            .unwrap_or_else(|| panic!("{name} is not one variable:\n{xml}"));
        let element = &xml[at..at + xml[at..].find("</Float64>").expect("children")];
        assert!(
            element.contains(&format!(r#"causality="{causality}""#)),
            "{element}"
        );
        assert!(
            element.contains(&format!(r#"<Dimension start="{n}"/>"#)),
            "{element}"
        );
        assert!(
            !xml.contains(&format!(r#"name="{name}[1]""#)),
            "{name} has element variables"
        );
    }
    let columns = [
        "bearingPosition[1]",
        "bearingPosition[2]",
        "bearingPosition[3]",
        "bearingPosition[4]",
        "sensorVelocity[1]",
        "sensorVelocity[2]",
        "sensorVelocity[3]",
        "sensorVelocity[4]",
        "cgAngle[1]",
        "cgAngle[2]",
        "phi",
    ];
    let settings = ["omega=1000", "fBearing=20 -10 5 15", "thetaY0=1e-3"];
    let netlist = model("tests/models/rigid_rotor4_driven.mo");

    let cs = dir.join("cs.csv");
    fmpy_run(&fmu, &cs, &settings);
    let native = dir.join("native.csv");
    spindle_ok(&["simulate", &netlist, "--out", native.to_str().unwrap()]);
    let d = max_difference_relative_to_range(&cs, &native, &columns);
    eprintln!(
        "Rotors.RigidRotor4: fmpy FMI 3.0 Co-Simulation vs the native netlist, {d:e} of the range"
    );
    // The same integration of the same system: bit for bit, as for the models above.
    assert_eq!(d, 0.0, "CS vs native: {d:e} of the range");
    // The tilt set from fmpy took effect (the default is 0).
    let (h, rows) = read_csv(&cs);
    let tilt = h.iter().position(|c| c == "cgAngle[1]").unwrap();
    assert_eq!(rows[0][tilt], 1e-3, "thetaY0 set from fmpy");

    let me = dir.join("me.csv");
    let mut me_settings = settings.to_vec();
    me_settings.extend(["--model-exchange", "--rtol=1e-10"]);
    fmpy_run(&fmu, &me, &me_settings);
    let tight = dir.join("native_tight.csv");
    spindle_ok(&[
        "simulate",
        &netlist,
        "--rtol",
        "1e-10",
        "--out",
        tight.to_str().unwrap(),
    ]);
    let d = max_difference_relative_to_range(&me, &tight, &columns);
    eprintln!(
        "Rotors.RigidRotor4: fmpy FMI 3.0 Model Exchange vs the native netlist, {d:e} of the range"
    );
    assert!(d < 1e-6, "ME vs native: {d:e} of the range");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A model in equations with an `Integer` parameter (`tests/models/sampled_counter.mo`):
/// the 3.0 export declares it `Int32`, fmpy validates the FMU and sets it through
/// `fmi3SetInt32` (3 instead of 2), and fmpy's Co-Simulation equals `spindle simulate
/// -p increment=3` bit for bit and the closed form y(2) = 2 + 9·3 exactly, its Model
/// Exchange (the samples as time events) matches native; the low-level checks read,
/// set and refuse Int32 values (wrong type, wrong nValues, unknown value reference,
/// a fixed parameter after initialisation).
#[test]
fn integer_parameter_is_int32_in_fmi3_and_set_from_fmpy() {
    let m = "tests/models/sampled_counter.mo";
    let dir = scratch("fmi3-int32");
    let fmu = export3(&dir, "counter", m);
    let xml = spindle_fmi::archive::read_entry(&fmu, "modelDescription.xml").unwrap();
    let xml = String::from_utf8(xml).unwrap();
    let at = xml
        .find(r#"<Int32 name="increment""#)
        .unwrap_or_else(|| panic!("increment is not Int32:\n{xml}"));
    let element = &xml[at..at + xml[at..].find("/>").unwrap()];
    assert!(element.contains(r#"causality="parameter""#), "{element}");
    assert!(element.contains(r#"start="2""#), "{element}");

    let native = |rtol: &str, out: &Path| {
        spindle_ok(&[
            "simulate",
            &model(m),
            "-p",
            "increment=3",
            "--rtol",
            rtol,
            "--out",
            out.to_str().unwrap(),
        ]);
    };
    let cs = dir.join("cs.csv");
    fmpy_run(&fmu, &cs, &["increment=3"]);
    let cs_native = dir.join("cs_native.csv");
    native("1e-8", &cs_native);
    let d = max_difference_relative_to_range(&cs, &cs_native, &["y"]);
    eprintln!("{m}: fmpy FMI 3.0 Co-Simulation vs spindle simulate, {d:e} of the range");
    assert_eq!(d, 0.0, "CS vs native: {d:e} of the range");
    let (h, rows) = read_csv(&cs);
    let y = h.iter().position(|c| c == "y").unwrap();
    let last = rows.last().unwrap();
    assert_eq!((last[0], last[y]), (2.0, 29.0), "y(2) = 2 + 9·increment");

    let me = dir.join("me.csv");
    fmpy_run(
        &fmu,
        &me,
        &["increment=3", "--model-exchange", "--rtol=1e-10"],
    );
    let me_native = dir.join("me_native.csv");
    native("1e-10", &me_native);
    let d = max_difference_relative_to_range(&me, &me_native, &["y"]);
    eprintln!("{m}: fmpy FMI 3.0 Model Exchange vs spindle simulate, {d:e} of the range");
    assert!(d < 1e-6, "ME vs native: {d:e} of the range");
    let last = read_csv(&me).1.pop().unwrap();
    assert_eq!(last[1], 29.0, "every sample counted in Model Exchange");

    let work = dir.join("work");
    std::fs::create_dir_all(&work).unwrap();
    let o = run_fmpy(
        "lowlevel3.py",
        &[fmu.to_str().unwrap(), work.to_str().unwrap()],
    );
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "lowlevel3.py died:\n{stdout}");
    let results: Vec<serde_json::Value> =
        serde_json::from_str(stdout.lines().last().expect("a JSON line")).unwrap();
    let failed: Vec<String> = results
        .iter()
        .filter(|r| r["ok"] != serde_json::Value::Bool(true))
        .map(|r| format!("{}: {}", r["check"], r["detail"]))
        .collect();
    assert!(failed.is_empty(), "failed checks:\n{}", failed.join("\n"));
    for want in [
        "Int32 parameter set in initialisation reads back",
        "Int32 get of a Float64 variable",
        "Float64 get of an Int32 variable",
        "Int32 get with nValues that is not the size",
        "Int32 unknown value reference",
        "a fixed Int32 parameter cannot be set after initialisation",
        "script ran to the end",
    ] {
        assert!(
            results.iter().any(|r| r["check"] == want),
            "check {want:?} did not run"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `export --check` sets, initialises and reads back an Int32 parameter through the
/// 3.0 API (and an Integer one through the 2.0 API), here of a netlist whose gain is a
/// whole-number model parameter (`tests/models/integer_gain.mo`).
#[test]
fn export_check_covers_integer_parameters() {
    let dir = scratch("export-check-int32");
    for fmi in ["2", "3"] {
        let out = dir.join(format!("gain{fmi}.fmu"));
        let o = spindle_ok(&[
            "export",
            &model("tests/models/integer_gain.mo"),
            "--fmi",
            fmi,
            "-o",
            out.to_str().unwrap(),
            "--check",
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains("all 1 settable parameters were set, initialised and read back unchanged"),
            "FMI {fmi}: {err}"
        );
        let xml = spindle_fmi::archive::read_entry(&out, "modelDescription.xml").unwrap();
        let xml = String::from_utf8(xml).unwrap();
        let want = if fmi == "3" {
            r#"<Int32 name="n""#
        } else {
            r#"<Integer start="3"/>"#
        };
        assert!(xml.contains(want), "FMI {fmi}:\n{xml}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A when-counter on a relation (`tests/models/crossing_counter.mo`): exported as 3.0
/// (its internal states under quoted structured names), fmpy validates it, its Int32
/// offset is set from fmpy (5), and the count fmpy reads is the native one exactly in
/// Co-Simulation and in Model Exchange (the crossings located by fmpy's CVode on the
/// event indicator), the sine to the band of the other Model Exchange tests.
#[test]
fn when_counter_on_a_relation_as_fmi3_matches_native() {
    let m = "tests/models/crossing_counter.mo";
    let dir = scratch("fmi3-crossing-counter");
    let fmu = export3(&dir, "crossings", m);
    let xml = spindle_fmi::archive::read_entry(&fmu, "modelDescription.xml").unwrap();
    let xml = String::from_utf8(xml).unwrap();
    assert!(xml.contains(r#"<Int32 name="offset""#), "{xml}");
    assert!(
        xml.contains(r#"name="CrossingCounter.&apos;$event1&apos;""#),
        "{xml}"
    );
    for (interface, rtol, extra) in [
        ("Co-Simulation", "1e-8", &[][..]),
        (
            "Model Exchange",
            "1e-10",
            &["--model-exchange", "--rtol=1e-10"][..],
        ),
    ] {
        let run = dir.join("fmpy.csv");
        let mut args = vec!["offset=5"];
        args.extend_from_slice(extra);
        fmpy_run(&fmu, &run, &args);
        let native = dir.join("native.csv");
        spindle_ok(&[
            "simulate",
            &model(m),
            "-p",
            "offset=5",
            "--rtol",
            rtol,
            "--out",
            native.to_str().unwrap(),
        ]);
        let count = max_difference_relative_to_range(&run, &native, &["count"]);
        let sine = max_difference_relative_to_range(&run, &native, &["s"]);
        eprintln!(
            "{m}: fmpy FMI 3.0 {interface} vs native: count {count:e}, sine {sine:e} of the range"
        );
        assert_eq!(count, 0.0, "{interface}: the count differs");
        if interface == "Co-Simulation" {
            assert_eq!(sine, 0.0, "{interface}: the sine differs");
        } else {
            assert!(sine < 1e-6, "{interface}: the sine differs by {sine:e}");
        }
        let (h, rows) = read_csv(&run);
        let c = h.iter().position(|x| x == "count").unwrap();
        // three upward crossings in 3 s (t = 0.08, 1.08, 2.08 s) plus the offset
        assert_eq!(rows.last().unwrap()[c], 8.0, "{interface}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
