//! The rig's full acceptance report (`spindle report`): Campbell and unbalance response
//! over 0–60,000 rpm at 500 rpm steps (with the refinement around the peaks), the
//! sensitivity of four bearing loops at 2,000 frequencies, a 0.1 s time run and the
//! HTML. Prints the wall and CPU time of the whole and of its parts, median of N runs.
//!
//! `cargo run --release --example report_bench [RUNS]`

use std::path::Path;
use std::time::Instant;

use spindle::analysis::driver::Sweep;
use spindle::analysis::speed_grid;
use spindle::analysis::standards::acceptance::{evaluate, AcceptanceSpec};
use spindle::analysis::standards::sensitivity::{log_grid, open_loops};
use spindle::model::load_file;
use spindle::report::{html, ModelSummary};

fn cpu_seconds() -> f64 {
    // SAFETY: `rusage` is plain integers, for which all-zero bytes are a valid value.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: getrusage writes into the struct it is given, nothing else.
    unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) };
    let t = |v: libc::timeval| v.tv_sec as f64 + v.tv_usec as f64 * 1e-6;
    t(u.ru_utime) + t(u.ru_stime)
}

fn spec(loops: bool, time: f64) -> AcceptanceSpec {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/amb_rig.mo");
    AcceptanceSpec {
        sweep: Sweep {
            model: spindle::model::LazyModel::new(&file),
            overrides: vec![],
            param: "rpm".into(),
            values: speed_grid(0.0, 60_000.0, 500.0).unwrap(),
            threads: 0,
        },
        operating_rpm: (20_000.0, 50_000.0),
        probes: (1..=4).map(|k| format!("sensorPosition[{k}]")).collect(),
        orbits: vec![
            (
                "A".into(),
                "sensorPosition[1]".into(),
                "sensorPosition[3]".into(),
            ),
            (
                "B".into(),
                "sensorPosition[2]".into(),
                "sensorPosition[4]".into(),
            ),
        ],
        loops: if loops {
            vec!["pd[*].u".into()]
        } else {
            vec![]
        },
        freqs_hz: log_grid(1.0, 10_000.0, 2000).unwrap(),
        clearance: Some(0.009 * 0.0254),
        time_stop: time,
    }
}

/// Median wall and CPU seconds of `f` over `runs`.
fn time(runs: usize, mut f: impl FnMut()) -> (f64, f64) {
    let mut wall = Vec::new();
    let mut cpu = Vec::new();
    for _ in 0..runs {
        let (t0, c0) = (Instant::now(), cpu_seconds());
        f();
        wall.push(t0.elapsed().as_secs_f64());
        cpu.push(cpu_seconds() - c0);
    }
    wall.sort_by(f64::total_cmp);
    cpu.sort_by(f64::total_cmp);
    (wall[runs / 2], cpu[runs / 2])
}

fn main() {
    let runs: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(3)
        .max(1);
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/amb_rig.mo");
    println!(
        "rig acceptance report, median of {runs} runs, {} threads",
        std::thread::available_parallelism().map_or(1, |n| n.get())
    );
    let mut bytes = 0;
    let full = time(runs, || {
        let model = load_file(&file, &[]).unwrap();
        let summary = ModelSummary::of("models/amb_rig.mo", &model);
        let s = spec(true, 0.1);
        let acc = evaluate(&s, model).unwrap();
        bytes = html(&summary, &s, &acc).len();
    });
    let sweep_only = time(runs, || {
        let model = load_file(&file, &[]).unwrap();
        evaluate(&spec(false, 0.0), model).unwrap();
    });
    let sens = time(runs, || {
        let model = load_file(&file, &[]).unwrap();
        let loops: Vec<String> = (1..=4).map(|k| format!("pd[{k}].u")).collect();
        let ol = open_loops(model.system, 0.0, &loops).unwrap();
        ol.sensitivity(&log_grid(1.0, 10_000.0, 2000).unwrap())
            .unwrap();
    });
    let row =
        |name: &str, (w, c): (f64, f64)| println!("  {name:<58} wall {w:>7.3} s   CPU {c:>7.3} s");
    row("full report (all below, verdicts, HTML)", full);
    row(
        "Campbell + response, 121 speeds, peak refinement",
        sweep_only,
    );
    row("sensitivity, 4 loops × 2,000 frequencies", sens);
    println!("  HTML: {:.0} kB", bytes as f64 / 1e3);
}
