//! Result files: the CSV layout of a time series, written all or nothing.

use std::io::Write;
use std::path::Path;

use crate::lang::numfmt::Num;

/// Writes a result file all or nothing ([`spindle_fmi::atomic_file`]): a failure never
/// leaves a truncated `path` behind, and `-o /dev/null` stays a device.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), String> {
    spindle_fmi::atomic_file::write(path, write)
        .map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// A row's time as a result table writes it. An output time `start + k·interval`
/// computed in floating point is a few units in the last place off its decimal value
/// (`9 × 0.001` is `0.009000000000000001`); a time within two units in the last place of
/// its 15-significant-digit decimal is written as that decimal (`0.009`). Any other time
/// (an event instant) keeps every digit. Python's `Result.save` applies the same rule.
pub fn table_time(t: f64) -> f64 {
    if !t.is_finite() || t == 0.0 {
        return t;
    }
    let Ok(decimal) = format!("{t:.14e}").parse::<f64>() else {
        return t;
    };
    let ulp = f64::from_bits(t.abs().to_bits() + 1) - t.abs();
    if (decimal - t).abs() <= 2.0 * ulp {
        decimal
    } else {
        t
    }
}

/// The CSV: a header line `time,<name>,…` and one row per output time, every number in
/// its shortest form that parses back to the same `f64` ([`Num`]), the time as
/// [`table_time`] gives it.
pub fn write_csv(w: &mut dyn Write, ts: &spindle_components::TimeSeries) -> std::io::Result<()> {
    write!(w, "time")?;
    for n in &ts.names {
        write!(w, ",{n}")?;
    }
    writeln!(w)?;
    for (i, t) in ts.time.iter().enumerate() {
        write!(w, "{}", Num(table_time(*t)))?;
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
    use spindle_components::TimeSeries;

    #[test]
    fn grid_times_are_written_as_their_decimal_values() {
        assert_eq!(9.0 * 0.001, 0.009000000000000001);
        assert_eq!(table_time(9.0 * 0.001), 0.009);
        assert_eq!(table_time(0.1 + 0.2), 0.3);
        assert_eq!(table_time(1.0 + 3.0 * 2.5e-7), 1.00000075);
        // Every grid point of a long fine grid lands on its decimal.
        for k in 0..=200_000u32 {
            let t = f64::from(k) * 1e-5;
            let decimal: f64 = format!("{k}e-5").parse().unwrap();
            assert_eq!(table_time(t), decimal, "k = {k}");
        }
        // An event instant keeps all its digits; so do 0, tiny and huge times.
        let event = 0.123_456_789_012_345_68;
        assert_eq!(table_time(event), event);
        assert_eq!(table_time(1.0 / 3.0), 1.0 / 3.0);
        for t in [0.0, 5e-324, 1e300, f64::INFINITY] {
            assert_eq!(table_time(t), t);
        }
        assert!(table_time(f64::NAN).is_nan());
    }

    #[test]
    fn csv_numbers_round_trip_bit_exactly() {
        let tricky = [
            0.0,
            -0.0,
            0.1 + 0.2,
            1e300,
            1e-300,
            5e-324,
            f64::MAX,
            -f64::MIN_POSITIVE,
            0.005,
            123456.789,
            1e15,
            f64::NAN,
            f64::INFINITY,
        ];
        let ts = TimeSeries {
            names: vec!["x".into(), "y".into()],
            time: (0..tricky.len()).map(|i| i as f64 * 1e299).collect(),
            columns: vec![tricky.to_vec(), tricky.iter().map(|x| -x / 3.0).collect()],
            ..Default::default()
        };
        let mut buf = Vec::new();
        write_csv(&mut buf, &ts).unwrap();
        let text = String::from_utf8(buf).unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some("time,x,y"));
        let mut rows = 0;
        for (i, line) in lines.enumerate() {
            let f: Vec<&str> = line.split(',').collect();
            assert_eq!(f.len(), 3, "{line}");
            for (k, want) in [ts.time[i], ts.columns[0][i], ts.columns[1][i]]
                .into_iter()
                .enumerate()
            {
                assert!(f[k].len() <= 24, "short: {}", f[k]);
                let got: f64 = f[k].parse().unwrap();
                assert!(
                    got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()),
                    "{} parsed as {got:e}, wrote {want:e}",
                    f[k]
                );
            }
            rows += 1;
        }
        assert_eq!(rows, tricky.len());
        assert!(text.contains("\n1e299,"), "{text}");
    }

    #[test]
    fn atomic_write_leaves_nothing_on_failure() {
        let dir = std::env::temp_dir().join(format!("spindle-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("r.csv");
        let e = write_atomically(&p, |w| {
            w.write_all(b"time,x\n")?;
            Err(std::io::Error::other("disk full"))
        });
        assert!(e.is_err());
        assert!(!p.exists());
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
        write_atomically(&p, |w| w.write_all(b"ok\n")).unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "ok\n");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
