//! Quantities on the command line, read and printed one way everywhere: a value is an
//! expression of the model language (`195.9*mm`, `2*lb`) or a number directly followed
//! by a unit (`195.9mm`, `60000rpm`, `20kWh`), read as their product; printed values
//! carry an SI prefix (`1.094 GPa`, `72 MJ`).

use spindle_components::Dimension;

use crate::lang::eval::{eval, NoEnv, Val};
use crate::lang::numfmt::Num;
use crate::lang::parser::parse_expr_file;
use crate::lang::source::SourceMap;

/// The expression text of a value as written: `20kWh` → `20*(kWh)` when the text is not
/// an expression by itself but a number followed by a unit name is; otherwise the text
/// unchanged (so the language reports its own error at the user's text).
pub fn expression_text(text: &str) -> String {
    let text = text.trim();
    if parses(text) {
        return text.to_string();
    }
    match number_then_unit(text) {
        Some(product) if parses(&product) => product,
        _ => text.to_string(),
    }
}

fn parses(text: &str) -> bool {
    let mut sm = SourceMap::default();
    let f = sm.add("value", text, None);
    parse_expr_file(&sm, f).is_ok()
}

/// `20kWh` → `20*(kWh)`: the longest leading number followed by a unit name.
fn number_then_unit(text: &str) -> Option<String> {
    (1..text.len()).rev().find_map(|i| {
        if !text.is_char_boundary(i) {
            return None;
        }
        let (num, unit) = text.split_at(i);
        let starts_unit = unit.chars().next().is_some_and(char::is_alphabetic);
        (starts_unit && num.trim().parse::<f64>().is_ok()).then(|| format!("{num}*({unit})"))
    })
}

/// The SI value of a quantity and its dimension (`None`: a plain number).
pub fn evaluate(text: &str) -> Result<(f64, Option<Dimension>), String> {
    let shown = text.trim();
    let expr = expression_text(shown);
    let mut sm = SourceMap::default();
    let f = sm.add("value", &expr, None);
    let value = parse_expr_file(&sm, f)
        .and_then(|e| eval(&e, &mut NoEnv, &sm))
        .map_err(|d| format!("`{shown}`: {}", d.message))?;
    match value.v {
        Val::Num(x) if x.is_finite() => Ok((x, value.dim)),
        _ => Err(format!("`{shown}` is not a finite number")),
    }
}

/// A quantity of the `expected` dimension (`None`: a plain number); a plain number where
/// a dimension is expected is taken as SI.
pub fn parse(text: &str, expected: Option<Dimension>) -> Result<f64, String> {
    let (x, dim) = evaluate(text)?;
    check_dimension(text.trim(), dim, expected).map(|()| x)
}

/// A quantity that must carry its unit: a plain number is refused, since a bare
/// `60000` for a speed reads as rpm to some and as rad/s to others.
pub fn parse_with_unit(text: &str, expected: Dimension, example: &str) -> Result<f64, String> {
    let (x, dim) = evaluate(text)?;
    if dim.is_none() {
        return Err(format!(
            "`{}` has no unit; write it with one, e.g. `{example}`",
            text.trim()
        ));
    }
    check_dimension(text.trim(), dim, Some(expected)).map(|()| x)
}

fn check_dimension(
    text: &str,
    dim: Option<Dimension>,
    expected: Option<Dimension>,
) -> Result<(), String> {
    match (dim, expected) {
        (None, _) => Ok(()),
        (Some(d), Some(e)) if d == e => Ok(()),
        (Some(d), Some(e)) => Err(format!(
            "`{text}` is {}, expected {}",
            d.describe(),
            e.describe()
        )),
        (Some(d), None) => Err(format!(
            "`{text}` is {}, expected a plain number",
            d.describe()
        )),
    }
}

/// The SI prefix for a magnitude: the factor to divide by and its symbol, so that the
/// printed number lies in [1, 1000) (within the prefixes from femto to peta).
pub fn si_prefix(x: f64) -> (f64, &'static str) {
    const PREFIXES: [(i32, &str); 11] = [
        (-15, "f"),
        (-12, "p"),
        (-9, "n"),
        (-6, "µ"),
        (-3, "m"),
        (0, ""),
        (3, "k"),
        (6, "M"),
        (9, "G"),
        (12, "T"),
        (15, "P"),
    ];
    let a = x.abs();
    if !(a.is_finite() && a > 0.0) {
        return (1.0, "");
    }
    // Rounded to four digits first, so that 999.99 becomes 1 k rather than 1000.
    let rounded: f64 = format!("{a:.3e}").parse().unwrap_or(a);
    let exp3 = ((rounded.log10() / 3.0).floor() as i32 * 3).clamp(-15, 15);
    let (e, p) = PREFIXES
        .iter()
        .find(|(e, _)| *e == exp3)
        .copied()
        .unwrap_or((0, ""));
    (10f64.powi(e), p)
}

/// The SI prefix for a magnitude `x` in `unit` ([`si_prefix`]), or none for a unit that
/// takes no prefix here: compound ones, `1`, and `kg`, whose prefix is on the gram.
pub fn unit_prefix(x: f64, unit: &str) -> (f64, &'static str) {
    let prefixable = !unit.is_empty() && unit.chars().all(char::is_alphabetic) && unit != "kg";
    if prefixable {
        si_prefix(x)
    } else {
        (1.0, "")
    }
}

/// `x` in `unit` (an SI unit symbol such as `Pa`, `J`, `kg`) with an SI prefix and four
/// significant digits: `1.094 GPa`, `72 MJ`, `399.9 kJ`; units without a prefix
/// ([`unit_prefix`]) are printed unscaled.
pub fn format_si(x: f64, unit: &str) -> String {
    let (factor, prefix) = unit_prefix(x, unit);
    let shown = four_digits(x / factor);
    match unit {
        "" | "1" => shown,
        _ => format!("{shown} {prefix}{unit}"),
    }
}

/// Four significant digits, in the shortest form.
pub fn four_digits(x: f64) -> String {
    Num(format!("{x:.3e}").parse().unwrap_or(x)).to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_followed_by_units_are_products() {
        assert_eq!(expression_text("20mm"), "20*(mm)");
        assert_eq!(expression_text("20*mm"), "20*mm");
        assert_eq!(expression_text("1e3"), "1e3");
        assert_eq!(expression_text("30000*rpm"), "30000*rpm");
        assert_eq!(expression_text("abc"), "abc");
        let len = Some(Dimension::LENGTH);
        assert!((parse("195.9mm", len).unwrap() - 0.1959).abs() < 1e-15);
        assert!((parse("19.59*cm", len).unwrap() - 0.1959).abs() < 1e-15);
        assert_eq!(parse("0.02", len).unwrap(), 0.02);
        let e = Some(Dimension([2, 1, -2, 0, 0, 0, 0]));
        assert_eq!(parse("20kWh", e).unwrap(), 72e6);
        assert!(parse("20kg", e).unwrap_err().contains("expected"));
        assert!(parse("abc", e).is_err());
    }

    #[test]
    fn a_speed_needs_its_unit() {
        let w = Dimension([0, 0, -1, 0, 0, 0, 0]);
        let rpm = parse_with_unit("60000rpm", w, "60000rpm").unwrap();
        assert!((rpm - 60000.0 * std::f64::consts::PI / 30.0).abs() < 1e-9);
        let e = parse_with_unit("60000", w, "60000rpm").unwrap_err();
        assert!(e.contains("no unit") && e.contains("60000rpm"), "{e}");
    }

    #[test]
    fn printed_with_si_prefixes() {
        assert_eq!(format_si(1_093_700_000.0, "Pa"), "1.094 GPa");
        assert_eq!(format_si(72e6, "J"), "72 MJ");
        assert_eq!(format_si(399_890.0, "J"), "399.9 kJ");
        assert_eq!(format_si(999.99, "J"), "1 kJ");
        assert_eq!(format_si(2.0e-6, "m"), "2 µm");
        assert_eq!(format_si(4.4237, "kg"), "4.424 kg");
        assert_eq!(format_si(0.0, "Pa"), "0 Pa");
        assert_eq!(format_si(0.02026, "kg*m^2"), "0.02026 kg*m^2");
    }
}
