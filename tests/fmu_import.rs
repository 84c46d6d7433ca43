//! Importing FMUs: hostile archives refused with the specific error, Spindle's own
//! exported FMUs run standalone against the native model and fmpy, a pythonfmu FMU
//! (built here by a third-party producer) with an input, a parameter and a Boolean
//! output against fmpy and its closed form, and an FMU failing midway.

mod fmu_common;
mod venv_common;

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

use fmu_common::{export, model, scratch, spindle, spindle_ok, WORKSPACE};
use spindle_fmi::import::{Fmu, FmuErrorKind};

/// A modelDescription for a Co-Simulation FMU `m` with one output `y` (index 1).
fn description(fmi_version: &str, output_index: usize) -> String {
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="{fmi_version}" modelName="m" guid="{{0}}">
  <CoSimulation modelIdentifier="m"/>
  <ModelVariables>
    <ScalarVariable name="y" valueReference="0" causality="output"><Real/></ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="{output_index}"/></Outputs></ModelStructure>
</fmiModelDescription>
"#
    )
}

enum Item<'a> {
    File(&'a str, &'a [u8]),
    Symlink(&'a str, &'a str),
}

fn zip_of(path: &Path, items: &[Item]) -> PathBuf {
    let mut w = zip::ZipWriter::new(std::fs::File::create(path).unwrap());
    let opts = zip::write::SimpleFileOptions::default();
    for item in items {
        match item {
            Item::File(name, data) => {
                w.start_file(*name, opts).unwrap();
                w.write_all(data).unwrap();
            }
            Item::Symlink(name, target) => w.add_symlink(*name, *target, opts).unwrap(),
        }
    }
    w.finish().unwrap();
    path.to_path_buf()
}

fn load_error(fmu: &Path) -> (FmuErrorKind, String) {
    match Fmu::load(fmu) {
        Ok(_) => panic!("{} loaded", fmu.display()),
        Err(e) => {
            let msg = e.to_string();
            assert!(
                msg.starts_with(&fmu.display().to_string()),
                "the message names the file: {msg}"
            );
            (e.kind, msg)
        }
    }
}

fn archive_entry(kind: &FmuErrorKind) -> Option<String> {
    match kind {
        FmuErrorKind::Archive(a) => a.entry.clone(),
        other => panic!("expected an archive error, got {other:?}"),
    }
}

#[test]
fn hostile_and_broken_archives_are_refused_with_the_specific_error() {
    let dir = scratch("import-hostile");
    let md = description("2.0", 1);
    let escaped = std::env::temp_dir().join("spindle-import-escaped.txt");
    let _ = std::fs::remove_file(&escaped);

    let dotdot = zip_of(
        &dir.join("dotdot.fmu"),
        &[
            Item::File("modelDescription.xml", md.as_bytes()),
            Item::File("../spindle-import-escaped.txt", b"x"),
        ],
    );
    let (kind, msg) = load_error(&dotdot);
    assert_eq!(
        archive_entry(&kind).as_deref(),
        Some("../spindle-import-escaped.txt"),
        "{msg}"
    );

    let absolute = zip_of(
        &dir.join("absolute.fmu"),
        &[
            Item::File("modelDescription.xml", md.as_bytes()),
            Item::File(escaped.to_str().unwrap(), b"x"),
        ],
    );
    let (kind, msg) = load_error(&absolute);
    assert_eq!(archive_entry(&kind).as_deref(), escaped.to_str(), "{msg}");
    assert!(
        !escaped.exists(),
        "nothing was written outside the FMU's directory"
    );

    let symlink = zip_of(
        &dir.join("symlink.fmu"),
        &[
            Item::File("modelDescription.xml", md.as_bytes()),
            Item::Symlink("binaries/linux64/m.so", "/etc/passwd"),
        ],
    );
    let (kind, msg) = load_error(&symlink);
    assert_eq!(
        archive_entry(&kind).as_deref(),
        Some("binaries/linux64/m.so")
    );
    assert!(msg.contains("symbolic link"), "{msg}");

    let whole = std::fs::read(zip_of(
        &dir.join("whole.fmu"),
        &[
            Item::File("modelDescription.xml", md.as_bytes()),
            Item::File("resources/data.bin", &[7u8; 4096]),
        ],
    ))
    .unwrap();
    let truncated = dir.join("truncated.fmu");
    std::fs::write(&truncated, &whole[..whole.len() / 2]).unwrap();
    let (kind, msg) = load_error(&truncated);
    assert_eq!(archive_entry(&kind), None);
    assert!(msg.contains("truncated"), "{msg}");

    let no_binary = zip_of(
        &dir.join("nobinary.fmu"),
        &[Item::File("modelDescription.xml", md.as_bytes())],
    );
    let (kind, _) = load_error(&no_binary);
    assert_eq!(
        kind,
        FmuErrorKind::MissingBinary("binaries/linux64/m.so".into())
    );

    let unknown = zip_of(
        &dir.join("unknown.fmu"),
        &[Item::File(
            "modelDescription.xml",
            description("2.0", 99).as_bytes(),
        )],
    );
    let (kind, msg) = load_error(&unknown);
    assert!(
        matches!(&kind, FmuErrorKind::Description(d) if d.contains("Outputs") && d.contains("99")),
        "{msg}"
    );

    let fmi3 = zip_of(
        &dir.join("fmi3.fmu"),
        &[Item::File(
            "modelDescription.xml",
            description("4.0", 1).as_bytes(),
        )],
    );
    assert_eq!(
        load_error(&fmi3).0,
        FmuErrorKind::UnsupportedVersion("4.0".into())
    );

    let garbage = zip_of(
        &dir.join("garbage.fmu"),
        &[Item::File(
            "modelDescription.xml",
            b"<fmiModelDescription fmiVersion=",
        )],
    );
    assert!(matches!(
        load_error(&garbage).0,
        FmuErrorKind::Description(_)
    ));

    // A real shared library that is not an FMU: the first missing function is named.
    let libm = [
        "/lib/x86_64-linux-gnu/libm.so.6",
        "/usr/lib64/libm.so.6",
        "/lib64/libm.so.6",
    ]
    .into_iter()
    .find(|p| Path::new(p).is_file())
    .expect("libm.so.6");
    let not_fmu = zip_of(
        &dir.join("notfmu.fmu"),
        &[
            Item::File("modelDescription.xml", md.as_bytes()),
            Item::File("binaries/linux64/m.so", &std::fs::read(libm).unwrap()),
        ],
    );
    let (kind, msg) = load_error(&not_fmu);
    assert_eq!(
        kind,
        FmuErrorKind::MissingSymbol {
            binary: "binaries/linux64/m.so".into(),
            symbol: "fmi2SetRealInputDerivatives",
        },
        "{msg}"
    );

    // The command line reports the same, as a model error, and writes nothing.
    let out = dir.join("out.csv");
    let o = spindle(&[
        "simulate",
        dotdot.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("dotdot.fmu") && err.contains("../spindle-import-escaped.txt"),
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn unpacked_directory_is_removed_and_once_per_process_is_honoured() {
    let dir = scratch("import-once");
    let fmu = export(&dir, "msd", &[&model("models/mass_spring_damper.mo")]);
    let f = Fmu::load(&fmu).unwrap();
    let unpacked = f.dir.clone();
    assert!(unpacked.join("modelDescription.xml").is_file());
    let a = f.instantiate("a", false).unwrap();
    let b = f
        .instantiate("b", false)
        .expect("two instances of an FMU that allows it");
    drop((a, b, f));
    assert!(
        !unpacked.exists(),
        "the private directory is removed with the FMU"
    );

    let mut entries = spindle_fmi::archive::read_all(&fmu).unwrap();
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
    let once = dir.join("once.fmu");
    spindle_fmi::archive::pack(&once, &entries).unwrap();
    let f = Fmu::load(&once).unwrap();
    let first = f.instantiate("first", false).unwrap();
    let e = f
        .instantiate("second", false)
        .err()
        .expect("a second instance is refused");
    assert_eq!(e.kind, FmuErrorKind::OnlyOncePerProcess);
    assert!(e
        .to_string()
        .contains("canBeInstantiatedOnlyOncePerProcess"));
    drop(first);
    f.instantiate("third", false)
        .expect("allowed again once the first is freed");
}

fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let names = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|x| x.parse::<f64>().unwrap()).collect())
        .collect();
    (names, rows)
}

/// Largest difference of the named columns (same rows), relative to each column's range.
fn max_relative_difference(a: &Path, b: &Path, columns: &[&str]) -> f64 {
    let (na, ra) = read_csv(a);
    let (nb, rb) = read_csv(b);
    assert_eq!(
        ra.len(),
        rb.len(),
        "{} vs {}: row counts",
        a.display(),
        b.display()
    );
    let mut worst: f64 = 0.0;
    for c in columns {
        let ia = na
            .iter()
            .position(|n| n == c)
            .unwrap_or_else(|| panic!("{c} in {na:?}"));
        let ib = nb
            .iter()
            .position(|n| n == c)
            .unwrap_or_else(|| panic!("{c} in {nb:?}"));
        let (lo, hi) = ra.iter().fold((f64::MAX, f64::MIN), |(l, h), r| {
            (l.min(r[ia]), h.max(r[ia]))
        });
        let range = (hi - lo).max(1e-300);
        for (x, y) in ra.iter().zip(&rb) {
            // fmpy writes the floating-point k·h, Spindle the grid decimals.
            assert_eq!(
                spindle::result_file::table_time(x[0]),
                spindle::result_file::table_time(y[0]),
                "the same output times"
            );
            worst = worst.max((x[ia] - y[ib]).abs() / range);
        }
    }
    worst
}

fn fmpy_reference(fmu: &Path, out: &Path, args: &[&str]) {
    let python = venv_common::venv_python_with(WORKSPACE, "import fmpy", "fmpy");
    let script = Path::new(WORKSPACE).join("tests/fmpy/reference_run.py");
    let o = Command::new(python)
        .arg(script)
        .arg(fmu)
        .arg(out)
        .args(args)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "fmpy: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn exported_mass_spring_damper_runs_standalone_like_the_model_and_fmpy() {
    let dir = scratch("import-msd");
    let fmu = export(&dir, "msd", &[&model("models/mass_spring_damper.mo")]);
    let (fmu_csv, mo_csv, py_csv) = (dir.join("fmu.csv"), dir.join("mo.csv"), dir.join("py.csv"));
    let s = |p: &Path| p.to_str().unwrap().to_string();
    spindle_ok(&["simulate", &s(&fmu), "--out", &s(&fmu_csv)]);
    spindle_ok(&[
        "simulate",
        &model("models/mass_spring_damper.mo"),
        "--out",
        &s(&mo_csv),
    ]);
    // The runtime integrates exactly between communication points (exact stops), so the
    // communication step adds no error: the two differ by the integrator tolerance only.
    let d = max_relative_difference(&fmu_csv, &mo_csv, &["x", "v"]);
    assert!(d < 1e-6, "FMU vs model: {d:e}");
    // Against the closed-form step response (m = 1, k = 4, c = 0.8, F = 2).
    let (names, rows) = read_csv(&fmu_csv);
    let ix = names.iter().position(|n| n == "x").unwrap();
    let (wn, zeta): (f64, f64) = (2.0, 0.8 / (2.0 * 2.0));
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    for r in &rows {
        let t = r[0];
        let exact = 0.5
            * (1.0
                - (-zeta * wn * t).exp()
                    * ((wd * t).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * t).sin()));
        assert!(
            (r[ix] - exact).abs() < 1e-5,
            "x({t}) = {} vs {exact}",
            r[ix]
        );
    }
    fmpy_reference(
        &fmu,
        &py_csv,
        &["--interface=cs", "--stop=10", "--step=0.01"],
    );
    let d = max_relative_difference(&fmu_csv, &py_csv, &["x", "v"]);
    assert!(d < 1e-12, "Spindle vs fmpy, same FMU and steps: {d:e}");
}

#[test]
fn exported_rig_runs_standalone_like_the_model() {
    let dir = scratch("import-rig");
    let rig = model("models/amb_rig.mo");
    let fmu = export(&dir, "rig", &[&rig]);
    let md = spindle_fmi::import::read_description(&fmu).unwrap();
    let outputs: Vec<String> = md
        .variables
        .iter()
        .filter(|v| v.causality == spindle_fmi::description::Causality::Output)
        .map(|v| v.name.clone())
        .collect();
    assert!(!outputs.is_empty());
    let (fmu_csv, mo_csv) = (dir.join("fmu.csv"), dir.join("mo.csv"));
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let times = ["--stop", "0.01", "--step", "1e-4"];
    let mut a = vec!["simulate".to_string(), s(&fmu), "--out".into(), s(&fmu_csv)];
    a.extend(times.iter().map(|x| x.to_string()));
    spindle_ok(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let vars = outputs.join(",");
    let mut b = vec![
        "simulate",
        &rig,
        "--out",
        mo_csv.to_str().unwrap(),
        "--vars",
        &vars,
    ];
    b.extend(["--stop", "0.01", "--interval", "1e-4"]);
    spindle_ok(&b);
    let cols: Vec<&str> = outputs.iter().map(String::as_str).collect();
    let d = max_relative_difference(&fmu_csv, &mo_csv, &cols);
    assert!(
        d < 1e-4,
        "rig FMU vs model, every output relative to its range: {d:e}"
    );
}

/// The pythonfmu FMU, built by its own command-line tool into `dir`, and the
/// environment its binary needs in a host that is not Python: the interpreter's shared
/// library preloaded and the venv's packages on the path.
fn pythonfmu_fmu(dir: &Path) -> (PathBuf, Vec<(String, String)>) {
    let python = venv_common::venv_python_with(WORKSPACE, "import pythonfmu", "pythonfmu");
    let source = Path::new(WORKSPACE).join("tests/fmu_import_models/GainAlarm.py");
    let o = Command::new(&python)
        .args(["-m", "pythonfmu", "build", "-f"])
        .arg(&source)
        .arg("-d")
        .arg(dir)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "pythonfmu build: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let query = "import sysconfig, os, site; print(os.path.join(sysconfig.get_config_var('LIBDIR'), sysconfig.get_config_var('LDLIBRARY'))); print(site.getsitepackages()[0])";
    let o = Command::new(&python).args(["-c", query]).output().unwrap();
    let text = String::from_utf8(o.stdout).unwrap();
    let mut lines = text.lines();
    let (lib, site) = (
        lines.next().unwrap().to_string(),
        lines.next().unwrap().to_string(),
    );
    assert!(
        lib.ends_with(".so") || lib.contains(".so."),
        "pythonfmu FMUs need a shared libpython, this Python has {lib}"
    );
    (
        dir.join("GainAlarm.fmu"),
        vec![("LD_PRELOAD".into(), lib), ("PYTHONPATH".into(), site)],
    )
}

fn spindle_env(args: &[&str], env: &[(String, String)]) -> std::process::Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_spindle"));
    c.args(args).current_dir(WORKSPACE);
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().unwrap()
}

#[test]
fn pythonfmu_fmu_with_input_parameter_and_boolean_matches_fmpy_and_closed_form() {
    let dir = scratch("import-pythonfmu");
    let (fmu, env) = pythonfmu_fmu(&dir);
    let input = dir.join("in.csv");
    std::fs::write(&input, "time,u\n0,0\n1,1\n").unwrap();
    let (out, py) = (dir.join("spindle.csv"), dir.join("fmpy.csv"));
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let o = spindle_env(
        &[
            "simulate",
            &s(&fmu),
            "--stop",
            "1",
            "--step",
            "0.05",
            "--input",
            &s(&input),
            "-p",
            "k=3",
            "-p",
            "threshold=1.5",
            "--out",
            &s(&out),
        ],
        &env,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (names, rows) = read_csv(&out);
    assert_eq!(names, ["time", "y", "alarm"]);
    assert_eq!(rows.len(), 21);
    // The slave computes y = k·u(t_k) in the step from t_k: one step of delay.
    for w in rows.windows(2) {
        let (t_k, row) = (w[0][0], &w[1]);
        assert!(
            (row[1] - 3.0 * t_k).abs() < 1e-12,
            "y({}) = {}",
            row[0],
            row[1]
        );
        assert_eq!(
            row[2],
            if 3.0 * t_k > 1.5 { 1.0 } else { 0.0 },
            "alarm at {}",
            row[0]
        );
    }
    fmpy_reference(
        &fmu,
        &py,
        &[
            "--interface=cs",
            "--stop=1",
            "--step=0.05",
            &format!("--input={}", s(&input)),
            "k=3",
            "threshold=1.5",
        ],
    );
    let d = max_relative_difference(&out, &py, &["y", "alarm"]);
    assert!(d < 1e-12, "Spindle vs fmpy: {d:e}");
}

#[test]
fn fmu_failing_midway_reports_time_and_message_and_keeps_the_rows_before() {
    let dir = scratch("import-failure");
    let (fmu, env) = pythonfmu_fmu(&dir);
    let out = dir.join("partial.csv");
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let o = spindle_env(
        &[
            "simulate",
            &s(&fmu),
            "--stop",
            "1",
            "--step",
            "0.1",
            "-p",
            "failAt=0.55",
            "--fmu-log",
            "--out",
            &s(&out),
        ],
        &env,
    );
    assert_eq!(o.status.code(), Some(1), "a model error, not a crash");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("fmi2DoStep returned fmi2"), "{err}");
    assert!(
        err.contains("t = 0.5 s"),
        "the time of the failed step: {err}"
    );
    assert!(
        err.contains("failAt = 0.55 s reached"),
        "the FMU's message: {err}"
    );
    assert!(err.contains("6 rows up to t = 0.5 s"), "{err}");
    let (_, rows) = read_csv(&out);
    let times: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    assert_eq!(times.len(), 6);
    assert!((times[5] - 0.5).abs() < 1e-12);
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "no temporary file left behind");
}

/// The Model Exchange test FMU: `tests/fmu_import_models/bouncing_ball_me.c` compiled
/// with the system's C compiler and packed with its description.
fn bouncing_ball_me(dir: &Path) -> PathBuf {
    fmu_common::c_fmu(dir, "bouncing_ball_me")
}

#[test]
fn model_exchange_ball_on_spindles_bdf_bounces_at_the_closed_form_times_and_agrees_with_fmpy() {
    let dir = scratch("import-me");
    let fmu = bouncing_ball_me(&dir);
    let (out, py) = (dir.join("spindle.csv"), dir.join("fmpy.csv"));
    let s = |p: &Path| p.to_str().unwrap().to_string();
    spindle_ok(&[
        "simulate",
        &s(&fmu),
        "--interface",
        "me",
        "--rtol",
        "1e-6",
        "--out",
        &s(&out),
    ]);
    let (names, rows) = read_csv(&out);
    assert_eq!(names, ["time", "h", "v"]);
    // Events are recorded twice (before, after): the impact times and the speeds after.
    let impacts: Vec<(f64, f64)> = rows
        .windows(2)
        .filter(|w| w[0][0] == w[1][0])
        .map(|w| (w[1][0], w[1][2]))
        .collect();
    let g = 9.81f64;
    let mut t = (2.0 / g).sqrt();
    let mut w = g * t;
    for (k, &(ti, vi)) in impacts.iter().take(6).enumerate() {
        w *= 0.7;
        assert!(
            (ti - t).abs() < 1e-6,
            "impact {k} at {ti} s, closed form {t} s"
        );
        assert!(
            (vi - w).abs() < 1e-5 * w.max(1.0),
            "speed after impact {k}: {vi} vs {w}"
        );
        t += 2.0 * w / g;
    }
    let first_flight = rows.iter().filter(|r| r[0] < 0.45);
    for r in first_flight {
        assert!(
            (r[1] - (1.0 - 0.5 * g * r[0] * r[0])).abs() < 1e-6,
            "h({})",
            r[0]
        );
    }
    // fmpy (CVode, the same tolerance): the same heights on the output grid while the
    // bounces are long (fmpy's own event times are within its tolerance).
    fmpy_reference(
        &fmu,
        &py,
        &["--interface=me", "--stop=3", "--step=0.01", "--rtol=1e-6"],
    );
    let (_, reference) = read_csv(&py);
    let on_grid = |rows: &[Vec<f64>]| -> Vec<(f64, f64)> {
        let mut v: Vec<(f64, f64)> = rows
            .iter()
            .filter(|r| r[0] <= 1.8 && ((r[0] / 0.01).round() * 0.01 - r[0]).abs() < 1e-9)
            .map(|r| (r[0], r[1]))
            .collect();
        v.dedup_by(|a, b| a.0 == b.0);
        v
    };
    let (a, b) = (on_grid(&rows), on_grid(&reference));
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert!((x.0 - y.0).abs() < 1e-12);
        assert!(
            (x.1 - y.1).abs() < 1e-4,
            "h({}) = {} (Spindle) vs {} (fmpy)",
            x.0,
            x.1,
            y.1
        );
    }
}

#[test]
fn fmu_info_shows_interfaces_flags_experiment_and_variables() {
    let dir = scratch("import-info");
    let msd = export(&dir, "msd", &[&model("models/mass_spring_damper.mo")]);
    let o = spindle_ok(&["fmu", "info", msd.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&o.stdout);
    for expected in [
        "FMI version",
        "MassSpringDamper",
        "Spindle",
        "linux64",
        "modelIdentifier msd",
        "canGetAndSetFMUstate                    yes",
        "startTime 0, stopTime 10, stepSize 0.01, tolerance 1e-8",
    ] {
        assert!(text.contains(expected), "{expected:?} in\n{text}");
    }
    let row = |name: &str| {
        text.lines()
            .find(|l| l.split_whitespace().next() == Some(name))
            .unwrap_or_else(|| panic!("a row for {name} in\n{text}"))
            .split_whitespace()
            .collect::<Vec<_>>()
    };
    assert_eq!(&row("x")[..5], ["x", "0", "Real", "output", "continuous"]);
    assert_eq!(
        &row("k")[..7],
        ["k", "3", "Real", "parameter", "fixed", "exact", "4"]
    );
    let ball = bouncing_ball_me(&dir);
    let o = spindle_ok(&["fmu", "info", ball.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("Model Exchange                            modelIdentifier bouncing_ball_me"),
        "{text}"
    );
    assert!(!text.contains("Co-Simulation"), "{text}");
    assert!(
        text.contains("event indicators                          1"),
        "{text}"
    );
    assert!(
        text.contains("continuous states                         2"),
        "{text}"
    );
    let o = spindle(&["simulate", ball.to_str().unwrap(), "--interface", "cs"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no Co-Simulation interface"));
}
