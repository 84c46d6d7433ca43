//! `spindle export --check`: an exported FMU checked as an importer would check it,
//! from the archive alone — the binary's exports, the glibc it needs and its debug
//! information (read from the ELF file), `modelDescription.xml` against the FMI 2.0
//! rules (an FMI 3.0 one is read by the 3.0 reader, whose checks it must pass), and
//! every settable parameter set, initialised and read back through the binary's C
//! interface. Both FMI versions.

use std::path::{Path, PathBuf};

use spindle_fmi::description::{Causality, ScalarVariable, VariableType};
use spindle_fmi::elf::{self, GLIBC_BASELINE};
use spindle_fmi::import::{Fmu, Slave};
use spindle_fmi::{
    archive, ModelDescription, FMI2_CS_FUNCTIONS, FMI2_ME_FUNCTIONS, FMI3_FUNCTIONS,
};

/// The FMI version of the description, which decides the rules, the binaries folder
/// and the functions the binary must export.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Version {
    Fmi2,
    Fmi3,
}

/// The findings: `failures` make the FMU unusable for some importer; `warnings` limit
/// where it runs (an older Linux, a size budget).
#[derive(Debug, Default)]
pub struct Report {
    pub passed: Vec<String>,
    pub warnings: Vec<String>,
    pub failures: Vec<String>,
}

impl Report {
    fn outcome(&mut self, ok: Result<String, String>) {
        match ok {
            Ok(m) => self.passed.push(m),
            Err(m) => self.failures.push(m),
        }
    }
}

/// Checks the FMU at `fmu`, unpacking it under `scratch` (removed afterwards).
pub fn check(fmu: &Path, scratch: &Path) -> Report {
    let mut r = Report::default();
    let (md, version) = match description(fmu) {
        Ok(d) => d,
        Err(e) => {
            r.failures.push(e);
            return r;
        }
    };
    r.outcome(rules(&md, version));
    let id = md
        .co_simulation
        .as_ref()
        .map(|cs| cs.model_identifier.clone())
        .unwrap_or_default();
    let platform = match version {
        Version::Fmi2 => spindle_fmi::PLATFORM,
        Version::Fmi3 => spindle_fmi::import3::PLATFORM3,
    };
    let binary = format!("binaries/{platform}/{id}.{}", spindle_fmi::LIB_EXTENSION);
    match archive::read_entry(fmu, &binary) {
        Ok(bytes) => {
            let required = required_functions(version, md.model_exchange.is_some());
            binary_checks(&binary, &bytes, &required, &mut r)
        }
        Err(e) => r.failures.push(format!("{binary}: {e}")),
    }
    if r.failures.is_empty() {
        r.outcome(round_trip(fmu, scratch, &md));
    }
    let _ = std::fs::remove_dir_all(scratch);
    r
}

fn description(fmu: &Path) -> Result<(ModelDescription, Version), String> {
    let xml = archive::read_entry(fmu, "modelDescription.xml")
        .map_err(|e| format!("modelDescription.xml: {e}"))?;
    let text =
        std::str::from_utf8(&xml).map_err(|_| "modelDescription.xml is not UTF-8".to_string())?;
    let bad = |e: &dyn std::fmt::Display| format!("modelDescription.xml: {e}");
    match spindle_fmi::description3::fmi_version(text)
        .map_err(|e| bad(&e))?
        .as_str()
    {
        "2.0" => Ok((
            ModelDescription::from_xml(text).map_err(|e| bad(&e))?,
            Version::Fmi2,
        )),
        v if v.starts_with("3.") => {
            let (md, _) = spindle_fmi::description3::from_xml3(text).map_err(|e| bad(&e))?;
            Ok((md, Version::Fmi3))
        }
        v => Err(format!(
            "modelDescription.xml: fmiVersion {v:?} is neither 2.0 nor 3.x"
        )),
    }
}

fn rules(md: &ModelDescription, version: Version) -> Result<String, String> {
    if version == Version::Fmi3 {
        // The 3.0 reader refuses what breaks its rules; the 2.0 rules do not apply.
        return Ok(format!(
            "modelDescription.xml reads as FMI 3.0 ({} variables)",
            md.variables.len()
        ));
    }
    let problems = md.check();
    if problems.is_empty() {
        Ok(format!(
            "modelDescription.xml follows the FMI 2.0 rules ({} variables)",
            md.variables.len()
        ))
    } else {
        Err(format!(
            "modelDescription.xml breaks FMI 2.0 rules:\n  {}",
            problems.join("\n  ")
        ))
    }
}

/// The functions the binary must export, with how the finding names them.
fn required_functions(version: Version, model_exchange: bool) -> (Vec<&'static str>, String) {
    match version {
        Version::Fmi2 => {
            let mut f: Vec<&str> = FMI2_CS_FUNCTIONS.to_vec();
            let mut what = "all 34 FMI 2.0 Co-Simulation functions".to_string();
            if model_exchange {
                f.extend(FMI2_ME_FUNCTIONS);
                what.push_str(" and the 10 of Model Exchange");
            }
            (f, what)
        }
        Version::Fmi3 => (
            FMI3_FUNCTIONS.to_vec(),
            "all 75 FMI 3.0 functions".to_string(),
        ),
    }
}

fn binary_checks(
    name: &str,
    bytes: &[u8],
    (required, what): &(Vec<&'static str>, String),
    r: &mut Report,
) {
    let info = match elf::inspect(bytes) {
        Ok(i) => i,
        Err(e) => {
            r.failures.push(format!("{name}: {e}"));
            return;
        }
    };
    let missing: Vec<&str> = required
        .iter()
        .copied()
        .filter(|f| !info.exported_functions.iter().any(|e| e == f))
        .collect();
    r.outcome(if missing.is_empty() {
        Ok(format!("{name} exports {what}"))
    } else {
        Err(format!("{name} does not export {}", missing.join(", ")))
    });
    let baseline = format!("{}.{}", GLIBC_BASELINE.0, GLIBC_BASELINE.1);
    match info.max_glibc() {
        Some((_, v)) if !info.within_glibc(GLIBC_BASELINE) => r.warnings.push(format!(
            "{name} needs {v}, above the glibc {baseline} baseline: it will not load on older Linux (RHEL 8, Ubuntu 20.04); export from the portable build (README)"
        )),
        Some((_, v)) => r.passed.push(format!(
            "{name} needs at most {v} (baseline glibc {baseline})"
        )),
        None => r.passed.push(format!("{name} needs no versioned glibc symbol")),
    }
    let debug = info.debug_sections();
    if debug.is_empty() {
        r.passed.push(format!(
            "{name} carries no debug information ({:.2} MB)",
            bytes.len() as f64 / 1e6
        ));
    } else {
        r.warnings.push(format!(
            "{name} carries debug information ({}; {:.2} MB): export from the portable build (README)",
            debug.join(", "),
            bytes.len() as f64 / 1e6
        ));
    }
}

/// A settable parameter and the value the check gives it.
enum Probe {
    Real(u32, f64),
    Integer(u32, i32),
    Boolean(u32, bool),
}

/// A value near the start value, so that a set that is ignored shows on read-back;
/// Integers and Booleans keep their start value (another count or flag may select
/// another model structure).
fn probe(v: &ScalarVariable) -> Option<Probe> {
    if v.causality != Causality::Parameter {
        return None;
    }
    match &v.ty {
        VariableType::Real { start: Some(x), .. } => {
            Some(Probe::Real(v.value_reference, x * (1.0 + 2f64.powi(-20))))
        }
        VariableType::Integer { start: Some(n) } => Some(Probe::Integer(v.value_reference, *n)),
        VariableType::Boolean { start: Some(b) } => Some(Probe::Boolean(v.value_reference, *b)),
        _ => None,
    }
}

/// Sets every settable parameter before initialisation, initialises, takes one
/// communication step and reads every one back.
fn round_trip(fmu: &Path, scratch: &Path, md: &ModelDescription) -> Result<String, String> {
    let dir: PathBuf = scratch.join("unpacked");
    let f = Fmu::open(fmu, &dir)?;
    let s = f.instantiate("check", false)?;
    let e = md.default_experiment.as_ref();
    let start = e.and_then(|e| e.start_time).unwrap_or(0.0);
    let stop = e.and_then(|e| e.stop_time).unwrap_or(start + 1.0);
    let step = e
        .and_then(|e| e.step_size)
        .unwrap_or((stop - start) / 500.0);
    s.setup_experiment(None, start, Some(stop))?;
    s.enter_initialization_mode()?;
    let probes: Vec<(&str, Probe)> = md
        .variables
        .iter()
        .filter_map(|v| Some((v.name.as_str(), probe(v)?)))
        .collect();
    for (name, p) in &probes {
        match p {
            Probe::Real(vr, x) => s.set_real(&[*vr], &[*x]),
            Probe::Integer(vr, n) => s.set_integer(&[*vr], &[*n]),
            Probe::Boolean(vr, b) => s.set_boolean(&[*vr], &[*b]),
        }
        .map_err(|e| format!("setting parameter {name} before initialisation failed: {e}"))?;
    }
    s.exit_initialization_mode()?;
    s.do_step(start, step.min(stop - start))?;
    let mut wrong = Vec::new();
    for (name, p) in &probes {
        let ok = match p {
            Probe::Real(vr, x) => read(&s, name, |s| s.get_real(&[*vr]))? == [*x],
            Probe::Integer(vr, n) => read(&s, name, |s| s.get_integer(&[*vr]))? == [*n],
            Probe::Boolean(vr, b) => read(&s, name, |s| s.get_boolean(&[*vr]))? == [*b],
        };
        if !ok {
            wrong.push(*name);
        }
    }
    if wrong.is_empty() {
        Ok(format!(
            "all {} settable parameters were set, initialised and read back unchanged",
            probes.len()
        ))
    } else {
        Err(format!(
            "parameters that did not keep the value set before initialisation: {}",
            wrong.join(", ")
        ))
    }
}

fn read<T>(
    s: &Slave,
    name: &str,
    get: impl Fn(&Slave) -> Result<T, spindle_fmi::import::CallError>,
) -> Result<T, String> {
    get(s).map_err(|e| format!("reading parameter {name} back failed: {e}"))
}
