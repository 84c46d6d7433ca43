//! Benchmark (not a test): what running an imported FMU in a host process costs.
//!
//! ```sh
//! cargo build --release
//! mkdir -p rig && cp tests/models/fmu_block/*.mo rig/
//! cargo run --release -- export tests/models/fmu_block/AmbRigController.mo -o rig/AmbRigController.fmu
//! cargo run --release --example fmu_isolation_bench -- \
//!     tests/data/fmus/reference-fmus/Feedthrough.fmu rig/AmbRigImportedMe.mo
//! ```
//!
//! (a) The Reference `Feedthrough` FMU as Co-Simulation, one Real input set, one
//! `fmi2DoStep` and one Real output read per communication step (three FMI calls),
//! 20,000 steps, in this process and isolated: time per step and the overhead of
//! isolation per step (median and best of 7 runs each, alternating).
//! (b) With a netlist that imports an FMU (the rig with its controller imported as Model
//! Exchange), the wall time of `load_file` + `Simulation::run` with the FMU in-process
//! and isolated, and their ratio (median and best of 5 each, alternating).
//!
//! The host is the `spindle` executable next to this example's directory (or
//! `$SPINDLE_EXE`).

use std::path::Path;
use std::time::{Duration, Instant};

use spindle::fmu_import::instance::with_default_isolation;
use spindle::fmu_import::isolate::{use_host_executable, HOST_EXE_ENV};
use spindle::fmu_import::{Instance, Isolation};
use spindle_components::Simulation;
use spindle_fmi::description::{Causality, VariableType};
use spindle_fmi::import::{Fmu, Interface};

const STEPS: usize = 20_000;

/// The median and the smallest of `runs` (sorted here).
fn median_and_best(runs: &mut [f64]) -> (f64, f64) {
    runs.sort_by(f64::total_cmp);
    (runs[runs.len() / 2], runs[0])
}

fn time(f: impl FnOnce()) -> f64 {
    let t = Instant::now();
    f();
    t.elapsed().as_secs_f64()
}

/// The first continuous Real input and the first Real output of the FMU.
fn real_input_and_output(fmu: &Fmu) -> (u32, u32) {
    let md = &fmu.description;
    let real = |c: Causality| {
        md.variables
            .iter()
            .find(|v| v.causality == c && matches!(v.ty, VariableType::Real { .. }))
            .map(|v| v.value_reference)
            .expect("a Real variable of that causality")
    };
    (real(Causality::Input), real(Causality::Output))
}

/// Seconds for `STEPS` communication steps of set input, step, get output.
fn feedthrough_steps(fmu: &Fmu, isolation: Isolation) -> f64 {
    let (u, y) = real_input_and_output(fmu);
    let s = Instance::new(fmu, "bench", Interface::CoSimulation, false, isolation)
        .expect("instantiate");
    // As `simulate FILE.fmu` and the Co-Simulation block do.
    s.read_after_steps(&[y]);
    s.setup_experiment(None, 0.0, None).unwrap();
    s.enter_initialization_mode().unwrap();
    s.exit_initialization_mode().unwrap();
    let h = 1e-3;
    let mut out = [0.0];
    let mut sum = 0.0;
    let seconds = time(|| {
        for k in 0..STEPS {
            let t = k as f64 * h;
            s.set_real(&[u], &[t]).unwrap();
            s.do_step(t, h).unwrap();
            s.get_real_into(&[y], &mut out).unwrap();
            sum += out[0];
        }
    });
    assert!(sum.is_finite());
    seconds
}

fn rig_run(model: &Path, isolation: Isolation) -> f64 {
    time(|| {
        let m = with_default_isolation(isolation, || spindle::model::load_file(model, &[]))
            .unwrap_or_else(|d| panic!("{d}"));
        let opts = spindle_components::solver_options(&m.system, m.experiment.tolerance);
        let (start, stop, interval) =
            (m.experiment.start, m.experiment.stop, m.experiment.interval);
        let mut sim = Simulation::new(m.system, start, opts).expect("starts");
        let ts = sim.run(stop, interval, None, None).expect("runs");
        assert!(!ts.time.is_empty());
    })
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 2 {
        eprintln!("usage: fmu_isolation_bench FEEDTHROUGH.fmu [MODEL.mo]");
        std::process::exit(2);
    }
    if std::env::var_os(HOST_EXE_ENV).is_none() {
        let exe = std::env::current_exe().expect("this executable");
        let spindle = exe
            .parent()
            .and_then(Path::parent)
            .map(|d| d.join("spindle"))
            .expect("target/release");
        use_host_executable(spindle);
    }
    let isolated = Isolation::Process {
        call_timeout: Duration::from_secs(60),
    };
    let fmu = Fmu::load(Path::new(&args[1])).expect("load the FMU");
    let (mut inproc, mut iso) = (Vec::new(), Vec::new());
    for _ in 0..7 {
        inproc.push(feedthrough_steps(&fmu, Isolation::InProcess));
        iso.push(feedthrough_steps(&fmu, isolated));
    }
    let per = |s: f64| s / STEPS as f64 * 1e6;
    let (inproc, inproc_best) = median_and_best(&mut inproc);
    let (iso, iso_best) = median_and_best(&mut iso);
    println!(
        "Feedthrough (CS), {STEPS} steps of fmi2SetReal + fmi2DoStep + fmi2GetReal, median (best) of 7: \
         in-process {:.3} ({:.3}) µs/step, isolated {:.2} ({:.2}) µs/step; isolation costs {:.2} ({:.2}) µs per step \
         (one exchange with the host: fmi2SetReal goes with fmi2DoStep, fmi2GetReal comes back with it)",
        per(inproc),
        per(inproc_best),
        per(iso),
        per(iso_best),
        per(iso - inproc),
        per(iso_best - inproc_best),
    );
    if let Some(model) = args.get(2) {
        let model = Path::new(model);
        let (mut a, mut b) = (Vec::new(), Vec::new());
        for _ in 0..5 {
            a.push(rig_run(model, Isolation::InProcess));
            b.push(rig_run(model, isolated));
        }
        let (a, a_best) = median_and_best(&mut a);
        let (b, b_best) = median_and_best(&mut b);
        println!(
            "{}, median (best) of 5: in-process {a:.3} ({a_best:.3}) s, isolated {b:.3} ({b_best:.3}) s, ratio {:.2} ({:.2})",
            model.display(),
            b / a,
            b_best / a_best
        );
    }
}
