//! The results table: one CSV row per case — `case`, the varied parameters, the
//! recorded quantities, `status`, `wall_time` (s), `error` — numbers in their shortest
//! round-trip form, so that the same case gives the same text on every path.
//! Also reads a table back (to resume a study or merge shards), checking that its rows
//! belong to this study.

use std::collections::BTreeMap;

use super::{Case, CaseResult, Status, Study};
use crate::lang::numfmt::Num;

/// Column names every table has; a study may not use them for its own columns.
pub const RESERVED: [&str; 4] = ["case", "status", "wall_time", "error"];

pub fn header(study: &Study) -> Vec<String> {
    let mut h = vec!["case".to_string()];
    h.extend(study.varied.iter().map(|v| v.column()));
    h.extend(study.quantities.iter().map(|q| q.name().to_string()));
    h.extend(["status", "wall_time", "error"].map(String::from));
    h
}

/// The header as a CSV line (with its newline).
pub fn header_line(study: &Study) -> String {
    join(&header(study))
}

/// One case's row as a CSV line (with its newline).
pub fn row(case: &Case, r: &CaseResult) -> String {
    let mut fields = vec![case.id.to_string()];
    fields.extend(case.levels.iter().map(|l| l.cell.clone()));
    fields.extend(r.values.iter().map(|v| Num(*v).to_string()));
    fields.push(r.status.label().to_string());
    fields.push(format!("{:.4}", r.wall));
    fields.push(r.error.clone());
    join(&fields)
}

fn join(fields: &[String]) -> String {
    let mut line = fields
        .iter()
        .map(|f| quote(f))
        .collect::<Vec<_>>()
        .join(",");
    line.push('\n');
    line
}

/// RFC 4180 quoting where needed (a comma, a quote, or spaces at either end).
fn quote(field: &str) -> String {
    if field.contains([',', '"']) || field.trim() != field {
        format!("\"{}\"", field.replace('"', "\"\""))
    } else {
        field.to_string()
    }
}

/// Splits one CSV line (no line breaks inside fields: rows never contain them).
pub fn split(line: &str) -> Result<Vec<String>, String> {
    let mut fields = Vec::new();
    let mut chars = line.chars().peekable();
    loop {
        let mut field = String::new();
        if chars.peek() == Some(&'"') {
            chars.next();
            loop {
                match chars.next() {
                    Some('"') if chars.peek() == Some(&'"') => {
                        chars.next();
                        field.push('"');
                    }
                    Some('"') => break,
                    Some(c) => field.push(c),
                    None => return Err("an unterminated quoted field".into()),
                }
            }
            match chars.next() {
                None => {
                    fields.push(field);
                    return Ok(fields);
                }
                Some(',') => fields.push(field),
                Some(c) => return Err(format!("{c:?} after a quoted field")),
            }
        } else {
            loop {
                match chars.next() {
                    None => {
                        fields.push(field);
                        return Ok(fields);
                    }
                    Some(',') => break,
                    Some(c) => field.push(c),
                }
            }
            fields.push(field);
        }
    }
}

/// A row read back from a table.
#[derive(Clone, Debug, PartialEq)]
pub struct StoredRow {
    /// The line as written, with its newline.
    pub line: String,
    pub status: Status,
}

/// What reading a table found.
#[derive(Debug, Default)]
pub struct Stored {
    pub rows: BTreeMap<usize, StoredRow>,
    /// Lines that are not complete rows (an interrupted write), dropped.
    pub dropped: usize,
}

/// Reads the rows of a table written for `study` (whose cases are `cases`). A table of
/// another study — another header, or a case id whose parameter values differ — is an
/// error, so that a changed study file never mixes old rows into new results. Of rows
/// with the same case id the first is kept.
pub fn read(text: &str, study: &Study, cases: &[Case]) -> Result<Stored, String> {
    let mut stored = Stored::default();
    let mut lines = text.split_inclusive('\n');
    let Some(first) = lines.next() else {
        return Ok(stored);
    };
    let want = header(study);
    let got = split(first.trim_end_matches(['\n', '\r']))?;
    if got != want {
        return Err(format!(
            "its columns are {}, but this study's are {}",
            got.join(","),
            want.join(",")
        ));
    }
    let status_col = want.len() - 3;
    for line in lines {
        let fields = match line.strip_suffix('\n').map(split) {
            Some(Ok(f)) if f.len() == want.len() => f,
            _ => {
                stored.dropped += 1;
                continue;
            }
        };
        let (Ok(id), Some(status)) = (
            fields[0].parse::<usize>(),
            parse_status(&fields[status_col]),
        ) else {
            stored.dropped += 1;
            continue;
        };
        let case = cases
            .get(id)
            .ok_or_else(|| format!("case {id} is not in this study ({} cases)", cases.len()))?;
        for (k, level) in case.levels.iter().enumerate() {
            if fields[1 + k] != level.cell {
                return Err(format!(
                    "case {id} has {}={}, but this study gives {}={}",
                    want[1 + k],
                    fields[1 + k],
                    want[1 + k],
                    level.cell
                ));
            }
        }
        stored.rows.entry(id).or_insert(StoredRow {
            line: line.to_string(),
            status,
        });
    }
    Ok(stored)
}

fn parse_status(s: &str) -> Option<Status> {
    match s {
        "ok" => Some(Status::Ok),
        "failed" => Some(Status::Failed),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn study() -> Study {
        super::super::spec::parse(
            "model = \"m.mo\"\n[[vary]]\nname = \"k\"\nvalues = [1, 2, 3]\n[[record]]\nname = \"x\"\nkind = \"final\"\nsignal = \"y\"\n",
            Path::new("."),
            "s.toml",
        )
        .unwrap()
    }

    fn result(id: usize, value: f64, error: &str) -> CaseResult {
        CaseResult {
            id,
            values: vec![value],
            status: if error.is_empty() {
                Status::Ok
            } else {
                Status::Failed
            },
            error: error.into(),
            wall: 0.5,
        }
    }

    #[test]
    fn rows_round_trip_through_the_reader() {
        let s = study();
        let cases = s.cases();
        let mut text = header_line(&s);
        assert_eq!(text, "case,k,x,status,wall_time,error\n");
        text += &row(&cases[2], &result(2, 0.1 + 0.2, ""));
        text += &row(&cases[0], &result(0, f64::NAN, "error: bad \"k\", really"));
        text += "1,2,0.5,ok"; // an interrupted write
        let stored = read(&text, &s, &cases).unwrap();
        assert_eq!(stored.rows.len(), 2);
        assert_eq!(stored.dropped, 1);
        assert_eq!(stored.rows[&2].line, "2,3,0.30000000000000004,ok,0.5000,\n");
        assert_eq!(stored.rows[&0].status, Status::Failed);
        let f = split(stored.rows[&0].line.trim_end()).unwrap();
        assert_eq!(f[5], "error: bad \"k\", really");
        assert_eq!(f[2], "NaN");
    }

    #[test]
    fn rows_of_another_study_are_refused() {
        let s = study();
        let cases = s.cases();
        let e = read("case,k,y,status,wall_time,error\n", &s, &cases).unwrap_err();
        assert!(e.contains("columns"), "{e}");
        let e = read(
            "case,k,x,status,wall_time,error\n1,7,0,ok,0.1,\n",
            &s,
            &cases,
        )
        .unwrap_err();
        assert!(e.contains("k=7") && e.contains("k=2"), "{e}");
        let e = read(
            "case,k,x,status,wall_time,error\n9,1,0,ok,0.1,\n",
            &s,
            &cases,
        )
        .unwrap_err();
        assert!(e.contains("case 9"), "{e}");
    }
}
