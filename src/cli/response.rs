//! `spindle response`: steady-state synchronous (unbalance, runout) response vs speed.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::linearize::parse_overrides;
use super::CliError;
use crate::analysis::driver::Sweep;
use crate::analysis::harmonic::{orbit, HarmonicResult};
use crate::analysis::parse_speed_spec;
use crate::analysis::Plant;
use crate::plot::{Chart, LegendCorner};

#[derive(clap::Args, Debug)]
pub struct ResponseArgs {
    /// Model file (.mo).
    pub file: PathBuf,
    /// Speed sweep `PARAM=FROM:TO:STEP` over a top-level model parameter, in that
    /// parameter's units (e.g. `rpm=0:50000:250`); `FROM:TO:STEP` alone sweeps `rpm`.
    #[arg(long, value_name = "PARAM=FROM:TO:STEP")]
    pub speed: String,
    /// Variables whose synchronous amplitude and phase to report (comma-separated or
    /// repeated; a comma inside brackets belongs to the name), e.g.
    /// `--outputs coilA.i,coilB.i` or top-level outputs.
    #[arg(long)]
    pub outputs: Vec<String>,
    /// Orbit `NAME=Yvar:Zvar` (repeatable): semi-major axis ("orbit radius"), semi-minor
    /// axis and forward/backward components of the elliptic orbit of two variables.
    #[arg(long = "orbit", value_name = "NAME=Y:Z")]
    pub orbits: Vec<String>,
    /// Parameter override `NAME=EXPR` (repeatable).
    #[arg(short = 'p', long = "param", value_name = "NAME=EXPR")]
    pub params: Vec<String>,
    /// CSV file of amplitudes and phases.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Plot of amplitudes vs speed (log scale; .svg or .png); one file per unit when the
    /// chosen quantities have different units (`NAME_<unit>.svg`).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Spin-angle state driving the forcing (default: the only clock state).
    #[arg(long)]
    pub angle: Option<String>,
    /// Worker threads (0: all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
}

/// An orbit request.
#[derive(Clone, Debug)]
pub struct OrbitSpec {
    pub name: String,
    pub y: String,
    pub z: String,
}

pub fn parse_orbit(s: &str) -> Result<OrbitSpec, String> {
    let (name, rest) = s
        .split_once('=')
        .ok_or_else(|| format!("--orbit {s:?}: expected NAME=Yvar:Zvar"))?;
    let (y, z) = rest
        .split_once(':')
        .ok_or_else(|| format!("--orbit {s:?}: expected NAME=Yvar:Zvar"))?;
    if name.trim().is_empty() || y.trim().is_empty() || z.trim().is_empty() {
        return Err(format!("--orbit {s:?}: expected NAME=Yvar:Zvar"));
    }
    Ok(OrbitSpec {
        name: name.trim().into(),
        y: y.trim().into(),
        z: z.trim().into(),
    })
}

/// The nearest name when one is close (`coilCurent[1]` → `coilCurrent[1]`), else names
/// sharing its first or last segment, else the first few.
fn suggest(name: &str, names: &[String]) -> String {
    if let Some(near) = crate::lang::suggest::nearest(name, names.iter().map(String::as_str)) {
        return format!("did you mean `{near}`?");
    }
    let tail = name.rsplit('.').next().unwrap_or(name).to_ascii_lowercase();
    let head = name.split('.').next().unwrap_or(name).to_ascii_lowercase();
    let mut c: Vec<&String> = names
        .iter()
        .filter(|n| {
            let l = n.to_ascii_lowercase();
            l.contains(&tail) || l.starts_with(&head)
        })
        .take(12)
        .collect();
    if c.is_empty() {
        c = names.iter().take(12).collect();
    }
    let listed = c.iter().map(|s| s.as_str()).collect::<Vec<_>>().join(", ");
    format!("variables include {listed} (`spindle check` lists them all)")
}

/// One quantity of the report: name, unit, amplitude and phase (deg) per speed.
pub struct Quantity {
    pub name: String,
    pub unit: String,
    pub amplitude: Vec<f64>,
    pub phase_deg: Vec<f64>,
    /// Orbit extras: semi-minor, forward, backward.
    pub orbit: Option<[Vec<f64>; 3]>,
}

/// Collects the requested quantities from the sweep results.
pub fn quantities(
    results: &[HarmonicResult],
    outputs: &[String],
    orbits: &[OrbitSpec],
    units: &BTreeMap<String, String>,
) -> Result<Vec<Quantity>, String> {
    let names = &results[0].names;
    let idx = |n: &str| -> Result<usize, String> {
        names
            .iter()
            .position(|m| m == n)
            .ok_or_else(|| format!("no variable `{n}` in the model; {}", suggest(n, names)))
    };
    let mut q = Vec::new();
    for o in outputs {
        let k = idx(o)?;
        q.push(Quantity {
            name: o.clone(),
            unit: units.get(o).cloned().unwrap_or_default(),
            amplitude: results.iter().map(|r| r.phasors[k].norm()).collect(),
            phase_deg: results
                .iter()
                .map(|r| r.phasors[k].arg().to_degrees())
                .collect(),
            orbit: None,
        });
    }
    for o in orbits {
        let (ky, kz) = (idx(&o.y)?, idx(&o.z)?);
        let orb: Vec<_> = results
            .iter()
            .map(|r| orbit(r.phasors[ky], r.phasors[kz]))
            .collect();
        q.push(Quantity {
            name: o.name.clone(),
            unit: units.get(&o.y).cloned().unwrap_or_default(),
            amplitude: orb.iter().map(|x| x.major).collect(),
            phase_deg: results
                .iter()
                .map(|r| r.phasors[ky].arg().to_degrees())
                .collect(),
            orbit: Some([
                orb.iter().map(|x| x.minor).collect(),
                orb.iter().map(|x| x.forward).collect(),
                orb.iter().map(|x| x.backward).collect(),
            ]),
        });
    }
    Ok(q)
}

pub fn run(a: ResponseArgs) -> Result<(), CliError> {
    let overrides = parse_overrides(&a.params)?;
    if let Some(path) = &a.plot {
        super::output::prepare_plot(path)?;
    }
    super::output::prepare_optional("--out", a.out.as_deref())?;
    let (param, values) = parse_speed_spec(&a.speed, "rpm").map_err(CliError::Usage)?;
    let orbits: Vec<OrbitSpec> = a
        .orbits
        .iter()
        .map(|s| parse_orbit(s))
        .collect::<Result<_, _>>()
        .map_err(CliError::Usage)?;
    let outputs = super::simulate::split_name_list(&a.outputs);
    if outputs.is_empty() && orbits.is_empty() {
        return Err(CliError::Usage(
            "choose what to report with --outputs NAME[,NAME…] and/or --orbit NAME=Y:Z".into(),
        ));
    }
    let sweep = Sweep {
        model: crate::model::LazyModel::new(&a.file),
        overrides,
        param: param.clone(),
        values,
        threads: a.threads,
    };
    let unit = sweep
        .swept_parameter_unit()
        .map_err(CliError::Model)?
        .map_err(CliError::Usage)?;
    // Names and units of the variables, and an early check of the requested names.
    let first = sweep.load(sweep.values[0]).map_err(CliError::Model)?;
    let vnames = first.system.variable_names();
    let units: BTreeMap<String, String> = vnames
        .iter()
        .cloned()
        .zip(first.system.variable_units())
        .collect();
    for n in outputs
        .iter()
        .chain(orbits.iter().flat_map(|o| [&o.y, &o.z]))
    {
        if !vnames.contains(n) {
            return Err(CliError::Usage(format!(
                "no variable `{n}` in {}; {}",
                a.file.display(),
                suggest(n, &vnames)
            )));
        }
    }
    let model_name = first.name.clone();
    drop(first);
    let results = sweep
        .response(a.angle.as_deref())
        .map_err(CliError::Model)?;
    let q = quantities(&results, &outputs, &orbits, &units).map_err(CliError::Model)?;
    let speeds = &sweep.values;
    println!(
        "synchronous response: {param} = {} … {} {unit} ({} points), forcing by {}",
        speeds[0],
        speeds[speeds.len() - 1],
        speeds.len(),
        results
            .iter()
            .find(|r| !r.angle_state.is_empty())
            .map(|r| r.angle_state.as_str())
            .unwrap_or("(no spin)")
    );
    println!(
        "  quantity                      peak amplitude   at {param}      amplitude at {}",
        speeds[speeds.len() - 1]
    );
    for x in &q {
        let (kmax, amax) =
            x.amplitude.iter().enumerate().fold(
                (0, 0.0f64),
                |acc, (k, &v)| if v > acc.1 { (k, v) } else { acc },
            );
        println!(
            "  {:<28}  {:>12.4e} {:<3}  {:>10}  {:>12.4e} {}",
            x.name,
            amax,
            x.unit,
            speeds[kmax],
            x.amplitude.last().copied().unwrap_or(0.0),
            x.unit
        );
    }
    if let Some(out) = &a.out {
        std::fs::write(out, csv(&param, speeds, &results, &q))
            .map_err(|e| CliError::Model(format!("cannot write {}: {e}", out.display())))?;
        println!("wrote {}", out.display());
    }
    if let Some(plot) = &a.plot {
        let angle = results
            .iter()
            .find(|r| !r.angle_state.is_empty())
            .map_or("(no spin)", |r| r.angle_state.as_str());
        let forcing = Forcing {
            model: &model_name,
            angle,
            overrides: &sweep.overrides,
        };
        for (path, stacked) in charts(plot, &param, &unit, speeds, &q, &forcing) {
            crate::plot::save_stacked(&stacked, &path).map_err(CliError::Model)?;
            println!("wrote {}", path.display());
        }
    }
    Ok(())
}

pub fn csv(param: &str, speeds: &[f64], results: &[HarmonicResult], q: &[Quantity]) -> String {
    let mut s = String::new();
    let _ = write!(s, "{param},spin_rpm");
    for x in q {
        if x.orbit.is_some() {
            let n = &x.name;
            let _ = write!(
                s,
                ",{n}_major,{n}_minor,{n}_forward,{n}_backward,{n}_phase_deg"
            );
        } else {
            let _ = write!(s, ",{}_amp,{}_phase_deg", x.name, x.name);
        }
    }
    let _ = writeln!(s);
    for (i, sp) in speeds.iter().enumerate() {
        let _ = write!(
            s,
            "{sp},{:.4}",
            results[i].omega * 60.0 / (2.0 * std::f64::consts::PI)
        );
        for x in q {
            match &x.orbit {
                Some([mi, fw, bw]) => {
                    let _ = write!(
                        s,
                        ",{:.6e},{:.6e},{:.6e},{:.6e},{:.3}",
                        x.amplitude[i], mi[i], fw[i], bw[i], x.phase_deg[i]
                    );
                }
                None => {
                    let _ = write!(s, ",{:.6e},{:.3}", x.amplitude[i], x.phase_deg[i]);
                }
            }
        }
        let _ = writeln!(s);
    }
    s
}

/// What a response plot is of: the model, the spin angle whose rate the forcing
/// follows, and the parameters set on the command line (the unbalance, when given).
pub struct Forcing<'a> {
    pub model: &'a str,
    pub angle: &'a str,
    pub overrides: &'a [crate::model::Override],
}

/// One image per unit: the amplitudes on a log scale in an SI-prefixed unit
/// (`orbit semi-major axis (µm)`) above their phases in degrees.
pub fn charts(
    plot: &Path,
    param: &str,
    unit: &str,
    speeds: &[f64],
    q: &[Quantity],
    forcing: &Forcing<'_>,
) -> Vec<(PathBuf, Vec<Chart>)> {
    let mut groups: BTreeMap<String, Vec<&Quantity>> = BTreeMap::new();
    for x in q {
        groups.entry(x.unit.clone()).or_default().push(x);
    }
    let multi = groups.len() > 1;
    let xl = if unit.is_empty() {
        param.to_string()
    } else {
        format!("{param} ({unit})")
    };
    let mut out = Vec::new();
    for (u, qs) in groups {
        let path = if multi {
            let stem = plot
                .file_stem()
                .and_then(|s| s.to_str())
                .unwrap_or("response");
            let tag: String = u
                .chars()
                .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
                .collect();
            let ext = plot.extension().and_then(|e| e.to_str()).unwrap_or("svg");
            plot.with_file_name(format!(
                "{stem}_{}.{ext}",
                if tag.is_empty() { "1" } else { &tag }
            ))
        } else {
            plot.to_path_buf()
        };
        out.push((path, amplitude_and_phase(&xl, &u, speeds, &qs, forcing)));
    }
    out
}

fn amplitude_and_phase(
    xl: &str,
    u: &str,
    speeds: &[f64],
    qs: &[&Quantity],
    forcing: &Forcing<'_>,
) -> Vec<Chart> {
    let what = if qs.iter().all(|x| x.orbit.is_some()) {
        "orbit semi-major axis"
    } else {
        "synchronous amplitude"
    };
    let largest = qs
        .iter()
        .flat_map(|x| x.amplitude.iter().copied())
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max);
    let (factor, prefix) = super::quantity::unit_prefix(largest, u);
    let yl = if u.is_empty() || u == "1" {
        what.to_string()
    } else {
        format!("{what} ({prefix}{u})")
    };
    let names: Vec<&str> = qs.iter().map(|x| x.name.as_str()).collect();
    let mut title = format!(
        "{}: synchronous response of {} to the unbalance (forcing at the rate of {})",
        forcing.model,
        names.join(", "),
        forcing.angle
    );
    if !forcing.overrides.is_empty() {
        let set: Vec<String> = forcing
            .overrides
            .iter()
            .map(|o| format!("{} = {}", o.name, o.expr))
            .collect();
        title.push_str(&format!(", {}", set.join(", ")));
    }
    let range = (speeds[0], speeds[speeds.len() - 1]);
    let mut amplitude = Chart::new(&title, xl, &yl)
        .log_y()
        .x_range(range.0, range.1);
    let mut phase = Chart::new("", xl, "phase (deg)")
        .x_range(range.0, range.1)
        .y_range(-180.0, 180.0)
        .legend_at(LegendCorner::LowerLeft);
    phase.size.1 = 300;
    for x in qs {
        let scaled = speeds
            .iter()
            .copied()
            .zip(x.amplitude.iter().map(|a| a / factor));
        amplitude = amplitude.series(&x.name, scaled.collect());
        let points = speeds.iter().copied().zip(x.phase_deg.iter().copied());
        phase = phase.series(&x.name, points.collect());
    }
    vec![amplitude, phase]
}
