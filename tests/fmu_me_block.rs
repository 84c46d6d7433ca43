//! `Fmi.ModelExchange` blocks: imported Model Exchange FMUs whose states are integrated
//! with the native blocks' in one DAE (netlists in tests/models/fmu_me_block/). The
//! Reference FMUs run alone as blocks agree with the closed forms and with
//! `spindle simulate X.fmu --interface me`; a lag FMU with an input and a feedthrough
//! output (tests/fmu_import_models/lag_me.c), driven by and feeding native blocks and
//! instantiated twice, agrees with its closed form.

mod fmu_common;
mod venv_common;

use std::path::{Path, PathBuf};

use fmu_common::{c_fmu, export, model, read_csv, scratch, spindle, spindle_ok, WORKSPACE};

const MODELS: &str = "tests/models/fmu_me_block";
const REFERENCE_FMUS: &str = "tests/data/fmus/reference-fmus";

/// A scratch directory with the test netlists, the Reference FMUs they use and the lag FMU.
fn setup(test: &str) -> PathBuf {
    let dir = scratch(test);
    let ws = Path::new(WORKSPACE);
    for e in std::fs::read_dir(ws.join(MODELS)).unwrap() {
        let p = e.unwrap().path();
        std::fs::copy(&p, dir.join(p.file_name().unwrap())).unwrap();
    }
    for fmu in ["Dahlquist", "VanDerPol", "BouncingBall", "Stair"] {
        let name = format!("{fmu}.fmu");
        std::fs::copy(ws.join(REFERENCE_FMUS).join(&name), dir.join(&name)).unwrap();
    }
    c_fmu(&dir, "lag_me");
    dir
}

/// A result table: the header and the rows.
struct Table {
    names: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Table {
    fn read(path: &Path) -> Self {
        let (names, rows) = read_csv(path);
        Self { names, rows }
    }
    fn col(&self, name: &str) -> usize {
        self.names
            .iter()
            .position(|n| n == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.names))
    }
    /// `(t, value)` of a column, one per time (the later row at a repeated event time).
    fn series(&self, name: &str) -> Vec<(f64, f64)> {
        let c = self.col(name);
        let mut out: Vec<(f64, f64)> = Vec::new();
        for r in &self.rows {
            match out.last_mut() {
                Some(last) if last.0 == r[0] => last.1 = r[c],
                _ => out.push((r[0], r[c])),
            }
        }
        out
    }
    /// Times at which two rows share a time (an event), with the value after it.
    fn events(&self, name: &str) -> Vec<(f64, f64)> {
        let c = self.col(name);
        self.rows
            .windows(2)
            .filter(|w| w[0][0] == w[1][0])
            .map(|w| (w[1][0], w[1][c]))
            .collect()
    }
}

/// Simulates `target` (a netlist or an FMU) with extra arguments into `dir/<out>.csv`.
fn simulate(dir: &Path, target: &str, out: &str, extra: &[&str]) -> Table {
    let csv = dir.join(format!("{out}.csv"));
    let t = dir.join(target);
    let mut args = vec![
        "simulate",
        t.to_str().unwrap(),
        "--out",
        csv.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    spindle_ok(&args);
    Table::read(&csv)
}

/// Largest `|a − b| / max(|b|, floor)` over the times both series share.
fn max_relative(a: &[(f64, f64)], b: &[(f64, f64)], floor: f64) -> f64 {
    fmu_common::worst_at_shared_times(a, b, 1e-12, |x, y| (x - y).abs() / y.abs().max(floor))
}

#[test]
fn dahlquist_block_is_the_exponential_decay_and_matches_the_fmu_run_alone() {
    let dir = setup("me-dahlquist");
    for (k, extra) in [(2.0, &[][..]), (0.5, &["-p", "fmu.k=0.5"][..])] {
        let table = simulate(&dir, "Dahlquist.mo", &format!("block-{k}"), extra);
        let x = table.series("x");
        assert_eq!(x.last().unwrap().0, 2.0, "ran to the stop time");
        let exact: Vec<(f64, f64)> = x.iter().map(|(t, _)| (*t, (-k * t).exp())).collect();
        let err = max_relative(&x, &exact, 0.0);
        println!("Dahlquist k = {k}: largest relative error {err:.2e} against e^(-kt)");
        assert!(err < 1e-6, "k = {k}: relative error {err}");
        let alone = simulate(
            &dir,
            "Dahlquist.fmu",
            &format!("alone-{k}"),
            &[
                "--interface",
                "me",
                "--rtol",
                "1e-10",
                "--stop",
                "2",
                "--step",
                "0.01",
                "-p",
                &format!("k={k}"),
            ],
        );
        let diff = max_relative(&x, &alone.series("x"), 0.0);
        assert!(diff < 1e-6, "k = {k}: block and FMU alone differ by {diff}");
    }
}

#[test]
fn van_der_pol_block_matches_the_fmu_run_alone() {
    let dir = setup("me-vdp");
    let block = simulate(&dir, "VanDerPol.mo", "block", &[]);
    let alone = simulate(
        &dir,
        "VanDerPol.fmu",
        "alone",
        &[
            "--interface",
            "me",
            "--rtol",
            "1e-10",
            "--stop",
            "20",
            "--step",
            "0.01",
        ],
    );
    // The limit cycle's amplitude is about 2: differences are relative to it.
    for x in ["x0", "x1"] {
        let d = max_relative(&block.series(x), &alone.series(x), 2.0);
        println!("Van der Pol {x}: block vs FMU alone {d:.2e} of the amplitude");
        assert!(d < 1e-6, "{x}: {d}");
    }
    // A limit cycle of amplitude 2.0 (μ = 1: 2.009), whatever the start.
    let peak = block
        .series("x0")
        .iter()
        .filter(|(t, _)| *t > 10.0)
        .fold(0.0f64, |m, (_, x)| m.max(x.abs()));
    assert!((peak - 2.009).abs() < 0.01, "limit-cycle amplitude {peak}");
}

#[test]
fn bouncing_ball_block_bounces_at_the_closed_form_times() {
    let dir = setup("me-ball");
    let block = simulate(&dir, "BouncingBall.mo", "block", &[]);
    let impacts = block.events("v");
    // Dropped from 1 m with g = 9.81 m/s²: first impact at √(2/g), then flights of 2w/g
    // with the speed w after each impact e·w before it.
    let (g, e) = (9.81f64, 0.7);
    let mut t = (2.0 / g).sqrt();
    let mut w = g * t;
    assert!(impacts.len() >= 6, "impacts {impacts:?}");
    for (k, &(ti, vi)) in impacts.iter().take(6).enumerate() {
        w *= e;
        assert!(
            (ti - t).abs() < 1e-6,
            "impact {k} at {ti} s, closed form {t} s"
        );
        assert!(
            (vi - w).abs() < 1e-5 * w,
            "speed {vi} after impact {k}, closed form {w}"
        );
        t += 2.0 * w / g;
    }
    let alone = simulate(
        &dir,
        "BouncingBall.fmu",
        "alone",
        &[
            "--interface",
            "me",
            "--rtol",
            "1e-9",
            "--stop",
            "3",
            "--step",
            "0.01",
        ],
    );
    let a = alone.events("v");
    for (k, ((tb, _), (ta, _))) in impacts.iter().zip(&a).take(6).enumerate() {
        assert!(
            (tb - ta).abs() < 1e-6,
            "impact {k}: block {tb} s, FMU alone {ta} s"
        );
    }
}

#[test]
fn stair_time_events_come_at_the_whole_seconds_and_its_termination_stops_the_run() {
    let dir = setup("me-stair");
    let table = simulate(&dir, "Stair.mo", "stair", &[]);
    // The counter starts at 1 and counts each whole second, exactly there.
    for (t, c) in table.series("counter") {
        let expected = 1.0 + t.floor();
        assert_eq!(c, expected, "counter {c} at t = {t} s");
    }
    let steps: Vec<f64> = table.events("counter").iter().map(|e| e.0).collect();
    assert_eq!(steps, (1..=8).map(f64::from).collect::<Vec<_>>());
    let m = dir.join("Stair.mo");
    let out = dir.join("stair10.csv");
    let o = spindle(&[
        "simulate",
        m.to_str().unwrap(),
        "--stop",
        "10",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("stair: the FMU asked to terminate the simulation at t = 9 s"),
        "{err}"
    );
}

#[test]
fn lag_instances_in_series_with_native_blocks_follow_the_closed_form() {
    let dir = setup("me-lags");
    let table = simulate(&dir, "LagChain.mo", "chain", &[]);
    let tau = 0.5;
    // lag1 of a unit step: 1 − e^(−t/T); lag2 of that: 1 − e^(−t/T)(1 + t/T); the native
    // integral of lag1's feedthrough output u − x1: T(1 − e^(−t/T)).
    let checks: [(&str, &dyn Fn(f64) -> f64); 3] = [
        ("x1", &|t| 1.0 - (-t / tau).exp()),
        ("x2", &|t| 1.0 - (-t / tau).exp() * (1.0 + t / tau)),
        ("a", &|t| tau * (1.0 - (-t / tau).exp())),
    ];
    for (name, exact) in checks {
        let err = table
            .series(name)
            .iter()
            .map(|(t, x)| (x - exact(*t)).abs())
            .fold(0.0, f64::max);
        println!("LagChain {name}: largest error {err:.2e}");
        assert!(err < 1e-6, "{name}: error {err}");
    }
    assert!(
        table.series("x2").last().unwrap().1 > 0.98,
        "the chain settles"
    );
}

#[test]
fn feedthrough_output_in_a_loop_is_torn_and_solved() {
    let dir = setup("me-loop");
    let o = spindle_ok(&["check", dir.join("LagLoop.mo").to_str().unwrap()]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("algebraic loops: 1"), "{text}");
    // u = 1 − (u − x): u = (1 + x)/2, so x' = (1 − x)/(2T) and x = 1 − e^(−t/(2T)).
    let table = simulate(&dir, "LagLoop.mo", "loop", &[]);
    let err = table
        .series("x")
        .iter()
        .map(|(t, x)| (x - (1.0 - (-t / 1.0).exp())).abs())
        .fold(0.0, f64::max);
    println!("LagLoop x: largest error {err:.2e}");
    assert!(err < 1e-6, "error {err}");
}

#[test]
fn check_lists_the_fmu_blocks_ports_and_states() {
    let dir = setup("me-check");
    let o = spindle_ok(&["check", dir.join("BouncingBall.mo").to_str().unwrap()]);
    let text = String::from_utf8_lossy(&o.stdout);
    for line in [
        "ball: Fmi.ModelExchange",
        "output h [m]  Position of the ball",
        "output v [m/s]  Velocity of the ball",
        "state h_state [m]  Position of the ball",
        "state v_state [m/s]  Velocity of the ball",
        "e = 0.7",
        "continuous states: 2",
    ] {
        assert!(text.contains(line), "no {line:?} in\n{text}");
    }
    // BouncingBall's units come through its variables' declared types (`Position`,
    // `Velocity`); `fmu info` shows them as the variables' units.
    let o = spindle_ok(&[
        "fmu",
        "info",
        dir.join("BouncingBall.fmu").to_str().unwrap(),
    ]);
    let text = String::from_utf8_lossy(&o.stdout);
    let unit_of = |name: &str| {
        let row = text
            .lines()
            .find(|l| l.split_whitespace().next() == Some(name))
            .unwrap_or_else(|| panic!("a row for {name} in\n{text}"));
        row.split_whitespace()
            .nth(6)
            .unwrap_or_default()
            .to_string()
    };
    assert_eq!(
        [unit_of("h"), unit_of("v"), unit_of("g")],
        ["m", "m/s", "m/s2"],
        "{text}"
    );
    // Units declared on the variables themselves are the ports' and states' too.
    let o = spindle_ok(&["check", dir.join("LagChain.mo").to_str().unwrap()]);
    let text = String::from_utf8_lossy(&o.stdout);
    for line in [
        "input u [m]  target position",
        "output e [m]  target minus lagged position",
        "state x [m]  lagged position",
    ] {
        assert!(text.contains(line), "no {line:?} in\n{text}");
    }
    let o = spindle_ok(&["doc", dir.join("lag_me.fmu").to_str().unwrap()]);
    let text = String::from_utf8_lossy(&o.stdout);
    for line in [
        "LagMe (Fmi.ModelExchange)",
        "T : Real [s, time] start 0.5",
        "e [m, length]",
        "x [m, length] nominal 1",
        "Fmi.ModelExchange name(fmu = \"lag_me.fmu\", <parameter> = …);",
    ] {
        assert!(text.contains(line), "no {line:?} in\n{text}");
    }
}

#[test]
fn unit_mismatch_on_a_model_exchange_port_is_a_located_error() {
    let dir = setup("me-units");
    let o = spindle(&["check", dir.join("LagUnitMismatch.mo").to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("units differ") && err.contains("LagUnitMismatch.mo:8:3"),
        "{err}"
    );
}

#[test]
fn unit_from_a_declared_type_is_checked_at_the_connect() {
    let dir = setup("me-declared-units");
    let o = spindle(&[
        "check",
        dir.join("BouncingBallUnitMismatch.mo").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("units differ") && err.contains("BouncingBallUnitMismatch.mo:7:3"),
        "{err}"
    );
}

#[test]
fn a_parameter_value_in_the_wrong_unit_is_a_located_error() {
    let dir = setup("me-parameter-unit");
    let o = spindle(&[
        "check",
        dir.join("BouncingBallParameterUnit.mo").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("`g` is in m/s2") && err.contains("BouncingBallParameterUnit.mo:4:"),
        "{err}"
    );
}

#[test]
fn an_unknown_declared_type_is_an_error_naming_the_variable_and_the_type() {
    let dir = setup("me-unknown-type");
    let mut entries = spindle_fmi::archive::read_all(&dir.join("BouncingBall.fmu")).unwrap();
    let md = entries
        .iter_mut()
        .find(|e| e.path == "modelDescription.xml")
        .unwrap();
    let text = String::from_utf8(md.data.clone()).unwrap();
    assert!(text.contains(r#"declaredType="Position""#));
    md.data = text
        .replace(r#"declaredType="Position""#, r#"declaredType="Height""#)
        .into_bytes();
    let fmu = dir.join("BadType.fmu");
    spindle_fmi::archive::pack(&fmu, &entries).unwrap();
    let message = r#"variable "h": declaredType "Height" is not a SimpleType of TypeDefinitions"#;
    let o = spindle(&["fmu", "info", fmu.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("BadType.fmu: modelDescription.xml: ") && err.contains(message),
        "{err}"
    );
    let model = dir.join("BadType.mo");
    let netlist = std::fs::read_to_string(dir.join("BouncingBall.mo")).unwrap();
    std::fs::write(&model, netlist.replace("BouncingBall.fmu", "BadType.fmu")).unwrap();
    let o = spindle(&["check", model.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("BadType.mo:4:") && err.contains(message),
        "{err}"
    );
}

#[test]
fn an_fmu_error_in_the_derivatives_stops_the_run_with_the_fmus_message() {
    let dir = setup("me-error");
    let m = dir.join("LagTooLarge.mo");
    let out = dir.join("big.csv");
    let o = spindle(&[
        "simulate",
        m.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(
        o.status.code(),
        Some(1),
        "a model error, not a crash: {err}"
    );
    for part in [
        "at t = 0.5 s",
        "fmi2GetDerivatives returned fmi2Error",
        "instance \"lag\"",
        "input u = 10 exceeds uMax = 5",
    ] {
        assert!(err.contains(part), "no {part:?} in {err}");
    }
    assert!(!out.exists(), "no result file after a failed run");
    // Refused at the very start (right after initialisation): the same report.
    let o = spindle(&[
        "simulate",
        m.to_str().unwrap(),
        "-p",
        "target.startTime=0",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("at the start t = 0 s: lag: fmi2GetDerivatives returned fmi2Error")
            && err.contains("input u = 10 exceeds uMax = 5"),
        "{err}"
    );
    // An analysis that does not initialise the FMU sees no made-up rates.
    let o = spindle(&["linearize", dir.join("LagChain.mo").to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("not finite"), "{err}");
}

#[test]
fn a_missing_fmu_is_a_located_error() {
    let dir = setup("me-missing");
    let text = std::fs::read_to_string(dir.join("Dahlquist.mo")).unwrap();
    std::fs::write(
        dir.join("Missing.mo"),
        text.replace("Dahlquist.fmu", "Nowhere.fmu"),
    )
    .unwrap();
    let o = spindle(&["check", dir.join("Missing.mo").to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("Missing.mo:3:") && err.contains("Nowhere.fmu"),
        "{err}"
    );
}

/// Whether an exported FMU declares Model Exchange (`spindle export` writing it is the
/// premise of the round trip below).
fn declares_model_exchange(fmu: &Path) -> bool {
    spindle_fmi::import::read_description(fmu)
        .unwrap_or_else(|e| panic!("{e}"))
        .model_exchange
        .is_some()
}

#[test]
fn exported_mass_spring_damper_imported_as_model_exchange_matches_the_native_run() {
    let dir = setup("me-round-trip");
    let fmu = export(
        &dir,
        "MassSpringDamper",
        &[&model("models/mass_spring_damper.mo")],
    );
    assert!(
        declares_model_exchange(&fmu),
        "the exported FMU has no ModelExchange element"
    );
    std::fs::write(
        dir.join("MsdRoundTrip.mo"),
        "model MsdRoundTrip \"the exported mass-spring-damper as a Model Exchange block\"\n\
         Fmi.ModelExchange plant(fmu = \"MassSpringDamper.fmu\") \"the plant\";\n\
         output Real x \"position (m)\";\n\
         equation\n\
         connect(plant.x, x);\n\
         annotation(experiment(StopTime = 10, Interval = 0.01, Tolerance = 1e-8));\n\
         end MsdRoundTrip;\n",
    )
    .unwrap();
    let imported = simulate(&dir, "MsdRoundTrip.mo", "imported", &[]);
    let native_csv = dir.join("native.csv");
    spindle_ok(&[
        "simulate",
        &model("models/mass_spring_damper.mo"),
        "--out",
        native_csv.to_str().unwrap(),
    ]);
    let native = Table::read(&native_csv);
    // The static deflection F/k = 0.5 m is the scale of the response.
    let d = max_relative(&imported.series("x"), &native.series("x"), 0.5);
    println!("mass-spring-damper round trip: {d:.2e} of the deflection");
    assert!(d < 1e-6, "imported vs native: {d}");
}

#[test]
fn an_array_of_dahlquist_blocks_gives_each_element_its_own_decay_rate() {
    let dir = setup("me-dahlquist-array");
    // Element 2 overridden from the command line, the others as split from {1, 2, 3}.
    for (rates, extra) in [
        ([1.0f64, 2.0, 3.0], &[][..]),
        ([1.0, 0.5, 3.0], &["-p", "fmu[2].k=0.5"][..]),
    ] {
        let table = simulate(
            &dir,
            "DahlquistArray.mo",
            &format!("array-{}", rates[1]),
            extra,
        );
        for (i, k) in rates.iter().enumerate() {
            let x = table.series(&format!("x[{}]", i + 1));
            assert_eq!(x.last().unwrap().0, 2.0, "ran to the stop time");
            let exact: Vec<(f64, f64)> = x.iter().map(|(t, _)| (*t, (-k * t).exp())).collect();
            // e^(-3t) falls to 2.5e-3 of its start: below 1 % of it the solver's error
            // is held to an absolute level rather than a relative one.
            let err = max_relative(&x, &exact, 1e-2);
            println!(
                "fmu[{}] with k = {k}: largest relative error {err:.2e}",
                i + 1
            );
            assert!(err < 1e-6, "fmu[{}], k = {k}: relative error {err}", i + 1);
        }
    }
}

#[test]
fn an_array_modifier_of_the_wrong_size_is_a_located_error() {
    let dir = setup("me-dahlquist-array-size");
    let text = std::fs::read_to_string(dir.join("DahlquistArray.mo")).unwrap();
    let m = dir.join("TwoRates.mo");
    std::fs::write(
        &m,
        text.replace("k = {1, 2, 3}", "k = {1, 2}")
            .replace("DahlquistArray", "TwoRates"),
    )
    .unwrap();
    let o = spindle(&["check", m.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "accepted");
    assert!(
        err.contains("`k` has 2 values for the 3 elements of `fmu`")
            && err.contains("TwoRates.mo:4:"),
        "{err}"
    );
    // `each` gives every element the same value.
    let each = dir.join("SameRate.mo");
    std::fs::write(
        &each,
        text.replace("k = {1, 2, 3}", "each k = 2")
            .replace("DahlquistArray", "SameRate"),
    )
    .unwrap();
    let table = simulate(&dir, "SameRate.mo", "same", &[]);
    for i in 1..=3 {
        let x = table.series(&format!("x[{i}]"));
        let exact: Vec<(f64, f64)> = x.iter().map(|(t, _)| (*t, (-2.0 * t).exp())).collect();
        assert!(max_relative(&x, &exact, 0.0) < 1e-6, "x[{i}]");
    }
}
