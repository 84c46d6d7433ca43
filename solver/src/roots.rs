//! Event location: root functions `g(t, y)` are watched after every accepted step; a
//! sign change is located on the dense interpolant by the Illinois variant of regula
//! falsi (as in IDA's root finder), to `max(root_tol, 100·ε·(|t| + |h|))`. The step is
//! then re-taken from its start so that it ends exactly at the root (the solver never
//! stands past an event, and `y()` at the root is an integrated, not interpolated,
//! state).
//!
//! Each function has a reference sign (the side it was last seen on). A function fires
//! when it leaves that side; after firing the reference flips, so continuing does not
//! report the same crossing again. A function that is exactly zero at a (re)start, or
//! that fired at the very point of a `reinit`, takes its reference from a short
//! extrapolation along `y′`, so a restart on the event surface (a bouncing ball at
//! height 0 moving upwards) does not fire at once.

use crate::bdf::{err, Bdf, RootEvent, StepOutcome};
use crate::error::{SolverError, SolverErrorKind};
use crate::system::DaeSystem;
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct RootBook {
    pub nr: usize,
    pub refsign: Vec<i8>,
    /// g at the current time.
    pub g_now: Vec<f64>,
    pub last_root: Option<(f64, Vec<usize>)>,
    #[serde(skip)]
    pub scratch: Scratch,
}

#[derive(Clone, Debug, PartialEq, Default)]
pub(crate) struct Scratch {
    glo: Vec<f64>,
    ghi: Vec<f64>,
    gmid: Vec<f64>,
    cand: Vec<usize>,
}

impl RootBook {
    pub fn new(nr: usize) -> Self {
        RootBook {
            nr,
            refsign: vec![0; nr],
            g_now: vec![0.0; nr],
            last_root: None,
            scratch: Scratch {
                glo: vec![0.0; nr],
                ghi: vec![0.0; nr],
                gmid: vec![0.0; nr],
                cand: Vec::with_capacity(nr),
            },
        }
    }

    pub fn active(&self) -> bool {
        self.nr > 0
    }
}

#[inline]
fn sign(x: f64) -> i8 {
    if x > 0.0 {
        1
    } else if x < 0.0 {
        -1
    } else {
        0
    }
}

#[inline]
fn crossed(refsign: i8, g: f64) -> bool {
    refsign != 0 && sign(g) != refsign
}

fn eval_g<S: DaeSystem>(
    s: &mut Bdf<S>,
    t: f64,
    from_interp: bool,
    which: u8,
) -> Result<(), SolverError> {
    s.stats.root_evaluations += 1;
    let y: &[f64] = if from_interp { &s.w.yint } else { &s.core.yy };
    let sc = &mut s.roots.scratch;
    let out = match which {
        0 => &mut s.roots.g_now,
        1 => &mut sc.ghi,
        _ => &mut sc.gmid,
    };
    s.system.roots(t, y, out);
    if let Some(i) = out.iter().position(|v| !v.is_finite()) {
        return Err(err(
            SolverErrorKind::NonFinite,
            t,
            format!("root function {i} is not finite at t = {t:e}"),
        ));
    }
    Ok(())
}

/// Reference signs at a (re)start point.
pub(crate) fn init_roots<S: DaeSystem>(
    s: &mut Bdf<S>,
    t: f64,
    fired_here: Option<&[usize]>,
) -> Result<(), SolverError> {
    s.roots.last_root = None;
    if !s.roots.active() {
        return Ok(());
    }
    eval_g(s, t, false, 0)?;
    let nr = s.roots.nr;
    let mut need = false;
    for i in 0..nr {
        let sg = sign(s.roots.g_now[i]);
        let was_fired = fired_here.is_some_and(|f| f.contains(&i));
        s.roots.refsign[i] = if was_fired { 0 } else { sg };
        need |= s.roots.refsign[i] == 0;
    }
    if need {
        let dt = s.options.root_tol.max(1e-8 * t.abs().max(1.0));
        for i in 0..s.n {
            s.w.yint[i] = s.core.yy[i] + dt * s.core.yp[i];
        }
        eval_g(s, t + dt, true, 2)?;
        for i in 0..nr {
            if s.roots.refsign[i] == 0 {
                // the direction g moves in, not the sign of g(t + dt): after an event the
                // state may sit on the old side of the surface by more than dt·|g′| (a
                // limiter input left 2e-7 short of its bound by the Newton tolerance of
                // the algebraic loop), and the crossing was then reported a second time
                let dg = s.roots.scratch.gmid[i] - s.roots.g_now[i];
                s.roots.refsign[i] = match sign(dg) {
                    0 => sign(s.roots.scratch.gmid[i]),
                    d => d,
                };
            }
        }
    }
    Ok(())
}

/// After an accepted step from `t_prev`: locate the first root in the step, if any, and
/// move the solver to it.
pub(crate) fn check_step<S: DaeSystem>(
    s: &mut Bdf<S>,
    t_prev: f64,
) -> Result<Option<RootEvent>, SolverError> {
    let nr = s.roots.nr;
    let tn = s.core.tn;
    eval_g(s, tn, false, 1)?;
    let mut cand = std::mem::take(&mut s.roots.scratch.cand);
    cand.clear();
    for i in 0..nr {
        let r = s.roots.refsign[i];
        let g_end = s.roots.scratch.ghi[i];
        // a function that starts the step exactly on its surface (right after an event,
        // with its reference from the direction it moves in) and ends it strictly on the
        // other side has crossed: one step can leave a surface and cross it back
        let from_surface = s.roots.g_now[i] == 0.0 && sign(g_end) == -r;
        if (from_surface || !crossed(r, s.roots.g_now[i])) && crossed(r, g_end) {
            cand.push(i);
        }
    }
    if cand.is_empty() {
        s.roots.scratch.cand = cand;
        let sc = &mut s.roots.scratch;
        std::mem::swap(&mut s.roots.g_now, &mut sc.ghi);
        for i in 0..nr {
            if s.roots.refsign[i] == 0 {
                s.roots.refsign[i] = sign(s.roots.g_now[i]);
            }
        }
        return Ok(None);
    }
    // bracket [tlo, thi]: no candidate crossed at tlo, some at thi
    let mut tlo = t_prev;
    let mut thi = tn;
    s.roots.scratch.glo.copy_from_slice(&s.roots.g_now);
    let ttol = s
        .options
        .root_tol
        .max(100.0 * f64::EPSILON * (tn.abs() + s.core.hused.abs()));
    let mut alpha = 1.0f64;
    let mut side = 0u8;
    for _ in 0..400 {
        if thi - tlo <= ttol {
            break;
        }
        let mut tmid = f64::INFINITY;
        {
            let sc = &s.roots.scratch;
            for &i in &cand {
                if crossed(s.roots.refsign[i], sc.ghi[i]) {
                    let denom = sc.ghi[i] - alpha * sc.glo[i];
                    let tm = if denom != 0.0 {
                        thi - (thi - tlo) * sc.ghi[i] / denom
                    } else {
                        0.5 * (tlo + thi)
                    };
                    if tm < tmid {
                        tmid = tm;
                    }
                }
            }
        }
        if !tmid.is_finite() {
            tmid = 0.5 * (tlo + thi);
        }
        let half = 0.5 * ttol;
        if tmid - tlo < half {
            tmid = tlo + half;
        }
        if thi - tmid < half {
            tmid = thi - half;
        }
        s.core.interpolate(tmid, &mut s.w.yint, None);
        eval_g(s, tmid, true, 2)?;
        let any = cand
            .iter()
            .any(|&i| crossed(s.roots.refsign[i], s.roots.scratch.gmid[i]));
        let sideprev = side;
        let sc = &mut s.roots.scratch;
        if any {
            thi = tmid;
            std::mem::swap(&mut sc.ghi, &mut sc.gmid);
            side = 1;
        } else {
            tlo = tmid;
            std::mem::swap(&mut sc.glo, &mut sc.gmid);
            side = 2;
        }
        if side == sideprev {
            alpha = if side == 2 { alpha * 2.0 } else { alpha * 0.5 };
        } else {
            alpha = 1.0;
        }
    }
    let mut fired: Vec<usize> = cand
        .iter()
        .copied()
        .filter(|&i| crossed(s.roots.refsign[i], s.roots.scratch.ghi[i]))
        .collect();
    // g before the step, to catch functions that cross only in the re-taken step
    let glo_step = s.roots.g_now.clone();
    if thi < tn {
        if s.n == 0 {
            s.core.tn = thi;
        } else {
            // the step the error control proposed after the full step, not the one after
            // the shortened re-take: what a cheap restart at the root continues with
            let h_free = s.core.h_free;
            s.core.clone_from(&s.backup);
            let mut k = 0;
            while s.core.tn < thi {
                s.one_step(thi)?;
                k += 1;
                if k > s.options.max_steps {
                    return Err(err(
                        SolverErrorKind::MaxStepsReached,
                        s.core.tn,
                        "too many steps re-taking the step to a root",
                    ));
                }
            }
            s.core.h_free = h_free;
        }
        eval_g(s, thi, false, 0)?;
        for i in 0..nr {
            let r = s.roots.refsign[i];
            if !fired.contains(&i) && !crossed(r, glo_step[i]) && crossed(r, s.roots.g_now[i]) {
                fired.push(i);
            }
        }
        fired.sort_unstable();
    } else {
        let sc = &mut s.roots.scratch;
        std::mem::swap(&mut s.roots.g_now, &mut sc.ghi);
    }
    let mut directions = Vec::with_capacity(fired.len());
    for &i in &fired {
        let d = -s.roots.refsign[i];
        directions.push(d);
        s.roots.refsign[i] = d;
    }
    for i in 0..nr {
        if s.roots.refsign[i] == 0 {
            s.roots.refsign[i] = sign(s.roots.g_now[i]);
        }
    }
    s.roots.scratch.cand = cand;
    s.roots.last_root = Some((thi, fired.clone()));
    Ok(Some(RootEvent {
        t: thi,
        fired,
        directions,
    }))
}

/// `n == 0`: time simply moves to `t_stop` (roots of `g(t)` are still located).
pub(crate) fn step_empty<S: DaeSystem>(
    s: &mut Bdf<S>,
    t_stop: f64,
) -> Result<StepOutcome, SolverError> {
    let t_prev = s.core.tn;
    s.core.tn = t_stop;
    s.core.hused = t_stop - t_prev;
    s.core.psi[0] = s.core.hused;
    s.core.nst += 1;
    s.stats.steps += 1;
    if s.roots.active() {
        if let Some(ev) = check_step(s, t_prev)? {
            return Ok(StepOutcome::Root(ev));
        }
    }
    Ok(StepOutcome::Reached)
}
