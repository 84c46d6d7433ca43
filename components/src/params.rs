//! Parameters: declarations with unit, default, range and description; values in SI.

use std::collections::BTreeMap;

use crate::units::Dimension;

/// A parameter value, always in SI.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum ParamValue {
    Real(f64),
    Bool(bool),
    Vector(Vec<f64>),
    /// Row-major rows.
    Matrix(Vec<Vec<f64>>),
}

/// The shape a parameter must have.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParamKind {
    Real,
    Bool,
    Vector,
    Matrix,
}

/// Declaration of one parameter of a block type.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamSpec {
    /// lowerCamel name.
    pub name: &'static str,
    pub kind: ParamKind,
    /// SI unit string (see [`Dimension::parse`]); applies to every element.
    pub unit: &'static str,
    /// `None`: the user must give a value.
    pub default: Option<ParamValue>,
    /// Inclusive bounds on every element.
    pub min: f64,
    pub max: f64,
    pub description: &'static str,
    /// Whether the value may be changed while a simulation runs (e.g. between FMU steps)
    /// without changing the number of states or ports.
    pub tunable: bool,
}

impl ParamSpec {
    pub fn real(
        name: &'static str,
        unit: &'static str,
        default: f64,
        description: &'static str,
    ) -> Self {
        Self {
            name,
            kind: ParamKind::Real,
            unit,
            default: Some(ParamValue::Real(default)),
            min: f64::NEG_INFINITY,
            max: f64::INFINITY,
            description,
            tunable: true,
        }
    }
    pub fn vector(
        name: &'static str,
        unit: &'static str,
        default: Vec<f64>,
        description: &'static str,
    ) -> Self {
        Self {
            kind: ParamKind::Vector,
            default: Some(ParamValue::Vector(default)),
            ..Self::real(name, unit, 0.0, description)
        }
    }
    pub fn matrix(
        name: &'static str,
        unit: &'static str,
        default: Vec<Vec<f64>>,
        description: &'static str,
    ) -> Self {
        Self {
            kind: ParamKind::Matrix,
            default: Some(ParamValue::Matrix(default)),
            ..Self::real(name, unit, 0.0, description)
        }
    }
    pub fn boolean(name: &'static str, default: bool, description: &'static str) -> Self {
        Self {
            kind: ParamKind::Bool,
            default: Some(ParamValue::Bool(default)),
            ..Self::real(name, "1", 0.0, description)
        }
    }
    pub fn range(mut self, min: f64, max: f64) -> Self {
        self.min = min;
        self.max = max;
        self
    }
    pub fn positive(self) -> Self {
        self.range(f64::MIN_POSITIVE, f64::INFINITY)
    }
    pub fn non_negative(self) -> Self {
        self.range(0.0, f64::INFINITY)
    }
    pub fn required(mut self) -> Self {
        self.default = None;
        self
    }
    /// Marks a parameter that changes the structure (sizes, state count): fixed after
    /// initialisation.
    pub fn structural(mut self) -> Self {
        self.tunable = false;
        self
    }
    pub fn dimension(&self) -> Dimension {
        Dimension::parse(self.unit).expect("block declares a valid unit")
    }
}

/// Validated parameter values of one block instance, by name.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Params {
    pub values: BTreeMap<String, ParamValue>,
}

impl Params {
    /// Scalar parameter (a `Bool` reads as 0/1). Panics only on a name the block did not
    /// declare, which is a bug in the block, not in user input.
    pub fn real(&self, name: &str) -> f64 {
        match self.values.get(name) {
            Some(ParamValue::Real(v)) => *v,
            Some(ParamValue::Bool(b)) => f64::from(u8::from(*b)),
            other => panic!("parameter {name} is not a declared scalar: {other:?}"),
        }
    }
    pub fn boolean(&self, name: &str) -> bool {
        match self.values.get(name) {
            Some(ParamValue::Bool(b)) => *b,
            Some(ParamValue::Real(v)) => *v != 0.0,
            other => panic!("parameter {name} is not a declared boolean: {other:?}"),
        }
    }
    pub fn vector(&self, name: &str) -> &[f64] {
        match self.values.get(name) {
            Some(ParamValue::Vector(v)) => v,
            other => panic!("parameter {name} is not a declared vector: {other:?}"),
        }
    }
    pub fn matrix(&self, name: &str) -> &[Vec<f64>] {
        match self.values.get(name) {
            Some(ParamValue::Matrix(m)) => m,
            other => panic!("parameter {name} is not a declared matrix: {other:?}"),
        }
    }
}
