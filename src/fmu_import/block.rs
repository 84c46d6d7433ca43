//! `Fmi.CoSimulation`: an imported Co-Simulation FMU as a block of a netlist, stepped
//! as a sampled subsystem. At each communication point `t_k = t0 + k·h` (a time event)
//! the FMU steps from `t_{k-1}` to `t_k` and its outputs are read. In Jacobi order (the
//! default) it steps with the inputs it sampled at `t_{k-1}`, before any block is given
//! new inputs; in Gauss–Seidel order ([`Master::gauss_seidel`]) it is given its inputs
//! at `t_k` just before it steps, after the blocks it depends on stepped. Between points
//! the outputs are held (zero-order hold) or extrapolated linearly from the last two
//! points ([`Extrapolation`], which then also holds the inputs at their estimate at the
//! middle of the step): functions of time only, so the FMU block has no feedthrough
//! and the native blocks are integrated exactly in between. With
//! [`Master::max_output_jump`] a step that the FMU discards, or over which an output
//! moves by more than the bound, is taken again from the saved FMU state in halved
//! substeps within the same interval (inputs held, as in the step itself).

use std::sync::{Mutex, MutexGuard};

use spindle_components::units::Dimension;
use spindle_components::{Block, Feedthrough, Interface, ParamValue, Params, PortSpec};
use spindle_fmi::description::{
    Causality, ModelDescription, ScalarVariable, UnitDefinition, VariableType,
};
use spindle_fmi::import::{Fmu, Interface as FmiInterface, Slave};
use spindle_fmi::types::fmi2Status;

use super::StartValue;

/// The class name of the block in netlists.
pub const CO_SIMULATION: &str = "Fmi.CoSimulation";

/// Communication points closer than this fraction of a step count as that point.
const GRID_SLACK: f64 = 1e-9;

/// At most this many halvings of a rejected step (substeps of h/1024).
const MAX_HALVINGS: u32 = 10;

/// How the outputs continue between communication points.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Extrapolation {
    /// Held at the value of the last point (zero-order hold): error O(h).
    Hold,
    /// The line through the last two points (first-order hold), and the Real inputs
    /// held over a step at their linear estimate at its middle: error O(h²) for smooth
    /// signals; Integer and Boolean ports stay held.
    Linear,
}

/// The master algorithm's settings of one FMU block (netlist modifiers `order`,
/// `extrapolation`, `maxOutputJump`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Master {
    /// Step in Gauss–Seidel order ([`Block::gauss_seidel`]) instead of Jacobi.
    pub gauss_seidel: bool,
    pub extrapolation: Extrapolation,
    /// Reject a step over which a Real output changes by more than this (SI), or that
    /// the FMU discards, and take it again in halved substeps. Needs
    /// `canGetAndSetFMUstate`.
    pub max_output_jump: Option<f64>,
}

impl Default for Master {
    fn default() -> Self {
        Self {
            gauss_seidel: false,
            extrapolation: Extrapolation::Hold,
            max_output_jump: None,
        }
    }
}

/// How a port's values convert between the FMU's unit and SI: `si = factor·fmu + offset`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Scale {
    factor: f64,
    offset: f64,
}

/// One FMU variable behind a port.
#[derive(Clone, Debug)]
struct Channel {
    vr: u32,
    kind: Kind,
    scale: Scale,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Real,
    Integer,
    Boolean,
}

/// What changes during a run.
struct State {
    slave: Slave,
    initialised: bool,
    t0: f64,
    /// Index of the last communication point reached.
    k: u64,
    outputs: Vec<f64>,
    /// The outputs at the point before (for linear extrapolation), once there is one.
    previous: Option<Vec<f64>>,
    /// The inputs sampled at the point before (for the linear estimate of the inputs
    /// over a step).
    last_inputs: Option<Vec<f64>>,
    /// Steps rejected and repeated in substeps so far.
    rejected: u64,
}

/// How one try at a communication step ended.
enum Try {
    Accepted,
    /// An output moved by more than the bound, or the FMU discarded the step.
    Rejected,
}

/// An imported Co-Simulation FMU as a block.
pub struct CoSimulationBlock {
    interface: Interface,
    step: f64,
    master: Master,
    inputs: Vec<Channel>,
    outputs: Vec<Channel>,
    start_values: Vec<StartValue>,
    state: Mutex<State>,
}

/// The FMU's dimension of a unit: from its `UnitDefinitions` (with the factor and offset
/// to SI), else the unit name read as a Spindle unit; no unit is unchecked.
fn port_unit(md: &ModelDescription, v: &ScalarVariable) -> Result<(String, Scale), String> {
    let identity = Scale {
        factor: 1.0,
        offset: 0.0,
    };
    let VariableType::Real {
        unit: Some(unit), ..
    } = &v.ty
    else {
        return Ok((String::new(), identity));
    };
    if let Some(def) = md.unit_definitions.iter().find(|u| &u.name == unit) {
        return Ok((dimension_of(def)?.si_string(), scale_of(def)));
    }
    Dimension::parse(unit)
        .map(|d| (d.si_string(), identity))
        .map_err(|e| {
            format!(
                "variable {:?}: unit {unit:?} is neither in the FMU's UnitDefinitions nor an SI unit ({e})",
                v.name
            )
        })
}

fn dimension_of(def: &UnitDefinition) -> Result<Dimension, String> {
    // FMI orders the base units kg, m, s, A, K, mol, cd, rad; a radian is dimensionless.
    let [kg, m, s, a, k, mol, cd, _rad] = def.base;
    let mut d = [0i8; 7];
    for (slot, e) in d.iter_mut().zip([m, kg, s, a, k, mol, cd]) {
        *slot = i8::try_from(e)
            .map_err(|_| format!("unit {:?}: exponent {e} out of range", def.name))?;
    }
    Ok(Dimension(d))
}

fn scale_of(def: &UnitDefinition) -> Scale {
    Scale {
        factor: def.factor,
        offset: def.offset,
    }
}

fn kind_of(v: &ScalarVariable) -> Option<Kind> {
    match v.ty {
        VariableType::Real { .. } => Some(Kind::Real),
        VariableType::Integer { .. } => Some(Kind::Integer),
        VariableType::Boolean { .. } => Some(Kind::Boolean),
        VariableType::String { .. } => None,
    }
}

/// The SI start value of a port (outputs before initialisation, unconnected inputs).
fn start_of(v: &ScalarVariable, scale: Scale) -> f64 {
    let raw = match &v.ty {
        VariableType::Real { start, .. } => start.unwrap_or(0.0),
        VariableType::Integer { start } => f64::from(start.unwrap_or(0)),
        VariableType::Boolean { start } => f64::from(u8::from(start.unwrap_or(false))),
        VariableType::String { .. } => 0.0,
    };
    scale.factor * raw + scale.offset
}

/// `base[i]` → (`base`, i), for the elements of an array the FMU lists one by one.
fn array_element(name: &str) -> Option<(&str, usize)> {
    let (base, rest) = name.strip_suffix(']')?.split_once('[')?;
    let i = rest.parse().ok()?;
    (!base.is_empty()).then_some((base, i))
}

/// The ports of one causality: one scalar port per variable, except that consecutive
/// variables `base[1]` … `base[n]` of the same kind and unit (an exported vector) are
/// one vector port `base` of size n.
fn ports(
    md: &ModelDescription,
    causality: Causality,
) -> Result<(Vec<PortSpec>, Vec<Channel>), String> {
    let mut specs: Vec<PortSpec> = Vec::new();
    let mut channels: Vec<Channel> = Vec::new();
    // the array base of the last port, while it can still grow
    let mut open: Option<String> = None;
    for v in md.variables.iter().filter(|v| v.causality == causality) {
        let Some(kind) = kind_of(v) else {
            return Err(format!(
                "{causality} {:?} is a String: only Real, Integer and Boolean ports are supported",
                v.name
            ));
        };
        let (unit, scale) = port_unit(md, v)?;
        let element = array_element(&v.name);
        let extends = match (element, &open, specs.last(), channels.last()) {
            (Some((base, i)), Some(b), Some(last), Some(c)) => {
                b == base && i == last.size + 1 && last.unit == unit && c.kind == kind
            }
            _ => false,
        };
        channels.push(Channel {
            vr: v.value_reference,
            kind,
            scale,
        });
        if extends {
            if let Some(last) = specs.last_mut() {
                last.size += 1;
            }
            continue;
        }
        let (name, first) = match element {
            Some((base, 1)) => (base.to_string(), true),
            _ => (v.name.clone(), false),
        };
        open = first.then(|| name.clone());
        let description = v.description.clone().unwrap_or_else(|| match kind {
            Kind::Real => format!("FMU {causality} {name}"),
            Kind::Integer => format!("FMU {causality} {name} (Integer)"),
            Kind::Boolean => format!("FMU {causality} {name} (Boolean, 0/1)"),
        });
        let mut spec = PortSpec::scalar(&name, &unit, &description);
        if causality == Causality::Input {
            spec = spec.with_default(start_of(v, scale));
        }
        specs.push(spec);
    }
    Ok((specs, channels))
}

/// A netlist value for an FMU variable, typed by it.
pub fn start_value(v: &ScalarVariable, value: &ParamValue) -> Result<StartValue, String> {
    let vr = v.value_reference;
    let number = match value {
        ParamValue::Real(x) if x.is_finite() => *x,
        ParamValue::Bool(b) => f64::from(u8::from(*b)),
        _ => return Err("expected a finite number or a Boolean".into()),
    };
    Ok(match v.ty {
        VariableType::Real { .. } => StartValue::Real(vr, number),
        VariableType::Integer { .. } if number.fract() == 0.0 && number.abs() < 2.0e9 => {
            StartValue::Integer(vr, number as i32)
        }
        VariableType::Integer { .. } => return Err(format!("{number} is not an Integer")),
        VariableType::Boolean { .. } => StartValue::Boolean(vr, number != 0.0),
        VariableType::String { .. } => return Err("String variables cannot be set".into()),
    })
}

impl CoSimulationBlock {
    /// Instantiates `fmu` as instance `name` communicating every `step` seconds, with
    /// the given start values (parameters) applied before each initialisation.
    pub fn new(
        fmu: &Fmu,
        name: &str,
        step: f64,
        master: Master,
        params: Params,
        start_values: Vec<StartValue>,
    ) -> Result<Self, String> {
        if !(step.is_finite() && step > 0.0) {
            return Err(format!("communicationStep must be positive, not {step}"));
        }
        let md = &fmu.description;
        if let Some(bound) = master.max_output_jump {
            if bound.is_nan() || bound <= 0.0 {
                return Err(format!("maxOutputJump must be positive, not {bound}"));
            }
            if !md
                .co_simulation
                .as_ref()
                .is_some_and(|cs| cs.can_get_and_set_fmu_state)
            {
                return Err(
                    "maxOutputJump needs an FMU that can save and restore its state \
                     (canGetAndSetFMUstate=\"true\" in its CoSimulation element)"
                        .into(),
                );
            }
        }
        let (in_specs, inputs) = ports(md, Causality::Input)?;
        let (out_specs, outputs) = ports(md, Causality::Output)?;
        let initial: Vec<f64> = md
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Output)
            .zip(&outputs)
            .map(|(v, c)| start_of(v, c.scale))
            .collect();
        let slave = fmu
            .instantiate_as(name, FmiInterface::CoSimulation, false)
            .map_err(|e| e.to_string())?;
        let interface = Interface::new(CO_SIMULATION, &params)
            .with_inputs(in_specs)
            .with_outputs(out_specs);
        Ok(Self {
            interface,
            step,
            master,
            inputs,
            outputs,
            start_values,
            state: Mutex::new(State {
                slave,
                initialised: false,
                t0: 0.0,
                k: 0,
                outputs: initial,
                previous: None,
                last_inputs: None,
                rejected: 0,
            }),
        })
    }

    /// How many steps were rejected and repeated in substeps so far.
    pub fn rejected_steps(&self) -> u64 {
        self.state().rejected
    }

    fn state(&self) -> MutexGuard<'_, State> {
        // A panic cannot happen while the lock is held (every FFI error is a value),
        // so a poisoned lock still holds consistent data.
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn point(&self, s: &State, k: u64) -> f64 {
        s.t0 + k as f64 * self.step
    }

    fn initialise(&self, s: &mut State, t0: f64, u: &[f64]) -> Result<(), String> {
        let e = |e: spindle_fmi::import::CallError| e.to_string();
        if s.initialised {
            s.slave.reset().map_err(e)?;
        }
        s.initialised = false;
        s.slave.setup_experiment(None, t0, None).map_err(e)?;
        for v in &self.start_values {
            v.apply(&s.slave).map_err(e)?;
        }
        s.slave.enter_initialization_mode().map_err(e)?;
        self.set_inputs(&s.slave, u).map_err(e)?;
        s.slave.exit_initialization_mode().map_err(e)?;
        s.initialised = true;
        s.t0 = t0;
        s.k = 0;
        s.previous = None;
        s.last_inputs = Some(u.to_vec());
        self.read_outputs(s).map_err(e)
    }

    /// The inputs to hold over a step from the ones sampled now. Held as sampled, or
    /// with linear extrapolation their value at the middle of the step estimated from
    /// the last two samples: the midpoint rule, second order for smooth inputs. In
    /// Jacobi order the samples are the step's start and the point before (extrapolated
    /// half a step on); in Gauss–Seidel order its start and end (their mean).
    fn held_inputs(&self, s: &mut State, u: &[f64]) -> Vec<f64> {
        let mut held = u.to_vec();
        if self.master.extrapolation == Extrapolation::Linear {
            if let Some(before) = &s.last_inputs {
                let towards = if self.master.gauss_seidel { -0.5 } else { 0.5 };
                for ((x, x0), c) in held.iter_mut().zip(before).zip(&self.inputs) {
                    if c.kind == Kind::Real {
                        *x += towards * (*x - x0);
                    }
                }
            }
        }
        s.last_inputs = Some(u.to_vec());
        held
    }

    /// One communication step from `from` to `to`, with the inputs already set: one
    /// `fmi2DoStep`, or with `maxOutputJump` tries in 1, 2, 4, … substeps from the
    /// state saved before, until one is accepted. After the last halving the step is
    /// accepted with a jump (a discontinuity of the FMU's output), never with a discard.
    fn step_interval(&self, s: &mut State, from: f64, to: f64) -> Result<(), String> {
        let e = |e: spindle_fmi::import::CallError| e.to_string();
        let Some(bound) = self.master.max_output_jump else {
            s.slave.do_step(from, to - from).map_err(e)?;
            return self.read_outputs(s).map_err(e);
        };
        s.slave.save_state().map_err(e)?;
        let start = s.outputs.clone();
        for halvings in 0..=MAX_HALVINGS {
            if halvings > 0 {
                s.rejected += 1;
                s.slave.restore_saved_state().map_err(e)?;
                s.outputs.copy_from_slice(&start);
            }
            let last = halvings == MAX_HALVINGS;
            if let Try::Accepted = self.substeps(s, from, to, 1 << halvings, bound, last)? {
                return Ok(());
            }
        }
        Err(format!(
            "fmi2DoStep discarded the step from t = {from} s even in {} substeps",
            1u32 << MAX_HALVINGS
        ))
    }

    /// The interval in `n` equal substeps, reading the outputs after each; rejected at
    /// the first substep the FMU discards or (unless `accept_jumps`) over which a Real
    /// output changes by more than `bound`.
    fn substeps(
        &self,
        s: &mut State,
        from: f64,
        to: f64,
        n: u32,
        bound: f64,
        accept_jumps: bool,
    ) -> Result<Try, String> {
        let at = |i: u32| from + (to - from) * f64::from(i) / f64::from(n);
        let mut before = s.outputs.clone();
        for i in 0..n {
            match s.slave.do_step_or_terminate(at(i), at(i + 1) - at(i)) {
                Ok(None) => {}
                Ok(Some(last)) => {
                    return Err(format!(
                        "the FMU ended the simulation at t = {last} s (fmi2DoStep returned \
                         fmi2Discard with fmi2Terminated)"
                    ))
                }
                Err(err) if err.status == fmi2Status::fmi2Discard => return Ok(Try::Rejected),
                Err(err) => return Err(err.to_string()),
            }
            self.read_outputs(s).map_err(|e| e.to_string())?;
            let jumped = self
                .outputs
                .iter()
                .zip(s.outputs.iter().zip(&before))
                .any(|(c, (y, y0))| c.kind == Kind::Real && (y - y0).abs() > bound);
            if jumped && !accept_jumps {
                return Ok(Try::Rejected);
            }
            before.copy_from_slice(&s.outputs);
        }
        Ok(Try::Accepted)
    }

    fn set_inputs(&self, slave: &Slave, u: &[f64]) -> Result<(), spindle_fmi::import::CallError> {
        for (c, &x) in self.inputs.iter().zip(u) {
            let raw = (x - c.scale.offset) / c.scale.factor;
            match c.kind {
                Kind::Real => slave.set_real(&[c.vr], &[raw])?,
                // Saturating conversion: a NaN or huge input cannot crash the cast.
                Kind::Integer => slave.set_integer(&[c.vr], &[raw.round() as i32])?,
                Kind::Boolean => slave.set_boolean(&[c.vr], &[raw != 0.0])?,
            }
        }
        Ok(())
    }

    fn read_outputs(&self, s: &mut State) -> Result<(), spindle_fmi::import::CallError> {
        for (c, y) in self.outputs.iter().zip(s.outputs.iter_mut()) {
            let raw = match c.kind {
                Kind::Real => s.slave.get_real(&[c.vr])?[0],
                Kind::Integer => f64::from(s.slave.get_integer(&[c.vr])?[0]),
                Kind::Boolean => f64::from(u8::from(s.slave.get_boolean(&[c.vr])?[0])),
            };
            *y = c.scale.factor * raw + c.scale.offset;
        }
        Ok(())
    }
}

impl Block for CoSimulationBlock {
    fn interface(&self) -> &Interface {
        &self.interface
    }

    fn feedthrough(&self) -> Feedthrough {
        Feedthrough::None
    }

    fn outputs_eval(&self, t: f64, _x: &[f64], _u: &[f64], y: &mut [f64]) {
        let s = self.state();
        y.copy_from_slice(&s.outputs);
        let Some(previous) = s.previous.as_ref() else {
            return;
        };
        // the line through the last two points, continued past the last one
        let a = (t - self.point(&s, s.k)) / self.step;
        for ((y, y0), c) in y.iter_mut().zip(previous).zip(&self.outputs) {
            if c.kind == Kind::Real {
                *y += a * (*y - y0);
            }
        }
    }

    fn gauss_seidel(&self) -> bool {
        self.master.gauss_seidel
    }

    fn next_time_event(&self, t: f64) -> Option<f64> {
        let s = self.state();
        if !s.initialised {
            return None;
        }
        let mut k = ((t - s.t0) / self.step).floor().max(0.0) as u64;
        while self.point(&s, k) <= t + GRID_SLACK * self.step {
            k += 1;
        }
        Some(self.point(&s, k))
    }

    fn advance_sampled(&self, t: f64) -> Result<(), String> {
        let mut s = self.state();
        if !s.initialised {
            return Ok(());
        }
        let next = self.point(&s, s.k + 1);
        if (t - next).abs() > GRID_SLACK * self.step {
            return Ok(());
        }
        let from = self.point(&s, s.k);
        let last = s.outputs.clone();
        self.step_interval(&mut s, from, next)?;
        if self.master.extrapolation == Extrapolation::Linear {
            s.previous = Some(last);
        }
        s.k += 1;
        Ok(())
    }

    fn sample_inputs(&self, t: f64, u: &[f64], start: bool) -> Result<bool, String> {
        let mut s = self.state();
        // Jacobi: the inputs at the point reached, for the next step; Gauss–Seidel: the
        // inputs at the point about to be reached, for the step to it.
        let ahead = u64::from(self.master.gauss_seidel);
        if start {
            self.initialise(&mut s, t, u)?;
        } else if (t - self.point(&s, s.k + ahead)).abs() <= GRID_SLACK * self.step {
            let held = self.held_inputs(&mut s, u);
            self.set_inputs(&s.slave, &held)
                .map_err(|e| e.to_string())?;
        }
        Ok(true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use spindle_fmi::description::Variability;

    fn real(name: &str, unit: Option<&str>) -> ScalarVariable {
        ScalarVariable {
            name: name.into(),
            value_reference: 0,
            description: None,
            causality: Causality::Output,
            variability: Variability::Continuous,
            initial: None,
            ty: VariableType::Real {
                unit: unit.map(str::to_string),
                start: Some(2.0),
                derivative: None,
                nominal: None,
            },
        }
    }

    fn description() -> ModelDescription {
        let mut md = ModelDescription::new("M", "{0}");
        md.unit_definitions = vec![
            UnitDefinition {
                name: "mm".into(),
                base: [0, 1, 0, 0, 0, 0, 0, 0],
                factor: 1e-3,
                offset: 0.0,
            },
            UnitDefinition {
                name: "degC".into(),
                base: [0, 0, 0, 0, 1, 0, 0, 0],
                factor: 1.0,
                offset: 273.15,
            },
            UnitDefinition {
                name: "rpm".into(),
                base: [0, 0, -1, 0, 0, 0, 0, 1],
                factor: std::f64::consts::PI / 30.0,
                offset: 0.0,
            },
        ];
        md
    }

    #[test]
    fn defined_units_give_the_dimension_and_the_conversion_to_si() {
        let md = description();
        let (unit, scale) = port_unit(&md, &real("x", Some("mm"))).unwrap();
        assert_eq!(Dimension::parse(&unit), Ok(Dimension::LENGTH));
        assert_eq!(start_of(&real("x", Some("mm")), scale), 2e-3);
        let (unit, scale) = port_unit(&md, &real("T", Some("degC"))).unwrap();
        assert_eq!(Dimension::parse(&unit), Ok(Dimension::TEMPERATURE));
        assert!((start_of(&real("T", Some("degC")), scale) - 275.15).abs() < 1e-12);
        // The radian is dimensionless: rpm is a frequency.
        let (unit, _) = port_unit(&md, &real("w", Some("rpm"))).unwrap();
        assert_eq!(Dimension::parse(&unit), Ok(Dimension::TIME.powi(-1)));
    }

    #[test]
    fn undefined_units_are_read_as_si_and_unknown_ones_refused() {
        let md = description();
        let (unit, scale) = port_unit(&md, &real("F", Some("N"))).unwrap();
        assert_eq!(Dimension::parse(&unit), Dimension::parse("kg.m/s2"));
        assert_eq!(scale.factor, 1.0);
        assert_eq!(port_unit(&md, &real("y", None)).unwrap().0, "");
        let e = port_unit(&md, &real("z", Some("furlong"))).unwrap_err();
        assert!(e.contains("\"furlong\"") && e.contains("\"z\""), "{e}");
    }

    #[test]
    fn consecutive_array_elements_are_one_vector_port() {
        let mut md = description();
        md.variables = ["p[1]", "p[2]", "p[3]", "q", "r[2]", "s[1]", "s[2]"]
            .iter()
            .map(|n| real(n, Some("m")))
            .collect();
        // an element in another unit starts a port of its own
        md.variables.push(real("s[3]", Some("N")));
        let (specs, channels) = ports(&md, Causality::Output).unwrap();
        let shape: Vec<(&str, usize)> = specs.iter().map(|p| (p.name.as_str(), p.size)).collect();
        assert_eq!(
            shape,
            [("p", 3), ("q", 1), ("r[2]", 1), ("s", 2), ("s[3]", 1)]
        );
        assert_eq!(channels.len(), 8);
    }

    #[test]
    fn netlist_values_are_typed_by_the_variable() {
        let mut v = real("k", None);
        assert_eq!(
            start_value(&v, &ParamValue::Real(3.0)),
            Ok(StartValue::Real(0, 3.0))
        );
        v.ty = VariableType::Integer { start: None };
        assert_eq!(
            start_value(&v, &ParamValue::Real(3.0)),
            Ok(StartValue::Integer(0, 3))
        );
        assert!(start_value(&v, &ParamValue::Real(2.5)).is_err());
        assert!(start_value(&v, &ParamValue::Real(f64::NAN)).is_err());
        v.ty = VariableType::Boolean { start: None };
        assert_eq!(
            start_value(&v, &ParamValue::Bool(true)),
            Ok(StartValue::Boolean(0, true))
        );
    }
}
