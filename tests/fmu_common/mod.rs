//! Helpers shared by the `fmu_*` tests (included with `mod fmu_common;`).
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub const WORKSPACE: &str = env!("CARGO_MANIFEST_DIR");

pub fn spindle(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_spindle"))
        .args(args)
        .current_dir(WORKSPACE)
        .output()
        .expect("run spindle")
}

/// Runs spindle and panics with its stderr unless it succeeds.
pub fn spindle_ok(args: &[&str]) -> Output {
    let o = spindle(args);
    assert!(
        o.status.success(),
        "spindle {args:?} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

/// A fresh scratch directory for one test (under the system temp dir).
pub fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("spindle-fmu-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

pub fn model(rel: &str) -> String {
    Path::new(WORKSPACE).join(rel).to_string_lossy().to_string()
}

/// The runtime library that `spindle export` packs (the same search as the CLI).
pub fn runtime_lib() -> PathBuf {
    let exe = PathBuf::from(env!("CARGO_BIN_EXE_spindle"));
    let dir = exe.parent().unwrap();
    let mut found: Vec<PathBuf> = [
        dir.join("libspindle.so"),
        dir.join("deps").join("libspindle.so"),
    ]
    .into_iter()
    .filter(|p| p.is_file())
    .collect();
    found.sort_by_key(|p| std::cmp::Reverse(std::fs::metadata(p).and_then(|m| m.modified()).ok()));
    found
        .into_iter()
        .next()
        .expect("libspindle.so next to the spindle executable or in deps/")
}

/// Set (by `.ci/run`) to make a missing or outdated portable runtime a test failure;
/// without it the portable-binary test only checks that `spindle export` says so.
pub const REQUIRE_PORTABLE_ENV: &str = "SPINDLE_REQUIRE_PORTABLE_FMU";

/// Where `spindle export` looks for the portable runtime first:
/// `<target>/x86_64-unknown-linux-gnu/fmu/libspindle.so`.
pub fn portable_runtime_lib() -> PathBuf {
    let exe = PathBuf::from(env!("CARGO_BIN_EXE_spindle"));
    let target = exe.parent().and_then(Path::parent).unwrap();
    target.join("x86_64-unknown-linux-gnu/fmu/libspindle.so")
}

/// Exports `args` (model file or flags) to `dir/name.fmu`.
pub fn export(dir: &Path, name: &str, args: &[&str]) -> PathBuf {
    let out = dir.join(format!("{name}.fmu"));
    let mut a = vec!["export"];
    a.extend_from_slice(args);
    let o = out.to_string_lossy().to_string();
    a.extend_from_slice(&["-o", &o]);
    spindle_ok(&a);
    out
}

/// Parses a CSV (header line, then numbers).
pub fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(|s| s.trim().to_string())
        .collect();
    let rows = lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            l.split(',')
                .map(|x| x.trim().parse::<f64>().unwrap())
                .collect()
        })
        .collect();
    (header, rows)
}

/// The Python of `<workspace>/target/fmpy-venv` with fmpy (installed when missing).
pub fn fmpy_python() -> PathBuf {
    crate::venv_common::venv_python_with(WORKSPACE, "import fmpy, fmpy.validation, numpy", "fmpy")
}

/// Runs `tests/fmpy/<script>` with the venv's Python.
pub fn run_fmpy(script: &str, args: &[&str]) -> Output {
    run_fmpy_env(script, args, &[])
}

/// Runs `tests/fmpy/<script>` with extra environment variables.
pub fn run_fmpy_env(script: &str, args: &[&str], env: &[(&str, &str)]) -> Output {
    let py = fmpy_python();
    let path = Path::new(WORKSPACE).join("tests").join("fmpy").join(script);
    let mut c = Command::new(py);
    c.arg(path).args(args).current_dir(WORKSPACE);
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().expect("run python")
}

/// A Model Exchange test FMU from `tests/fmu_import_models/<stem>.c` (compiled with the
/// system's C compiler into `dir`) and its `<stem>.xml` description, packed as
/// `dir/<stem>.fmu`.
pub fn c_fmu(dir: &Path, stem: &str) -> PathBuf {
    let models = Path::new(WORKSPACE).join("tests/fmu_import_models");
    let so = dir.join(format!("{stem}.so"));
    let o = Command::new("cc")
        .args(["-O2", "-shared", "-fPIC", "-o"])
        .arg(&so)
        .arg(models.join(format!("{stem}.c")))
        .output()
        .expect("a C compiler (cc) builds the test FMU");
    assert!(
        o.status.success(),
        "cc: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let fmu = dir.join(format!("{stem}.fmu"));
    spindle_fmi::archive::pack(
        &fmu,
        &[
            spindle_fmi::archive::Entry::file(
                "modelDescription.xml",
                std::fs::read(models.join(format!("{stem}.xml"))).unwrap(),
            ),
            spindle_fmi::archive::Entry::executable(
                &format!("binaries/linux64/{stem}.so"),
                std::fs::read(&so).unwrap(),
            ),
        ],
    )
    .unwrap();
    fmu
}

/// The largest `diff(x, y)` over the times of `a` that `b` also has (within `time_tol`);
/// asserts that all of `a`'s times but at most one were found in `b`.
pub fn worst_at_shared_times(
    a: &[(f64, f64)],
    b: &[(f64, f64)],
    time_tol: f64,
    diff: impl Fn(f64, f64) -> f64,
) -> f64 {
    let mut worst: f64 = 0.0;
    let mut compared = 0;
    for (t, x) in a {
        if let Some((_, y)) = b.iter().find(|(s, _)| (s - t).abs() < time_tol) {
            worst = worst.max(diff(*x, *y));
            compared += 1;
        }
    }
    assert!(
        compared + 1 >= a.len(),
        "only {compared} of {} times compared",
        a.len()
    );
    worst
}
