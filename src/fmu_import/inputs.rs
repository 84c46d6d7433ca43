//! Input signals for an imported FMU from a CSV file in the FMI cross-check format:
//! a header `time,<input name>,…`, one row per sample, times non-decreasing (a time
//! repeated marks a discontinuity: the later row holds from that instant on).
//! Continuous Real inputs are interpolated linearly, discrete ones (Integer, Boolean,
//! Enumeration, discrete Real) hold the last sample at or before `t`.

use std::path::Path;

use spindle_fmi::description::{Causality, Variability, VariableType};
use spindle_fmi::ModelDescription;

/// How one input column is applied.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputKind {
    Real,
    Integer,
    Boolean,
}

/// The samples of every input column, checked against a model description.
#[derive(Clone, Debug, PartialEq)]
pub struct InputTable {
    pub time: Vec<f64>,
    pub names: Vec<String>,
    /// `columns[k][i]`: column `k` at `time[i]` (Booleans as 0/1).
    pub columns: Vec<Vec<f64>>,
    pub kinds: Vec<InputKind>,
    pub continuous: Vec<bool>,
    pub value_references: Vec<u32>,
}

impl InputTable {
    /// Reads `path` and matches its columns to the FMU's inputs by name.
    pub fn read(path: &Path, md: &ModelDescription) -> Result<Self, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
        Self::parse(&text, md).map_err(|e| format!("{}: {e}", path.display()))
    }

    /// Parses the CSV text (see the module documentation).
    pub fn parse(text: &str, md: &ModelDescription) -> Result<Self, String> {
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty());
        let (_, header) = lines.next().ok_or("the input file is empty")?;
        let cells: Vec<String> = header.split(',').map(|c| unquote(c.trim())).collect();
        if cells.first().map(String::as_str) != Some("time") {
            return Err(format!(
                "line 1: the first column must be `time`, found {:?}",
                cells.first().cloned().unwrap_or_default()
            ));
        }
        let mut table = InputTable {
            time: Vec::new(),
            names: Vec::new(),
            columns: Vec::new(),
            kinds: Vec::new(),
            continuous: Vec::new(),
            value_references: Vec::new(),
        };
        for name in &cells[1..] {
            let v = md
                .variable(name)
                .ok_or_else(|| format!("line 1: the FMU has no variable {name:?}"))?;
            if v.causality != Causality::Input {
                return Err(format!(
                    "line 1: {name} is not an input of the FMU (causality {})",
                    v.causality
                ));
            }
            let kind = match v.ty {
                VariableType::Real { .. } => InputKind::Real,
                VariableType::Integer { .. } => InputKind::Integer,
                VariableType::Boolean { .. } => InputKind::Boolean,
                VariableType::String { .. } => {
                    return Err(format!("line 1: {name} is a String input, not supported"))
                }
            };
            table.names.push(name.clone());
            table.kinds.push(kind);
            table
                .continuous
                .push(kind == InputKind::Real && v.variability == Variability::Continuous);
            table.value_references.push(v.value_reference);
            table.columns.push(Vec::new());
        }
        for (i, line) in lines {
            let row: Vec<&str> = line.split(',').map(str::trim).collect();
            if row.len() != cells.len() {
                return Err(format!(
                    "line {}: {} values, the header has {}",
                    i + 1,
                    row.len(),
                    cells.len()
                ));
            }
            let num = |s: &str| -> Result<f64, String> {
                match s {
                    "true" => Ok(1.0),
                    "false" => Ok(0.0),
                    _ => s
                        .parse::<f64>()
                        .ok()
                        .filter(|x| x.is_finite())
                        .ok_or_else(|| format!("line {}: {s:?} is not a finite number", i + 1)),
                }
            };
            let t = num(row[0])?;
            if let Some(&last) = table.time.last() {
                if t < last {
                    return Err(format!(
                        "line {}: time {t} is before the previous row's {last}",
                        i + 1
                    ));
                }
            }
            table.time.push(t);
            for (k, cell) in row[1..].iter().enumerate() {
                table.columns[k].push(num(cell)?);
            }
        }
        if table.time.is_empty() {
            return Err("the input file has a header but no rows".into());
        }
        Ok(table)
    }

    /// Value of column `k` at `t` (right limit at a repeated time; constant outside).
    pub fn value(&self, k: usize, t: f64) -> f64 {
        let col = &self.columns[k];
        // The last row at or before t: at a repeated time, the later row holds.
        let after = self.time.partition_point(|&ti| ti <= t);
        if after == 0 {
            return col[0];
        }
        let i = after - 1;
        if !self.continuous[k] || i + 1 == self.time.len() || self.time[i] == t {
            return col[i];
        }
        let (t0, t1) = (self.time[i], self.time[i + 1]);
        col[i] + (col[i + 1] - col[i]) * (t - t0) / (t1 - t0)
    }
}

impl InputTable {
    /// The first time after `t` at which a held input changes value or a continuous one
    /// jumps (a repeated time): an input event.
    pub fn next_discrete_change(&self, t: f64) -> Option<f64> {
        let first = self.time.partition_point(|&ti| ti <= t);
        (first.max(1)..self.time.len())
            .find(|&i| {
                self.time[i] == self.time[i - 1]
                    || (0..self.names.len()).any(|k| {
                        !self.continuous[k] && self.columns[k][i] != self.columns[k][i - 1]
                    })
            })
            .map(|i| self.time[i])
            .filter(|&ti| ti > t)
    }
}

fn unquote(s: &str) -> String {
    s.strip_prefix('"')
        .and_then(|s| s.strip_suffix('"'))
        .unwrap_or(s)
        .to_string()
}

#[cfg(test)]
mod tests {
    use super::*;
    use spindle_fmi::description::ScalarVariable;

    fn md() -> ModelDescription {
        let mut md = ModelDescription::new("m", "{0}");
        let var = |name: &str, vr, variability, ty| ScalarVariable {
            name: name.into(),
            value_reference: vr,
            description: None,
            causality: Causality::Input,
            variability,
            initial: None,
            ty,
        };
        md.variables.push(var(
            "u",
            1,
            Variability::Continuous,
            VariableType::Real {
                unit: None,
                start: Some(0.0),
                derivative: None,
                nominal: None,
            },
        ));
        md.variables.push(var(
            "b",
            2,
            Variability::Discrete,
            VariableType::Boolean { start: Some(false) },
        ));
        md
    }

    #[test]
    fn continuous_interpolates_discrete_holds_and_repeated_times_jump() {
        let t = InputTable::parse("time,u,b\n0,0,0\n1,2,1\n1,10,0\n2,12,1\n", &md()).unwrap();
        assert_eq!(t.value(0, -1.0), 0.0);
        assert_eq!(t.value(0, 0.5), 1.0);
        assert_eq!(t.value(0, 1.0), 10.0, "right limit at the discontinuity");
        assert_eq!(t.value(0, 1.5), 11.0);
        assert_eq!(t.value(0, 5.0), 12.0);
        assert_eq!(t.value(1, 0.99), 0.0, "a Boolean holds, never interpolated");
        assert_eq!(t.value(1, 1.0), 0.0);
        assert_eq!(t.value(1, 2.0), 1.0);
        assert_eq!(t.next_discrete_change(0.0), Some(1.0));
        assert_eq!(t.next_discrete_change(1.0), Some(2.0));
        assert_eq!(t.next_discrete_change(2.0), None);
    }

    #[test]
    fn refuses_unknown_columns_disorder_and_garbage() {
        let e = InputTable::parse("time,x\n0,1\n", &md()).unwrap_err();
        assert!(e.contains("no variable \"x\""), "{e}");
        let e = InputTable::parse("time,u\n1,1\n0,1\n", &md()).unwrap_err();
        assert!(e.contains("line 3") && e.contains("before"), "{e}");
        let e = InputTable::parse("time,u\n0,nan\n", &md()).unwrap_err();
        assert!(e.contains("not a finite number"), "{e}");
        let e = InputTable::parse("t,u\n0,1\n", &md()).unwrap_err();
        assert!(e.contains("`time`"), "{e}");
    }
}
