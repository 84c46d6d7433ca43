//! `Fmi.ModelExchange`: an imported Model Exchange FMU as a block of a netlist. Its
//! continuous states are states of the one DAE, integrated by the same BDF as the
//! native blocks: derivatives and outputs are the FMU's at the time, states and inputs
//! the integrator gives (`fmi2SetTime`, `fmi2SetContinuousStates`, `fmi2SetReal…` of
//! the inputs, then `fmi2GetDerivatives` or `fmi2GetReal…`), its event indicators are
//! the block's zero crossings and its `nextEventTime` the block's time events.
//!
//! Events follow the standard's importer pseudo-code: at a located crossing, a time
//! event, or when `fmi2CompletedIntegratorStep` (called after every accepted step)
//! asks for it, the FMU enters event mode, `fmi2NewDiscreteStates` is iterated to a
//! fixed point, it returns to continuous-time mode and its states are read back; when
//! they changed, the integrator restarts from them. The run starts with the FMU
//! initialised with its connected inputs at the start time, the initial event
//! iteration made and its states read as the block's initial states.
//!
//! A failed FMU call inside a function that cannot return an error (outputs,
//! derivatives, zero crossings, event handling) is kept and reported by
//! [`Block::failure`]: the block gives non-finite values from then on, and the
//! simulation stops with the FMU's error.

use std::sync::{Mutex, MutexGuard};

use spindle_components::{
    Block, BlockJacobian, Feedthrough, Interface, Params, SampledSubsystem, StateSpec,
};
use spindle_fmi::description::{Causality, ModelDescription, ScalarVariable, VariableType};
use spindle_fmi::import::{CallError, Fmu, Interface as FmiInterface};

use super::instance::{Instance, Isolation};

use super::me::{event_iteration, MeShape};
use super::ports::{port_unit, ports, read_channels, start_of, write_inputs, Channel, Kind, Scale};
use super::StartValue;

/// The class name of the block in netlists.
pub const MODEL_EXCHANGE: &str = "Fmi.ModelExchange";

/// Nudges of the states along their derivatives tried to step past a located crossing.
const MAX_NUDGES: usize = 24;

/// One continuous state of the FMU.
struct StateChannel {
    /// `si = factor·fmu + offset`, from the state variable's unit.
    scale: Scale,
}

/// What changes during a run.
struct State {
    slave: Instance,
    initialised: bool,
    /// The states (SI) the FMU set at its initialisation or at a time event, with the
    /// time, for the simulation to restart from ([`spindle_components::SampledSubsystem::states_set_at`]).
    set_states: Option<(f64, Vec<f64>)>,
    next_event_time: Option<f64>,
    /// The end of the last accepted step: time and states (SI). A time event starts
    /// from these.
    last_step: (f64, Vec<f64>),
    /// Event indicators at the start of the last accepted step (or after the last event):
    /// a located crossing is one where an indicator has changed sign since.
    z_before: Vec<f64>,
    /// Event indicators at the end of the last accepted step.
    z_now: Vec<f64>,
    /// The time of the event handled last: several crossings located at one instant
    /// are one FMU event.
    event_at: Option<f64>,
    raw_x: Vec<f64>,
    raw_dx: Vec<f64>,
    /// One column of directional derivatives (outputs, then derivatives; FMU units).
    column: Vec<f64>,
}

/// The block's Jacobian from `fmi2GetDirectionalDerivative`, for an FMU that declares
/// `providesDirectionalDerivative` and has only Real inputs and outputs: one call per
/// input and state, so the FMU is never differenced.
struct Directional {
    /// Value references of the unknowns: outputs, then state derivatives.
    unknowns: Vec<u32>,
    /// Value references of the knowns: inputs, then states.
    knowns: Vec<u32>,
}

/// An imported Model Exchange FMU as a block.
pub struct ModelExchangeBlock {
    interface: Interface,
    inputs: Vec<Channel>,
    outputs: Vec<Channel>,
    states: Vec<StateChannel>,
    output_starts: Vec<f64>,
    feedthrough: Feedthrough,
    start_values: Vec<StartValue>,
    completed_step_needed: bool,
    directional: Option<Directional>,
    state: Mutex<State>,
    failure: Mutex<Option<String>>,
}

/// The FMU's continuous states, in the order of `ModelStructure/Derivatives`.
fn state_variables(md: &ModelDescription) -> Result<Vec<&ScalarVariable>, String> {
    md.derivatives
        .iter()
        .map(|d| {
            let der = md
                .variables
                .get(d.index.wrapping_sub(1))
                .ok_or_else(|| format!("ModelStructure/Derivatives: no variable {}", d.index))?;
            let VariableType::Real {
                derivative: Some(x),
                ..
            } = der.ty
            else {
                return Err(format!(
                    "ModelStructure/Derivatives lists {:?}, which is not a Real with a `derivative` attribute",
                    der.name
                ));
            };
            md.variables.get(x.wrapping_sub(1)).ok_or_else(|| {
                format!("{:?}: `derivative` = {x} refers to no variable", der.name)
            })
        })
        .collect()
}

/// The block's state declarations; nominals from the FMU where it gives them, else from
/// the variables' `nominal` attributes, else 1 (all in SI).
fn state_specs(
    md: &ModelDescription,
    vars: &[&ScalarVariable],
    fmu_nominals: Option<&[f64]>,
) -> Result<(Vec<StateSpec>, Vec<StateChannel>), String> {
    let mut specs = Vec::new();
    let mut channels = Vec::new();
    for (k, v) in vars.iter().enumerate() {
        let (unit, scale) = port_unit(md, v)?;
        let declared = match v.ty {
            VariableType::Real { nominal, .. } => nominal,
            _ => None,
        };
        let raw_nominal = fmu_nominals
            .map(|n| n[k])
            .or(declared)
            .filter(|n| n.is_finite() && *n > 0.0)
            .unwrap_or(1.0);
        let si_nominal = scale.factor.abs() * raw_nominal;
        let nominal = if si_nominal.is_finite() && si_nominal > 0.0 {
            si_nominal
        } else {
            raw_nominal
        };
        let description = v
            .description
            .clone()
            .unwrap_or_else(|| format!("FMU continuous state {}", v.name));
        // A state that is also an output (often) keeps the port's name free.
        let name = if md.variables.iter().any(|o| {
            o.name == v.name && matches!(o.causality, Causality::Output | Causality::Input)
        }) {
            format!("{}_state", v.name)
        } else {
            v.name.clone()
        };
        specs.push(StateSpec::new(&name, &unit, &description, start_of(v, scale)).nominal(nominal));
        channels.push(StateChannel { scale });
    }
    Ok((specs, channels))
}

/// Which outputs depend directly on which inputs: `ModelStructure/Outputs` dependencies
/// where listed (an absent list means every known, so every input), else all inputs.
fn feedthrough_of(md: &ModelDescription) -> Feedthrough {
    let var_index = |causality: Causality| -> Vec<usize> {
        md.variables
            .iter()
            .enumerate()
            .filter(|(_, v)| v.causality == causality)
            .map(|(i, _)| i + 1)
            .collect()
    };
    let (inputs, outputs) = (var_index(Causality::Input), var_index(Causality::Output));
    let mut pairs = Vec::new();
    for (o, out_var) in outputs.iter().enumerate() {
        let deps = md
            .outputs
            .iter()
            .find(|u| u.index == *out_var)
            .and_then(|u| u.dependencies.as_ref());
        for (i, in_var) in inputs.iter().enumerate() {
            if deps.is_none_or(|d| d.contains(in_var)) {
                pairs.push((o, i));
            }
        }
    }
    if pairs.is_empty() {
        Feedthrough::None
    } else if pairs.len() == inputs.len() * outputs.len() {
        Feedthrough::All
    } else {
        Feedthrough::Pairs(pairs)
    }
}

/// Whether some indicator has changed sign from `before` to `now` (or reached zero).
/// The directional-derivative Jacobian, when the FMU provides it and every input and
/// output is a Real (a discrete port has no derivative to give).
fn directional_of(
    md: &ModelDescription,
    states: &[&ScalarVariable],
    inputs: &[Channel],
    outputs: &[Channel],
) -> Result<Option<Directional>, String> {
    let provides = md
        .model_exchange
        .as_ref()
        .is_some_and(|me| me.provides_directional_derivative);
    let all_real = inputs.iter().chain(outputs).all(|c| c.kind == Kind::Real);
    if !provides || !all_real {
        return Ok(None);
    }
    let derivatives = md.derivatives.iter().map(|d| {
        md.variables
            .get(d.index.wrapping_sub(1))
            .map(|v| v.value_reference)
            .ok_or_else(|| format!("ModelStructure/Derivatives: no variable {}", d.index))
    });
    let unknowns = outputs
        .iter()
        .map(|c| Ok(c.vr))
        .chain(derivatives)
        .collect::<Result<_, String>>()?;
    let knowns = inputs
        .iter()
        .map(|c| c.vr)
        .chain(states.iter().map(|v| v.value_reference))
        .collect();
    Ok(Some(Directional { unknowns, knowns }))
}

fn crossed(before: &[f64], now: &[f64]) -> bool {
    before
        .iter()
        .zip(now)
        .any(|(b, n)| *n == 0.0 || (*n > 0.0) != (*b > 0.0))
}

impl ModelExchangeBlock {
    /// Instantiates `fmu` for Model Exchange as instance `name`, with the given start
    /// values (parameters) applied before each initialisation.
    pub fn new(
        fmu: &Fmu,
        name: &str,
        params: Params,
        start_values: Vec<StartValue>,
    ) -> Result<Self, String> {
        Self::new_in(fmu, name, params, start_values, Isolation::InProcess)
    }

    /// [`ModelExchangeBlock::new`] with the instance where `isolation` says.
    pub fn new_in(
        fmu: &Fmu,
        name: &str,
        params: Params,
        start_values: Vec<StartValue>,
        isolation: Isolation,
    ) -> Result<Self, String> {
        let md = &fmu.description;
        if md.model_exchange.is_none() {
            return Err("the FMU does not implement Model Exchange".into());
        }
        let shape = MeShape::of(md);
        let (in_specs, inputs) = ports(md, fmu.layout3.as_deref(), Causality::Input)?;
        let (out_specs, outputs) = ports(md, fmu.layout3.as_deref(), Causality::Output)?;
        let output_starts = md
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Output)
            .zip(&outputs)
            .map(|(v, c)| start_of(v, c.scale))
            .collect();
        let vars = state_variables(md)?;
        let slave = Instance::new(fmu, name, FmiInterface::ModelExchange, false, isolation)?;
        // FMI 2.0 allows asking for the nominals before initialisation; FMI 3.0 does
        // not, and an FMU refusing the call may take its instance out of service, so a
        // 3.0 FMU's nominals come from its description.
        let mut nominals = vec![1.0; vars.len()];
        let fmu_nominals = (!vars.is_empty()
            && fmu.layout3.is_none()
            && slave
                .get_nominals_of_continuous_states(&mut nominals)
                .is_ok())
        .then_some(nominals.as_slice());
        let (state_specs, states) = state_specs(md, &vars, fmu_nominals)?;
        let mut interface = Interface::new(MODEL_EXCHANGE, &params)
            .with_inputs(in_specs)
            .with_outputs(out_specs)
            .with_states(state_specs);
        for k in 1..=shape.event_indicators {
            interface = interface.zero_crossing(
                &format!("indicator{k}"),
                &format!("FMU event indicator {k} (an event where it changes sign)"),
            );
        }
        let directional = directional_of(md, &vars, &inputs, &outputs)?;
        let nx = states.len();
        let nz = shape.event_indicators;
        Ok(Self {
            interface,
            inputs,
            outputs,
            states,
            output_starts,
            feedthrough: feedthrough_of(md),
            start_values,
            completed_step_needed: shape.completed_integrator_step_needed,
            state: Mutex::new(State {
                column: vec![0.0; directional.as_ref().map_or(0, |d| d.unknowns.len())],
                slave,
                initialised: false,
                set_states: None,
                next_event_time: None,
                last_step: (f64::NAN, vec![0.0; nx]),
                z_before: vec![0.0; nz],
                z_now: vec![0.0; nz],
                event_at: None,
                raw_x: vec![0.0; nx],
                raw_dx: vec![0.0; nx],
            }),
            directional,
            failure: Mutex::new(None),
        })
    }

    fn record(&self, e: impl std::fmt::Display) {
        let mut f = self.failure.lock().unwrap_or_else(|p| p.into_inner());
        if f.is_none() {
            *f = Some(e.to_string());
        }
    }

    fn failed(&self) -> bool {
        self.failure
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .is_some()
    }

    /// Runs `f` on the instance unless the block failed before; a failure (of `f`, or a
    /// lock left poisoned) is recorded and gives `None`.
    fn with_fmu<R>(&self, f: impl FnOnce(&mut State) -> Result<R, String>) -> Option<R> {
        if self.failed() {
            return None;
        }
        let mut s: MutexGuard<'_, State> = match self.state.lock() {
            Ok(s) => s,
            Err(_) => {
                self.record("the FMU instance was left in an unknown state by an earlier failure");
                return None;
            }
        };
        match f(&mut s) {
            Ok(r) => Some(r),
            Err(e) => {
                self.record(e);
                None
            }
        }
    }

    /// Time, states (SI) and inputs (SI) into the FMU, in continuous-time mode.
    fn set_point(&self, s: &mut State, t: f64, x: &[f64], u: &[f64]) -> Result<(), CallError> {
        s.slave.set_time(t)?;
        if !x.is_empty() {
            for ((raw, &xi), c) in s.raw_x.iter_mut().zip(x).zip(&self.states) {
                *raw = (xi - c.scale.offset) / c.scale.factor;
            }
            s.slave.set_continuous_states(&s.raw_x)?;
        }
        write_inputs(&s.slave, &self.inputs, u)
    }

    fn read_states(&self, s: &mut State, x: &mut [f64]) -> Result<(), CallError> {
        if x.is_empty() {
            return Ok(());
        }
        s.slave.get_continuous_states(&mut s.raw_x)?;
        for ((xi, raw), c) in x.iter_mut().zip(&s.raw_x).zip(&self.states) {
            *xi = c.scale.factor * raw + c.scale.offset;
        }
        Ok(())
    }

    fn read_derivatives(&self, s: &mut State, dx: &mut [f64]) -> Result<(), CallError> {
        if dx.is_empty() {
            return Ok(());
        }
        s.slave.get_derivatives(&mut s.raw_dx)?;
        for ((d, raw), c) in dx.iter_mut().zip(&s.raw_dx).zip(&self.states) {
            *d = c.scale.factor * raw;
        }
        Ok(())
    }

    fn read_indicators(s: &State, z: &mut [f64]) -> Result<(), CallError> {
        if z.is_empty() {
            return Ok(());
        }
        s.slave.get_event_indicators(z)
    }

    /// `fmi2SetupExperiment`, start values, initialisation with the inputs `u` at `t0`,
    /// the initial event iteration; then continuous-time mode with the states read.
    fn initialise(&self, s: &mut State, t0: f64, u: &[f64]) -> Result<(), String> {
        if s.initialised {
            s.slave.reset()?;
        }
        s.initialised = false;
        s.slave.setup_experiment(None, t0, None)?;
        for v in &self.start_values {
            v.apply(&s.slave)?;
        }
        s.slave.enter_initialization_mode()?;
        write_inputs(&s.slave, &self.inputs, u)?;
        s.slave.exit_initialization_mode()?;
        // After initialisation a Model Exchange instance is in event mode.
        let info = event_iteration(&s.slave, t0)?;
        if info.terminate_simulation {
            return Err(format!(
                "the FMU asked to terminate at its initialisation (t = {t0} s)"
            ));
        }
        s.slave.enter_continuous_time_mode()?;
        let mut x = vec![0.0; self.states.len()];
        self.read_states(s, &mut x)?;
        s.next_event_time = info.next_event_time;
        let mut z = std::mem::take(&mut s.z_now);
        Self::read_indicators(s, &mut z)?;
        s.z_before.copy_from_slice(&z);
        s.z_now = z;
        s.last_step = (t0, x.clone());
        s.set_states = Some((t0, x));
        s.event_at = None;
        s.initialised = true;
        Ok(())
    }

    /// An event at `t` from states `x` (SI, updated in place) and inputs `u`: event mode,
    /// the iteration, continuous-time mode. Returns whether the FMU changed its states.
    fn handle_event(
        &self,
        s: &mut State,
        t: f64,
        x: &mut [f64],
        u: &[f64],
    ) -> Result<bool, String> {
        self.set_point(s, t, x, u)?;
        s.slave.enter_event_mode()?;
        let info = event_iteration(&s.slave, t)?;
        if info.terminate_simulation {
            return Err(format!(
                "the FMU asked to terminate the simulation at t = {t} s"
            ));
        }
        s.slave.enter_continuous_time_mode()?;
        if info.values_of_continuous_states_changed {
            self.read_states(s, x)?;
        }
        s.next_event_time = info.next_event_time;
        let mut z = std::mem::take(&mut s.z_now);
        Self::read_indicators(s, &mut z)?;
        s.z_before.copy_from_slice(&z);
        s.z_now = z;
        s.event_at = Some(t);
        Ok(info.values_of_continuous_states_changed)
    }

    /// The integrator places a located crossing within its time tolerance, possibly a
    /// hair before it; the FMU decides from the sign of its indicators and would then
    /// see no event. So the states are moved along their derivatives by doubling
    /// amounts from 1e-13 of the time scale until an indicator has changed sign (at
    /// most about 1e-6 of it: far below the tolerances). Returns whether `x` moved.
    fn step_past_crossing(
        &self,
        s: &mut State,
        t: f64,
        x: &mut [f64],
        u: &[f64],
    ) -> Result<bool, String> {
        let mut z = vec![0.0; s.z_before.len()];
        let mut dx = vec![0.0; x.len()];
        let mut delta = 1e-13 * t.abs().max(1.0);
        let mut moved = false;
        for _ in 0..MAX_NUDGES {
            self.set_point(s, t, x, u)?;
            Self::read_indicators(s, &mut z)?;
            if crossed(&s.z_before, &z) || x.is_empty() {
                return Ok(moved);
            }
            self.read_derivatives(s, &mut dx)?;
            for (xi, d) in x.iter_mut().zip(&dx) {
                *xi += d * delta;
            }
            moved = true;
            delta *= 2.0;
        }
        Ok(moved)
    }
}

impl Block for ModelExchangeBlock {
    fn interface(&self) -> &Interface {
        &self.interface
    }

    fn feedthrough(&self) -> Feedthrough {
        self.feedthrough.clone()
    }

    fn outputs_eval(&self, t: f64, x: &[f64], u: &[f64], y: &mut [f64]) {
        let ok = self.with_fmu(|s| {
            if !s.initialised {
                y.copy_from_slice(&self.output_starts);
                return Ok(());
            }
            self.set_point(s, t, x, u)?;
            Ok(read_channels(&s.slave, &self.outputs, y)?)
        });
        if ok.is_none() {
            y.fill(f64::NAN);
        }
    }

    fn derivatives(&self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        let ok = self.with_fmu(|s| {
            if !s.initialised {
                // Unknown before the run initialises the FMU (an analysis that does not
                // simulate sees non-finite rates, not made-up ones).
                dx.fill(f64::NAN);
                return Ok(());
            }
            self.set_point(s, t, x, u)?;
            Ok(self.read_derivatives(s, dx)?)
        });
        if ok.is_none() {
            dx.fill(f64::NAN);
        }
    }

    /// From `fmi2GetDirectionalDerivative` when the FMU provides it (one column per input
    /// and state, converted to SI), else finite differences.
    fn jacobian(&self, t: f64, x: &[f64], u: &[f64], jac: &mut dyn BlockJacobian) -> bool {
        let Some(d) = &self.directional else {
            return false;
        };
        let ok = self.with_fmu(|s| {
            if !s.initialised {
                // Unknown before the run initialises the FMU, as the derivatives are
                // (the assembly asks here, with any sink, whether a Jacobian exists).
                for k in 0..self.states.len() {
                    jac.dx_dx(k, k, f64::NAN);
                }
                return Ok(true);
            }
            self.set_point(s, t, x, u)?;
            let (nu, ny) = (self.inputs.len(), self.outputs.len());
            for (j, &known) in d.knowns.iter().enumerate() {
                s.slave
                    .get_directional_derivative(&d.unknowns, &[known], &[1.0], &mut s.column)?;
                let known_factor = if j < nu {
                    self.inputs[j].scale.factor
                } else {
                    self.states[j - nu].scale.factor
                };
                for (i, &raw) in s.column.iter().enumerate() {
                    if raw == 0.0 {
                        continue;
                    }
                    // SI: unknown = factor·raw (+ offset), known likewise
                    let v = if i < ny {
                        self.outputs[i].scale.factor * raw / known_factor
                    } else {
                        self.states[i - ny].scale.factor * raw / known_factor
                    };
                    match (i < ny, j < nu) {
                        (true, true) => jac.dy_du(i, j, v),
                        (true, false) => jac.dy_dx(i, j - nu, v),
                        (false, true) => jac.dx_du(i - ny, j, v),
                        (false, false) => jac.dx_dx(i - ny, j - nu, v),
                    }
                }
            }
            Ok(true)
        });
        ok.unwrap_or(false)
    }

    fn zero_crossings(&self, t: f64, x: &[f64], u: &[f64], g: &mut [f64]) {
        let ok = self.with_fmu(|s| {
            if !s.initialised {
                g.fill(1.0);
                return Ok(());
            }
            self.set_point(s, t, x, u)?;
            Ok(Self::read_indicators(s, g)?)
        });
        if ok.is_none() {
            g.fill(f64::NAN);
        }
    }

    fn on_event(&self, _index: usize, t: f64, x: &mut [f64], u: &[f64]) -> bool {
        self.with_fmu(|s| {
            if !s.initialised || s.event_at == Some(t) {
                return Ok(false);
            }
            let moved = self.step_past_crossing(s, t, x, u)?;
            Ok(self.handle_event(s, t, x, u)? || moved)
        })
        .unwrap_or(false)
    }

    fn next_time_event(&self, t: f64) -> Option<f64> {
        let s = self.state.lock().ok()?;
        s.next_event_time.filter(|te| *te > t && s.initialised)
    }

    fn failure(&self) -> Option<String> {
        self.failure
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .clone()
    }

    fn sampled(&self) -> Option<&dyn SampledSubsystem> {
        Some(self)
    }
}

impl SampledSubsystem for ModelExchangeBlock {
    fn sample_inputs(&self, t: f64, u: &[f64], start: bool) -> Result<bool, String> {
        let failure = || {
            self.failure
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .clone()
                .unwrap_or_else(|| "the FMU failed".into())
        };
        let event = self.with_fmu(|s| {
            if start {
                self.initialise(s, t, u)?;
                return Ok(true);
            }
            if !s.initialised || s.next_event_time != Some(t) {
                return Ok(false);
            }
            // The states are continuous up to the time event: those of the step that
            // ended on it.
            let mut x = s.last_step.1.clone();
            if self.handle_event(s, t, &mut x, u)? {
                s.set_states = Some((t, x));
            }
            Ok(true)
        });
        event.ok_or_else(failure)
    }

    fn states_set_at(&self, t: f64, x: &mut [f64]) -> bool {
        let Ok(s) = self.state.lock() else {
            return false;
        };
        match &s.set_states {
            Some((ts, xs)) if *ts == t && xs.len() == x.len() => {
                x.copy_from_slice(xs);
                true
            }
            _ => false,
        }
    }

    fn completed_step(&self, t: f64, x: &mut [f64], u: &[f64]) -> Result<bool, String> {
        let changed = self.with_fmu(|s| {
            if !s.initialised {
                return Ok(false);
            }
            self.set_point(s, t, x, u)?;
            let mut z = std::mem::take(&mut s.z_before);
            z.copy_from_slice(&s.z_now);
            s.z_before = z;
            let mut z = std::mem::take(&mut s.z_now);
            Self::read_indicators(s, &mut z)?;
            s.z_now = z;
            s.last_step.0 = t;
            s.last_step.1.copy_from_slice(x);
            if s.event_at != Some(t) {
                s.event_at = None;
            }
            if !self.completed_step_needed {
                return Ok(false);
            }
            let request = s.slave.completed_integrator_step()?;
            if request.terminate_simulation {
                return Err(format!(
                    "the FMU asked to terminate the simulation at t = {t} s"
                ));
            }
            if !request.enter_event_mode {
                return Ok(false);
            }
            self.handle_event(s, t, x, u)
        });
        match changed {
            Some(c) => Ok(c),
            None => Err(self.failure().unwrap_or_else(|| "the FMU failed".into())),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use spindle_fmi::description::{Unknown, Variability};

    fn var(name: &str, causality: Causality) -> ScalarVariable {
        ScalarVariable {
            name: name.into(),
            value_reference: 0,
            description: None,
            causality,
            variability: Variability::Continuous,
            initial: None,
            ty: VariableType::Real {
                unit: None,
                start: None,
                derivative: None,
                nominal: None,
            },
        }
    }

    fn with_outputs(deps: Vec<Option<Vec<usize>>>) -> ModelDescription {
        let mut md = ModelDescription::new("M", "{0}");
        // 1 u1, 2 u2, 3 y1, 4 y2
        md.variables = vec![
            var("u1", Causality::Input),
            var("u2", Causality::Input),
            var("y1", Causality::Output),
            var("y2", Causality::Output),
        ];
        md.outputs = deps
            .into_iter()
            .enumerate()
            .map(|(k, d)| Unknown {
                index: 3 + k,
                dependencies: d,
                dependencies_kind: None,
            })
            .collect();
        md
    }

    #[test]
    fn feedthrough_follows_the_declared_output_dependencies() {
        let md = with_outputs(vec![Some(vec![]), Some(vec![2])]);
        assert_eq!(feedthrough_of(&md), Feedthrough::Pairs(vec![(1, 1)]));
        // A state-only output and one on both inputs.
        let md = with_outputs(vec![Some(vec![]), Some(vec![1, 2])]);
        assert_eq!(
            feedthrough_of(&md),
            Feedthrough::Pairs(vec![(1, 0), (1, 1)])
        );
        let md = with_outputs(vec![Some(vec![]), Some(vec![])]);
        assert_eq!(feedthrough_of(&md), Feedthrough::None);
    }

    #[test]
    fn without_dependencies_every_output_may_depend_on_every_input() {
        assert_eq!(
            feedthrough_of(&with_outputs(vec![None, None])),
            Feedthrough::All
        );
        // No ModelStructure/Outputs entry at all.
        assert_eq!(feedthrough_of(&with_outputs(vec![])), Feedthrough::All);
    }

    #[test]
    fn states_come_from_the_derivative_attributes_with_their_nominals() {
        let mut md = ModelDescription::new("M", "{0}");
        let mut x = var("x", Causality::Local);
        if let VariableType::Real { nominal, start, .. } = &mut x.ty {
            *nominal = Some(1e-3);
            *start = Some(0.5);
        }
        let mut der = var("der(x)", Causality::Local);
        if let VariableType::Real { derivative, .. } = &mut der.ty {
            *derivative = Some(1);
        }
        md.variables = vec![x, der];
        md.derivatives = vec![Unknown {
            index: 2,
            dependencies: None,
            dependencies_kind: None,
        }];
        let vars_of = |md: &ModelDescription| -> Vec<ScalarVariable> {
            state_variables(md).unwrap().into_iter().cloned().collect()
        };
        let owned = vars_of(&md);
        let vars: Vec<&ScalarVariable> = owned.iter().collect();
        assert_eq!(vars.len(), 1);
        assert_eq!(vars[0].name, "x");
        let (specs, _) = state_specs(&md, &vars, None).unwrap();
        assert_eq!((specs[0].start, specs[0].nominal), (0.5, 1e-3));
        assert_eq!(specs[0].name, "x");
        // A state that is an output too is named apart from the port.
        md.variables[0].causality = Causality::Output;
        let owned = vars_of(&md);
        let vars: Vec<&ScalarVariable> = owned.iter().collect();
        let (specs, _) = state_specs(&md, &vars, None).unwrap();
        assert_eq!(specs[0].name, "x_state");
        md.variables[0].causality = Causality::Local;
        let (specs, _) = state_specs(&md, &vars, Some(&[20.0])).unwrap();
        assert_eq!(specs[0].nominal, 20.0);
        // A derivative pointing nowhere is an error, not a panic.
        md.derivatives[0].index = 7;
        assert!(state_variables(&md).is_err());
    }
}
