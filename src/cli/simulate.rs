//! `spindle simulate FILE`: runs a model and writes its results as CSV (and a plot).

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use spindle_components::Simulation;
use spindle_solver::Options;

use super::CliError;
use crate::model::{load_file, Override};
use crate::plot::LineChart;

#[derive(clap::Args, Debug)]
#[command(
    about = "Simulate a model and write its results as CSV (and optionally a plot)",
    after_help = "Examples:\n  spindle simulate models/first_order.mo --out result.csv --plot result.svg\n  spindle simulate models/mass_spring_damper.mo -p mass.m=2*lb --vars 'mass.*' --stop 5"
)]
pub struct SimulateArgs {
    /// Model file (.mo).
    pub file: PathBuf,
    /// Stop time in seconds (default: the model's experiment StopTime, else 1).
    #[arg(long, value_name = "T")]
    pub stop: Option<f64>,
    /// Start time in seconds (default: StartTime, else 0).
    #[arg(long, value_name = "T")]
    pub start: Option<f64>,
    /// Output interval in seconds (default: Interval, else (stop − start)/500).
    #[arg(long, value_name = "DT")]
    pub interval: Option<f64>,
    /// Relative tolerance of the integrator (default: Tolerance, else 1e-6).
    #[arg(long = "tol", value_name = "RTOL")]
    pub tol: Option<f64>,
    /// Override a parameter: dotted name = expression with units, e.g. `-p rotor.m=20*lb`
    /// or a model parameter `-p rpm=20000`. Repeatable.
    #[arg(short = 'p', long = "param", value_name = "NAME=VALUE")]
    pub params: Vec<String>,
    /// CSV result file (default: standard output, unless --plot is given).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Plot the selected variables to FILE (.svg or .png).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Variables to record, as comma-separated glob patterns (`*`, `?`), e.g.
    /// `sensor*.y,rotor.x` (default: every variable).
    #[arg(long, value_name = "PATTERNS", value_delimiter = ',')]
    pub vars: Vec<String>,
}

/// `*` matches any run of characters, `?` one character; everything else literally.
pub fn glob_match(pattern: &str, name: &str) -> bool {
    let p: Vec<char> = pattern.chars().collect();
    let n: Vec<char> = name.chars().collect();
    let (mut pi, mut ni) = (0, 0);
    let mut star: Option<(usize, usize)> = None;
    while ni < n.len() {
        if pi < p.len() && (p[pi] == '?' || p[pi] == n[ni]) {
            pi += 1;
            ni += 1;
        } else if pi < p.len() && p[pi] == '*' {
            star = Some((pi, ni));
            pi += 1;
        } else if let Some((sp, sn)) = star {
            pi = sp + 1;
            ni = sn + 1;
            star = Some((sp, sn + 1));
        } else {
            return false;
        }
    }
    while pi < p.len() && p[pi] == '*' {
        pi += 1;
    }
    pi == p.len()
}

/// Indices of the variables selected by `patterns` (all when empty), in variable order.
pub fn select_variables(names: &[String], patterns: &[String]) -> Result<Vec<usize>, String> {
    let patterns: Vec<&str> = patterns
        .iter()
        .map(|p| p.trim())
        .filter(|p| !p.is_empty())
        .collect();
    if patterns.is_empty() {
        return Ok((0..names.len()).collect());
    }
    for p in &patterns {
        if !names.iter().any(|n| glob_match(p, n)) {
            let help = crate::lang::suggest::did_you_mean(p, names.iter().map(String::as_str))
                .map(|h| format!(" ({h})"))
                .unwrap_or_default();
            return Err(format!(
                "--vars: `{p}` matches no variable{help}; `spindle check` lists them"
            ));
        }
    }
    Ok((0..names.len())
        .filter(|&i| patterns.iter().any(|p| glob_match(p, &names[i])))
        .collect())
}

/// Writes `contents` through a temporary file in the same directory, renamed into
/// place only when complete: a failure never leaves a truncated `path` behind.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), String> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let file_name = path
        .file_name()
        .map(|f| f.to_string_lossy().to_string())
        .ok_or_else(|| format!("{}: not a file name", path.display()))?;
    let tmp = dir.join(format!(".{file_name}.{}.tmp", std::process::id()));
    let result = (|| -> std::io::Result<()> {
        let f = std::fs::File::create(&tmp)?;
        let mut w = std::io::BufWriter::new(f);
        write(&mut w)?;
        let f = w.into_inner().map_err(|e| e.into_error())?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(format!("cannot write {}: {e}", path.display()));
    }
    Ok(())
}

fn write_csv(w: &mut dyn Write, ts: &spindle_components::TimeSeries) -> std::io::Result<()> {
    write!(w, "time")?;
    for n in &ts.names {
        write!(w, ",{n}")?;
    }
    writeln!(w)?;
    for (i, t) in ts.time.iter().enumerate() {
        write!(w, "{t}")?;
        for c in &ts.columns {
            write!(w, ",{}", c.get(i).copied().unwrap_or(f64::NAN))?;
        }
        writeln!(w)?;
    }
    Ok(())
}

fn check_positive(name: &str, v: Option<f64>) -> Result<(), CliError> {
    match v {
        Some(x) if !(x.is_finite() && x > 0.0) => Err(CliError::Usage(format!(
            "{name} must be a positive number, got {x}"
        ))),
        _ => Ok(()),
    }
}

pub fn run(a: SimulateArgs) -> Result<(), CliError> {
    let overrides = a
        .params
        .iter()
        .map(|s| Override::parse(s).map_err(|e| CliError::Usage(format!("-p: {e}"))))
        .collect::<Result<Vec<_>, _>>()?;
    check_positive("--interval", a.interval)?;
    check_positive("--tol", a.tol)?;
    for (n, v) in [("--start", a.start), ("--stop", a.stop)] {
        if let Some(x) = v {
            if !x.is_finite() {
                return Err(CliError::Usage(format!("{n} must be a finite number")));
            }
        }
    }
    if !a.file.exists() {
        return Err(CliError::Usage(format!(
            "{}: no such file",
            a.file.display()
        )));
    }
    let model = load_file(&a.file, &overrides)?;
    let exp = &model.experiment;
    let start = a.start.unwrap_or(exp.start);
    let stop = a.stop.unwrap_or(exp.stop);
    if stop <= start {
        return Err(CliError::Usage(format!(
            "the stop time ({stop}) must be after the start time ({start})"
        )));
    }
    let interval = a.interval.unwrap_or(exp.interval);
    if (stop - start) / interval > 1e7 {
        return Err(CliError::Usage(format!(
            "an interval of {interval} s gives more than 10^7 output rows from {start} s to {stop} s; use --interval"
        )));
    }
    let rtol = a.tol.unwrap_or(exp.tolerance);

    let names: Vec<String> = model
        .system
        .variables()
        .iter()
        .map(|v| v.name.clone())
        .collect();
    let units: Vec<String> = model
        .system
        .variables()
        .iter()
        .map(|v| v.unit.clone())
        .collect();
    let selected = select_variables(&names, &a.vars).map_err(CliError::Usage)?;

    let options = Options {
        rtol,
        ..Options::default()
    };
    let mut sim = Simulation::new(model.system, start, options).map_err(|e| {
        CliError::Model(format!(
            "error: simulation of {} failed to start: {e}",
            model.name
        ))
    })?;

    let wall = Instant::now();
    let interactive = std::io::stderr().is_terminal();
    let mut bar: Option<indicatif::ProgressBar> = None;
    let mut progress = |t: f64| {
        if !interactive {
            return;
        }
        if bar.is_none() && wall.elapsed() > Duration::from_secs(1) {
            let b = indicatif::ProgressBar::new(1000);
            b.set_style(
                indicatif::ProgressStyle::with_template(
                    "{bar:40} {percent:>3}% t = {msg} s  eta {eta}",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            bar = Some(b);
        }
        if let Some(b) = &bar {
            b.set_position((((t - start) / (stop - start)).clamp(0.0, 1.0) * 1000.0) as u64);
            b.set_message(format!("{t:.4}"));
        }
    };
    let result = sim.run(stop, interval, Some(&selected), Some(&mut progress));
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let ts = result.map_err(|e| {
        CliError::Model(format!(
            "error: simulation of {} failed: {e}\n(no result file was written)",
            model.name
        ))
    })?;
    let st = sim.stats();
    eprintln!(
        "simulated {} from {start} s to {stop} s in {:.3} s: {} steps, {} residual evaluations, {} Jacobians, {} LU factorisations, {} error-test failures, {} Newton failures",
        model.name,
        wall.elapsed().as_secs_f64(),
        st.steps,
        st.rhs_evaluations,
        st.jacobian_evaluations,
        st.lu_factorizations,
        st.error_test_failures,
        st.newton_failures
    );

    match &a.out {
        Some(path) => {
            write_atomically(path, |w| write_csv(w, &ts)).map_err(CliError::Model)?;
            eprintln!(
                "wrote {} ({} rows, {} variables)",
                path.display(),
                ts.time.len(),
                ts.names.len()
            );
        }
        None if a.plot.is_none() => {
            let stdout = std::io::stdout();
            let mut lock = stdout.lock();
            write_csv(&mut lock, &ts)
                .map_err(|e| CliError::Model(format!("cannot write results: {e}")))?;
        }
        None => {}
    }
    if let Some(path) = &a.plot {
        let mut sel_units: Vec<&str> = selected.iter().map(|&i| units[i].as_str()).collect();
        sel_units.dedup();
        let y_label = match sel_units.as_slice() {
            [u] if !u.is_empty() && *u != "1" => format!("value ({u})"),
            _ => "value (SI units)".to_string(),
        };
        let mut chart = LineChart::new(
            &if model.description.is_empty() {
                model.name.clone()
            } else {
                format!("{}: {}", model.name, model.description)
            },
            "time (s)",
            &y_label,
        );
        for (k, name) in ts.names.iter().enumerate() {
            let pts = ts
                .time
                .iter()
                .copied()
                .zip(ts.columns[k].iter().copied())
                .collect();
            chart = chart.series(name, pts);
        }
        chart.save(path).map_err(CliError::Model)?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn globs() {
        assert!(glob_match("sensor*.y", "sensor[1].y"));
        assert!(glob_match("*", "anything"));
        assert!(glob_match("a?c", "abc"));
        assert!(!glob_match("sensor*.y", "sensor[1].x"));
        assert!(!glob_match("lag.y", "lag.y2"));
        let names: Vec<String> = ["lag.y", "lag.x", "step.y"].map(String::from).to_vec();
        assert_eq!(
            select_variables(&names, &["*.y".into()]).unwrap(),
            vec![0, 2]
        );
        assert!(select_variables(&names, &["lgg.y".into()])
            .unwrap_err()
            .contains("lag.y"));
    }

    #[test]
    fn atomic_write_leaves_nothing_on_failure() {
        let dir = std::env::temp_dir().join(format!("spindle-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("r.csv");
        let e = write_atomically(&p, |w| {
            w.write_all(b"time,x\n")?;
            Err(std::io::Error::other("disk full"))
        });
        assert!(e.is_err());
        assert!(!p.exists());
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
        write_atomically(&p, |w| w.write_all(b"ok\n")).unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "ok\n");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
