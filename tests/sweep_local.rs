//! `spindle sweep` on one machine: the rig study gives the same table with one job,
//! two jobs and two merged shards, and its numbers obey the physics of a linear rotor
//! model; an interrupted study resumes with only its missing cases; failing cases are
//! recorded with their errors while the others complete.

mod sweep_common;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use sweep_common::*;

#[test]
fn jobs_and_shards_give_the_same_table() {
    let dir = scratch("jobs");
    let study = rig_study();
    let out = |name: &str| path(&dir.join(name));
    spindle_ok(&["sweep", &study, "--jobs", "1", "--out", &out("one.csv")]);
    spindle_ok(&["sweep", &study, "--jobs", "2", "--out", &out("two.csv")]);
    spindle_ok(&["sweep", &study, "--shard", "1/2", "--out", &out("s1.csv")]);
    spindle_ok(&["sweep", &study, "--shard", "2/2", "--out", &out("s2.csv")]);
    let merged = out("merged.csv");
    spindle_ok(&[
        "sweep",
        &study,
        "--merge",
        &out("s2.csv"),
        &out("s1.csv"),
        "--out",
        &merged,
    ]);

    let one = Table::read(&dir.join("one.csv"));
    assert_eq!(one.rows.len(), 45);
    assert_eq!(one.ids(), (0..45).collect::<Vec<_>>());
    assert!(
        one.rows.iter().all(|r| r[one.col("status")] == "ok"),
        "every case ran"
    );
    assert_same(&one, &Table::read(&dir.join("two.csv")), "--jobs 2");
    assert_same(&one, &Table::read(&dir.join("merged.csv")), "merged shards");
    let s2 = Table::read(&dir.join("s2.csv"));
    assert!(
        s2.ids().iter().all(|id| id % 2 == 1),
        "shard 2/2 holds the odd ids"
    );
    assert_eq!(s2.rows.len(), 22);

    // Linear bearings, no runout, a centred start: the whole response is proportional
    // to the unbalance, so G6.3 (47 µin) over G2.5 (19 µin) is 47/19 at every speed, in
    // the simulated orbit, the coil current and the steady-state orbit alike.
    let e = one.col("eResidual [inch]");
    let runout = one.col("runoutTIR [inch]");
    let rows_at = |ecc: &str| -> Vec<usize> {
        (0..45)
            .filter(|&k| one.rows[k][e] == ecc && one.rows[k][runout] == "0")
            .collect()
    };
    let (g25, g63) = (rows_at("1.9e-5"), rows_at("4.7e-5"));
    assert_eq!(g25.len(), 5);
    for (&a, &b) in g25.iter().zip(&g63) {
        for q in ["orbitA", "peakCoilCurrentA", "steadyOrbitA"] {
            let ratio = one.number(b, q) / one.number(a, q);
            assert!(
                (ratio - 47.0 / 19.0).abs() < 1e-4,
                "{q} at rpm {}: ratio {ratio}",
                one.rows[a][one.col("rpm")]
            );
        }
    }
}

#[test]
fn simulated_orbit_and_current_settle_on_the_synchronous_response() {
    // 300 ms from the centred rotor: the free modes (ζ ≈ 0.1 near 120-200 Hz) have decayed
    // by e^-19 by 250 ms, so over the last 50 ms the simulation is the steady unbalance
    // response that the harmonic analysis computes directly; sampling 150 points per
    // revolution at 40,000 rpm misses a peak by less than 1 - cos(π/150) = 2e-4.
    let dir = scratch("settle");
    let study = dir.join("settle.toml");
    std::fs::write(
        &study,
        format!(
            r#"model = "{WORKSPACE}/models/amb_rig.mo"
[experiment]
stop = 0.3
interval = 1e-5
[[vary]]
name = "rpm"
values = [10000, 40000]
[[record]]
name = "orbit"
kind = "orbit_max"
signals = ["sensorPosition[1]", "sensorPosition[3]"]
window = [0.25, 0.3]
[[record]]
name = "current"
kind = "max_abs"
signal = "coilCurrent[1]"
window = [0.25, 0.3]
[[record]]
name = "steadyOrbit"
kind = "response_orbit"
signals = ["sensorPosition[1]", "sensorPosition[3]"]
[[record]]
name = "steadyCurrent"
kind = "response_amplitude"
signal = "coilCurrent[1]"
"#
        ),
    )
    .unwrap();
    let out = dir.join("settle.csv");
    spindle_ok(&["sweep", &path(&study), "--out", &path(&out)]);
    let t = Table::read(&out);
    for row in 0..2 {
        for (sim, steady) in [("orbit", "steadyOrbit"), ("current", "steadyCurrent")] {
            let (a, b) = (t.number(row, sim), t.number(row, steady));
            assert!(
                (a / b - 1.0).abs() < 2e-4,
                "case {row}: {sim} {a} vs {steady} {b}"
            );
        }
    }
}

#[test]
fn an_interrupted_study_resumes_with_only_its_missing_cases() {
    let dir = scratch("resume");
    let study = rig_study();
    let full = path(&dir.join("full.csv"));
    spindle_ok(&["sweep", &study, "--jobs", "2", "--out", &full]);

    // Interrupt a one-job run once a few rows are in its table.
    let partial = dir.join("partial.csv");
    let mut child = Command::new(SPINDLE)
        .args(["sweep", &study, "--jobs", "1", "--out", &path(&partial)])
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while std::fs::read_to_string(&partial).map_or(0, |t| t.lines().count()) < 6 {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no rows appeared"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let kept = Table::read(&partial).rows.len();
    assert!((5..45).contains(&kept), "interrupted with {kept} rows");

    let plan = spindle(&["sweep", &study, "--plan", "--out", &path(&partial)]);
    let plan: serde_json::Value = serde_json::from_slice(&plan.stdout).unwrap();
    assert_eq!(plan["total"], 45);
    assert_eq!(plan["cases"].as_array().unwrap().len(), 45 - kept);

    let err = spindle_ok(&["sweep", &study, "--jobs", "2", "--out", &path(&partial)]);
    assert!(err.contains(&format!("ran {} case(s)", 45 - kept)), "{err}");
    assert_same(
        &Table::read(&dir.join("full.csv")),
        &Table::read(&partial),
        "resumed",
    );

    // A complete table runs nothing and stays as it is.
    let before = std::fs::read_to_string(&partial).unwrap();
    let err = spindle_ok(&["sweep", &study, "--out", &path(&partial)]);
    assert!(err.contains("ran 0 case(s)"), "{err}");
    assert_eq!(std::fs::read_to_string(&partial).unwrap(), before);
}

#[test]
fn failing_cases_are_recorded_and_the_others_complete() {
    let dir = scratch("failing");
    let study = dir.join("msd.toml");
    std::fs::write(
        &study,
        format!(
            r#"model = "{WORKSPACE}/models/mass_spring_damper.mo"
[parameters]
c = 0.8
[experiment]
stop = 5
interval = 1e-3
tolerance = 1e-8
[[vary]]
name = "m"
values = [1, 0, 2]
[[vary]]
name = "k"
values = [4, -1e6]
[[record]]
name = "peak"
kind = "max"
signal = "x"
"#
        ),
    )
    .unwrap();
    let out = dir.join("msd.csv");
    let err = spindle_ok(&["sweep", &path(&study), "--out", &path(&out)]);
    assert!(err.contains("2 ok, 4 failed"), "{err}");
    let t = Table::read(&out);
    let (status, error, peak) = (t.col("status"), t.col("error"), t.col("peak"));
    let row = |m: &str, k: &str| {
        t.rows
            .iter()
            .find(|r| r[t.col("m")] == m && r[t.col("k")] == k)
            .unwrap()
    };
    // m = 0: 1/m in the model is a model error, named with its place in the file.
    for k in ["4", "-1000000"] {
        let r = row("0", k);
        assert_eq!(r[status], "failed");
        assert_eq!(r[peak], "NaN");
        assert!(r[error].contains("division by zero"), "{}", r[error]);
        assert!(
            r[error].contains("mass_spring_damper.mo:15:"),
            "{}",
            r[error]
        );
    }
    // k < 0: an unstable oscillator whose state overflows, a solver failure.
    for m in ["1", "2"] {
        let r = row(m, "-1000000");
        assert_eq!(r[status], "failed");
        assert!(r[error].contains("simulation failed"), "{}", r[error]);
    }
    // The others: the step-response overshoot F/k·(1 + exp(−ζπ/√(1−ζ²))), F = 2.
    for m in [1.0f64, 2.0] {
        let r = row(&m.to_string(), "4");
        assert_eq!(r[status], "ok");
        let zeta = 0.8 / (2.0 * (4.0 * m).sqrt());
        let want = 0.5 * (1.0 + (-zeta * std::f64::consts::PI / (1.0 - zeta * zeta).sqrt()).exp());
        let got: f64 = r[peak].parse().unwrap();
        assert!((got - want).abs() < 1e-5 * want, "m = {m}: {got} vs {want}");
    }
}

#[test]
fn study_mistakes_stop_before_any_case_runs() {
    let dir = scratch("mistakes");
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        path(&p)
    };
    let model = format!("{WORKSPACE}/models/mass_spring_damper.mo");
    let typo = write(
        "typo.toml",
        &format!("model = \"{model}\"\n[[vary]]\nname = \"m\"\nvalues = [1]\n[[record]]\nname = \"p\"\nkind = \"max\"\nsignal = \"xx\"\n"),
    );
    let o = spindle(&["sweep", &typo, "--out", &path(&dir.join("t.csv"))]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("no variable \"xx\"") && err.contains("did you mean"),
        "{err}"
    );
    assert!(!dir.join("t.csv").exists(), "nothing written");
    let unknown = write(
        "unknown.toml",
        &format!("model = \"{model}\"\n[[vary]]\nname = \"kk\"\nvalues = [1]\n"),
    );
    let o = spindle(&["sweep", &unknown, "--out", &path(&dir.join("u.csv"))]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("no top-level parameter") && err.contains("did you mean"),
        "{err}"
    );

    // A table written for another study is refused, not overwritten.
    let other = dir.join("other.csv");
    std::fs::write(&other, "case,a,b,status,wall_time,error\n").unwrap();
    let good = write(
        "good.toml",
        &format!("model = \"{model}\"\n[[vary]]\nname = \"m\"\nvalues = [1]\n[[record]]\nname = \"p\"\nkind = \"max\"\nsignal = \"x\"\n"),
    );
    let o = spindle(&["sweep", &good, "--out", &path(&other)]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("another study"));
    assert_eq!(
        std::fs::read_to_string(&other).unwrap(),
        "case,a,b,status,wall_time,error\n"
    );

    let o = spindle(&["sweep", &good, "--shard", "3/2"]);
    assert_eq!(o.status.code(), Some(2));
    let o = spindle(&["sweep", &path(&dir.join("missing.toml"))]);
    assert_eq!(o.status.code(), Some(2));
    let bad = write("bad.toml", "model = 3\n");
    let o = spindle(&["sweep", &bad]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("bad.toml"));
}

#[test]
fn every_shipped_study_is_valid() {
    let dir = scratch("shipped");
    let mut found = Vec::new();
    for entry in std::fs::read_dir(format!("{WORKSPACE}/studies")).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().is_some_and(|e| e == "toml") {
            let o = spindle(&[
                "sweep",
                &path(&p),
                "--plan",
                "--out",
                &path(&dir.join("none.csv")),
            ]);
            assert!(
                o.status.success(),
                "{}: {}",
                p.display(),
                String::from_utf8_lossy(&o.stderr)
            );
            let plan: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
            let name = p.file_stem().unwrap().to_string_lossy().to_string();
            found.push((name, plan["total"].as_u64().unwrap()));
        }
    }
    found.sort();
    let want = [
        ("amb_rig_tolerances", 20),
        ("amb_rig_unbalance", 45),
        ("mass_spring_damper", 9),
    ];
    let want: Vec<(String, u64)> = want.iter().map(|(n, c)| (n.to_string(), *c)).collect();
    assert_eq!(found, want);
}

#[test]
fn the_oscillator_study_matches_the_step_response_overshoot() {
    let dir = scratch("msd");
    let out = dir.join("msd.csv");
    let study = format!("{WORKSPACE}/studies/mass_spring_damper.toml");
    spindle_ok(&["sweep", &study, "--out", &path(&out)]);
    let t = Table::read(&out);
    assert_eq!(t.rows.len(), 9);
    let (k, f) = (4.0, 2.0);
    for row in 0..9 {
        let (m, c) = (t.number(row, "m"), t.number(row, "c"));
        let zeta = c / (2.0 * (k * m).sqrt());
        let want =
            f / k * (1.0 + (-zeta * std::f64::consts::PI / (1.0 - zeta * zeta).sqrt()).exp());
        let got = t.number(row, "peakPosition");
        assert!(
            (got - want).abs() < 1e-5 * want,
            "m = {m}, c = {c}: {got} vs {want}"
        );
    }
}
