//! A running model behind an FMU instance: exact stops at communication points, plus
//! *speculation* for masters that simply step through a run.
//!
//! `spindle simulate` integrates freely to the stop time and interpolates its output
//! grid (`Simulation::run`). An FMU that stopped the integrator exactly at every
//! communication point would both cost more (20 000 stops where the integrator wants
//! 8 000 steps) and differ from the native result by the integration error. So when a
//! stop time is known and the master has not interfered, the first `fmi2DoStep` runs the
//! same `Simulation::run` to the stop time on the communication grid `t + k·h` and
//! later steps only move a cursor through the recorded rows — the results are then the
//! native ones, bit for bit. Any interaction (setting an input or a parameter, getting
//! or setting the FMU state, a step that is not on the grid) first *materialises* the
//! exact state: the integrator is restored to where the speculation began and advanced
//! with an exact stop to the current communication point; from there on steps are exact
//! stops. A speculation that had to be abandoned makes the next one wait for a longer
//! run of undisturbed steps, and after three the instance stops speculating.

use spindle_components::simulation::SimulationSnapshot;
use spindle_components::{Simulation, TimeSeries};

/// Rows × columns recorded by one speculation at most (memory bound, 8 bytes each).
const MAX_SPECULATED_VALUES: usize = 20_000_000;
/// Abandoned speculations after which an instance steps exactly only.
const MAX_ABANDONED: u32 = 3;

struct Speculation {
    /// The exact integrator state where the speculation began.
    snapshot: SimulationSnapshot,
    table: TimeSeries,
    /// Row of `table` holding the values at the current communication point.
    row: usize,
}

/// Counters of the speculation policy; part of the FMU state so that a restored state
/// continues exactly like the original.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Policy {
    /// Undisturbed steps in a row.
    pub quiet: u64,
    /// Undisturbed steps needed before speculating.
    pub need: u64,
    pub abandoned: u32,
}

pub struct Run {
    pub sim: Simulation,
    /// The FMU's current communication point (the integrator may be ahead of it while
    /// speculating).
    pub t_comm: f64,
    /// Stop time from `fmi2SetupExperiment`; no speculation without one.
    pub horizon: Option<f64>,
    /// Indices into `System::variables` of the top-level outputs.
    record: Option<Vec<usize>>,
    n_outputs: usize,
    spec: Option<Speculation>,
    pub policy: Policy,
    pub speculation_enabled: bool,
    /// Events up to this time have been reported (`logEvents`).
    events_reported_to: f64,
}

/// What `Run::save` writes.
#[derive(serde::Serialize, serde::Deserialize)]
struct Saved {
    snapshot: SimulationSnapshot,
    t_comm: f64,
    policy: Policy,
}

impl Run {
    pub fn new(
        sim: Simulation,
        horizon: Option<f64>,
        output_names: &[String],
        state_names: &[String],
    ) -> Self {
        let vars: Vec<&str> = sim
            .system()
            .variables()
            .iter()
            .map(|v| v.name.as_str())
            .collect();
        let find = |n: &String| vars.iter().position(|v| v == n);
        // Only the outputs are recorded while integrating ahead (recording the states
        // too costs a third more); reading a state materialises the exact state.
        let _ = state_names;
        let record: Option<Vec<usize>> = output_names.iter().map(find).collect();
        Self {
            t_comm: sim.t(),
            sim,
            horizon,
            record,
            n_outputs: output_names.len(),
            spec: None,
            policy: Policy::default(),
            speculation_enabled: true,
            events_reported_to: f64::NEG_INFINITY,
        }
    }

    /// Descriptions of the events handled since the last call, up to the communication
    /// point (for `logEvents`).
    pub fn take_events(&mut self) -> Vec<String> {
        let (from, to) = (self.events_reported_to, self.t_comm);
        // The log is in time order: look back from its end only as far as needed.
        let ev = self.sim.events();
        let first = ev.iter().rposition(|e| e.t <= from).map_or(0, |i| i + 1);
        let out = ev[first..]
            .iter()
            .filter(|e| e.t <= to)
            .map(|e| {
                format!(
                    "event at t = {}: zero crossings {:?} (directions {:?})",
                    e.t, e.fired, e.directions
                )
            })
            .collect();
        self.events_reported_to = to;
        out
    }

    pub fn speculating(&self) -> bool {
        self.spec.is_some()
    }

    /// Brings the integrator back to an exact stop at the communication point.
    pub fn materialise(&mut self) -> Result<(), String> {
        if let Some(spec) = self.spec.take() {
            self.policy.abandoned += 1;
            self.policy.need = if self.policy.abandoned >= MAX_ABANDONED {
                u64::MAX
            } else {
                (self.policy.need.max(1)) * 8
            };
            self.sim
                .restore(&spec.snapshot)
                .map_err(|e| e.to_string())?;
            self.sim
                .advance_to(self.t_comm)
                .map_err(|e| e.to_string())?;
        }
        self.policy.quiet = 0;
        Ok(())
    }

    /// The row of the speculation table at time `t`, at or after `from`.
    fn find_row(table: &TimeSeries, from: usize, t: f64) -> Option<usize> {
        let eps = 4.0 * f64::EPSILON * t.abs().max(1.0);
        let mut k = from;
        while k < table.time.len() && table.time[k] < t - eps {
            k += 1;
        }
        if k < table.time.len() && (table.time[k] - t).abs() <= eps {
            // After an event the table holds the values before and after it: take the last.
            while k + 1 < table.time.len() && table.time[k + 1] == table.time[k] {
                k += 1;
            }
            Some(k)
        } else {
            None
        }
    }

    // `!(a <= b)` is meant: NaN must refuse too.
    #[allow(clippy::neg_cmp_op_on_partial_ord, clippy::nonminimal_bool)]
    fn try_speculate(&mut self, t: f64) -> bool {
        let (Some(horizon), Some(record)) = (self.horizon, self.record.as_ref()) else {
            return false;
        };
        let h = t - self.t_comm;
        let rows = ((horizon - self.t_comm) / h).ceil();
        if !self.speculation_enabled
            || self.policy.quiet < self.policy.need
            || self.sim.t() != self.t_comm
            || !(t <= horizon)
            || !(h > 0.0)
            || !(rows.is_finite()
                && rows * (record.len().max(1) as f64) <= MAX_SPECULATED_VALUES as f64)
        {
            return false;
        }
        let snapshot = self.sim.snapshot();
        let record = record.clone();
        match self.sim.run(horizon, h, Some(&record), None) {
            Ok(table) => match Self::find_row(&table, 0, t) {
                Some(row) => {
                    self.spec = Some(Speculation {
                        snapshot,
                        table,
                        row,
                    });
                    true
                }
                None => {
                    let _ = self.sim.restore(&snapshot);
                    false
                }
            },
            Err(_) => {
                // Let the exact stepping meet the failure where it happens.
                let _ = self.sim.restore(&snapshot);
                false
            }
        }
    }

    /// `fmi2DoStep` to `t`.
    pub fn advance_to(&mut self, t: f64) -> Result<(), (String, f64)> {
        if let Some(spec) = &mut self.spec {
            if let Some(row) = Self::find_row(&spec.table, spec.row, t) {
                spec.row = row;
                self.t_comm = t;
                self.policy.quiet += 1;
                return Ok(());
            }
            self.materialise().map_err(|e| (e, self.t_comm))?;
        }
        if self.try_speculate(t) {
            self.t_comm = t;
            self.policy.quiet += 1;
            return Ok(());
        }
        match self.sim.advance_to(t) {
            Ok(()) => {
                self.t_comm = t;
                self.policy.quiet += 1;
                Ok(())
            }
            Err(e) => {
                self.t_comm = self.sim.t();
                Err((e.to_string(), self.sim.t()))
            }
        }
    }

    /// Top-level outputs at the communication point.
    pub fn outputs(&mut self) -> Vec<f64> {
        match &self.spec {
            Some(s) => s.table.columns[..self.n_outputs]
                .iter()
                .map(|c| c[s.row])
                .collect(),
            None => self.sim.outputs(),
        }
    }

    /// Continuous state `i` at the communication point (reading one while integrating
    /// ahead brings the integrator back to an exact stop there first).
    pub fn state(&mut self, i: usize) -> Option<f64> {
        if self.spec.is_some() && self.materialise().is_err() {
            return None;
        }
        self.sim.unknowns().get(i).copied()
    }

    /// The continuous states' derivatives at the communication point (materialising
    /// first, as [`Run::state`] does).
    pub fn derivatives(&mut self) -> Result<Vec<f64>, String> {
        if self.spec.is_some() {
            self.materialise()?;
        }
        Ok(self.sim.state_derivatives())
    }

    pub fn save(&mut self) -> Result<Vec<u8>, String> {
        self.materialise()?;
        super::bytes::to_bytes(&Saved {
            snapshot: self.sim.snapshot(),
            t_comm: self.t_comm,
            policy: self.policy.clone(),
        })
        .map_err(|e| format!("cannot encode the state: {e}"))
    }

    /// Restores a state; returns the restored snapshot (for its inputs and parameters).
    pub fn load(&mut self, bytes: &[u8]) -> Result<SimulationSnapshot, String> {
        let s: Saved = super::bytes::from_bytes(bytes)
            .map_err(|e| format!("the state cannot be decoded: {e}"))?;
        self.spec = None;
        self.sim.restore(&s.snapshot).map_err(|e| e.to_string())?;
        self.t_comm = s.t_comm;
        self.policy = s.policy;
        Ok(s.snapshot)
    }
}
