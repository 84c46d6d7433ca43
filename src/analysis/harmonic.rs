//! Steady-state synchronous response to forcing that is periodic in the spin angle
//! (rotating unbalance, sensor runout).
//!
//! Method. The spin angle `φ` is a clock state: `φ̇ = Ω` depends on no unknown. At the
//! operating point `ȳ` the right-hand side and the variables are evaluated at `N`
//! equally spaced values of `φ` over one revolution (every other unknown held), and their
//! first Fourier coefficients give the forcing phasors `f̂ = (2/N)·Σ f(φ_k)·e^{−iφ_k}` and
//! `ĝ`. With `y(t) = ȳ + Re(ŷ·e^{iφ(t)})`, `φ = Ωt`, the linearised equations on every
//! unknown but `φ` give `(iΩ·M − ∂f/∂y)·ŷ = f̂`, solved directly — the bordered form of the
//! algebraic elimination of [`super::linearize`], identical to solving
//! `(iΩ·I − A)·x̂ = b̂` with the Schur complements but without forming them. The variables
//! follow as `Ŷ = ∂g/∂y·ŷ + ĝ`. Phases are relative to `φ = 0`. The result is exact for a
//! system that is linear in the other unknowns and whose forcing contains only the first
//! harmonic of `φ` (unbalance `∝ cos φ, sin φ`); with `N = 16` harmonics up to the 7th
//! do not alias onto the first.

use faer::prelude::*;
use faer::{c64, Mat};

use super::linearize::{jacobians, solve, sub, Jacobians, OutputSet};
use super::Plant;

/// Number of samples of the spin angle per revolution.
pub const ANGLE_SAMPLES: usize = 16;

/// Clock states at a linearisation: differential unknowns whose derivative depends on no
/// unknown and is non-zero there, with their rates (`f_j / M_jj`).
pub fn clocks(jac: &Jacobians) -> Vec<(usize, f64)> {
    let n = jac.y.len();
    jac.diff
        .iter()
        .filter(|&&j| (0..n).all(|k| jac.fy_zero[j][k]))
        .filter_map(|&j| {
            let m = jac.mass[(j, j)];
            let rate = jac.f[j] / m;
            (m != 0.0 && rate != 0.0 && rate.is_finite()).then_some((j, rate))
        })
        .collect()
}

/// Chooses the spin-angle state: the named unknown, else the only clock.
pub fn pick_angle(jac: &Jacobians, name: Option<&str>) -> Result<(usize, f64), String> {
    let cl = clocks(jac);
    if let Some(name) = name {
        let j = jac
            .unknown_names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| format!("--angle {name}: no such state"))?;
        return cl.iter().find(|c| c.0 == j).copied().ok_or_else(|| {
            format!(
                "--angle {name}: not a clock state (its derivative must be a non-zero \
                 constant independent of the other unknowns)"
            )
        });
    }
    match cl.len() {
        1 => Ok(cl[0]),
        0 => Err(
            "no spin-angle state found: the synchronous response needs a state φ \
                  with φ̇ = Ω ≠ 0 (e.g. the rotor's angle at non-zero speed)"
                .into(),
        ),
        _ => Err(format!(
            "several clock states ({}); choose the spin angle with --angle",
            cl.iter()
                .map(|c| jac.unknown_names[c.0].as_str())
                .collect::<Vec<_>>()
                .join(", ")
        )),
    }
}

/// Steady state of the unknowns that can have one: Newton on the φ-averaged right-hand
/// side over the unknowns that are neither clocks, constants nor rigid-body positions
/// (see [`super::modal::reduce`]), plus the algebraic unknowns. Returns the point and
/// whether Newton converged (`false`: the point is returned unchanged, e.g. when the
/// Jacobian is singular).
pub fn equilibrium<P: Plant + ?Sized>(
    plant: &mut P,
    t: f64,
    y0: &[f64],
    angle: Option<usize>,
) -> Result<(Vec<f64>, bool), String> {
    let n = plant.size();
    let mut y = y0.to_vec();
    for _iter in 0..20 {
        let jac = jacobians(plant, t, &y, OutputSet::Outputs).map_err(|e| e.to_string())?;
        let set: Vec<usize> = (0..n)
            .filter(|&j| {
                if Some(j) == angle {
                    return false;
                }
                if jac.alg.contains(&j) {
                    return true;
                }
                let row_zero = (0..n).all(|k| jac.fy_zero[j][k]);
                let col_zero = (0..n).all(|k| jac.fy_zero[k][j]);
                !(row_zero || col_zero)
            })
            .collect();
        if set.is_empty() {
            return Ok((y, true));
        }
        let r = averaged_rhs(plant, t, &y, angle);
        let rk = Mat::from_fn(set.len(), 1, |i, _| r[set[i]]);
        let jkk = sub(&jac.fy, &set, &set);
        let Some(dx) = solve(&jkk, &rk) else {
            return Ok((y0.to_vec(), false));
        };
        let mut small = true;
        for (i, &j) in set.iter().enumerate() {
            let d = dx[(i, 0)];
            if d.abs() > 1e-3 * 1e-6 * y[j].abs().max(1.0) {
                small = false;
            }
            y[j] -= d;
        }
        if small {
            return Ok((y, true));
        }
    }
    Ok((y, false))
}

fn averaged_rhs<P: Plant + ?Sized>(
    plant: &mut P,
    t: f64,
    y: &[f64],
    angle: Option<usize>,
) -> Vec<f64> {
    let n = y.len();
    let mut f = vec![0.0; n];
    match angle {
        None => plant.rhs(t, y, &mut f),
        Some(a) => {
            let mut yk = y.to_vec();
            let mut fk = vec![0.0; n];
            for k in 0..ANGLE_SAMPLES {
                yk[a] = 2.0 * std::f64::consts::PI * k as f64 / ANGLE_SAMPLES as f64;
                plant.rhs(t, &yk, &mut fk);
                for i in 0..n {
                    f[i] += fk[i] / ANGLE_SAMPLES as f64;
                }
            }
        }
    }
    f
}

/// The synchronous response at one speed.
#[derive(Clone, Debug)]
pub struct HarmonicResult {
    /// Spin speed Ω (rad/s) = the rate of the angle state.
    pub omega: f64,
    pub angle_state: String,
    /// Variable names and complex amplitudes: `v(t) = v̄ + Re(v̂·e^{iφ(t)})`.
    pub names: Vec<String>,
    pub phasors: Vec<c64>,
    /// Mean values of the variables over one revolution (the operating point).
    pub mean: Vec<f64>,
    /// Phasors of the DAE unknowns (the angle's own entry is 0).
    pub unknown_phasors: Vec<c64>,
    pub unknown_names: Vec<String>,
}

impl HarmonicResult {
    pub fn phasor(&self, name: &str) -> Option<c64> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|k| self.phasors[k])
    }
}

/// Elliptic orbit of a (Y, Z) phasor pair.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Orbit {
    /// Radii of the forward (with spin, +Y→+Z) and backward circular components.
    pub forward: f64,
    pub backward: f64,
    /// Semi-major and semi-minor axes (= forward ± backward).
    pub major: f64,
    pub minor: f64,
}

/// Decomposes `Y + iZ = F·e^{iΩt} + B·e^{−iΩt}`.
pub fn orbit(y: c64, z: c64) -> Orbit {
    let i = c64::new(0.0, 1.0);
    let f = ((y + i * z) * 0.5).norm();
    let b = ((y - i * z) * 0.5).norm();
    Orbit {
        forward: f,
        backward: b,
        major: f + b,
        minor: (f - b).abs(),
    }
}

/// Synchronous response of all variables at the operating point (`t`, `y`) with the
/// plant's current inputs. `angle`: name of the spin-angle state, or `None` to detect it.
pub fn synchronous_response<P: Plant + ?Sized>(
    plant: &mut P,
    t: f64,
    y: &[f64],
    angle: Option<&str>,
) -> Result<HarmonicResult, String> {
    let jac = jacobians(plant, t, y, OutputSet::Variables).map_err(|e| e.to_string())?;
    let (ia, omega) = pick_angle(&jac, angle)?;
    let n = y.len();
    let p = jac.g_names.len();
    let nn = ANGLE_SAMPLES;
    let mut fh = vec![c64::new(0.0, 0.0); n];
    let mut gh = vec![c64::new(0.0, 0.0); p];
    let mut gmean = vec![0.0; p];
    let mut yk = y.to_vec();
    let mut fk = vec![0.0; n];
    let mut gk = vec![0.0; p];
    for k in 0..nn {
        let th = 2.0 * std::f64::consts::PI * k as f64 / nn as f64;
        yk[ia] = th;
        plant.rhs(t, &yk, &mut fk);
        plant.eval_variables(t, &yk, &mut gk);
        if fk.iter().chain(gk.iter()).any(|v| !v.is_finite()) {
            return Err(format!(
                "the equations are not finite at spin angle {th:.3} rad of the operating point"
            ));
        }
        let e = c64::new(th.cos(), -th.sin()) * (2.0 / nn as f64);
        for i in 0..n {
            fh[i] += e * fk[i];
        }
        for i in 0..p {
            gh[i] += e * gk[i];
            gmean[i] += gk[i] / nn as f64;
        }
    }
    let set: Vec<usize> = (0..n).filter(|&j| j != ia).collect();
    let m = set.len();
    let s = Mat::<c64>::from_fn(m, m, |i, j| {
        let (a, b) = (set[i], set[j]);
        c64::new(-jac.fy[(a, b)], omega * jac.mass[(a, b)])
    });
    let rhs = Mat::<c64>::from_fn(m, 1, |i, _| fh[set[i]]);
    let x = if m > 0 {
        let lu = s.partial_piv_lu();
        let x = lu.solve(&rhs);
        let r = &s * &x - &rhs;
        let scale = s.norm_max() * x.norm_max() + rhs.norm_max();
        if x.col_iter()
            .any(|c| c.iter().any(|v| !(v.re.is_finite() && v.im.is_finite())))
            || r.norm_max() > 1e-8 * scale.max(f64::MIN_POSITIVE)
        {
            return Err(format!(
                "iΩ·M − ∂f/∂y is singular at Ω = {omega} rad/s: the system is at a \
                 resonance without damping, or has a free (rigid) coordinate driven by \
                 the forcing"
            ));
        }
        x
    } else {
        Mat::zeros(0, 1)
    };
    let mut xu = vec![c64::new(0.0, 0.0); n];
    for (i, &j) in set.iter().enumerate() {
        xu[j] = x[(i, 0)];
    }
    let mut yh = gh.clone();
    for (i, out) in yh.iter_mut().enumerate() {
        for (k, &j) in set.iter().enumerate() {
            let gij = jac.gy[(i, j)];
            if gij != 0.0 {
                *out += x[(k, 0)] * gij;
            }
        }
    }
    // The angle itself (and anything equal to it) is not periodic: report no phasor.
    for (v, name) in yh.iter_mut().zip(&jac.g_names) {
        if *name == jac.unknown_names[ia] {
            *v = c64::new(f64::NAN, f64::NAN);
        }
    }
    Ok(HarmonicResult {
        omega,
        angle_state: jac.unknown_names[ia].clone(),
        names: jac.g_names.clone(),
        phasors: yh,
        mean: gmean,
        unknown_phasors: xu,
        unknown_names: jac.unknown_names.clone(),
    })
}

/// Mean and first-harmonic phasor of a sampled signal at angular frequency `omega` by
/// least squares on `v ≈ a + Re(X·e^{iωt})` over the samples with `t ≥ t_from` (for a
/// time simulation that has reached its periodic steady state). `None` with fewer than
/// four samples or a degenerate fit.
pub fn fundamental(time: &[f64], values: &[f64], omega: f64, t_from: f64) -> Option<(f64, c64)> {
    // Normal equations of the 3-parameter fit [1, cos ωt, −sin ωt]·[a, Re X, Im X].
    let mut m = [[0.0f64; 3]; 3];
    let mut r = [0.0f64; 3];
    let mut count = 0;
    for (&t, &v) in time.iter().zip(values) {
        if t < t_from || !v.is_finite() {
            continue;
        }
        let b = [1.0, (omega * t).cos(), -(omega * t).sin()];
        for i in 0..3 {
            for j in 0..3 {
                m[i][j] += b[i] * b[j];
            }
            r[i] += b[i] * v;
        }
        count += 1;
    }
    if count < 4 {
        return None;
    }
    let a = Mat::from_fn(3, 3, |i, j| m[i][j]);
    let b = Mat::from_fn(3, 1, |i, _| r[i]);
    let x = solve(&a, &b)?;
    Some((x[(0, 0)], c64::new(x[(1, 0)], x[(2, 0)])))
}
