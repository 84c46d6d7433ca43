//! Benchmark: how the cost of a simulated second grows with the number of rotors on one
//! frame. `models/multirotor_ntb5.mo` with 1, 10, 30 and 98 Ntb-5 rotors at 60,000 rpm
//! (eccentricity 1 µm, so every rotor whirls at its spin frequency), the frame riding on
//! its four suspension corners over the model's road (5 mm at 1.5 Hz, 20 m/s), rtol
//! 1e-6 with `solver_options` (atol = rtol · nominal per unknown), with the automatic
//! linear solver (sparse LU above 32 unknowns) and with the dense LU forced.
//!
//! ```text
//! cargo run --release --example multirotor_scaling_bench [-- HORIZON [REPEATS [SIZES]]]
//! cargo run --release --example multirotor_scaling_bench -- 0.02 5 1,98 --sparse-only
//! ```
//!
//! Each size runs a fixed horizon (default 0.05 s) from a freshly loaded model; loading
//! (parsing, elaboration, assembly) is not timed, the integrator's start is. The sizes
//! and both linear solvers are interleaved within every repeat (default 5), so that a
//! change of machine load hits all of them alike; a sample of n rotors times ⌈30/n⌉
//! runs back to back, so that the short small-model runs are not single timer readings.
//! Printed per size: unknowns, steps, medians over the repeats of the wall and the
//! thread CPU time per step and of the wall time per simulated second, and the cost
//! ratio cost(N)/(N·cost(1)) of each repeat (the 1-rotor run of the same repeat as the
//! denominator) as median and min–max.

use std::path::Path;
use std::time::Instant;

use spindle::model::{load_file, Override};
use spindle_components::{solver_options, Simulation, System};
use spindle_solver::LinearSolverChoice;

const DEFAULT_SIZES: [usize; 4] = [1, 10, 30, 98];

/// Rotors per sample: a sample of `n` rotors runs ⌈ROTOR_RUNS_PER_SAMPLE / n⌉ times.
const ROTOR_RUNS_PER_SAMPLE: usize = 30;

const SOLVERS: [(&str, LinearSolverChoice); 2] = [
    (
        "automatic (sparse LU above 32 unknowns)",
        LinearSolverChoice::Auto,
    ),
    ("dense LU forced", LinearSolverChoice::Dense),
];

/// One timed sample: seconds per run.
#[derive(Clone, Copy)]
struct Sample {
    wall: f64,
    cpu: f64,
}

/// What a size is: the same in every run.
#[derive(Clone, Copy, Default)]
struct Shape {
    unknowns: usize,
    steps: usize,
    jacobians: usize,
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let sparse_only = args.iter().any(|a| a == "--sparse-only");
    let mut positional = args.iter().filter(|a| !a.starts_with("--"));
    let horizon: f64 = positional
        .next()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0.05);
    let repeats: usize = positional
        .next()
        .and_then(|s| s.parse().ok())
        .unwrap_or(5)
        .max(1);
    let sizes: Vec<usize> = positional
        .next()
        .map(|s| s.split(',').filter_map(|v| v.parse().ok()).collect())
        .filter(|v: &Vec<usize>| !v.is_empty() && v.iter().all(|&n| n > 0))
        .unwrap_or(DEFAULT_SIZES.to_vec());
    let solvers = &SOLVERS[..if sparse_only { 1 } else { 2 }];
    println!(
        "multirotor scaling: models/multirotor_ntb5.mo, {horizon} s simulated per run, \
         {repeats} interleaved repeats, medians"
    );
    let mut shapes = vec![vec![Shape::default(); sizes.len()]; solvers.len()];
    let mut samples = vec![vec![Vec::new(); sizes.len()]; solvers.len()];
    for _ in 0..repeats {
        for (k, &n) in sizes.iter().enumerate() {
            for (s, &(_, choice)) in solvers.iter().enumerate() {
                let (shape, sample) = timed_sample(n, horizon, choice);
                shapes[s][k] = shape;
                samples[s][k].push(sample);
            }
        }
    }
    for (s, (label, _)) in solvers.iter().enumerate() {
        println!("\n{label}");
        println!(
            "{:>6} {:>9} {:>6} {:>6} {:>10} {:>10} {:>11} {:>22} {:>22}",
            "rotors",
            "unknowns",
            "steps",
            "Jacs",
            "µs/step",
            "CPU µs/st",
            "s per sim s",
            "ratio wall (min–max)",
            "ratio CPU (min–max)"
        );
        let base = sizes.iter().position(|&n| n == 1);
        for (k, &n) in sizes.iter().enumerate() {
            let Shape {
                unknowns,
                steps,
                jacobians,
            } = shapes[s][k];
            let runs = &samples[s][k];
            let wall = median(runs.iter().map(|r| r.wall).collect());
            let cpu = median(runs.iter().map(|r| r.cpu).collect());
            let ratio = |pick: fn(&Sample) -> f64| match base {
                Some(b) => {
                    let r: Vec<f64> = runs
                        .iter()
                        .zip(&samples[s][b])
                        .map(|(r, one)| pick(r) / (n as f64 * pick(one)))
                        .collect();
                    spread(r)
                }
                None => "-".to_string(),
            };
            println!(
                "{n:>6} {unknowns:>9} {steps:>6} {jacobians:>6} {:>10.1} {:>10.1} {:>11.3} {:>22} {:>22}",
                wall / steps as f64 * 1e6,
                cpu / steps as f64 * 1e6,
                wall / horizon,
                ratio(|r| r.wall),
                ratio(|r| r.cpu),
            );
        }
    }
}

/// `n` rotors run ⌈ROTOR_RUNS_PER_SAMPLE / n⌉ times to `horizon`: the shape of a run
/// and the mean time per run.
fn timed_sample(n: usize, horizon: f64, choice: LinearSolverChoice) -> (Shape, Sample) {
    let runs = ROTOR_RUNS_PER_SAMPLE.div_ceil(n);
    let systems: Vec<System> = (0..runs).map(|_| load(n)).collect();
    let mut shape = Shape {
        unknowns: systems[0].state_count() + systems[0].tear_count(),
        ..Shape::default()
    };
    let (wall0, cpu0) = (Instant::now(), thread_cpu_seconds());
    for system in systems {
        let mut options = solver_options(&system, 1e-6);
        options.linear_solver = choice;
        let mut sim = Simulation::new(system, 0.0, options).expect("starts");
        sim.advance_to(horizon).expect("runs");
        shape.steps = sim.stats().steps;
        shape.jacobians = sim.stats().jacobian_evaluations;
    }
    let sample = Sample {
        wall: wall0.elapsed().as_secs_f64() / runs as f64,
        cpu: (thread_cpu_seconds() - cpu0) / runs as f64,
    };
    (shape, sample)
}

fn load(n: usize) -> System {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/multirotor_ntb5.mo");
    let ov = [("n", n.to_string()), ("eRotor", "1e-6".to_string())].map(|(name, expr)| Override {
        name: name.to_string(),
        expr,
    });
    load_file(&path, &ov)
        .unwrap_or_else(|e| panic!("{e}"))
        .system
}

/// CPU time of the calling thread: unlike the wall time, it does not count the time
/// the thread waits for a core.
fn thread_cpu_seconds() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid timespec for the call to write into.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    if rc != 0 {
        return f64::NAN;
    }
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    }
}

/// "median (min–max)".
fn spread(v: Vec<f64>) -> String {
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    format!("{:.2} ({lo:.2}–{hi:.2})", median(v))
}
