//! The study file as written (TOML, deserialised with serde) and its validation into a
//! [`Study`]. The format is documented in `docs/studies.md`.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::design::{case_count, Distribution, Level, Sampling, Variation, Varied};
use super::quantity::{Quantity, SignalStat, Window};
use super::Study;
use crate::analysis::parse_speed_spec;
use crate::analysis::Whirl;
use crate::fmu_import::Isolation;
use crate::model::Override;

/// More cases than this is a mistake in the file rather than a study.
const MAX_CASES: usize = 1_000_000;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StudyFile {
    model: PathBuf,
    #[serde(default)]
    description: String,
    #[serde(default)]
    parameters: toml::Table,
    #[serde(default)]
    experiment: ExperimentSpec,
    sampling: Option<SamplingSpec>,
    #[serde(default)]
    vary: Vec<VarySpec>,
    #[serde(default)]
    record: Vec<RecordSpec>,
    #[serde(default)]
    fmu: FmuSpec,
}

/// `[fmu]`: where the FMU blocks of every case run (`isolation = "process"` or
/// `"inProcess"`, the default) and the time limit of each FMI call (`call_timeout`, s).
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct FmuSpec {
    isolation: Option<toml::Spanned<String>>,
    call_timeout: Option<toml::Spanned<f64>>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct ExperimentSpec {
    start: Option<f64>,
    stop: Option<f64>,
    interval: Option<f64>,
    tolerance: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SamplingSpec {
    method: String,
    samples: usize,
    #[serde(default)]
    seed: u64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct VarySpec {
    name: toml::Spanned<String>,
    values: Option<Vec<toml::Value>>,
    range: Option<Vec<f64>>,
    uniform: Option<Vec<f64>>,
    normal: Option<Vec<f64>>,
    unit: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RecordSpec {
    name: toml::Spanned<String>,
    kind: String,
    signal: Option<String>,
    signals: Option<Vec<String>>,
    window: Option<Vec<f64>>,
    speed: Option<String>,
    whirl: Option<String>,
    index: Option<usize>,
}

/// Reads and validates a study file; relative model paths are relative to the file.
pub fn load(path: &Path) -> Result<Study, String> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| format!("{name}: cannot read: {e}"))?;
    parse(&text, path.parent().unwrap_or(Path::new(".")), &name)
}

/// Parses study text; `dir` resolves a relative `model` path, `file` names the text in
/// messages (`file:line:column:` where a `[[vary]]` or `[[record]]` entry is at fault).
pub fn parse(text: &str, dir: &Path, file: &str) -> Result<Study, String> {
    let at_file = |e: String| format!("{file}: {e}");
    let at_name = |span: std::ops::Range<usize>, e: String| {
        let (line, column) = line_column(text, span.start);
        format!("{file}:{line}:{column}: {e}")
    };
    let file_spec: StudyFile =
        toml::from_str(text).map_err(|e| at_file(e.to_string().trim_end().to_string()))?;
    parse_spec(file_spec, dir).map_err(|(span, e)| match span {
        Some(span) => at_name(span, e),
        None => at_file(e),
    })
}

/// 1-based line and column (in characters) of a byte offset.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

type Located = (Option<std::ops::Range<usize>>, String);

fn parse_spec(file: StudyFile, dir: &Path) -> Result<Study, Located> {
    let unlocated = |e: String| (None, e);
    let model = if file.model.is_absolute() {
        file.model.clone()
    } else {
        dir.join(&file.model)
    };
    let fixed = file
        .parameters
        .iter()
        .map(|(name, v)| {
            Ok(Override {
                name: name.clone(),
                expr: expression(v).map_err(|e| (None, format!("parameters.{name}: {e}")))?,
            })
        })
        .collect::<Result<Vec<_>, Located>>()?;
    let varied = file
        .vary
        .iter()
        .map(|v| varied(v).map_err(|e| (Some(v.name.span()), e)))
        .collect::<Result<Vec<_>, Located>>()?;
    let (sampling, samples, seed) = sampling(file.sampling.as_ref(), &varied).map_err(unlocated)?;
    let quantities = file
        .record
        .iter()
        .map(|r| quantity(r).map_err(|e| (Some(r.name.span()), e)))
        .collect::<Result<Vec<_>, Located>>()?;
    check_names(&varied, &quantities, &fixed).map_err(unlocated)?;
    let experiment = experiment(&file.experiment).map_err(unlocated)?;
    let fmu_isolation = fmu_isolation(&file.fmu)?;
    for q in &quantities {
        check_window(q, &experiment).map_err(unlocated)?;
    }
    match case_count(&varied, samples) {
        Some(n) if n <= MAX_CASES => {}
        _ => {
            return Err(unlocated(format!(
                "the study has more than {MAX_CASES} cases"
            )))
        }
    }
    Ok(Study {
        parametric: crate::model::LazyModel::new(&model),
        model,
        description: file.description,
        fixed,
        varied,
        sampling,
        samples,
        seed,
        experiment,
        quantities,
        fmu_isolation,
    })
}

/// The `[fmu]` table as the default isolation of the cases' FMU blocks.
fn fmu_isolation(spec: &FmuSpec) -> Result<Isolation, Located> {
    let mut isolation = match &spec.isolation {
        None => Isolation::InProcess,
        Some(s) => match s.get_ref().as_str() {
            "process" => Isolation::process(),
            "inProcess" => Isolation::InProcess,
            other => {
                return Err((
                    Some(s.span()),
                    format!("fmu.isolation must be \"process\" or \"inProcess\", not {other:?}"),
                ))
            }
        },
    };
    if let Some(t) = &spec.call_timeout {
        let call_timeout = Isolation::timeout_from_seconds(*t.get_ref())
            .map_err(|e| (Some(t.span()), format!("fmu.call_timeout: {e}")))?;
        match isolation {
            Isolation::Process { .. } => isolation = Isolation::Process { call_timeout },
            Isolation::InProcess => {
                return Err((
                    Some(t.span()),
                    "fmu.call_timeout needs fmu.isolation = \"process\"".into(),
                ))
            }
        }
    }
    Ok(isolation)
}

/// A TOML value as a model-language expression: numbers and booleans as written,
/// strings as expressions (`"19.6*lb"`).
fn expression(v: &toml::Value) -> Result<String, String> {
    match v {
        toml::Value::Integer(i) => Ok(i.to_string()),
        toml::Value::Float(x) => Ok(format!("{x:?}")),
        toml::Value::Boolean(b) => Ok(b.to_string()),
        toml::Value::String(s) if !s.trim().is_empty() => Ok(s.trim().to_string()),
        toml::Value::String(_) => Err("an empty expression".into()),
        other => Err(format!(
            "expected a number, a boolean or an expression string, got {}",
            other.type_str()
        )),
    }
}

fn level(v: &toml::Value, unit: Option<&str>) -> Result<Level, String> {
    match v {
        toml::Value::Integer(i) => Ok(Level::number(*i as f64, unit)),
        toml::Value::Float(x) if x.is_finite() => Ok(Level::number(*x, unit)),
        toml::Value::Float(x) => Err(format!("{x} is not a finite number")),
        _ if unit.is_some() => Err(format!(
            "with a `unit`, every value must be a number, got {}",
            v.type_str()
        )),
        other => expression(other).map(|e| Level::text(&e)),
    }
}

fn varied(v: &VarySpec) -> Result<Varied, String> {
    let at = |e: String| format!("vary {:?}: {e}", v.name.get_ref());
    if v.name.get_ref().trim().is_empty() {
        return Err("vary: a parameter without a name".into());
    }
    let unit = v.unit.as_deref().map(str::trim);
    if unit == Some("") {
        return Err(at("`unit` is empty".into()));
    }
    let given = [
        v.values.is_some(),
        v.range.is_some(),
        v.uniform.is_some(),
        v.normal.is_some(),
    ];
    if given.iter().filter(|&&g| g).count() != 1 {
        return Err(at(
            "give exactly one of `values`, `range`, `uniform` or `normal`".into(),
        ));
    }
    let variation = if let Some(values) = &v.values {
        if values.is_empty() {
            return Err(at("`values` is empty".into()));
        }
        let levels = values
            .iter()
            .map(|x| level(x, unit))
            .collect::<Result<Vec<_>, _>>()
            .map_err(at)?;
        Variation::Levels(levels)
    } else if let Some(r) = &v.range {
        let [from, to, step] = r[..] else {
            return Err(at("`range` is [from, to, step]".into()));
        };
        let grid = crate::analysis::speed_grid(from, to, step)
            .map_err(|e| at(format!("range: {}", e.replace("speed ", ""))))?;
        let places = decimal_places(from).max(decimal_places(step));
        Variation::Levels(
            grid.into_iter()
                .map(|x| Level::number(round_to(x, places), unit))
                .collect(),
        )
    } else {
        let distribution = distribution(v).map_err(at)?;
        Variation::Random {
            distribution,
            unit: unit.map(String::from),
        }
    };
    Ok(Varied {
        name: v.name.get_ref().trim().to_string(),
        unit: unit.map(String::from),
        variation,
    })
}

/// Digits after the decimal point of `x` as written shortest (`0.05` → 2); 15 in
/// scientific notation, where no rounding is wanted.
fn decimal_places(x: f64) -> usize {
    let text = format!("{x}");
    match text.split_once('.') {
        _ if text.contains(['e', 'E']) => 15,
        Some((_, frac)) => frac.len().min(15),
        None => 0,
    }
}

/// A range point `from + k·step` rounded to the decimals of `from` and `step`, so that
/// `[0, 1, 0.1]` gives 0.3 rather than 0.30000000000000004.
fn round_to(x: f64, places: usize) -> f64 {
    format!("{x:.places$}").parse().unwrap_or(x)
}

fn distribution(v: &VarySpec) -> Result<Distribution, String> {
    let finite = |xs: &[f64]| xs.iter().all(|x| x.is_finite());
    if let Some(u) = &v.uniform {
        match u[..] {
            [low, high] if finite(u) && low < high => Ok(Distribution::Uniform { low, high }),
            _ => Err("`uniform` is [low, high] with low < high".into()),
        }
    } else if let Some(n) = &v.normal {
        match n[..] {
            [mean, std] if finite(n) && std > 0.0 => Ok(Distribution::Normal { mean, std }),
            _ => Err("`normal` is [mean, standard deviation] with a positive deviation".into()),
        }
    } else {
        Err("no distribution".into())
    }
}

fn sampling(
    spec: Option<&SamplingSpec>,
    varied: &[Varied],
) -> Result<(Sampling, usize, u64), String> {
    let random = varied
        .iter()
        .filter(|v| matches!(v.variation, Variation::Random { .. }))
        .count();
    match spec {
        None if random > 0 => Err(
            "random parameters (`uniform`, `normal`) need a [sampling] table with method and samples"
                .into(),
        ),
        None => Ok((Sampling::MonteCarlo, 0, 0)),
        Some(s) => {
            let method = match s.method.as_str() {
                "latin_hypercube" => Sampling::LatinHypercube,
                "monte_carlo" => Sampling::MonteCarlo,
                other => {
                    return Err(format!(
                        "sampling.method {other:?}: expected \"latin_hypercube\" or \"monte_carlo\""
                    ))
                }
            };
            if s.samples == 0 {
                return Err("sampling.samples must be at least 1".into());
            }
            if random == 0 {
                return Err(
                    "[sampling] is given but no parameter has a distribution (`uniform`, `normal`)"
                        .into(),
                );
            }
            Ok((method, s.samples, s.seed))
        }
    }
}

fn quantity(r: &RecordSpec) -> Result<Quantity, String> {
    let at = |e: String| format!("record {:?}: {e}", r.name.get_ref());
    if r.name.get_ref().trim().is_empty() {
        return Err("record: a quantity without a name".into());
    }
    let window = match &r.window {
        None => None,
        Some(w) => match w[..] {
            [t0, t1] if t0.is_finite() && t1.is_finite() && t0 < t1 => Some(Window { t0, t1 }),
            _ => return Err(at("`window` is [from, to] in seconds with from < to".into())),
        },
    };
    let one_signal = || {
        r.signal
            .clone()
            .ok_or_else(|| at(format!("kind {:?} needs `signal`", r.kind)))
    };
    let two_signals = || match r.signals.as_deref() {
        Some([y, z]) => Ok((y.clone(), z.clone())),
        _ => Err(at(format!(
            "kind {:?} needs `signals = [Y, Z]` (two variables)",
            r.kind
        ))),
    };
    let name = r.name.get_ref().trim().to_string();
    let stat = match r.kind.as_str() {
        "final" => Some(SignalStat::Final),
        "max" => Some(SignalStat::Max),
        "min" => Some(SignalStat::Min),
        "mean" => Some(SignalStat::Mean),
        "rms" => Some(SignalStat::Rms),
        "max_abs" => Some(SignalStat::MaxAbs),
        _ => None,
    };
    let q = if let Some(stat) = stat {
        Quantity::Signal {
            name,
            signal: one_signal()?,
            stat,
            window,
        }
    } else {
        match r.kind.as_str() {
            "orbit_max" => {
                let (y, z) = two_signals()?;
                Quantity::OrbitMax { name, y, z, window }
            }
            "response_amplitude" => Quantity::ResponseAmplitude {
                name,
                signal: one_signal()?,
            },
            "response_orbit" => {
                let (y, z) = two_signals()?;
                Quantity::ResponseOrbit { name, y, z }
            }
            "critical_speed" => critical_speed(r, name).map_err(at)?,
            other => {
                return Err(at(format!(
                    "unknown kind {other:?}; the kinds are final, max, min, mean, rms, \
                     max_abs, orbit_max, response_amplitude, response_orbit, critical_speed"
                )))
            }
        }
    };
    let unused: Vec<&str> = [
        ("signal", r.signal.is_some() && !q.uses_signal()),
        ("signals", r.signals.is_some() && !q.uses_signals()),
        ("window", r.window.is_some() && !q.is_time_domain()),
        (
            "speed",
            r.speed.is_some() && !matches!(q, Quantity::CriticalSpeed { .. }),
        ),
        (
            "whirl",
            r.whirl.is_some() && !matches!(q, Quantity::CriticalSpeed { .. }),
        ),
        (
            "index",
            r.index.is_some() && !matches!(q, Quantity::CriticalSpeed { .. }),
        ),
    ]
    .iter()
    .filter(|(_, bad)| *bad)
    .map(|(k, _)| *k)
    .collect();
    if !unused.is_empty() {
        return Err(at(format!(
            "kind {:?} does not use {}",
            r.kind,
            unused.join(", ")
        )));
    }
    Ok(q)
}

fn critical_speed(r: &RecordSpec, name: String) -> Result<Quantity, String> {
    let spec = r
        .speed
        .as_deref()
        .ok_or("kind \"critical_speed\" needs `speed = \"PARAM=FROM:TO:STEP\"`")?;
    let (param, speeds) =
        parse_speed_spec(spec, "rpm").map_err(|e| e.replace("--speed ", "speed "))?;
    if speeds.len() < 2 {
        return Err("the speed sweep needs at least two speeds".into());
    }
    let whirl = match r.whirl.as_deref().unwrap_or("forward") {
        "forward" => Some(Whirl::Forward),
        "backward" => Some(Whirl::Backward),
        "any" => None,
        other => {
            return Err(format!(
                "whirl {other:?}: expected \"forward\", \"backward\" or \"any\""
            ))
        }
    };
    let index = r.index.unwrap_or(1);
    if index == 0 {
        return Err("`index` counts from 1 (the lowest critical speed)".into());
    }
    Ok(Quantity::CriticalSpeed {
        name,
        param,
        speeds,
        whirl,
        index,
    })
}

/// Column names must be unique and must not hide the fixed columns of the table.
fn check_names(
    varied: &[Varied],
    quantities: &[Quantity],
    fixed: &[Override],
) -> Result<(), String> {
    let mut seen: Vec<&str> = super::table::RESERVED.to_vec();
    for name in varied
        .iter()
        .map(|v| v.name.as_str())
        .chain(quantities.iter().map(Quantity::name))
    {
        if seen.contains(&name) {
            return Err(format!(
                "the column name {name:?} is used twice (or is one of {})",
                super::table::RESERVED.join(", ")
            ));
        }
        if name.contains([',', '"', '\n', '\r']) {
            return Err(format!(
                "the column name {name:?} has a comma, a quote or a line break"
            ));
        }
        seen.push(name);
    }
    if let Some(f) = fixed
        .iter()
        .find(|f| varied.iter().any(|v| v.name == f.name))
    {
        return Err(format!(
            "{} is both a fixed parameter and a varied one",
            f.name
        ));
    }
    Ok(())
}

/// The experiment with what the study leaves out still open (the model's annotation
/// fills it in when a case loads).
fn experiment(e: &ExperimentSpec) -> Result<super::ExperimentOverride, String> {
    for (name, v) in [("start", e.start), ("stop", e.stop)] {
        if matches!(v, Some(x) if !x.is_finite()) {
            return Err(format!("experiment.{name} must be a finite number"));
        }
    }
    for (name, v) in [("interval", e.interval), ("tolerance", e.tolerance)] {
        if matches!(v, Some(x) if !(x.is_finite() && x > 0.0)) {
            return Err(format!("experiment.{name} must be a positive number"));
        }
    }
    if let (Some(a), Some(b)) = (e.start, e.stop) {
        if b <= a {
            return Err("experiment.stop must be after experiment.start".into());
        }
    }
    Ok(super::ExperimentOverride {
        start: e.start,
        stop: e.stop,
        interval: e.interval,
        tolerance: e.tolerance,
    })
}

fn check_window(q: &Quantity, e: &super::ExperimentOverride) -> Result<(), String> {
    if let Some(w) = q.window() {
        if let Some(stop) = e.stop {
            if w.t0 > stop {
                return Err(format!(
                    "record {:?}: the window starts after experiment.stop",
                    q.name()
                ));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"
model = "m.mo"
[parameters]
useNotch = false
mass = "19.6*lb"
n = 3
[experiment]
stop = 0.05
[sampling]
method = "latin_hypercube"
samples = 4
seed = 9
[[vary]]
name = "e"
values = [1, 2.5]
unit = "inch"
[[vary]]
name = "rpm"
range = [1000, 3000, 1000]
[[vary]]
name = "k"
normal = [10, 1]
[[record]]
name = "peak"
kind = "max_abs"
signal = "coilCurrent[1]"
window = [0.01, 0.05]
[[record]]
name = "crit"
kind = "critical_speed"
speed = "rpm=0:10000:500"
"#;

    #[test]
    fn a_full_study_parses() {
        let s = parse(GOOD, Path::new("/studies"), "s.toml").unwrap();
        assert_eq!(s.model, Path::new("/studies/m.mo"));
        let exprs: Vec<(&str, &str)> = s
            .fixed
            .iter()
            .map(|o| (o.name.as_str(), o.expr.as_str()))
            .collect();
        assert!(exprs.contains(&("useNotch", "false")));
        assert!(exprs.contains(&("mass", "19.6*lb")));
        assert!(exprs.contains(&("n", "3")));
        assert_eq!(s.cases().len(), 2 * 3 * 4);
        assert_eq!(s.cases()[0].levels[0].expr, "1.0*(inch)");
        assert_eq!(s.cases()[0].levels[1].cell, "1000");
        assert_eq!(s.experiment.stop, Some(0.05));
        assert_eq!(s.quantities.len(), 2);
    }

    #[test]
    fn ranges_are_the_decimal_grid() {
        let s = parse(
            "model = \"m.mo\"\n[[vary]]\nname = \"c\"\nrange = [0.1, 1, 0.1]\n",
            Path::new("."),
            "s.toml",
        )
        .unwrap();
        let cells: Vec<String> = s.cases().iter().map(|c| c.levels[0].cell.clone()).collect();
        assert_eq!(
            cells,
            ["0.1", "0.2", "0.3", "0.4", "0.5", "0.6", "0.7", "0.8", "0.9", "1"]
        );
    }

    fn error_of(text: &str) -> String {
        match parse(text, Path::new("."), "s.toml") {
            Ok(_) => panic!("accepted: {text}"),
            Err(e) => e,
        }
    }

    #[test]
    fn mistakes_are_named() {
        let e =
            error_of("model = \"m.mo\"\n[[vary]]\nname = \"a\"\nvalues = [1]\nrange = [0, 1, 1]\n");
        assert!(e.contains("exactly one"), "{e}");
        assert!(e.starts_with("s.toml:3:8: vary \"a\""), "{e}");
        let e = error_of("model = \"m.mo\"\n[[vary]]\nname = \"a\"\nuniform = [0, 1]\n");
        assert!(e.contains("[sampling]"), "{e}");
        let e = error_of(
            "model = \"m.mo\"\n[[record]]\nname = \"a\"\nkind = \"maximum\"\nsignal = \"x\"\n",
        );
        assert!(e.contains("unknown kind") && e.contains("max_abs"), "{e}");
        let e = error_of("model = \"m.mo\"\n[[record]]\nname = \"a\"\nkind = \"max\"\n");
        assert!(e.contains("needs `signal`"), "{e}");
        let e = error_of(
            "model = \"m.mo\"\n[[record]]\nname = \"status\"\nkind = \"max\"\nsignal = \"x\"\n",
        );
        assert!(e.contains("used twice"), "{e}");
        let e = error_of("model = \"m.mo\"\nmodle = 1\n");
        assert!(e.contains("modle"), "{e}");
        let e = error_of("model = \"m.mo\"\n[[vary]]\nname = \"a\"\nrange = [0, 1, 0]\n");
        assert!(e.contains("step must be positive"), "{e}");
        let e = error_of("model = \"m.mo\"\n[experiment]\nstop = -1\nstart = 0\n");
        assert!(e.contains("after"), "{e}");
        let e = error_of("model = \"m.mo\"\n[[record]]\nname = \"c\"\nkind = \"critical_speed\"\nspeed = \"rpm=0:10\"\n");
        assert!(e.contains("FROM:TO:STEP"), "{e}");
        let e = error_of("model = \"m.mo\"\n[[record]]\nname = \"c\"\nkind = \"final\"\nsignal = \"x\"\nspeed = \"rpm=0:10:1\"\n");
        assert!(e.contains("does not use speed"), "{e}");
    }
}
