#![allow(clippy::needless_range_loop)]
//! The analyses on small systems with closed-form answers, written directly as
//! `DaeSystem` + `Plant` implementations (independent of the block library and the
//! netlist language): a mass–spring–damper, and a 4-DOF rigid rotor on isotropic springs
//! with gyroscopic coupling, unbalance and a spin-angle clock state.

use std::f64::consts::PI;

use faer::c64;
use spindle::analysis::campbell::{campbell_from_points, CampbellPoint};
use spindle::analysis::harmonic::{equilibrium, orbit, synchronous_response};
use spindle::analysis::modal::{modes, Whirl};
use spindle::analysis::{linearize, Plant};
use spindle_solver::{DaeSystem, MassMatrix};

// ---------------------------------------------------------------------------------------
// Mass–spring–damper: m·ẍ + c·ẋ + k·x = F (input), output x and the spring force.
// Variant `algebraic`: the spring force is an algebraic unknown s with 0 = s − k·x, and
// the velocity row is written with the mass on the left (M = diag(1, m, 0)).

struct Msd {
    m: f64,
    c: f64,
    k: f64,
    force: f64,
    algebraic: bool,
}

impl DaeSystem for Msd {
    fn size(&self) -> usize {
        if self.algebraic {
            3
        } else {
            2
        }
    }
    fn mass(&self) -> MassMatrix {
        if self.algebraic {
            MassMatrix::Diagonal(vec![1.0, self.m, 0.0])
        } else {
            MassMatrix::Identity
        }
    }
    fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) {
        if self.algebraic {
            f[0] = y[1];
            f[1] = self.force - self.c * y[1] - y[2];
            f[2] = y[2] - self.k * y[0];
        } else {
            f[0] = y[1];
            f[1] = (self.force - self.c * y[1] - self.k * y[0]) / self.m;
        }
    }
}

impl Plant for Msd {
    fn unknown_names(&self) -> Vec<String> {
        let mut v = vec!["mass.x".to_string(), "mass.v".to_string()];
        if self.algebraic {
            v.push("spring.f".into());
        }
        v
    }
    fn initial_values(&self) -> Vec<f64> {
        vec![0.0; self.size()]
    }
    fn input_names(&self) -> Vec<String> {
        vec!["F".into()]
    }
    fn input_values(&self) -> Vec<f64> {
        vec![self.force]
    }
    fn set_input(&mut self, _index: usize, value: f64) {
        self.force = value;
    }
    fn output_names(&self) -> Vec<String> {
        vec!["x".into(), "springForce".into()]
    }
    fn eval_outputs(&mut self, _t: f64, y: &[f64], out: &mut [f64]) {
        out[0] = y[0];
        out[1] = if self.algebraic { y[2] } else { self.k * y[0] };
    }
    fn variable_names(&self) -> Vec<String> {
        self.output_names()
    }
    fn eval_variables(&mut self, t: f64, y: &[f64], out: &mut [f64]) {
        self.eval_outputs(t, y, out)
    }
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs().max(1e-300)
}

#[test]
fn mass_spring_damper_matrices_and_eigenvalues() {
    let (m, k) = (2.0f64, 800.0f64);
    let omega = (k / m).sqrt();
    for &zeta in &[0.02, 0.3] {
        let c = 2.0 * zeta * omega * m;
        for algebraic in [false, true] {
            let mut p = Msd {
                m,
                c,
                k,
                force: 0.0,
                algebraic,
            };
            let y0 = p.initial_values();
            let lin = linearize(&mut p, 0.0, &y0).unwrap();
            assert_eq!(lin.state_names, vec!["mass.x", "mass.v"]);
            assert_eq!(lin.eliminated.len(), usize::from(algebraic));
            let a = [[0.0, 1.0], [-k / m, -c / m]];
            for i in 0..2 {
                for j in 0..2 {
                    assert!((lin.a[(i, j)] - a[i][j]).abs() < 1e-6 * (1.0 + a[i][j].abs()));
                }
            }
            assert!((lin.b[(1, 0)] - 1.0 / m).abs() < 1e-9);
            assert!((lin.c[(0, 0)] - 1.0).abs() < 1e-9);
            // The spring force output goes through the eliminated unknown when algebraic.
            assert!((lin.c[(1, 0)] - k).abs() < 1e-6 * k);
            assert!(lin.d[(0, 0)].abs() < 1e-12);

            let md = modes(&lin, None, 1.0).unwrap();
            assert_eq!(md.modes.len(), 2);
            assert!(md.excluded.is_empty());
            let expected = c64::new(-zeta * omega, omega * (1.0 - zeta * zeta).sqrt());
            let found = md
                .modes
                .iter()
                .find(|mm| mm.lambda.im > 0.0)
                .expect("an oscillatory mode");
            assert!(
                (found.lambda - expected).norm() < 1e-7 * omega,
                "{:?}",
                found.lambda
            );
            assert!(close(found.zeta, zeta, 1e-7));
            assert!(close(found.omega_n, omega, 1e-7));
            assert!(md.max_real() < 0.0);
        }
    }
}

#[test]
fn linear_model_csv_has_names() {
    let mut p = Msd {
        m: 1.0,
        c: 0.1,
        k: 4.0,
        force: 0.0,
        algebraic: true,
    };
    let lin = linearize(&mut p, 0.0, &[0.0; 3]).unwrap();
    let dir = std::env::temp_dir().join(format!("spindle-lin-{}", std::process::id()));
    lin.write_csv(&dir).unwrap();
    let a = std::fs::read_to_string(dir.join("A.csv")).unwrap();
    let mut lines = a.lines();
    assert_eq!(lines.next().unwrap(), "A,mass.x,mass.v");
    let row: Vec<&str> = lines.nth(1).unwrap().split(',').collect();
    assert_eq!(row[0], "der(mass.v)");
    assert!((row[1].parse::<f64>().unwrap() + 4.0).abs() < 1e-6);
    let b = std::fs::read_to_string(dir.join("B.csv")).unwrap();
    assert!(b.starts_with("B,F\n"));
    let c = std::fs::read_to_string(dir.join("C.csv")).unwrap();
    assert!(c.contains("\nspringForce,"));
    assert!(std::fs::read_to_string(dir.join("D.csv"))
        .unwrap()
        .starts_with("D,F\n"));
    let _ = std::fs::remove_dir_all(dir);
}

// ---------------------------------------------------------------------------------------
// Rigid rotor, 4 DOF at the c.g. (Y, Z, θy, θz), on isotropic spring–dampers k, c at
// bearing stations +la and −lb, spin Ω about +X, spin angle φ with φ̇ = Ω, static
// unbalance m·e at the c.g. and couple unbalance (two planes ±lu, opposite masses).
// Variant `algebraic`: the four bearing forces are algebraic unknowns (0 = F − law).

#[derive(Clone)]
struct Rotor {
    m: f64,
    it: f64,
    ip: f64,
    la: f64,
    lb: f64,
    k: f64,
    c: f64,
    omega: f64,
    /// Static eccentricity (m) and couple eccentricity: mass m·ec/2 at +lu (phase 0) and
    /// at −lu (phase π).
    e: f64,
    ec: f64,
    lu: f64,
    algebraic: bool,
}

impl Rotor {
    fn bearing_forces(&self, y: &[f64]) -> [f64; 4] {
        let (yy, z, ty, tz) = (y[0], y[1], y[2], y[3]);
        let (vy, vz, wy, wz) = (y[4], y[5], y[6], y[7]);
        let ya = yy + self.la * tz;
        let yb = yy - self.lb * tz;
        let za = z - self.la * ty;
        let zb = z + self.lb * ty;
        let vya = vy + self.la * wz;
        let vyb = vy - self.lb * wz;
        let vza = vz - self.la * wy;
        let vzb = vz + self.lb * wy;
        [
            -self.k * ya - self.c * vya,
            -self.k * yb - self.c * vyb,
            -self.k * za - self.c * vza,
            -self.k * zb - self.c * vzb,
        ]
    }
}

impl DaeSystem for Rotor {
    fn size(&self) -> usize {
        if self.algebraic {
            13
        } else {
            9
        }
    }
    fn mass(&self) -> MassMatrix {
        if self.algebraic {
            let mut d = vec![1.0; 9];
            d.extend([0.0; 4]);
            MassMatrix::Diagonal(d)
        } else {
            MassMatrix::Identity
        }
    }
    fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) {
        let law = self.bearing_forces(y);
        let [fya, fyb, fza, fzb] = if self.algebraic {
            [y[9], y[10], y[11], y[12]]
        } else {
            law
        };
        let phi = y[8];
        let w2 = self.omega * self.omega;
        let fuy = self.m * self.e * w2 * phi.cos();
        let fuz = self.m * self.e * w2 * phi.sin();
        // Couple: +m·ec/2 at +lu with phase 0, at −lu with phase π: moments about z (from
        // the y forces) and about y (from the z forces).
        let fc = 0.5 * self.m * self.ec * w2;
        let mz = fc * phi.cos() * self.lu * 2.0;
        let my = -fc * phi.sin() * self.lu * 2.0;
        f[0] = y[4];
        f[1] = y[5];
        f[2] = y[6];
        f[3] = y[7];
        f[4] = (fya + fyb + fuy) / self.m;
        f[5] = (fza + fzb + fuz) / self.m;
        f[6] = (-fza * self.la + fzb * self.lb + my - self.ip * self.omega * y[7]) / self.it;
        f[7] = (fya * self.la - fyb * self.lb + mz + self.ip * self.omega * y[6]) / self.it;
        f[8] = self.omega;
        if self.algebraic {
            for i in 0..4 {
                f[9 + i] = y[9 + i] - law[i];
            }
        }
    }
}

impl Plant for Rotor {
    fn unknown_names(&self) -> Vec<String> {
        let mut v: Vec<String> = [
            "rotor.Y",
            "rotor.Z",
            "rotor.thetaY",
            "rotor.thetaZ",
            "rotor.vY",
            "rotor.vZ",
            "rotor.omegaY",
            "rotor.omegaZ",
            "rotor.phi",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        if self.algebraic {
            v.extend(
                ["bearingA.fy", "bearingB.fy", "bearingA.fz", "bearingB.fz"].map(String::from),
            );
        }
        v
    }
    fn initial_values(&self) -> Vec<f64> {
        vec![0.0; self.size()]
    }
    fn input_names(&self) -> Vec<String> {
        vec![]
    }
    fn input_values(&self) -> Vec<f64> {
        vec![]
    }
    fn set_input(&mut self, _index: usize, _value: f64) {}
    fn output_names(&self) -> Vec<String> {
        vec!["yA".into(), "zA".into()]
    }
    fn eval_outputs(&mut self, _t: f64, y: &[f64], out: &mut [f64]) {
        out[0] = y[0] + self.la * y[3];
        out[1] = y[1] - self.la * y[2];
    }
    fn variable_names(&self) -> Vec<String> {
        let mut v = self.unknown_names();
        v.extend(self.output_names());
        v
    }
    fn eval_variables(&mut self, t: f64, y: &[f64], out: &mut [f64]) {
        let n = y.len();
        out[..n].copy_from_slice(y);
        self.eval_outputs(t, y, &mut out[n..]);
    }
}

fn rotor(omega: f64) -> Rotor {
    Rotor {
        m: 8.89,
        it: 0.0556,
        ip: 0.019,
        la: 0.09,
        lb: 0.09,
        k: 3.0e5,
        c: 0.0,
        omega,
        e: 0.0,
        ec: 0.0,
        lu: 0.05,
        algebraic: false,
    }
}

/// Forward and backward conical frequencies of the symmetric rotor.
fn conical(r: &Rotor) -> (f64, f64) {
    let kk = 2.0 * r.k * r.la * r.la;
    let g = r.ip * r.omega;
    let root = (g * g + 4.0 * r.it * kk).sqrt();
    ((g + root) / (2.0 * r.it), (-g + root) / (2.0 * r.it))
}

#[test]
fn gyroscopic_rotor_whirl_frequencies_and_directions() {
    for algebraic in [false, true] {
        let omega = 3000.0;
        let mut r = Rotor {
            algebraic,
            ..rotor(omega)
        };
        let y0 = r.initial_values();
        let lin = linearize(&mut r, 0.0, &y0).unwrap();
        let md = modes(&lin, None, 1.0).unwrap();
        // The spin angle is a clock: excluded, with its exact zero eigenvalue.
        assert_eq!(md.excluded, vec![("rotor.phi".to_string(), "clock")]);
        assert_eq!(md.modes.len(), 8);
        assert_eq!(md.whirl_pairs.len(), 4);
        let (wf, wb) = conical(&r);
        let wc = (2.0 * r.k / r.m).sqrt();
        let pos: Vec<_> = md.modes.iter().filter(|m| m.lambda.im > 0.0).collect();
        assert_eq!(pos.len(), 4);
        let near = |w: f64| {
            pos.iter()
                .min_by(|a, b| {
                    (a.omega_d - w)
                        .abs()
                        .partial_cmp(&(b.omega_d - w).abs())
                        .unwrap()
                })
                .unwrap()
        };
        let f = near(wf);
        let b = near(wb);
        assert!(close(f.omega_d, wf, 1e-7), "{} vs {wf}", f.omega_d);
        assert!(close(b.omega_d, wb, 1e-7), "{} vs {wb}", b.omega_d);
        assert!(wf > wb);
        assert_eq!(f.whirl, Whirl::Forward);
        assert_eq!(b.whirl, Whirl::Backward);
        assert!(f.whirl_measure.unwrap() > 0.99);
        assert!(b.whirl_measure.unwrap() < -0.99);
        // Cylindrical pair: no gyroscopic effect for the symmetric rotor.
        let cyl: Vec<_> = pos.iter().filter(|m| close(m.omega_d, wc, 1e-7)).collect();
        assert_eq!(cyl.len(), 2, "two cylindrical modes at {wc}");
        // Spinning the other way swaps the meaning of forward and backward.
        let md_neg = modes(&lin, None, -1.0).unwrap();
        let f_neg = md_neg
            .modes
            .iter()
            .find(|m| m.lambda.im > 0.0 && close(m.omega_d, wf, 1e-7))
            .unwrap();
        assert_eq!(f_neg.whirl, Whirl::Backward);
    }
}

fn campbell_of(base: &Rotor, speeds: &[f64]) -> spindle::analysis::CampbellResult {
    let points: Vec<CampbellPoint> = spindle::analysis::sweep::parallel_map(speeds, 0, |_, w| {
        let mut r = Rotor {
            omega: w,
            ..base.clone()
        };
        let y0 = r.initial_values();
        let lin = linearize(&mut r, 0.0, &y0).unwrap();
        CampbellPoint {
            speed: w * 60.0 / (2.0 * PI),
            omega: w,
            modal: modes(&lin, None, 1.0).unwrap(),
        }
    });
    campbell_from_points(&points).unwrap()
}

#[test]
fn campbell_critical_speeds_of_the_symmetric_rotor() {
    let base = Rotor {
        c: 20.0,
        ..rotor(0.0)
    };
    let speeds: Vec<f64> = (0..=200).map(|k| k as f64 * 15.0).collect();
    let res = campbell_of(&base, &speeds);
    assert!(res.stable(), "max Re λ = {}", res.max_real);
    // Closed form with light damping (the damped frequency is √(1−ζ²) of the natural one,
    // ζ ≈ 0.01 here: 5e-5 relative).
    let kk = 2.0 * base.k * base.la * base.la;
    let cyl = (2.0 * base.k / base.m).sqrt();
    let fwd = (kk / (base.it - base.ip)).sqrt();
    let bwd = (kk / (base.it + base.ip)).sqrt();
    let fw = res.forward_critical_rpm();
    let to_rpm = 60.0 / (2.0 * PI);
    let has = |list: &[f64], w: f64| list.iter().any(|&r| close(r, w * to_rpm, 2e-3));
    assert!(
        has(&fw, fwd),
        "forward conical {} rpm not in {fw:?}",
        fwd * to_rpm
    );
    assert!(
        !has(&fw, bwd),
        "backward conical must not be listed as forward: {fw:?}"
    );
    let bw: Vec<f64> = res
        .critical
        .iter()
        .filter(|c| c.whirl == Whirl::Backward)
        .map(|c| c.rpm)
        .collect();
    assert!(
        has(&bw, bwd),
        "backward conical {} rpm not in {bw:?}",
        bwd * to_rpm
    );
    let all: Vec<f64> = res.critical.iter().map(|c| c.rpm).collect();
    assert!(
        has(&all, cyl),
        "cylindrical {} rpm not in {all:?}",
        cyl * to_rpm
    );
    // Tracking: the forward conical track rises monotonically, the backward one falls.
    let lowest = res.lowest_modes(4);
    assert_eq!(lowest.len(), 4);
    let rising = res
        .tracks
        .iter()
        .filter(|t| t.oscillatory && t.label == Whirl::Forward)
        .any(|t| {
            t.lambda.windows(2).all(|w| w[1].im >= w[0].im - 1e-9)
                && t.lambda.last().unwrap().im > 1.2 * t.lambda[0].im
        });
    assert!(rising, "a forward track rising with speed");
    let falling = res
        .tracks
        .iter()
        .filter(|t| t.oscillatory && t.label == Whirl::Backward)
        .any(|t| {
            t.lambda.windows(2).all(|w| w[1].im <= w[0].im + 1e-9)
                && t.lambda.last().unwrap().im < 0.8 * t.lambda[0].im
        });
    assert!(falling, "a backward track falling with speed");
    let ld = res.least_damped.as_ref().unwrap();
    assert!(ld.zeta > 0.0 && ld.zeta < 0.05);
}

#[test]
fn tracking_follows_coupled_modes_of_an_asymmetric_rotor() {
    // Unequal bearing distances couple translation and tilt; the tracks must still be
    // smooth: consecutive eigenvalues of one track never jump by more than the change a
    // small speed step can cause.
    let base = Rotor {
        la: 0.12,
        lb: 0.06,
        c: 30.0,
        ..rotor(0.0)
    };
    let speeds: Vec<f64> = (0..=120).map(|k| k as f64 * 25.0).collect();
    let res = campbell_of(&base, &speeds);
    for t in res.tracks.iter().filter(|t| t.oscillatory) {
        for w in t.lambda.windows(2) {
            // |dλ/dΩ| ≤ Ip/It for gyroscopic splitting: 25 rad/s step → < 10 rad/s.
            assert!((w[1] - w[0]).norm() < 10.0, "jump {:?} → {:?}", w[0], w[1]);
        }
    }
}

#[test]
fn unbalance_response_matches_closed_form_and_free_rotor() {
    let i = c64::new(0.0, 1.0);
    for algebraic in [false, true] {
        let omega = 1500.0;
        let mut r = Rotor {
            e: 2e-6,
            c: 40.0,
            algebraic,
            ..rotor(omega)
        };
        let y0 = r.initial_values();
        let (yeq, ok) = equilibrium(&mut r, 0.0, &y0, Some(8)).unwrap();
        assert!(ok);
        assert!(
            yeq.iter().all(|v| v.abs() < 1e-12),
            "no static load: equilibrium at 0"
        );
        let h = synchronous_response(&mut r, 0.0, &yeq, None).unwrap();
        assert_eq!(h.angle_state, "rotor.phi");
        assert!(close(h.omega, omega, 1e-12));
        let w2 = omega * omega;
        let expected = r.m * r.e * w2 / (2.0 * r.k - r.m * w2 + i * omega * 2.0 * r.c);
        let yh = h.phasor("rotor.Y").unwrap();
        let zh = h.phasor("rotor.Z").unwrap();
        assert!(
            (yh - expected).norm() < 1e-6 * expected.norm(),
            "{yh} vs {expected}"
        );
        assert!((zh + i * expected).norm() < 1e-6 * expected.norm());
        let o = orbit(yh, zh);
        assert!(close(o.forward, expected.norm(), 1e-6));
        assert!(o.backward < 1e-6 * o.forward);
        // Static unbalance does not tilt the symmetric rotor.
        assert!(h.phasor("rotor.thetaY").unwrap().norm() < 1e-9 * expected.norm());
    }
    // Free rotor (no bearings) with couple unbalance: the independent solution of
    // (−Ω²·M + iΩ·G)·q = F for the tilt coordinates.
    let omega = 4000.0;
    let mut r = Rotor {
        k: 0.0,
        c: 0.0,
        ec: 3e-6,
        ..rotor(omega)
    };
    let y0 = r.initial_values();
    let h = synchronous_response(&mut r, 0.0, &y0, None).unwrap();
    let w2 = omega * omega;
    let fc = 0.5 * r.m * r.ec * w2 * 2.0 * r.lu;
    // Moments: Mz = fc·cos φ → M̂z = fc; My = −fc·sin φ → M̂y = i·fc.
    // It·θ̈y + Ip·Ω·θ̇z = My;  It·θ̈z − Ip·Ω·θ̇y = Mz.
    let a = -w2 * r.it;
    let g = i * omega * r.ip * omega;
    // [a, g; −g, a]·[θy; θz] = [i·fc; fc]
    let det = a * a + g * g;
    let ty = (a * (i * fc) - g * fc) / det;
    let tz = (a * fc + g * (i * fc)) / det;
    let hy = h.phasor("rotor.thetaY").unwrap();
    let hz = h.phasor("rotor.thetaZ").unwrap();
    assert!((hy - ty).norm() < 1e-6 * ty.norm(), "{hy} vs {ty}");
    assert!((hz - tz).norm() < 1e-6 * tz.norm(), "{hz} vs {tz}");
}

#[test]
fn harmonic_solution_agrees_with_time_integration() {
    // Integrate the asymmetric, damped rotor with unbalance by classical RK4 to steady
    // state and compare the orbit at bearing A with the harmonic solution.
    let omega = 1200.0;
    let mut r = Rotor {
        la: 0.11,
        lb: 0.07,
        c: 60.0,
        e: 2e-6,
        ec: 1e-6,
        ..rotor(omega)
    };
    let y0 = r.initial_values();
    let h = synchronous_response(&mut r, 0.0, &y0, None).unwrap();
    let ya = h.phasor("yA").unwrap();
    let za = h.phasor("zA").unwrap();
    let n = r.size();
    let mut y = vec![0.0; n];
    let dt = 2.0 * PI / omega / 200.0;
    let (mut k1, mut k2, mut k3, mut k4) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut tmp = vec![0.0; n];
    let periods = 600;
    let mut max_ya: f64 = 0.0;
    let mut max_za: f64 = 0.0;
    for step in 0..periods * 200 {
        let t = step as f64 * dt;
        r.rhs(t, &y, &mut k1);
        for i in 0..n {
            tmp[i] = y[i] + 0.5 * dt * k1[i];
        }
        r.rhs(t, &tmp, &mut k2);
        for i in 0..n {
            tmp[i] = y[i] + 0.5 * dt * k2[i];
        }
        r.rhs(t, &tmp, &mut k3);
        for i in 0..n {
            tmp[i] = y[i] + dt * k3[i];
        }
        r.rhs(t, &tmp, &mut k4);
        for i in 0..n {
            y[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        if step >= (periods - 5) * 200 {
            let mut out = [0.0; 2];
            r.eval_outputs(t, &y, &mut out);
            max_ya = max_ya.max(out[0].abs());
            max_za = max_za.max(out[1].abs());
        }
    }
    assert!(close(max_ya, ya.norm(), 2e-3), "{max_ya} vs {}", ya.norm());
    assert!(close(max_za, za.norm(), 2e-3), "{max_za} vs {}", za.norm());
}

/// The rotor plus a filter state whose dynamics scale with the speed (like a notch that
/// tracks Ω): `ẋ = Ω·(Y − x)`. At Ω = 0 it is frozen (an excluded zero-row state), above
/// it has the eigenvalue −Ω.
struct WithFollower(Rotor);

impl DaeSystem for WithFollower {
    fn size(&self) -> usize {
        self.0.size() + 1
    }
    fn rhs(&mut self, t: f64, y: &[f64], f: &mut [f64]) {
        let n = self.0.size();
        self.0.rhs(t, &y[..n], &mut f[..n]);
        f[n] = self.0.omega * (y[0] - y[n]);
    }
}

impl Plant for WithFollower {
    fn unknown_names(&self) -> Vec<String> {
        let mut v = self.0.unknown_names();
        v.push("follower.x".into());
        v
    }
    fn initial_values(&self) -> Vec<f64> {
        vec![0.0; self.size()]
    }
    fn input_names(&self) -> Vec<String> {
        vec![]
    }
    fn input_values(&self) -> Vec<f64> {
        vec![]
    }
    fn set_input(&mut self, _index: usize, _value: f64) {}
    fn output_names(&self) -> Vec<String> {
        vec![]
    }
    fn eval_outputs(&mut self, _t: f64, _y: &[f64], _out: &mut [f64]) {}
    fn variable_names(&self) -> Vec<String> {
        vec![]
    }
    fn eval_variables(&mut self, _t: f64, _y: &[f64], _out: &mut [f64]) {}
}

#[test]
fn campbell_survives_states_excluded_at_some_speeds_only() {
    let speeds: Vec<f64> = (0..=40).map(|k| k as f64 * 50.0).collect();
    let points: Vec<CampbellPoint> = speeds
        .iter()
        .map(|&w| {
            let mut p = WithFollower(Rotor {
                c: 20.0,
                ..rotor(w)
            });
            let y0 = p.initial_values();
            let lin = linearize(&mut p, 0.0, &y0).unwrap();
            CampbellPoint {
                speed: w,
                omega: w,
                modal: modes(&lin, None, 1.0).unwrap(),
            }
        })
        .collect();
    assert_eq!(
        points[0].modal.excluded.len(),
        2,
        "angle and frozen follower at Ω = 0"
    );
    assert_eq!(points[1].modal.excluded.len(), 1);
    let res = campbell_from_points(&points).unwrap();
    assert!(res.stable(), "max Re λ = {}", res.max_real);
    // The follower's eigenvalue −Ω appears from the second point on as its own track.
    let follower = res
        .tracks
        .iter()
        .find(|t| t.lambda[0].re.is_nan() && !t.lambda[1].re.is_nan())
        .expect("a track starting at the second point");
    for (k, l) in follower.lambda.iter().enumerate().skip(1) {
        assert!(
            (l.re + speeds[k]).abs() < 1e-6 * speeds[k],
            "{l} at {}",
            speeds[k]
        );
    }
}

#[test]
fn tuning_places_a_forward_critical_speed_and_its_damping() {
    use spindle::analysis::tune::{forward_crossing, place, Target};
    // Evaluate the symmetric rotor with bearing stiffness/damping [k, c] at speed v (rpm).
    let eval = |p: &[f64], v: f64| -> Result<CampbellPoint, String> {
        let w = v * 2.0 * PI / 60.0;
        let mut r = Rotor {
            k: p[0],
            c: p[1],
            ..rotor(w)
        };
        let y0 = r.initial_values();
        let lin = linearize(&mut r, 0.0, &y0).map_err(|e| e.to_string())?;
        Ok(CampbellPoint {
            speed: v,
            omega: w,
            modal: modes(&lin, None, 1.0)?,
        })
    };
    // Undamped: the forward conical crossing has the closed form √(K/(It − Ip)).
    let base = rotor(0.0);
    let c = forward_crossing(&|v| eval(&[base.k, 0.0], v), 12000.0).unwrap();
    let kk = 2.0 * base.k * base.la * base.la;
    let exact = (kk / (base.it - base.ip)).sqrt() * 60.0 / (2.0 * PI);
    assert!(close(c.speed, exact, 1e-8), "{} vs {exact}", c.speed);
    // Place it at 15,000 rpm with ζ = 0.05 there.
    let targets = [
        Target::Critical {
            guess: 15000.0,
            speed: 15000.0,
        },
        Target::Damping {
            guess: 15000.0,
            zeta: 0.05,
        },
    ];
    let pl = place(&eval, &[base.k, 5.0], &targets, 1e-6).unwrap();
    let c = forward_crossing(&|v| eval(&pl.params, v), 15000.0).unwrap();
    assert!(close(c.speed, 15000.0, 1e-5), "{}", c.speed);
    assert!((c.zeta - 0.05).abs() < 1e-5, "{}", c.zeta);
    // With light damping the stiffness is close to the undamped closed form.
    let w = 15000.0 * 2.0 * PI / 60.0;
    let k_exact = (base.it - base.ip) * w * w / (2.0 * base.la * base.la);
    assert!(
        close(pl.params[0], k_exact, 0.01),
        "{} vs {k_exact}",
        pl.params[0]
    );
}

#[test]
fn fundamental_fit_recovers_amplitude_and_phase() {
    use spindle::analysis::harmonic::fundamental;
    let w = 300.0;
    let x = c64::new(0.3, -1.2);
    let t: Vec<f64> = (0..1000).map(|k| k as f64 * 1e-4).collect();
    let v: Vec<f64> = t
        .iter()
        .map(|&t| 0.7 + (x * c64::new((w * t).cos(), (w * t).sin())).re)
        .collect();
    let (a, xh) = fundamental(&t, &v, w, 0.02).unwrap();
    assert!((a - 0.7).abs() < 1e-12);
    assert!((xh - x).norm() < 1e-12);
    assert!(fundamental(&t[..3], &v[..3], w, 0.0).is_none());
}
