//! The result table of `spindle simulate` as CSV: rows on the output grid, with the
//! units in the header when asked for.

use std::io::Write;

use spindle_components::TimeSeries;

use crate::lang::numfmt::Num;

/// Where the CSV carries the units of its columns (`--units`).
#[derive(clap::ValueEnum, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum CsvUnits {
    /// Names only (`time,rotor.x`), what fmpy's `read_csv` and OpenModelica's CSV
    /// results have.
    #[default]
    None,
    /// Each name followed by its unit in brackets (`time [s],rotor.x [m]`); a
    /// dimensionless column keeps its bare name.
    Header,
    /// The names, then a second line with the units (`s,m`; empty when dimensionless),
    /// the layout spreadsheet users know.
    Row,
}

/// The CSV: a header (and a units line with [`CsvUnits::Row`]) and one row per output
/// time, every number in its shortest form that parses back to the same `f64`
/// ([`Num`]), the time as [`crate::result_file::table_time`] gives it. `unit(k)` is the unit of column `k` of `ts`.
pub fn write_csv_with_units(
    w: &mut dyn Write,
    ts: &TimeSeries,
    units: CsvUnits,
    unit: &dyn Fn(usize) -> String,
) -> std::io::Result<()> {
    let shown = |u: String| if u == "1" { String::new() } else { u };
    let labels: Vec<(String, String)> = std::iter::once(("time".to_string(), "s".to_string()))
        .chain(
            ts.names
                .iter()
                .enumerate()
                .map(|(k, n)| (n.clone(), shown(unit(k)))),
        )
        .collect();
    let header: Vec<String> = labels
        .iter()
        .map(|(n, u)| match units {
            CsvUnits::Header if !u.is_empty() => format!("{n} [{u}]"),
            _ => n.clone(),
        })
        .collect();
    writeln!(w, "{}", header.join(","))?;
    if units == CsvUnits::Row {
        let row: Vec<&str> = labels.iter().map(|(_, u)| u.as_str()).collect();
        writeln!(w, "{}", row.join(","))?;
    }
    for (i, t) in ts.time.iter().enumerate() {
        write!(w, "{}", Num(crate::result_file::table_time(*t)))?;
        for c in &ts.columns {
            write!(w, ",{}", Num(c.get(i).copied().unwrap_or(f64::NAN)))?;
        }
        writeln!(w)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series(time: Vec<f64>) -> TimeSeries {
        let n = time.len();
        TimeSeries {
            names: vec!["x".into(), "gain".into()],
            time,
            columns: vec![vec![1.5; n], vec![2.0; n]],
            ..Default::default()
        }
    }

    #[test]
    fn units_go_in_the_header_or_a_second_line() {
        let ts = series(vec![0.0, 0.5]);
        let unit = |k: usize| ["m", "1"][k].to_string();
        let text = |mode| {
            let mut buf = Vec::new();
            write_csv_with_units(&mut buf, &ts, mode, &unit).unwrap();
            String::from_utf8(buf).unwrap()
        };
        assert_eq!(text(CsvUnits::None), "time,x,gain\n0,1.5,2\n0.5,1.5,2\n");
        assert_eq!(
            text(CsvUnits::Header),
            "time [s],x [m],gain\n0,1.5,2\n0.5,1.5,2\n"
        );
        assert_eq!(
            text(CsvUnits::Row),
            "time,x,gain\ns,m,\n0,1.5,2\n0.5,1.5,2\n"
        );
    }
}
