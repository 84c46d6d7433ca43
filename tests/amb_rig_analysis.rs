//! The Preuss AMB rig (`models/amb_rig.mo`) against the thesis and against physics:
//! critical speeds, stability over the speed range, the synchronous unbalance response
//! (free-rotor limit, notch, preload-loss eccentricity) and agreement of the harmonic
//! solution with a time simulation.

use std::f64::consts::PI;
use std::path::PathBuf;

use faer::c64;
use spindle::analysis::driver::{response_at, Sweep};
use spindle::analysis::harmonic::{fundamental, orbit, HarmonicResult};
use spindle::model::{load_file, Override};
use spindle_components::Simulation;
use spindle_solver::{Options, Tolerance};

const INCH: f64 = 0.0254;
const LB: f64 = 0.453_592_37;

fn rig() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models/amb_rig.mo")
}

fn ov(list: &[(&str, &str)]) -> Vec<Override> {
    list.iter()
        .map(|(n, e)| Override {
            name: n.to_string(),
            expr: e.to_string(),
        })
        .collect()
}

fn sweep(values: Vec<f64>, overrides: &[(&str, &str)]) -> Sweep {
    Sweep {
        model: spindle::model::LazyModel::new(&rig()),
        overrides: ov(overrides),
        param: "rpm".into(),
        values,
        threads: 0,
    }
}

fn grid(from: f64, to: f64, step: f64) -> Vec<f64> {
    spindle::analysis::speed_grid(from, to, step).unwrap()
}

/// Synchronous response at one speed with extra overrides.
fn response(rpm: f64, overrides: &[(&str, &str)]) -> HarmonicResult {
    let mut o = ov(overrides);
    o.push(Override {
        name: "rpm".into(),
        expr: format!("{rpm:?}"),
    });
    let mut m = load_file(&rig(), &o).unwrap_or_else(|d| panic!("{d}"));
    response_at(&mut m.system, m.experiment.start, None, false).unwrap()
}

fn phasor(h: &HarmonicResult, name: &str) -> c64 {
    h.phasor(name)
        .unwrap_or_else(|| panic!("no variable {name}"))
}

#[test]
fn critical_speeds_match_the_thesis_within_one_percent() {
    let res = sweep(grid(0.0, 20000.0, 100.0), &[])
        .campbell(None)
        .unwrap();
    let fw = res.forward_critical_rpm();
    assert!(
        fw.len() >= 2,
        "two forward critical speeds below 20,000 rpm: {fw:?}"
    );
    let (cyl, con) = (fw[0], fw[1]);
    assert!(
        (cyl / 7127.0 - 1.0).abs() < 0.01,
        "cylindrical {cyl:.1} rpm, thesis 7,127"
    );
    assert!(
        (con / 12056.0 - 1.0).abs() < 0.01,
        "conical {con:.1} rpm, thesis 12,056"
    );
    // The cylindrical critical is a translational whirl, the conical a tilting one.
    let dom = |rpm: f64| {
        let c = res
            .critical
            .iter()
            .find(|c| c.rpm == rpm)
            .expect("the crossing");
        res.tracks[c.track].dominant_state.clone()
    };
    assert!(
        matches!(
            dom(cyl).as_str(),
            "rotor.y" | "rotor.z" | "rotor.vy" | "rotor.vz"
        ),
        "{}",
        dom(cyl)
    );
    assert!(
        dom(con).contains("theta") || dom(con).contains("omega"),
        "{}",
        dom(con)
    );
    // Sensible damping at both criticals.
    for c in res.critical.iter().filter(|c| c.rpm == cyl || c.rpm == con) {
        assert!(
            c.zeta > 0.05 && c.zeta < 0.5,
            "ζ = {} at {} rpm",
            c.zeta,
            c.rpm
        );
    }
}

#[test]
fn every_eigenvalue_in_the_left_half_plane_from_0_to_50000_rpm() {
    let res = sweep(grid(0.0, 50000.0, 250.0), &[])
        .campbell(None)
        .unwrap();
    assert!(
        res.stable(),
        "max Re λ = {} at {} rpm",
        res.max_real,
        res.max_real_speed
    );
    let ld = res.least_damped.as_ref().unwrap();
    assert!(ld.zeta > 0.0, "least-damped mode ζ = {}", ld.zeta);
    // The forward conical whirl frequency rises with speed, the backward one falls.
    let fw_rising = res.tracks.iter().any(|t| {
        t.oscillatory
            && t.label == spindle::analysis::Whirl::Forward
            && t.lambda.last().unwrap().im > 2.0 * t.lambda[1].im
    });
    let bw_falling = res.tracks.iter().any(|t| {
        t.oscillatory
            && t.label == spindle::analysis::Whirl::Backward
            && t.lambda.last().unwrap().im < 0.6 * t.lambda[1].im
    });
    assert!(fw_rising && bw_falling);
}

/// Sensor-station orbits (semi-major axes at A and B) of a FREE rigid rotor with the
/// model's residual unbalance, from (−Ω²·M + iΩ·G)·q = F, independent of the model.
fn free_rotor_orbits(rpm: f64) -> [f64; 2] {
    let (m, ip, it) = (19.6 * LB, 64.8 * LB * INCH * INCH, 189.9 * LB * INCH * INCH);
    let (lsa, lsb, lua, lub) = (5.274 * INCH, 5.086 * INCH, 2.375 * INCH, 1.625 * INCH);
    let e = 0.000019 * INCH;
    let w = rpm * PI / 30.0;
    let i = c64::new(0.0, 1.0);
    // Per plane Fy = ½·m·e·Ω²·cos φ, Fz = ½·m·e·Ω²·sin φ (planes in phase).
    let fy = c64::new(0.5 * m * e * w * w, 0.0);
    let fz = -i * fy;
    let (fy_tot, fz_tot) = (fy + fy, fz + fz);
    let my = -fz * lua + fz * lub;
    let mz = fy * lua - fy * lub;
    let yq = fy_tot / (-w * w * m);
    let zq = fz_tot / (-w * w * m);
    // It·θ̈y + Ip·Ω·θ̇z = My,  It·θ̈z − Ip·Ω·θ̇y = Mz.
    let a = c64::new(-w * w * it, 0.0);
    let g = i * w * ip * w;
    let det = a * a + g * g;
    let ty = (a * my - g * mz) / det;
    let tz = (a * mz + g * my) / det;
    let oa = orbit(yq + tz * lsa, zq - ty * lsa);
    let ob = orbit(yq - tz * lsb, zq + ty * lsb);
    [oa.major, ob.major]
}

fn sensor_orbits(h: &HarmonicResult) -> [f64; 2] {
    let p = |k: usize| phasor(h, &format!("sensorPosition[{k}]"));
    [orbit(p(1), p(3)).major, orbit(p(2), p(4)).major]
}

#[test]
fn far_above_the_criticals_the_orbits_tend_to_the_free_rotor() {
    let hi = sensor_orbits(&response(200000.0, &[]));
    let free_hi = free_rotor_orbits(200000.0);
    for k in 0..2 {
        let rel = hi[k] / free_hi[k] - 1.0;
        assert!(
            rel.abs() < 0.02,
            "sensor {k}: {} vs free {} ({rel:+.3})",
            hi[k],
            free_hi[k]
        );
    }
    // The two balance planes are not symmetric about the c.g.: A and B differ.
    assert!((free_hi[0] / free_hi[1] - 1.0).abs() > 0.05);
    // At 50,000 rpm the bearings still matter. The deviation from the free rotor is of
    // the order (critical speed / speed)², (12,056/50,000)² ≈ 6 %: with the thesis
    // critical speeds it cannot be "tens of percent" there, but it must be several times
    // the 200,000 rpm deviation (≈ 16× for a 1/Ω² law).
    let mid = sensor_orbits(&response(50000.0, &[]));
    let free_mid = free_rotor_orbits(50000.0);
    let dev = |a: [f64; 2], b: [f64; 2]| {
        (0..2)
            .map(|k| (a[k] / b[k] - 1.0).abs())
            .fold(0.0, f64::max)
    };
    let (d_mid, d_hi) = (dev(mid, free_mid), dev(hi, free_hi));
    assert!(
        d_mid > 0.03,
        "at 50,000 rpm only {d_mid:.4} from the free rotor"
    );
    assert!(
        d_mid > 8.0 * d_hi,
        "deviation {d_mid:.4} at 50,000 rpm vs {d_hi:.4} at 200,000 rpm"
    );
}

#[test]
fn notch_at_spin_speed_removes_the_synchronous_current() {
    let rpm = 30000.0;
    let without = response(rpm, &[]);
    let with = response(rpm, &[("useNotch", "true")]);
    for k in 1..=4 {
        let name = format!("coilCurrent[{k}]");
        let (a0, a1) = (phasor(&without, &name).norm(), phasor(&with, &name).norm());
        let db = 20.0 * (a1 / a0).log10();
        assert!(db < -20.0, "{name}: {a0:.4e} A → {a1:.4e} A ({db:.1} dB)");
    }
}

#[test]
fn preload_loss_eccentricity_changes_the_currents_by_amps() {
    let rpm = 50000.0;
    let base = response(rpm, &[]);
    for phase in ["0", "180*deg"] {
        let plm = response(rpm, &[("usePLM", "true"), ("plmPhase", phase)]);
        let (a0, a1) = (
            phasor(&base, "coilCurrent[1]").norm(),
            phasor(&plm, "coilCurrent[1]").norm(),
        );
        let d = (a1 - a0).abs();
        assert!(
            d > 0.3 && d < 30.0,
            "PLM (phase {phase}) changes the current by {d:.3} A ({a0:.3} → {a1:.3})"
        );
    }
}

#[test]
fn time_simulation_agrees_with_the_harmonic_solution_at_30000_rpm() {
    let rpm = 30000.0;
    let extra = [("runoutTIR", "0.0005*inch")];
    let h = response(rpm, &extra);
    let mut o = ov(&extra);
    o.push(Override {
        name: "rpm".into(),
        expr: "30000".into(),
    });
    let model = load_file(&rig(), &o).unwrap();
    let sys = model.system;
    let names = [
        "sensorPosition[1]",
        "sensorPosition[2]",
        "sensorPosition[3]",
        "sensorPosition[4]",
        "coilCurrent[1]",
        "coilCurrent[2]",
    ];
    let vidx: Vec<usize> = names
        .iter()
        .map(|n| sys.variable_index(n).unwrap_or_else(|| panic!("{n}")))
        .collect();
    // Absolute tolerances scaled by the expected amplitude of each unknown.
    let atol = h
        .unknown_phasors
        .iter()
        .map(|p| 1e-5 * p.norm().max(1e-9))
        .collect();
    let options = Options {
        rtol: 1e-7,
        atol: Tolerance::Vector(atol),
        ..Options::default()
    };
    let mut sim = Simulation::new(sys, 0.0, options).unwrap();
    let w = rpm * PI / 30.0;
    let period = 2.0 * PI / w;
    let t_end = 0.4;
    let ts = sim.run(t_end, period / 40.0, Some(&vidx), None).unwrap();
    let fit = |k: usize| {
        fundamental(&ts.time, &ts.columns[k], w, t_end - 20.0 * period)
            .unwrap()
            .1
    };
    let sim_orbit_a = orbit(fit(0), fit(2)).major;
    let sim_orbit_b = orbit(fit(1), fit(3)).major;
    let [h_a, h_b] = sensor_orbits(&h);
    let pairs = [
        ("orbit A", sim_orbit_a, h_a),
        ("orbit B", sim_orbit_b, h_b),
        (
            "current yA",
            fit(4).norm(),
            phasor(&h, "coilCurrent[1]").norm(),
        ),
        (
            "current yB",
            fit(5).norm(),
            phasor(&h, "coilCurrent[2]").norm(),
        ),
    ];
    for (what, sim_v, harm_v) in pairs {
        let rel = sim_v / harm_v - 1.0;
        assert!(
            rel.abs() < 0.02,
            "{what}: simulated {sim_v:.5e}, harmonic {harm_v:.5e} ({rel:+.4})"
        );
    }
}

/// The integrator's absolute tolerances come from the blocks' nominal magnitudes
/// (`solver_options`), so tightening the experiment's Tolerance must tighten the
/// micrometre orbits too (with one absolute tolerance for every unknown, the orbits sat
/// below it and did not improve).
#[test]
fn orbit_error_against_the_harmonic_solution_falls_as_the_tolerance_tightens() {
    let rpm = 30000.0;
    let extra = [("runoutTIR", "0.0005*inch")];
    let h = response(rpm, &extra);
    let [h_a, _] = sensor_orbits(&h);
    let mut o = ov(&extra);
    o.push(Override {
        name: "rpm".into(),
        expr: "30000".into(),
    });
    let w = rpm * PI / 30.0;
    let period = 2.0 * PI / w;
    let t_end = 0.4;
    let mut errors = Vec::new();
    for rtol in [1e-4, 1e-6, 1e-8] {
        let sys = load_file(&rig(), &o).unwrap().system;
        let vidx: Vec<usize> = ["sensorPosition[1]", "sensorPosition[3]"]
            .iter()
            .map(|n| sys.variable_index(n).unwrap())
            .collect();
        let options = spindle_components::solver_options(&sys, rtol);
        let mut sim = Simulation::new(sys, 0.0, options).unwrap();
        let ts = sim.run(t_end, period / 40.0, Some(&vidx), None).unwrap();
        let fit = |k: usize| {
            fundamental(&ts.time, &ts.columns[k], w, t_end - 20.0 * period)
                .unwrap()
                .1
        };
        let rel = (orbit(fit(0), fit(1)).major / h_a - 1.0).abs();
        println!(
            "Tolerance {rtol:e}: orbit A relative error {rel:.3e}, {} steps",
            ts.stats.steps
        );
        errors.push(rel);
    }
    assert!(
        errors[2] < errors[1] && errors[1] < errors[0] && errors[2] < 1e-6,
        "errors at Tolerance 1e-4, 1e-6, 1e-8: {errors:?}"
    );
}

/// The tuning procedure behind the gains shipped in `models/amb_rig.mo` (run by hand:
/// `cargo test --release --test amb_rig_analysis -- --ignored --nocapture`): Newton on
/// the four PD gains (log scale) so that the forward cylindrical and conical critical
/// speeds are 7,127 and 12,056 rpm with damping ratio ZETA there, each critical speed
/// found by the secant method on ω_d(Ω) − Ω of the forward mode near it.
#[test]
#[ignore]
fn tune_gains_for_the_thesis_critical_speeds() {
    use spindle::analysis::campbell::CampbellPoint;
    use spindle::analysis::tune::{place, Target};
    const ZETA: f64 = 0.1;
    let names = ["kpTrans", "kdTrans", "kpTilt", "kdTilt"];
    let eval = |g: &[f64], rpm: f64| -> Result<CampbellPoint, String> {
        let list: Vec<(String, String)> = names
            .iter()
            .zip(g)
            .map(|(n, v)| (n.to_string(), format!("{v:?}")))
            .collect();
        let refs: Vec<(&str, &str)> = list.iter().map(|(a, b)| (a.as_str(), b.as_str())).collect();
        let s = sweep(vec![rpm], &refs);
        s.modal_at(rpm, "", None)
    };
    let start = [1.77925e5, 33.03, 1802.59, 0.3479];
    let targets = [
        Target::Critical {
            guess: 7127.0,
            speed: 7127.0,
        },
        Target::Damping {
            guess: 7127.0,
            zeta: ZETA,
        },
        Target::Critical {
            guess: 12056.0,
            speed: 12056.0,
        },
        Target::Damping {
            guess: 12056.0,
            zeta: ZETA,
        },
    ];
    let pl = place(&eval, &start, &targets, 1e-7).unwrap();
    eprintln!(
        "gains {names:?} = {:?} ({} Newton steps)",
        pl.params, pl.iterations
    );
    for c in &pl.crossings {
        eprintln!("  critical {:.2} rpm, ζ = {:.4}", c.speed, c.zeta);
    }
    assert!(pl.residual < 1e-6);
}

#[test]
fn campbell_and_response_commands_write_csv_and_plots() {
    let dir = std::env::temp_dir().join(format!("spindle-rig-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let run = |args: &[&str]| {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_spindle"))
            .args(args)
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        String::from_utf8_lossy(&o.stdout).to_string()
    };
    let file = rig();
    let file = file.to_str().unwrap();
    let (csv, svg) = (dir.join("c.csv"), dir.join("c.svg"));
    let out = run(&[
        "campbell",
        file,
        "--speed",
        "rpm=0:20000:250",
        "--modes",
        "4",
        "--out",
        csv.to_str().unwrap(),
        "--plot",
        svg.to_str().unwrap(),
    ]);
    assert!(out.contains("critical speeds"), "{out}");
    assert!(
        out.contains("every eigenvalue in the left half-plane"),
        "{out}"
    );
    assert!(out.contains("least-damped mode"), "{out}");
    let s = std::fs::read_to_string(&svg).unwrap();
    for needle in [
        "damped natural frequency (Hz)",
        "rpm",
        "1× (synchronous)",
        "7127 rpm (backward, forward)",
        "12056 rpm (forward)",
    ] {
        assert!(s.contains(needle), "Campbell plot lacks {needle:?}");
    }
    let c = std::fs::read_to_string(&csv).unwrap();
    assert!(c.starts_with("rpm,spin_rpm,mode1_freq_Hz,mode1_zeta"));
    assert_eq!(c.lines().count(), 1 + 81);
    let (csv, svg) = (dir.join("r.csv"), dir.join("r.svg"));
    run(&[
        "response",
        file,
        "--speed",
        "rpm=10000:50000:5000",
        "--orbit",
        "orbitA=sensorPosition[1]:sensorPosition[3]",
        "--outputs",
        "coilCurrent[1]",
        "--out",
        csv.to_str().unwrap(),
        "--plot",
        svg.to_str().unwrap(),
    ]);
    let c = std::fs::read_to_string(&csv).unwrap();
    assert!(c.starts_with("rpm,spin_rpm,coilCurrent[1]_amp,coilCurrent[1]_phase_deg,orbitA_major"));
    assert_eq!(c.lines().count(), 1 + 9);
    // One plot per unit: currents (A) and orbits (m), each amplitude in an SI-prefixed
    // unit (the orbit peaks at a few µm, the current at a few hundred mA) above a phase
    // panel, the title naming the model, the quantity and the forcing.
    let a = std::fs::read_to_string(dir.join("r_A.svg")).unwrap();
    let m = std::fs::read_to_string(dir.join("r_m.svg")).unwrap();
    let largest = |column: &str| {
        let header: Vec<&str> = c.lines().next().unwrap().split(',').collect();
        let k = header.iter().position(|h| *h == column).unwrap();
        c.lines()
            .skip(1)
            .map(|l| l.split(',').nth(k).unwrap().parse::<f64>().unwrap())
            .fold(0.0f64, f64::max)
    };
    let prefix = |x: f64| spindle::quantity::si_prefix(x).1;
    // 10,000–50,000 rpm: the orbit stays below 1 µm (nm), the current near 0.1 A (mA).
    let (pm, pa) = (
        prefix(largest("orbitA_major")),
        prefix(largest("coilCurrent[1]_amp")),
    );
    assert_eq!((pm, pa), ("n", "m"));
    assert!(a.contains(&format!("synchronous amplitude ({pa}A)")) && a.contains("coilCurrent[1]"));
    assert!(m.contains(&format!("orbit semi-major axis ({pm}m)")) && m.contains("orbitA"));
    for svg in [&a, &m] {
        assert!(svg.contains("phase (deg)"), "a phase panel");
        assert!(svg.contains("AmbRig: synchronous response of"), "the title");
    }
    let _ = std::fs::remove_dir_all(dir);
}
