//! The flexible rotor through the netlist and the analyses: Friswell et al. (2010)
//! example 5.9.1 against the textbook's natural frequencies, its critical speeds, and
//! the finite elements against the transfer-matrix method on the same rotor.

use std::path::{Path, PathBuf};

use spindle::analysis::driver::Sweep;
use spindle::analysis::modal::Whirl;
use spindle::analysis::tmm::{Boundary, PointStation, TmmRotor, WhirlDirection};
use spindle_components::rotors::timoshenko::Section;

const RPM: f64 = std::f64::consts::PI / 30.0;

fn model(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("models")
        .join(name)
}

fn sweep(values: Vec<f64>) -> Sweep {
    Sweep {
        model: spindle::model::LazyModel::new(&model("friswell_5_9_1.mo")),
        overrides: Vec::new(),
        param: "rpm".into(),
        values,
        threads: 0,
    }
}

/// Positive damped natural frequencies (rad/s) and whirl directions, ascending.
fn frequencies(rpm: f64) -> Vec<(f64, Whirl)> {
    let s = sweep(vec![rpm]);
    let unit = s.check().unwrap();
    let p = s.modal_at(rpm, &unit, None).unwrap();
    let mut f: Vec<(f64, Whirl)> = p
        .modal
        .modes
        .iter()
        .filter(|m| m.in_loop() && m.is_oscillatory() && m.omega_d > 0.0)
        .map(|m| (m.omega_d, m.whirl))
        .collect();
    f.sort_by(|a, b| a.0.total_cmp(&b.0));
    f
}

#[test]
fn friswell_example_5_9_1_natural_frequencies() {
    // Textbook (Timoshenko elements, lateral modes; the torsional mode of its six-DOF
    // listing near 650 rad/s has no counterpart in a lateral model).
    let at_rest = [86.66, 86.66, 274.31, 274.31, 716.78, 716.78];
    let f = frequencies(0.0);
    for (k, want) in at_rest.iter().enumerate() {
        assert!(
            (f[k].0 - want).abs() < 0.01 * want,
            "0 rpm, mode {k}: {} vs {want}",
            f[k].0
        );
    }
    let spinning = [
        (85.39, Whirl::Backward),
        (87.80, Whirl::Forward),
        (251.78, Whirl::Backward),
        (294.71, Whirl::Forward),
        (600.18, Whirl::Backward),
    ];
    let f = frequencies(4000.0);
    for (k, (want, whirl)) in spinning.iter().enumerate() {
        assert!(
            (f[k].0 - want).abs() < 0.01 * want,
            "4000 rpm, mode {k}: {} vs {want}",
            f[k].0
        );
        assert_eq!(f[k].1, *whirl, "4000 rpm, mode {k}");
    }
}

#[test]
fn friswell_example_critical_speeds_are_on_the_synchronous_line() {
    let s = sweep((0..=45).map(|k| 100.0 * k as f64).collect());
    let c = s.campbell(None).unwrap();
    let forward: Vec<f64> = c
        .critical
        .iter()
        .filter(|x| x.whirl == Whirl::Forward)
        .map(|x| x.rpm)
        .collect();
    let backward: Vec<f64> = c
        .critical
        .iter()
        .filter(|x| x.whirl == Whirl::Backward)
        .map(|x| x.rpm)
        .collect();
    assert!(
        forward.len() >= 2 && backward.len() >= 2,
        "{:?}",
        c.critical
    );
    // Each critical speed is where a mode's frequency equals the spin: check against
    // the eigenvalues computed at that speed, and the ordering backward < forward.
    for rpm in forward[..2].iter().chain(&backward[..2]) {
        let f = frequencies(*rpm);
        let omega = rpm * RPM;
        let nearest = f
            .iter()
            .map(|m| (m.0 - omega).abs())
            .fold(f64::INFINITY, f64::min);
        assert!(
            nearest < 2e-3 * omega,
            "{rpm} rpm: nearest mode {nearest} rad/s off"
        );
    }
    assert!(backward[0] < forward[0] && backward[1] < forward[1]);
    // The first pair lies just below the first natural frequency at rest (86.66 rad/s =
    // 827.5 rpm): the gyroscopic split of that mode is small.
    assert!((forward[0] - 827.5).abs() < 10.0 && (backward[0] - 827.5).abs() < 10.0);
}

#[test]
fn finite_elements_and_transfer_matrices_agree_on_the_example() {
    let shaft = Section {
        outer_diameter: 0.05,
        inner_diameter: 0.0,
        e: 211e9,
        nu: 211.0 / (2.0 * 81.2) - 1.0,
        rho: 7810.0,
        added_mass_per_length: 0.0,
    };
    let disk = |x: f64, od: f64| {
        let (id, w) = (0.05f64, 0.07);
        let m = 7810.0 * std::f64::consts::PI / 4.0 * (od * od - id * id) * w;
        PointStation {
            x,
            mass: m,
            ip: m / 8.0 * (od * od + id * id),
            it: m / 12.0 * (0.75 * (od * od + id * id) + w * w),
            stiffness: 0.0,
        }
    };
    let bearing = |x: f64| PointStation {
        x,
        stiffness: 1e6,
        ..PointStation::default()
    };
    let rotor = TmmRotor {
        segments: vec![(1.5, shaft)],
        points: vec![bearing(0.0), disk(0.5, 0.28), disk(1.0, 0.35), bearing(1.5)],
    };
    for (rpm, dir, skip) in [
        (0.0, WhirlDirection::Forward, 0),
        (4000.0, WhirlDirection::Backward, 0),
        (4000.0, WhirlDirection::Forward, 1),
    ] {
        let tmm = rotor
            .natural_frequencies(Boundary::FreeFree, rpm * RPM, dir, 1.0, 800.0, 800)
            .unwrap();
        let fe = frequencies(rpm);
        let fe: Vec<f64> = if rpm == 0.0 {
            fe.iter().step_by(2).map(|m| m.0).collect()
        } else {
            let want = if skip == 0 {
                Whirl::Backward
            } else {
                Whirl::Forward
            };
            fe.iter().filter(|m| m.1 == want).map(|m| m.0).collect()
        };
        for k in 0..2 {
            let (a, b) = (fe[k], tmm[k].omega);
            assert!(
                (a - b).abs() < 0.01 * b,
                "{rpm} rpm {dir:?} mode {k}: FE {a} vs TMM {b}"
            );
        }
    }
}

#[test]
fn unbalance_response_tends_to_the_static_reactions_at_low_speed() {
    // Unbalance m·e at disk 1 (X = 0.5 m) on the 1.5 m shaft: far below the first
    // natural frequency the rotating force m·e·Ω² is carried statically, so each bearing
    // moves by its reaction over its stiffness (the shaft is statically determinate on
    // its two bearings); inertia adds (Ω/ω₁)² ≈ 0.1 % at 30 rpm.
    let me = 1e-4;
    let mut s = sweep(vec![30.0]);
    s.overrides.push(spindle::model::Override {
        name: "unbalanceDisk1".into(),
        expr: format!("{me}"),
    });
    let r = s.response(None).unwrap().remove(0);
    let force = me * (30.0 * RPM).powi(2);
    let k = 1e6;
    let ya = r.phasor("bearingPosition[1]").unwrap();
    let yb = r.phasor("bearingPosition[2]").unwrap();
    let za = r.phasor("bearingPosition[3]").unwrap();
    let (want_a, want_b) = (force * 0.5 / 1.5 / k, force * 1.0 / 1.5 / k);
    assert!(
        (ya.norm() - want_a).abs() < 5e-3 * want_a,
        "{} vs {want_a}",
        ya.norm()
    );
    assert!(
        (yb.norm() - want_b).abs() < 5e-3 * want_b,
        "{} vs {want_b}",
        yb.norm()
    );
    // In phase with the force (phase 0 along Y at φ = 0), Z a quarter turn behind.
    assert!(ya.im.abs() < 1e-3 * ya.norm() && ya.re > 0.0);
    assert!((za - faer::c64::new(0.0, -1.0) * ya).norm() < 1e-3 * ya.norm());
}

/// `spindle tmm` in the workspace: stdout, stderr and the exit code.
fn tmm(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_spindle"))
        .arg("tmm")
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap()
}

/// The table of `spindle tmm`: per row its label (`1`, `2`, …, `nutation`) and the
/// backward TMM, backward FE, forward TMM and forward FE frequencies in Hz (NaN for `-`).
fn tmm_table(stdout: &str) -> Vec<(String, [f64; 4])> {
    stdout
        .lines()
        .skip_while(|l| !l.trim_start().starts_with("mode "))
        .skip(1)
        .take_while(|l| l.split_whitespace().count() == 5)
        .map(|l| {
            let cells: Vec<&str> = l.split_whitespace().collect();
            let hz = |k: usize| cells[k].parse().unwrap_or(f64::NAN);
            (cells[0].to_string(), [hz(1), hz(2), hz(3), hz(4)])
        })
        .collect()
}

/// A shapes file of `spindle tmm`: its header and its rows.
fn shapes(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

#[test]
fn tmm_command_lists_free_free_modes_by_both_methods() {
    let o = tmm(&["models/friswell_5_9_1.mo"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout).to_string();
    let rows = tmm_table(&text);
    assert_eq!(rows.len(), 4, "{text}");
    // At rest: backward and forward whirl coincide. The transfer-matrix and the
    // six-element FE free-free frequencies agree within 0.5 % on the first mode, 1 % on
    // the second (the elements' discretisation error grows with the mode number).
    for (label, [bt, bf, ft, ff]) in &rows {
        assert_eq!(bt, ft, "mode {label}: {text}");
        assert_eq!(bf, ff, "mode {label}: {text}");
    }
    for (k, tol) in [(0, 5e-3), (1, 1e-2)] {
        let [bt, bf, ..] = rows[k].1;
        assert!((bt - bf).abs() < tol * bt, "mode {}: {text}", k + 1);
    }
    // A model without a flexible rotor is a model error (exit 1).
    let o = tmm(&["models/amb_rig.mo"]);
    assert_eq!(o.status.code(), Some(1));
}

/// The forward nutation frequency (Hz) of the Friswell rotor, free–free, at `rpm`, from
/// the finite-element whirl eigenproblem, with the model's parameters overridden.
fn forward_nutation_hz(overrides: &[(&str, f64)], rpm: f64) -> f64 {
    use spindle::analysis::tmm::WhirlDirection;
    let ov: Vec<spindle::model::Override> = overrides
        .iter()
        .map(|(name, x)| spindle::model::Override {
            name: name.to_string(),
            expr: format!("{x:e}"),
        })
        .collect();
    let m = spindle::model::load_file(&model("friswell_5_9_1.mo"), &ov).unwrap();
    let params = m.system.block("rotor").unwrap().params().clone();
    let (_, plane) = spindle::analysis::tmm::from_flexible_rotor(&params).unwrap();
    let (it, ip) = plane.inertias();
    let spin = rpm / 60.0 * 2.0 * std::f64::consts::PI;
    let rigid = spin * ip / it;
    let modes = spindle::analysis::whirl::finite_element_whirl_modes(
        &plane,
        spin,
        WhirlDirection::Forward,
        0.5 * rigid,
        1.5 * rigid,
    )
    .unwrap();
    assert_eq!(modes.len(), 1, "one forward mode near Ω·Ip/It");
    modes[0].omega / (2.0 * std::f64::consts::PI)
}

/// A flexible free rotor nutates below the rigid body's Ω·Ip/It, by a deficit that is
/// the shaft's compliance to first order: stiffening the shaft tenfold (E and G both)
/// divides the deficit by ten (to the next order's few per cent), so it is the bending
/// coupling and nothing else. The deficit at the book's steel shaft is then the measured
/// 1.5 %, whatever its size.
#[test]
fn nutation_falls_below_the_rigid_body_by_the_shaft_compliance() {
    let rpm = 4000.0;
    let m = spindle::model::load_file(&model("friswell_5_9_1.mo"), &[]).unwrap();
    let params = m.system.block("rotor").unwrap().params().clone();
    let (_, plane) = spindle::analysis::tmm::from_flexible_rotor(&params).unwrap();
    let (it, ip) = plane.inertias();
    let rigid = rpm / 60.0 * ip / it;
    let deficit = |scale: f64| {
        let f = forward_nutation_hz(&[("youngs", scale * 211e9), ("shear", scale * 81.2e9)], rpm);
        1.0 - f / rigid
    };
    let (steel, stiffer, stiffest) = (deficit(1.0), deficit(10.0), deficit(100.0));
    println!("nutation deficit: {steel:.4e} (steel), {stiffer:.4e} (×10), {stiffest:.4e} (×100)");
    assert!(steel > 0.0 && stiffer > 0.0 && stiffest > 0.0);
    let ratio = steel / stiffer;
    assert!(
        (9.0..11.0).contains(&ratio),
        "deficit ratio {ratio} for a tenfold stiffer shaft"
    );
    let ratio = stiffer / stiffest;
    assert!(
        (9.8..10.2).contains(&ratio),
        "deficit ratio {ratio} at ×10 → ×100"
    );
}

/// At speed both methods run at that speed, each row holds one mode's backward and
/// forward whirl (split about its frequency at rest, backward below, forward above), the
/// free rotor's nutation is a row of its own at Ω·Ip/It (a free rigid body's closed
/// form), and the shape files hold every finite-element node once, both methods at the
/// same stations with the same shapes.
#[test]
fn tmm_at_speed_pairs_rows_by_mode_and_writes_shapes_at_every_station() {
    let dir = std::env::temp_dir().join(format!("spindle-tmm-speed-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (tmm_csv, fe_csv) = (dir.join("tmm.csv"), dir.join("fe.csv"));
    let rpm = 4000.0;
    let at_rest = tmm(&["models/friswell_5_9_1.mo", "--modes", "2"]);
    let at_rest = tmm_table(&String::from_utf8_lossy(&at_rest.stdout));
    let o = tmm(&[
        "models/friswell_5_9_1.mo",
        "--rpm",
        "4000",
        "--modes",
        "2",
        "--out",
        tmm_csv.to_str().unwrap(),
        "--fe-out",
        fe_csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout).to_string();
    let rows = tmm_table(&text);
    let labels: Vec<&str> = rows.iter().map(|r| r.0.as_str()).collect();
    assert_eq!(labels, ["nutation", "1", "2"], "{text}");

    let m = spindle::model::load_file(&model("friswell_5_9_1.mo"), &[]).unwrap();
    let params = m.system.block("rotor").unwrap().params().clone();
    let (_, plane) = spindle::analysis::tmm::from_flexible_rotor(&params).unwrap();
    let (it, ip) = plane.inertias();
    let nutation_hz = rpm / 60.0 * ip / it;
    let [bt, bf, ft, ff] = rows[0].1;
    assert!(bt.is_nan() && bf.is_nan(), "{text}");
    // Below the rigid body's Ω·Ip/It by the shaft's flexibility (its size is derived in
    // `nutation_falls_below_the_rigid_body_by_the_shaft_compliance`), and the same in
    // both methods as the finite-element eigenproblem gives it directly.
    let direct = forward_nutation_hz(&[], rpm);
    for f in [ft, ff] {
        assert!(f < nutation_hz, "{f} vs {nutation_hz}: {text}");
        assert!(
            (f - direct).abs() < 1e-3 * direct,
            "{f} vs {direct}: {text}"
        );
    }
    for ((label, [bt, bf, ft, ff]), (_, rest)) in rows[1..].iter().zip(&at_rest) {
        let rest = rest[0];
        assert!(
            *bt < rest && rest < *ft,
            "mode {label} (at rest {rest} Hz): {text}"
        );
        assert!((bt - bf).abs() < 1e-2 * bt, "mode {label}: {text}");
        assert!((ft - ff).abs() < 1e-2 * ft, "mode {label}: {text}");
    }

    let ((th, tm), (fh, fe)) = (shapes(&tmm_csv), shapes(&fe_csv));
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(th.len(), 4, "{th:?}");
    assert!(th[1].starts_with("nutation_") && fh[1].starts_with("nutation_"));
    let xs: Vec<f64> = tm.iter().map(|r| r[0]).collect();
    assert_eq!(
        xs.len(),
        plane.nodes.len(),
        "one row per finite-element node: {xs:?}"
    );
    for (x, node) in xs.iter().zip(&plane.nodes) {
        assert!((x - node).abs() < 1e-9, "{xs:?} vs {:?}", plane.nodes);
    }
    for (t, f) in tm.iter().zip(&fe) {
        assert_eq!(t[0], f[0]);
        for mode in 1..th.len() {
            assert!(
                (t[mode] - f[mode]).abs() < 0.02,
                "{} at x = {}: TMM {} vs FE {}",
                th[mode],
                t[0],
                t[mode],
                f[mode]
            );
        }
    }
}
