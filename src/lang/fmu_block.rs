//! `Fmi.CoSimulation name(fmu = "file.fmu", communicationStep = h, <FMU parameter> = …)`
//! and `Fmi.ModelExchange name(fmu = "file.fmu", <FMU parameter> = …)`: an imported FMU
//! as a block instance (`name[n](…)`: n instances of one loaded FMU, the modifiers split
//! per element as for native arrays). The FMU is loaded here (its path relative to the
//! model file), its inputs and outputs become the ports (and, for Model Exchange, its
//! continuous states the block's states); for Co-Simulation `order`, `extrapolation` and
//! `maxOutputJump` choose the master algorithm; for both, `isolation = "process"` runs
//! the FMU in a host process of its own and `callTimeout` limits each of its calls
//! (the default isolation is in-process, or a study's `[fmu]` setting); every other
//! modifier names an FMU variable to set before initialisation.

use std::path::{Path, PathBuf};

use spindle_components::{Block, Dimension, ParamValue, Params};
use spindle_fmi::description::Causality;
use spindle_fmi::import::Fmu;

use super::*;
use crate::fmu_import::block::{CoSimulationBlock, Extrapolation, Master, CO_SIMULATION};
use crate::fmu_import::instance::{default_isolation, Isolation};
use crate::fmu_import::me_block::{ModelExchangeBlock, MODEL_EXCHANGE};

const FILE: &str = "fmu";
const STEP: &str = "communicationStep";
const ORDER: &str = "order";
const EXTRAPOLATION: &str = "extrapolation";
const MAX_JUMP: &str = "maxOutputJump";
const ISOLATION: &str = "isolation";
const CALL_TIMEOUT: &str = "callTimeout";
/// The modifiers that configure a Co-Simulation block rather than name an FMU variable.
const SETTINGS: [&str; 7] = [
    FILE,
    STEP,
    ORDER,
    EXTRAPOLATION,
    MAX_JUMP,
    ISOLATION,
    CALL_TIMEOUT,
];
/// The modifiers that configure a Model Exchange block.
const ME_SETTINGS: [&str; 3] = [FILE, ISOLATION, CALL_TIMEOUT];

impl Elaborator<'_> {
    /// Whether `type_name` is an FMU block class, and which.
    pub(super) fn fmu_class(type_name: &str) -> Option<&'static str> {
        [CO_SIMULATION, MODEL_EXCHANGE]
            .into_iter()
            .find(|c| *c == type_name)
    }

    /// A `Fmi.CoSimulation` or `Fmi.ModelExchange` instance, or a 1-D array of them
    /// sharing one load of the archive: element `k` is `name[k]`, its modifiers split
    /// by the language's array rules, `-p name[k].x=…` and `-p name.x=…` applied to it.
    pub(super) fn fmu_instance(
        &mut self,
        c: &ComponentDecl,
        prefixes: &[String],
        mods: &[(Modifier, Value)],
        size: Option<usize>,
        scope: &mut Scope,
        class: &'static str,
    ) -> Entity {
        let Some((fmu, path)) = self.load_fmu(c, mods, class) else {
            return Entity::Broken;
        };
        if !self.array_values_fit(c, mods, size) {
            return Entity::Broken;
        }
        let n = size.unwrap_or(1);
        let first_diag = self.diags.len();
        let mut names = Vec::new();
        for k in 0..n {
            let keys = Self::instance_keys(prefixes, &c.name.name, size.map(|_| k));
            let element: Vec<(Modifier, Value)> = mods
                .iter()
                .map(|(m, v)| {
                    let each = m.each || size.is_none();
                    let value = element_value(v, k, n, each, Some(ParamKind::Real));
                    (m.clone(), value)
                })
                .collect();
            let element = self.with_overrides(&keys, &element, scope);
            let before = self.diags.len();
            names.push(self.add_fmu_element(c, &keys[0], &fmu, &path, &element, class));
            self.drop_repeated_diagnostics(first_diag, before);
        }
        Entity::Block {
            names,
            array: size.is_some(),
        }
    }

    /// Whether every modifier of an array that is split element by element has one value
    /// per element (FMU variables are scalars); a mismatch is reported at the value.
    fn array_values_fit(
        &mut self,
        c: &ComponentDecl,
        mods: &[(Modifier, Value)],
        size: Option<usize>,
    ) -> bool {
        let Some(n) = size else {
            return true;
        };
        let mut ok = true;
        for (m, v) in mods.iter().filter(|(m, _)| !m.each) {
            let Val::Vector(x) = &v.v else {
                continue;
            };
            let len = x.len();
            if len != n {
                let key = &m.name.name;
                self.err(
                    m.value.span,
                    format!(
                        "`{key}` has {len} values for the {n} elements of `{}`",
                        c.name.name
                    ),
                    Some(format!(
                        "give one value per element, or `each {key} = …` for all"
                    )),
                );
                ok = false;
            }
        }
        ok
    }

    /// Removes the diagnostics from `from` on that repeat one already reported since
    /// `since` (the elements of an array fail alike; each error is told once).
    fn drop_repeated_diagnostics(&mut self, since: usize, from: usize) {
        let (earlier, new) = self.diags.split_at(from);
        let earlier = &earlier[since..];
        let fresh: Vec<Diagnostic> = new
            .iter()
            .filter(|d| {
                !earlier
                    .iter()
                    .any(|e| e.line == d.line && e.column == d.column && e.message == d.message)
            })
            .cloned()
            .collect();
        self.diags.truncate(from);
        self.diags.extend(fresh);
    }

    /// Builds one FMU block named `name` and adds it to the assembly and the flat
    /// listing; its name, or `None` after reporting why it could not be built.
    fn add_fmu_element(
        &mut self,
        c: &ComponentDecl,
        name: &str,
        fmu: &Fmu,
        path: &Path,
        mods: &[(Modifier, Value)],
        class: &'static str,
    ) -> Option<String> {
        let block = self.build_fmu_block(c, name, fmu, path, mods, class)?;
        let tag = self.tag(c.name.span);
        let inputs = block.interface().inputs.clone();
        let outputs = block.interface().outputs.clone();
        let states = block.interface().states.clone();
        let params = block.interface().params.values.clone();
        if let Err(e) = self.asm.add_block_tagged(name, block, tag) {
            self.err(c.name.span, e.to_string(), None);
            return None;
        }
        self.blocks.push(FlatBlock {
            name: name.to_string(),
            type_name: class.to_string(),
            description: c.description.clone(),
            params,
            specs: Vec::new(),
            inputs,
            outputs,
            states,
            span: c.name.span,
            param_spans: BTreeMap::new(),
            fmu: Some(path.to_path_buf()),
        });
        Some(name.to_string())
    }

    /// The FMU named by the `fmu` modifier (its path relative to the model file),
    /// loaded once for all elements of an array; `None` after reporting why not.
    fn load_fmu(
        &mut self,
        c: &ComponentDecl,
        mods: &[(Modifier, Value)],
        class: &'static str,
    ) -> Option<(Fmu, PathBuf)> {
        let Some((file_mod, file_val)) = mods.iter().find(|(m, _)| m.name.name == FILE) else {
            self.err(
                c.name.span,
                format!("{class} needs `{FILE} = \"file.fmu\"`"),
                None,
            );
            return None;
        };
        let Val::Str(file) = &file_val.v else {
            self.err(
                file_mod.value.span,
                format!("`{FILE}` must be a string (the FMU's path)"),
                None,
            );
            return None;
        };
        let path = match &self.search_dir {
            Some(dir) => dir.join(file),
            None => PathBuf::from(file),
        };
        match Fmu::load(&path) {
            Ok(f) => Some((f, path)),
            Err(e) => {
                self.err(file_mod.value.span, e.to_string(), None);
                None
            }
        }
    }

    /// The modifiers with `-p INSTANCE.NAME=VALUE` overrides applied (evaluated in the
    /// enclosing model's scope), so that FMU parameters can be changed from outside.
    fn with_overrides(
        &mut self,
        keys: &[String],
        mods: &[(Modifier, Value)],
        scope: &mut Scope,
    ) -> Vec<(Modifier, Value)> {
        let mut out = mods.to_vec();
        let mut found: Vec<(String, Expr)> = Vec::new();
        for o in self.overrides.iter_mut() {
            let Some(param) = keys
                .iter()
                .find_map(|k| o.path.strip_prefix(k.as_str())?.strip_prefix('.'))
            else {
                continue;
            };
            if param.is_empty() || param.contains('.') || param == FILE {
                continue;
            }
            o.used = true;
            found.push((param.to_string(), o.expr.clone()));
        }
        for (param, expr) in found {
            let value = match eval(&expr, scope, &self.sm) {
                Ok(v) => v,
                Err(d) => {
                    self.push(d);
                    continue;
                }
            };
            let modifier = Modifier {
                each: false,
                name: Ident {
                    name: param.clone(),
                    span: expr.span,
                },
                span: expr.span,
                value: expr,
            };
            out.retain(|(m, _)| m.name.name != param);
            out.push((modifier, value));
        }
        out
    }

    fn build_fmu_block(
        &mut self,
        c: &ComponentDecl,
        name: &str,
        fmu: &Fmu,
        path: &Path,
        mods: &[(Modifier, Value)],
        class: &'static str,
    ) -> Option<Box<dyn Block>> {
        let find = |key: &str| mods.iter().find(|(m, _)| m.name.name == key);
        let step = match find(STEP) {
            _ if class == MODEL_EXCHANGE => None,
            None => {
                self.err(
                    c.name.span,
                    format!("{CO_SIMULATION} needs `{STEP} = <time>`"),
                    None,
                );
                return None;
            }
            Some((m, v)) => match (&v.v, v.dim) {
                (Val::Num(h), None) => Some(*h),
                (Val::Num(h), Some(d)) if d == Dimension::TIME => Some(*h),
                _ => {
                    self.err(m.value.span, format!("`{STEP}` must be a time in s"), None);
                    return None;
                }
            },
        };
        let mut params = Params::new();
        let mut master = Master::default();
        if let Some(h) = step {
            params.values.insert(STEP.into(), ParamValue::Real(h));
            master = self.master_settings(mods, &mut params)?;
        }
        let isolation = self.isolation_settings(mods, &mut params)?;
        let mut start_values = Vec::new();
        let mut ok = true;
        let settings: &[&str] = if step.is_some() {
            &SETTINGS
        } else {
            &ME_SETTINGS
        };
        for (m, v) in mods
            .iter()
            .filter(|(m, _)| !settings.contains(&m.name.name.as_str()))
        {
            match self.fmu_start_value(fmu, m, v) {
                Ok((sv, p)) => {
                    params.values.insert(m.name.name.clone(), p);
                    start_values.push(sv);
                }
                Err((msg, help)) => {
                    self.err(m.name.span, msg, help);
                    ok = false;
                }
            }
        }
        if !ok {
            return None;
        }
        let block: Result<Box<dyn Block>, String> = match step {
            Some(h) => {
                CoSimulationBlock::new_in(fmu, name, h, master, params, start_values, isolation)
                    .map(|b| Box::new(b) as Box<dyn Block>)
            }
            None => ModelExchangeBlock::new_in(fmu, name, params, start_values, isolation)
                .map(|b| Box::new(b) as Box<dyn Block>),
        };
        match block {
            Ok(b) => Some(b),
            Err(e) => {
                // the loader's own errors already start with the file
                let file = path.display().to_string();
                let message = if e.starts_with(&file) {
                    e
                } else {
                    format!("{file}: {e}")
                };
                self.err(c.name.span, message, None);
                None
            }
        }
    }

    /// Where the instance runs: `isolation = "process"` or `"inProcess"` (default: the
    /// thread's default, see [`default_isolation`]) and `callTimeout` (a time, with
    /// process isolation only); recorded in `params`; `None` after reporting a bad value.
    fn isolation_settings(
        &mut self,
        mods: &[(Modifier, Value)],
        params: &mut Params,
    ) -> Option<Isolation> {
        let find = |key: &str| mods.iter().find(|(m, _)| m.name.name == key);
        let mut isolation = default_isolation();
        if let Some((m, v)) = find(ISOLATION) {
            isolation = match &v.v {
                Val::Str(s) if s == "process" => Isolation::process(),
                Val::Str(s) if s == "inProcess" => Isolation::InProcess,
                _ => {
                    self.err(
                        m.value.span,
                        format!("`{ISOLATION}` must be \"process\" or \"inProcess\""),
                        None,
                    );
                    return None;
                }
            };
        }
        if let Some((m, v)) = find(CALL_TIMEOUT) {
            let seconds = match (&v.v, v.dim) {
                (Val::Num(x), None) => Some(*x),
                (Val::Num(x), Some(d)) if d == Dimension::TIME => Some(*x),
                _ => None,
            };
            let limit = seconds
                .ok_or_else(|| format!("`{CALL_TIMEOUT}` must be a time in s"))
                .and_then(Isolation::timeout_from_seconds);
            match (limit, isolation) {
                (Ok(call_timeout), Isolation::Process { .. }) => {
                    isolation = Isolation::Process { call_timeout };
                    params.values.insert(
                        CALL_TIMEOUT.into(),
                        ParamValue::Real(call_timeout.as_secs_f64()),
                    );
                }
                (Ok(_), Isolation::InProcess) => {
                    self.err(
                        m.name.span,
                        format!(
                            "`{CALL_TIMEOUT}` needs `{ISOLATION} = \"process\"` (an FMU in Spindle's process cannot be stopped)"
                        ),
                        None,
                    );
                    return None;
                }
                (Err(e), _) => {
                    self.err(m.value.span, e, None);
                    return None;
                }
            }
        }
        if isolation != Isolation::InProcess {
            params
                .values
                .insert("isolated".into(), ParamValue::Bool(true));
        }
        Some(isolation)
    }

    /// The master algorithm's modifiers (`order`, `extrapolation`, `maxOutputJump`),
    /// recorded in `params` for `spindle check`; `None` after reporting a bad value.
    fn master_settings(
        &mut self,
        mods: &[(Modifier, Value)],
        params: &mut Params,
    ) -> Option<Master> {
        let mut master = Master::default();
        let mut ok = true;
        for (m, v) in mods {
            let key = m.name.name.as_str();
            let set = match (key, &v.v) {
                (ORDER, Val::Str(order)) if order == "jacobi" || order == "gaussSeidel" => {
                    master.gauss_seidel = order == "gaussSeidel";
                    params
                        .values
                        .insert("gaussSeidel".into(), ParamValue::Bool(master.gauss_seidel));
                    true
                }
                (EXTRAPOLATION, Val::Num(n)) if v.dim.is_none() && (*n == 0.0 || *n == 1.0) => {
                    master.extrapolation = if *n == 0.0 {
                        Extrapolation::Hold
                    } else {
                        Extrapolation::Linear
                    };
                    params
                        .values
                        .insert(EXTRAPOLATION.into(), ParamValue::Real(*n));
                    true
                }
                (MAX_JUMP, Val::Num(x)) if *x > 0.0 => {
                    master.max_output_jump = Some(*x);
                    params.values.insert(MAX_JUMP.into(), ParamValue::Real(*x));
                    true
                }
                (ORDER | EXTRAPOLATION | MAX_JUMP, _) => false,
                _ => true,
            };
            if !set {
                let expected = match key {
                    ORDER => "\"jacobi\" or \"gaussSeidel\"",
                    EXTRAPOLATION => "0 (hold) or 1 (linear)",
                    _ => "a positive number (in the outputs' SI units)",
                };
                self.err(m.value.span, format!("`{key}` must be {expected}"), None);
                ok = false;
            }
        }
        ok.then_some(master)
    }

    /// The start value of the FMU variable a modifier names.
    #[allow(clippy::type_complexity)]
    fn fmu_start_value(
        &self,
        fmu: &Fmu,
        m: &Modifier,
        v: &Value,
    ) -> Result<(crate::fmu_import::StartValue, ParamValue), (String, Option<String>)> {
        let md = &fmu.description;
        let Some(var) = md.variable(&m.name.name) else {
            let help = did_you_mean(
                &m.name.name,
                md.variables
                    .iter()
                    .filter(|v| v.causality == Causality::Parameter)
                    .map(|v| v.name.as_str()),
            );
            return Err((format!("the FMU has no variable `{}`", m.name.name), help));
        };
        if var.causality != Causality::Parameter {
            return Err((
                format!(
                    "`{}` is an FMU {} variable: only parameters can be set",
                    var.name, var.causality
                ),
                None,
            ));
        }
        let value = v
            .to_param()
            .ok_or_else(|| (format!("`{}` needs a number or a Boolean", var.name), None))?;
        if let Some(given) = v.dim {
            if let Some(dim) = crate::fmu_import::unit_dimension(md, var) {
                if dim != given {
                    return Err((
                        format!(
                            "`{}` is in {}, the value given is in {}",
                            var.name,
                            dim.si_string(),
                            given.si_string()
                        ),
                        None,
                    ));
                }
            }
        }
        let sv = crate::fmu_import::start_value(md, var, &value)
            .map_err(|e| (format!("`{}`: {e}", var.name), None))?;
        Ok((sv, value))
    }
}
