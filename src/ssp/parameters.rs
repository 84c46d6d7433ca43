//! Parameter values and units of SSP: `ssv:ParameterSet` (inline in a binding or the
//! root of an `.ssv` file), `ssm:ParameterMapping` (source name to target name; the
//! value transformations are refused), and `ssc:Unit` definitions.

use super::xml::{Element, Ns};
use super::{Loc, SspError};

/// A parameter's value, typed as the parameter set declares it.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamValue {
    Real(f64),
    Integer(i64),
    Boolean(bool),
}

/// One parameter of a set: its name, value, the unit the value is given in (Real only)
/// and where it was written.
#[derive(Clone, Debug, PartialEq)]
pub struct Parameter {
    pub name: String,
    pub value: ParamValue,
    pub unit: Option<String>,
    /// The value has been converted to SI from the unit it was given in.
    pub si: bool,
    pub loc: Loc,
}

/// An `ssc:Unit`: exponents of kg, m, s, A, K, mol, cd, rad and `SI = factor·x + offset`.
#[derive(Clone, Debug, PartialEq)]
pub struct Unit {
    pub name: String,
    pub base: [i32; 8],
    pub factor: f64,
    pub offset: f64,
}

/// The BaseUnit attributes in the order of [`Unit::base`].
pub const BASE_UNITS: [&str; 8] = ["kg", "m", "s", "A", "K", "mol", "cd", "rad"];

impl Unit {
    /// The dimension as Spindle checks it: a radian is dimensionless.
    pub fn exponents(&self) -> [i32; 7] {
        let b = self.base;
        [b[0], b[1], b[2], b[3], b[4], b[5], b[6]]
    }
}

/// The `ssc:Unit` children of a `Units` element.
pub fn read_units(units: &Element) -> Result<Vec<Unit>, SspError> {
    let mut out = Vec::new();
    for u in units.children_named(Ns::Ssc, "Unit") {
        let name = u.required("name")?.to_string();
        let mut base = [0i32; 8];
        let mut factor = 1.0;
        let mut offset = 0.0;
        if let Some(b) = u.child(Ns::Ssc, "BaseUnit") {
            for (slot, key) in base.iter_mut().zip(BASE_UNITS) {
                if let Some(x) = b.attr(key) {
                    *slot = x.trim().parse().map_err(|_| {
                        b.error(format!("BaseUnit `{key}` = {x:?} is not an integer"))
                    })?;
                }
            }
            factor = b.number("factor")?.unwrap_or(1.0);
            offset = b.number("offset")?.unwrap_or(0.0);
        }
        if out.iter().any(|o: &Unit| o.name == name) {
            return Err(u.error(format!("unit `{name}` is defined twice")));
        }
        out.push(Unit {
            name,
            base,
            factor,
            offset,
        });
    }
    Ok(out)
}

/// A parameter set's parameters and the units it defines.
pub fn read_parameter_set(set: &Element) -> Result<(Vec<Parameter>, Vec<Unit>), SspError> {
    if !set.is(Ns::Ssv, "ParameterSet") {
        return Err(set.error(format!(
            "expected an ssv:ParameterSet, found <{}>",
            set.qname
        )));
    }
    let mut params = Vec::new();
    let mut units = Vec::new();
    for c in &set.children {
        match (c.ns, c.name.as_str()) {
            (Ns::Ssv, "Parameters") => {
                for p in c.children_named(Ns::Ssv, "Parameter") {
                    params.push(read_parameter(p)?);
                }
            }
            (Ns::Ssv, "Units") => units = read_units(c)?,
            (Ns::Ssc, "Annotations") | (Ns::Other, _) => {}
            _ => return Err(c.error(format!("<{}> is not supported in a parameter set", c.qname))),
        }
    }
    Ok((params, units))
}

fn read_parameter(p: &Element) -> Result<Parameter, SspError> {
    let name = p.required("name")?.to_string();
    let Some(v) = p
        .children
        .iter()
        .find(|c| c.ns == Ns::Ssv && c.name != "Annotations")
    else {
        return Err(p.error(format!("parameter `{name}` has no value")));
    };
    let text = v.required("value")?;
    let bad = |what: &str| v.error(format!("parameter `{name}`: {text:?} is not {what}"));
    let value = match v.name.as_str() {
        "Real" | "Float64" | "Float32" => {
            ParamValue::Real(text.trim().parse().map_err(|_| bad("a number"))?)
        }
        "Integer" | "Int8" | "Int16" | "Int32" | "Int64" | "UInt8" | "UInt16" | "UInt32"
        | "UInt64" => ParamValue::Integer(text.trim().parse().map_err(|_| bad("an integer"))?),
        "Boolean" => ParamValue::Boolean(match text.trim() {
            "true" | "1" => true,
            "false" | "0" => false,
            _ => return Err(bad("a Boolean")),
        }),
        other => {
            return Err(v.error(format!(
                "parameter `{name}`: ssv:{other} values are not supported (Real, Integer and Boolean are)"
            )))
        }
    };
    Ok(Parameter {
        name,
        value,
        unit: v.attr("unit").map(String::from),
        si: false,
        loc: v.loc.clone(),
    })
}

/// An `ssm:ParameterMapping`'s entries: (source name, target name, where).
pub fn read_mapping(mapping: &Element) -> Result<Vec<(String, String, Loc)>, SspError> {
    if !mapping.is(Ns::Ssm, "ParameterMapping") {
        return Err(mapping.error(format!(
            "expected an ssm:ParameterMapping, found <{}>",
            mapping.qname
        )));
    }
    let mut out = Vec::new();
    for e in mapping.children_named(Ns::Ssm, "MappingEntry") {
        if let Some(t) = e.children.iter().find(|c| c.ns == Ns::Ssc) {
            return Err(t.error(format!(
                "<{}> in a parameter mapping is not supported (only renaming entries are)",
                t.qname
            )));
        }
        out.push((
            e.required("source")?.to_string(),
            e.required("target")?.to_string(),
            e.loc.clone(),
        ));
    }
    Ok(out)
}
