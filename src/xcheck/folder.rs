//! The files of a cross-check folder: every `<Model>.fmu` (searched recursively, as the
//! fmi-cross-check repository keeps one model per folder) with, beside it,
//! `<Model>_ref.opt` (the experiment), optional `<Model>_in.csv` (inputs) and optional
//! `<Model>_ref.csv` (the reference result).

use std::path::{Path, PathBuf};

use super::acceptance::Signals;

/// One FMU of the folder and its companion files.
#[derive(Clone, Debug, PartialEq)]
pub struct CrossCheckCase {
    pub model: String,
    pub fmu: PathBuf,
    /// `<Model>_ref.opt`, when it exists.
    pub options: Option<PathBuf>,
    pub input: Option<PathBuf>,
    pub reference: Option<PathBuf>,
}

impl CrossCheckCase {
    fn beside(fmu: &Path) -> Option<Self> {
        let model = fmu.file_stem()?.to_string_lossy().to_string();
        let dir = fmu.parent()?;
        let existing = |suffix: &str| {
            let p = dir.join(format!("{model}{suffix}"));
            p.is_file().then_some(p)
        };
        Some(CrossCheckCase {
            options: existing("_ref.opt"),
            input: existing("_in.csv"),
            reference: existing("_ref.csv"),
            fmu: fmu.to_path_buf(),
            model,
        })
    }

    /// Where the result goes: `<Model>_out.csv` beside the FMU, or under `out_dir` at
    /// the FMU's folder relative to `root`.
    pub fn output_path(&self, root: &Path, out_dir: Option<&Path>) -> PathBuf {
        let name = format!("{}_out.csv", self.model);
        let dir = self.fmu.parent().unwrap_or(Path::new("."));
        match out_dir {
            None => dir.join(name),
            Some(out) => out
                .join(dir.strip_prefix(root).unwrap_or(Path::new("")))
                .join(name),
        }
    }
}

/// Every `*.fmu` under `root`, sorted by path.
pub fn discover(root: &Path) -> Result<Vec<CrossCheckCase>, String> {
    let mut fmus = Vec::new();
    collect_fmus(root, &mut fmus)?;
    fmus.sort();
    Ok(fmus
        .iter()
        .filter_map(|f| CrossCheckCase::beside(f))
        .collect())
}

fn collect_fmus(dir: &Path, out: &mut Vec<PathBuf>) -> Result<(), String> {
    let entries = std::fs::read_dir(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    for entry in entries {
        let entry = entry.map_err(|e| format!("{}: {e}", dir.display()))?;
        let kind = entry
            .file_type()
            .map_err(|e| format!("{}: {e}", entry.path().display()))?;
        let path = entry.path();
        // Symbolic links are not followed: a link cycle would never end.
        if kind.is_dir() {
            collect_fmus(&path, out)?;
        } else if kind.is_file()
            && path
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("fmu"))
        {
            out.push(path);
        }
    }
    Ok(())
}

/// The experiment of `<Model>_ref.opt`: `Key, value` lines.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CrossCheckOptions {
    pub start_time: Option<f64>,
    pub stop_time: Option<f64>,
    pub step_size: Option<f64>,
    pub rel_tol: Option<f64>,
}

impl CrossCheckOptions {
    pub fn read(path: &Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        Self::parse(&text).map_err(|(line, e)| format!("{}:{line}: {e}", path.display()))
    }

    /// Unknown keys are ignored (the repository's files carry more than the four used).
    pub fn parse(text: &str) -> Result<Self, (usize, String)> {
        let mut o = CrossCheckOptions::default();
        for (i, line) in text.lines().enumerate() {
            let line = line.trim();
            if line.is_empty() {
                continue;
            }
            let (key, value) = line
                .split_once(',')
                .ok_or_else(|| (i + 1, format!("expected `Key, value`, got {line:?}")))?;
            let slot = match key.trim() {
                "StartTime" => &mut o.start_time,
                "StopTime" => &mut o.stop_time,
                "StepSize" => &mut o.step_size,
                "RelTol" => &mut o.rel_tol,
                _ => continue,
            };
            let v: f64 = value
                .trim()
                .parse()
                .map_err(|_| (i + 1, format!("{}: not a number: {value:?}", key.trim())))?;
            if !v.is_finite() {
                return Err((i + 1, format!("{}: not a finite number", key.trim())));
            }
            *slot = Some(v);
        }
        Ok(o)
    }
}

/// A result or reference CSV: a header (names optionally in double quotes), the first
/// column time, then numbers (`true`/`false` read as 1/0).
pub fn read_signals(path: &Path) -> Result<Signals, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    parse_signals(&text).map_err(|(line, e)| format!("{}:{line}: {e}", path.display()))
}

pub fn parse_signals(text: &str) -> Result<Signals, (usize, String)> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines.next().ok_or((1, "the file is empty".to_string()))?;
    let names: Vec<String> = header
        .split(',')
        .map(|s| s.trim().trim_matches('"').to_string())
        .collect();
    if names.len() < 2 {
        return Err((1, "expected a time column and at least one signal".into()));
    }
    let mut time = Vec::new();
    let mut columns: Vec<(String, Vec<f64>)> =
        names[1..].iter().map(|n| (n.clone(), Vec::new())).collect();
    for (i, line) in lines {
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if fields.len() != names.len() {
            return Err((
                i + 1,
                format!("{} fields, the header has {}", fields.len(), names.len()),
            ));
        }
        let values = fields
            .iter()
            .map(|f| parse_value(f).ok_or_else(|| (i + 1, format!("not a number: {f:?}"))))
            .collect::<Result<Vec<f64>, _>>()?;
        if time.last().is_some_and(|&last| values[0] < last) {
            return Err((i + 1, format!("time {} decreases", values[0])));
        }
        time.push(values[0]);
        for (c, v) in columns.iter_mut().zip(&values[1..]) {
            c.1.push(*v);
        }
    }
    Ok(Signals { time, columns })
}

fn parse_value(field: &str) -> Option<f64> {
    match field {
        "true" => Some(1.0),
        "false" => Some(0.0),
        _ => field.parse().ok(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_are_read_and_unknown_keys_ignored() {
        let o = CrossCheckOptions::parse(
            "StartTime, 0.0\nStopTime,   10\nStepSize, 1e-2\nRelTol, 1e-4\nOther, x\n",
        )
        .unwrap();
        assert_eq!(
            o,
            CrossCheckOptions {
                start_time: Some(0.0),
                stop_time: Some(10.0),
                step_size: Some(0.01),
                rel_tol: Some(1e-4),
            }
        );
    }

    #[test]
    fn a_bad_option_names_its_line() {
        let e = CrossCheckOptions::parse("StartTime, 0\nStopTime, ten\n").unwrap_err();
        assert_eq!(e.0, 2);
        assert!(e.1.contains("StopTime"), "{}", e.1);
        assert_eq!(CrossCheckOptions::parse("StopTime 3").unwrap_err().0, 1);
    }

    #[test]
    fn signals_with_quoted_names_and_booleans() {
        let s = parse_signals("\"time\",\"h\",\"b\"\n0,1.5,true\n0.5,1,false\n").unwrap();
        assert_eq!(s.time, vec![0.0, 0.5]);
        assert_eq!(s.column("h"), Some(&[1.5, 1.0][..]));
        assert_eq!(s.column("b"), Some(&[1.0, 0.0][..]));
    }

    #[test]
    fn malformed_signals_name_their_line() {
        assert_eq!(parse_signals("time,x\n0,1\n1\n").unwrap_err().0, 3);
        assert_eq!(parse_signals("time,x\n1,1\n0,1\n").unwrap_err().0, 3);
        assert_eq!(parse_signals("time,x\n0,abc\n").unwrap_err().0, 2);
        assert!(parse_signals("").is_err());
    }

    #[test]
    fn fmus_are_found_recursively_with_their_companions() {
        let root =
            std::env::temp_dir().join(format!("spindle-xcheck-discover-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let a = root.join("ToolA/1.0/Model1");
        std::fs::create_dir_all(&a).unwrap();
        for f in ["Model1.fmu", "Model1_ref.opt", "Model1_ref.csv"] {
            std::fs::write(a.join(f), "").unwrap();
        }
        std::fs::write(root.join("Top.fmu"), "").unwrap();
        std::fs::write(root.join("notes.txt"), "").unwrap();
        let cases = discover(&root).unwrap();
        assert_eq!(cases.len(), 2);
        let m1 = cases.iter().find(|c| c.model == "Model1").unwrap();
        assert_eq!(m1.options, Some(a.join("Model1_ref.opt")));
        assert_eq!(m1.reference, Some(a.join("Model1_ref.csv")));
        assert_eq!(m1.input, None);
        assert_eq!(m1.output_path(&root, None), a.join("Model1_out.csv"));
        assert_eq!(
            m1.output_path(&root, Some(Path::new("/out"))),
            Path::new("/out/ToolA/1.0/Model1/Model1_out.csv")
        );
        let top = cases.iter().find(|c| c.model == "Top").unwrap();
        assert_eq!(top.options, None);
        std::fs::remove_dir_all(&root).unwrap();
    }
}
