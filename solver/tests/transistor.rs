//! The transistor amplifier of the IVP test set (Hairer & Wanner): an index-1 DAE of
//! dimension 8 with a constant, singular, *non-diagonal* mass matrix, t ∈ [0, 0.2].

use spindle_solver::*;

const UB: f64 = 6.0;
const UF: f64 = 0.026;
const ALPHA: f64 = 0.99;
const BETA: f64 = 1e-6;
const R0: f64 = 1000.0;
const R: f64 = 9000.0;

fn ue(t: f64) -> f64 {
    0.1 * (200.0 * std::f64::consts::PI * t).sin()
}
fn g(x: f64) -> f64 {
    BETA * ((x / UF).exp() - 1.0)
}
fn dg(x: f64) -> f64 {
    BETA / UF * (x / UF).exp()
}

struct Transamp {
    analytic: bool,
}

impl DaeSystem for Transamp {
    fn size(&self) -> usize {
        8
    }
    fn mass(&self) -> MassMatrix {
        let c = [1e-6, 2e-6, 3e-6, 4e-6, 5e-6];
        MassMatrix::Sparse(vec![
            (0, 0, c[0]),
            (0, 1, -c[0]),
            (1, 0, -c[0]),
            (1, 1, c[0]),
            (2, 2, c[1]),
            (3, 3, c[2]),
            (3, 4, -c[2]),
            (4, 3, -c[2]),
            (4, 4, c[2]),
            (5, 5, c[3]),
            (6, 6, c[4]),
            (6, 7, -c[4]),
            (7, 6, -c[4]),
            (7, 7, c[4]),
        ])
    }
    fn rhs(&mut self, t: f64, y: &[f64], f: &mut [f64]) {
        let g23 = g(y[1] - y[2]);
        let g56 = g(y[4] - y[5]);
        f[0] = (ue(t) - y[0]) / R0;
        f[1] = (UB - y[1]) / R - y[1] / R - (1.0 - ALPHA) * g23;
        f[2] = -y[2] / R + g23;
        f[3] = (UB - y[3]) / R - ALPHA * g23;
        f[4] = (UB - y[4]) / R - y[4] / R - (1.0 - ALPHA) * g56;
        f[5] = -y[5] / R + g56;
        f[6] = (UB - y[6]) / R - ALPHA * g56;
        f[7] = -y[7] / R;
    }
    fn jacobian(&mut self, _t: f64, y: &[f64], j: &mut dyn JacobianSink) -> bool {
        if !self.analytic {
            return false;
        }
        let d23 = dg(y[1] - y[2]);
        let d56 = dg(y[4] - y[5]);
        j.add(0, 0, -1.0 / R0);
        j.add(1, 1, -2.0 / R - (1.0 - ALPHA) * d23);
        j.add(1, 2, (1.0 - ALPHA) * d23);
        j.add(2, 1, d23);
        j.add(2, 2, -1.0 / R - d23);
        j.add(3, 1, -ALPHA * d23);
        j.add(3, 2, ALPHA * d23);
        j.add(3, 3, -1.0 / R);
        j.add(4, 4, -2.0 / R - (1.0 - ALPHA) * d56);
        j.add(4, 5, (1.0 - ALPHA) * d56);
        j.add(5, 4, d56);
        j.add(5, 5, -1.0 / R - d56);
        j.add(6, 4, -ALPHA * d56);
        j.add(6, 5, ALPHA * d56);
        j.add(6, 6, -1.0 / R);
        j.add(7, 7, -1.0 / R);
        true
    }
}

#[test]
fn transistor_amplifier_non_diagonal_singular_mass() {
    // reference at t = 0.2 (test set)
    let yref = [
        -0.5562145012262709e-2,
        0.3006522471903042e1,
        0.2849958788608128e1,
        0.2926422536206241e1,
        0.2704617865010554e1,
        0.2761837778393145e1,
        0.4770927631616772e1,
        0.1236995868091548e1,
    ];
    let y0 = [0.0, UB / 2.0, UB / 2.0, UB, UB / 2.0, UB / 2.0, UB, 0.0];
    for analytic in [true, false] {
        let rtol = 1e-6;
        let o = Options {
            rtol,
            atol: Tolerance::Scalar(1e-6),
            ..Default::default()
        };
        let mut s = Bdf::new(Transamp { analytic }, 0.0, &y0, o).unwrap();
        // consistent y′: M·y′ = f must hold at the start
        let mut f = [0.0; 8];
        Transamp { analytic }.rhs(0.0, s.y(), &mut f);
        let yp = s.yp();
        let c = [1e-6, 2e-6, 3e-6, 4e-6, 5e-6];
        let my = [
            c[0] * (yp[0] - yp[1]),
            -c[0] * (yp[0] - yp[1]),
            c[1] * yp[2],
            c[2] * (yp[3] - yp[4]),
            -c[2] * (yp[3] - yp[4]),
            c[3] * yp[5],
            c[4] * (yp[6] - yp[7]),
            -c[4] * (yp[6] - yp[7]),
        ];
        for i in 0..8 {
            assert!(
                (my[i] - f[i]).abs() < 1e-12,
                "row {i}: M·y′ = {} but f = {}",
                my[i],
                f[i]
            );
        }
        assert_eq!(s.advance_to(0.2).unwrap(), StepOutcome::Reached);
        let mescd = -yref
            .iter()
            .zip(s.y())
            .map(|(r, y)| (y - r).abs() / (1.0 + r.abs()))
            .fold(0.0, f64::max)
            .log10();
        eprintln!(
            "transamp analytic={analytic}: mescd {mescd:.2}, {:?}",
            s.stats()
        );
        assert!(mescd >= 3.0, "mescd {mescd:.2}, y = {:?}", s.y());
    }
}
