//! What both FMU blocks (`Fmi.CoSimulation`, `Fmi.ModelExchange`) make of an FMU's
//! variables: ports with their SI units (from the FMU's `UnitDefinitions`), the
//! conversion of values between the FMU's units and SI, typed start values from the
//! netlist, and reading and writing the port values.

use spindle_components::units::Dimension;
use spindle_components::{ParamValue, PortSpec};
use spindle_fmi::description::{
    Causality, ModelDescription, ScalarVariable, UnitDefinition, VariableType,
};
use spindle_fmi::description3::Layout3;
use spindle_fmi::import::CallError;

use super::instance::Instance;

use super::StartValue;

/// How a port's values convert between the FMU's unit and SI: `si = factor·fmu + offset`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Scale {
    pub factor: f64,
    pub offset: f64,
}

/// No conversion: the unit is SI (or absent).
const IDENTITY: Scale = Scale {
    factor: 1.0,
    offset: 0.0,
};

/// One FMU variable behind a port.
#[derive(Clone, Debug)]
pub(super) struct Channel {
    pub vr: u32,
    pub kind: Kind,
    pub scale: Scale,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Kind {
    Real,
    Integer,
    Boolean,
}

/// The FMU's dimension of a variable's effective unit (its own, else its `declaredType`'s,
/// as the description reader resolves it): from its `UnitDefinitions` (with the factor and
/// offset to SI), else the unit name read as a Spindle unit; no unit is unchecked.
pub(super) fn port_unit(
    md: &ModelDescription,
    v: &ScalarVariable,
) -> Result<(String, Scale), String> {
    let identity = IDENTITY;
    let VariableType::Real {
        unit: Some(unit), ..
    } = &v.ty
    else {
        return Ok((String::new(), identity));
    };
    if let Some(def) = md.unit_definitions.iter().find(|u| &u.name == unit) {
        return Ok((dimension_of(def)?.si_string(), scale_of(def)));
    }
    Dimension::parse(unit)
        .map(|d| (d.si_string(), identity))
        .map_err(|e| {
            format!(
                "variable {:?}: unit {unit:?} is neither in the FMU's UnitDefinitions nor an SI unit ({e})",
                v.name
            )
        })
}

/// The dimension of a variable's unit, when it has one Spindle can read.
pub fn unit_dimension(md: &ModelDescription, v: &ScalarVariable) -> Option<Dimension> {
    match port_unit(md, v) {
        Ok((unit, _)) if !unit.is_empty() => Dimension::parse(&unit).ok(),
        _ => None,
    }
}

/// The SI value of `raw`, a value of a Real variable in its own unit (its definition's
/// factor and offset; no unit or an unknown one: unchanged).
pub fn si_from_fmu_unit(md: &ModelDescription, v: &ScalarVariable, raw: f64) -> f64 {
    let scale = port_unit(md, v).map_or(IDENTITY, |(_, scale)| scale);
    scale.factor * raw + scale.offset
}

/// The value in a Real variable's own unit of the SI value `si`.
pub fn fmu_unit_from_si(md: &ModelDescription, v: &ScalarVariable, si: f64) -> f64 {
    let scale = port_unit(md, v).map_or(IDENTITY, |(_, scale)| scale);
    (si - scale.offset) / scale.factor
}

pub(super) fn dimension_of(def: &UnitDefinition) -> Result<Dimension, String> {
    // FMI orders the base units kg, m, s, A, K, mol, cd, rad; a radian is dimensionless.
    let [kg, m, s, a, k, mol, cd, _rad] = def.base;
    let mut d = [0i8; 7];
    for (slot, e) in d.iter_mut().zip([m, kg, s, a, k, mol, cd]) {
        *slot = i8::try_from(e)
            .map_err(|_| format!("unit {:?}: exponent {e} out of range", def.name))?;
    }
    Ok(Dimension(d))
}

fn scale_of(def: &UnitDefinition) -> Scale {
    Scale {
        factor: def.factor,
        offset: def.offset,
    }
}

fn kind_of(v: &ScalarVariable) -> Option<Kind> {
    match v.ty {
        VariableType::Real { .. } => Some(Kind::Real),
        VariableType::Integer { .. } => Some(Kind::Integer),
        VariableType::Boolean { .. } => Some(Kind::Boolean),
        VariableType::String { .. } => None,
    }
}

/// The SI start value of a port (outputs before initialisation, unconnected inputs).
pub(super) fn start_of(v: &ScalarVariable, scale: Scale) -> f64 {
    let raw = match &v.ty {
        VariableType::Real { start, .. } => start.unwrap_or(0.0),
        VariableType::Integer { start } => f64::from(start.unwrap_or(0)),
        VariableType::Boolean { start } => f64::from(u8::from(start.unwrap_or(false))),
        VariableType::String { .. } => 0.0,
    };
    scale.factor * raw + scale.offset
}

/// `base[i]` → (`base`, i), for the elements of an array the FMU lists one by one.
fn array_element(name: &str) -> Option<(&str, usize)> {
    let (base, rest) = name.strip_suffix(']')?.split_once('[')?;
    let i = rest.parse().ok()?;
    (!base.is_empty()).then_some((base, i))
}

/// The array a scalar of the description belongs to, and its 0-based position in it:
/// for an FMI 3.0 FMU the array variable it was flattened from (any rank, row-major;
/// also an array of one element), for FMI 2.0 a name `base[i]`.
fn array_position(
    layout: Option<&Layout3>,
    index: usize,
    v: &ScalarVariable,
) -> Option<(String, usize)> {
    let Some(layout) = layout else {
        return array_element(&v.name).map(|(base, i)| (base.to_string(), i - 1));
    };
    let e = layout.elements.get(index)?;
    let (name, _, _) = layout.arrays.iter().find(|(_, vr, _)| *vr == e.vr)?;
    Some((name.clone(), e.index))
}

/// The ports of one causality: one scalar port per variable, except that an array —
/// an FMI 3.0 array variable (given `layout`, the FMU's 3.0 layout), or consecutive
/// FMI 2.0 variables `base[1]` … `base[n]` of the same kind and unit (an exported
/// vector) — is one vector port `base` of its number of elements.
pub(super) fn ports(
    md: &ModelDescription,
    layout: Option<&Layout3>,
    causality: Causality,
) -> Result<(Vec<PortSpec>, Vec<Channel>), String> {
    let mut specs: Vec<PortSpec> = Vec::new();
    let mut channels: Vec<Channel> = Vec::new();
    // the array base of the last port, while it can still grow
    let mut open: Option<String> = None;
    for (index, v) in md.variables.iter().enumerate() {
        if v.causality != causality {
            continue;
        }
        let Some(kind) = kind_of(v) else {
            return Err(format!(
                "{causality} {:?} is a String: only Real, Integer and Boolean ports are supported",
                v.name
            ));
        };
        let (unit, scale) = port_unit(md, v)?;
        let element = array_position(layout, index, v);
        let extends = match (&element, &open, specs.last(), channels.last()) {
            (Some((base, i)), Some(b), Some(last), Some(c)) => {
                b == base && *i == last.size && last.unit == unit && c.kind == kind
            }
            _ => false,
        };
        channels.push(Channel {
            vr: v.value_reference,
            kind,
            scale,
        });
        if extends {
            if let Some(last) = specs.last_mut() {
                last.size += 1;
            }
            continue;
        }
        let (name, first) = match element {
            Some((base, 0)) => (base, true),
            _ => (v.name.clone(), false),
        };
        open = first.then(|| name.clone());
        let description = v.description.clone().unwrap_or_else(|| match kind {
            Kind::Real => format!("FMU {causality} {name}"),
            Kind::Integer => format!("FMU {causality} {name} (Integer)"),
            Kind::Boolean => format!("FMU {causality} {name} (Boolean, 0/1)"),
        });
        let mut spec = PortSpec::scalar(&name, &unit, &description);
        if causality == Causality::Input {
            spec = spec.with_default(start_of(v, scale));
        }
        specs.push(spec);
    }
    Ok((specs, channels))
}

/// A netlist value for an FMU variable, typed by it. Netlist values are SI, like the
/// ports' values: a Real is converted to the variable's unit (5 mm arrives as 0.005 and
/// is set as 5); a unit Spindle cannot read passes the number as given.
pub fn start_value(
    md: &ModelDescription,
    v: &ScalarVariable,
    value: &ParamValue,
) -> Result<StartValue, String> {
    let vr = v.value_reference;
    let number = match value {
        ParamValue::Real(x) if x.is_finite() => *x,
        ParamValue::Bool(b) => f64::from(u8::from(*b)),
        _ => return Err("expected a finite number or a Boolean".into()),
    };
    Ok(match v.ty {
        VariableType::Real { .. } => {
            let scale = port_unit(md, v).map_or(IDENTITY, |(_, scale)| scale);
            StartValue::Real(vr, (number - scale.offset) / scale.factor)
        }
        VariableType::Integer { .. } if number.fract() == 0.0 && number.abs() < 2.0e9 => {
            StartValue::Integer(vr, number as i32)
        }
        VariableType::Integer { .. } => return Err(format!("{number} is not an Integer")),
        VariableType::Boolean { .. } => StartValue::Boolean(vr, number != 0.0),
        VariableType::String { .. } => return Err("String variables cannot be set".into()),
    })
}

/// Sets the FMU's inputs from SI values `u`, one per channel.
pub(super) fn write_inputs(
    slave: &Instance,
    channels: &[Channel],
    u: &[f64],
) -> Result<(), CallError> {
    for (c, &x) in channels.iter().zip(u) {
        let raw = (x - c.scale.offset) / c.scale.factor;
        match c.kind {
            Kind::Real => slave.set_real(&[c.vr], &[raw])?,
            // Saturating conversion: a NaN or huge input cannot crash the cast.
            Kind::Integer => slave.set_integer(&[c.vr], &[raw.round() as i32])?,
            Kind::Boolean => slave.set_boolean(&[c.vr], &[raw != 0.0])?,
        }
    }
    Ok(())
}

/// Reads the FMU's values of `channels` into `out` in SI.
pub(super) fn read_channels(
    slave: &Instance,
    channels: &[Channel],
    out: &mut [f64],
) -> Result<(), CallError> {
    // The Reals in one call (one round trip for an isolated FMU), in channel order.
    let real: Vec<u32> = channels
        .iter()
        .filter(|c| c.kind == Kind::Real)
        .map(|c| c.vr)
        .collect();
    let reals = if real.is_empty() {
        Vec::new()
    } else {
        slave.get_real(&real)?
    };
    let mut next_real = reals.into_iter();
    for (c, y) in channels.iter().zip(out.iter_mut()) {
        let raw = match c.kind {
            Kind::Real => next_real.next().unwrap_or(f64::NAN),
            Kind::Integer => f64::from(slave.get_integer(&[c.vr])?[0]),
            Kind::Boolean => f64::from(u8::from(slave.get_boolean(&[c.vr])?[0])),
        };
        *y = c.scale.factor * raw + c.scale.offset;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use spindle_fmi::description::Variability;

    fn real(name: &str, unit: Option<&str>) -> ScalarVariable {
        ScalarVariable {
            name: name.into(),
            value_reference: 0,
            description: None,
            causality: Causality::Output,
            variability: Variability::Continuous,
            initial: None,
            ty: VariableType::Real {
                unit: unit.map(str::to_string),
                start: Some(2.0),
                derivative: None,
                nominal: None,
            },
        }
    }

    fn description() -> ModelDescription {
        let mut md = ModelDescription::new("M", "{0}");
        md.unit_definitions = vec![
            UnitDefinition {
                name: "mm".into(),
                base: [0, 1, 0, 0, 0, 0, 0, 0],
                factor: 1e-3,
                offset: 0.0,
            },
            UnitDefinition {
                name: "degC".into(),
                base: [0, 0, 0, 0, 1, 0, 0, 0],
                factor: 1.0,
                offset: 273.15,
            },
            UnitDefinition {
                name: "rpm".into(),
                base: [0, 0, -1, 0, 0, 0, 0, 1],
                factor: std::f64::consts::PI / 30.0,
                offset: 0.0,
            },
        ];
        md
    }

    #[test]
    fn defined_units_give_the_dimension_and_the_conversion_to_si() {
        let md = description();
        let (unit, scale) = port_unit(&md, &real("x", Some("mm"))).unwrap();
        assert_eq!(Dimension::parse(&unit), Ok(Dimension::LENGTH));
        assert_eq!(start_of(&real("x", Some("mm")), scale), 2e-3);
        let (unit, scale) = port_unit(&md, &real("T", Some("degC"))).unwrap();
        assert_eq!(Dimension::parse(&unit), Ok(Dimension::TEMPERATURE));
        assert!((start_of(&real("T", Some("degC")), scale) - 275.15).abs() < 1e-12);
        // The radian is dimensionless: rpm is a frequency.
        let (unit, _) = port_unit(&md, &real("w", Some("rpm"))).unwrap();
        assert_eq!(Dimension::parse(&unit), Ok(Dimension::TIME.powi(-1)));
    }

    #[test]
    fn undefined_units_are_read_as_si_and_unknown_ones_refused() {
        let md = description();
        let (unit, scale) = port_unit(&md, &real("F", Some("N"))).unwrap();
        assert_eq!(Dimension::parse(&unit), Dimension::parse("kg.m/s2"));
        assert_eq!(scale.factor, 1.0);
        assert_eq!(port_unit(&md, &real("y", None)).unwrap().0, "");
        let e = port_unit(&md, &real("z", Some("furlong"))).unwrap_err();
        assert!(e.contains("\"furlong\"") && e.contains("\"z\""), "{e}");
    }

    #[test]
    fn consecutive_array_elements_are_one_vector_port() {
        let mut md = description();
        md.variables = ["p[1]", "p[2]", "p[3]", "q", "r[2]", "s[1]", "s[2]"]
            .iter()
            .map(|n| real(n, Some("m")))
            .collect();
        // an element in another unit starts a port of its own
        md.variables.push(real("s[3]", Some("N")));
        let (specs, channels) = ports(&md, None, Causality::Output).unwrap();
        let shape: Vec<(&str, usize)> = specs.iter().map(|p| (p.name.as_str(), p.size)).collect();
        assert_eq!(
            shape,
            [("p", 3), ("q", 1), ("r[2]", 1), ("s", 2), ("s[3]", 1)]
        );
        assert_eq!(channels.len(), 8);
    }

    #[test]
    fn an_fmi3_array_of_any_rank_is_one_vector_port_named_after_it() {
        use spindle_fmi::description3::{Element3, Type3};
        let mut md = description();
        let names = ["M[1,1]", "M[1,2]", "M[2,1]", "M[2,2]", "k", "v[1]", "w[1]"];
        md.variables = names.iter().map(|n| real(n, Some("m"))).collect();
        // M: a 2×2 array (vr 5); k: a scalar (vr 6); v: an array of one element (vr 7);
        // w[1]: a scalar whose name only looks like an element (vr 8)
        let element = |vr: u32, index: usize, len: usize| Element3 {
            name: String::new(),
            vr,
            index,
            len,
            ty: Type3::Float64,
            structural: false,
        };
        let layout = Layout3 {
            elements: vec![
                element(5, 0, 4),
                element(5, 1, 4),
                element(5, 2, 4),
                element(5, 3, 4),
                element(6, 0, 1),
                element(7, 0, 1),
                element(8, 0, 1),
            ],
            arrays: vec![("M".into(), 5, vec![2, 2]), ("v".into(), 7, vec![1])],
            ..Layout3::default()
        };
        let (specs, channels) = ports(&md, Some(&layout), Causality::Output).unwrap();
        let shape: Vec<(&str, usize)> = specs.iter().map(|p| (p.name.as_str(), p.size)).collect();
        assert_eq!(shape, [("M", 4), ("k", 1), ("v", 1), ("w[1]", 1)]);
        assert_eq!(channels.len(), 7);
    }

    #[test]
    fn netlist_values_arrive_in_si_and_are_set_in_the_variables_unit() {
        let md = description();
        let set = |unit: &str, si: f64| match start_value(
            &md,
            &real("p", Some(unit)),
            &ParamValue::Real(si),
        ) {
            Ok(StartValue::Real(_, raw)) => raw,
            other => panic!("{other:?}"),
        };
        assert!((set("mm", 0.005) - 5.0).abs() < 1e-12);
        assert!((set("degC", 300.0) - 26.85).abs() < 1e-9);
        assert_eq!(set("N", 3.0), 3.0);
        // a unit Spindle cannot read: the number as given
        assert_eq!(set("furlong", 3.0), 3.0);
    }

    #[test]
    fn netlist_values_are_typed_by_the_variable() {
        let md = description();
        let mut v = real("k", None);
        assert_eq!(
            start_value(&md, &v, &ParamValue::Real(3.0)),
            Ok(StartValue::Real(0, 3.0))
        );
        v.ty = VariableType::Integer { start: None };
        assert_eq!(
            start_value(&md, &v, &ParamValue::Real(3.0)),
            Ok(StartValue::Integer(0, 3))
        );
        assert!(start_value(&md, &v, &ParamValue::Real(2.5)).is_err());
        assert!(start_value(&md, &v, &ParamValue::Real(f64::NAN)).is_err());
        v.ty = VariableType::Boolean { start: None };
        assert_eq!(
            start_value(&md, &v, &ParamValue::Bool(true)),
            Ok(StartValue::Boolean(0, true))
        );
    }
}
