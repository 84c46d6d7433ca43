//! `spindle simulate FILE`: runs a model and writes its results as CSV (and a plot).

use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::time::{Duration, Instant};

use spindle_components::{Simulation, TimeSeries};

use super::CliError;
use crate::lang::numfmt::Num;
use crate::model::{load_file, Override};
use crate::plot::{self, Chart};
pub use crate::result_file::{write_atomically, write_csv};
pub use crate::variable_selection::{glob_match, select_variables, split_name_list};

#[derive(clap::Args, Debug)]
#[command(
    about = "Simulate a model and write its results as CSV (and optionally a plot)",
    after_help = "Examples:\n  spindle simulate models/first_order.mo --out result.csv --plot result.svg\n  spindle simulate models/mass_spring_damper.mo -p mass.m=2*lb --vars 'mass.*' --stop 5\n  spindle simulate controller.fmu --step 1e-3 --input in.csv -p k=2 --out result.csv\n  spindle simulate bouncing_ball.fmu --interface me --rtol 1e-8 --out result.csv\n  spindle simulate system.ssp --stop 2 --interval 1e-3 --out result.csv"
)]
pub struct SimulateArgs {
    /// Model file (.mo), an FMI 2.0 or 3.0 FMU (.fmu) to run on its own, or an SSP
    /// package (.ssp, or a bare .ssd next to its resources) run as a netlist of FMU blocks.
    pub file: PathBuf,
    /// Stop time in seconds (default: the model's experiment StopTime, else 1).
    #[arg(long, value_name = "T")]
    pub stop: Option<f64>,
    /// Start time in seconds (default: StartTime, else 0).
    #[arg(long, value_name = "T")]
    pub start: Option<f64>,
    /// Output interval in seconds (default: Interval, else (stop − start)/500). For an
    /// FMU: the communication step (Co-Simulation) or output interval (Model Exchange),
    /// default DefaultExperiment stepSize, else (stop − start)/500.
    #[arg(long, visible_alias = "step", value_name = "DT")]
    pub interval: Option<f64>,
    /// Relative tolerance of the integrator (default: Tolerance, else 1e-6).
    #[arg(long = "tol", visible_alias = "rtol", value_name = "RTOL")]
    pub tol: Option<f64>,
    /// FMU only: input signals from a CSV file in the FMI cross-check format (first
    /// column `time`; continuous Real inputs interpolated linearly, discrete ones held).
    #[arg(long, value_name = "FILE")]
    pub input: Option<PathBuf>,
    /// FMU only: which interface to run (default: Co-Simulation when the FMU has it).
    #[arg(long, value_enum, value_name = "cs|me")]
    pub interface: Option<FmuInterface>,
    /// FMU only: instantiate with loggingOn, so that the FMU sends its debug messages
    /// too (its warnings and errors are always shown).
    #[arg(long)]
    pub fmu_log: bool,
    #[command(flatten)]
    pub isolation: super::simulate_fmu::IsolationArgs,
    /// Override a parameter: dotted name = expression with units, e.g. `-p rotor.m=20*lb`
    /// or a model parameter `-p rpm=20000`. Repeatable.
    #[arg(short = 'p', long = "param", value_name = "NAME=VALUE")]
    pub params: Vec<String>,
    /// CSV result file (default: standard output, unless --plot is given).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Plot to FILE (.svg or .png): the variables chosen with --vars, else the model's
    /// top-level outputs (a model without outputs: every variable); one panel per unit.
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Variables to record, as glob patterns (`*`, `?`) separated by commas or given in
    /// repeated flags, e.g. `sensor*.y,rotor.x`; a comma inside brackets belongs to the
    /// name, so `--vars 'A[1,1]'` selects a matrix element (default: every variable).
    #[arg(long, value_name = "PATTERNS")]
    pub vars: Vec<String>,
    /// Units in the CSV: `none` (names only, as fmpy and OpenModelica write), `header`
    /// (`rotor.x [m]`) or `row` (a second line with the units).
    #[arg(
        long,
        value_enum,
        value_name = "none|header|row",
        default_value = "none"
    )]
    pub units: super::results::CsvUnits,
}

/// The FMI interface `spindle simulate FILE.fmu` runs.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum FmuInterface {
    /// Co-Simulation: the FMU's own solver, stepped by `fmi2DoStep`.
    Cs,
    /// Model Exchange: integrated by Spindle's BDF.
    Me,
}

pub(crate) fn check_positive(name: &str, v: Option<f64>) -> Result<(), CliError> {
    match v {
        Some(x) if !(x.is_finite() && x > 0.0) => Err(CliError::Usage(format!(
            "{name} must be a positive number, got {}",
            Num(x)
        ))),
        _ => Ok(()),
    }
}

pub fn run(a: SimulateArgs) -> Result<(), CliError> {
    if super::simulate_fmu::is_fmu(&a.file) {
        return super::simulate_fmu::run(a);
    }
    for (flag, given) in [
        ("--input", a.input.is_some()),
        ("--interface", a.interface.is_some()),
        ("--fmu-log", a.fmu_log),
    ] {
        if given {
            return Err(CliError::Usage(format!(
                "{flag} applies to FMUs (.fmu files) only"
            )));
        }
    }
    let overrides = a
        .params
        .iter()
        .map(|s| Override::parse(s).map_err(|e| CliError::Usage(format!("-p: {e}"))))
        .collect::<Result<Vec<_>, _>>()?;
    check_positive("--interval", a.interval)?;
    check_positive("--tol", a.tol)?;
    if let Some(path) = &a.plot {
        super::output::prepare_plot(path)?;
    }
    super::output::prepare_optional("--out", a.out.as_deref())?;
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
    let model = if crate::ssp::is_ssp(&a.file) {
        let run = crate::ssp::RunSettings {
            start: a.start,
            stop: a.stop,
            step: a.interval,
        };
        crate::ssp::load(&a.file, run, &overrides)
            .map_err(super::ssp::load_error)?
            .0
    } else {
        load_file(&a.file, &overrides)?
    };
    let exp = &model.experiment;
    let start = a.start.unwrap_or(exp.start);
    let stop = a.stop.unwrap_or(exp.stop);
    if stop <= start {
        return Err(CliError::Usage(format!(
            "the stop time ({} s) must be after the start time ({} s)",
            Num(stop),
            Num(start)
        )));
    }
    let interval = a.interval.unwrap_or(exp.interval);
    if (stop - start) / interval > 1e7 {
        return Err(CliError::Usage(format!(
            "an interval of {} s gives more than 10^7 output rows from {} s to {} s; use a longer --interval",
            Num(interval),
            Num(start),
            Num(stop)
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
    let output_names: Vec<String> = model
        .system
        .outputs()
        .iter()
        .map(|v| v.name.clone())
        .collect();
    let description_of: std::collections::HashMap<String, String> = model
        .system
        .variables()
        .iter()
        .map(|v| (v.name.clone(), v.description.clone()))
        .collect();
    let unit_of: std::collections::HashMap<&str, String> = names
        .iter()
        .map(String::as_str)
        .zip(units.iter().cloned())
        .collect();

    let options = spindle_components::solver_options(&model.system, rtol);
    let mut sim = Simulation::new(model.system, start, options).map_err(|e| {
        CliError::Model(format!(
            "error: simulation of {} failed to start: {e}",
            model.name
        ))
    })?;
    super::interrupt::install();
    sim.stop_when(&super::interrupt::REQUESTED);
    if has_co_simulation_blocks(sim.system()) {
        // Their communication points are time events; the rows belong on the output grid.
        sim.record_event_samples(false);
    }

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
            // Four significant digits keep the bar steady; `Num` keeps them short.
            let shown = format!("{t:.3e}").parse().unwrap_or(t);
            b.set_message(Num(shown).to_string());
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
        "simulated {} from {} s to {} s in {:.3} s: {} steps, {} residual evaluations, {} Jacobians, {} LU factorisations, {} error-test failures, {} Newton failures",
        model.name,
        Num(start),
        Num(sim.t().min(stop)),
        wall.elapsed().as_secs_f64(),
        st.steps,
        st.rhs_evaluations,
        st.jacobian_evaluations,
        st.lu_factorizations,
        st.error_test_failures,
        st.newton_failures
    );

    let stopped_at = sim.t();
    let unit_of_column = |k: usize| {
        unit_of
            .get(ts.names[k].as_str())
            .cloned()
            .unwrap_or_default()
    };
    write_result_table(&a, &ts, &unit_of_column)?;
    if super::interrupt::requested() {
        return Err(CliError::Interrupted(format!(
            "interrupted at t = {} s; wrote {} rows{}",
            Num(stopped_at.min(stop)),
            ts.time.len(),
            a.out
                .as_ref()
                .map(|p| format!(" to {} (no plot)", p.display()))
                .unwrap_or_default()
        )));
    }
    if let Some(path) = &a.plot {
        let columns = plotted_columns(&ts.names, &output_names, !a.vars.is_empty());
        let mut charts = charts_by_unit(
            &title_of(&model.name, &model.description),
            &ts,
            &columns,
            |k| {
                unit_of
                    .get(ts.names[k].as_str())
                    .map(String::as_str)
                    .unwrap_or("")
            },
        );
        name_panels(&mut charts, &ts, &columns, &description_of);
        plot::save_stacked(&charts, path).map_err(CliError::Model)?;
        let which = if !a.vars.is_empty() || columns.len() == ts.names.len() {
            String::new()
        } else {
            format!(
                " of {}: the model's outputs; --vars draws others",
                ts.names.len()
            )
        };
        eprintln!(
            "wrote {} ({} variables{which} in {} panel(s))",
            path.display(),
            columns.len(),
            charts.len()
        );
    }
    Ok(())
}

/// Whether a system holds imported Co-Simulation FMUs (`Fmi.CoSimulation` blocks).
fn has_co_simulation_blocks(system: &spindle_components::System) -> bool {
    system.instance_names().iter().any(|n| {
        system.block(n).map(|b| b.type_name()) == Some(crate::fmu_import::block::CO_SIMULATION)
    })
}

/// Which recorded columns go into the plot: what `--vars` chose, else the model's
/// top-level outputs when it has any (a rig has a hundred internal signals), else all
/// but the compiler's own (`$event1`, the held value of a relation).
pub(crate) fn plotted_columns(
    names: &[String],
    outputs: &[String],
    vars_given: bool,
) -> Vec<usize> {
    let outs: Vec<usize> = (0..names.len())
        .filter(|&k| outputs.contains(&names[k]))
        .collect();
    if vars_given {
        (0..names.len()).collect()
    } else if outs.is_empty() {
        (0..names.len())
            .filter(|&k| !names[k].contains('$'))
            .collect()
    } else {
        outs
    }
}

/// A chart title: the model name and the first sentence of its description's first
/// line, whole (the renderer wraps it).
pub(crate) fn title_of(name: &str, description: &str) -> String {
    let line = description.lines().next().unwrap_or("").trim();
    // A sentence ends at a full stop followed by a capital (`fig. 3.1` does not end one).
    let end = line
        .match_indices(". ")
        .find(|(i, _)| line[i + 2..].starts_with(|c: char| c.is_uppercase()))
        .map_or(line.len(), |(i, _)| i + 1);
    let first = &line[..end];
    if first.is_empty() {
        name.to_string()
    } else {
        format!("{name}: {first}")
    }
}

/// One panel per unit, so that volts and amperes each get an axis of their own; long
/// series are thinned to their envelope (a 0.2 s run at 10 µs is 20,000 points).
pub(crate) fn charts_by_unit<'a>(
    title: &str,
    ts: &TimeSeries,
    columns: &[usize],
    unit: impl Fn(usize) -> &'a str,
) -> Vec<Chart> {
    const BUCKETS: usize = 1000;
    let mut units: Vec<&str> = Vec::new();
    for &k in columns {
        if !units.contains(&unit(k)) {
            units.push(unit(k));
        }
    }
    units
        .iter()
        .enumerate()
        .map(|(panel, u)| {
            let y_label = match *u {
                "" | "1" => "value (1)".to_string(),
                u => format!("value ({u})"),
            };
            let panel_title = if panel == 0 {
                title.to_string()
            } else {
                String::new()
            };
            let mut chart = Chart::new(&panel_title, "time (s)", &y_label);
            for &k in columns.iter().filter(|&&k| unit(k) == *u) {
                let pts: Vec<(f64, f64)> = ts
                    .time
                    .iter()
                    .copied()
                    .zip(ts.columns[k].iter().copied())
                    .collect();
                chart = chart.series(&ts.names[k], plot::envelope(&pts, BUCKETS));
            }
            chart
        })
        .collect()
}

/// Each panel's y label names what its series have in common — their description when
/// they share one (`sensor position`), else "value" — and its unit with an SI prefix,
/// the series scaled to it (`sensor position (µm)` rather than `value (m)` with ticks
/// of 2.0e-6).
pub(crate) fn name_panels(
    charts: &mut [Chart],
    ts: &TimeSeries,
    columns: &[usize],
    description_of: &std::collections::HashMap<String, String>,
) {
    for chart in charts.iter_mut() {
        let unit = chart
            .y
            .label
            .strip_prefix("value (")
            .and_then(|l| l.strip_suffix(')'))
            .unwrap_or("1")
            .to_string();
        let descriptions: Vec<&str> = chart
            .series
            .iter()
            .filter_map(|s| {
                columns
                    .iter()
                    .find(|&&k| ts.names[k] == s.name)
                    .and_then(|&k| description_of.get(&ts.names[k]))
                    .map(String::as_str)
            })
            .collect();
        let what = match descriptions.first() {
            Some(d) if !d.is_empty() && descriptions.iter().all(|x| x == d) => {
                element_names(d).0.to_string()
            }
            _ => "value".to_string(),
        };
        for series in chart.series.iter_mut() {
            let named = description_of
                .get(&series.name)
                .and_then(|d| element_label(&series.name, d));
            if let Some(label) = named {
                series.name = label;
            }
        }
        let largest = chart
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.1.abs()))
            .filter(|v| v.is_finite())
            .fold(0.0f64, f64::max);
        let (factor, prefix) = super::quantity::unit_prefix(largest, &unit);
        if factor != 1.0 {
            for s in chart.series.iter_mut() {
                for p in s.points.iter_mut() {
                    p.1 /= factor;
                }
            }
        }
        chart.y.label = if unit == "1" {
            what
        } else {
            format!("{what} ({prefix}{unit})")
        };
    }
}

/// A description that ends in the names of a vector's elements (two or more), `sensor position [yA,
/// yB, zA, zB]`: the text before the list, and the names.
fn element_names(description: &str) -> (&str, Vec<&str>) {
    let d = description.trim_end();
    let listed = d.strip_suffix(']').and_then(|head| {
        head.rfind('[')
            .map(|open| (&head[..open], &head[open + 1..]))
    });
    match listed {
        Some((text, list)) if !list.is_empty() => {
            let names: Vec<&str> = list.split(',').map(str::trim).collect();
            // A list of two or more plain names (`[mm]` is a unit, not a list).
            let plain = names.len() >= 2
                && names
                    .iter()
                    .all(|n| !n.is_empty() && n.chars().all(|c| c.is_alphanumeric() || c == '_'));
            if plain {
                (text.trim_end(), names)
            } else {
                (d, Vec::new())
            }
        }
        _ => (d, Vec::new()),
    }
}

/// The legend entry of a vector element whose description names the elements:
/// `sensorPosition[1] (yA)`.
fn element_label(column: &str, description: &str) -> Option<String> {
    let index: usize = column
        .strip_suffix(']')
        .and_then(|c| c.rsplit_once('['))
        .and_then(|(_, k)| k.parse().ok())?;
    let (_, names) = element_names(description);
    let name = names.get(index.checked_sub(1)?)?;
    Some(format!("{column} ({name})"))
}

/// The result CSV: to `--out` (atomically), else to standard output unless only a plot
/// was asked for.
pub(crate) fn write_result_table(
    a: &SimulateArgs,
    ts: &spindle_components::TimeSeries,
    unit: &dyn Fn(usize) -> String,
) -> Result<(), CliError> {
    let write = |w: &mut dyn Write| super::results::write_csv_with_units(w, ts, a.units, unit);
    match &a.out {
        Some(path) => {
            write_atomically(path, write).map_err(CliError::Model)?;
            eprintln!(
                "wrote {} ({} rows, {} variables)",
                path.display(),
                ts.time.len(),
                ts.names.len()
            );
        }
        None if a.plot.is_none() => {
            let stdout = std::io::stdout();
            write(&mut stdout.lock())
                .map_err(|e| CliError::Model(format!("cannot write results: {e}")))?;
        }
        None => {}
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plot_prefers_outputs_and_splits_by_unit() {
        let names: Vec<String> = ["rotor.y", "sensor.v", "y", "i"].map(String::from).to_vec();
        let outputs: Vec<String> = ["y", "i"].map(String::from).to_vec();
        assert_eq!(plotted_columns(&names, &outputs, false), vec![2, 3]);
        assert_eq!(plotted_columns(&names, &outputs, true), vec![0, 1, 2, 3]);
        assert_eq!(plotted_columns(&names, &[], false), vec![0, 1, 2, 3]);
        let with_event: Vec<String> = ["ball.h", "ball.$event1"].map(String::from).to_vec();
        assert_eq!(plotted_columns(&with_event, &[], false), vec![0]);
        assert_eq!(plotted_columns(&with_event, &[], true), vec![0, 1]);
        let ts = TimeSeries {
            names: names.clone(),
            time: vec![0.0, 1.0],
            columns: vec![vec![0.0; 2]; 4],
            ..Default::default()
        };
        let unit = |k: usize| ["m", "V", "V", "A"][k];
        let charts = charts_by_unit("t", &ts, &[0, 1, 2, 3], unit);
        assert_eq!(charts.len(), 3);
        assert_eq!(charts[1].series.len(), 2, "both volt signals share a panel");
        assert_eq!(charts[1].y.label, "value (V)");
    }

    #[test]
    fn panels_are_named_and_scaled_to_an_si_prefix() {
        let names: Vec<String> = ["p[1]", "p[2]", "i"].map(String::from).to_vec();
        let ts = TimeSeries {
            names: names.clone(),
            time: vec![0.0, 1.0],
            columns: vec![vec![0.0, 2e-6], vec![-1e-6, 1e-6], vec![0.5, 1.5]],
            ..Default::default()
        };
        let unit = |k: usize| ["m", "m", "A"][k];
        let mut charts = charts_by_unit("t", &ts, &[0, 1, 2], unit);
        let described: std::collections::HashMap<String, String> = [
            ("p[1]", "sensor position"),
            ("p[2]", "sensor position"),
            ("i", "coil current"),
        ]
        .map(|(n, d)| (n.to_string(), d.to_string()))
        .into_iter()
        .collect();
        name_panels(&mut charts, &ts, &[0, 1, 2], &described);
        assert_eq!(charts[0].y.label, "sensor position (µm)");
        assert_eq!(charts[0].series[0].points[1].1, 2.0);
        assert_eq!(charts[1].y.label, "coil current (A)");
        assert_eq!(charts[1].series[0].points[1].1, 1.5);
    }

    #[test]
    fn vector_elements_take_the_names_their_description_gives() {
        let names: Vec<String> = ["p[1]", "p[2]", "q[1]"].map(String::from).to_vec();
        let ts = TimeSeries {
            names: names.clone(),
            time: vec![0.0, 1.0],
            columns: vec![vec![0.0, 2e-6], vec![-1e-6, 1e-6], vec![0.0, 1e-6]],
            ..Default::default()
        };
        let mut charts = charts_by_unit("t", &ts, &[0, 1, 2], |_| "m");
        let d = "sensor position [yA, yB, zA, zB]";
        let described: std::collections::HashMap<String, String> =
            [("p[1]", d), ("p[2]", d), ("q[1]", "a gap [mm]")]
                .map(|(n, d)| (n.to_string(), d.to_string()))
                .into_iter()
                .collect();
        name_panels(&mut charts, &ts, &[0, 1], &described);
        let legend: Vec<&str> = charts[0].series.iter().map(|s| s.name.as_str()).collect();
        assert_eq!(legend, ["p[1] (yA)", "p[2] (yB)", "q[1]"]);
        assert_eq!(
            element_names(d),
            ("sensor position", vec!["yA", "yB", "zA", "zB"])
        );
        assert_eq!(element_label("p[5]", d), None);
        assert_eq!(element_label("p", d), None);
        assert_eq!(element_names("gain [1/s]").1, Vec::<&str>::new());
    }

    #[test]
    fn titles_take_the_first_line_of_the_description_whole() {
        assert_eq!(title_of("Lag", "a lag\nmore words"), "Lag: a lag");
        assert_eq!(title_of("Rig", "rig (fig. 3.1)"), "Rig: rig (fig. 3.1)");
        let long = "word ".repeat(60);
        assert_eq!(
            title_of("AmbRig", &long),
            format!("AmbRig: {}", long.trim())
        );
        assert_eq!(title_of("M", ""), "M");
        assert_eq!(
            title_of(
                "Rig",
                "Rig (fig. 3.1): rotor on bearings. Variants by parameter."
            ),
            "Rig: Rig (fig. 3.1): rotor on bearings."
        );
    }
}
