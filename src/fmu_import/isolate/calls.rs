//! The FMI calls of an isolated instance, each one request to its host (set calls
//! batched with the next call that waits).

use spindle_fmi::import::{CallError, EventInfo, StepRequest};
use spindle_fmi::types::fmi2Status;

use super::protocol::{Dec, Enc, Malformed, Op};
use super::HostProxy;

/// The calls of [`spindle_fmi::import::Slave`], each one request to the host.
impl HostProxy {
    fn unit(&self, op: Op, args: impl FnOnce(&mut Enc)) -> Result<(), CallError> {
        self.call(op, args, |_| Ok(()))
    }
    pub fn setup_experiment(
        &self,
        tol: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Result<(), CallError> {
        self.time.set(Some(start));
        self.unit(Op::SetupExperiment, |e| {
            e.opt_f64(tol).f64(start).opt_f64(stop);
        })
    }
    pub fn enter_initialization_mode(&self) -> Result<(), CallError> {
        self.unit(Op::EnterInitializationMode, |_| {})
    }
    pub fn exit_initialization_mode(&self) -> Result<(), CallError> {
        self.unit(Op::ExitInitializationMode, |_| {})
    }
    pub fn terminate(&self) -> Result<(), CallError> {
        self.unit(Op::Terminate, |_| {})
    }
    pub fn reset(&self) -> Result<(), CallError> {
        self.unit(Op::Reset, |_| {})
    }
    /// The Real variables read after every step: the host reads them right after
    /// `fmi2DoStep` and sends them with its reply, so that reading them next costs no
    /// second round trip (the FMU sees the same calls, in the same order).
    pub fn read_after_steps(&self, vrs: &[u32]) {
        *self.after_steps.borrow_mut() = vrs.to_vec();
    }
    /// The values read ahead after the last step, if any.
    fn take_read_ahead(&self, d: &mut Dec) -> Result<(), Malformed> {
        let values = if d.bool()? { Some(d.f64s()?) } else { None };
        *self.read_ahead.borrow_mut() = values;
        Ok(())
    }
    pub fn do_step(&self, t: f64, h: f64) -> Result<fmi2Status, CallError> {
        self.time.set(Some(t));
        let after = self.after_steps.borrow().clone();
        let s = self.call(
            Op::DoStep,
            |e| {
                e.f64(t).f64(h).u32s(&after);
            },
            |d| {
                let s = d.i32().map(fmi2Status)?;
                self.take_read_ahead(d)?;
                Ok(s)
            },
        )?;
        self.time.set(Some(t + h));
        Ok(s)
    }
    pub fn do_step_or_terminate(&self, t: f64, h: f64) -> Result<Option<f64>, CallError> {
        self.time.set(Some(t));
        let after = self.after_steps.borrow().clone();
        let last = self.call(
            Op::DoStepOrTerminate,
            |e| {
                e.f64(t).f64(h).u32s(&after);
            },
            |d| {
                let last = d.opt_f64()?;
                self.take_read_ahead(d)?;
                Ok(last)
            },
        )?;
        self.time.set(Some(last.unwrap_or(t + h)));
        Ok(last)
    }
    pub fn get_real(&self, vrs: &[u32]) -> Result<Vec<f64>, CallError> {
        let mut out = vec![0.0; vrs.len()];
        self.get_real_into(vrs, &mut out).map(|_| out)
    }
    pub fn get_real_into(&self, vrs: &[u32], out: &mut [f64]) -> Result<(), CallError> {
        let ahead = self.read_ahead.borrow_mut().take();
        if let Some(values) = ahead {
            if values.len() == out.len() && *self.after_steps.borrow() == vrs {
                out.copy_from_slice(&values);
                return Ok(());
            }
        }
        self.call(
            Op::GetReal,
            |e| {
                e.u32s(vrs);
            },
            |d| d.f64s_into(out),
        )
    }
    pub fn set_real(&self, vrs: &[u32], values: &[f64]) -> Result<(), CallError> {
        self.post(Op::SetReal, |e| {
            e.u32s(vrs).f64s(values);
        })
    }
    pub fn get_integer(&self, vrs: &[u32]) -> Result<Vec<i32>, CallError> {
        self.call(
            Op::GetInteger,
            |e| {
                e.u32s(vrs);
            },
            |d| d.i32s(),
        )
    }
    pub fn set_integer(&self, vrs: &[u32], values: &[i32]) -> Result<(), CallError> {
        self.post(Op::SetInteger, |e| {
            e.u32s(vrs).i32s(values);
        })
    }
    pub fn get_boolean(&self, vrs: &[u32]) -> Result<Vec<bool>, CallError> {
        self.call(
            Op::GetBoolean,
            |e| {
                e.u32s(vrs);
            },
            |d| d.bools(),
        )
    }
    pub fn set_boolean(&self, vrs: &[u32], values: &[bool]) -> Result<(), CallError> {
        self.post(Op::SetBoolean, |e| {
            e.u32s(vrs).bools(values);
        })
    }
    pub fn set_string(&self, vrs: &[u32], values: &[&str]) -> Result<(), CallError> {
        self.post(Op::SetString, |e| {
            e.u32s(vrs).u32(values.len() as u32);
            for v in values {
                e.str(v);
            }
        })
    }
    pub fn enter_event_mode(&self) -> Result<(), CallError> {
        self.unit(Op::EnterEventMode, |_| {})
    }
    pub fn enter_continuous_time_mode(&self) -> Result<(), CallError> {
        self.unit(Op::EnterContinuousTimeMode, |_| {})
    }
    pub fn new_discrete_states(&self) -> Result<EventInfo, CallError> {
        self.call(
            Op::NewDiscreteStates,
            |_| {},
            |d| {
                Ok(EventInfo {
                    new_discrete_states_needed: d.bool()?,
                    terminate_simulation: d.bool()?,
                    nominals_of_continuous_states_changed: d.bool()?,
                    values_of_continuous_states_changed: d.bool()?,
                    next_event_time: d.opt_f64()?,
                })
            },
        )
    }
    pub fn completed_integrator_step(&self) -> Result<StepRequest, CallError> {
        self.call(
            Op::CompletedIntegratorStep,
            |_| {},
            |d| {
                Ok(StepRequest {
                    enter_event_mode: d.bool()?,
                    terminate_simulation: d.bool()?,
                })
            },
        )
    }
    pub fn set_time(&self, t: f64) -> Result<(), CallError> {
        self.time.set(Some(t));
        self.post(Op::SetTime, |e| {
            e.f64(t);
        })
    }
    pub fn set_continuous_states(&self, x: &[f64]) -> Result<(), CallError> {
        self.post(Op::SetContinuousStates, |e| {
            e.f64s(x);
        })
    }
    fn get_vector(&self, op: Op, out: &mut [f64]) -> Result<(), CallError> {
        let n = u32::try_from(out.len()).unwrap_or(u32::MAX);
        self.call(
            op,
            |e| {
                e.u32(n);
            },
            |d| d.f64s_into(out),
        )
    }
    pub fn get_derivatives(&self, out: &mut [f64]) -> Result<(), CallError> {
        self.get_vector(Op::GetDerivatives, out)
    }
    pub fn get_event_indicators(&self, out: &mut [f64]) -> Result<(), CallError> {
        self.get_vector(Op::GetEventIndicators, out)
    }
    pub fn get_continuous_states(&self, out: &mut [f64]) -> Result<(), CallError> {
        self.get_vector(Op::GetContinuousStates, out)
    }
    pub fn get_nominals_of_continuous_states(&self, out: &mut [f64]) -> Result<(), CallError> {
        self.get_vector(Op::GetNominalsOfContinuousStates, out)
    }
    pub fn save_state(&self) -> Result<(), CallError> {
        self.unit(Op::SaveState, |_| {})
    }
    pub fn restore_saved_state(&self) -> Result<(), CallError> {
        self.unit(Op::RestoreSavedState, |_| {})
    }
    pub fn serialize_state(&self) -> Result<Vec<u8>, CallError> {
        self.call(
            Op::SerializeState,
            |_| {},
            |d| d.bytes().map(<[u8]>::to_vec),
        )
    }
    pub fn restore_serialized(&self, bytes: &[u8]) -> Result<(), CallError> {
        self.unit(Op::RestoreSerialized, |e| {
            e.bytes(bytes);
        })
    }
    pub fn get_directional_derivative(
        &self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Result<(), CallError> {
        self.call(
            Op::GetDirectionalDerivative,
            |e| {
                e.u32s(unknowns).u32s(knowns).f64s(dv_known);
            },
            |d| d.f64s_into(dv_unknown),
        )
    }
}
