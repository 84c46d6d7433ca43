//! Benchmark and self-discharge study of `models/flywheel_vehicle.mo`: the Ntb-5 rotor at
//! 60,000 rpm in a vehicle frame at 20 m/s on an ISO 8608 road.
//!
//! ```text
//! cargo run --release --example flywheel_vehicle_bench [-- STOP [RIDE_SECONDS]]
//! ```
//!
//! First `STOP` (default 1) s of option (b) (frameModel 11, quarter cars) on a class-C
//! road at the model's tolerance (rtol 1e-6): steps, residual evaluations, Jacobians,
//! wall time, wall time per simulated second, and steps per rotor revolution (the 1 kHz
//! spin forcing sets the step). Loading is timed separately. Then, unless
//! `RIDE_SECONDS` (default 10) is 1 or less, rides of that length for the three frame models on class C and
//! class E roads, each printing the rotor's spin-energy decay rate (least-squares slope
//! of the spin energy ½·Ip·Ω² after the first second, J/s) and the mean power its
//! bearings dissipate (W).

use std::path::Path;
use std::time::Instant;

use spindle::model::{load_file, Override};
use spindle_components::{solver_options, Simulation, TimeSeries};

const IP: f64 = 0.02026;
const SETTLE: f64 = 1.0;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let stop: f64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(1.0);
    let ride: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(10.0);
    println!("models/flywheel_vehicle.mo, frameModel 11, class C, 20 m/s, 60,000 rpm, {stop} s");
    let (_, stats) = run(&[("frameModel", "11")], stop, 1e-3, true);
    let revolutions = stop * 60_000.0 / 60.0;
    println!(
        "  steps per revolution {:.1}, wall per simulated second {:.3} s",
        stats.0 as f64 / revolutions,
        stats.1 / stop
    );
    if ride <= SETTLE {
        return;
    }
    println!("rides of {ride} s: rotor spin-energy decay rate after {SETTLE} s (least squares)");
    for class in ["3", "5"] {
        for model in ["7", "11", "15"] {
            let (out, stats) = run(
                &[("frameModel", model), ("roadClass", class)],
                ride,
                1e-2,
                false,
            );
            let (slope, power) = self_discharge(&out);
            println!(
                "  frameModel {model:>2}, class {}: dE/dt = {slope:.4e} J/s, bearing damping \
                 {power:.4e} W ({} steps, {:.1} s wall)",
                ["A", "B", "C", "D", "E"][class.parse::<usize>().unwrap() - 1],
                stats.0,
                stats.1
            );
        }
    }
}

/// Runs the model with `overrides`; returns the result and (steps, wall seconds).
fn run(
    overrides: &[(&str, &str)],
    stop: f64,
    interval: f64,
    verbose: bool,
) -> (TimeSeries, (u64, f64)) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/flywheel_vehicle.mo");
    let ov: Vec<Override> = overrides
        .iter()
        .map(|(n, e)| Override {
            name: n.to_string(),
            expr: e.to_string(),
        })
        .collect();
    let loading = Instant::now();
    let m = load_file(&path, &ov).unwrap_or_else(|d| panic!("{d}"));
    let load = loading.elapsed().as_secs_f64();
    let options = solver_options(&m.system, m.experiment.tolerance);
    let mut sim = Simulation::new(m.system, 0.0, options).expect("starts");
    sim.record_event_samples(false);
    let start = Instant::now();
    let out = sim.run(stop, interval, None, None).expect("runs");
    let wall = start.elapsed().as_secs_f64();
    let s = sim.stats();
    if verbose {
        println!(
            "  load {load:.3} s; {} steps, {} residual evaluations, {} Jacobians, {} LU \
             factorisations, {} error-test failures; wall {wall:.3} s",
            s.steps,
            s.rhs_evaluations,
            s.jacobian_evaluations,
            s.lu_factorizations,
            s.error_test_failures
        );
    }
    (out, (s.steps as u64, wall))
}

/// Least-squares slope of the rotor's spin energy ½·Ip·Ω² after `SETTLE` (the total
/// kinetic energy also holds the c.g. translation and the transverse rotation, which the
/// frame's motion swings back and forth by more than the spin loses), and the mean power
/// of its bearings' dampers.
fn self_discharge(out: &TimeSeries) -> (f64, f64) {
    let spin = out.column("spin").unwrap();
    let power: Vec<&[f64]> = (1..=3)
        .map(|i| out.column(&format!("bearingPower[{i}]")).unwrap())
        .collect();
    let rows: Vec<usize> = (0..out.time.len())
        .filter(|&i| out.time[i] >= SETTLE)
        .collect();
    let n = rows.len() as f64;
    let energy = |i: usize| 0.5 * IP * spin[i] * spin[i];
    let t_mean = rows.iter().map(|&i| out.time[i]).sum::<f64>() / n;
    let e_mean = rows.iter().map(|&i| energy(i)).sum::<f64>() / n;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for &i in &rows {
        let dt = out.time[i] - t_mean;
        sxy += dt * (energy(i) - e_mean);
        sxx += dt * dt;
    }
    let mean_power = rows
        .iter()
        .map(|&i| (0..3).map(|k| power[k][i]).sum::<f64>())
        .sum::<f64>()
        / n;
    (sxy / sxx, mean_power)
}
