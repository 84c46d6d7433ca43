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

impl From<f64> for ParamValue {
    fn from(v: f64) -> Self {
        ParamValue::Real(v)
    }
}
impl From<bool> for ParamValue {
    fn from(v: bool) -> Self {
        ParamValue::Bool(v)
    }
}
impl From<Vec<f64>> for ParamValue {
    fn from(v: Vec<f64>) -> Self {
        ParamValue::Vector(v)
    }
}
impl From<&[f64]> for ParamValue {
    fn from(v: &[f64]) -> Self {
        ParamValue::Vector(v.to_vec())
    }
}
impl<const N: usize> From<[f64; N]> for ParamValue {
    fn from(v: [f64; N]) -> Self {
        ParamValue::Vector(v.to_vec())
    }
}
impl From<Vec<Vec<f64>>> for ParamValue {
    fn from(v: Vec<Vec<f64>>) -> Self {
        ParamValue::Matrix(v)
    }
}
impl<const R: usize, const C: usize> From<[[f64; C]; R]> for ParamValue {
    fn from(v: [[f64; C]; R]) -> Self {
        ParamValue::Matrix(v.iter().map(|r| r.to_vec()).collect())
    }
}

impl ParamValue {
    pub fn kind(&self) -> ParamKind {
        match self {
            ParamValue::Real(_) => ParamKind::Real,
            ParamValue::Bool(_) => ParamKind::Bool,
            ParamValue::Vector(_) => ParamKind::Vector,
            ParamValue::Matrix(_) => ParamKind::Matrix,
        }
    }
    /// Every numeric element (a `Bool` counts as 0/1).
    pub fn elements(&self) -> Vec<f64> {
        match self {
            ParamValue::Real(v) => vec![*v],
            ParamValue::Bool(b) => vec![f64::from(u8::from(*b))],
            ParamValue::Vector(v) => v.clone(),
            ParamValue::Matrix(m) => m.iter().flatten().copied().collect(),
        }
    }
}

impl std::fmt::Display for ParamValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        fn list(f: &mut std::fmt::Formatter<'_>, v: &[f64]) -> std::fmt::Result {
            f.write_str("{")?;
            for (i, x) in v.iter().enumerate() {
                if i > 0 {
                    f.write_str(", ")?;
                }
                write!(f, "{x}")?;
            }
            f.write_str("}")
        }
        match self {
            ParamValue::Real(v) => write!(f, "{v}"),
            ParamValue::Bool(b) => write!(f, "{b}"),
            ParamValue::Vector(v) => list(f, v),
            ParamValue::Matrix(m) => {
                f.write_str("{")?;
                for (i, r) in m.iter().enumerate() {
                    if i > 0 {
                        f.write_str(", ")?;
                    }
                    list(f, r)?;
                }
                f.write_str("}")
            }
        }
    }
}

impl std::fmt::Display for ParamKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            ParamKind::Real => "a real number",
            ParamKind::Bool => "a boolean",
            ParamKind::Vector => "a vector {…}",
            ParamKind::Matrix => "a matrix {{…}, …}",
        })
    }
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
    pub fn new() -> Self {
        Self::default()
    }
    /// Builder-style insertion (for blocks built in code).
    pub fn with(mut self, name: &str, value: impl Into<ParamValue>) -> Self {
        self.values.insert(name.to_string(), value.into());
        self
    }
    pub fn get(&self, name: &str) -> Option<&ParamValue> {
        self.values.get(name)
    }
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
