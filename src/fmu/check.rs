//! `spindle export --check`: an exported FMU checked as an importer would check it,
//! from the archive alone — the binary's exports, the glibc it needs and its debug
//! information (read from the ELF file), `modelDescription.xml` against the FMI 2.0
//! rules, and every settable parameter set, initialised and read back through the
//! binary's C interface.

use std::path::{Path, PathBuf};

use spindle_fmi::description::{Causality, ScalarVariable, VariableType};
use spindle_fmi::elf::{self, GLIBC_BASELINE};
use spindle_fmi::import::{Fmu, Slave};
use spindle_fmi::{archive, ModelDescription, FMI2_CS_FUNCTIONS, FMI2_ME_FUNCTIONS};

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
    let md = match description(fmu) {
        Ok(md) => md,
        Err(e) => {
            r.failures.push(e);
            return r;
        }
    };
    r.outcome(rules(&md));
    let id = md
        .co_simulation
        .as_ref()
        .map(|cs| cs.model_identifier.clone())
        .unwrap_or_default();
    let binary = format!(
        "binaries/{}/{id}.{}",
        spindle_fmi::PLATFORM,
        spindle_fmi::LIB_EXTENSION
    );
    match archive::read_entry(fmu, &binary) {
        Ok(bytes) => binary_checks(&binary, &bytes, md.model_exchange.is_some(), &mut r),
        Err(e) => r.failures.push(format!("{binary}: {e}")),
    }
    if r.failures.is_empty() {
        r.outcome(round_trip(fmu, scratch, &md));
    }
    let _ = std::fs::remove_dir_all(scratch);
    r
}

fn description(fmu: &Path) -> Result<ModelDescription, String> {
    let xml = archive::read_entry(fmu, "modelDescription.xml")
        .map_err(|e| format!("modelDescription.xml: {e}"))?;
    let text =
        std::str::from_utf8(&xml).map_err(|_| "modelDescription.xml is not UTF-8".to_string())?;
    ModelDescription::from_xml(text).map_err(|e| format!("modelDescription.xml: {e}"))
}

fn rules(md: &ModelDescription) -> Result<String, String> {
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

fn binary_checks(name: &str, bytes: &[u8], model_exchange: bool, r: &mut Report) {
    let info = match elf::inspect(bytes) {
        Ok(i) => i,
        Err(e) => {
            r.failures.push(format!("{name}: {e}"));
            return;
        }
    };
    let me_functions: &[&str] = if model_exchange {
        &FMI2_ME_FUNCTIONS
    } else {
        &[]
    };
    let missing: Vec<&str> = FMI2_CS_FUNCTIONS
        .iter()
        .chain(me_functions)
        .copied()
        .filter(|f| !info.exported_functions.iter().any(|e| e == f))
        .collect();
    r.outcome(if missing.is_empty() {
        Ok(format!(
            "{name} exports all 34 FMI 2.0 Co-Simulation functions{}",
            if model_exchange {
                " and the 10 of Model Exchange"
            } else {
                ""
            }
        ))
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
    Boolean(u32, bool),
}

/// A value near the start value, so that a set that is ignored shows on read-back;
/// Booleans keep their start value (flipping one may select another model structure).
fn probe(v: &ScalarVariable) -> Option<Probe> {
    if v.causality != Causality::Parameter {
        return None;
    }
    match &v.ty {
        VariableType::Real { start: Some(x), .. } => {
            Some(Probe::Real(v.value_reference, x * (1.0 + 2f64.powi(-20))))
        }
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
