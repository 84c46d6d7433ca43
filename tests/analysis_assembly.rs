#![allow(clippy::needless_range_loop)]
//! The analyses on a magnetic-bearing loop built as an `Assembly` in Rust (library blocks,
//! no netlist): a rigid rotor, four eddy-current sensors, a decentralised-by-c.g. PD
//! controller, four amplifiers and four bearings with negative position stiffness.
//! Checks the pipeline end to end — clock detection, whirl pairs from the rotor's state
//! names, tracking, critical speeds — and that the harmonic solution agrees with a time
//! simulation by the BDF integrator.

use std::collections::BTreeMap;

use spindle::analysis::campbell::{campbell_from_points, CampbellPoint};
use spindle::analysis::driver::{operating_point, response_at};
use spindle::analysis::harmonic::{fundamental, orbit};
use spindle::analysis::linearize;
use spindle::analysis::modal::{modes, Whirl};
use spindle_components::{Assembly, ParamValue, PortRef, Simulation, System};
use spindle_solver::{Options, Tolerance};

const INCH: f64 = 0.0254;
const LB: f64 = 0.453_592_37;
const LBF: f64 = 4.448_221_615_260_5;

struct Geometry {
    ls: [f64; 2],
    lm: [f64; 2],
    ki: [f64; 2],
    ks: [f64; 2],
    zs: f64,
}

fn geometry() -> Geometry {
    Geometry {
        ls: [5.274 * INCH, 5.086 * INCH],
        lm: [3.644 * INCH, 3.166 * INCH],
        ki: [9.3 * LBF, 8.8 * LBF],
        ks: [6900.0 * LBF / INCH, 6160.0 * LBF / INCH],
        zs: 200.0 / INCH,
    }
}

fn real(v: f64) -> ParamValue {
    ParamValue::Real(v)
}

fn params(list: &[(&str, ParamValue)]) -> BTreeMap<String, ParamValue> {
    list.iter()
        .map(|(k, v)| (k.to_string(), v.clone()))
        .collect()
}

/// The loop at spin speed `omega` (rad/s) with translational and tilt PD gains
/// `[kpT, kdT, kpR, kdR]` (V/m, V·s/m, V/rad, V·s/rad), residual eccentricity `e` and
/// sensor runout `runout` (m, half the TIR).
fn rig(omega: f64, gains: [f64; 4], e: f64, runout: f64) -> System {
    let g = geometry();
    let mut a = Assembly::new();
    let lib = |a: &mut Assembly, n: &str, t: &str, p: &[(&str, ParamValue)]| {
        a.add_from_library(n, t, params(p))
            .unwrap_or_else(|e| panic!("{n}: {e:?}"));
    };
    lib(
        &mut a,
        "speed",
        "Blocks.Sources.Constant",
        &[("k", real(omega))],
    );
    lib(
        &mut a,
        "rotor",
        "Rotors.RigidRotor4",
        &[("m", real(19.6 * LB)), ("e", real(e))],
    );
    a.connect(PortRef::new("speed", "y"), PortRef::new("rotor", "omega"))
        .unwrap();
    let axis_phase = [
        0.0,
        0.0,
        -std::f64::consts::FRAC_PI_2,
        -std::f64::consts::FRAC_PI_2,
    ];
    for i in 0..4 {
        let s = format!("sensor{i}");
        lib(
            &mut a,
            &s,
            "Sensors.EddyCurrent",
            &[
                ("gain", real(g.zs)),
                ("fCut", real(3000.0)),
                ("runout", real(runout)),
                ("axisPhase", real(axis_phase[i])),
            ],
        );
        a.connect(
            PortRef::element("rotor", "sensorPosition", i),
            PortRef::new(&s, "u"),
        )
        .unwrap();
        a.connect(PortRef::new("rotor", "phi"), PortRef::new(&s, "phi"))
            .unwrap();
    }
    lib(
        &mut a,
        "sensors",
        "Blocks.Routing.Mux",
        &[("n", ParamValue::Vector(vec![1.0; 4]))],
    );
    for i in 0..4 {
        a.connect(
            PortRef::new(&format!("sensor{i}"), "y"),
            PortRef::new("sensors", &format!("u{}", i + 1)),
        )
        .unwrap();
    }
    // Sensor voltages [yA, yB, zA, zB] → c.g. errors [Y, Z, θy, θz] (m, rad).
    let (la, lb) = (g.ls[0], g.ls[1]);
    let d = g.zs * (la + lb);
    let tsc = vec![
        vec![lb / d, la / d, 0.0, 0.0],
        vec![0.0, 0.0, lb / d, la / d],
        vec![0.0, 0.0, -1.0 / d, 1.0 / d],
        vec![1.0 / d, -1.0 / d, 0.0, 0.0],
    ];
    lib(
        &mut a,
        "toCg",
        "Blocks.Math.MatrixGain",
        &[("K", ParamValue::Matrix(tsc))],
    );
    a.connect(PortRef::new("sensors", "y"), PortRef::new("toCg", "u"))
        .unwrap();
    lib(
        &mut a,
        "commands",
        "Blocks.Routing.Mux",
        &[("n", ParamValue::Vector(vec![1.0; 4]))],
    );
    let tc = 1.0 / (2.0 * std::f64::consts::PI * 3000.0);
    for i in 0..4 {
        let (kp, kd) = if i < 2 {
            (gains[0], gains[1])
        } else {
            (gains[2], gains[3])
        };
        let n = format!("pd{i}");
        lib(
            &mut a,
            &n,
            "Blocks.Continuous.PDRollOff",
            &[("kp", real(kp)), ("kd", real(kd)), ("T", real(tc))],
        );
        a.connect(PortRef::element("toCg", "y", i), PortRef::new(&n, "u"))
            .unwrap();
        a.connect(
            PortRef::new(&n, "y"),
            PortRef::new("commands", &format!("u{}", i + 1)),
        )
        .unwrap();
    }
    // c.g. commands [Y, Z, θy, θz] → coil commands [yA, yB, zA, zB], with the minus sign
    // of a restoring controller.
    let (ma, mb) = (g.lm[0], g.lm[1]);
    let l = ma + mb;
    let tcm = vec![
        vec![-mb / l, 0.0, 0.0, -1.0 / l],
        vec![-ma / l, 0.0, 0.0, 1.0 / l],
        vec![0.0, -mb / l, 1.0 / l, 0.0],
        vec![0.0, -ma / l, -1.0 / l, 0.0],
    ];
    lib(
        &mut a,
        "toCoils",
        "Blocks.Math.MatrixGain",
        &[("K", ParamValue::Matrix(tcm))],
    );
    a.connect(PortRef::new("commands", "y"), PortRef::new("toCoils", "u"))
        .unwrap();
    a.add_output("current", 4, "A", "coil currents [yA, yB, zA, zB]")
        .unwrap();
    for i in 0..4 {
        let amp = format!("amp{i}");
        let brg = format!("bearing{i}");
        let ab = if i % 2 == 0 { 0 } else { 1 };
        lib(
            &mut a,
            &amp,
            "Electrical.PwmAmplifier",
            &[("iMax", real(1e3)), ("vMax", real(1e5))],
        );
        lib(
            &mut a,
            &brg,
            "Bearings.MagneticBearing",
            &[("Ki", real(g.ki[ab])), ("Ks", real(g.ks[ab]))],
        );
        a.connect(PortRef::element("toCoils", "y", i), PortRef::new(&amp, "u"))
            .unwrap();
        a.connect(PortRef::new(&amp, "i"), PortRef::new(&brg, "i"))
            .unwrap();
        a.connect(
            PortRef::element("rotor", "bearingPosition", i),
            PortRef::new(&brg, "x"),
        )
        .unwrap();
        a.connect(
            PortRef::new(&brg, "f"),
            PortRef::element("rotor", "fBearing", i),
        )
        .unwrap();
        a.connect(
            PortRef::new(&amp, "i"),
            PortRef {
                instance: "current".into(),
                port: None,
                element: Some(i),
            },
        )
        .unwrap();
    }
    a.build().unwrap_or_else(|e| panic!("{e:?}"))
}

/// A gain set that levitates the rotor (from the hand estimate in the model notes:
/// force per metre ≈ Ki·kDC·kp must exceed the negative stiffness ΣKs ≈ 2.3e6 N/m).
const GAINS: [f64; 4] = [1.8e5, 100.0, 1.9e3, 1.2];

#[test]
fn rig_assembly_campbell_is_stable_with_forward_critical_speeds() {
    let speeds: Vec<f64> = (0..=40).map(|k| k as f64 * 500.0).collect();
    let pts: Vec<CampbellPoint> = spindle::analysis::sweep::parallel_map(&speeds, 0, |_, rpm| {
        let w = rpm * std::f64::consts::PI / 30.0;
        let mut sys = rig(w, GAINS, 0.0, 0.0);
        let op = operating_point(&mut sys, 0.0).unwrap();
        let lin = linearize(&mut sys, 0.0, &op.y).unwrap();
        CampbellPoint {
            speed: rpm,
            omega: w,
            modal: modes(&lin, None, 1.0).unwrap(),
        }
    });
    // At speed the spin angle is a clock and is excluded; the rotor's whirl pairs are found.
    assert!(pts[1]
        .modal
        .excluded
        .iter()
        .any(|(n, w)| n == "rotor.phi" && *w == "clock"));
    assert!(pts[1]
        .modal
        .whirl_pairs
        .contains(&("rotor.y".to_string(), "rotor.z".to_string())));
    assert!(pts[1]
        .modal
        .whirl_pairs
        .contains(&("rotor.thetaY".to_string(), "rotor.thetaZ".to_string())));
    let res = campbell_from_points(&pts).unwrap();
    assert!(
        res.stable(),
        "max Re λ = {} at {}",
        res.max_real,
        res.max_real_speed
    );
    let fw = res.forward_critical_rpm();
    eprintln!("forward critical speeds: {fw:?}");
    for c in &res.critical {
        eprintln!("  {:.1} rpm {:?} ζ={:.3}", c.rpm, c.whirl, c.zeta);
    }
    assert!(
        fw.len() >= 2,
        "cylindrical and conical forward criticals: {fw:?}"
    );
    // The forward conical mode rises with speed.
    let rising = res.tracks.iter().any(|t| {
        t.oscillatory
            && t.label == Whirl::Forward
            && t.lambda.last().unwrap().im > 1.05 * t.lambda[1].im
    });
    assert!(rising);
}

#[test]
fn rig_assembly_harmonic_response_matches_time_simulation() {
    let rpm = 30000.0;
    let w = rpm * std::f64::consts::PI / 30.0;
    let e = 19e-6 * INCH;
    let runout = 0.00025 * INCH;
    let mut sys = rig(w, GAINS, e, runout);
    let h = response_at(&mut sys, 0.0, None, false).unwrap();
    let names = [
        "rotor.sensorPosition[1]",
        "rotor.sensorPosition[3]",
        "current[1]",
        "current[2]",
    ];
    let ph: Vec<_> = names
        .iter()
        .map(|n| h.phasor(n).unwrap_or_else(|| panic!("{n}")))
        .collect();
    // Time simulation from rest to the periodic steady state.
    let scale: Vec<f64> = h.unknown_phasors.iter().map(|p| p.norm()).collect();
    let options = Options {
        rtol: 1e-7,
        atol: Tolerance::Vector(scale.iter().map(|s| 1e-6 * s.max(1e-12)).collect()),
        ..Options::default()
    };
    let sys = rig(w, GAINS, e, runout);
    let vidx: Vec<usize> = names
        .iter()
        .map(|n| sys.variable_index(n).unwrap())
        .collect();
    let mut sim = Simulation::new(sys, 0.0, options).unwrap();
    let period = 2.0 * std::f64::consts::PI / w;
    let t_end = 0.15;
    let ts = sim.run(t_end, period / 40.0, Some(&vidx), None).unwrap();
    for (k, n) in names.iter().enumerate() {
        let (_, x) = fundamental(&ts.time, &ts.columns[k], w, t_end - 20.0 * period).unwrap();
        let rel = (x - ph[k]).norm() / ph[k].norm();
        eprintln!(
            "{n}: harmonic {:.4e}, simulated {:.4e}, rel diff {rel:.2e}",
            ph[k].norm(),
            x.norm()
        );
        assert!(rel < 0.02, "{n}: {} vs {}", x.norm(), ph[k].norm());
    }
    let o = orbit(ph[0], ph[1]);
    assert!(o.forward > o.backward, "unbalance drives a forward orbit");
}

#[test]
fn rig_assembly_gains_placed_at_the_thesis_critical_speeds() {
    use spindle::analysis::tune::{forward_crossing, place, Target};
    let eval = |g: &[f64], rpm: f64| -> Result<CampbellPoint, String> {
        let w = rpm * std::f64::consts::PI / 30.0;
        let mut sys = rig(w, [g[0], g[1], g[2], g[3]], 0.0, 0.0);
        let op = operating_point(&mut sys, 0.0)?;
        let lin = linearize(&mut sys, 0.0, &op.y).map_err(|e| e.to_string())?;
        Ok(CampbellPoint {
            speed: rpm,
            omega: w,
            modal: modes(&lin, None, 1.0)?,
        })
    };
    let targets = [
        Target::Critical {
            guess: 7127.0,
            speed: 7127.0,
        },
        Target::Damping {
            guess: 7127.0,
            zeta: 0.15,
        },
        Target::Critical {
            guess: 12056.0,
            speed: 12056.0,
        },
        Target::Damping {
            guess: 12056.0,
            zeta: 0.15,
        },
    ];
    let pl = place(&eval, &GAINS, &targets, 1e-6).unwrap();
    eprintln!(
        "placed gains {:?} in {} iterations",
        pl.params, pl.iterations
    );
    let g = &pl.params;
    let cyl = forward_crossing(&|v| eval(g, v), 7127.0).unwrap();
    let con = forward_crossing(&|v| eval(g, v), 12056.0).unwrap();
    assert!((cyl.speed / 7127.0 - 1.0).abs() < 1e-5 && (cyl.zeta - 0.15).abs() < 1e-5);
    assert!((con.speed / 12056.0 - 1.0).abs() < 1e-5 && (con.zeta - 0.15).abs() < 1e-5);
}
