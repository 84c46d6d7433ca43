//! The constant mass matrix, normalised once per (re)initialisation.

use crate::error::{SolverError, SolverErrorKind};
use crate::system::MassMatrix;

#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub(crate) enum Mass {
    Identity,
    /// `diag(d)`; zeros mark algebraic equations.
    Diagonal(Vec<f64>),
    /// General constant `M` as summed, sorted (row, col, value) triplets.
    General(Vec<(usize, usize, f64)>),
}

impl Mass {
    pub fn from_system(m: MassMatrix, n: usize, t: f64) -> Result<Mass, SolverError> {
        let bad = |msg: String| SolverError::new(SolverErrorKind::InvalidInput, t, msg);
        match m {
            MassMatrix::Identity => Ok(Mass::Identity),
            MassMatrix::Diagonal(d) => {
                if d.len() != n {
                    return Err(bad(format!(
                        "diagonal mass matrix has {} entries for a system of size {n}",
                        d.len()
                    )));
                }
                if let Some(i) = d.iter().position(|v| !v.is_finite()) {
                    return Err(bad(format!("mass matrix entry ({i}, {i}) is not finite")));
                }
                if d.iter().all(|&v| v == 1.0) {
                    Ok(Mass::Identity)
                } else {
                    Ok(Mass::Diagonal(d))
                }
            }
            MassMatrix::Sparse(mut tr) => {
                for &(r, c, v) in &tr {
                    if r >= n || c >= n {
                        return Err(bad(format!(
                            "mass matrix entry ({r}, {c}) outside a system of size {n}"
                        )));
                    }
                    if !v.is_finite() {
                        return Err(bad(format!("mass matrix entry ({r}, {c}) is not finite")));
                    }
                }
                tr.sort_by_key(|e| (e.1, e.0));
                let mut out: Vec<(usize, usize, f64)> = Vec::with_capacity(tr.len());
                for (r, c, v) in tr {
                    match out.last_mut() {
                        Some(last) if last.0 == r && last.1 == c => last.2 += v,
                        _ => out.push((r, c, v)),
                    }
                }
                out.retain(|e| e.2 != 0.0);
                if out.iter().all(|e| e.0 == e.1) {
                    let mut d = vec![0.0; n];
                    for (r, _, v) in out {
                        d[r] = v;
                    }
                    Mass::from_system(MassMatrix::Diagonal(d), n, t)
                } else {
                    Ok(Mass::General(out))
                }
            }
        }
    }

    /// r = M·yp − f
    #[inline]
    pub fn residual(&self, yp: &[f64], f: &[f64], r: &mut [f64]) {
        match self {
            Mass::Identity => {
                for i in 0..r.len() {
                    r[i] = yp[i] - f[i];
                }
            }
            Mass::Diagonal(d) => {
                for i in 0..r.len() {
                    r[i] = d[i] * yp[i] - f[i];
                }
            }
            Mass::General(tr) => {
                for i in 0..r.len() {
                    r[i] = -f[i];
                }
                for &(i, j, v) in tr {
                    r[i] += v * yp[j];
                }
            }
        }
    }

    /// (row, col) entries of M.
    pub fn entries(&self, n: usize) -> Vec<(usize, usize, f64)> {
        match self {
            Mass::Identity => (0..n).map(|i| (i, i, 1.0)).collect(),
            Mass::Diagonal(d) => d
                .iter()
                .enumerate()
                .filter(|e| *e.1 != 0.0)
                .map(|(i, &v)| (i, i, v))
                .collect(),
            Mass::General(tr) => tr.clone(),
        }
    }
}
