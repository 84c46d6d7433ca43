//! Numerical linearisation of `M·y′ = f(t, y, u)`, `out = g(t, y, u)` at an operating
//! point, with elimination of the algebraic unknowns.

use std::fmt;
use std::io::Write;
use std::path::Path;

use faer::prelude::*;
use faer::Mat;
use spindle_solver::MassMatrix;

use super::Plant;

/// Why a linearisation failed.
#[derive(Clone, Debug, PartialEq)]
pub enum LinearizeError {
    /// The operating point has the wrong length or is not finite.
    BadPoint(String),
    /// `f` or `g` returned a non-finite value near the operating point.
    NonFinite(String),
    /// The mass matrix is not of the semi-explicit form (zero rows ≠ zero columns), or
    /// its differential block is singular.
    MassMatrix(String),
    /// `∂f_z/∂z` is singular: the DAE is not index 1 at this point.
    SingularAlgebraic(String),
}

impl fmt::Display for LinearizeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LinearizeError::BadPoint(m) => write!(f, "linearisation: bad operating point: {m}"),
            LinearizeError::NonFinite(m) => write!(f, "linearisation: {m}"),
            LinearizeError::MassMatrix(m) => write!(f, "linearisation: mass matrix: {m}"),
            LinearizeError::SingularAlgebraic(m) => write!(f, "linearisation: {m}"),
        }
    }
}

impl std::error::Error for LinearizeError {}

/// Dense constant mass matrix of a system.
pub fn dense_mass(m: &MassMatrix, n: usize) -> Mat<f64> {
    let mut out = Mat::<f64>::zeros(n, n);
    match m {
        MassMatrix::Identity => {
            for i in 0..n {
                out[(i, i)] = 1.0;
            }
        }
        MassMatrix::Diagonal(d) => {
            for (i, v) in d.iter().enumerate().take(n) {
                out[(i, i)] = *v;
            }
        }
        MassMatrix::Sparse(t) => {
            for &(i, j, v) in t {
                if i < n && j < n {
                    out[(i, j)] += v;
                }
            }
        }
    }
    out
}

/// All first derivatives of a system at one point, before any elimination.
#[derive(Clone, Debug)]
pub struct Jacobians {
    pub t: f64,
    /// Operating point (unknowns) and inputs.
    pub y: Vec<f64>,
    pub u: Vec<f64>,
    /// `f(t, y, u)` and the outputs/variables `g(t, y, u)` at the point.
    pub f: Vec<f64>,
    pub g: Vec<f64>,
    pub mass: Mat<f64>,
    /// ∂f/∂y (n×n), ∂f/∂u (n×m), ∂g/∂y (p×n), ∂g/∂u (p×m).
    pub fy: Mat<f64>,
    pub fu: Mat<f64>,
    pub gy: Mat<f64>,
    pub gu: Mat<f64>,
    /// `true` where the entry of `fy` is a structural zero (within finite-difference noise).
    pub fy_zero: Vec<Vec<bool>>,
    /// Differential and algebraic unknown indices.
    pub diff: Vec<usize>,
    pub alg: Vec<usize>,
    pub unknown_names: Vec<String>,
    pub input_names: Vec<String>,
    pub g_names: Vec<String>,
}

/// Which functions make `g`: the top-level outputs or all recordable variables.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutputSet {
    Outputs,
    Variables,
}

fn eval_g<P: Plant + ?Sized>(p: &mut P, set: OutputSet, t: f64, y: &[f64], out: &mut [f64]) {
    match set {
        OutputSet::Outputs => p.eval_outputs(t, y, out),
        OutputSet::Variables => p.eval_variables(t, y, out),
    }
}

fn step_for(v: f64) -> f64 {
    1e-6 * v.abs().max(1.0)
}

fn check_finite(v: &[f64], what: &str, names: &[String]) -> Result<(), LinearizeError> {
    if let Some(k) = v.iter().position(|x| !x.is_finite()) {
        let n = names.get(k).map(String::as_str).unwrap_or("?");
        return Err(LinearizeError::NonFinite(format!(
            "{what} is not finite near the operating point (entry {n})"
        )));
    }
    Ok(())
}

/// Central-difference Jacobians of `f` and `g` at (`t`, `y`) with the plant's current
/// inputs. Steps are `1e-6·max(1, |y_j|)`; the plant's inputs are restored afterwards.
pub fn jacobians<P: Plant + ?Sized>(
    plant: &mut P,
    t: f64,
    y: &[f64],
    set: OutputSet,
) -> Result<Jacobians, LinearizeError> {
    let n = plant.size();
    if y.len() != n {
        return Err(LinearizeError::BadPoint(format!(
            "{} values for {n} unknowns",
            y.len()
        )));
    }
    if y.iter().any(|v| !v.is_finite()) || !t.is_finite() {
        return Err(LinearizeError::BadPoint("non-finite value".into()));
    }
    let unknown_names = plant.unknown_names();
    let input_names = plant.input_names();
    let g_names = match set {
        OutputSet::Outputs => plant.output_names(),
        OutputSet::Variables => plant.variable_names(),
    };
    let u0 = plant.input_values();
    let m = u0.len();
    let p = g_names.len();
    let mass = dense_mass(&plant.mass(), n);

    let mut f0 = vec![0.0; n];
    plant.rhs(t, y, &mut f0);
    check_finite(&f0, "f", &unknown_names)?;
    let mut g0 = vec![0.0; p];
    eval_g(plant, set, t, y, &mut g0);
    check_finite(&g0, "an output", &g_names)?;

    let mut fy = Mat::<f64>::zeros(n, n);
    let mut gy = Mat::<f64>::zeros(p, n);
    let mut fy_zero = vec![vec![true; n]; n];
    let mut yp = y.to_vec();
    let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
    let (mut gp, mut gm) = (vec![0.0; p], vec![0.0; p]);
    for j in 0..n {
        let h = step_for(y[j]);
        yp[j] = y[j] + h;
        plant.rhs(t, &yp, &mut fp);
        eval_g(plant, set, t, &yp, &mut gp);
        yp[j] = y[j] - h;
        plant.rhs(t, &yp, &mut fm);
        eval_g(plant, set, t, &yp, &mut gm);
        yp[j] = y[j];
        check_finite(&fp, "f", &unknown_names)?;
        check_finite(&fm, "f", &unknown_names)?;
        for i in 0..n {
            let d = (fp[i] - fm[i]) / (2.0 * h);
            fy[(i, j)] = d;
            // Finite-difference noise level of this entry: a few hundred ulps of f.
            let noise = 256.0 * f64::EPSILON * (fp[i].abs() + fm[i].abs()) / (2.0 * h);
            fy_zero[i][j] = d.abs() <= noise;
        }
        for i in 0..p {
            gy[(i, j)] = (gp[i] - gm[i]) / (2.0 * h);
        }
    }
    let mut fu = Mat::<f64>::zeros(n, m);
    let mut gu = Mat::<f64>::zeros(p, m);
    for j in 0..m {
        let h = step_for(u0[j]);
        plant.set_input(j, u0[j] + h);
        plant.rhs(t, y, &mut fp);
        eval_g(plant, set, t, y, &mut gp);
        plant.set_input(j, u0[j] - h);
        plant.rhs(t, y, &mut fm);
        eval_g(plant, set, t, y, &mut gm);
        plant.set_input(j, u0[j]);
        for i in 0..n {
            fu[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
        }
        for i in 0..p {
            gu[(i, j)] = (gp[i] - gm[i]) / (2.0 * h);
        }
    }
    if fu
        .col_iter()
        .flat_map(|c| c.iter().copied().collect::<Vec<_>>())
        .any(|v| !v.is_finite())
    {
        return Err(LinearizeError::NonFinite("∂f/∂u is not finite".into()));
    }

    // Algebraic unknowns: zero row and zero column of M.
    let mut diff = Vec::new();
    let mut alg = Vec::new();
    let mut zero_rows = 0;
    for i in 0..n {
        let row_zero = (0..n).all(|j| mass[(i, j)] == 0.0);
        let col_zero = (0..n).all(|j| mass[(j, i)] == 0.0);
        if row_zero {
            zero_rows += 1;
        }
        if row_zero && col_zero {
            alg.push(i);
        } else {
            diff.push(i);
        }
    }
    if zero_rows != alg.len() {
        return Err(LinearizeError::MassMatrix(
            "rows of M that are zero do not coincide with zero columns; only semi-explicit \
             DAEs (algebraic unknowns appear in no derivative) can be linearised"
                .into(),
        ));
    }
    Ok(Jacobians {
        t,
        y: y.to_vec(),
        u: u0,
        f: f0,
        g: g0,
        mass,
        fy,
        fu,
        gy,
        gu,
        fy_zero,
        diff,
        alg,
        unknown_names,
        input_names,
        g_names,
    })
}

/// Sub-matrix `m[rows, cols]`.
pub fn sub(m: &Mat<f64>, rows: &[usize], cols: &[usize]) -> Mat<f64> {
    Mat::from_fn(rows.len(), cols.len(), |i, j| m[(rows[i], cols[j])])
}

/// `x = a⁻¹·b` by partial-pivoting LU, or `None` when `a` is (numerically) singular.
pub fn solve(a: &Mat<f64>, b: &Mat<f64>) -> Option<Mat<f64>> {
    let n = a.nrows();
    if n == 0 {
        return Some(Mat::zeros(0, b.ncols()));
    }
    let lu = a.partial_piv_lu();
    let x = lu.solve(b);
    // Reject a singular matrix: check the residual and the finiteness of the solution.
    if x.col_iter().any(|c| c.iter().any(|v| !v.is_finite())) {
        return None;
    }
    let r = a * &x - b;
    let scale = a.norm_max() * x.norm_max() + b.norm_max();
    if r.norm_max() > 1e-8 * scale.max(f64::MIN_POSITIVE) {
        return None;
    }
    // Small pivots: the reciprocal condition estimate from the LU factor diagonal.
    let u = lu.U();
    let umax = (0..n).map(|i| u[(i, i)].abs()).fold(0.0, f64::max);
    let umin = (0..n)
        .map(|i| u[(i, i)].abs())
        .fold(f64::INFINITY, f64::min);
    if umin <= 1e-13 * umax {
        return None;
    }
    Some(x)
}

/// A linear state-space model `ẋ = A·x + B·u`, `y = C·x + D·u` (deviations from the
/// operating point), with names.
#[derive(Clone, Debug)]
pub struct LinearModel {
    pub a: Mat<f64>,
    pub b: Mat<f64>,
    pub c: Mat<f64>,
    pub d: Mat<f64>,
    pub state_names: Vec<String>,
    pub input_names: Vec<String>,
    pub output_names: Vec<String>,
    /// Unknown index (in the DAE) of each state of `A`.
    pub state_index: Vec<usize>,
    /// Names of the algebraic unknowns that were eliminated.
    pub eliminated: Vec<String>,
    /// `true` where `A[i][j]` is a structural zero (from [`Jacobians::fy_zero`]).
    pub a_zero: Vec<Vec<bool>>,
}

impl Jacobians {
    /// Eliminates the algebraic unknowns: the state-space model.
    pub fn state_space(&self) -> Result<LinearModel, LinearizeError> {
        let d = &self.diff;
        let z = &self.alg;
        let fzz = sub(&self.fy, z, z);
        let fzx = sub(&self.fy, z, d);
        let all_u: Vec<usize> = (0..self.u.len()).collect();
        let fzu = sub(&self.fu, z, &all_u);
        let (kx, ku) = if z.is_empty() {
            (Mat::zeros(0, d.len()), Mat::zeros(0, all_u.len()))
        } else {
            let kx = solve(&fzz, &fzx).ok_or_else(|| {
                LinearizeError::SingularAlgebraic(format!(
                    "∂f/∂z of the algebraic unknowns ({}) is singular: the DAE is not \
                     index 1 at this operating point",
                    z.iter()
                        .map(|&i| self.unknown_names[i].as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ))
            })?;
            let ku = solve(&fzz, &fzu).unwrap_or_else(|| Mat::zeros(z.len(), all_u.len()));
            (kx, ku)
        };
        let fxx = sub(&self.fy, d, d);
        let fxz = sub(&self.fy, d, z);
        let fxu = sub(&self.fu, d, &all_u);
        let mxx = sub(&self.mass, d, d);
        let a_rhs = &fxx - &fxz * &kx;
        let b_rhs = &fxu - &fxz * &ku;
        let is_identity = (0..d.len())
            .all(|i| (0..d.len()).all(|j| mxx[(i, j)] == if i == j { 1.0 } else { 0.0 }));
        let (a, b) = if is_identity {
            (a_rhs, b_rhs)
        } else {
            let a = solve(&mxx, &a_rhs).ok_or_else(|| {
                LinearizeError::MassMatrix("the differential block of M is singular".into())
            })?;
            let b = solve(&mxx, &b_rhs).ok_or_else(|| {
                LinearizeError::MassMatrix("the differential block of M is singular".into())
            })?;
            (a, b)
        };
        let all_g: Vec<usize> = (0..self.g_names.len()).collect();
        let gx = sub(&self.gy, &all_g, d);
        let gz = sub(&self.gy, &all_g, z);
        let c = &gx - &gz * &kx;
        let dm = &self.gu - &gz * &ku;
        // Structural zeros of A: with no algebraic unknowns and diagonal M, those of ∂f/∂x;
        // otherwise an entry is structurally zero when no path through z touches it.
        let a_zero = (0..d.len())
            .map(|i| {
                (0..d.len())
                    .map(|j| {
                        let direct = self.fy_zero[d[i]][d[j]];
                        let via_z = z.iter().any(|&k| !self.fy_zero[d[i]][k])
                            && z.iter().any(|&k| !self.fy_zero[k][d[j]]);
                        let m_coupled = (0..d.len()).any(|k| k != i && mxx[(i, k)] != 0.0);
                        direct && !via_z && !m_coupled
                    })
                    .collect()
            })
            .collect();
        Ok(LinearModel {
            a,
            b,
            c,
            d: dm,
            state_names: d.iter().map(|&i| self.unknown_names[i].clone()).collect(),
            input_names: self.input_names.clone(),
            output_names: self.g_names.clone(),
            state_index: d.clone(),
            eliminated: z.iter().map(|&i| self.unknown_names[i].clone()).collect(),
            a_zero,
        })
    }
}

/// Linearises the plant at (`t`, `y`) with its current inputs; `C` and `D` are those of
/// the top-level outputs.
pub fn linearize<P: Plant + ?Sized>(
    plant: &mut P,
    t: f64,
    y: &[f64],
) -> Result<LinearModel, LinearizeError> {
    jacobians(plant, t, y, OutputSet::Outputs)?.state_space()
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Writes a named matrix as CSV: the header row holds `corner` and the column names,
/// each further row its name and values.
pub fn write_matrix_csv(
    path: &Path,
    corner: &str,
    rows: &[String],
    cols: &[String],
    m: &Mat<f64>,
) -> std::io::Result<()> {
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    write!(w, "{}", csv_field(corner))?;
    for c in cols {
        write!(w, ",{}", csv_field(c))?;
    }
    writeln!(w)?;
    for (i, r) in rows.iter().enumerate() {
        write!(w, "{}", csv_field(r))?;
        for j in 0..cols.len() {
            write!(w, ",{:.17e}", m[(i, j)])?;
        }
        writeln!(w)?;
    }
    w.flush()
}

impl LinearModel {
    /// Writes `A.csv`, `B.csv`, `C.csv`, `D.csv` into `dir` (created if missing). Rows of
    /// A and B are named `der(state)`, rows of C and D by output; columns by state/input.
    pub fn write_csv(&self, dir: &Path) -> std::io::Result<()> {
        std::fs::create_dir_all(dir)?;
        let ders: Vec<String> = self
            .state_names
            .iter()
            .map(|s| format!("der({s})"))
            .collect();
        write_matrix_csv(&dir.join("A.csv"), "A", &ders, &self.state_names, &self.a)?;
        write_matrix_csv(&dir.join("B.csv"), "B", &ders, &self.input_names, &self.b)?;
        write_matrix_csv(
            &dir.join("C.csv"),
            "C",
            &self.output_names,
            &self.state_names,
            &self.c,
        )?;
        write_matrix_csv(
            &dir.join("D.csv"),
            "D",
            &self.output_names,
            &self.input_names,
            &self.d,
        )
    }
}
