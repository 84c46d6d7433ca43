//! FMI 3.0 FMUs through the command line: `spindle fmu info`, `spindle simulate X.fmu`
//! in both interfaces and `spindle xcheck` against the results the Reference FMUs
//! project ships, on its FMUs built for FMI 3.0 (`tests/data/fmus/reference-fmus-3`).

mod fmu_common;
mod venv_common;

use std::path::{Path, PathBuf};

use fmu_common::*;

fn reference3(model: &str) -> PathBuf {
    Path::new(WORKSPACE)
        .join("tests/data/fmus/reference-fmus-3")
        .join(format!("{model}.fmu"))
}

fn text(o: &std::process::Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

#[test]
fn fmu_info_reads_a_3_0_description_with_its_arrays_flattened() {
    let ball = reference3("BouncingBall");
    let o = spindle_ok(&["fmu", "info", ball.to_str().unwrap()]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("3.0"), "{out}");
    assert!(out.contains("x86_64-linux"), "{out}");
    assert!(out.contains("modelIdentifier BouncingBall"), "{out}");
    let o = spindle_ok(&["fmu", "info", reference3("StateSpace").to_str().unwrap()]);
    let out = String::from_utf8_lossy(&o.stdout);
    for name in ["A[3,3]", "u[1]", "y[3]", "der(x)[2]"] {
        assert!(out.contains(name), "{name} missing in\n{out}");
    }
    // The FMI 3.0 section: each variable once, with its own type, value reference and
    // dimensions.
    let section = out
        .split("FMI 3.0 variables")
        .nth(1)
        .expect("an FMI 3.0 section");
    let a = section
        .lines()
        .find(|l| l.trim_start().starts_with("A "))
        .unwrap_or_else(|| panic!("no row for A in\n{out}"));
    let cells: Vec<&str> = a.split_whitespace().collect();
    assert_eq!(cells, ["A", "Float64", "4", "[3,", "3]"], "{a}");
    let o = spindle_ok(&["fmu", "info", reference3("Feedthrough").to_str().unwrap()]);
    let out = String::from_utf8_lossy(&o.stdout);
    let section = out
        .split("FMI 3.0 variables")
        .nth(1)
        .expect("an FMI 3.0 section");
    let row = |name: &str| -> Vec<String> {
        section
            .lines()
            .find(|l| l.split_whitespace().next() == Some(name))
            .unwrap_or_else(|| panic!("no row for {name} in\n{out}"))
            .split_whitespace()
            .map(String::from)
            .collect()
    };
    assert_eq!(row("UInt16_input")[1..3], ["UInt16", "17"]);
    assert_eq!(row("Binary_input")[1..], ["Binary", "not", "exchanged"]);
}

#[test]
fn scheduled_execution_is_refused_by_simulate_with_a_clear_message() {
    let clocks = reference3("Clocks");
    let o = spindle(&["simulate", clocks.to_str().unwrap()]);
    assert!(!o.status.success());
    let t = text(&o);
    assert!(t.contains("Clocks.fmu"), "{t}");
    assert!(t.contains("only Scheduled Execution"), "{t}");
}

/// Lays out `<dir>/<Model>/` for `spindle xcheck` with the FMU, its default experiment
/// and the result its project ships as the reference.
fn lay_out_shipped(dir: &Path, model: &str, stop: f64, step: f64) {
    let folder = dir.join(model);
    std::fs::create_dir_all(&folder).unwrap();
    let fmu = folder.join(format!("{model}.fmu"));
    std::fs::copy(reference3(model), &fmu).unwrap();
    std::fs::write(
        folder.join(format!("{model}_ref.opt")),
        format!("StartTime, 0\nStopTime, {stop}\nStepSize, {step}\nRelTol, 1e-6\n"),
    )
    .unwrap();
    let shipped = spindle_fmi::archive::read_entry(
        &fmu,
        &format!("extra/org.fmi-standard.fmi-ls-ref/{model}_out.csv"),
    )
    .unwrap();
    std::fs::write(folder.join(format!("{model}_ref.csv")), shipped).unwrap();
}

#[test]
fn the_3_0_reference_fmus_pass_against_the_results_their_project_ships() {
    // Stair ends the simulation itself at 9 s; StateSpace's shipped result has no
    // outputs other than its arrays' elements, so it is checked against the closed
    // form below instead.
    let dir = scratch("import3-xcheck");
    let models = [
        ("BouncingBall", 3.0, 0.01),
        ("Dahlquist", 10.0, 0.1),
        ("Stair", 9.0, 0.2),
        ("VanDerPol", 20.0, 0.01),
    ];
    for (name, stop, step) in models {
        lay_out_shipped(&dir, name, stop, step);
    }
    for interface in ["cs", "me"] {
        let o = spindle(&["xcheck", dir.to_str().unwrap(), "--interface", interface]);
        let stdout = String::from_utf8_lossy(&o.stdout);
        assert!(o.status.success(), "{}", text(&o));
        for (name, _, _) in models {
            let row = stdout
                .lines()
                .find(|l| l.starts_with(&format!("{name}/")))
                .unwrap_or_else(|| panic!("no row for {name} in\n{stdout}"));
            let cells: Vec<&str> = row.split_whitespace().collect();
            assert_eq!((cells[1], cells[2]), (interface, "passed"), "{stdout}");
        }
    }
}

#[test]
fn state_space_arrays_run_in_model_exchange_to_the_exponential() {
    // A = B = C = D = I, x0 = 0: x' = x + u, y = x + u, so y_i(t) = u_i e^t. The inputs
    // are the array's elements, given as scalar columns u[1], u[2], u[3].
    let dir = scratch("import3-state-space");
    let input = dir.join("u.csv");
    std::fs::write(&input, "time,u[1],u[2],u[3]\n0,0.5,-2,3\n1,0.5,-2,3\n").unwrap();
    let out = dir.join("me.csv");
    spindle_ok(&[
        "simulate",
        reference3("StateSpace").to_str().unwrap(),
        "--interface",
        "me",
        "--stop",
        "1",
        "--step",
        "0.05",
        "--rtol",
        "1e-8",
        "--input",
        input.to_str().unwrap(),
        "--vars",
        "y*",
        "--out",
        out.to_str().unwrap(),
    ]);
    let (header, rows) = read_csv(&out);
    assert_eq!(header, ["time", "y[1]", "y[2]", "y[3]"]);
    assert_eq!(rows.len(), 21);
    let mut worst: f64 = 0.0;
    for r in &rows {
        for (j, u) in [0.5, -2.0, 3.0].iter().enumerate() {
            let want = u * r[0].exp();
            worst = worst.max((r[j + 1] - want).abs() / want.abs());
        }
    }
    eprintln!("StateSpace (me): largest relative error {worst:.2e} against u e^t");
    // BDF at rtol 1e-8: the global error is a small multiple of the local tolerance.
    assert!(worst < 1e-6, "{worst:e}");
}

#[test]
fn feedthrough_records_every_numeric_type_in_both_interfaces() {
    let dir = scratch("import3-feedthrough");
    let input = dir.join("in.csv");
    std::fs::write(
        &input,
        "time,Float32_continuous_input,Int8_input,UInt16_input,Int64_input,Boolean_input\n\
         0,0.25,-3,60000,-7,0\n0.5,0.25,-3,60000,-7,0\n0.5,1.5,100,1,123456,1\n1,1.5,100,1,123456,1\n",
    )
    .unwrap();
    for interface in ["cs", "me"] {
        let out = dir.join(format!("{interface}.csv"));
        spindle_ok(&[
            "simulate",
            reference3("Feedthrough").to_str().unwrap(),
            "--interface",
            interface,
            "--stop",
            "1",
            "--step",
            "0.25",
            "--input",
            input.to_str().unwrap(),
            "--vars",
            "Float32_continuous_output,Int8_output,UInt16_output,Int64_output,Boolean_output",
            "--out",
            out.to_str().unwrap(),
        ]);
        let (header, rows) = read_csv(&out);
        assert_eq!(header.len(), 6, "{header:?}");
        let last = rows.last().unwrap();
        assert_eq!(
            &last[..],
            &[1.0, 1.5, 100.0, 1.0, 123456.0, 1.0],
            "{interface}"
        );
        let first = &rows[0];
        assert_eq!(
            &first[..],
            &[0.0, 0.25, -3.0, 60000.0, -7.0, 0.0],
            "{interface}"
        );
    }
}

/// The last row of a result file.
fn last_row(csv: &Path) -> (Vec<String>, Vec<f64>) {
    let (header, rows) = read_csv(csv);
    (header, rows.last().cloned().unwrap_or_default())
}

/// FMI 3.0 FMUs as blocks of a netlist: `Fmi.CoSimulation` and `Fmi.ModelExchange`
/// with the 3.0 van der Pol oscillator (parameter `mu` set by modifier) give what
/// `spindle simulate X.fmu` gives for the FMU on its own, bit for bit, and the Model
/// Exchange block agrees with the FMI 2.0 build of the same model and with the
/// oscillator integrated independently (RK4, h = 1e-4: x0(5) = −0.83707745).
#[test]
fn fmi3_fmus_run_as_co_simulation_and_model_exchange_blocks() {
    let dir = scratch("fmi3-blocks");
    std::fs::copy(reference3("VanDerPol"), dir.join("VanDerPol.fmu")).unwrap();
    std::fs::copy(
        Path::new(WORKSPACE).join("tests/data/fmus/reference-fmus/VanDerPol.fmu"),
        dir.join("VanDerPol2.fmu"),
    )
    .unwrap();
    let block = |name: &str, kind: &str, fmu: &str, extra: &str| {
        let m = dir.join(format!("{name}.mo"));
        std::fs::write(
            &m,
            format!(
                "model {name} \"van der Pol as an FMU block\"\n  {kind} vdp(fmu = \"{fmu}\"{extra}, mu = 1) \"the oscillator\";\n  output Real x0(unit = \"1\") \"first state\";\nequation\n  connect(vdp.x0, x0);\n  annotation(experiment(StopTime = 5, Interval = 0.01, Tolerance = 1e-8));\nend {name};\n"
            ),
        )
        .unwrap();
        let out = dir.join(format!("{name}.csv"));
        spindle_ok(&[
            "simulate",
            m.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        let (h, row) = last_row(&out);
        row[h.iter().position(|c| c == "x0").unwrap()]
    };
    let alone = |args: &[&str]| {
        let out = dir.join("alone.csv");
        let fmu = dir.join("VanDerPol.fmu");
        let mut a = vec![
            "simulate",
            fmu.to_str().unwrap(),
            "--stop",
            "5",
            "--out",
            out.to_str().unwrap(),
        ];
        a.extend(args);
        spindle_ok(&a);
        let (h, row) = last_row(&out);
        row[h.iter().position(|c| c == "x0").unwrap()]
    };
    let cs = block(
        "Cs3",
        "Fmi.CoSimulation",
        "VanDerPol.fmu",
        ", communicationStep = 0.01",
    );
    assert_eq!(cs.to_bits(), alone(&["--step", "0.01"]).to_bits());
    let me = block("Me3", "Fmi.ModelExchange", "VanDerPol.fmu", "");
    assert_eq!(
        me.to_bits(),
        alone(&["--interface", "me", "--rtol", "1e-8"]).to_bits()
    );
    let me2 = block("Me2", "Fmi.ModelExchange", "VanDerPol2.fmu", "");
    assert!((me - me2).abs() < 1e-9, "3.0 {me} against 2.0 {me2}");
    assert!((me - -0.837_077_450_3).abs() < 1e-6, "x0(5) = {me}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The netlists of `tests/models/fmu_block3` with the StateSpace FMU beside them.
fn fmu_block3_netlists(test: &str) -> PathBuf {
    let dir = scratch(test);
    let models = Path::new(WORKSPACE).join("tests/models/fmu_block3");
    for e in std::fs::read_dir(models).unwrap() {
        let p = e.unwrap().path();
        std::fs::copy(&p, dir.join(p.file_name().unwrap())).unwrap();
    }
    std::fs::copy(reference3("StateSpace"), dir.join("StateSpace.fmu")).unwrap();
    dir
}

/// The columns `y[1]`…`y[3]` of a result, row by row, with the time.
fn outputs_y(csv: &Path) -> Vec<[f64; 4]> {
    let (header, rows) = read_csv(csv);
    let col = |c: &str| {
        header
            .iter()
            .position(|h| h == c)
            .unwrap_or_else(|| panic!("no {c} in {header:?}"))
    };
    let cols = [col("time"), col("y[1]"), col("y[2]"), col("y[3]")];
    rows.iter().map(|r| cols.map(|c| r[c])).collect()
}

#[test]
fn state_space_arrays_are_vector_ports_of_fmu_blocks() {
    let dir = fmu_block3_netlists("import3-state-space-blocks");
    // `check` lists the FMU's array variables as one port each, with its size.
    let o = spindle_ok(&["check", dir.join("StateSpaceCs.mo").to_str().unwrap()]);
    let listing = text(&o);
    assert!(listing.contains("input u[3]"), "{listing}");
    assert!(listing.contains("output y[3]"), "{listing}");
    assert!(!listing.contains("u[1]"), "element ports in\n{listing}");
    // and so does `doc` of the FMU, as the block it makes
    let o = spindle_ok(&["doc", dir.join("StateSpace.fmu").to_str().unwrap()]);
    let page = text(&o);
    assert!(page.contains("inputs (1):\n  u[3] "), "{page}");
    assert!(page.contains("outputs (1):\n  y[3] "), "{page}");

    let input = dir.join("u.csv");
    std::fs::write(&input, "time,u[1],u[2],u[3]\n0,0.5,-2,3\n1,0.5,-2,3\n").unwrap();
    let fmu = reference3("StateSpace");
    let fmu = fmu.to_str().unwrap();
    for (netlist, interface, extra) in [
        ("StateSpaceCs.mo", "cs", &[][..]),
        ("StateSpaceMe.mo", "me", &["--rtol", "1e-8"][..]),
    ] {
        let block = dir.join(format!("block-{interface}.csv"));
        spindle_ok(&[
            "simulate",
            dir.join(netlist).to_str().unwrap(),
            "--out",
            block.to_str().unwrap(),
        ]);
        let alone = dir.join(format!("alone-{interface}.csv"));
        let mut args = vec![
            "simulate",
            fmu,
            "--interface",
            interface,
            "--stop",
            "1",
            "--step",
            "0.05",
            "--input",
            input.to_str().unwrap(),
            "--out",
            alone.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        spindle_ok(&args);
        let (b, a) = (outputs_y(&block), outputs_y(&alone));
        assert_eq!(b.len(), 21, "{netlist}");
        // The same FMU calls (CS) or the same states integrated with the same settings
        // (ME): the vector connections change nothing, bit for bit.
        assert_eq!(b, a, "{netlist}: the block and simulate X.fmu differ");
        // y = u·e^t (A = B = C = D = I, x0 = 0), to the FMU's and the integrator's error.
        let last = b.last().unwrap();
        let want = [0.5, -2.0, 3.0].map(|u| u * last[0].exp());
        for (y, w) in last[1..].iter().zip(want) {
            assert!(
                (y - w).abs() < 1e-3 * w.abs(),
                "{netlist}: y = {y}, u·e^t = {w}"
            );
        }
    }

    // A vector of two into the three-element input: the sizes, at the connection.
    let bad = dir.join("StateSpaceSizes.mo");
    let o = spindle(&["check", bad.to_str().unwrap()]);
    assert!(!o.status.success());
    let err = text(&o);
    assert!(
        err.contains("`mux.y` (2 elements) to `ss.u` (3 elements)"),
        "{err}"
    );
    assert!(err.contains("StateSpaceSizes.mo:11:3"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Spindle's own FMI 3.0 export of a block with vector ports, imported: the rotor of
/// `tests/models/rigid_rotor4_driven.mo` exported with its parameters and run as an
/// `Fmi.ModelExchange` block in the same netlist (`fmu_block3/Rotor4Imported.mo`),
/// its array input and outputs connected as vectors, matches the native rotor.
#[test]
fn an_exported_array_port_block_imported_as_fmi3_matches_the_native_block() {
    let dir = fmu_block3_netlists("import3-rotor4");
    let fmu = dir.join("Rotor4.fmu");
    spindle_ok(&[
        "export",
        "--fmi",
        "3",
        "--block",
        "Rotors.RigidRotor4",
        "-p",
        "e=2e-5",
        "-p",
        "y0=1e-4",
        "-p",
        "thetaY0=1e-3",
        "-o",
        fmu.to_str().unwrap(),
    ]);
    let imported = dir.join("imported.csv");
    spindle_ok(&[
        "simulate",
        dir.join("Rotor4Imported.mo").to_str().unwrap(),
        "--out",
        imported.to_str().unwrap(),
    ]);
    let native = dir.join("native.csv");
    spindle_ok(&[
        "simulate",
        &model("tests/models/rigid_rotor4_driven.mo"),
        "--out",
        native.to_str().unwrap(),
    ]);
    let (ih, irows) = read_csv(&imported);
    let (nh, nrows) = read_csv(&native);
    assert_eq!(irows.len(), nrows.len(), "same output grid");
    let col = |h: &[String], c: &str| {
        h.iter()
            .position(|x| x == c)
            .unwrap_or_else(|| panic!("no column {c} in {h:?}"))
    };
    let mut columns: Vec<String> = Vec::new();
    for (port, n) in [
        ("bearingPosition", 4),
        ("sensorVelocity", 4),
        ("cgAngle", 2),
    ] {
        columns.extend((1..=n).map(|i| format!("{port}[{i}]")));
    }
    columns.push("phi".into());
    let mut worst: f64 = 0.0;
    for c in &columns {
        let (i, n) = (col(&ih, c), col(&nh, c));
        let (lo, hi) = nrows.iter().fold((f64::MAX, f64::MIN), |(lo, hi), r| {
            (lo.min(r[n]), hi.max(r[n]))
        });
        assert!(hi > lo, "{c} is constant: a useless comparison");
        for (a, b) in irows.iter().zip(&nrows) {
            assert_eq!(a[0], b[0], "same times");
            worst = worst.max((a[i] - b[n]).abs() / (hi - lo));
        }
    }
    eprintln!(
        "Rotors.RigidRotor4 as an imported FMI 3.0 ME block vs native: {worst:e} of the range"
    );
    // The same equations on the same integrator at rtol 1e-6; the FMU's Jacobian is
    // taken by finite differences, the native block's is exact.
    assert!(worst < 1e-6, "imported vs native: {worst:e} of the range");
    let _ = std::fs::remove_dir_all(&dir);
}
