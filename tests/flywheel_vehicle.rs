//! `models/flywheel_vehicle.mo`: the Ntb-5 rotor in its bearings in a vehicle frame on
//! the three supports (7, 11, 15 DOF), on an ISO 8608 class-C road at 20 m/s.

use std::path::Path;

use spindle::model::{load_file, Override};
use spindle_components::{solver_options, Simulation, TimeSeries};

const IP: f64 = 0.02026;

fn run(overrides: &[(&str, &str)], stop: f64, interval: f64) -> TimeSeries {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/flywheel_vehicle.mo");
    let ov: Vec<Override> = overrides
        .iter()
        .map(|(n, e)| Override {
            name: n.to_string(),
            expr: e.to_string(),
        })
        .collect();
    let m = load_file(&path, &ov).unwrap_or_else(|d| panic!("{d}"));
    let options = solver_options(&m.system, m.experiment.tolerance);
    let mut sim = Simulation::new(m.system, 0.0, options).expect("starts");
    sim.record_event_samples(false);
    sim.run(stop, interval, None, None).expect("runs")
}

fn vector_at(out: &TimeSeries, prefix: &str, i: usize) -> [f64; 3] {
    [0, 1, 2].map(|e| out.column(&format!("{prefix}[{}]", e + 1)).unwrap()[i])
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[test]
fn every_frame_model_rides_the_class_c_road_at_60000_rpm() {
    for model in ["7", "11", "15"] {
        let out = run(&[("frameModel", model)], 0.05, 1e-3);
        let energy = out.column("kineticEnergy").unwrap();
        // 400 kJ at 60,000 rpm; in 50 ms the dampers drain and the frame's motion (the
        // rotor's translation) moves it by far less than a joule.
        assert!((energy[0] / 400e3 - 1.0).abs() < 1e-3, "{}", energy[0]);
        let drop = energy[0] - energy[energy.len() - 1];
        assert!(drop.abs() < 1.0, "frameModel {model}: {drop} J");
        for name in ["frameMoment[2]", "rotorAcceleration[1]", "contactForce[1]"] {
            assert!(out.column(name).unwrap().iter().all(|v| v.is_finite()));
        }
        // The road moves the frame: the contact forces vary about the static load.
        let contact = out.column("contactForce[1]").unwrap();
        let spread = contact.iter().cloned().fold(f64::MIN, f64::max)
            - contact.iter().cloned().fold(f64::MAX, f64::min);
        assert!(
            spread > 1.0,
            "frameModel {model}: contact force spread {spread} N"
        );
        assert!(contact.iter().all(|&f| f >= 0.0));
    }
}

#[test]
fn steady_turn_puts_the_gyroscopic_moment_on_the_frame() {
    // Option (c), spin axis longitudinal, 2° of front steer at 20 m/s on a nearly flat
    // road (class A, wavelengths above 80 m only): once the yaw rate has settled, the
    // bearings turn the rotor's angular momentum with the frame and the frame carries
    // M = Ip·Ω·(e × w) (e the spin axis).
    let out = run(
        &[
            ("frameModel", "15"),
            ("rotorAxis", "1"),
            ("spinSpeed", "6000*rpm"),
            ("steer", "2*deg"),
            ("roadClass", "1"),
            ("road.nMax", "0.0125"),
        ],
        1.2,
        1e-3,
    );
    let spin = out.column("spin").unwrap();
    let (mut along, mut expect, mut samples) = (0.0, 0.0, 0);
    for i in (0..out.time.len()).filter(|&i| out.time[i] >= 0.7) {
        // The spin axis in ground: the third column of the rotor's R (row-major).
        let axis = [1, 2, 3].map(|row| out.column(&format!("rotor.R[{}]", 3 * row)).unwrap()[i]);
        let w = vector_at(&out, "frameAngularVelocity", i);
        let gyro = cross(axis, w).map(|c| IP * spin[i] * c);
        let size = dot(gyro, gyro).sqrt();
        along += dot(vector_at(&out, "frameMoment", i), gyro) / size;
        expect += size;
        samples += 1;
    }
    let yaw_rate = vector_at(&out, "frameAngularVelocity", out.time.len() - 1)[2];
    assert!(yaw_rate > 0.1, "the car turns left: {yaw_rate} rad/s");
    along /= samples as f64;
    expect /= samples as f64;
    println!("steady turn: moment {along:.5} N·m vs Ip·Ω·|e × w| = {expect:.5} N·m");
    assert!((along / expect - 1.0).abs() < 0.02, "{along} vs {expect}");
}

#[test]
fn a_road_class_outside_a_to_h_is_a_located_error() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/flywheel_vehicle.mo");
    let ov = [Override {
        name: "roadClass".into(),
        expr: "9".into(),
    }];
    let message = match load_file(&path, &ov) {
        Ok(_) => panic!("class 9 accepted"),
        Err(d) => d.to_string(),
    };
    assert!(message.contains("A … H"), "{message}");
    assert!(message.contains("flywheel_vehicle.mo:"), "{message}");
}

#[test]
fn a_spin_up_yaws_the_held_frame_with_ip_times_the_spin_acceleration() {
    // The thesis' yaw-torque study: 2000 rpm/s on a vertical rotor in option (b), yaw
    // held. The spin gains rate·t, and the yaw moment holding the frame exceeds that of
    // the same ride without the spin-up by Ip·α (the drive's reaction).
    let alpha = 2000.0 * std::f64::consts::PI / 30.0;
    let driven = run(&[("spinUpRate", "2000*rpm/s")], 0.05, 1e-3);
    let coasting = run(&[], 0.05, 1e-3);
    let spin = driven.column("spin").unwrap();
    let gained = spin[spin.len() - 1] - spin[0];
    assert!((gained / (alpha * 0.05) - 1.0).abs() < 1e-6, "{gained}");
    let yaw = |out: &TimeSeries| out.column("frameHoldingMoment[3]").unwrap().to_vec();
    let (a, b) = (yaw(&driven), yaw(&coasting));
    assert_eq!(a.len(), b.len());
    for i in 0..a.len() {
        let extra = a[i] - b[i];
        assert!(
            (extra / (IP * alpha) - 1.0).abs() < 0.02,
            "t {}: {extra}",
            driven.time[i]
        );
    }
}

#[test]
fn prescribed_braking_decelerates_the_frame_at_the_wheels_rate() {
    // Option (c): the wheels' circumferential speed falls at 3 m/s² from 0.1 s; once the
    // tyres' longitudinal slip has built up (a few relaxation lengths) the frame follows
    // at the same rate.
    let out = run(
        &[
            ("frameModel", "15"),
            ("accel", "-3"),
            ("spinSpeed", "6000*rpm"),
            ("roadClass", "1"),
            ("road.nMax", "0.0125"),
        ],
        0.8,
        1e-2,
    );
    let acc = out.column("frameAcceleration[1]").unwrap();
    let window: Vec<f64> = (0..out.time.len())
        .filter(|&i| out.time[i] >= 0.4)
        .map(|i| acc[i])
        .collect();
    let mean = window.iter().sum::<f64>() / window.len() as f64;
    assert!((mean / -3.0 - 1.0).abs() < 0.03, "{mean} m/s²");
}
