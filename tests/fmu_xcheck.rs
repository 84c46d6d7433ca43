//! `spindle xcheck` on a folder laid out as the FMI cross-check repository has it, built
//! from the Modelica Association's Reference FMUs with references simulated by fmpy at
//! test time: fmpy's own results pass, a tampered reference fails, a model without a
//! reference is simulated only, and the exit status says so.

mod fmu_common;
mod venv_common;

use std::path::{Path, PathBuf};

use fmu_common::*;

struct Model {
    name: &'static str,
    start: f64,
    stop: f64,
    step: f64,
}

const MODELS: [Model; 4] = [
    Model {
        name: "BouncingBall",
        start: 0.0,
        stop: 3.0,
        step: 0.01,
    },
    Model {
        name: "Dahlquist",
        start: 0.0,
        stop: 10.0,
        step: 0.1,
    },
    // Stair ends the simulation itself at 9 s (see the failing case below).
    Model {
        name: "Stair",
        start: 0.0,
        stop: 8.5,
        step: 0.1,
    },
    Model {
        name: "VanDerPol",
        start: 0.0,
        stop: 20.0,
        step: 0.01,
    },
];

/// `<dir>/<Model>/<Model>.fmu` with its `_ref.opt` and, when `reference`, a
/// `_ref.csv` from fmpy's Co-Simulation run over the same experiment.
fn lay_out(dir: &Path, m: &Model, reference: bool) -> PathBuf {
    let folder = dir.join(m.name);
    std::fs::create_dir_all(&folder).unwrap();
    let fmu = folder.join(format!("{}.fmu", m.name));
    std::fs::copy(
        Path::new(WORKSPACE).join(format!("tests/data/fmus/reference-fmus/{}.fmu", m.name)),
        &fmu,
    )
    .unwrap();
    std::fs::write(
        folder.join(format!("{}_ref.opt", m.name)),
        format!(
            "StartTime, {}\nStopTime, {}\nStepSize, {}\nRelTol, 1e-6\n",
            m.start, m.stop, m.step
        ),
    )
    .unwrap();
    if reference {
        let csv = folder.join(format!("{}_ref.csv", m.name));
        let o = run_fmpy(
            "simulate_settings.py",
            &[
                fmu.to_str().unwrap(),
                csv.to_str().unwrap(),
                "--interface=cs",
                &format!("--start={}", m.start),
                &format!("--stop={}", m.stop),
                &format!("--step={}", m.step),
            ],
        );
        assert!(
            o.status.success(),
            "fmpy failed: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    folder
}

/// The summary table's row for `model`: (result, interface).
fn verdict(stdout: &str, model: &str) -> (String, String) {
    let row = stdout
        .lines()
        .find(|l| l.starts_with(&format!("{model}/")))
        .unwrap_or_else(|| panic!("no row for {model} in\n{stdout}"));
    let cells: Vec<&str> = row.split_whitespace().collect();
    (cells[2].to_string(), cells[1].to_string())
}

#[test]
fn fmpy_references_pass_and_the_outputs_are_written() {
    let dir = scratch("xcheck-pass");
    for m in &MODELS {
        lay_out(&dir, m, true);
    }
    let o = spindle(&["xcheck", dir.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "xcheck failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    for m in &MODELS {
        assert_eq!(
            verdict(&stdout, m.name),
            ("passed".into(), "cs".into()),
            "{stdout}"
        );
        let out = dir.join(m.name).join(format!("{}_out.csv", m.name));
        let (header, rows) = read_csv(&out);
        assert_eq!(header[0], "time");
        assert!((rows.last().unwrap()[0] - m.stop).abs() < 1e-9 * m.stop);
    }
    assert!(
        stdout.contains("4 FMUs: 4 passed, 0 failed, 0 simulated without a reference, 0 errors"),
        "{stdout}"
    );
}

#[test]
fn model_exchange_against_the_co_simulation_references_passes_into_an_out_dir() {
    let dir = scratch("xcheck-me");
    let out = dir.join("results");
    let tree = dir.join("fmus");
    for m in &MODELS {
        lay_out(&tree, m, true);
    }
    let o = spindle(&[
        "xcheck",
        tree.to_str().unwrap(),
        "--interface",
        "me",
        "--out-dir",
        out.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    for m in &MODELS {
        assert_eq!(verdict(&stdout, m.name), ("passed".into(), "me".into()));
        assert!(out
            .join(m.name)
            .join(format!("{}_out.csv", m.name))
            .is_file());
        assert!(!tree
            .join(m.name)
            .join(format!("{}_out.csv", m.name))
            .exists());
    }
}

#[test]
fn a_tampered_reference_fails_and_a_missing_one_is_only_simulated() {
    let dir = scratch("xcheck-fail");
    let vdp = lay_out(&dir, &MODELS[3], true);
    // x0 of the reference scaled by 1.5: the result lies 50 % of its amplitude away
    // wherever x0 is not near zero, far more than 10 % of the samples.
    let reference = vdp.join("VanDerPol_ref.csv");
    let (header, rows) = read_csv(&reference);
    let x0 = header.iter().position(|h| h == "x0").unwrap();
    let mut text = header.join(",") + "\n";
    for r in rows {
        let cells: Vec<String> = r
            .iter()
            .enumerate()
            .map(|(i, v)| (if i == x0 { 1.5 * v } else { *v }).to_string())
            .collect();
        text += &(cells.join(",") + "\n");
    }
    std::fs::write(&reference, text).unwrap();
    lay_out(&dir, &MODELS[1], false);
    // Stair's reference to 10 s: the FMU ends the simulation at 9 s, short of the stop
    // time.
    let stair_to_stop = Model {
        name: "Stair",
        start: 0.0,
        stop: 10.0,
        step: 0.2,
    };
    lay_out(&dir, &stair_to_stop, true);
    let o = spindle(&["xcheck", dir.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{stdout}");
    assert_eq!(verdict(&stdout, "VanDerPol").0, "failed");
    assert!(
        stdout.contains("of the samples of `x0` lie outside the band"),
        "{stdout}"
    );
    assert_eq!(verdict(&stdout, "Dahlquist").0, "simulated");
    assert_eq!(verdict(&stdout, "Stair").0, "failed");
    assert!(
        stdout.contains("the result ends at 9 s, before the stop time 10 s"),
        "{stdout}"
    );
    assert!(dir.join("Dahlquist/Dahlquist_out.csv").is_file());
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("2 of 3 FMUs failed"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn an_unloadable_fmu_is_an_error_row_not_a_crash() {
    let dir = scratch("xcheck-broken");
    lay_out(&dir, &MODELS[1], true);
    std::fs::create_dir_all(dir.join("Broken")).unwrap();
    std::fs::write(dir.join("Broken/Broken.fmu"), b"not a zip archive").unwrap();
    let o = spindle(&["xcheck", dir.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{stdout}");
    assert_eq!(verdict(&stdout, "Broken").0, "error");
    assert_eq!(verdict(&stdout, "Dahlquist").0, "passed");
}

#[test]
fn the_reference_fmus_pass_against_the_results_their_project_ships() {
    // Each Reference FMU carries its project's result of the default experiment in
    // `extra/org.fmi-standard.fmi-ls-ref/<Model>_out.csv`: a reference from another
    // importer (the project's fmusim), not from fmpy. Stair's ends at 9 s, where the
    // FMU ends the simulation.
    let dir = scratch("xcheck-shipped");
    let models = [
        ("BouncingBall", 3.0, 0.01),
        ("Dahlquist", 10.0, 0.1),
        ("Resource", 1.0, 0.01),
        ("Stair", 9.0, 0.2),
        ("VanDerPol", 20.0, 0.01),
    ];
    for (name, stop, step) in models {
        let folder = lay_out(
            &dir,
            &Model {
                name,
                start: 0.0,
                stop,
                step,
            },
            false,
        );
        let fmu = folder.join(format!("{name}.fmu"));
        let shipped = spindle_fmi::archive::read_entry(
            &fmu,
            &format!("extra/org.fmi-standard.fmi-ls-ref/{name}_out.csv"),
        )
        .unwrap();
        std::fs::write(folder.join(format!("{name}_ref.csv")), shipped).unwrap();
    }
    for interface in ["cs", "me"] {
        let o = spindle(&["xcheck", dir.to_str().unwrap(), "--interface", interface]);
        let stdout = String::from_utf8_lossy(&o.stdout);
        assert!(
            o.status.success(),
            "{stdout}\n{}",
            String::from_utf8_lossy(&o.stderr)
        );
        for (name, _, _) in models {
            assert_eq!(
                verdict(&stdout, name),
                ("passed".into(), interface.into()),
                "{stdout}"
            );
        }
    }
}
