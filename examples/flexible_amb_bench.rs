//! Benchmark: 0.1 s of the Preuss magnetic-bearing rig at 50,000 rpm with the flexible
//! PLM rotor (`models/amb_rig_flexible.mo`), every finite-element mode kept and reduced
//! to the lowest modes plus static correction, next to the rigid-rotor rig
//! (`models/amb_rig.mo`) in the same run. BDF solver at the models' tolerance, absolute
//! tolerances rtol · nominal per unknown. Prints states, steps, Jacobians, LU
//! factorisations and the wall time (median of several runs; loading not included), and
//! the coil current and sensor displacement at the end as a check that the variants
//! agree.
//!
//! ```text
//! cargo run --release --example flexible_amb_bench [-- RUNS [RPM [STOP]]]
//! ```

use std::path::Path;
use std::time::Instant;

use spindle::model::{load_file, Override};
use spindle_components::{solver_options, Simulation};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let runs: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(3).max(1);
    let rpm: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(50_000.0);
    let stop: f64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(0.1);
    println!("flexible-rotor AMB benchmark at {rpm} rpm, {stop} s simulated, {runs} runs each");
    let variants: [(&str, &str, Option<&str>); 4] = [
        ("rigid rotor (amb_rig.mo)", "amb_rig.mo", None),
        (
            "flexible, 4 modes + static correction",
            "amb_rig_flexible.mo",
            Some("4"),
        ),
        (
            "flexible, 8 modes + static correction",
            "amb_rig_flexible.mo",
            Some("8"),
        ),
        ("flexible, every FE mode", "amb_rig_flexible.mo", Some("0")),
    ];
    for (label, file, modes) in variants {
        let mut overrides = vec![Override {
            name: "rpm".into(),
            expr: format!("{rpm}"),
        }];
        if let Some(n) = modes {
            overrides.push(Override {
                name: "nModes".into(),
                expr: n.into(),
            });
        }
        if let Err(e) = bench(label, file, &overrides, runs, stop) {
            eprintln!("{label}: {e}");
            std::process::exit(1);
        }
    }
}

/// Runs one model `runs` times and prints its figures.
fn bench(
    label: &str,
    file: &str,
    overrides: &[Override],
    runs: usize,
    stop: f64,
) -> Result<(), String> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("models")
        .join(file);
    let mut walls = Vec::with_capacity(runs);
    let mut summary = None;
    for _ in 0..runs {
        let model = load_file(&path, overrides).map_err(|d| d.to_string())?;
        let states = model.system.state_count();
        let options = solver_options(&model.system, model.experiment.tolerance);
        let names: Vec<String> = model
            .system
            .outputs()
            .iter()
            .map(|v| v.name.clone())
            .collect();
        let mut sim = Simulation::new(model.system, 0.0, options)
            .map_err(|e| format!("cannot start: {e}"))?;
        let t0 = Instant::now();
        sim.advance_to(stop)
            .map_err(|e| format!("simulation failed: {e}"))?;
        walls.push(t0.elapsed().as_secs_f64());
        let outs = sim.outputs();
        let value = |n: &str| {
            names
                .iter()
                .zip(&outs)
                .find(|(k, _)| k.as_str() == n)
                .map(|(_, v)| *v)
                .unwrap_or(f64::NAN)
        };
        summary = Some((
            states,
            sim.stats().clone(),
            value("coilCurrent[1]"),
            value("sensorPosition[1]"),
        ));
    }
    walls.sort_by(f64::total_cmp);
    let median = walls[walls.len() / 2];
    let (states, s, current, position) = summary.ok_or("no run")?;
    println!("{label}: {states} states");
    println!(
        "  steps {}, residual evaluations {}, Jacobians {}, LU factorisations {}, \
         error-test failures {}",
        s.steps,
        s.rhs_evaluations,
        s.jacobian_evaluations,
        s.lu_factorizations,
        s.error_test_failures
    );
    println!(
        "  wall time: median {:.1} ms (min {:.1}, max {:.1}), {:.2} µs per step",
        median * 1e3,
        walls[0] * 1e3,
        walls[walls.len() - 1] * 1e3,
        median / s.steps.max(1) as f64 * 1e6
    );
    println!(
        "  at t = {stop} s: coil current yA {current:.6} A, sensor A displacement y {:.4} µm",
        position * 1e6
    );
    Ok(())
}
