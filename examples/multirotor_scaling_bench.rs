//! Benchmark: how the cost of a simulated second grows with the number of rotors on one
//! frame. `models/multirotor_ntb5.mo` with 1, 10, 30 and 98 Ntb-5 rotors at 60,000 rpm
//! (eccentricity 1 µm, so every rotor whirls at its spin frequency), the frame riding on
//! its four suspension corners over the model's road (5 mm at 1.5 Hz, 20 m/s), rtol
//! 1e-6 with `solver_options` (atol = rtol · nominal per unknown). Each size runs a
//! fixed horizon (default 0.05 s) and the wall time is scaled to one simulated second;
//! printed: unknowns, steps, time per step, cost per simulated second, and
//! cost(N)/(N·cost(1)). Then the same with the dense LU forced.
//!
//! ```text
//! cargo run --release --example multirotor_scaling_bench [-- HORIZON [RUNS]]
//! ```
//!
//! Loading (parsing, elaboration, assembly) is not timed. The median of RUNS (default 3)
//! runs is reported.

use std::path::Path;
use std::time::Instant;

use spindle::model::{load_file, Override};
use spindle_components::{solver_options, Simulation};
use spindle_solver::LinearSolverChoice;

const SIZES: [usize; 4] = [1, 10, 30, 98];

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let horizon: f64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(0.05);
    let runs: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(3).max(1);
    println!(
        "multirotor scaling: models/multirotor_ntb5.mo, {horizon} s simulated per run, \
         median of {runs}, scaled to 1 s"
    );
    for (label, choice) in [
        (
            "automatic (sparse LU above 32 unknowns)",
            LinearSolverChoice::Auto,
        ),
        ("dense LU forced", LinearSolverChoice::Dense),
    ] {
        println!("\n{label}");
        println!(
            "{:>6} {:>9} {:>8} {:>12} {:>14} {:>14}",
            "rotors", "unknowns", "steps", "µs/step", "s per sim. s", "cost/(N·c1)"
        );
        let mut c1 = None;
        for n in SIZES {
            let (unknowns, steps, secs) = run(n, horizon, runs, choice);
            let per_second = secs / horizon;
            let base = *c1.get_or_insert(per_second);
            println!(
                "{n:>6} {unknowns:>9} {steps:>8} {:>12.1} {per_second:>14.3} {:>14.2}",
                secs / steps as f64 * 1e6,
                per_second / (n as f64 * base)
            );
        }
    }
}

/// (unknowns, steps, median wall seconds) of `runs` runs of `n` rotors to `horizon`.
fn run(n: usize, horizon: f64, runs: usize, choice: LinearSolverChoice) -> (usize, usize, f64) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/multirotor_ntb5.mo");
    let ov = [("n", n.to_string()), ("eRotor", "1e-6".to_string())].map(|(name, expr)| Override {
        name: name.to_string(),
        expr,
    });
    let mut times = Vec::new();
    let (mut unknowns, mut steps) = (0, 0);
    for _ in 0..runs {
        let model = load_file(&path, &ov).unwrap_or_else(|e| panic!("{e}"));
        unknowns = model.system.state_count() + model.system.tear_count();
        let mut options = solver_options(&model.system, 1e-6);
        options.linear_solver = choice;
        let start = Instant::now();
        let mut sim = Simulation::new(model.system, 0.0, options).expect("starts");
        sim.advance_to(horizon).expect("runs");
        times.push(start.elapsed().as_secs_f64());
        steps = sim.stats().steps;
    }
    times.sort_by(f64::total_cmp);
    (unknowns, steps, times[times.len() / 2])
}
