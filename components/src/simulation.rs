//! Driving a built [`System`] with the BDF integrator: exact stops, events, recording.
//! The CLI, the FMU runtime and the TestBench all go through this one driver.

use std::fmt;

use spindle_solver::{Options, SolverError, Stats};

use crate::assembly::System;

/// A failed simulation: the solver's error, or a misuse of the driver.
#[derive(Clone, Debug, PartialEq)]
pub enum SimError {
    Solver(SolverError),
    InvalidRequest(String),
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::Solver(e) => write!(f, "{e}"),
            SimError::InvalidRequest(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for SimError {}

impl From<SolverError> for SimError {
    fn from(e: SolverError) -> Self {
        SimError::Solver(e)
    }
}

/// Recorded results: one time column and named value columns, SI.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TimeSeries {
    pub names: Vec<String>,
    pub time: Vec<f64>,
    /// `columns[k][i]` is variable `names[k]` at `time[i]`.
    pub columns: Vec<Vec<f64>>,
    pub stats: Stats,
}

impl TimeSeries {
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|k| self.columns[k].as_slice())
    }
    /// Last value of a column; `NaN` when the name is unknown or the series empty.
    pub fn last(&self, name: &str) -> f64 {
        self.column(name)
            .and_then(|c| c.last().copied())
            .unwrap_or(f64::NAN)
    }
}

/// A running simulation of one system.
pub struct Simulation {
    _private: (),
}

impl Simulation {
    /// Starts at `t0` from the system's initial values (consistent initialisation of
    /// the algebraic unknowns is done here).
    pub fn new(system: System, t0: f64, options: Options) -> Result<Self, SimError> {
        let _ = (system, t0, options);
        todo!()
    }
    pub fn t(&self) -> f64 {
        todo!()
    }
    pub fn unknowns(&self) -> &[f64] {
        todo!()
    }
    pub fn system(&self) -> &System {
        todo!()
    }
    /// Sets a top-level input; a changed value restarts the integrator at the current time.
    pub fn set_input(&mut self, index: usize, value: f64) {
        todo!("{index} {value}")
    }
    /// Changes a parameter (see [`System::set_parameter`]) and restarts the integrator.
    pub fn set_parameter(&mut self, path: &str, value: crate::ParamValue) -> Result<(), SimError> {
        todo!("{path} {value:?}")
    }
    /// Advances exactly to `t` (never past it), handling events on the way.
    pub fn advance_to(&mut self, t: f64) -> Result<(), SimError> {
        todo!("{t}")
    }
    /// Top-level outputs at the current time.
    pub fn outputs(&mut self) -> Vec<f64> {
        todo!()
    }
    /// Runs to `t_stop`, recording the variables with the given indices into
    /// [`System::variables`] (all when `None`) at `t0 + k·interval` and at `t_stop`.
    /// `progress` is called with the current time now and then.
    pub fn run(
        &mut self,
        t_stop: f64,
        interval: f64,
        variables: Option<&[usize]>,
        progress: Option<&mut dyn FnMut(f64)>,
    ) -> Result<TimeSeries, SimError> {
        let _ = (t_stop, interval, variables, progress);
        todo!()
    }
    pub fn stats(&self) -> &Stats {
        todo!()
    }
}
