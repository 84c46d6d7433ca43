//! Values by FMI 3.0 value reference: each 3.0 variable (see `layout3`) is read and
//! written through the scalar variables it stands for, with the same checks of state
//! and causality as FMI 2.0; what is new is checked here — array lengths (`nValues`),
//! the variable's type, and `time` and the event indicators, which 2.0 has no
//! variables for.

use spindle_fmi::types::*;

use super::super::layout::VarType;
use super::super::layout3::{Role, Var3};
use super::{Instance, Res};

/// The FMI 3.0 type a call reads or writes.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Type3 {
    Float64,
    Int32,
    Boolean,
}

impl Type3 {
    fn name(self) -> &'static str {
        match self {
            Type3::Float64 => "Float64",
            Type3::Int32 => "Int32",
            Type3::Boolean => "Boolean",
        }
    }
}

impl Instance {
    /// The 3.0 variables of `vrs` with the total number of values they hold, checked
    /// to exist, to be of type `ty` and to hold exactly `n_values` values.
    fn resolve3(&self, call: &str, vrs: &[u32], ty: Type3, n_values: usize) -> Res<Vec<Var3>> {
        let mut out = Vec::with_capacity(vrs.len());
        for &vr in vrs {
            let Some(v) = self.arrays.get(vr as usize) else {
                return Err(self.fail(&format!(
                    "{call}: unknown value reference {vr} (this FMU has {} variables, 0…{})",
                    self.arrays.len(),
                    self.arrays.len().saturating_sub(1)
                )));
            };
            let var_ty = match &v.role {
                Role::Time | Role::EventIndicators(_) => Type3::Float64,
                Role::Elements(e) => match self.vars[e[0] as usize].ty {
                    VarType::Real => Type3::Float64,
                    VarType::Integer => Type3::Int32,
                    VarType::Boolean => Type3::Boolean,
                },
            };
            if var_ty != ty {
                return Err(self.fail(&format!(
                    "{call}: variable {} (value reference {vr}) is {}, not {}",
                    v.name,
                    var_ty.name(),
                    ty.name()
                )));
            }
            out.push(v.clone());
        }
        let total: usize = out.iter().map(Var3::len).sum();
        if total != n_values {
            return Err(self.fail(&format!(
                "{call}: nValues is {n_values}, but the {} value references hold {total} values",
                vrs.len()
            )));
        }
        Ok(out)
    }

    /// `fmi3GetFloat64`.
    pub fn get_float64(&mut self, vrs: &[u32], out: &mut [f64]) -> Res {
        let call = "fmi3GetFloat64";
        let vars = self.resolve3(call, vrs, Type3::Float64, out.len())?;
        let mut at = 0;
        for v in &vars {
            let dst = &mut out[at..at + v.len()];
            match &v.role {
                Role::Time => dst[0] = self.time,
                Role::Elements(e) => self.get_real(e, dst)?,
                Role::EventIndicators(_) => self.get_event_indicators(dst)?,
            }
            at += v.len();
        }
        Ok(())
    }

    /// `fmi3SetFloat64`.
    pub fn set_float64(&mut self, vrs: &[u32], values: &[f64]) -> Res {
        let call = "fmi3SetFloat64";
        let vars = self.resolve3(call, vrs, Type3::Float64, values.len())?;
        let mut at = 0;
        for v in &vars {
            let src = &values[at..at + v.len()];
            match &v.role {
                Role::Elements(e) => self.set_real(e, src)?,
                Role::Time => {
                    return Err(self.fail(&format!(
                        "{call}: time is the independent variable; Model Exchange sets it with fmi3SetTime, Co-Simulation advances it with fmi3DoStep"
                    )))
                }
                Role::EventIndicators(_) => {
                    return Err(self.fail(&format!(
                        "{call}: {} are computed by the model and cannot be set",
                        v.name
                    )))
                }
            }
            at += v.len();
        }
        Ok(())
    }

    /// `fmi3GetBoolean`; `fmi3Boolean` is C's `bool`, one byte.
    pub fn get_boolean3(&mut self, vrs: &[u32], out: &mut [u8]) -> Res {
        let vars = self.resolve3("fmi3GetBoolean", vrs, Type3::Boolean, out.len())?;
        let scalars: Vec<u32> = vars.iter().flat_map(elements).collect();
        let mut values = vec![fmi2False; scalars.len()];
        self.get_boolean(&scalars, &mut values)?;
        for (o, v) in out.iter_mut().zip(values) {
            *o = u8::from(v != fmi2False);
        }
        Ok(())
    }

    /// `fmi3SetBoolean`: any non-zero byte is true.
    pub fn set_boolean3(&mut self, vrs: &[u32], values: &[u8]) -> Res {
        let vars = self.resolve3("fmi3SetBoolean", vrs, Type3::Boolean, values.len())?;
        let scalars: Vec<u32> = vars.iter().flat_map(elements).collect();
        let values: Vec<fmi2Boolean> = values.iter().map(|b| fmi2Boolean::from(*b != 0)).collect();
        self.set_boolean(&scalars, &values)
    }

    /// `fmi3GetInt32`.
    pub fn get_int32(&mut self, vrs: &[u32], out: &mut [i32]) -> Res {
        let call = "fmi3GetInt32";
        let vars = self.resolve3(call, vrs, Type3::Int32, out.len())?;
        let scalars: Vec<u32> = vars.iter().flat_map(elements).collect();
        self.get_integer(call, &scalars, out)
    }

    /// `fmi3SetInt32`.
    pub fn set_int32(&mut self, vrs: &[u32], values: &[i32]) -> Res {
        let call = "fmi3SetInt32";
        let vars = self.resolve3(call, vrs, Type3::Int32, values.len())?;
        let scalars: Vec<u32> = vars.iter().flat_map(elements).collect();
        self.set_integer(call, &scalars, values)
    }

    /// The get and set functions of the types this FMU has no variables of: any value
    /// reference is refused, as FMI 2.0's `Integer` and `String` are.
    pub fn no_such_type3(&mut self, call: &str, vrs: &[u32], get: bool) -> Res {
        self.no_such_type(call, vrs, get)
    }

    /// The time of the last successful communication point (`lastSuccessfulTime`).
    pub fn last_successful_time(&self) -> f64 {
        self.last_successful_time
    }

    /// Whether a failed step ended the simulation (`terminateSimulation` of FMI 3.0).
    pub fn terminated(&self) -> bool {
        self.terminated
    }

    /// The model's number of continuous states.
    pub fn continuous_state_count(&self) -> usize {
        self.backend.view().states.len()
    }
}

fn elements(v: &Var3) -> Vec<u32> {
    match &v.role {
        Role::Elements(e) => e.clone(),
        _ => vec![],
    }
}
