//! The BDF history in IDA's fixed-leading-coefficient form (modified divided differences
//! `φⱼ`), the coefficient update for the next step, prediction, the local error test
//! with order selection, and the step-size/order choice after an accepted step.
//!
//! Notation follows Brenan, Campbell & Petzold and the IDA documentation: `ψᵢ` are the
//! sums of the last `i+1` step sizes, `αᵢ = h/ψᵢ`, `βᵢ` rescale `φ` to the new step,
//! `σᵢ` are the error-estimate coefficients, `γᵢ` give the predicted derivative, and
//! `cj = −αₛ/h` with `αₛ = −Σ 1/j` is the leading coefficient of the corrector.

use serde::{Deserialize, Serialize};

/// Arrays hold orders 0..=5.
pub(crate) const MXORDP1: usize = 6;

/// Everything that evolves from step to step (part of a snapshot).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct Core {
    pub n: usize,
    pub maxord: usize,
    pub tn: f64,
    /// Step to try next.
    pub hh: f64,
    /// Step last accepted.
    pub hused: f64,
    /// Order to try next / order last used.
    pub kk: usize,
    pub kused: usize,
    /// Number of steps taken at the current step size and order (capped at kused+1).
    pub ns: usize,
    /// 0 during the start-up phase (order and step doubled every step), 1 after.
    pub phase: u8,
    /// Accepted steps since the last (re)initialisation.
    pub nst: usize,
    /// The initial step is still to be chosen (done at the first `step`).
    pub need_h0: bool,
    /// The step the error control asked for last, before any cut to land on a stop time
    /// or a root: where [`crate::Bdf::restart_after_switch`] takes its step size from.
    #[serde(default)]
    pub h_free: f64,
    /// φ₀ … φ_maxord, each of length n, contiguous.
    pub phi: Vec<f64>,
    pub psi: [f64; MXORDP1],
    pub alpha: [f64; MXORDP1],
    pub beta: [f64; MXORDP1],
    pub sigma: [f64; MXORDP1],
    pub gamma: [f64; MXORDP1],
    pub cj: f64,
    pub cjlast: f64,
    pub ck: f64,
    /// Newton convergence-rate estimate carried between steps.
    pub ss: f64,
    pub yy: Vec<f64>,
    pub yp: Vec<f64>,
    // results of the last error test (used when completing the step)
    pub knew: usize,
    pub err_k: f64,
    pub err_km1: f64,
    pub err_km2: f64,
    pub terr_k: f64,
    pub terr_km1: f64,
    pub terr_km2: f64,
}

#[inline]
pub(crate) fn wrms(v: &[f64], w: &[f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let mut s = 0.0;
    for (a, b) in v.iter().zip(w) {
        let x = a * b;
        s += x * x;
    }
    (s / v.len() as f64).sqrt()
}

impl Core {
    pub fn new(n: usize, maxord: usize, t0: f64) -> Self {
        Core {
            n,
            maxord,
            tn: t0,
            hh: 0.0,
            hused: 0.0,
            kk: 1,
            kused: 0,
            ns: 0,
            phase: 0,
            nst: 0,
            need_h0: true,
            h_free: 0.0,
            phi: vec![0.0; (maxord + 1).max(2) * n],
            psi: [0.0; MXORDP1],
            alpha: [0.0; MXORDP1],
            beta: [0.0; MXORDP1],
            sigma: [0.0; MXORDP1],
            gamma: [0.0; MXORDP1],
            cj: 0.0,
            cjlast: 0.0,
            ck: 0.0,
            ss: 20.0,
            yy: vec![0.0; n],
            yp: vec![0.0; n],
            knew: 1,
            err_k: 0.0,
            err_km1: 0.0,
            err_km2: 0.0,
            terr_k: 0.0,
            terr_km1: 0.0,
            terr_km2: 0.0,
        }
    }

    #[inline]
    pub fn phi(&self, j: usize) -> &[f64] {
        &self.phi[j * self.n..(j + 1) * self.n]
    }

    #[inline]
    /// Resets the history at (tn, yy, yp): order 1, start-up phase, step chosen later.
    pub fn reset_history(&mut self) {
        self.kk = 1;
        self.kused = 0;
        self.hused = 0.0;
        self.ns = 0;
        self.phase = 0;
        self.nst = 0;
        self.need_h0 = true;
        self.ss = 20.0;
        self.phi.iter_mut().for_each(|v| *v = 0.0);
        let n = self.n;
        self.phi[..n].copy_from_slice(&self.yy);
    }

    /// Sets the first step `h` (φ₁ = h·y′).
    pub fn set_h0(&mut self, h: f64) {
        self.hh = h;
        self.psi[0] = h;
        self.cj = 1.0 / h;
        self.cjlast = self.cj;
        let n = self.n;
        for i in 0..n {
            self.phi[n + i] = h * self.yp[i];
        }
        self.need_h0 = false;
    }

    /// Before the first accepted step φ₁ = h·y′ depends on h: rescale it with h.
    pub fn rescale_first(&mut self, rr: f64) {
        if self.nst == 0 {
            self.psi[0] = self.hh;
            let n = self.n;
            self.phi[n..2 * n].iter_mut().for_each(|v| *v *= rr);
        }
    }

    /// Coefficients for a step of size `hh` at order `kk` (and φ → φ*).
    pub fn set_coeffs(&mut self) {
        let kk = self.kk;
        let hh = self.hh;
        if hh != self.hused || kk != self.kused {
            self.ns = 0;
        }
        self.ns = (self.ns + 1).min(self.kused + 2);
        if kk + 1 >= self.ns {
            self.beta[0] = 1.0;
            self.alpha[0] = 1.0;
            let mut temp1 = hh;
            self.gamma[0] = 0.0;
            self.sigma[0] = 1.0;
            for i in 1..=kk {
                let temp2 = self.psi[i - 1];
                self.psi[i - 1] = temp1;
                self.beta[i] = self.beta[i - 1] * self.psi[i - 1] / temp2;
                temp1 = temp2 + hh;
                self.alpha[i] = hh / temp1;
                self.sigma[i] = i as f64 * self.sigma[i - 1] * self.alpha[i];
                self.gamma[i] = self.gamma[i - 1] + self.alpha[i - 1] / hh;
            }
            self.psi[kk] = temp1;
        }
        let mut alphas = 0.0;
        let mut alpha0 = 0.0;
        for i in 0..kk {
            alphas -= 1.0 / (i + 1) as f64;
            alpha0 -= self.alpha[i];
        }
        self.cjlast = self.cj;
        self.cj = -alphas / hh;
        self.ck = (self.alpha[kk] + alphas - alpha0).abs().max(self.alpha[kk]);
        if self.ns <= kk {
            let n = self.n;
            for i in self.ns..=kk {
                let b = self.beta[i];
                self.phi[i * n..(i + 1) * n]
                    .iter_mut()
                    .for_each(|v| *v *= b);
            }
        }
    }

    /// Undoes `set_coeffs` after a failed attempt.
    pub fn restore(&mut self) {
        let kk = self.kk;
        for j in 1..=kk {
            self.psi[j - 1] = self.psi[j] - self.hh;
        }
        if self.ns <= kk {
            let n = self.n;
            for j in self.ns..=kk {
                let b = 1.0 / self.beta[j];
                self.phi[j * n..(j + 1) * n]
                    .iter_mut()
                    .for_each(|v| *v *= b);
            }
        }
    }

    /// Predicted y and y′ at tn + hh.
    pub fn predict(&self, ypred: &mut [f64], yppred: &mut [f64]) {
        let n = self.n;
        ypred.copy_from_slice(self.phi(0));
        yppred.iter_mut().for_each(|v| *v = 0.0);
        for j in 1..=self.kk {
            let g = self.gamma[j];
            let p = &self.phi[j * n..(j + 1) * n];
            for i in 0..n {
                ypred[i] += p[i];
                yppred[i] += g * p[i];
            }
        }
    }

    /// Local error test on the Newton correction `ee`; returns the scaled error (≤ 1
    /// passes) and records the estimates at orders k−2 … k for the order choice.
    pub fn error_test(&mut self, ee: &[f64], ewt: &[f64], delta: &mut [f64]) -> f64 {
        let kk = self.kk;
        let n = self.n;
        let enorm_k = wrms(ee, ewt);
        self.err_k = self.sigma[kk] * enorm_k;
        self.terr_k = (kk + 1) as f64 * self.err_k;
        self.knew = kk;
        if kk > 1 {
            let p = &self.phi[kk * n..(kk + 1) * n];
            for i in 0..n {
                delta[i] = p[i] + ee[i];
            }
            let enorm_km1 = wrms(delta, ewt);
            self.err_km1 = self.sigma[kk - 1] * enorm_km1;
            self.terr_km1 = kk as f64 * self.err_km1;
            if kk > 2 {
                let p = &self.phi[(kk - 1) * n..kk * n];
                for i in 0..n {
                    delta[i] += p[i];
                }
                let enorm_km2 = wrms(delta, ewt);
                self.err_km2 = self.sigma[kk - 2] * enorm_km2;
                self.terr_km2 = (kk - 1) as f64 * self.err_km2;
                if self.terr_km1.max(self.terr_km2) <= self.terr_k {
                    self.knew = kk - 1;
                }
            } else if self.terr_km1 <= 0.5 * self.terr_k {
                self.knew = kk - 1;
            }
        }
        self.ck * enorm_k
    }

    /// Step-size factor after the first error-test failure at this step.
    pub fn error_fail_ratio(&mut self, nef: usize) -> f64 {
        if nef == 1 {
            let err_knew = if self.knew == self.kk {
                self.err_k
            } else {
                self.err_km1
            };
            self.kk = self.knew;
            let rr = 0.9 * (2.0 * err_knew + 1e-4).powf(-1.0 / (self.kk + 1) as f64);
            rr.clamp(0.25, 0.9)
        } else if nef == 2 {
            self.kk = self.knew;
            0.25
        } else {
            self.kk = 1;
            0.25
        }
    }

    /// Accepts the step to `t_new` with correction `ee`: chooses the next order and step
    /// and updates φ. `delta` is scratch.
    pub fn complete(&mut self, t_new: f64, ee: &[f64], ewt: &[f64], delta: &mut [f64], hmax: f64) {
        let n = self.n;
        self.nst += 1;
        let kdiff = self.kk as isize - self.kused as isize;
        self.kused = self.kk;
        self.hused = self.hh;
        self.tn = t_new;
        let kk = self.kk;
        if self.knew + 1 == kk || kk == self.maxord {
            self.phase = 1;
        }
        if self.phase == 0 {
            if self.nst > 1 {
                self.kk += 1;
                self.hh = (2.0 * self.hh).min(hmax);
            }
        } else {
            #[derive(PartialEq)]
            enum Action {
                Unset,
                Lower,
                Maintain,
                Raise,
            }
            let mut action = Action::Unset;
            let mut err_kp1 = 0.0;
            if self.knew + 1 == kk {
                action = Action::Lower;
            } else if kk == self.maxord || kk + 1 >= self.ns || kdiff == 1 {
                action = Action::Maintain;
            }
            if action == Action::Unset {
                let p = &self.phi[(kk + 1) * n..(kk + 2) * n];
                for i in 0..n {
                    delta[i] = ee[i] - p[i];
                }
                let enorm_kp1 = wrms(delta, ewt);
                err_kp1 = enorm_kp1 / (kk + 2) as f64;
                let terr_kp1 = (kk + 2) as f64 * err_kp1;
                action = if kk == 1 {
                    if terr_kp1 >= 0.5 * self.terr_k {
                        Action::Maintain
                    } else {
                        Action::Raise
                    }
                } else if self.terr_km1 <= self.terr_k.min(terr_kp1) {
                    Action::Lower
                } else if terr_kp1 >= self.terr_k {
                    Action::Maintain
                } else {
                    Action::Raise
                };
            }
            let mut err = self.err_k;
            if action == Action::Raise {
                self.kk += 1;
                err = err_kp1;
            } else if action == Action::Lower {
                self.kk -= 1;
                err = self.err_km1;
            }
            let rr = (2.0 * err + 1e-4).powf(-1.0 / (self.kk + 1) as f64);
            let mut hnew = self.hh;
            if rr >= 2.0 {
                hnew = 2.0 * self.hh;
            } else if rr <= 1.0 {
                hnew = self.hh * rr.clamp(0.5, 0.9);
            }
            self.hh = hnew.min(hmax);
        }
        let ku = self.kused;
        if ku < self.maxord {
            self.phi[(ku + 1) * n..(ku + 2) * n].copy_from_slice(ee);
        }
        {
            let p = &mut self.phi[ku * n..(ku + 1) * n];
            for i in 0..n {
                p[i] += ee[i];
            }
        }
        for j in (0..ku).rev() {
            let (lo, hi) = self.phi.split_at_mut((j + 1) * n);
            let a = &mut lo[j * n..];
            let b = &hi[..n];
            for i in 0..n {
                a[i] += b[i];
            }
        }
    }

    /// Dense output at `t` in [tn − hused, tn] (IDA's interpolation of the history).
    pub fn interpolate(&self, t: f64, y: &mut [f64], yp: Option<&mut [f64]>) {
        let n = self.n;
        let delt = t - self.tn;
        let mut c = 1.0;
        let mut d = 0.0;
        let mut gam = delt / self.psi[0];
        y.copy_from_slice(self.phi(0));
        let kord = self.kused.max(1);
        let mut ypv = yp;
        if let Some(ypv) = ypv.as_deref_mut() {
            ypv.iter_mut().for_each(|v| *v = 0.0);
        }
        for j in 1..=kord {
            d = d * gam + c / self.psi[j - 1];
            c *= gam;
            gam = (delt + self.psi[j - 1]) / self.psi[j];
            let p = &self.phi[j * n..(j + 1) * n];
            for i in 0..n {
                y[i] += c * p[i];
            }
            if let Some(ypv) = ypv.as_deref_mut() {
                for i in 0..n {
                    ypv[i] += d * p[i];
                }
            }
        }
    }
}
