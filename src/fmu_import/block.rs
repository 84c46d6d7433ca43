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

use spindle_components::{Block, Feedthrough, Interface, Params, SampledSubsystem};
use spindle_fmi::description::Causality;
use spindle_fmi::import::{CallError, Fmu, Interface as FmiInterface};

use super::instance::{Instance, Isolation};
use spindle_fmi::types::fmi2Status;

use super::ports::{ports, read_channels, start_of, write_inputs, Channel, Kind};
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
    /// Step in Gauss–Seidel order ([`spindle_components::SampledSubsystem::gauss_seidel`]) instead of Jacobi.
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

/// What changes during a run.
struct State {
    slave: Instance,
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
        Self::new_in(
            fmu,
            name,
            step,
            master,
            params,
            start_values,
            Isolation::InProcess,
        )
    }

    /// [`CoSimulationBlock::new`] with the instance where `isolation` says.
    pub fn new_in(
        fmu: &Fmu,
        name: &str,
        step: f64,
        master: Master,
        params: Params,
        start_values: Vec<StartValue>,
        isolation: Isolation,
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
        let (in_specs, inputs) = ports(md, fmu.layout3.as_deref(), Causality::Input)?;
        let (out_specs, outputs) = ports(md, fmu.layout3.as_deref(), Causality::Output)?;
        let initial: Vec<f64> = md
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Output)
            .zip(&outputs)
            .map(|(v, c)| start_of(v, c.scale))
            .collect();
        let slave = Instance::new(fmu, name, FmiInterface::CoSimulation, false, isolation)?;
        // The outputs are read after every step, their Reals in one call (`ports`).
        let real_outputs: Vec<u32> = outputs
            .iter()
            .filter(|c| c.kind == Kind::Real)
            .map(|c| c.vr)
            .collect();
        slave.read_after_steps(&real_outputs);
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

    fn set_inputs(&self, slave: &Instance, u: &[f64]) -> Result<(), CallError> {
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

    fn sampled(&self) -> Option<&dyn SampledSubsystem> {
        Some(self)
    }
}

impl SampledSubsystem for CoSimulationBlock {
    fn gauss_seidel(&self) -> bool {
        self.master.gauss_seidel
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
