//! Benchmark (not a test): the cost of the FMU wrapper itself, without Python.
//!
//! ```sh
//! cargo run --release -- export models/amb_rig.mo -o /tmp/amb.fmu
//! cargo run --release --example fmu_bench -- models/amb_rig.mo /tmp/amb.fmu
//! ```
//!
//! For the model's default communication step and one 10× smaller, prints the best of 3
//! wall times of (a) the native run in this process (`model::load_file` +
//! `Simulation::run` recording the top-level outputs, as `spindle simulate --vars`
//! does minus the CSV), and (b) the FMU's binary driven through its C ABI
//! (libloading): instantiate, initialise, `fmi2DoStep` + `fmi2GetReal` of every
//! output at every communication point — what any master does, minus the master's own
//! overhead. With `exact`, the same with `SPINDLE_FMU_EXACT_STEPS=1` (an integrator stop
//! at every communication point).

use std::path::Path;
use std::time::Instant;

use spindle_components::Simulation;
use spindle_fmi::description::Causality;
use spindle_fmi::import::Fmu;

fn best(n: usize, mut f: impl FnMut()) -> f64 {
    (0..n)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 3 {
        eprintln!("usage: fmu_bench MODEL.mo MODEL.fmu");
        std::process::exit(2);
    }
    let (model_path, fmu_path) = (Path::new(&args[1]), Path::new(&args[2]));
    let dir = std::env::temp_dir().join(format!("spindle-fmu-bench-{}", std::process::id()));
    let fmu = Fmu::open(fmu_path, &dir).expect("open the FMU");
    let de = fmu
        .description
        .default_experiment
        .clone()
        .unwrap_or_default();
    let (t0, stop, dt0) = (
        de.start_time.unwrap_or(0.0),
        de.stop_time.unwrap(),
        de.step_size.unwrap(),
    );
    let outs: Vec<u32> = fmu
        .description
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Output)
        .map(|v| v.value_reference)
        .collect();
    let out_names: Vec<String> = fmu
        .description
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Output)
        .map(|v| v.name.clone())
        .collect();
    println!(
        "{}: {} outputs, stop {stop} s, default step {dt0} s",
        model_path.display(),
        outs.len()
    );
    println!(
        "{:>10} {:>8} {:>10} {:>10} {:>6} {:>10} {:>6}",
        "step", "points", "native s", "FMU s", "ratio", "exact s", "ratio"
    );
    for dt in [dt0, dt0 / 10.0] {
        let native = best(3, || {
            let m = spindle::model::load_file(model_path, &[]).expect("model loads");
            let idx: Vec<usize> = out_names
                .iter()
                .map(|n| {
                    m.system
                        .variables()
                        .iter()
                        .position(|v| &v.name == n)
                        .expect("output is a variable")
                })
                .collect();
            let opts = spindle_components::solver_options(&m.system, m.experiment.tolerance);
            let mut sim = Simulation::new(m.system, t0, opts).expect("starts");
            let ts = sim.run(stop, dt, Some(&idx), None).expect("runs");
            assert!(ts.time.len() as f64 >= (stop - t0) / dt);
        });
        let drive = || {
            let s = fmu.instantiate("bench", false).expect("instantiate");
            s.setup_experiment(None, t0, Some(stop)).unwrap();
            s.enter_initialization_mode().unwrap();
            s.exit_initialization_mode().unwrap();
            let n = ((stop - t0) / dt).round() as u64;
            let mut sum = 0.0;
            for k in 0..n {
                let t = t0 + k as f64 * dt;
                let next = t0 + (k + 1) as f64 * dt;
                s.do_step(t, next - t).unwrap();
                sum += s.get_real(&outs).unwrap()[0];
            }
            assert!(sum.is_finite());
        };
        let via_fmu = best(3, drive);
        // SAFETY: single-threaded benchmark, nothing else reads the environment meanwhile.
        unsafe { std::env::set_var("SPINDLE_FMU_EXACT_STEPS", "1") };
        let exact = best(1, drive);
        // SAFETY: as above.
        unsafe { std::env::remove_var("SPINDLE_FMU_EXACT_STEPS") };
        let n = ((stop - t0) / dt).round();
        println!(
            "{dt:>10.3e} {n:>8} {native:>10.3} {via_fmu:>10.3} {:>6.2} {exact:>10.3} {:>6.2}",
            via_fmu / native,
            exact / native
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
