//! A model behind a Model Exchange instance: the built system evaluated at the time and
//! continuous states the importer sets, instead of integrated by Spindle.
//!
//! The system's unknowns are `[block states…, tear variables…]`; the importer sees only
//! the states, so the tear variables are solved (Newton on the algebraic-loop residual,
//! [`System::solve_tears`]) whenever an evaluation needs them at a new time, new states
//! or new inputs, starting from their last solution.
//!
//! Events: the importer locates sign changes of the event indicators (the blocks' zero
//! crossings) and calls `fmi2NewDiscreteStates` there. Each indicator keeps the side it
//! was last seen on at an event (as the native integrator's root finder does); an
//! indicator that has left its side has fired, and its block's `on_event` runs. After
//! the event a fired indicator, and any exactly on zero, takes its side from the
//! direction it moves in, so a restart on the surface (a hall edge snapped onto, a
//! bounce) does not fire at once. Time events come from
//! the blocks' next time event: evaluations up to it see its left limit, and at
//! `fmi2NewDiscreteStates` on it the sampled subsystems step, the states blocks set
//! themselves there jump, and the next one is announced.

use spindle_components::System;
use spindle_solver::DaeSystem;

/// What one `fmi2NewDiscreteStates` did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EventUpdate {
    /// An event handler changed continuous states (`valuesOfContinuousStatesChanged`).
    pub states_changed: bool,
    /// The next time event, if any (`nextEventTimeDefined`, `nextEventTime`).
    pub next_time_event: Option<f64>,
    /// One line per handled event, for `logEvents`.
    pub log: Vec<String>,
}

pub struct MeModel {
    system: System,
    t: f64,
    /// States, then tear variables (valid for `t` and the states only when `solved`).
    y: Vec<f64>,
    solved: bool,
    /// The side (−1, +1; 0 not yet known) each indicator was last seen on at an event.
    side: Vec<i8>,
    /// When the sides were last taken: an indicator still exactly on zero then has not
    /// left its side (a second event iteration at the same instant fires nothing).
    sides_taken_at: f64,
    next_time_event: Option<f64>,
    evaluations: u64,
}

fn sign(x: f64) -> i8 {
    if x > 0.0 {
        1
    } else if x < 0.0 {
        -1
    } else {
        0
    }
}

impl MeModel {
    /// Leaves initialisation at `t0`: start values (tear variables solved), sampled
    /// subsystems initialised with their inputs, the first time event announced.
    pub fn new(mut system: System, t0: f64) -> Result<Self, String> {
        let next_time_event = system.next_time_event(t0);
        system.set_time_event(next_time_event);
        let mut y = system.initial_values_at(t0);
        let sampled = system
            .sample_blocks(t0, &y, true)
            .map_err(|e| format!("at the start t = {t0} s: {e}"))?;
        if sampled {
            y = system.initial_values_at(t0);
        }
        let side = vec![0; system.root_count()];
        let mut m = Self {
            system,
            t: t0,
            y,
            solved: false,
            side,
            sides_taken_at: t0,
            next_time_event,
            evaluations: 0,
        };
        m.solve()?;
        m.take_sides(&[])?;
        Ok(m)
    }

    pub fn state_count(&self) -> usize {
        self.system.state_count()
    }

    pub fn time(&self) -> f64 {
        self.t
    }

    pub fn set_time(&mut self, t: f64) {
        if t != self.t {
            self.t = t;
            self.solved = false;
        }
    }

    pub fn states(&self) -> &[f64] {
        &self.y[..self.state_count()]
    }

    /// Sets the continuous states; the caller checked their number and finiteness.
    pub fn set_states(&mut self, x: &[f64]) {
        let ns = self.state_count();
        self.y[..ns].copy_from_slice(x);
        self.solved = false;
    }

    pub fn set_input(&mut self, i: usize, v: f64) {
        self.system.set_input(i, v);
        self.solved = false;
    }

    pub fn set_parameter(
        &mut self,
        path: &str,
        value: spindle_components::ParamValue,
    ) -> Result<(), String> {
        self.system
            .set_parameter(path, value, true)
            .map_err(|e| e.to_string())?;
        self.solved = false;
        Ok(())
    }

    /// Solves the tear variables for the current time, states and inputs.
    fn solve(&mut self) -> Result<(), String> {
        if !self.solved {
            self.system.solve_tears(self.t, &mut self.y)?;
            self.solved = true;
        }
        Ok(())
    }

    fn rhs(&mut self) -> Result<Vec<f64>, String> {
        self.solve()?;
        let mut f = vec![0.0; self.y.len()];
        self.system.rhs(self.t, &self.y, &mut f);
        self.evaluations += 1;
        f.truncate(self.state_count());
        Ok(f)
    }

    /// The states' derivatives; an error names the first non-finite one.
    pub fn derivatives(&mut self) -> Result<Vec<f64>, String> {
        let f = self.rhs()?;
        if let Some(i) = f.iter().position(|v| !v.is_finite()) {
            let names = self.system.unknown_names();
            return Err(format!(
                "the derivative of {} is {} at t = {} s",
                names[i], f[i], self.t
            ));
        }
        Ok(f)
    }

    pub fn event_indicators(&mut self) -> Result<Vec<f64>, String> {
        self.solve()?;
        let mut g = vec![0.0; self.side.len()];
        self.system.roots(self.t, &self.y, &mut g);
        Ok(g)
    }

    pub fn outputs(&mut self) -> Result<Vec<f64>, String> {
        self.solve()?;
        let mut out = vec![0.0; self.system.outputs().len()];
        self.system.eval_outputs(self.t, &self.y, &mut out);
        Ok(out)
    }

    /// The indicators' sides from their values now, as the native root finder takes
    /// them at a restart: the indicators in `fired`, and any exactly on zero, take the
    /// direction they move in (a short step along the derivatives), since a handler may
    /// have put them back on the surface (a hall edge snapped onto, a bounce); the
    /// others the side they are on.
    fn take_sides(&mut self, fired: &[usize]) -> Result<(), String> {
        if self.side.is_empty() {
            return Ok(());
        }
        let g = self.event_indicators()?;
        self.sides_taken_at = self.t;
        for (i, gi) in g.iter().enumerate() {
            self.side[i] = if fired.contains(&i) { 0 } else { sign(*gi) };
        }
        if self.side.contains(&0) {
            let dt = 1e-8 * self.t.abs().max(1.0);
            let f = self.rhs()?;
            let mut y = self.y.clone();
            for (yi, fi) in y.iter_mut().zip(&f) {
                *yi += dt * fi;
            }
            // the tear variables are not moved: the indicators only need a direction
            let mut ahead = vec![0.0; g.len()];
            self.system.roots(self.t + dt, &y, &mut ahead);
            for (i, s) in self.side.iter_mut().enumerate() {
                if *s == 0 {
                    *s = match sign(ahead[i] - g[i]) {
                        0 => sign(ahead[i]),
                        d => d,
                    };
                }
            }
        }
        Ok(())
    }

    /// `fmi2NewDiscreteStates`: the zero crossings whose indicators left their side,
    /// handled by their blocks (seen with the left limit of a time event due now, as the
    /// native integrator sees them on landing there), then that time event. The sides
    /// are taken afresh after both, so an indicator that jumps at the time event does
    /// not fire, as in `spindle simulate`.
    pub fn update(&mut self) -> Result<EventUpdate, String> {
        let mut upd = EventUpdate::default();
        let g = self.event_indicators()?;
        let same_instant = self.t == self.sides_taken_at;
        let fired: Vec<(usize, i8)> = g
            .iter()
            .enumerate()
            .filter(|(i, gi)| {
                let (side, now) = (self.side[*i], sign(**gi));
                side != 0 && now != side && !(now == 0 && same_instant)
            })
            .map(|(i, _)| (i, -self.side[i]))
            .collect();
        let indices: Vec<usize> = fired.iter().map(|(i, _)| *i).collect();
        if !fired.is_empty() {
            let effect = self.system.apply_events(self.t, &mut self.y, &indices);
            if effect.states_changed {
                upd.states_changed = true;
                self.solved = false;
            }
            for (i, to) in &fired {
                let owner = self
                    .system
                    .zero_crossing_owner(*i)
                    .map_or_else(|| format!("indicator {i}"), |(b, k)| format!("{b}[{k}]"));
                let way = if *to > 0 { "rising" } else { "falling" };
                upd.log
                    .push(format!("zero crossing {owner} ({way}) at t = {} s", self.t));
            }
        }
        let tol = 1e-12 * self.t.abs().max(1.0);
        if let Some(te) = self.next_time_event.filter(|te| self.t >= te - tol) {
            self.solve()?;
            self.system.set_time_event(None);
            self.system
                .sample_blocks(self.t, &self.y, false)
                .map_err(|e| format!("at t = {} s: {e}", self.t))?;
            self.next_time_event = self.system.next_time_event(te.max(self.t));
            self.system.set_time_event(self.next_time_event);
            // states a block sets itself at the event (a `sample()` clause's discrete
            // variables) jump, as in `spindle simulate`: the importer reads them anew
            if self.system.states_set_at(self.t, &mut self.y) {
                upd.states_changed = true;
            }
            self.solved = false;
            upd.log.push(format!("time event at t = {} s", self.t));
        }
        self.take_sides(&indices)?;
        upd.next_time_event = self.next_time_event;
        Ok(upd)
    }

    pub fn stats(&self) -> String {
        format!(
            "Model Exchange at t = {} s: {} right-hand-side evaluations",
            self.t, self.evaluations
        )
    }
}
