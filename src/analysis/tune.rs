//! Tuning parameters (e.g. controller gains) to place forward-whirl critical speeds and
//! their damping ratios.
//!
//! * A single critical speed is found without a sweep: for the forward-whirl mode whose
//!   damped frequency is nearest the 1× line at the current speed, the secant method on
//!   `g(v) = ω_d(v) − Ω(v)` (v the swept parameter), starting from a guess, following the
//!   same mode by nearest frequency. The damping ratio of that mode at the crossing is
//!   returned with it.
//! * The placement: Newton's method on the log-parameters with a finite-difference
//!   Jacobian, for as many targets (critical speed, or damping ratio at a critical speed)
//!   as parameters, with the step halved until the residual norm decreases.

use super::campbell::CampbellPoint;
use super::modal::Whirl;

/// A forward critical speed and the mode's damping ratio there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crossing {
    /// Swept-parameter value and spin speed (rad/s) at the crossing.
    pub speed: f64,
    pub omega: f64,
    pub zeta: f64,
    /// Damped frequency (rad/s) — equal to `omega` at convergence.
    pub omega_d: f64,
}

/// The forward mode nearest to `target` (rad/s) at one point.
fn forward_near(p: &CampbellPoint, target: f64) -> Option<(f64, f64)> {
    p.modal
        .modes
        .iter()
        .filter(|m| m.lambda.im > 0.0 && m.whirl == Whirl::Forward)
        .min_by(|a, b| {
            (a.omega_d - target)
                .abs()
                .partial_cmp(&(b.omega_d - target).abs())
                .unwrap_or(std::cmp::Ordering::Equal)
        })
        .map(|m| (m.omega_d, m.zeta))
}

/// Finds the forward critical speed nearest `guess` (a swept-parameter value, non-zero).
/// `eval(v)` gives the modal analysis at speed `v`.
pub fn forward_crossing(
    eval: &dyn Fn(f64) -> Result<CampbellPoint, String>,
    guess: f64,
) -> Result<Crossing, String> {
    if guess == 0.0 || !guess.is_finite() {
        return Err("the critical-speed guess must be a non-zero speed".into());
    }
    let p0 = eval(guess)?;
    if p0.omega == 0.0 {
        return Err("the spin speed is zero at the guess".into());
    }
    let (mut wd, _) =
        forward_near(&p0, p0.omega.abs()).ok_or("no forward-whirl mode at the guess speed")?;
    // v ∝ Ω for a speed parameter; the fixed-point step v·ω_d/Ω starts the secant.
    let ratio = guess / p0.omega;
    let mut v0 = guess;
    let mut g0 = wd - p0.omega.abs();
    let mut v1 = wd * ratio;
    let mut omega1 = p0.omega;
    for _ in 0..60 {
        let p1 = eval(v1)?;
        omega1 = p1.omega;
        let (wd1, z1) =
            forward_near(&p1, wd).ok_or_else(|| format!("forward mode lost at speed {v1}"))?;
        wd = wd1;
        let g1 = wd1 - p1.omega.abs();
        if g1.abs() <= 1e-9 * p1.omega.abs() || (v1 - v0).abs() <= 1e-10 * v1.abs() {
            return Ok(Crossing {
                speed: v1,
                omega: p1.omega,
                zeta: z1,
                omega_d: wd,
            });
        }
        let v2 = if g1 != g0 {
            v1 - g1 * (v1 - v0) / (g1 - g0)
        } else {
            wd1 * ratio
        };
        // Keep the iterate within a factor 2 of the current speed.
        let v2 = v2.clamp(
            v1.min(v1 * 0.5).min(v1 * 2.0),
            v1.max(v1 * 0.5).max(v1 * 2.0),
        );
        v0 = v1;
        g0 = g1;
        v1 = v2;
    }
    Err(format!(
        "the forward critical speed did not converge (last speed {v1}, Ω = {omega1} rad/s, \
         ω_d = {wd} rad/s)"
    ))
}

/// Modal analysis with given parameters at a speed: `eval(params, v)`.
pub type ParamEval<'a> = dyn Fn(&[f64], f64) -> Result<CampbellPoint, String> + 'a;

/// A tuning target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Target {
    /// The forward critical speed found from `guess` lies at `speed` (swept-parameter
    /// units).
    Critical { guess: f64, speed: f64 },
    /// The damping ratio of that mode at its critical speed.
    Damping { guess: f64, zeta: f64 },
}

/// Result of [`place`].
#[derive(Clone, Debug)]
pub struct Placement {
    pub params: Vec<f64>,
    pub crossings: Vec<Crossing>,
    pub residual: f64,
    pub iterations: usize,
}

fn residuals(
    eval: &ParamEval,
    params: &[f64],
    targets: &[Target],
) -> Result<(Vec<f64>, Vec<Crossing>), String> {
    let mut r = Vec::with_capacity(targets.len());
    let mut cs = Vec::new();
    // Crossings are shared between a Critical and a Damping target with the same guess.
    let mut cache: Vec<(f64, Crossing)> = Vec::new();
    for t in targets {
        let guess = match t {
            Target::Critical { guess, .. } | Target::Damping { guess, .. } => *guess,
        };
        let c = match cache.iter().find(|(g, _)| *g == guess) {
            Some((_, c)) => *c,
            None => {
                let c = forward_crossing(&|v| eval(params, v), guess)?;
                cache.push((guess, c));
                cs.push(c);
                c
            }
        };
        r.push(match t {
            Target::Critical { speed, .. } => c.speed / speed - 1.0,
            Target::Damping { zeta, .. } => c.zeta - zeta,
        });
    }
    Ok((r, cs))
}

/// Solves for parameters (all positive, as many as targets) meeting the targets, from
/// `initial`. `eval(params, v)` gives the modal analysis with those parameters at speed v.
pub fn place(
    eval: &ParamEval,
    initial: &[f64],
    targets: &[Target],
    tol: f64,
) -> Result<Placement, String> {
    let n = initial.len();
    if n != targets.len() || n == 0 {
        return Err("as many targets as parameters are needed".into());
    }
    if initial.iter().any(|p| *p <= 0.0 || !p.is_finite()) {
        return Err("the parameters must start positive".into());
    }
    let mut x: Vec<f64> = initial.iter().map(|p| p.ln()).collect();
    let exp = |x: &[f64]| x.iter().map(|v| v.exp()).collect::<Vec<f64>>();
    let (mut r, mut cs) = residuals(eval, &exp(&x), targets)?;
    let norm = |r: &[f64]| r.iter().map(|v| v * v).sum::<f64>().sqrt();
    for it in 0..40 {
        if r.iter().all(|v| v.abs() <= tol) {
            return Ok(Placement {
                params: exp(&x),
                crossings: cs,
                residual: norm(&r),
                iterations: it,
            });
        }
        // Finite-difference Jacobian in log-parameters.
        let h = 1e-4;
        let mut jac = faer::Mat::<f64>::zeros(n, n);
        for j in 0..n {
            let mut xp = x.clone();
            xp[j] += h;
            let (rp, _) = residuals(eval, &exp(&xp), targets)?;
            for i in 0..n {
                jac[(i, j)] = (rp[i] - r[i]) / h;
            }
        }
        let rhs = faer::Mat::from_fn(n, 1, |i, _| r[i]);
        let dx = super::linearize::solve(&jac, &rhs).ok_or(
            "the targets do not depend independently on the parameters (singular Jacobian)",
        )?;
        let mut step = 1.0;
        let r0 = norm(&r);
        loop {
            let xn: Vec<f64> = (0..n)
                .map(|i| x[i] - step * dx[(i, 0)].clamp(-1.0, 1.0))
                .collect();
            match residuals(eval, &exp(&xn), targets) {
                Ok((rn, csn)) if norm(&rn) < r0 => {
                    x = xn;
                    r = rn;
                    cs = csn;
                    break;
                }
                _ if step > 1e-3 => step *= 0.5,
                _ => return Err(format!("no progress at residual {r0:.3e}")),
            }
        }
    }
    Err(format!("not converged: residual {:.3e}", norm(&r)))
}
