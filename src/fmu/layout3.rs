//! The FMI 3.0 view of an FMU's variables: the scalar variables of [`layout`] with each
//! vector or matrix (an input or output port of size > 1, a parameter array) joined into
//! one array variable with its `Dimension`s, the independent variable `time`, and the
//! event indicators as one array; and the 3.0 `modelDescription.xml` built from them.
//!
//! Value references: `time` is 0, then the variables in the order of the scalar
//! layout, then the event indicators. Each 3.0 variable maps to the scalar value
//! references of its elements (row-major), so the runtime serves `fmi3GetFloat64` and
//! friends with the same code that serves the 2.0 functions.
//!
//! Continuous states and their derivatives stay scalars: an importer integrating the
//! model reads them as one flat vector anyway, and the `derivative` attribute of each
//! then names exactly one state.

use std::collections::BTreeSet;

use spindle_fmi::description::{Causality, DefaultExperiment, Initial, Variability};
use spindle_fmi::description3_writer::{Interface3, ModelDescription3, Type3, Variable3};

use super::layout::{self, FmuVar, ModelView, VarKind, VarType};

/// What a 3.0 value reference stands for.
#[derive(Clone, Debug, PartialEq)]
pub enum Role {
    /// The independent variable.
    Time,
    /// Scalar variables of the 2.0 layout (one for a scalar, row-major for an array).
    Elements(Vec<u32>),
    /// The model's event indicators, as one array.
    EventIndicators(usize),
}

/// One FMI 3.0 variable.
#[derive(Clone, Debug, PartialEq)]
pub struct Var3 {
    pub vr: u32,
    pub name: String,
    /// Empty for a scalar.
    pub dims: Vec<usize>,
    pub role: Role,
}

impl Var3 {
    /// Number of values one reference to this variable reads or writes.
    pub fn len(&self) -> usize {
        match &self.role {
            Role::Time => 1,
            Role::Elements(e) => e.len(),
            Role::EventIndicators(n) => *n,
        }
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// The base name and 1-based indices of `name[i]` or `name[i,j]`.
fn split_indices(name: &str) -> Option<(&str, Vec<usize>)> {
    let inner = name.strip_suffix(']')?;
    let open = inner.rfind('[')?;
    let indices: Option<Vec<usize>> = inner[open + 1..]
        .split(',')
        .map(|s| s.trim().parse().ok().filter(|&i: &usize| i > 0))
        .collect();
    Some((&inner[..open], indices?))
}

/// Whether two scalar variables can be elements of one array variable: same
/// declaration (causality, variability, type, unit, description) and the same kind of
/// model quantity (consecutive ports, or elements of one parameter).
fn same_array(a: &FmuVar, b: &FmuVar) -> bool {
    let kind = match (&a.kind, &b.kind) {
        (VarKind::Input(i), VarKind::Input(j)) | (VarKind::Output(i), VarKind::Output(j)) => {
            j == &(i + 1)
        }
        (VarKind::Param { index: i, .. }, VarKind::Param { index: j, .. })
        | (VarKind::ModelParam { index: i, .. }, VarKind::ModelParam { index: j, .. }) => i == j,
        _ => false,
    };
    kind && a.causality == b.causality
        && a.variability == b.variability
        && a.ty == b.ty
        && a.unit == b.unit
        && a.description == b.description
}

/// The dimensions of an array whose elements carry `indices` in this order, if they
/// are exactly the row-major enumeration of a full vector or matrix.
fn dimensions_of(indices: &[Vec<usize>]) -> Option<Vec<usize>> {
    let rank = indices.first()?.len();
    if !(1..=2).contains(&rank) || indices.iter().any(|i| i.len() != rank) {
        return None;
    }
    let dims: Vec<usize> = (0..rank)
        .map(|d| indices.iter().map(|i| i[d]).max().unwrap_or(0))
        .collect();
    let expected: Vec<Vec<usize>> = if rank == 1 {
        (1..=dims[0]).map(|i| vec![i]).collect()
    } else {
        (1..=dims[0])
            .flat_map(|i| (1..=dims[1]).map(move |j| vec![i, j]))
            .collect()
    };
    (expected == indices).then_some(dims)
}

/// The length of the array variable starting at `vars[k]` (1: a scalar) and its
/// dimensions (empty for a scalar).
fn array_at(vars: &[FmuVar], k: usize) -> (usize, Vec<usize>) {
    let groupable = matches!(
        vars[k].kind,
        VarKind::Input(_) | VarKind::Output(_) | VarKind::Param { .. } | VarKind::ModelParam { .. }
    );
    let Some((base, first)) = split_indices(&vars[k].name).filter(|_| groupable) else {
        return (1, vec![]);
    };
    let mut indices = vec![first];
    let mut n = 1;
    while let Some(next) = vars.get(k + n) {
        match split_indices(&next.name) {
            Some((b, i)) if b == base && same_array(&vars[k + n - 1], next) => indices.push(i),
            _ => break,
        }
        n += 1;
    }
    match dimensions_of(&indices) {
        Some(dims) => (n, dims),
        None => (1, vec![]),
    }
}

/// The 3.0 variables of an FMU whose scalar layout is `vars` and that has
/// `event_indicators` event indicators.
pub fn variables(vars: &[FmuVar], event_indicators: usize) -> Vec<Var3> {
    let mut out = vec![Var3 {
        vr: 0,
        name: "time".into(),
        dims: vec![],
        role: Role::Time,
    }];
    let mut k = 0;
    while k < vars.len() {
        let (n, dims) = array_at(vars, k);
        let name = if dims.is_empty() {
            vars[k].name.clone()
        } else {
            split_indices(&vars[k].name)
                .map(|(b, _)| b.to_string())
                .unwrap_or_default()
        };
        out.push(Var3 {
            vr: out.len() as u32,
            name,
            dims,
            role: Role::Elements(vars[k..k + n].iter().map(|v| v.vr).collect()),
        });
        k += n;
    }
    if event_indicators > 0 {
        out.push(Var3 {
            vr: out.len() as u32,
            name: "_eventIndicators".into(),
            dims: vec![event_indicators],
            role: Role::EventIndicators(event_indicators),
        });
    }
    out
}

fn first_element<'a>(v: &Var3, vars: &'a [FmuVar]) -> Option<&'a FmuVar> {
    match &v.role {
        Role::Elements(e) => e.first().and_then(|vr| vars.get(*vr as usize)),
        _ => None,
    }
}

/// The 3.0 variable that holds scalar `vr` of the 2.0 layout.
fn holding(vars3: &[Var3], vr: u32) -> Option<&Var3> {
    vars3
        .iter()
        .find(|v| matches!(&v.role, Role::Elements(e) if e.contains(&vr)))
}

fn variable3(v: &Var3, vars: &[FmuVar], vars3: &[Var3]) -> Variable3 {
    let time_like = |name: &str, description: &str, causality| Variable3 {
        name: name.into(),
        value_reference: v.vr,
        description: Some(description.into()),
        causality,
        variability: Variability::Continuous,
        initial: None,
        dimensions: v.dims.clone(),
        ty: Type3::Float64 {
            unit: None,
            nominal: None,
            start: vec![],
            derivative: None,
        },
    };
    let Role::Elements(elements) = &v.role else {
        return if v.role == Role::Time {
            let mut t = time_like("time", "simulation time", Causality::Independent);
            t.ty = Type3::Float64 {
                unit: Some("s".into()),
                nominal: None,
                start: vec![],
                derivative: None,
            };
            t
        } else {
            let mut e = time_like(
                &v.name,
                "event indicators: the model's zero-crossing functions (Model Exchange)",
                Causality::Local,
            );
            e.initial = Some(Initial::Calculated);
            e
        };
    };
    let first = first_element(v, vars).expect("an array variable has elements");
    let members: Vec<&FmuVar> = elements
        .iter()
        .filter_map(|vr| vars.get(*vr as usize))
        .collect();
    let starts: Option<Vec<f64>> = members.iter().map(|m| m.start).collect();
    let starts = starts.unwrap_or_default();
    let ty = match first.ty {
        VarType::Real => Type3::Float64 {
            unit: layout::unit_definition(&first.unit).map(|u| u.name),
            nominal: first.nominal,
            start: starts,
            derivative: match first.kind {
                VarKind::Derivative(i) => vars
                    .iter()
                    .find(|s| s.kind == VarKind::State(i))
                    .and_then(|s| holding(vars3, s.vr))
                    .map(|s| s.vr),
                _ => None,
            },
        },
        // a whole number within 32 bits (the layout's rule for Integer variables)
        VarType::Integer => Type3::Int32 {
            start: starts.iter().map(|x| *x as i32).collect(),
        },
        VarType::Boolean => Type3::Boolean {
            start: starts.iter().map(|x| *x != 0.0).collect(),
        },
    };
    Variable3 {
        name: v.name.clone(),
        value_reference: v.vr,
        description: (!first.description.is_empty()).then(|| first.description.clone()),
        causality: first.causality,
        variability: first.variability,
        initial: layout::initial_of(first.causality),
        dimensions: v.dims.clone(),
        ty,
    }
}

/// The FMI 3.0 `modelDescription.xml` of an FMU: Co-Simulation always, Model Exchange
/// when `offer_me` (see [`layout::model_exchange_refusal`]).
pub fn model_description(
    view: &ModelView,
    vars: &[FmuVar],
    token: &str,
    model_identifier: &str,
    offer_me: bool,
) -> ModelDescription3 {
    let vars3 = variables(vars, if offer_me { view.event_indicators } else { 0 });
    let variables3: Vec<Variable3> = vars3.iter().map(|v| variable3(v, vars, &vars3)).collect();
    let mut units = BTreeSet::new();
    let mut unit_definitions = Vec::new();
    for v in vars.iter().filter(|v| v.ty == VarType::Real) {
        if let Some(u) = layout::unit_definition(&v.unit) {
            if units.insert(u.name.clone()) {
                unit_definitions.push(u);
            }
        }
    }
    if units.insert("s".into()) {
        unit_definitions.extend(layout::unit_definition("s"));
    }
    unit_definitions.sort_by(|a, b| a.name.cmp(&b.name));
    let interface = |me: bool| Interface3 {
        model_identifier: model_identifier.to_string(),
        can_get_and_set_fmu_state: !me,
        can_serialize_fmu_state: !me,
        needs_completed_integrator_step: false,
        can_handle_variable_communication_step_size: true,
    };
    let e = &view.experiment;
    let mut md = ModelDescription3 {
        model_name: view.name.clone(),
        instantiation_token: token.to_string(),
        description: (!view.description.is_empty()).then(|| view.description.clone()),
        generation_tool: Some(format!("Spindle {}", env!("CARGO_PKG_VERSION"))),
        model_exchange: offer_me.then(|| interface(true)),
        co_simulation: Some(interface(false)),
        unit_definitions,
        log_categories: spindle_fmi::types::LOG_CATEGORIES
            .iter()
            .map(|(n, d)| (n.to_string(), d.to_string()))
            .collect(),
        default_experiment: Some(DefaultExperiment {
            start_time: Some(e.start),
            stop_time: Some(e.stop),
            tolerance: Some(e.tolerance),
            step_size: Some(e.interval),
        }),
        continuous_state_derivatives: variables3
            .iter()
            .filter(|v| {
                matches!(
                    v.ty,
                    Type3::Float64 {
                        derivative: Some(_),
                        ..
                    }
                )
            })
            .map(|v| v.value_reference)
            .collect(),
        event_indicators: vars3
            .iter()
            .filter(|v| matches!(v.role, Role::EventIndicators(_)))
            .map(|v| v.vr)
            .collect(),
        variables: variables3,
        outputs: vec![],
        initial_unknowns: vec![],
    };
    md.fill_model_structure();
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    fn var(name: &str, vr: u32, kind: VarKind) -> FmuVar {
        FmuVar {
            name: name.into(),
            vr,
            kind,
            ty: VarType::Real,
            unit: "m".into(),
            description: "d".into(),
            start: Some(0.0),
            nominal: None,
            causality: Causality::Input,
            variability: Variability::Continuous,
        }
    }

    #[test]
    fn a_vector_port_becomes_one_array_and_a_scalar_stays_scalar() {
        let vars = vec![
            var("u[1]", 0, VarKind::Input(0)),
            var("u[2]", 1, VarKind::Input(1)),
            var("u[3]", 2, VarKind::Input(2)),
            var("w", 3, VarKind::Input(3)),
        ];
        let v3 = variables(&vars, 2);
        let names: Vec<&str> = v3.iter().map(|v| v.name.as_str()).collect();
        assert_eq!(names, ["time", "u", "w", "_eventIndicators"]);
        assert_eq!(v3[1].dims, vec![3]);
        assert_eq!(v3[1].role, Role::Elements(vec![0, 1, 2]));
        assert_eq!(v3[2].dims, Vec::<usize>::new());
        assert_eq!(v3[3].len(), 2);
    }

    #[test]
    fn a_matrix_parameter_is_two_dimensional_and_a_gap_keeps_scalars() {
        let param = |name: &str, vr: u32, e: usize| {
            let mut v = var(
                name,
                vr,
                VarKind::Param {
                    index: 0,
                    element: Some(e),
                },
            );
            v.causality = Causality::Parameter;
            v
        };
        let m = vec![
            param("K[1,1]", 0, 0),
            param("K[1,2]", 1, 1),
            param("K[2,1]", 2, 2),
            param("K[2,2]", 3, 3),
        ];
        assert_eq!(variables(&m, 0)[1].dims, vec![2, 2]);
        let gap = vec![param("a[1]", 0, 0), param("a[3]", 1, 2)];
        let names: Vec<String> = variables(&gap, 0).into_iter().map(|v| v.name).collect();
        assert_eq!(names, ["time", "a[1]", "a[3]"]);
    }
}
