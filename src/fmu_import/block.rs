//! `Fmi.CoSimulation`: an imported Co-Simulation FMU as a block of a netlist, stepped
//! as a sampled subsystem. At each communication point `t_k = t0 + k·h` (a time event)
//! every FMU block first steps from `t_{k-1}` to `t_k` with the inputs it sampled at
//! `t_{k-1}` and reads its outputs (Jacobi order: all step before any is given new
//! inputs), then samples its inputs at `t_k` from the system evaluated with the new
//! outputs. Outputs are held constant between points (zero-order hold), so the FMU
//! block has no feedthrough and the native blocks are integrated exactly in between.

use std::sync::{Mutex, MutexGuard};

use spindle_components::{Block, Feedthrough, Interface, Params};
use spindle_fmi::description::Causality;
use spindle_fmi::import::{CallError, Fmu, Interface as FmiInterface, Slave};

use super::ports::{ports, read_channels, start_of, write_inputs, Channel};
use super::StartValue;

/// The class name of the block in netlists.
pub const CO_SIMULATION: &str = "Fmi.CoSimulation";

/// Communication points closer than this fraction of a step count as that point.
const GRID_SLACK: f64 = 1e-9;

/// What changes during a run.
struct State {
    slave: Slave,
    initialised: bool,
    t0: f64,
    /// Index of the last communication point reached.
    k: u64,
    outputs: Vec<f64>,
}

/// An imported Co-Simulation FMU as a block.
pub struct CoSimulationBlock {
    interface: Interface,
    step: f64,
    inputs: Vec<Channel>,
    outputs: Vec<Channel>,
    start_values: Vec<StartValue>,
    state: Mutex<State>,
}

impl CoSimulationBlock {
    /// Instantiates `fmu` as instance `name` communicating every `step` seconds, with
    /// the given start values (parameters) applied before each initialisation.
    pub fn new(
        fmu: &Fmu,
        name: &str,
        step: f64,
        params: Params,
        start_values: Vec<StartValue>,
    ) -> Result<Self, String> {
        if !(step.is_finite() && step > 0.0) {
            return Err(format!("communicationStep must be positive, not {step}"));
        }
        let md = &fmu.description;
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
            inputs,
            outputs,
            start_values,
            state: Mutex::new(State {
                slave,
                initialised: false,
                t0: 0.0,
                k: 0,
                outputs: initial,
            }),
        })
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
        let e = |e: CallError| e.to_string();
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
        self.read_outputs(s).map_err(e)
    }

    fn set_inputs(&self, slave: &Slave, u: &[f64]) -> Result<(), CallError> {
        write_inputs(slave, &self.inputs, u)
    }

    fn read_outputs(&self, s: &mut State) -> Result<(), CallError> {
        read_channels(&s.slave, &self.outputs, &mut s.outputs)
    }
}

impl Block for CoSimulationBlock {
    fn interface(&self) -> &Interface {
        &self.interface
    }

    fn feedthrough(&self) -> Feedthrough {
        Feedthrough::None
    }

    fn outputs_eval(&self, _t: f64, _x: &[f64], _u: &[f64], y: &mut [f64]) {
        y.copy_from_slice(&self.state().outputs);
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
        s.slave
            .do_step(from, next - from)
            .map_err(|e| e.to_string())?;
        s.k += 1;
        self.read_outputs(&mut s).map_err(|e| e.to_string())
    }

    fn sample_inputs(&self, t: f64, u: &[f64], start: bool) -> Result<bool, String> {
        let mut s = self.state();
        if start {
            self.initialise(&mut s, t, u)?;
        } else if (t - self.point(&s, s.k)).abs() <= GRID_SLACK * self.step {
            self.set_inputs(&s.slave, u).map_err(|e| e.to_string())?;
        }
        Ok(true)
    }
}
