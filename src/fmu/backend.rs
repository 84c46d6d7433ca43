//! What the FMI state machine drives: a [`Backend`] is one model instance that can be
//! parameterised, started, advanced to exact times, read, saved and restored.
//!
//! [`SpindleBackend`] is the real one (a model file → `spindle::model::ParametricModel` →
//! `spindle_components::Simulation`); [`Oscillator`] is a built-in damped oscillator
//! with a closed-form-free RK4 integration and a failure switch, used by the runtime's
//! own tests of the state machine, independent of the model language.

use std::path::PathBuf;

use spindle_components::assembly::{ParamInfo, VariableInfo};
use spindle_components::{ParamValue, Simulation, System};

use super::layout::{self, ModelView};
use super::model_exchange::{EventUpdate, MeModel};
use crate::model::{self, Experiment, Override};
use spindle_solver::DaeSystem;

/// A failed `advance_to`.
#[derive(Clone, Debug, PartialEq)]
pub enum StepError {
    /// The step could not be completed; the model is consistent at `last_time`
    /// (reported as `fmi2Discard` with `fmi2LastSuccessfulTime`).
    Discard { message: String, last_time: f64 },
    /// The instance is unusable (reported as `fmi2Error`).
    Error(String),
}

/// One model instance behind the FMI state machine. Indices are those of the
/// [`ModelView`] lists (inputs, outputs, params, model params, states).
pub trait Backend: Send {
    fn view(&self) -> &ModelView;
    /// Entering initialisation mode with this start time (outputs read during
    /// initialisation are evaluated there).
    fn prepare(&mut self, _t0: f64) {}
    fn set_input(&mut self, i: usize, v: f64);
    fn input(&self, i: usize) -> f64;
    /// Sets one scalar of block parameter `index`; `running` after initialisation.
    fn set_param(
        &mut self,
        index: usize,
        element: Option<usize>,
        x: f64,
        running: bool,
    ) -> Result<(), String>;
    fn param(&self, index: usize, element: Option<usize>) -> Option<f64>;
    /// Sets one scalar of a top-level model parameter (before initialisation only).
    fn set_model_param(
        &mut self,
        index: usize,
        element: Option<usize>,
        x: f64,
    ) -> Result<(), String>;
    fn model_param(&self, index: usize, element: Option<usize>) -> Option<f64>;
    fn output(&mut self, i: usize) -> Result<f64, String>;
    fn state(&mut self, i: usize) -> Result<f64, String>;
    /// Leaves initialisation: builds the integrator at `t0`; `stop` is the stop time
    /// given to `fmi2SetupExperiment`, if any.
    fn start(&mut self, t0: f64, tolerance: Option<f64>, stop: Option<f64>) -> Result<(), String>;
    fn advance_to(&mut self, t: f64) -> Result<(), StepError>;
    /// The continuous states' time derivatives now (in any phase).
    fn derivatives(&mut self) -> Result<Vec<f64>, String>;
    /// Model Exchange: leaves initialisation at `t0` to be evaluated at the times and
    /// states the importer sets, instead of integrating.
    fn start_model_exchange(&mut self, t0: f64) -> Result<(), String>;
    /// Model Exchange: the time of the next evaluations.
    fn set_time(&mut self, t: f64) -> Result<(), String>;
    /// Model Exchange: the continuous states (as many as the view has, all finite).
    fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), String>;
    /// Model Exchange: the zero-crossing functions now.
    fn event_indicators(&mut self) -> Result<Vec<f64>, String>;
    /// Model Exchange: handles the events due now (`fmi2NewDiscreteStates`).
    fn event_update(&mut self) -> Result<EventUpdate, String>;
    fn time(&self) -> f64;
    /// Everything needed to continue exactly from here, as bytes.
    fn save(&mut self) -> Result<Vec<u8>, String>;
    fn load(&mut self, bytes: &[u8]) -> Result<(), String>;
    /// One line of integrator statistics for `logSolver`.
    fn stats(&self) -> String;
    /// Events handled since the last call (for `logEvents`).
    fn take_events(&mut self) -> Vec<String> {
        Vec::new()
    }
}

/// Builds a fresh backend (at instantiation and at every `fmi2Reset`).
pub type Factory = Box<dyn Fn() -> Result<Box<dyn Backend>, String> + Send>;

// ---------------------------------------------------------------------------------
// The real backend.

#[allow(clippy::large_enum_variant)] // one per instance; the pending system moves into the run
enum Phase {
    /// Before `fmi2ExitInitializationMode`: the built system, not yet integrating.
    Pending(System),
    Running(Box<super::run::Run>),
    /// Model Exchange after initialisation: evaluated, not integrated.
    Me(Box<MeModel>),
    /// Temporarily moved out (only during a transition).
    Empty,
}

/// A Spindle model loaded from the FMU's resources.
pub struct SpindleBackend {
    /// The model text in `resources/`, parsed once at instantiation: a parameter set
    /// before initialisation rebuilds from it without reading or parsing again.
    parametric: model::ParametricModel,
    overrides: Vec<Override>,
    /// Top-level parameters set through FMI before initialisation, as overrides.
    model_overrides: Vec<Override>,
    /// Block parameter values set before initialisation (re-applied after a reload).
    block_sets: Vec<(usize, ParamValue)>,
    /// Inputs set before initialisation (re-applied after a reload; the others take
    /// the start values the reload computes).
    input_sets: Vec<(usize, f64)>,
    iface: layout::Interface,
    view: ModelView,
    phase: Phase,
    t0: f64,
    outputs: Option<Vec<f64>>,
}

/// The view of a loaded model.
pub fn model_view(m: &model::Model) -> ModelView {
    let sys = &m.system;
    // A parameter of a block that cannot be rebuilt with a new value (a model written
    // in equations compiles its own copy of the model's parameters) is computed from
    // the model's parameters, never set on its own.
    let params = sys.parameters();
    let mut calculated = m.calculated.clone();
    calculated.extend(
        params
            .iter()
            .filter(|p| !p.settable)
            .map(|p| p.path.clone()),
    );
    let inputs: Vec<(VariableInfo, f64)> = sys
        .inputs()
        .iter()
        .cloned()
        .zip(sys.input_values().iter().copied())
        .collect();
    let names = sys.unknown_names();
    let starts = sys.initial_values();
    let vars = sys.variables();
    let states = names
        .iter()
        .take(sys.state_count())
        .zip(starts)
        .map(|(n, s)| {
            let info = vars
                .iter()
                .find(|v| &v.name == n)
                .cloned()
                .unwrap_or(VariableInfo {
                    name: n.clone(),
                    unit: String::new(),
                    description: "continuous state".into(),
                });
            (info, s)
        })
        .collect();
    ModelView {
        name: m.name.clone(),
        description: m.description.clone(),
        inputs,
        outputs: sys.outputs().to_vec(),
        params,
        model_params: m.parameters.clone(),
        calculated,
        integer_params: m.integer_parameters.clone(),
        states,
        state_nominals: sys.nominals()[..sys.state_count()].to_vec(),
        event_indicators: sys.root_count(),
        experiment: m.experiment.clone(),
    }
}

impl SpindleBackend {
    pub fn load(
        main: PathBuf,
        overrides: Vec<Override>,
        iface: layout::Interface,
    ) -> Result<Self, String> {
        let parametric = model::ParametricModel::load(&main).map_err(|d| d.to_string())?;
        let m = parametric
            .instantiate(&overrides)
            .map_err(|d| d.to_string())?;
        let view = model_view(&m);
        Ok(Self {
            parametric,
            overrides,
            model_overrides: Vec::new(),
            block_sets: Vec::new(),
            input_sets: Vec::new(),
            iface,
            t0: m.experiment.start,
            view,
            phase: Phase::Pending(m.system),
            outputs: None,
        })
    }

    fn invalidate(&mut self) {
        self.outputs = None;
    }

    fn me(&mut self) -> Result<&mut MeModel, String> {
        match &mut self.phase {
            Phase::Me(m) => Ok(m),
            _ => Err("the model is not initialised for Model Exchange".into()),
        }
    }

    /// Rebuilds the model from the parsed text with the export's overrides and
    /// `model_overrides` (the model parameters set through FMI), exactly as
    /// `spindle simulate -p NAME=VALUE` would: every parameter, input start and state
    /// start that depends on them is evaluated anew. Block parameters and inputs the
    /// importer set explicitly keep their values.
    fn reload(&mut self, model_overrides: Vec<Override>) -> Result<(), String> {
        let mut all: Vec<Override> = self
            .overrides
            .iter()
            .filter(|o| !model_overrides.iter().any(|m| m.name == o.name))
            .cloned()
            .collect();
        all.extend(model_overrides.iter().cloned());
        let mut m = self
            .parametric
            .instantiate(&all)
            .map_err(|d| d.to_string())?;
        let mut view = model_view(&m);
        for (i, v) in &self.block_sets {
            let path = &self.view.params[*i].path;
            m.system
                .set_parameter(path, v.clone(), false)
                .map_err(|e| e.to_string())?;
            if let Some(p) = view.params.iter_mut().find(|p| &p.path == path) {
                p.value = v.clone();
            }
        }
        for &(i, v) in &self.input_sets {
            if let Some(x) = view.inputs.get_mut(i) {
                m.system.set_input(i, v);
                x.1 = v;
            }
        }
        let names = |view: &ModelView| -> Result<Vec<String>, String> {
            Ok(layout::variables(view, &self.iface)?
                .into_iter()
                .map(|v| v.name)
                .collect())
        };
        if names(&self.view)? != names(&view)? {
            let changed = model_overrides.last().map_or("", |o| o.name.as_str());
            return Err(format!(
                "changing `{changed}` changes the model's structure (its variables); export the FMU with -p {changed}=… instead"
            ));
        }
        self.model_overrides = model_overrides;
        self.view = view;
        self.phase = Phase::Pending(m.system);
        self.invalidate();
        Ok(())
    }
}

/// The language's names of the SI base units, in `Dimension` order (m, kg, s, A, K,
/// mol, cd); the model language has no constants for the last three.
const BASE_UNITS: [Option<&str>; 7] = [
    Some("m"),
    Some("kg"),
    Some("s"),
    Some("A"),
    None,
    None,
    None,
];

/// A parameter value (SI) as an override expression of the model language, as a user
/// would write it after `-p`: the number (`{:?}` of a float round-trips) times the unit
/// constants of its dimension (`0.0925*m`), so that the value keeps the dimension the
/// model gives the parameter. `shadowing` are the model's parameter names, which hide
/// unit constants of the same name in the expression.
fn override_expr(value: &ParamValue, unit: &str, shadowing: &[&str]) -> Result<String, String> {
    let list = |xs: &[f64]| {
        xs.iter()
            .map(|x| format!("{x:?}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let number = match value {
        ParamValue::Bool(b) => return Ok(b.to_string()),
        ParamValue::Real(r) => format!("{r:?}"),
        ParamValue::Vector(v) => format!("{{{}}}", list(v)),
        ParamValue::Matrix(m) => format!(
            "[{}]",
            m.iter().map(|r| list(r)).collect::<Vec<_>>().join("; ")
        ),
    };
    let u = unit.trim();
    if u.is_empty() || u == "1" {
        return Ok(number);
    }
    let dim = spindle_components::Dimension::parse(u).map_err(|e| format!("unit {u:?}: {e}"))?;
    let mut factors = Vec::new();
    for (name, e) in BASE_UNITS.iter().zip(dim.0) {
        if e == 0 {
            continue;
        }
        let name = name
            .filter(|n| !shadowing.contains(n))
            .ok_or_else(|| format!("a value in {u} cannot be written in the model language here; export the FMU with -p instead"))?;
        factors.push(format!("{name}^({e})"));
    }
    if factors.is_empty() {
        // a dimensionless unit with a name (rad, sr): the number alone
        return Ok(number);
    }
    Ok(format!("({number})*{}", factors.join("*")))
}

impl Backend for SpindleBackend {
    fn view(&self) -> &ModelView {
        &self.view
    }

    fn prepare(&mut self, t0: f64) {
        self.t0 = t0;
        self.invalidate();
    }

    fn set_input(&mut self, i: usize, v: f64) {
        match &mut self.phase {
            Phase::Pending(s) => {
                s.set_input(i, v);
                self.input_sets.retain(|(k, _)| *k != i);
                self.input_sets.push((i, v));
            }
            Phase::Running(r) => {
                // A failed materialisation leaves the integrator where it was; the input
                // is applied there.
                let _ = r.materialise();
                r.sim.set_input(i, v);
            }
            Phase::Me(m) => m.set_input(i, v),
            Phase::Empty => {}
        }
        if let Some(x) = self.view.inputs.get_mut(i) {
            x.1 = v;
        }
        self.invalidate();
    }

    fn input(&self, i: usize) -> f64 {
        self.view.inputs.get(i).map_or(f64::NAN, |x| x.1)
    }

    fn set_param(
        &mut self,
        index: usize,
        element: Option<usize>,
        x: f64,
        running: bool,
    ) -> Result<(), String> {
        let info = self.view.params.get(index).ok_or("no such parameter")?;
        let path = info.path.clone();
        let value = layout::with_param_element(&info.value, element, x)
            .ok_or_else(|| format!("{path}: no such element"))?;
        match &mut self.phase {
            Phase::Pending(s) => s
                .set_parameter(&path, value.clone(), running)
                .map_err(|e| e.to_string())?,
            Phase::Running(r) => {
                r.materialise()?;
                r.sim
                    .set_parameter(&path, value.clone())
                    .map_err(|e| e.to_string())?
            }
            Phase::Me(m) => m.set_parameter(&path, value.clone())?,
            Phase::Empty => return Err("internal: no model".into()),
        }
        if !running {
            self.block_sets.retain(|(i, _)| *i != index);
            self.block_sets.push((index, value.clone()));
        }
        self.view.params[index].value = value;
        self.invalidate();
        Ok(())
    }

    fn param(&self, index: usize, element: Option<usize>) -> Option<f64> {
        layout::param_element(&self.view.params.get(index)?.value, element)
    }

    fn set_model_param(
        &mut self,
        index: usize,
        element: Option<usize>,
        x: f64,
    ) -> Result<(), String> {
        let p = self
            .view
            .model_params
            .get(index)
            .ok_or("no such parameter")?;
        let name = p.name.clone();
        let value = layout::with_param_element(&p.value, element, x)
            .ok_or_else(|| format!("{name}: no such element"))?;
        let shadowing: Vec<&str> = self
            .view
            .model_params
            .iter()
            .map(|p| p.name.as_str())
            .collect();
        let expr = override_expr(&value, &p.unit, &shadowing)?;
        let mut model_overrides = self.model_overrides.clone();
        model_overrides.retain(|o| o.name != name);
        model_overrides.push(Override { name, expr });
        self.reload(model_overrides)
    }

    fn model_param(&self, index: usize, element: Option<usize>) -> Option<f64> {
        layout::param_element(&self.view.model_params.get(index)?.value, element)
    }

    fn output(&mut self, i: usize) -> Result<f64, String> {
        if self.outputs.is_none() {
            let out = match &mut self.phase {
                Phase::Pending(s) => {
                    let y = s.initial_values();
                    let mut out = vec![0.0; s.outputs().len()];
                    s.eval_outputs(self.t0, &y, &mut out);
                    out
                }
                Phase::Running(r) => r.outputs(),
                Phase::Me(m) => m.outputs()?,
                Phase::Empty => return Err("internal: no model".into()),
            };
            self.outputs = Some(out);
        }
        self.outputs
            .as_ref()
            .and_then(|o| o.get(i).copied())
            .ok_or_else(|| format!("no output {i}"))
    }

    fn state(&mut self, i: usize) -> Result<f64, String> {
        let v = match &mut self.phase {
            Phase::Pending(s) => s.initial_values().get(i).copied(),
            Phase::Running(r) => r.state(i),
            Phase::Me(m) => m.states().get(i).copied(),
            Phase::Empty => None,
        };
        v.ok_or_else(|| format!("no state {i}"))
    }

    fn derivatives(&mut self) -> Result<Vec<f64>, String> {
        match &mut self.phase {
            Phase::Pending(s) => {
                let y = s.initial_values_at(self.t0);
                let mut f = vec![0.0; y.len()];
                s.rhs(self.t0, &y, &mut f);
                f.truncate(s.state_count());
                Ok(f)
            }
            Phase::Running(r) => r.derivatives(),
            Phase::Me(m) => m.derivatives(),
            Phase::Empty => Err("internal: no model".into()),
        }
    }

    fn start_model_exchange(&mut self, t0: f64) -> Result<(), String> {
        let system = match std::mem::replace(&mut self.phase, Phase::Empty) {
            Phase::Pending(s) => s,
            other => {
                self.phase = other;
                return Err("the model is already initialised".into());
            }
        };
        self.t0 = t0;
        self.phase = Phase::Me(Box::new(MeModel::new(system, t0)?));
        self.invalidate();
        Ok(())
    }

    fn set_time(&mut self, t: f64) -> Result<(), String> {
        self.invalidate();
        self.me()?.set_time(t);
        Ok(())
    }

    fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), String> {
        self.invalidate();
        self.me()?.set_states(x);
        Ok(())
    }

    fn event_indicators(&mut self) -> Result<Vec<f64>, String> {
        self.me()?.event_indicators()
    }

    fn event_update(&mut self) -> Result<EventUpdate, String> {
        self.invalidate();
        self.me()?.update()
    }

    fn start(&mut self, t0: f64, tolerance: Option<f64>, stop: Option<f64>) -> Result<(), String> {
        let system = match std::mem::replace(&mut self.phase, Phase::Empty) {
            Phase::Pending(s) => s,
            other => {
                self.phase = other;
                return Err("the model is already initialised".into());
            }
        };
        let tol = tolerance.unwrap_or(self.view.experiment.tolerance);
        self.t0 = t0;
        let options = spindle_components::solver_options(&system, tol);
        let sim = Simulation::new(system, t0, options).map_err(|e| e.to_string())?;
        let outs: Vec<String> = self.view.outputs.iter().map(|v| v.name.clone()).collect();
        let states: Vec<String> = self.view.states.iter().map(|v| v.0.name.clone()).collect();
        let mut run = super::run::Run::new(sim, stop, &outs, &states);
        run.speculation_enabled = std::env::var_os("SPINDLE_FMU_EXACT_STEPS").is_none();
        self.phase = Phase::Running(Box::new(run));
        self.invalidate();
        Ok(())
    }

    fn advance_to(&mut self, t: f64) -> Result<(), StepError> {
        let Phase::Running(r) = &mut self.phase else {
            return Err(StepError::Error("the model is not initialised".into()));
        };
        self.outputs = None;
        r.advance_to(t)
            .map_err(|(message, last_time)| StepError::Discard { message, last_time })
    }

    fn time(&self) -> f64 {
        match &self.phase {
            Phase::Running(r) => r.t_comm,
            Phase::Me(m) => m.time(),
            _ => self.t0,
        }
    }

    fn save(&mut self) -> Result<Vec<u8>, String> {
        match &mut self.phase {
            Phase::Running(r) => {
                self.outputs = None;
                r.save()
            }
            _ => Err("the model is not initialised".into()),
        }
    }

    fn load(&mut self, bytes: &[u8]) -> Result<(), String> {
        let Phase::Running(r) = &mut self.phase else {
            return Err("the model is not initialised".into());
        };
        let snap = r.load(bytes)?;
        let sim = &r.sim;
        // Parameter and input values travel with the snapshot: refresh the view.
        for (k, v) in snap.inputs.iter().enumerate() {
            if let Some(x) = self.view.inputs.get_mut(k) {
                x.1 = *v;
            }
        }
        self.view.params = sim.system().parameters();
        self.invalidate();
        Ok(())
    }

    fn take_events(&mut self) -> Vec<String> {
        match &mut self.phase {
            Phase::Running(r) => r.take_events(),
            _ => Vec::new(),
        }
    }

    fn stats(&self) -> String {
        match &self.phase {
            Phase::Me(m) => m.stats(),
            Phase::Running(r) => format!(
                "{:?}{}",
                r.sim.stats(),
                if r.speculating() {
                    " (speculating: results from the free-running integration)"
                } else {
                    ""
                }
            ),
            _ => "not started".into(),
        }
    }
}

// ---------------------------------------------------------------------------------
// The built-in test model.

/// `m·x″ + c·x′ + k·x = f`, states `x`, `v`; input `f`; outputs `x`, `v`; tunable `k`,
/// `c`, `failAt` (a step reaching past `failAt` fails); fixed `m`, `x0[1..2]`, `clamp`.
/// Integrated with classical RK4 at a fixed internal step, so results are deterministic.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Oscillator {
    #[serde(skip, default = "Oscillator::empty_view")]
    view: ModelView,
    started: bool,
    t: f64,
    x: [f64; 2],
    f: f64,
    k: f64,
    c: f64,
    m: f64,
    x0: [f64; 2],
    clamp: bool,
    fail_at: f64,
    steps: u64,
}

impl Oscillator {
    const H: f64 = 1e-3;

    fn empty_view() -> ModelView {
        ModelView {
            name: String::new(),
            description: String::new(),
            inputs: vec![],
            outputs: vec![],
            params: vec![],
            model_params: vec![],
            calculated: Default::default(),
            integer_params: Default::default(),
            states: vec![],
            state_nominals: vec![],
            event_indicators: 0,
            experiment: Experiment {
                start: 0.0,
                stop: 1.0,
                interval: 0.01,
                tolerance: 1e-6,
            },
        }
    }

    pub fn new() -> Self {
        let mut o = Self {
            view: Self::empty_view(),
            started: false,
            t: 0.0,
            x: [0.0; 2],
            f: 0.0,
            k: 100.0,
            c: 1.0,
            m: 1.0,
            x0: [0.1, 0.0],
            clamp: false,
            fail_at: f64::INFINITY,
            steps: 0,
        };
        o.x = o.x0;
        o.refresh_view();
        o
    }

    fn refresh_view(&mut self) {
        let vi = |n: &str, u: &str, d: &str| VariableInfo {
            name: n.into(),
            unit: u.into(),
            description: d.into(),
        };
        let pi = |p: &str, v: ParamValue, u: &str, d: &str, t: bool| ParamInfo {
            path: p.into(),
            value: v,
            unit: u.into(),
            description: d.into(),
            tunable: t,
            settable: true,
        };
        self.view = ModelView {
            name: "Oscillator".into(),
            description: "Built-in damped oscillator for testing the FMU runtime".into(),
            inputs: vec![(vi("f", "N", "force on the mass"), self.f)],
            outputs: vec![vi("x", "m", "position"), vi("v", "m/s", "velocity")],
            params: vec![
                pi(
                    "spring.k",
                    ParamValue::Real(self.k),
                    "N/m",
                    "stiffness",
                    true,
                ),
                pi(
                    "damper.c",
                    ParamValue::Real(self.c),
                    "N.s/m",
                    "damping",
                    true,
                ),
                pi("mass.m", ParamValue::Real(self.m), "kg", "mass", false),
                pi(
                    "mass.x0",
                    ParamValue::Vector(self.x0.to_vec()),
                    "1",
                    "initial position and velocity",
                    false,
                ),
                pi(
                    "mass.clamp",
                    ParamValue::Bool(self.clamp),
                    "1",
                    "hold the mass still",
                    false,
                ),
                pi(
                    "test.failAt",
                    ParamValue::Real(self.fail_at),
                    "s",
                    "a step reaching past this time fails",
                    true,
                ),
            ],
            model_params: vec![],
            calculated: Default::default(),
            integer_params: Default::default(),
            states: vec![
                (vi("mass.s", "m", "position state"), self.x0[0]),
                (vi("mass.w", "m/s", "velocity state"), self.x0[1]),
            ],
            state_nominals: vec![1.0, 1.0],
            event_indicators: 0,
            experiment: Experiment {
                start: 0.0,
                stop: 1.0,
                interval: 0.01,
                tolerance: 1e-6,
            },
        };
    }

    fn rhs(&self, x: [f64; 2]) -> [f64; 2] {
        if self.clamp {
            return [0.0, 0.0];
        }
        [x[1], (self.f - self.c * x[1] - self.k * x[0]) / self.m]
    }

    fn rk4(&mut self, h: f64) {
        let a = |x: [f64; 2], k: [f64; 2], s: f64| [x[0] + s * k[0], x[1] + s * k[1]];
        let k1 = self.rhs(self.x);
        let k2 = self.rhs(a(self.x, k1, h / 2.0));
        let k3 = self.rhs(a(self.x, k2, h / 2.0));
        let k4 = self.rhs(a(self.x, k3, h));
        for i in 0..2 {
            self.x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        self.t += h;
        self.steps += 1;
    }
}

impl Default for Oscillator {
    fn default() -> Self {
        Self::new()
    }
}

impl Backend for Oscillator {
    fn view(&self) -> &ModelView {
        &self.view
    }
    fn set_input(&mut self, _i: usize, v: f64) {
        self.f = v;
        self.view.inputs[0].1 = v;
    }
    fn input(&self, _i: usize) -> f64 {
        self.f
    }
    fn set_param(
        &mut self,
        index: usize,
        element: Option<usize>,
        x: f64,
        _running: bool,
    ) -> Result<(), String> {
        match (index, element) {
            (0, None) => self.k = x,
            (1, None) => self.c = x,
            (2, None) if x > 0.0 => self.m = x,
            (2, None) => return Err(format!("mass.m must be positive, got {x}")),
            (3, Some(i @ 0..=1)) => {
                self.x0[i] = x;
                if !self.started {
                    self.x = self.x0;
                }
            }
            (4, None) => self.clamp = x != 0.0,
            (5, None) => self.fail_at = x,
            _ => return Err("no such parameter".into()),
        }
        self.refresh_view();
        Ok(())
    }
    fn param(&self, index: usize, element: Option<usize>) -> Option<f64> {
        layout::param_element(&self.view.params.get(index)?.value, element)
    }
    fn set_model_param(&mut self, _: usize, _: Option<usize>, _: f64) -> Result<(), String> {
        Err("no model parameters".into())
    }
    fn model_param(&self, _: usize, _: Option<usize>) -> Option<f64> {
        None
    }
    fn output(&mut self, i: usize) -> Result<f64, String> {
        self.x
            .get(i)
            .copied()
            .ok_or_else(|| "no such output".into())
    }
    fn state(&mut self, i: usize) -> Result<f64, String> {
        self.output(i)
    }
    fn start(
        &mut self,
        t0: f64,
        _tolerance: Option<f64>,
        _stop: Option<f64>,
    ) -> Result<(), String> {
        self.t = t0;
        self.x = self.x0;
        self.started = true;
        Ok(())
    }
    fn advance_to(&mut self, t: f64) -> Result<(), StepError> {
        while self.t < t {
            let h = (t - self.t).min(Self::H);
            if self.t + h > self.fail_at {
                return Err(StepError::Discard {
                    message: format!(
                        "test failure: the step reaches past failAt = {}",
                        self.fail_at
                    ),
                    last_time: self.t,
                });
            }
            self.rk4(h);
            if t - self.t < 1e-12 * t.abs().max(1.0) {
                self.t = t;
            }
        }
        Ok(())
    }
    fn derivatives(&mut self) -> Result<Vec<f64>, String> {
        Ok(self.rhs(self.x).to_vec())
    }
    fn start_model_exchange(&mut self, t0: f64) -> Result<(), String> {
        self.start(t0, None, None)
    }
    fn set_time(&mut self, t: f64) -> Result<(), String> {
        self.t = t;
        Ok(())
    }
    fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), String> {
        self.x.copy_from_slice(x);
        Ok(())
    }
    fn event_indicators(&mut self) -> Result<Vec<f64>, String> {
        Ok(Vec::new())
    }
    fn event_update(&mut self) -> Result<EventUpdate, String> {
        Ok(EventUpdate::default())
    }
    fn time(&self) -> f64 {
        self.t
    }
    fn save(&mut self) -> Result<Vec<u8>, String> {
        super::bytes::to_bytes(self).map_err(|e| e.to_string())
    }
    fn load(&mut self, bytes: &[u8]) -> Result<(), String> {
        let mut o: Oscillator = super::bytes::from_bytes(bytes).map_err(|e| e.to_string())?;
        o.refresh_view();
        *self = o;
        Ok(())
    }
    fn stats(&self) -> String {
        format!("RK4 steps: {}", self.steps)
    }
}
