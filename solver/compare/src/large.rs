//! `--large`: the 1-D Brusselator (`problems::Bruss`, α = 0.02, t ∈ [0, 10]) at 600,
//! 6,000 and 60,000 unknowns, Spindle's sparse path against SUNDIALS IDA with KLU
//! (`sundials/brusselator_ida.c`), both with the analytic sparse Jacobian and the same
//! scalar tolerances (atol = rtol).
//!
//! Every (solver, size, rtol) runs in a child process of this binary, so that its peak
//! resident set (`VmHWM` of `/proc/self/status`) is its own; the child times `--reps`
//! complete solves (construction to t_end) and writes y(t_end) to a file, from which
//! the parent computes the error against a reference solution of the same size
//! (Spindle at rtol = atol = 1e-10; IDA at the same tolerances is shown beside it as a
//! check of the reference).

use crate::median;
use crate::problems::{bruss_y0, Bruss};
use spindle_solver::{Bdf, LinearSolverChoice, Options, StepOutcome, Tolerance};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

const ALPHA: f64 = 0.02;
const T_END: f64 = 10.0;
const REFERENCE_RTOL: f64 = 1e-10;

/// What one child reports.
struct ChildRun {
    steps: usize,
    jac: usize,
    lu: usize,
    fevals: usize,
    seconds: f64,
    peak_rss_kib: usize,
    y: Vec<f64>,
}

/// Counters of one solve, whichever solver.
struct Solve {
    y: Vec<f64>,
    steps: usize,
    jac: usize,
    lu: usize,
    fevals: usize,
}

fn spindle_solve(points: usize, rtol: f64) -> Result<Solve, String> {
    let options = Options {
        rtol,
        atol: Tolerance::Scalar(rtol),
        linear_solver: LinearSolverChoice::Sparse,
        ..Default::default()
    };
    let system = Bruss {
        n: points,
        alpha: ALPHA,
    };
    let mut bdf = Bdf::new(system, 0.0, &bruss_y0(points), options).map_err(|e| e.to_string())?;
    match bdf.advance_to(T_END).map_err(|e| e.to_string())? {
        StepOutcome::Reached => {}
        other => return Err(format!("stopped early: {other:?}")),
    }
    let s = bdf.stats();
    Ok(Solve {
        y: bdf.y().to_vec(),
        steps: s.steps,
        jac: s.jacobian_evaluations,
        lu: s.lu_factorizations,
        fevals: s.rhs_evaluations,
    })
}

#[cfg(have_ida)]
mod ida {
    extern "C" {
        fn bruss_ida_solve(
            n: std::ffi::c_long,
            alpha: f64,
            rtol: f64,
            atol: f64,
            t_end: f64,
            y_inout: *mut f64,
            stats: *mut std::ffi::c_long,
        ) -> std::ffi::c_int;
    }

    pub fn solve(points: usize, rtol: f64) -> Result<super::Solve, String> {
        let mut y = super::bruss_y0(points);
        let mut stats = [0 as std::ffi::c_long; 6];
        // SAFETY: y has 2·points entries and stats 6, as the harness requires.
        let flag = unsafe {
            bruss_ida_solve(
                points as std::ffi::c_long,
                super::ALPHA,
                rtol,
                rtol,
                super::T_END,
                y.as_mut_ptr(),
                stats.as_mut_ptr(),
            )
        };
        if flag != 0 {
            return Err(format!("IDA failed with return code {flag}"));
        }
        Ok(super::Solve {
            y,
            steps: stats[0] as usize,
            fevals: stats[1] as usize,
            jac: stats[2] as usize,
            lu: stats[3] as usize,
        })
    }
}

#[cfg(not(have_ida))]
mod ida {
    pub fn solve(_points: usize, _rtol: f64) -> Result<super::Solve, String> {
        Err(super::IDA_MISSING.into())
    }
}

const IDA_MISSING: &str = "this build has no SUNDIALS IDA: install libsundials-dev (see \
     solver/compare/README.md) and rebuild, or pass --no-ida";

fn peak_rss_kib() -> usize {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|v| v.parse().ok())
        })
        .unwrap_or(0)
}

/// The child: `--large-child SOLVER POINTS RTOL REPS OUT`.
pub fn child(args: &[String]) -> Result<(), String> {
    let [solver, points, rtol, reps, out] = args else {
        return Err("usage: --large-child spindle|ida|none POINTS RTOL REPS OUT".into());
    };
    let points: usize = points.parse().map_err(|_| "POINTS: not an integer")?;
    let rtol: f64 = rtol.parse().map_err(|_| "RTOL: not a number")?;
    let reps: usize = reps.parse().map_err(|_| "REPS: not an integer")?;
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..reps.max(1) {
        let t0 = Instant::now();
        let solve = match solver.as_str() {
            "spindle" => spindle_solve(points, rtol)?,
            "ida" => ida::solve(points, rtol)?,
            // the process alone: the baseline of the peak RSS
            "none" => Solve {
                y: vec![],
                steps: 0,
                jac: 0,
                lu: 0,
                fevals: 0,
            },
            other => return Err(format!("unknown solver `{other}`")),
        };
        times.push(t0.elapsed().as_secs_f64());
        last = Some(solve);
    }
    let s = last.ok_or("no run")?;
    let bytes: Vec<u8> = s.y.iter().flat_map(|v| v.to_le_bytes()).collect();
    std::fs::write(out, bytes).map_err(|e| format!("{out}: {e}"))?;
    println!(
        "steps={} jac={} lu={} fevals={} seconds={:e} peak_rss_kib={}",
        s.steps,
        s.jac,
        s.lu,
        s.fevals,
        median(times),
        peak_rss_kib()
    );
    Ok(())
}

fn run_child(solver: &str, points: usize, rtol: f64, reps: usize) -> Result<ChildRun, String> {
    let out: PathBuf = std::env::temp_dir().join(format!(
        "spindle-large-{}-{solver}-{points}-{rtol:e}.f64",
        std::process::id()
    ));
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let output = Command::new(exe)
        .arg("--large-child")
        .args([solver, &points.to_string(), &format!("{rtol:e}"), &reps.to_string()])
        .arg(&out)
        .output()
        .map_err(|e| e.to_string())?;
    if !output.status.success() {
        return Err(format!(
            "{solver} at {} unknowns, rtol {rtol:e}: {}",
            2 * points,
            String::from_utf8_lossy(&output.stderr).trim()
        ));
    }
    let text = String::from_utf8_lossy(&output.stdout);
    let field = |key: &str| -> Result<f64, String> {
        text.split_whitespace()
            .find_map(|kv| kv.strip_prefix(key)?.strip_prefix('='))
            .and_then(|v| v.parse().ok())
            .ok_or_else(|| format!("child output without {key}: {text}"))
    };
    let y = read_f64s(&out)?;
    let _ = std::fs::remove_file(&out);
    Ok(ChildRun {
        steps: field("steps")? as usize,
        jac: field("jac")? as usize,
        lu: field("lu")? as usize,
        fevals: field("fevals")? as usize,
        seconds: field("seconds")?,
        peak_rss_kib: field("peak_rss_kib")? as usize,
        y,
    })
}

fn read_f64s(path: &Path) -> Result<Vec<f64>, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(bytes
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
        .collect())
}

/// max |y − ref| and the RMS of y − ref.
fn errors(y: &[f64], reference: &[f64]) -> (f64, f64) {
    let d = y.iter().zip(reference).map(|(a, b)| (a - b).abs());
    let max = d.clone().fold(0.0, f64::max);
    let rms = (d.map(|e| e * e).sum::<f64>() / y.len().max(1) as f64).sqrt();
    (max, rms)
}

/// The parent: the table, one row per (size, rtol, solver).
pub fn run(reps: usize, with_ida: bool, rtols: &[f64], sizes: &[usize]) -> Result<(), String> {
    if with_ida && !cfg!(have_ida) {
        return Err(IDA_MISSING.into());
    }
    let base = run_child("none", 0, 1.0, 1)?;
    println!(
        "process without a solve: peak RSS {:.1} MiB",
        base.peak_rss_kib as f64 / 1024.0
    );
    println!("| unknowns | rtol = atol | solver | max err | rms err | steps | jac | lu | f evals | median time | peak RSS |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    let mut solvers = vec!["spindle"];
    if with_ida {
        solvers.push("ida");
    }
    for &points in sizes {
        let reference = run_child("spindle", points, REFERENCE_RTOL, 1)?;
        let mut rows = vec![(REFERENCE_RTOL, "spindle", 1, reference)];
        if with_ida {
            rows.push((
                REFERENCE_RTOL,
                "ida",
                1,
                run_child("ida", points, REFERENCE_RTOL, 1)?,
            ));
        }
        let reference_y = rows[0].3.y.clone();
        for &rtol in rtols {
            for &solver in &solvers {
                rows.push((rtol, solver, reps, run_child(solver, points, rtol, reps)?));
            }
        }
        for (rtol, solver, repeats, r) in &rows {
            let (max, rms) = errors(&r.y, &reference_y);
            let name = if *solver == "ida" {
                "IDA + KLU"
            } else {
                "Spindle"
            };
            let timing = if *repeats > 1 {
                format!("{:.1} ms", r.seconds * 1e3)
            } else {
                format!("{:.1} ms (1 run)", r.seconds * 1e3)
            };
            println!(
                "| {} | {rtol:.0e} | {name} | {} | {} | {} | {} | {} | {} | {timing} | {:.1} MiB |",
                2 * points,
                if *solver == "spindle" && *rtol == REFERENCE_RTOL {
                    "(reference)".to_string()
                } else {
                    format!("{max:.2e}")
                },
                if *solver == "spindle" && *rtol == REFERENCE_RTOL {
                    "".to_string()
                } else {
                    format!("{rms:.2e}")
                },
                r.steps,
                r.jac,
                r.lu,
                r.fevals,
                r.peak_rss_kib as f64 / 1024.0
            );
        }
    }
    Ok(())
}
