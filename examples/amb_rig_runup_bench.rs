//! Benchmark: the run-up of the Preuss rig on its brushless DC motor
//! (`models/amb_rig_runup.mo`: the AMB loop, the spin inertia, the motor with one event
//! per hall edge, the PI speed controller) from rest to a target speed, then 1 s of the
//! rotor drop into the catcher bearings (`models/amb_rig_drop.mo`). Prints for each the
//! simulated time, steps, events and wall time; for the run-up the times at which it
//! passes the critical speeds, for the drop the peak contact loads.
//!
//! ```text
//! cargo run --release --example amb_rig_runup_bench [-- RPM_TARGET [STOP [DROP_STOP [PLOT_DIR]]]]
//! ```
//!
//! With `PLOT_DIR`, writes `runup.svg` (speed, motor loop current and the orbit at sensor A
//! against time) and `drop_orbit.svg` (the journal orbits at both catchers in their
//! clearance circle) there.
//!
//! Defaults: 50,000 rpm, 120 s (the whole run-up behind the 60 s command ramp), 1 s drop.
//!
//! Figures with the defaults (Intel(R) Xeon(R) Processor, 2 cores): the run-up, 120 s
//! simulated, takes 4.25 million steps, 908,738 Jacobians and 422,743 events (six hall
//! edges per revolution) in 33 s of wall time, passing 7,127 rpm at 8.56 s, 12,056 rpm
//! at 14.47 s and 49,500 rpm at 91.06 s; the 1 s drop takes 26,907 steps and 45 events
//! in 0.4 s. A commutation keeps the integrator's history (no derivative changes at a
//! hall edge); restarting it from scratch at every edge took 14.2 million steps and
//! 8.1 million Jacobians (202 s wall, 96.8 s CPU, against 33 s and 17.4 s, run side
//! by side).

use std::path::Path;
use std::time::Instant;

use spindle::model::{load_file, Override};
use spindle::plot::{envelope, save_stacked, Chart};
use spindle_components::{solver_options, Simulation, TimeSeries};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let plots = args.get(4).map(std::path::PathBuf::from);
    if let Some(dir) = &plots {
        if let Err(e) = std::fs::create_dir_all(dir) {
            eprintln!("cannot create {}: {e}", dir.display());
            std::process::exit(1);
        }
    }
    let runup = runup_bench(&args);
    let drop_stop: f64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1.0);
    let drop = drop_bench(drop_stop);
    if let Some(dir) = plots {
        if let Err(e) = plot_runup(&runup, &dir.join("runup.svg"))
            .and_then(|_| plot_drop(&drop, &dir.join("drop_orbit.svg")))
        {
            eprintln!("plot failed: {e}");
            std::process::exit(1);
        }
        println!("plots written to {}", dir.display());
    }
}

/// (t, value) points of a column, thinned to an envelope for drawing.
fn trace(out: &TimeSeries, name: &str, scale: f64) -> Vec<(f64, f64)> {
    let c = out.column(name).unwrap_or(&[]);
    let points: Vec<(f64, f64)> = out
        .time
        .iter()
        .zip(c)
        .map(|(t, v)| (*t, v * scale))
        .collect();
    envelope(&points, 1500)
}

fn plot_runup(out: &TimeSeries, path: &Path) -> Result<(), String> {
    let speed = Chart::new("Run-up: spin speed", "time (s)", "speed (rpm)")
        .series("speed", trace(out, "speed", 30.0 / std::f64::consts::PI));
    // The three phase currents alternate at the electrical frequency (up to 833 Hz), so
    // over the run-up each is a solid band that hides the other two; the conducting
    // loop current, the largest phase current in magnitude, shows what the drive does.
    let phases: Vec<&[f64]> = (1..=3)
        .map(|k| out.column(&format!("phaseCurrent[{k}]")).unwrap_or(&[]))
        .collect();
    let loop_current: Vec<(f64, f64)> = out
        .time
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let i_max = phases
                .iter()
                .filter_map(|c| c.get(i))
                .fold(0.0f64, |m, v| m.max(v.abs()));
            (*t, i_max)
        })
        .collect();
    let currents = Chart::new(
        "Motor loop current (the conducting pair's phase current)",
        "time (s)",
        "current (A)",
    )
    .series("|i|", envelope(&loop_current, 1500));
    let orbit = Chart::new("Orbit at sensor A", "time (s)", "displacement (µm)")
        .series("yA", trace(out, "sensorPosition[1]", 1e6))
        .series("zA", trace(out, "sensorPosition[3]", 1e6));
    save_stacked(&[speed, currents, orbit], path)
}

fn plot_drop(out: &TimeSeries, path: &Path) -> Result<(), String> {
    let c_um = 0.009 * 25.4e3;
    let circle: Vec<(f64, f64)> = (0..=360)
        .map(|d| {
            let a = (d as f64).to_radians();
            (c_um * a.cos(), c_um * a.sin())
        })
        .collect();
    let mut chart = Chart::new(
        "Drop: journal orbits in the catcher clearance (0.009 in)",
        "y (µm)",
        "z (µm)",
    )
    // in contact the journal lies outside the circle by the contact penetration
    .series("clearance c (beyond it: contact penetration)", circle);
    chart.size = (800, 800);
    for orbit in ["orbitA", "orbitB"] {
        let (y, z) = (
            out.column(&format!("{orbit}[1]")).unwrap_or(&[]),
            out.column(&format!("{orbit}[2]")).unwrap_or(&[]),
        );
        let step = (y.len() / 20_000).max(1);
        let points = y
            .iter()
            .zip(z)
            .step_by(step)
            .map(|(a, b)| (a * 1e6, b * 1e6))
            .collect();
        chart = chart.series(orbit, points);
    }
    chart.save(path)
}

/// Loads a shipped model and starts its simulation (exits with the message on error).
fn start(file: &str, overrides: &[Override]) -> (Simulation, usize) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("models")
        .join(file);
    let model = match load_file(&path, overrides) {
        Ok(m) => m,
        Err(d) => {
            eprintln!("{d}");
            std::process::exit(1);
        }
    };
    let states = model.system.state_count();
    let options = solver_options(&model.system, model.experiment.tolerance);
    match Simulation::new(model.system, 0.0, options) {
        Ok(mut s) => {
            s.record_event_samples(false);
            (s, states)
        }
        Err(e) => {
            eprintln!("cannot start {file}: {e}");
            std::process::exit(1);
        }
    }
}

/// Runs to `stop` sampling every `interval`, returning the series and the wall time.
fn timed_run(sim: &mut Simulation, stop: f64, interval: f64) -> (TimeSeries, f64) {
    let t0 = Instant::now();
    match sim.run(stop, interval, None, None) {
        Ok(o) => (o, t0.elapsed().as_secs_f64()),
        Err(e) => {
            eprintln!("simulation failed: {e}");
            std::process::exit(1);
        }
    }
}

fn print_stats(sim: &Simulation, stop: f64, wall: f64) {
    let s = sim.stats();
    println!(
        "  steps {}, events {}, residual evaluations {}, Jacobians {}, LU factorisations {}, \
         error-test failures {}",
        s.steps,
        sim.events().len(),
        s.rhs_evaluations,
        s.jacobian_evaluations,
        s.lu_factorizations,
        s.error_test_failures
    );
    println!(
        "  wall time {wall:.2} s ({:.3} s per simulated second)",
        wall / stop
    );
}

fn drop_bench(stop: f64) -> TimeSeries {
    let (mut sim, states) = start("amb_rig_drop.mo", &[]);
    let (out, wall) = timed_run(&mut sim, stop, 1e-5);
    println!("AMB rig drop: models/amb_rig_drop.mo, {stop} s simulated, {states} states");
    print_stats(&sim, stop, wall);
    for j in 1..=2 {
        println!(
            "  catcher {j}: peak contact force {:.0} N, final race speed {:.0} rad/s",
            out.max_abs(&format!("contactForce[{j}]"), 0.0, stop),
            out.last(&format!("raceSpeed[{j}]"))
        );
    }
    println!(
        "  spin speed at the end {:.0} rpm",
        out.last("speed") * 30.0 / std::f64::consts::PI
    );
    out
}

fn runup_bench(args: &[String]) -> TimeSeries {
    let rpm: f64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(50_000.0);
    let stop: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(120.0);
    let overrides = [Override {
        name: "rpmTarget".into(),
        expr: format!("{rpm}"),
    }];
    let (mut sim, states) = start("amb_rig_runup.mo", &overrides);
    let (out, wall) = timed_run(&mut sim, stop, stop / 20_000.0);
    println!(
        "AMB rig run-up: models/amb_rig_runup.mo to {rpm} rpm, {stop} s simulated, {states} states"
    );
    print_stats(&sim, stop, wall);
    let rpm_of = |w: f64| w * 30.0 / std::f64::consts::PI;
    let speed = out.column("speed").unwrap_or(&[]);
    for target in [7_127.0, 12_056.0, 25_000.0, 0.99 * rpm] {
        if let Some(k) = speed.iter().position(|w| rpm_of(*w) >= target) {
            println!("  {target:.0} rpm reached at t = {:.3} s", out.time[k]);
        }
    }
    let peak = ["sensorPosition[1]", "sensorPosition[3]"]
        .iter()
        .map(|n| out.max_abs(n, 0.0, stop))
        .fold(0.0, f64::max);
    println!(
        "  final speed {:.0} rpm, largest sensor displacement {:.3} µm",
        rpm_of(out.last("speed")),
        peak * 1e6
    );
    out
}
